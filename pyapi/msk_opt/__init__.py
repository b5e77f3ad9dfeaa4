"""msk-opt from Python: load a spec, solve it here or on Celery workers, and use the
solution (trajectory as a pandas DataFrame, the paper's figures as matplotlib figures,
the exports, the report, the model for OpenSim or MuJoCo).

>>> import msk_opt
>>> spec = msk_opt.load_spec("examples/quick.json")
>>> sol = msk_opt.solve(spec, on_progress=print)          # doctest: +SKIP
>>> sol.trajectory[["time", "com_y"]]                      # doctest: +SKIP

The README's "Python API" section is the tested example. This package sits beside the
CLI, above ``msk_api`` and ``msk_worker`` (it may use the Celery evaluator); only
:func:`solve` with a broker imports Celery.
"""

from msk_opt.api import Solution, examples, load_spec, solve
from msk_services.iteration import Iteration as Progress
from msk_services.spec import ProblemSpec, SpecError

__all__ = ["ProblemSpec", "Progress", "Solution", "SpecError", "examples", "load_spec",
           "solve"]
