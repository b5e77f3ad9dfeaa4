"""The former home of the results of a solved jump, now ``msk_services.results``.

Kept so that ``from msk_services.outputs import EXPORTS, comparison_rows`` (``msk_api``)
goes on working; new code imports from ``msk_services.results``. To be removed once the
API's imports have moved.
"""

from msk_services.results import EXPORTS, PAPER, comparison_rows, jump_metrics, write_all

__all__ = ["EXPORTS", "PAPER", "comparison_rows", "jump_metrics", "write_all"]
