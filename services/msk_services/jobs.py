"""Job storage: the queue of solves coordinators work through, and their records.

The contract (tests/services/test_job_store.py runs it against SQLite and
PostgreSQL): ``submit`` queues a job and returns its id; ``claim_next``
atomically marks the oldest queued job running and returns it, so two
coordinators never claim the same job; iterations are kept in iteration order
and recording one again replaces it (a resumed run may repeat the last one);
``request_cancel`` on a queued job cancels it at once and on a running one sets
a flag the runner reads between iterations; ``finish`` sets a terminal status;
``requeue`` puts a job whose status is ``resumable`` back in the queue to
continue; ``progress`` sums up each job's iterations (``JobProgress.of`` is the
definition) and ``counts`` tells how many jobs have each status; artifacts are
named bytes; ``delete`` removes a job that is neither queued nor running, with its
iterations and artifacts; reading never fails because of one row: a row that no
longer parses (an older version wrote it, say) reads as a job with status
``invalid`` and the reason in ``error``; a running job's claimant renews its
lease with ``heartbeat`` and ``claim_stale`` hands a job whose claimant stopped
renewing to another; an unknown id raises ``UnknownJobError`` naming the id, a
state change that is not allowed raises ``JobStateError``.

The implementations are ``msk_services.sqlstore.SqlJobStore`` (SQLite needs no
server) and ``msk_services.memstore.MemoryJobStore`` (needs nothing, keeps nothing);
the protocol speaks in specs, ``Iteration`` records, arrays and bytes.
"""

from __future__ import annotations

import builtins
import math
import shutil
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from msk_services.iteration import Iteration
from msk_services.spec import ProblemSpec
from msk_services.status import Status

JobStatus = Status
"""A job's status: the one ``Status`` type (``msk_services.status``)."""


class JobError(ValueError):
    """A job operation that cannot be done."""


class UnknownJobError(JobError):
    """No job has this id."""

    def __init__(self, job_id: str) -> None:
        super().__init__(f"unknown job id {job_id!r}")
        self.job_id = job_id


class JobStateError(JobError):
    """The job is not in a state that allows this change (e.g. resuming a running job)."""

    def __init__(self, job_id: str, message: str) -> None:
        super().__init__(message)
        self.job_id = job_id


@dataclass(frozen=True)
class Job:
    """One solve: its spec (JSON), where it stands, and its outcome once finished.

    Timestamps are seconds since the epoch; ``result`` is the solve's summary.
    """

    id: str
    spec: str
    status: JobStatus
    created_at: float
    started_at: float | None = None
    finished_at: float | None = None
    message: str = ""
    result: dict[str, Any] | None = None
    cancel_requested: bool = False
    name: str = ""
    owner: str | None = None
    error: str | None = None
    heartbeat_at: float | None = None
    updated_at: float | None = None
    parsed_spec: ProblemSpec | None = field(default=None, compare=False, repr=False)
    """``spec`` parsed, when the store has parsed it already (None otherwise)."""

    def problem_spec(self) -> ProblemSpec:
        """The spec (raises ``pydantic.ValidationError`` for an invalid job)."""
        if self.parsed_spec is not None:
            return self.parsed_spec
        return ProblemSpec.model_validate_json(self.spec)

    def summary(self) -> dict[str, Any]:
        """A JSON-ready view of the job, without the spec."""
        return {"id": self.id, "name": self.name, "status": self.status.value,
                "created_at": self.created_at, "started_at": self.started_at,
                "finished_at": self.finished_at, "message": self.message,
                "cancel_requested": self.cancel_requested, "owner": self.owner,
                "error": self.error, "result": self.result}


@dataclass(frozen=True)
class JobProgress:
    """A job's recorded iterations summed up (what a job list shows)."""

    iterations_done: int
    last_iteration: int
    best_jump_height_m: float | None  # the largest finite one
    mean_iteration_s: float | None  # over the finite ones
    last_objective: float | None  # the last iteration's, if finite

    @classmethod
    def of(cls, records: Sequence[Iteration]) -> JobProgress | None:
        """The definition (a store may compute the same in its own query language);
        None without records."""
        if not records:
            return None
        heights = [r.jump_height_m for r in records if math.isfinite(r.jump_height_m)]
        times = [r.iteration_s for r in records if math.isfinite(r.iteration_s)]
        last = records[-1]
        return cls(iterations_done=len(records), last_iteration=last.iteration,
                   best_jump_height_m=max(heights) if heights else None,
                   mean_iteration_s=sum(times) / len(times) if times else None,
                   last_objective=last.objective if math.isfinite(last.objective) else None)


