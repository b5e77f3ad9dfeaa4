"""A ``JobStore`` on SQLAlchemy 2: SQLite (WAL mode) by default, PostgreSQL by URL.

The ``msk_services.jobs.JobStore`` contract (one suite, tests/services/test_job_store.py,
runs it on both databases): jobs with an ``owner`` and a heartbeat lease, iterations
with their iterates (float64 bytes), and per-job array artifacts (``put_artifact`` /
``get_artifact``), stored as ``np.savez_compressed`` bytes and loaded with
``allow_pickle=False``. The schema
is the Alembic history in ``msk_services/migrations``; opening a store upgrades
the database to its head (docs/decisions/0013-sql-store.md). A row that does not
parse (unknown status, a spec this version refuses, a broken result) reads as an
``invalid`` job with the reason in ``error``; the row itself is left as it is
(docs/decisions/0023-poison-proof-specs.md).
"""

from __future__ import annotations

import builtins
import io
import json
import math
import os
import socket
import time
import uuid
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import sqlalchemy as sa
from alembic import command
from alembic.config import Config
from pydantic import ValidationError
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.engine import Connection, Engine

from msk_services.jobs import Job, JobError, JobStateError, JobStatus, UnknownJobError
from msk_services.spec import ProblemSpec

MIGRATIONS = Path(__file__).with_name("migrations")

# Iteration fields kept as columns (when they are finite floats); everything else,
# and any of these that is not a finite float, is kept in the row's JSON ``extra``.
ITERATION_COLUMNS = ("objective", "jump_height_m", "step_norm", "iteration_s", "sim_s",
                     "optimizer_s")

metadata = sa.MetaData()

jobs = sa.Table(
    "jobs", metadata,
    sa.Column("seq", sa.Integer, primary_key=True, autoincrement=True),
    sa.Column("id", sa.String(32), nullable=False, unique=True),
    sa.Column("name", sa.Text, nullable=False),
    sa.Column("spec", sa.Text, nullable=False),
    sa.Column("status", sa.String(32), nullable=False),
    sa.Column("owner", sa.Text, nullable=True),
    sa.Column("created_at", sa.Float, nullable=False),
    sa.Column("started_at", sa.Float, nullable=True),
    sa.Column("finished_at", sa.Float, nullable=True),
    sa.Column("message", sa.Text, nullable=False, server_default=""),
    sa.Column("error", sa.Text, nullable=True),
    sa.Column("result", sa.Text, nullable=True),
    sa.Column("cancel_requested", sa.Boolean, nullable=False, server_default=sa.false()),
    sa.Column("heartbeat_at", sa.Float, nullable=True),
    sa.Column("updated_at", sa.Float, nullable=True),
    sa.Index("jobs_status", "status", "seq"),
)

iterations = sa.Table(
    "iterations", metadata,
    sa.Column("job_id", sa.String(32), sa.ForeignKey("jobs.id", ondelete="CASCADE"),
              primary_key=True),
    sa.Column("iteration", sa.Integer, primary_key=True),
    *(sa.Column(name, sa.Float, nullable=True) for name in ITERATION_COLUMNS),
    sa.Column("extra", sa.Text, nullable=False),
    sa.Column("iterate", sa.LargeBinary, nullable=True),
)

artifacts = sa.Table(
    "artifacts", metadata,
    sa.Column("job_id", sa.String(32), sa.ForeignKey("jobs.id", ondelete="CASCADE"),
              primary_key=True),
    sa.Column("name", sa.String(200), primary_key=True),
    sa.Column("dtype", sa.String(64), nullable=False),
    sa.Column("shape", sa.Text, nullable=False),
    sa.Column("data", sa.LargeBinary, nullable=False),
    sa.Column("created_at", sa.Float, nullable=False),
)

_JOB_COLUMNS = (jobs.c.id, jobs.c.name, jobs.c.spec, jobs.c.status, jobs.c.created_at,
                jobs.c.started_at, jobs.c.finished_at, jobs.c.message, jobs.c.result,
                jobs.c.cancel_requested, jobs.c.owner, jobs.c.error, jobs.c.heartbeat_at,
                jobs.c.updated_at)
_RESUMABLE = (JobStatus.CANCELLED, JobStatus.FAILED, JobStatus.ITERATION_LIMIT)
_ACTIVE = (JobStatus.QUEUED, JobStatus.RUNNING)
_INT32 = 2**31 - 1  # the iteration column's range on every backend

_ARRAY_KEY = "array"
_MIGRATION_LOCK = 0x6D736B  # pg_advisory_xact_lock key serialising concurrent upgrades


