"""Property-based: schemathesis generates requests from the app's own OpenAPI schema
(valid and invalid bodies, parameters, paths) and finds no server error and no
response that breaks its documented schema. The app runs in-process over ASGI on a
real SQLite store, without a runner (submitted jobs stay queued)."""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import hypothesis
import pytest
import schemathesis
from fastapi import FastAPI
from schemathesis.specs.openapi.checks import (
    content_type_conformance,
    response_schema_conformance,
)

from msk_api.app import create_app
from msk_api.settings import ApiSettings
from msk_services.spec import ProblemSpec
from msk_services.sqlstore import SqlJobStore, sqlite_url

ROOT = Path(tempfile.mkdtemp(prefix="msk-fuzz-"))


def _app(root: Path) -> FastAPI:
    store = SqlJobStore(sqlite_url(root / "fuzz.db"))
    store.submit(ProblemSpec())  # one real job for the paths that take an id
    return create_app(ApiSettings(data_dir=root, max_queued_jobs=10_000), store)


schema = schemathesis.openapi.from_asgi("/openapi.json", _app(ROOT))
schema.config.generation.update(max_examples=25)


@schema.exclude(path_regex="/events$").parametrize()
@hypothesis.settings(deadline=None, suppress_health_check=list(hypothesis.HealthCheck))
def test_no_request_makes_a_server_error(case: schemathesis.Case) -> None:
    response = case.call()
    assert response.status_code < 500, (
        f"{case.method} {case.formatted_path}: {response.status_code} {response.text[:300]}")
    case.validate_response(response, checks=[content_type_conformance,
                                             response_schema_conformance])


@pytest.fixture(scope="module", autouse=True)
def _remove_the_database() -> Iterator[None]:
    yield
    shutil.rmtree(ROOT, ignore_errors=True)
