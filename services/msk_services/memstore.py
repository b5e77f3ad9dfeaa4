"""A ``JobStore`` in memory: the reference backend that needs nothing and keeps nothing.

It runs the same contract suite as the SQL stores (tests/services/test_job_store.py)
and makes tests of the layers above fast. Several ``MemoryJobStore`` objects (each its
own ``owner``) may share one ``MemoryDatabase``, as several processes share one SQL
database; every operation holds the database's lock, so a claim is atomic. Records are
kept as given (frozen), iterates and artifacts as copies.
"""

from __future__ import annotations

import builtins
import dataclasses
import os
import socket
import threading
import time
import uuid
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from msk_services.iteration import Iteration
from msk_services.jobs import (
    Job,
    JobError,
    JobProgress,
    JobStateError,
    UnknownArtifactError,
    UnknownJobError,
)
from msk_services.spec import ProblemSpec
from msk_services.status import ACTIVE, Status


@dataclass
class _Entry:
    job: Job
    iterations: dict[int, Iteration] = field(default_factory=dict)
    iterates: dict[int, np.ndarray] = field(default_factory=dict)
    artifacts: dict[str, bytes] = field(default_factory=dict)


@dataclass
class MemoryDatabase:
    """The jobs of one or more ``MemoryJobStore``; insertion order is submission order."""

    entries: dict[str, _Entry] = field(default_factory=dict)
    lock: threading.RLock = field(default_factory=threading.RLock)