class UnknownArtifactError(JobError):
    """The job has no artifact of this name."""

    def __init__(self, job_id: str, name: str) -> None:
        super().__init__(f"job {job_id!r} has no artifact {name!r}")
        self.job_id = job_id
        self.name = name


class JobStore(Protocol):
    """Where jobs wait, run and are recorded."""

    owner: str
    """Who this store claims jobs as (recorded on every job it claims)."""

    @property
    def backend(self) -> str:
        """What keeps the jobs: ``sqlite``, ``postgresql``, ``memory``."""
        ...

    def submit(self, spec: ProblemSpec) -> str:
        """Queue a solve of ``spec``; returns the new job's id."""
        ...

    def get(self, job_id: str) -> Job:
        ...

    def list(self, status: JobStatus | None = None, *, limit: int | None = None,
             offset: int = 0, newest_first: bool = False) -> list[Job]:
        """Jobs, oldest first (or newest first), optionally only those with ``status``."""
        ...

    def count(self, status: JobStatus | None = None) -> int:
        ...

    def counts(self) -> dict[str, int]:
        """How many jobs have each status (every status named, zeros included)."""
        ...

    def claim_next(self) -> Job | None:
        """Atomically mark the oldest queued job running and return it (None: none)."""
        ...

    def claim_stale(self, lease_s: float) -> builtins.list[Job]:
        """Take over running jobs that this owner claimed before (it restarted) or
        whose claimant sent no heartbeat for ``lease_s``; returns them."""
        ...

    def heartbeat(self, job_id: str) -> None:
        """Renew this owner's lease on a running job."""
        ...

    def record_iteration(self, job_id: str, record: Iteration) -> None:
        """Store one iteration's record and, if it has one, its iterate (float64, kept
        bit for bit); recording an iteration number again replaces it."""
        ...

    def iterations(self, job_id: str, after: int = -1) -> builtins.list[Iteration]:
        """The recorded iterations numbered above ``after``, in iteration order, without
        their iterates."""
        ...

    def progress(self, job_ids: Sequence[str]) -> dict[str, JobProgress]:
        """``JobProgress.of`` each job's iterations, for the jobs that have any."""
        ...

    def iterate(self, job_id: str, iteration: int) -> np.ndarray | None:
        """The iterate recorded with ``iteration`` (None if none was)."""
        ...

    def request_cancel(self, job_id: str) -> Job:
        """Cancel a queued job now; flag a running one; a finished one raises
        ``JobStateError``."""
        ...

    def cancel_requested(self, job_id: str) -> bool:
        ...

    def finish(self, job_id: str, status: JobStatus, message: str,
               result: dict[str, Any] | None = None) -> Job:
        """Give a job its terminal status, message and result."""
        ...

    def requeue(self, job_id: str, spec: ProblemSpec | None = None) -> Job:
        """Queue a cancelled, failed or iteration-limited job again (to continue from
        its last iteration), optionally with a new spec; otherwise ``JobStateError``."""
        ...

    def delete(self, job_id: str) -> None:
        """Remove a job that is neither queued nor running, with its iterations and
        artifacts; a queued or running one raises ``JobStateError``."""
        ...

    def put_artifact(self, job_id: str, name: str, data: bytes) -> None:
        """Keep ``data`` as the job's artifact ``name`` (1 to 200 characters),
        replacing one of the same name."""
        ...

    def get_artifact(self, job_id: str, name: str) -> bytes:
        """The bytes put as ``name``; ``UnknownArtifactError`` if there are none."""
        ...

    def artifact_names(self, job_id: str) -> builtins.list[str]:
        """The job's artifact names, sorted."""
        ...


def delete_job(store: JobStore, job_id: str, run_root: Path | None = None) -> None:
    """Delete the job from ``store`` and then, if ``run_root`` is given, its run
    directory ``run_root/<job id>`` (state, report) as the coordinator left it."""
    store.delete(job_id)
    if run_root is None:
        return
    root = Path(run_root).resolve()
    run_dir = (root / job_id).resolve()
    if run_dir.parent == root and run_dir.is_dir():
        shutil.rmtree(run_dir, ignore_errors=True)