class UnknownArtifactError(JobError):
    """The job has no artifact of this name."""

    def __init__(self, job_id: str, name: str) -> None:
        super().__init__(f"job {job_id!r} has no artifact {name!r}")
        self.job_id = job_id
        self.name = name


def sqlite_url(path: Path | str) -> str:
    """The SQLAlchemy URL of an SQLite file."""
    return f"sqlite:///{Path(path)}"


def database_url(value: str | Path) -> str:
    """``value`` if it is a database URL (has ``://``), else the URL of that SQLite file;
    a ``postgresql://`` URL gets the psycopg 3 driver."""
    text = str(value)
    if "://" not in text:
        return sqlite_url(Path(text))
    if text.startswith(("postgresql://", "postgres://")):
        return "postgresql+psycopg://" + text.split("://", 1)[1]
    return text


def alembic_config(connection: Connection) -> Config:
    """An Alembic ``Config`` that migrates on ``connection`` (no alembic.ini needed)."""
    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS))
    cfg.attributes["connection"] = connection
    return cfg


def _spec_problem(exc: ValidationError) -> str:
    """A short account of why a stored spec does not validate (no input echoed)."""
    errors = exc.errors()
    parts = [f"{'.'.join(str(p) for p in e['loc']) or '(spec)'}: {e['msg']}"
             for e in errors[:3]]
    more = f" (and {len(errors) - 3} more)" if len(errors) > 3 else ""
    return "spec: " + "; ".join(parts) + more


def _time(value: Any, name: str, problems: list[str], *, required: bool = False
          ) -> float | None:
    """A stored timestamp as a finite float (None if missing); problems noted."""
    if value is None and not required:
        return None
    if isinstance(value, int | float) and not isinstance(value, bool) \
            and math.isfinite(value):
        return float(value)
    problems.append(f"{name}: not a finite number")
    return 0.0 if required else None


@lru_cache(maxsize=256)
def _parse_spec(text: str) -> ProblemSpec | str:
    """The spec in ``text``, or why it does not parse (specs are frozen: shared safely;
    a watched job's row is read every poll, its spec parsed once; 256 specs, at most
    ~0.2 MB each with a full initial guess)."""
    try:
        return ProblemSpec.model_validate_json(text)
    except ValidationError as exc:
        return _spec_problem(exc)


def job_from_row(row: Sequence[Any]) -> Job:
    """The ``Job`` of a jobs row (``_JOB_COLUMNS`` order); a row that does not parse
    gives a job with status ``invalid`` and the reasons in ``error``."""
    (jid, name, spec, status, created, started, finished, message, result,
     cancel, owner, error, heartbeat, updated) = row
    problems: list[str] = []
    try:
        state = JobStatus(status)
    except ValueError:
        state = JobStatus.INVALID
        problems.append(f"status {status!r} is not one of {', '.join(JobStatus)}")
    parsed = _parse_spec(spec) if isinstance(spec, str) else "spec: not JSON text"
    if isinstance(parsed, str):
        problems.append(parsed)
    outcome: dict[str, Any] | None = None
    if result is not None:
        try:
            loaded = json.loads(result)
        except (ValueError, RecursionError) as exc:
            problems.append(f"result: not JSON ({type(exc).__name__})")
        else:
            if isinstance(loaded, dict):
                outcome = loaded
            else:
                problems.append("result: not a JSON object")
    times = {"created_at": _time(created, "created_at", problems, required=True),
             "started_at": _time(started, "started_at", problems),
             "finished_at": _time(finished, "finished_at", problems),
             "heartbeat_at": _time(heartbeat, "heartbeat_at", problems),
             "updated_at": _time(updated, "updated_at", problems)}
    if problems:
        state = JobStatus.INVALID
        error = "this job's stored record does not parse: " + "; ".join(problems)
    return Job(id=str(jid), name=str(name), spec=str(spec), status=state,
               created_at=times["created_at"] or 0.0, started_at=times["started_at"],
               finished_at=times["finished_at"], message=str(message or ""),
               result=outcome, cancel_requested=bool(cancel),
               owner=owner if isinstance(owner, str) else None, error=error,
               heartbeat_at=times["heartbeat_at"], updated_at=times["updated_at"],
               parsed_spec=parsed if isinstance(parsed, ProblemSpec) and not problems else None)


