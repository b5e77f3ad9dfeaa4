"""Fixtures of the HTTP tests: real ``msk serve`` processes on SQLite and PostgreSQL."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

from tests.api.server import Server, serving
from tests.postgres import Postgres

POSTGRES = Postgres(f"msk_api_test_{os.getpid()}")


@pytest.fixture(scope="session", params=["sqlite", "postgresql"])
def server(request: pytest.FixtureRequest,
           tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """One embedded server per database for the whole session."""
    with serving(request.param, tmp_path_factory.mktemp(f"serve-{request.param}"),
                 POSTGRES) as srv:
        yield srv
