"""Job storage: the queue of solves a coordinator works through, and their records.

The contract (tests/services/test_job_store.py runs it against every
implementation): ``submit`` queues a job and returns its id; ``claim_next``
atomically marks the oldest queued job running and returns it, so two
coordinators never claim the same job; iterations are kept in iteration order
and recording one again replaces it (a resumed run may repeat the last one);
``request_cancel`` on a queued job cancels it at once and on a running one sets
a flag the runner reads between iterations; ``finish`` sets a terminal status;
an unknown id raises ``UnknownJobError`` naming the id.

``SqliteJobStore`` needs no server (one file, WAL mode). The store speaks in
plain values (spec JSON, dicts), so a SQLAlchemy implementation can replace it
behind the same protocol.
"""

from __future__ import annotations

import builtins
import json
import sqlite3
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any, Protocol

from msk_services.spec import ProblemSpec


class JobStatus(StrEnum):
    QUEUED = "queued"
    RUNNING = "running"
    CONVERGED = "converged"
    ITERATION_LIMIT = "iteration_limit"
    CANCELLED = "cancelled"
    FAILED = "failed"

    @property
    def terminal(self) -> bool:
        return self not in (JobStatus.QUEUED, JobStatus.RUNNING)


class JobError(ValueError):
    """A job operation that cannot be done."""


class UnknownJobError(JobError):
    """No job has this id."""

    def __init__(self, job_id: str) -> None:
        super().__init__(f"unknown job id {job_id!r}")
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

    def problem_spec(self) -> ProblemSpec:
        return ProblemSpec.model_validate_json(self.spec)

    def summary(self) -> dict[str, Any]:
        """A JSON-ready view of the job, without the spec."""
        return {"id": self.id, "name": self.name, "status": self.status.value,
                "created_at": self.created_at, "started_at": self.started_at,
                "finished_at": self.finished_at, "message": self.message,
                "cancel_requested": self.cancel_requested, "result": self.result}


class JobStore(Protocol):
    """Where jobs wait, run and are recorded."""

    def submit(self, spec: ProblemSpec) -> str:
        """Queue a solve of ``spec``; returns the new job's id."""
        ...

    def get(self, job_id: str) -> Job:
        ...

    def list(self, status: JobStatus | None = None) -> list[Job]:
        """Jobs, oldest first, optionally only those with ``status``."""
        ...

    def claim_next(self) -> Job | None:
        """Atomically mark the oldest queued job running and return it (None: none)."""
        ...

    def record_iteration(self, job_id: str, iteration: dict[str, Any]) -> None:
        """Store one iteration's record (a JSON-ready dict with an int "iteration")."""
        ...

    def iterations(self, job_id: str) -> builtins.list[dict[str, Any]]:
        """The recorded iterations, in iteration order."""
        ...

    def request_cancel(self, job_id: str) -> Job:
        """Cancel a queued job now; flag a running one (a finished one is left alone)."""
        ...

    def cancel_requested(self, job_id: str) -> bool:
        ...

    def finish(self, job_id: str, status: JobStatus, message: str,
               result: dict[str, Any] | None = None) -> Job:
        """Give a job its terminal status, message and result."""
        ...


_SCHEMA = """
CREATE TABLE IF NOT EXISTS jobs (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    id TEXT NOT NULL UNIQUE,
    name TEXT NOT NULL,
    spec TEXT NOT NULL,
    status TEXT NOT NULL,
    created_at REAL NOT NULL,
    started_at REAL,
    finished_at REAL,
    message TEXT NOT NULL DEFAULT '',
    result TEXT,
    cancel_requested INTEGER NOT NULL DEFAULT 0
);
CREATE INDEX IF NOT EXISTS jobs_status ON jobs (status, seq);
CREATE TABLE IF NOT EXISTS iterations (
    job_id TEXT NOT NULL REFERENCES jobs (id),
    iteration INTEGER NOT NULL,
    record TEXT NOT NULL,
    PRIMARY KEY (job_id, iteration)
);
"""

_COLUMNS = ("id, name, spec, status, created_at, started_at, finished_at, message, result, "
            "cancel_requested")


