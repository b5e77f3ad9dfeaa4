"""Property-based: schemathesis generates requests from the app's own OpenAPI schema
(valid and invalid bodies, parameters, paths), and each is then poisoned the way
JSON Schema never would: NaN and ±Infinity literals, integers past int64, lone
surrogates and bidirectional controls at a random place in the body or the query,
and odd headers (Last-Event-ID, Authorization, Origin, Sec-Fetch-Site, ...). No
request makes a server error, every answer is strict JSON where it says JSON, and
none breaks its documented schema. The app runs in-process over ASGI on a real
SQLite store, without a runner (submitted jobs stay queued)."""

from __future__ import annotations

import json
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import hypothesis
import pytest
import schemathesis
from fastapi import FastAPI
from hypothesis import strategies as st
from schemathesis.specs.openapi.checks import (
    content_type_conformance,
    response_schema_conformance,
)

from msk_api.app import create_app
from msk_api.settings import ApiSettings
from msk_services.spec import ProblemSpec
from msk_services.sqlstore import SqlJobStore, sqlite_url
from tests.api.poison import POISON, places, put

ROOT = Path(tempfile.mkdtemp(prefix="msk-fuzz-"))
HOST = "testserver"  # what schemathesis's ASGI client puts in Host

QUERY_POISON = [str(2**63), "-9223372036854775809", "NaN", "inf", "-0", "1e400", "0x10",
                "\u0663", "", " 1", "1_000"]
HEADER_VALUES = ["--5", "-1", "9" * 30, "abc", "", "bearer ", "Bearer \x7f", "null",
                 "http://evil.example", "cross-site", "same-origin", "none",
                 f"http://{HOST}", "same-site", "*/*", "gzip, br, zstd, x"]
HEADERS = ["Last-Event-ID", "Authorization", "Origin", "Sec-Fetch-Site", "Accept",
           "Accept-Encoding", "Cookie", "X-Forwarded-For", "Forwarded", "Range"]


def _app(root: Path) -> FastAPI:
    store = SqlJobStore(sqlite_url(root / "fuzz.db"))
    store.submit(ProblemSpec())  # one real job for the paths that take an id
    return create_app(ApiSettings(data_dir=root, max_queued_jobs=10_000,
                                  allowed_hosts=(HOST,)), store)


schema = schemathesis.openapi.from_asgi("/openapi.json", _app(ROOT))
schema.config.generation.update(max_examples=25)


def poison(case: schemathesis.Case, data: st.DataObject) -> None:
    """Put a hostile value somewhere in the case's JSON body or query, and odd headers
    on it (each with some probability, so plain cases remain)."""
    body = case.body
    if isinstance(body, dict | list) and data.draw(st.booleans(), label="poison body"):
        body = json.loads(json.dumps(body))
        at = data.draw(st.sampled_from(list(places(body))), label="at")
        body = put(body, at, data.draw(st.sampled_from(POISON), label="value"))
        case.body = json.dumps(body, allow_nan=True).encode()  # NaN tokens, \ud800 escapes
    if case.query and data.draw(st.booleans(), label="poison query"):
        key = data.draw(st.sampled_from(sorted(case.query)), label="query key")
        case.query = {**case.query, key: data.draw(st.sampled_from(QUERY_POISON))}
    odd = data.draw(st.dictionaries(st.sampled_from(HEADERS), st.sampled_from(HEADER_VALUES),
                                    max_size=3), label="headers")
    case.headers = {**(case.headers or {}), **odd}


def _strict(text: str) -> Any:
    def refuse(token: str) -> Any:
        raise AssertionError(f"{token} in a JSON answer")

    return json.loads(text, parse_constant=refuse)


@schema.exclude(path_regex="/events$").parametrize()
@schema.given(data=st.data())
@hypothesis.settings(deadline=None, suppress_health_check=list(hypothesis.HealthCheck))
def test_no_request_makes_a_server_error(case: schemathesis.Case, data: st.DataObject) -> None:
    poison(case, data)
    response = case.call()
    assert response.status_code < 500, (
        f"{case.method} {case.formatted_path}: {response.status_code} {response.text[:300]}")
    if response.headers.get("content-type", [""])[0].startswith("application/json"):
        _strict(response.text)
    case.validate_response(response, checks=[content_type_conformance,
                                             response_schema_conformance])


@pytest.fixture(scope="module", autouse=True)
def _remove_the_database() -> Iterator[None]:
    yield
    shutil.rmtree(ROOT, ignore_errors=True)
