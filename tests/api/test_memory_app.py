"""The app over the in-memory store, in-process: the status lists, and one iteration
record that reads the same in the store, in ``GET /jobs/{id}/iterations`` and in the
event stream (docs/decisions/0029-one-iteration-record.md)."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from fastapi.testclient import TestClient

from msk_api.app import create_app
from msk_api.schemas import Iteration as IterationSchema
from msk_api.settings import ApiSettings
from msk_services.iteration import NAMES, Iteration
from msk_services.memstore import MemoryJobStore
from msk_services.spec import OptimizerSpec, ProblemSpec
from msk_services.status import Status
from tests.api.server import follow


@pytest.fixture
def store() -> MemoryJobStore:
    return MemoryJobStore(owner="test")


@pytest.fixture
def client(store: MemoryJobStore) -> Iterator[TestClient]:
    app = create_app(ApiSettings(events_poll_s=0.05), store)
    with TestClient(app, base_url="http://127.0.0.1") as c:  # a served host (0024)
        yield c


def _record(k: int) -> Iteration:
    return Iteration(iteration=k, objective=-0.1 * k, f=0.1 * k, decrease=0.01, step_norm=0.2,
                     trust_radius=0.4, rho=0.9, violation=0.0, projected_gradient=1e-3,
                     gradient_s=1.0, wall_s=1.5, max_iterations=2, jump_height_m=0.1 * k,
                     liftoff_time_s=None if k == 1 else 0.33, penalty=math.nan,
                     iteration_s=2.0, sim_s=1.75, optimizer_s=0.25, sims=433,
                     node_start_saving=0.5, iterate=np.full(3, float(k)))


def test_statuses_name_every_status_and_which_resume(client: TestClient) -> None:
    got = client.get("/statuses").json()
    assert got == {"statuses": [s.value for s in Status],
                   "resumable": ["iteration_limit", "cancelled", "failed"],
                   "terminal": ["converged", "stalled", "iteration_limit", "cancelled",
                                "failed", "invalid"]}
    assert all(Status(s).resumable for s in got["resumable"])
    assert {s for s in got["statuses"] if Status(s).terminal} == set(got["terminal"])


def test_the_schema_mirrors_the_record() -> None:
    assert tuple(IterationSchema.model_fields) == NAMES


def test_one_record_reads_the_same_in_store_iterations_and_events(
        client: TestClient, store: MemoryJobStore) -> None:
    spec = ProblemSpec(name="m", nodes=2, optimizer=OptimizerSpec(max_iterations=2))
    job_id = client.post("/jobs", json=spec.model_dump(mode="json")).json()["id"]
    assert store.claim_next() is not None
    for k in (1, 2):
        store.record_iteration(job_id, _record(k))
    store.finish(job_id, Status.ITERATION_LIMIT, "stopped at the iteration limit (2)",
                 {"iterations": 2})
    wanted = [_record(k).to_json() for k in (1, 2)]
    assert wanted[0]["penalty"] is None and wanted[0]["liftoff_time_s"] is None
    assert client.get(f"/jobs/{job_id}/iterations").json()["items"] == wanted
    seen = follow(client, job_id)
    assert [e.event for e in seen] == ["status", "iteration", "iteration", "end"]
    assert [e.data for e in seen if e.event == "iteration"] == wanted
    assert [e.id for e in seen if e.event == "iteration"] == ["1", "2"]
    end = seen[-1].data
    assert end["iterations_done"] == 2 and end["best_jump_height_m"] == pytest.approx(0.2)
    assert end["seconds_per_iteration"] == 2.0 and end["last_objective"] == pytest.approx(-0.2)
    assert client.get(f"/jobs/{job_id}").json()["iterations_done"] == 2
    assert client.get(f"/jobs/{job_id}/iterations/2").json()["iterate"] == [2.0] * 3


def test_only_a_resumable_job_resumes(client: TestClient, store: MemoryJobStore) -> None:
    spec = ProblemSpec(name="r", nodes=2).model_dump(mode="json")
    job_id = client.post("/jobs", json=spec).json()["id"]
    assert client.post(f"/jobs/{job_id}/resume").status_code == 409  # queued
    assert store.claim_next() is not None
    store.finish(job_id, Status.CONVERGED, "converged")
    assert client.post(f"/jobs/{job_id}/resume").status_code == 409
    other = client.post("/jobs", json=spec).json()["id"]
    assert client.post(f"/jobs/{other}/cancel").json()["status"] == "cancelled"
    assert client.post(f"/jobs/{other}/resume").json()["status"] == "queued"
    health = client.get("/health").json()
    assert health["database"] == "memory" and health["jobs"] == {"queued": 1, "running": 0}
