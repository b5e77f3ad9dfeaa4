"""Studies over real HTTP, on SQLite and PostgreSQL: ``msk serve`` (embedded mode, three
jobs at once) takes a 3-variant study, its events carry every variant's iterations, the
study and its comparison answer in the contract's forms, a warm-started study waits for
its base job, and a finished study is deleted with its jobs."""

from __future__ import annotations

import os
from collections.abc import Iterator
from typing import Any

import httpx
import pytest

from tests.api.server import Event, Server, serving, stream_events, strict_json, tiny_spec
from tests.postgres import Postgres

POSTGRES = Postgres(f"msk_study_api_{os.getpid()}")
RISE = [0.022, 0.04, 0.06]


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def study_server(request: pytest.FixtureRequest,
                 tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    with serving(request.param, tmp_path_factory.mktemp(f"study-{request.param}"), POSTGRES,
                 env={"MSK_MAX_RUNNING": "3"}) as srv:
        yield srv


def study_events(client: httpx.Client, study_id: str) -> list[Event]:
    return list(stream_events(client, f"/studies/{study_id}/events", timeout_s=300.0))


def body(**fields: Any) -> dict[str, Any]:
    return {"name": "rise", "base": tiny_spec(2), **fields}


@pytest.mark.slow
def test_a_three_variant_study_runs_through_the_api(study_server: Server) -> None:
    with study_server.client() as c:
        bad = c.post("/studies", json=body(variants=[{"nodes": 3},
                                                     {"model.tau_rise_s": 5.0}]))
        assert bad.status_code == 422
        assert "variant 1" in bad.text and "model.tau_rise_s" in bad.text
        over = c.post("/studies", json=body(variants=[{"optimizer.max_iterations": 5000}]))
        assert over.status_code == 422 and "variant 0" in over.text

        made = c.post("/studies", json=body(grid={"model.tau_rise_s": RISE}))
        assert made.status_code == 201, made.text
        study_id, jobs = made.json()["id"], made.json()["jobs"]
        assert len(jobs) == 3
        assert [c.get(f"/jobs/{j}").json()["status"] in ("queued", "running")
                for j in jobs] == [True] * 3
        seen = study_events(c, study_id)
        assert seen[0].event == "status" and seen[-1].event == "end"
        its = [e.data for e in seen if e.event == "iteration"]
        assert sorted((d["job_id"], d["iteration"]) for d in its) == sorted(
            (j, k) for j in jobs for k in (1, 2))
        assert seen[-1].data["status"] == "finished"

        got = strict_json(c.get(f"/studies/{study_id}"))
        assert {"id", "name", "status", "variants"} <= set(got)
        assert got["id"] == study_id and got["name"] == "rise"
        assert [v["job_id"] for v in got["variants"]] == jobs
        for v, rise in zip(got["variants"], RISE, strict=True):
            assert v["overrides"] == {"model.tau_rise_s": rise}
            assert v["status"] == "iteration_limit"
            assert v["started_at"] < v["finished_at"]
            assert 0.0 < v["jump_height_m"] < 1.0 and 0.0 < v["liftoff_time_s"] < 0.45
            result = c.get(f"/jobs/{v['job_id']}/result").json()["summary"]
            assert v["jump_height_m"] == result["jump_height_m"]
        starts = [v["started_at"] for v in got["variants"]]
        ends = [v["finished_at"] for v in got["variants"]]
        assert max(starts) < min(ends)  # MSK_MAX_RUNNING=3: all three at once

        table = strict_json(c.get(f"/studies/{study_id}/compare"))
        series = table["series"]["model.tau_rise_s"]
        assert series["x"] == RISE and series["job_id"] == jobs
        assert series["jump_height_m"] == [v["jump_height_m"] for v in got["variants"]]
        assert [r["model.tau_rise_s"] for r in table["rows"]] == RISE
        assert study_id in [s["id"] for s in c.get("/studies").json()["items"]]

        assert c.delete(f"/studies/{study_id}").status_code == 204
        assert c.get(f"/studies/{study_id}").status_code == 404
        assert [c.get(f"/jobs/{j}").status_code for j in jobs] == [404] * 3


@pytest.mark.slow
def test_a_warm_study_waits_for_its_base_job_and_cancels_whole(study_server: Server) -> None:
    with study_server.client() as c:
        made = c.post("/studies", json=body(variants=[{"model.tau_rise_s": 0.04}],
                                            warm_start=True)).json()
        assert made["base_job_id"] and len(made["jobs"]) == 1
        first = c.get(f"/studies/{made['id']}").json()
        assert first["variants"][0]["status"] in ("waiting", "queued", "running")
        seen = study_events(c, made["id"])
        positions = {e.data["position"] for e in seen if e.event == "iteration"}
        assert positions == {-1, 0}  # the base job's iterations, then the variant's
        variant = c.get(f"/jobs/{made['jobs'][0]}").json()
        assert variant["status"] == "iteration_limit"
        base_x = c.get(f"/jobs/{made['base_job_id']}/iterations/2").json()["iterate"]
        assert c.get(f"/jobs/{made['jobs'][0]}/iterations/1").status_code == 200
        assert len(base_x) == 54

        running = c.post("/studies", json=body(grid={"model.tau_rise_s": RISE},
                                               base=tiny_spec(50))).json()
        cancelled = c.post(f"/studies/{running['id']}/cancel").json()
        assert cancelled["cancel_requested"] is True
        end = study_events(c, running["id"])[-1]
        assert end.data["status"] == "cancelled"
        assert {v["status"] for v in end.data["variants"]} == {"cancelled"}
        assert c.post("/studies/nosuch/cancel").status_code == 404
        assert c.delete(f"/studies/{running['id']}").status_code == 204


def test_the_study_routes_in_process(tmp_path: Any) -> None:
    """Without a runner (jobs stay queued): creation, errors, cancel, delete, events."""
    from fastapi.testclient import TestClient

    from msk_api.app import create_app
    from msk_api.settings import ApiSettings
    from msk_services.sqlstore import SqlJobStore, sqlite_url

    store = SqlJobStore(sqlite_url(tmp_path / "s.db"))
    app = create_app(ApiSettings(data_dir=tmp_path, max_queued_jobs=4), store)
    with TestClient(app, base_url="http://127.0.0.1") as c:
        made = c.post("/studies", json=body(variants=[{"nodes": 3}, {"nodes": 4}]))
        assert made.status_code == 201
        jobs = made.json()["jobs"]
        assert [c.get(f"/jobs/{j}").json()["n_unknowns"] for j in jobs] == [81, 108]
        warm = c.post("/studies", json=body(variants=[{"nodes": 3}], warm_start="nosuch"))
        assert warm.status_code == 422 and warm.json()["detail"][0]["loc"] == [
            "body", "warm_start"]
        full = c.post("/studies", json=body(grid={"nodes": [3, 4, 5]}))
        assert full.status_code == 429
        assert c.get("/studies/nosuch").status_code == 404
        assert c.get("/studies/nosuch/compare").status_code == 404
        study_id = made.json()["id"]
        assert c.delete(f"/studies/{study_id}").status_code == 409
        cancelled = c.post(f"/studies/{study_id}/cancel").json()
        assert cancelled["status"] == "cancelled"
        assert [v["status"] for v in cancelled["variants"]] == ["cancelled"] * 2
        with c.stream("GET", f"/studies/{study_id}/events") as stream:
            text = "".join(stream.iter_text())
        assert text.index("event: status") < text.index("event: end")
        assert c.delete(f"/studies/{study_id}").status_code == 204
        assert c.get("/studies").json()["total"] == 0
    store.close()
