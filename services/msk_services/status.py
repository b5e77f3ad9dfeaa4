"""The one status type of a solve and of a job, and which statuses may resume.

The SQP sets ``running`` and one of its end statuses; a job adds ``queued`` before it
runs and ``invalid`` for a stored record that no longer parses. ``TERMINAL`` and
``RESUMABLE`` are the only lists of their kind: the store, the API (``GET /statuses``)
and, through the API, the dashboard read them (docs/decisions/0029-one-iteration-record.md).
"""

from __future__ import annotations

from enum import StrEnum


class Status(StrEnum):
    """Where a solve or a job stands."""

    QUEUED = "queued"  # a job waiting for a coordinator
    WAITING = "waiting"  # a study's variant held until its base job ends (then queued)
    RUNNING = "running"
    CONVERGED = "converged"
    STALLED = "stalled"  # no acceptable step although the point is not stationary
    ITERATION_LIMIT = "iteration_limit"
    CANCELLED = "cancelled"
    FAILED = "failed"
    INVALID = "invalid"  # a job whose stored record no longer parses; it can only be deleted

    @property
    def terminal(self) -> bool:
        """Finished: neither queued nor running."""
        return self in TERMINAL

    @property
    def resumable(self) -> bool:
        """A job with this status may be queued again to continue from its last iteration."""
        return self in RESUMABLE


ACTIVE: frozenset[Status] = frozenset({Status.QUEUED, Status.WAITING, Status.RUNNING})
"""A job in one of these may be cancelled and may not be deleted."""
TERMINAL: frozenset[Status] = frozenset(Status) - ACTIVE
RESUMABLE: frozenset[Status] = frozenset({Status.CANCELLED, Status.FAILED,
                                          Status.ITERATION_LIMIT})


def ordered(statuses: frozenset[Status]) -> list[Status]:
    """``statuses`` in the order of ``Status`` (for JSON and menus)."""
    return [s for s in Status if s in statuses]
