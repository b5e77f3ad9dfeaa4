"""A ``JobStore`` on SQLAlchemy 2: SQLite (WAL mode) by default, PostgreSQL by URL.

The ``msk_services.jobs.JobStore`` contract (one suite, tests/services/test_job_store.py,
runs it on both databases and on the in-memory store): jobs with an ``owner`` and a
heartbeat lease, iterations with their iterates (float64 bytes), and per-job artifacts
(bytes, compressed). The schema (``metadata``, in ``msk_services.sqltables``) is the
Alembic history in ``msk_services/migrations``; opening a store upgrades the database
to its head (docs/decisions/0013-sql-store.md). A row that does not parse reads as an
``invalid`` job with the reason in ``error``; the row itself is left as it is
(``msk_services.sqlrows``, docs/decisions/0023-poison-proof-specs.md).
"""

from __future__ import annotations

import builtins
import json
import time
import uuid
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np
import sqlalchemy as sa
from alembic import command
from sqlalchemy.engine import Connection

from msk_services.iteration import Iteration
from msk_services.jobs import (
    Job,
    JobError,
    JobProgress,
    JobStateError,
    JobStatus,
    UnknownArtifactError,
    UnknownJobError,
)
from msk_services.spec import ProblemSpec
from msk_services.sqlrows import (
    BYTES,
    INT32,
    artifact_blob,
    artifact_bytes,
    iteration_of_row,
    iteration_values,
    job_from_row,
    plausible_id,
)
from msk_services.sqltables import (
    ITERATION_COLUMNS,
    JOB_COLUMNS,
    MIGRATIONS,
    alembic_config,
    artifacts,
    database_url,
    default_owner,
    iterations,
    jobs,
    make_engine,
    metadata,
    sqlite_url,
    upsert,
)
from msk_services.status import ACTIVE

__all__ = ["ITERATION_COLUMNS", "MIGRATIONS", "SqlJobStore", "UnknownArtifactError",
           "alembic_config", "artifacts", "database_url", "iterations", "job_from_row",
           "jobs", "metadata", "sqlite_url"]

_MIGRATION_LOCK = 0x6D736B  # pg_advisory_xact_lock key serialising concurrent upgrades


