"""The SQL job store's schema and connections: the tables (on ``metadata``, which
the Alembic history in ``msk_services/migrations`` builds), database URLs, and the
engine (SQLite in WAL mode, PostgreSQL by URL; docs/decisions/0013-sql-store.md).

Other modules may add tables to ``metadata`` (with a migration of their own);
``msk_services.sqlstore.metadata`` is this same object.
"""

from __future__ import annotations

import os
import socket
from pathlib import Path
from typing import Any

import sqlalchemy as sa
from alembic.config import Config
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.engine import Connection, Engine

from msk_services.settings import database_url, sqlite_url

__all__ = ["JOB_COLUMNS", "MIGRATIONS", "alembic_config", "artifacts", "database_url",
           "default_owner", "iterations", "jobs", "make_engine", "metadata", "sqlite_url",
           "upsert"]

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

JOB_COLUMNS = (jobs.c.id, jobs.c.name, jobs.c.spec, jobs.c.status, jobs.c.created_at,
               jobs.c.started_at, jobs.c.finished_at, jobs.c.message, jobs.c.result,
               jobs.c.cancel_requested, jobs.c.owner, jobs.c.error, jobs.c.heartbeat_at,
               jobs.c.updated_at)
"""The columns ``sqlrows.job_from_row`` reads, in its order."""


def alembic_config(connection: Connection) -> Config:
    """An Alembic ``Config`` that migrates on ``connection`` (no alembic.ini needed)."""
    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS))
    cfg.attributes["connection"] = connection
    return cfg


def default_owner() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def make_engine(url: str, timeout_s: float) -> Engine:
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




def upsert(conn: Connection, table: sa.Table, values: dict[str, Any]) -> None:
    """Insert ``values`` into ``table``, replacing the row with the same primary key."""
    keys = [c.name for c in table.primary_key.columns]
    update = {k: v for k, v in values.items() if k not in keys}
    if conn.dialect.name == "postgresql":
        pg = postgresql.insert(table).values(values)
        conn.execute(pg.on_conflict_do_update(index_elements=keys, set_=update))
    elif conn.dialect.name == "sqlite":
        lite = sqlite.insert(table).values(values)
        conn.execute(lite.on_conflict_do_update(index_elements=keys, set_=update))
    else:
        conn.execute(sa.delete(table).where(*(table.c[k] == values[k] for k in keys)))
        conn.execute(sa.insert(table).values(values))
