"""Property: for every generated spec, POST /jobs and then GET of the list and of the
job never answer 5xx, every answer is strict JSON, and a spec the server stored
reads back exactly as it answered it, never as ``invalid``. Specs are drawn near the
valid ranges, with NaN, ±Infinity, integers past int64, coercible strings, lone
surrogates and bidirectional controls mixed in, and some poisoned again at a random
place. Real ``msk serve`` processes over HTTP, on SQLite and PostgreSQL, in
distributed mode with no coordinator, so stored jobs wait in the queue and cost no
simulation."""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import hypothesis
import pytest
from hypothesis import strategies as st

from msk_services.spec import ProblemSpec
from tests.api.poison import POISON, places, put
from tests.api.server import Server, serving, strict_json
from tests.postgres import Postgres
from tests.worker.harness import BROKER

POSTGRES = Postgres(f"msk_property_test_{os.getpid()}")

anything = st.sampled_from(POISON)
numbers = st.one_of(st.floats(), st.integers(-(2**70), 2**70), anything)


def near(low: float, high: float) -> st.SearchStrategy[Any]:
    """Mostly values in [low, high], sometimes any number or a poison."""
    return st.one_of(st.floats(low, high), st.floats(low, high), numbers)


def count(low: int, high: int) -> st.SearchStrategy[Any]:
    return st.one_of(st.integers(low, high), st.integers(low, high), numbers)


names = st.one_of(st.text(max_size=40), st.sampled_from(["ok", "a\u202eb", "nul\x00"]))
model = st.fixed_dictionaries({}, optional={
    "tau_rise_s": near(0.0, 1.1), "tau_fall_s": near(0.0, 2.1),
    "timestep_s": near(1e-6, 6e-4), "ligaments": st.one_of(st.booleans(), anything),
    "strength_scale": st.dictionaries(st.sampled_from(["VAS", "GMAX", "SOL", "BICEPS"]),
                                      near(0.0, 11.0), max_size=3),
    "ground": st.dictionaries(st.sampled_from(["mu", "kh", "a", "stiffness"]),
                              near(0.0, 10.0), max_size=3),
    "mtp_stiffness_nm_per_rad": near(0.0, 6000.0), "force_length_width": near(0.1, 2.5),
    "toe_spring_offset_m": near(0.0, 0.15)})
optimizer = st.fixed_dictionaries({}, optional={
    "max_iterations": count(0, 3000), "gtol": near(0.0, 2.0), "ftol": near(0.0, 2.0),
    "xtol": near(0.0, 2.0), "fd_step": near(0.0, 0.3), "fd_min_step": near(0.0, 0.3),
    "trust_radius": near(0.0, 1.2), "max_trust_radius": near(0.0, 1.2),
    "qp_solver": st.sampled_from(["daqp", "osqp", "cplex"])})
constraint = st.fixed_dictionaries(
    {"quantity": st.sampled_from(["liftoff_time_s", "peak_vgrf_n", "penalty", "height"])},
    optional={"lower": near(0.0, 3.5), "upper": near(0.0, 3.5)})
initial_guess = st.fixed_dictionaries(
    {"kind": st.sampled_from(["extensor_ramp", "equilibrium", "constant", "values"])},
    optional={"value": near(0.0, 1.0), "perturbation": near(0.0, 0.6),
              "seed": count(0, 2**33),
              "values": st.lists(st.lists(near(0.0, 1.0), min_size=27, max_size=27),
                                 min_size=2, max_size=3)})
specs = st.fixed_dictionaries({}, optional={
    "name": names, "nodes": count(1, 70), "node_spacing_s": near(0.0, 0.25),
    "symmetric": st.one_of(st.booleans(), anything), "time_limit_s": near(0.0, 3.2),
    "penalty_weight": near(0.0, 1.1), "model": model, "optimizer": optimizer,
    "initial_guess": initial_guess, "constraints": st.lists(constraint, max_size=3)})


@st.composite
def bodies(draw: st.DrawFn) -> bytes:
    """A spec as JSON bytes, NaN tokens and escaped surrogates included."""
    spec: Any = draw(specs)
    if draw(st.booleans()):
        spec = put(spec, draw(st.sampled_from(list(places(spec)))), draw(anything))
    return json.dumps(spec, allow_nan=True).encode()


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def queue_only(request: pytest.FixtureRequest,
               tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """``msk serve`` with a broker URL and no coordinator: jobs are stored, never run."""
    root: Path = tmp_path_factory.mktemp(f"property-{request.param}")
    env = {"MSK_BROKER_URL": BROKER, "MSK_MAX_QUEUED_JOBS": "1000000"}
    with serving(request.param, root, POSTGRES, env) as srv:
        yield srv


def _check(c: httpx.Client, body: bytes) -> int:
    """POST then GET, checked; returns the POST's status."""
    r = c.post("/jobs", content=body, headers={"content-type": "application/json"})
    assert r.status_code < 500, r.text
    assert r.status_code in (201, 422), r.text
    answer = strict_json(r)
    for params in ({"limit": 5}, {"status": "queued", "limit": 5}, {"status": "invalid"}):
        listed = c.get("/jobs", params=params)
        assert listed.status_code == 200, listed.text
        strict_json(listed)
    if r.status_code == 201:
        job = c.get(f"/jobs/{answer['id']}")
        assert job.status_code == 200, job.text
        stored = strict_json(job)
        assert stored["status"] == "queued" and stored["spec"] == answer["spec"]
        assert ProblemSpec.model_validate(stored["spec"]).model_dump(mode="json") == \
            stored["spec"]
    else:
        assert all(e["loc"][0] == "body" for e in answer["detail"]), answer
    return r.status_code


def test_no_generated_spec_makes_a_server_error(queue_only: Server) -> None:
    answers: list[int] = []
    with queue_only.client() as c:
        @hypothesis.given(body=bodies())
        @hypothesis.settings(max_examples=150, deadline=None, database=None,
                             suppress_health_check=list(hypothesis.HealthCheck))
        def check(body: bytes) -> None:
            answers.append(_check(c, body))

        check()
        # both kinds were tried: the strategy reaches valid specs as well as refused ones
        assert answers.count(201) >= 5 and answers.count(422) >= 50, answers
        page = c.get("/jobs", params={"limit": 500}).json()
        assert page["total"] == answers.count(201)
        assert {j["status"] for j in page["items"]} == {"queued"}  # valid once, valid forever
        assert c.get("/jobs", params={"status": "invalid"}).json()["total"] == 0