class SqlJobStore:
    """A ``JobStore`` in any database SQLAlchemy reaches (SQLite and PostgreSQL tested).

    ``url`` is a SQLAlchemy URL (``sqlite:///path/jobs.db``,
    ``postgresql+psycopg://user@host:5432/db``); opening upgrades the schema to
    the newest migration. ``owner`` names this store's user (default
    ``host:pid``) and is recorded on every job it claims. One object may be
    shared by threads; several objects or processes may share one database.
    """

    def __init__(self, url: str, *, owner: str | None = None, timeout_s: float = 30.0) -> None:
        self.url = url
        self.owner = owner or default_owner()
        self.engine = make_engine(url, timeout_s)
        self._postgres = self.engine.dialect.name == "postgresql"
        self.upgrade()

    @property
    def backend(self) -> str:
        """The database's dialect: ``sqlite``, ``postgresql``."""
        return str(self.engine.dialect.name)

    def upgrade(self, revision: str = "head") -> None:
        """Run the Alembic migrations up to ``revision`` (concurrent openers wait in turn)."""
        with self._write() as conn:
            if self._postgres:
                conn.execute(sa.text("SELECT pg_advisory_xact_lock(:k)"),
                             {"k": _MIGRATION_LOCK})
            command.upgrade(alembic_config(conn), revision)

    def close(self) -> None:
        """Close the pooled connections (the store opens new ones if used again)."""
        self.engine.dispose()

    @contextmanager
    def _write(self) -> Iterator[Connection]:
        """A transaction that may read then write atomically (SQLite: BEGIN IMMEDIATE)."""
        with self.engine.connect() as conn:
            conn.execution_options(msk_write=True)
            with conn.begin():
                yield conn

    @contextmanager
    def _read(self) -> Iterator[Connection]:
        with self.engine.connect() as conn, conn.begin():
            yield conn

    _job = staticmethod(job_from_row)

    def _get(self, conn: Connection, job_id: str, *, lock: bool = False) -> Job:
        if not plausible_id(job_id):  # never sent to the database (NUL: PostgreSQL refuses)
            raise UnknownJobError(job_id)
        query = sa.select(*JOB_COLUMNS).where(jobs.c.id == job_id)
        if lock and self._postgres:
            query = query.with_for_update()
        row = conn.execute(query).first()
        if row is None:
            raise UnknownJobError(job_id)
        return self._job(row)

    def _quarantine(self, conn: Connection, job: Job) -> None:
        """Mark a job whose row does not parse ``invalid`` in the database, so that no
        coordinator claims it again."""
        conn.execute(sa.update(jobs).where(jobs.c.id == job.id).values(
            status=JobStatus.INVALID.value, error=job.error, finished_at=time.time(),
            updated_at=time.time()))

    # -- the JobStore protocol -------------------------------------------------------

    def submit(self, spec: ProblemSpec) -> str:
        job_id = uuid.uuid4().hex[:12]
        with self._write() as conn:
            conn.execute(sa.insert(jobs).values(
                id=job_id, name=spec.name, spec=spec.model_dump_json(),
                status=JobStatus.QUEUED.value, created_at=time.time(), message="",
                cancel_requested=False, updated_at=time.time()))
        return job_id

    def get(self, job_id: str) -> Job:
        with self._read() as conn:
            return self._get(conn, job_id)

    def list(self, status: JobStatus | None = None, *, limit: int | None = None,
             offset: int = 0, newest_first: bool = False) -> builtins.list[Job]:
        """Jobs in submission order (or newest first). With ``status``, the jobs that
        read as that status: a row that does not parse counts as ``invalid`` whatever
        its column says (so a page of another status may come back short by those)."""
        query = sa.select(*JOB_COLUMNS).order_by(
            jobs.c.seq.desc() if newest_first else jobs.c.seq)
        wanted = None if status is None else JobStatus(status)
        if wanted is JobStatus.INVALID:  # any row may read as invalid: scan them all
            with self._read() as conn:
                found = [j for j in map(self._job, conn.execute(query))
                         if j.status is JobStatus.INVALID]
            return found[offset:None if limit is None else offset + limit]
        if wanted is not None:
            query = query.where(jobs.c.status == wanted.value)
        if limit is not None:
            query = query.limit(limit)
        if offset:
            query = query.offset(offset)
        with self._read() as conn:
            found = [self._job(r) for r in conn.execute(query)]
        return found if wanted is None else [j for j in found if j.status is wanted]

    def count(self, status: JobStatus | None = None) -> int:
        if status is not None and JobStatus(status) is JobStatus.INVALID:
            return len(self.list(JobStatus.INVALID))
        query = sa.select(sa.func.count()).select_from(jobs)
        if status is not None:
            query = query.where(jobs.c.status == JobStatus(status).value)
        with self._read() as conn:
            return int(conn.execute(query).scalar() or 0)

    def counts(self) -> dict[str, int]:
        """How many jobs have each status (every status named, zeros included)."""
        query = sa.select(jobs.c.status, sa.func.count()).group_by(jobs.c.status)
        out = {s.value: 0 for s in JobStatus}
        with self._read() as conn:
            for status, n in conn.execute(query):
                key = status if status in out else JobStatus.INVALID.value
                out[key] += int(n)
        return out

    def claim_next(self) -> Job | None:
        query = (sa.select(jobs.c.id).where(jobs.c.status == JobStatus.QUEUED.value)
                 .order_by(jobs.c.seq).limit(1).with_for_update(skip_locked=True))
        with self._write() as conn:
            while True:
                job_id = conn.execute(query).scalar()
                if job_id is None:
                    return None
                found = self._get(conn, job_id)
                if found.status is not JobStatus.INVALID:
                    break
                self._quarantine(conn, found)  # a row this version cannot read: skip it
            now = time.time()
            conn.execute(sa.update(jobs).where(jobs.c.id == job_id).values(
                status=JobStatus.RUNNING.value, started_at=now, owner=self.owner,
                heartbeat_at=now, updated_at=now))
            return self._get(conn, job_id)

    def claim_stale(self, lease_s: float) -> builtins.list[Job]:
        now = time.time()
        stale = sa.or_(jobs.c.owner == self.owner, jobs.c.owner.is_(None),
                       jobs.c.heartbeat_at.is_(None), jobs.c.heartbeat_at < now - lease_s)
        query = (sa.select(jobs.c.id)
                 .where(jobs.c.status == JobStatus.RUNNING.value, stale)
                 .order_by(jobs.c.seq).with_for_update(skip_locked=True))
        with self._write() as conn:
            ids = []
            for job_id in conn.execute(query).scalars().all():
                found = self._get(conn, job_id)
                if found.status is JobStatus.INVALID:
                    self._quarantine(conn, found)
                else:
                    ids.append(job_id)
            if ids:
                conn.execute(sa.update(jobs).where(jobs.c.id.in_(ids)).values(
                    owner=self.owner, heartbeat_at=now, updated_at=now))
            return [self._get(conn, i) for i in ids]

    def heartbeat(self, job_id: str) -> None:
        with self._write() as conn:
            self._get(conn, job_id)
            conn.execute(sa.update(jobs).where(jobs.c.id == job_id,
                                               jobs.c.owner == self.owner)
                         .values(heartbeat_at=time.time()))

    def record_iteration(self, job_id: str, record: Iteration) -> None:
        if not isinstance(record, Iteration):
            raise JobError("an iteration record must be an Iteration")
        values = iteration_values(job_id, record)
        with self._write() as conn:
            self._get(conn, job_id)
            upsert(conn, iterations, values)
            now = time.time()
            conn.execute(sa.update(jobs).where(jobs.c.id == job_id).values(
                updated_at=now, heartbeat_at=now))

    def iterations(self, job_id: str, after: int = -1) -> builtins.list[Iteration]:
        cols = [iterations.c.iteration, *(iterations.c[c] for c in ITERATION_COLUMNS),
                iterations.c.extra]
        after = max(-1, min(int(after), INT32))
        query = (sa.select(*cols).where(iterations.c.job_id == job_id,
                                        iterations.c.iteration > after)
                 .order_by(iterations.c.iteration))
        with self._read() as conn:
            self._get(conn, job_id)
            rows = conn.execute(query).all()
        return [iteration_of_row(row) for row in rows]

    def iterate(self, job_id: str, iteration: int) -> np.ndarray | None:
        with self._read() as conn:
            self._get(conn, job_id)
            if not 0 <= iteration <= INT32:
                return None
            data = conn.execute(sa.select(iterations.c.iterate).where(
                iterations.c.job_id == job_id, iterations.c.iteration == iteration)).scalar()
        return None if data is None else np.frombuffer(data, dtype="<f8").copy()

    def request_cancel(self, job_id: str) -> Job:
        with self._write() as conn:
            job = self._get(conn, job_id)
            where = sa.update(jobs).where(jobs.c.id == job_id)
            now = time.time()
            if job.status in (JobStatus.QUEUED, JobStatus.WAITING):
                conn.execute(where.values(status=JobStatus.CANCELLED.value,
                                          finished_at=now, cancel_requested=True,
                                          updated_at=now,
                                          message="cancelled by request before it started"))
            elif job.status is JobStatus.RUNNING:
                conn.execute(where.values(cancel_requested=True, updated_at=now))
            else:
                raise JobStateError(job_id, f"job {job_id} is {job.status.value}; only a "
                                    "queued or running job can be cancelled")
            return self._get(conn, job_id)

    def requeue(self, job_id: str, spec: ProblemSpec | None = None) -> Job:
        with self._write() as conn:
            job = self._get(conn, job_id)
            if not (job.status.resumable or job.status is JobStatus.WAITING):
                raise JobStateError(job_id, f"job {job_id} is {job.status.value}; only a "
                                    "waiting, cancelled, failed or iteration-limited job can "
                                    "be queued again")
            values: dict[str, Any] = dict(
                status=JobStatus.QUEUED.value, finished_at=None, cancel_requested=False,
                error=None, result=None, updated_at=time.time(),
                message="released: its base job has ended" if job.status is JobStatus.WAITING
                else f"resumed after {job.status.value}")
            if spec is not None:
                values["spec"] = spec.model_dump_json()
            conn.execute(sa.update(jobs).where(jobs.c.id == job_id).values(**values))
            return self._get(conn, job_id)

    def cancel_requested(self, job_id: str) -> bool:
        return self.get(job_id).cancel_requested

    def finish(self, job_id: str, status: JobStatus, message: str,
               result: dict[str, Any] | None = None) -> Job:
        status = JobStatus(status)
        if not status.terminal:
            raise JobError(f"finish needs a terminal status, not {status.value!r}")
        with self._write() as conn:
            self._get(conn, job_id)
            conn.execute(sa.update(jobs).where(jobs.c.id == job_id).values(
                status=status.value, message=message, finished_at=time.time(),
                updated_at=time.time(),
                error=message if status is JobStatus.FAILED else None,
                result=None if result is None else json.dumps(result)))
            return self._get(conn, job_id)

    def delete(self, job_id: str) -> None:
        with self._write() as conn:
            job = self._get(conn, job_id, lock=True)
            if job.status in ACTIVE:
                raise JobStateError(job_id, f"job {job_id} is {job.status.value}; cancel it "
                                    "first (only a job that is neither queued nor running "
                                    "can be deleted)")
            for table in (iterations, artifacts):
                conn.execute(sa.delete(table).where(table.c.job_id == job_id))
            conn.execute(sa.delete(jobs).where(jobs.c.id == job_id))

    # -- beyond the protocol ---------------------------------------------------------

    def progress(self, job_ids: Sequence[str]) -> dict[str, JobProgress]:
        """``JobProgress.of`` in SQL, in two queries (a non-finite number is never a
        column: the aggregates skip it as the definition does)."""
        if not job_ids:
            return {}
        it = iterations.c
        agg = (sa.select(it.job_id, sa.func.count(), sa.func.max(it.iteration),
                         sa.func.max(it.jump_height_m), sa.func.avg(it.iteration_s))
               .where(it.job_id.in_(list(job_ids))).group_by(it.job_id))
        latest = (sa.select(it.job_id, sa.func.max(it.iteration).label("k"))
                  .where(it.job_id.in_(list(job_ids))).group_by(it.job_id).subquery())
        last = sa.select(it.job_id, it.objective).join(
            latest, sa.and_(it.job_id == latest.c.job_id, it.iteration == latest.c.k))
        with self._read() as conn:
            found = {jid: (int(n), int(k), _float(best), _float(mean_s))
                     for jid, n, k, best, mean_s in conn.execute(agg)}
            objectives = {jid: _float(objective) for jid, objective in conn.execute(last)}
        return {jid: JobProgress(iterations_done=n, last_iteration=k, best_jump_height_m=best,
                                 mean_iteration_s=mean_s, last_objective=objectives.get(jid))
                for jid, (n, k, best, mean_s) in found.items()}

    def owner_of(self, job_id: str) -> str | None:
        """Who claimed the job (None while it is queued or if it was never claimed)."""
        with self._read() as conn:
            self._get(conn, job_id)
            return conn.execute(sa.select(jobs.c.owner).where(jobs.c.id == job_id)).scalar()

    def put_artifact(self, job_id: str, name: str, data: bytes) -> None:
        if not name or len(name) > 200:
            raise JobError(f"artifact name must have 1 to 200 characters, not {name!r}")
        if not isinstance(data, bytes | bytearray | memoryview):
            raise JobError(f"artifact {name!r}: bytes are stored, not {type(data).__name__}")
        values = {"job_id": job_id, "name": name, "dtype": BYTES,
                  "shape": json.dumps([len(data)]), "data": artifact_blob(bytes(data)),
                  "created_at": time.time()}
        with self._write() as conn:
            self._get(conn, job_id)
            upsert(conn, artifacts, values)

    def get_artifact(self, job_id: str, name: str) -> bytes:
        with self._read() as conn:
            self._get(conn, job_id)
            row = conn.execute(sa.select(artifacts.c.dtype, artifacts.c.data).where(
                artifacts.c.job_id == job_id, artifacts.c.name == name)).first()
        if row is None:
            raise UnknownArtifactError(job_id, name)
        return artifact_bytes(job_id, name, str(row[0]), bytes(row[1]))

    def artifact_names(self, job_id: str) -> builtins.list[str]:
        """The job's artifact names, sorted."""
        with self._read() as conn:
            self._get(conn, job_id)
            return list(conn.execute(sa.select(artifacts.c.name).where(
                artifacts.c.job_id == job_id).order_by(artifacts.c.name)).scalars())


def _float(value: Any) -> float | None:
    return None if value is None else float(value)
