"""The machine's PostgreSQL for tests: a throwaway database, one schema per test."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import psycopg
import pytest

# The PostgreSQL server the suite runs against (one throwaway database per test run,
# one schema per test in it); without an answer its cases are skipped.
POSTGRES_ADMIN = os.environ.get("MSK_TEST_POSTGRES_URL",
                                "postgresql://root@127.0.0.1:5432/postgres")


class Postgres:
    """Creates database ``database`` on first use and drops it in ``drop``; ``url(tmp)``
    gives a URL with a schema of its own per ``tmp``; without a server, ``url`` skips
    the test saying why."""

    def __init__(self, database: str, admin: str = POSTGRES_ADMIN) -> None:
        self.admin = admin
        self.database = database
        self.created = False
        self.unreachable: str | None = None

    def _admin(self) -> psycopg.Connection:
        return psycopg.connect(self.admin, autocommit=True, connect_timeout=3)

    def url(self, tmp: Path) -> str:
        """A SQLAlchemy URL whose search_path is a schema of its own for ``tmp``."""
        if self.unreachable is None and not self.created:
            try:
                with self._admin() as db:
                    db.execute(f'DROP DATABASE IF EXISTS "{self.database}"')
                    db.execute(f'CREATE DATABASE "{self.database}"')
                self.created = True
            except psycopg.OperationalError as exc:
                self.unreachable = f"PostgreSQL at {self.admin} does not answer: {exc}"
        if self.unreachable is not None:
            pytest.skip(self.unreachable)
        schema = "t_" + hashlib.sha1(str(tmp).encode()).hexdigest()[:16]
        info = psycopg.conninfo.conninfo_to_dict(self.admin)
        info["dbname"] = self.database
        with psycopg.connect(**info, autocommit=True) as db:
            db.execute(f'CREATE SCHEMA IF NOT EXISTS "{schema}"')
        user = info.get("user") or "root"
        host, port = info.get("host") or "127.0.0.1", info.get("port") or 5432
        return (f"postgresql+psycopg://{user}@{host}:{port}/{self.database}"
                f"?options=-csearch_path%3D{schema}")

    def drop(self) -> None:
        if self.created:
            with self._admin() as db:
                db.execute(f'DROP DATABASE IF EXISTS "{self.database}" WITH (FORCE)')
            self.created = False