def _default_owner() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def _make_engine(url: str, timeout_s: float) -> Engine:
    u = sa.make_url(url)
    if u.get_backend_name() != "sqlite":
        return sa.create_engine(u, pool_pre_ping=True)
    if u.database and u.database != ":memory:":
        Path(u.database).parent.mkdir(parents=True, exist_ok=True)
    engine = sa.create_engine(u, connect_args={"timeout": timeout_s})

    @sa.event.listens_for(engine, "connect")
    def _on_connect(dbapi_connection: Any, _record: Any) -> None:
        # let SQLAlchemy's "begin" event emit BEGIN (the pysqlite driver's own
        # transaction handling would defer it and could not make it IMMEDIATE)
        dbapi_connection.isolation_level = None
        cursor = dbapi_connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA foreign_keys=ON")
        cursor.close()

    @sa.event.listens_for(engine, "begin")
    def _on_begin(conn: Connection) -> None:
        # a write transaction takes the write lock at once, so read-then-write is atomic
        write = conn.get_execution_options().get("msk_write", False)
        conn.exec_driver_sql("BEGIN IMMEDIATE" if write else "BEGIN")

    return engine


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
        self.owner = owner or _default_owner()
        self.engine = _make_engine(url, timeout_s)
        self._postgres = self.engine.dialect.name == "postgresql"
        self.upgrade()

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
        if not _plausible_id(job_id):  # never sent to the database (NUL: PostgreSQL refuses)
            raise UnknownJobError(job_id)
        query = sa.select(*_JOB_COLUMNS).where(jobs.c.id == job_id)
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

    def _upsert(self, conn: Connection, table: sa.Table, values: dict[str, Any]) -> None:
        """Insert ``values``, replacing the row with the same primary key."""
        keys = [c.name for c in table.primary_key.columns]
        update = {k: v for k, v in values.items() if k not in keys}
        if self._postgres:
            pg = postgresql.insert(table).values(values)
            conn.execute(pg.on_conflict_do_update(index_elements=keys, set_=update))
        elif conn.dialect.name == "sqlite":
            lite = sqlite.insert(table).values(values)
            conn.execute(lite.on_conflict_do_update(index_elements=keys, set_=update))
        else:
            conn.execute(sa.delete(table).where(*(table.c[k] == values[k] for k in keys)))
            conn.execute(sa.insert(table).values(values))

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
        query = sa.select(*_JOB_COLUMNS).order_by(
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

    def record_iteration(self, job_id: str, iteration: dict[str, Any],
                         iterate: np.ndarray | None = None) -> None:
        k = iteration.get("iteration")
        if not isinstance(k, int) or isinstance(k, bool):
            raise JobError("an iteration record needs an integer 'iteration'")
        values: dict[str, Any] = {"job_id": job_id, "iteration": k}
        extra: dict[str, Any] = {}
        for key, value in iteration.items():
            if key == "iteration":
                continue
            if key in ITERATION_COLUMNS and type(value) is float and math.isfinite(value):
                values[key] = value
            else:
                extra[key] = value
        for key in ITERATION_COLUMNS:
            values.setdefault(key, None)
        values["extra"] = json.dumps(extra)
        values["iterate"] = (None if iterate is None else
                             np.ascontiguousarray(iterate, dtype="<f8").ravel().tobytes())
        with self._write() as conn:
            self._get(conn, job_id)
            self._upsert(conn, iterations, values)
            now = time.time()
            conn.execute(sa.update(jobs).where(jobs.c.id == job_id).values(
                updated_at=now, heartbeat_at=now))

    def iterations(self, job_id: str, after: int = -1) -> builtins.list[dict[str, Any]]:
        cols = [iterations.c.iteration, *(iterations.c[c] for c in ITERATION_COLUMNS),
                iterations.c.extra]
        after = max(-1, min(int(after), _INT32))
        query = (sa.select(*cols).where(iterations.c.job_id == job_id,
                                        iterations.c.iteration > after)
                 .order_by(iterations.c.iteration))
        with self._read() as conn:
            self._get(conn, job_id)
            rows = conn.execute(query).all()
        records = []
        for row in rows:
            record: dict[str, Any] = {"iteration": row[0]}
            record.update({c: v for c, v in zip(ITERATION_COLUMNS, row[1:-1], strict=True)
                           if v is not None})
            record.update(_extra(row[-1]))
            records.append(record)
        return records

    def iterate(self, job_id: str, iteration: int) -> np.ndarray | None:
        with self._read() as conn:
            self._get(conn, job_id)
            if not 0 <= iteration <= _INT32:
                return None
            data = conn.execute(sa.select(iterations.c.iterate).where(
                iterations.c.job_id == job_id, iterations.c.iteration == iteration)).scalar()
        return None if data is None else np.frombuffer(data, dtype="<f8").copy()

    def request_cancel(self, job_id: str) -> Job:
        with self._write() as conn:
            job = self._get(conn, job_id)
            where = sa.update(jobs).where(jobs.c.id == job_id)
            now = time.time()
            if job.status is JobStatus.QUEUED:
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
            if job.status not in _RESUMABLE:
                raise JobStateError(job_id, f"job {job_id} is {job.status.value}; only a "
                                    "cancelled, failed or iteration-limited job can be "
                                    "resumed")
            values: dict[str, Any] = dict(
                status=JobStatus.QUEUED.value, finished_at=None, cancel_requested=False,
                error=None, result=None, updated_at=time.time(),
                message=f"resumed after {job.status.value}")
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
            if job.status in _ACTIVE:
                raise JobStateError(job_id, f"job {job_id} is {job.status.value}; cancel it "
                                    "first (only a job that is neither queued nor running "
                                    "can be deleted)")
            for table in (iterations, artifacts):
                conn.execute(sa.delete(table).where(table.c.job_id == job_id))
            conn.execute(sa.delete(jobs).where(jobs.c.id == job_id))

    # -- beyond the protocol ---------------------------------------------------------

    def progress(self, job_ids: Sequence[str]) -> dict[str, dict[str, Any]]:
        """Per job (those with iterations): ``iterations_done``, ``last_iteration``,
        ``best_jump_height_m``, ``last_objective``, ``mean_iteration_s``, in two queries."""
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
        out: dict[str, dict[str, Any]] = {}
        with self._read() as conn:
            for jid, n, k, best, mean_s in conn.execute(agg):
                out[jid] = {"iterations_done": int(n), "last_iteration": int(k),
                            "best_jump_height_m": best, "mean_iteration_s": mean_s,
                            "last_objective": None}
            for jid, objective in conn.execute(last):
                out[jid]["last_objective"] = objective
        return out

    def owner_of(self, job_id: str) -> str | None:
        """Who claimed the job (None while it is queued or if it was never claimed)."""
        with self._read() as conn:
            self._get(conn, job_id)
            return conn.execute(sa.select(jobs.c.owner).where(jobs.c.id == job_id)).scalar()

    def put_artifact(self, job_id: str, name: str, array: np.ndarray) -> None:
        """Store ``array`` (numeric, any shape) as the job's artifact ``name``,
        replacing one of the same name."""
        if not name or len(name) > 200:
            raise JobError(f"artifact name must have 1 to 200 characters, not {name!r}")
        a = np.asarray(array)
        if a.dtype.hasobject:
            raise JobError(f"artifact {name!r}: object arrays cannot be stored "
                           "(they would need pickle)")
        buf = io.BytesIO()
        np.savez_compressed(buf, allow_pickle=False, **{_ARRAY_KEY: a})
        values = {"job_id": job_id, "name": name, "dtype": a.dtype.str,
                  "shape": json.dumps(list(a.shape)), "data": buf.getvalue(),
                  "created_at": time.time()}
        with self._write() as conn:
            self._get(conn, job_id)
            self._upsert(conn, artifacts, values)

    def get_artifact(self, job_id: str, name: str) -> np.ndarray:
        """The job's artifact ``name``, loaded without pickle."""
        with self._read() as conn:
            self._get(conn, job_id)
            data = conn.execute(sa.select(artifacts.c.data).where(
                artifacts.c.job_id == job_id, artifacts.c.name == name)).scalar()
        if data is None:
            raise UnknownArtifactError(job_id, name)
        try:
            loaded = np.load(io.BytesIO(data), allow_pickle=False)
            if not isinstance(loaded, np.lib.npyio.NpzFile):
                raise ValueError("not an .npz archive")
            with loaded as npz:
                return np.asarray(npz[_ARRAY_KEY])
        except (ValueError, KeyError, OSError, EOFError) as exc:
            raise JobError(f"artifact {name!r} of job {job_id!r} cannot be loaded "
                           f"without pickle: {exc}") from exc

    def artifact_names(self, job_id: str) -> builtins.list[str]:
        """The job's artifact names, sorted."""
        with self._read() as conn:
            self._get(conn, job_id)
            return list(conn.execute(sa.select(artifacts.c.name).where(
                artifacts.c.job_id == job_id).order_by(artifacts.c.name)).scalars())


def _plausible_id(job_id: object) -> bool:
    """Whether ``job_id`` could name a stored job (the column holds 32 characters)."""
    return isinstance(job_id, str) and 0 < len(job_id) <= 32 and "\x00" not in job_id


def _extra(text: Any) -> dict[str, Any]:
    """The JSON ``extra`` of an iteration row; one that does not parse says so."""
    try:
        loaded = json.loads(text)
    except (TypeError, ValueError, RecursionError):
        return {"invalid": "this iteration's stored record does not parse"}
    return loaded if isinstance(loaded, dict) else {"invalid": "not a JSON object"}