@dataclass
class SqliteJobStore:
    """A ``JobStore`` in one SQLite file (WAL mode); safe across threads and processes.

    Each operation opens its own connection, so one store object may be shared by
    threads and several objects (or processes) may use the same file.
    """

    path: Path
    timeout_s: float = 30.0

    def __post_init__(self) -> None:
        self.path = Path(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self._connect() as db:
            db.execute("PRAGMA journal_mode=WAL")
            db.executescript(_SCHEMA)

    @contextmanager
    def _connect(self) -> Iterator[sqlite3.Connection]:
        db = sqlite3.connect(self.path, timeout=self.timeout_s, isolation_level=None)
        try:
            db.execute("PRAGMA foreign_keys=ON")
            yield db
        finally:
            db.close()

    @contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        """An immediate (write-locked) transaction: read-then-write is atomic."""
        with self._connect() as db:
            db.execute("BEGIN IMMEDIATE")
            try:
                yield db
            except BaseException:
                db.execute("ROLLBACK")
                raise
            db.execute("COMMIT")

    @staticmethod
    def _job(row: tuple[Any, ...]) -> Job:
        (jid, name, spec, status, created, started, finished, message, result,
         cancel) = row
        return Job(id=jid, name=name, spec=spec, status=JobStatus(status), created_at=created,
                   started_at=started, finished_at=finished, message=message,
                   result=None if result is None else json.loads(result),
                   cancel_requested=bool(cancel))

    def _get(self, db: sqlite3.Connection, job_id: str) -> Job:
        row = db.execute(f"SELECT {_COLUMNS} FROM jobs WHERE id = ?", (job_id,)).fetchone()
        if row is None:
            raise UnknownJobError(job_id)
        return self._job(row)

    def submit(self, spec: ProblemSpec) -> str:
        job_id = uuid.uuid4().hex[:12]
        with self._transaction() as db:
            db.execute("INSERT INTO jobs (id, name, spec, status, created_at) "
                       "VALUES (?, ?, ?, ?, ?)",
                       (job_id, spec.name, spec.model_dump_json(), JobStatus.QUEUED.value,
                        time.time()))
        return job_id

    def get(self, job_id: str) -> Job:
        with self._connect() as db:
            return self._get(db, job_id)

    def list(self, status: JobStatus | None = None) -> list[Job]:
        with self._connect() as db:
            if status is None:
                rows = db.execute(f"SELECT {_COLUMNS} FROM jobs ORDER BY seq").fetchall()
            else:
                rows = db.execute(f"SELECT {_COLUMNS} FROM jobs WHERE status = ? ORDER BY seq",
                                  (JobStatus(status).value,)).fetchall()
        return [self._job(r) for r in rows]

    def claim_next(self) -> Job | None:
        with self._transaction() as db:
            row = db.execute("SELECT id FROM jobs WHERE status = ? ORDER BY seq LIMIT 1",
                             (JobStatus.QUEUED.value,)).fetchone()
            if row is None:
                return None
            db.execute("UPDATE jobs SET status = ?, started_at = ? WHERE id = ?",
                       (JobStatus.RUNNING.value, time.time(), row[0]))
            return self._get(db, row[0])

    def record_iteration(self, job_id: str, iteration: dict[str, Any]) -> None:
        k = iteration.get("iteration")
        if not isinstance(k, int) or isinstance(k, bool):
            raise JobError("an iteration record needs an integer 'iteration'")
        with self._transaction() as db:
            self._get(db, job_id)
            db.execute("INSERT OR REPLACE INTO iterations (job_id, iteration, record) "
                       "VALUES (?, ?, ?)", (job_id, k, json.dumps(iteration)))

    def iterations(self, job_id: str) -> builtins.list[dict[str, Any]]:
        with self._connect() as db:
            self._get(db, job_id)
            rows = db.execute("SELECT record FROM iterations WHERE job_id = ? "
                              "ORDER BY iteration", (job_id,)).fetchall()
        return [json.loads(r[0]) for r in rows]

    def request_cancel(self, job_id: str) -> Job:
        with self._transaction() as db:
            job = self._get(db, job_id)
            if job.status is JobStatus.QUEUED:
                db.execute("UPDATE jobs SET status = ?, finished_at = ?, message = ?, "
                           "cancel_requested = 1 WHERE id = ?",
                           (JobStatus.CANCELLED.value, time.time(),
                            "cancelled by request before it started", job_id))
            elif job.status is JobStatus.RUNNING:
                db.execute("UPDATE jobs SET cancel_requested = 1 WHERE id = ?", (job_id,))
            return self._get(db, job_id)

    def cancel_requested(self, job_id: str) -> bool:
        return self.get(job_id).cancel_requested

    def finish(self, job_id: str, status: JobStatus, message: str,
               result: dict[str, Any] | None = None) -> Job:
        status = JobStatus(status)
        if not status.terminal:
            raise JobError(f"finish needs a terminal status, not {status.value!r}")
        with self._transaction() as db:
            self._get(db, job_id)
            db.execute("UPDATE jobs SET status = ?, message = ?, result = ?, finished_at = ? "
                       "WHERE id = ?",
                       (status.value, message, None if result is None else json.dumps(result),
                        time.time(), job_id))
            return self._get(db, job_id)