class MemoryJobStore:
    """A ``JobStore`` over ``database`` (a new, empty one by default)."""

    backend = "memory"

    def __init__(self, database: MemoryDatabase | None = None, *,
                 owner: str | None = None) -> None:
        self.database = database if database is not None else MemoryDatabase()
        self.owner = owner or f"{socket.gethostname()}:{os.getpid()}"

    def _entry(self, job_id: str) -> _Entry:
        entry = self.database.entries.get(job_id) if isinstance(job_id, str) else None
        if entry is None:
            raise UnknownJobError(job_id)
        return entry

    def _update(self, entry: _Entry, **changes: Any) -> Job:
        entry.job = dataclasses.replace(entry.job, updated_at=time.time(), **changes)
        return entry.job

    def submit(self, spec: ProblemSpec) -> str:
        job_id = uuid.uuid4().hex[:12]
        now = time.time()
        with self.database.lock:
            self.database.entries[job_id] = _Entry(Job(
                id=job_id, spec=spec.model_dump_json(), status=Status.QUEUED, created_at=now,
                name=spec.name, updated_at=now, parsed_spec=spec))
        return job_id

    def get(self, job_id: str) -> Job:
        with self.database.lock:
            return self._entry(job_id).job

    def list(self, status: Status | None = None, *, limit: int | None = None,
             offset: int = 0, newest_first: bool = False) -> builtins.list[Job]:
        with self.database.lock:
            found = [e.job for e in self.database.entries.values()
                     if status is None or e.job.status is Status(status)]
        if newest_first:
            found.reverse()
        return found[offset:None if limit is None else offset + limit]

    def count(self, status: Status | None = None) -> int:
        return len(self.list(status))

    def counts(self) -> dict[str, int]:
        out = {s.value: 0 for s in Status}
        for job in self.list():
            out[job.status.value] += 1
        return out

    def claim_next(self) -> Job | None:
        with self.database.lock:
            for entry in self.database.entries.values():
                if entry.job.status is Status.QUEUED:
                    now = time.time()
                    return self._update(entry, status=Status.RUNNING, started_at=now,
                                        owner=self.owner, heartbeat_at=now)
        return None

    def claim_stale(self, lease_s: float) -> builtins.list[Job]:
        now = time.time()
        taken = []
        with self.database.lock:
            for entry in self.database.entries.values():
                job = entry.job
                stale = (job.owner in (self.owner, None) or job.heartbeat_at is None
                         or job.heartbeat_at < now - lease_s)
                if job.status is Status.RUNNING and stale:
                    taken.append(self._update(entry, owner=self.owner, heartbeat_at=now))
        return taken

    def heartbeat(self, job_id: str) -> None:
        with self.database.lock:
            entry = self._entry(job_id)
            if entry.job.owner == self.owner:
                entry.job = dataclasses.replace(entry.job, heartbeat_at=time.time())

    def record_iteration(self, job_id: str, record: Iteration) -> None:
        if not isinstance(record, Iteration):
            raise JobError("an iteration record must be an Iteration")
        with self.database.lock:
            entry = self._entry(job_id)
            entry.iterations[record.iteration] = dataclasses.replace(record, iterate=None)
            if record.iterate is None:
                entry.iterates.pop(record.iteration, None)
            else:
                entry.iterates[record.iteration] = np.array(record.iterate, dtype=np.float64)
            self._update(entry, heartbeat_at=time.time())

    def iterations(self, job_id: str, after: int = -1) -> builtins.list[Iteration]:
        with self.database.lock:
            records = self._entry(job_id).iterations
            return [records[k] for k in sorted(records) if k > after]

    def iterate(self, job_id: str, iteration: int) -> np.ndarray | None:
        with self.database.lock:
            x = self._entry(job_id).iterates.get(iteration)
        return None if x is None else x.copy()

    def progress(self, job_ids: Sequence[str]) -> dict[str, JobProgress]:
        out = {}
        for job_id in job_ids:
            with self.database.lock:
                entry = self.database.entries.get(job_id)
                records = [] if entry is None else self.iterations(job_id)
            summed = JobProgress.of(records)
            if summed is not None:
                out[job_id] = summed
        return out

    def request_cancel(self, job_id: str) -> Job:
        with self.database.lock:
            entry = self._entry(job_id)
            status = entry.job.status
            if status in (Status.QUEUED, Status.WAITING):
                return self._update(entry, status=Status.CANCELLED, finished_at=time.time(),
                                    cancel_requested=True,
                                    message="cancelled by request before it started")
            if status is Status.RUNNING:
                return self._update(entry, cancel_requested=True)
        raise JobStateError(job_id, f"job {job_id} is {status.value}; only a queued or "
                            "running job can be cancelled")

    def cancel_requested(self, job_id: str) -> bool:
        return self.get(job_id).cancel_requested

    def finish(self, job_id: str, status: Status, message: str,
               result: dict[str, object] | None = None) -> Job:
        status = Status(status)
        if not status.terminal:
            raise JobError(f"finish needs a terminal status, not {status.value!r}")
        with self.database.lock:
            entry = self._entry(job_id)
            return self._update(entry, status=status, message=message,
                                finished_at=time.time(),
                                error=message if status is Status.FAILED else None,
                                result=None if result is None else dict(result))

    def requeue(self, job_id: str, spec: ProblemSpec | None = None) -> Job:
        with self.database.lock:
            entry = self._entry(job_id)
            job = entry.job
            if not (job.status.resumable or job.status is Status.WAITING):
                raise JobStateError(job_id, f"job {job_id} is {job.status.value}; only a "
                                    "waiting, cancelled, failed or iteration-limited job can "
                                    "be queued again")
            changes: dict[str, Any] = {}
            if spec is not None:
                changes = {"spec": spec.model_dump_json(), "parsed_spec": spec}
            return self._update(entry, status=Status.QUEUED, finished_at=None,
                                cancel_requested=False, error=None, result=None,
                                message="released: its base job has ended"
                                if job.status is Status.WAITING
                                else f"resumed after {job.status.value}", **changes)

    def delete(self, job_id: str) -> None:
        with self.database.lock:
            job = self._entry(job_id).job
            if job.status in ACTIVE:
                raise JobStateError(job_id, f"job {job_id} is {job.status.value}; cancel it "
                                    "first (only a job that is neither queued nor running "
                                    "can be deleted)")
            del self.database.entries[job_id]

    def put_artifact(self, job_id: str, name: str, data: bytes) -> None:
        if not name or len(name) > 200:
            raise JobError(f"artifact name must have 1 to 200 characters, not {name!r}")
        if not isinstance(data, bytes | bytearray | memoryview):
            raise JobError(f"artifact {name!r}: bytes are stored, not {type(data).__name__}")
        with self.database.lock:
            self._entry(job_id).artifacts[name] = bytes(data)

    def get_artifact(self, job_id: str, name: str) -> bytes:
        with self.database.lock:
            data = self._entry(job_id).artifacts.get(name)
        if data is None:
            raise UnknownArtifactError(job_id, name)
        return data

    def artifact_names(self, job_id: str) -> builtins.list[str]:
        with self.database.lock:
            return sorted(self._entry(job_id).artifacts)
