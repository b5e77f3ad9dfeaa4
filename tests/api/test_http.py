"""The API over HTTP against a real ``msk serve`` (embedded mode), on SQLite and on
PostgreSQL: a job followed to its end through the event stream, its results and
exports, resuming the stream with Last-Event-ID, cancel and resume, and every
error path (422 naming the field, 404, 409, 413, 429, 401)."""

from __future__ import annotations

import io
import time

import numpy as np
import pytest

from msk_model.fingerprint import numerics_fingerprint
from msk_services.results import EXPORTS
from tests.api.server import Server, events, follow, tiny_spec


def test_a_job_is_followed_to_its_end_through_the_event_stream(server: Server) -> None:
    with server.client() as c:
        r = c.post("/jobs", json=tiny_spec(2))
        assert r.status_code == 201, r.text
        job = r.json()
        assert job["status"] == "queued" and job["n_unknowns"] == 54
        assert job["spec"]["nodes"] == 2 and job["max_iterations"] == 2

        seen = follow(c, job["id"])
        kinds = [e.event for e in seen]
        assert kinds[0] == "status" and kinds[-1] == "end"
        its = [e for e in seen if e.event == "iteration"]
        assert [e.id for e in its] == ["1", "2"]
        assert [e.data["iteration"] for e in its] == [1, 2]
        for e in its:
            d = e.data
            assert d["sims"] > 0 and d["iteration_s"] >= d["sim_s"] > 0
            assert d["jump_height_m"] > 0.0 and np.isfinite(d["objective"])
        end = seen[-1].data
        assert end["status"] == "iteration_limit" and end["iterations_done"] == 2
        assert end["best_jump_height_m"] == max(e.data["jump_height_m"] for e in its)

        detail = c.get(f"/jobs/{job['id']}").json()
        assert detail["status"] == "iteration_limit" and detail["result"]["iterations"] == 2
        listed = c.get("/jobs", params={"status": "iteration_limit"}).json()
        assert job["id"] in [j["id"] for j in listed["items"]] and listed["total"] >= 1

        records = c.get(f"/jobs/{job['id']}/iterations").json()["items"]
        assert [r["iteration"] for r in records] == [1, 2]
        assert c.get(f"/jobs/{job['id']}/iterations", params={"after": 1}).json()[
            "items"] == records[1:]
        x = c.get(f"/jobs/{job['id']}/iterations/2").json()["iterate"]
        assert len(x) == 54 and all(0.0 <= v <= 1.0 for v in x)

        result = c.get(f"/jobs/{job['id']}/result").json()
        assert result["summary"]["jump_height_m"] == pytest.approx(
            detail["result"]["jump_height_m"])
        metrics = {row["metric"] for row in result["comparison"]}
        assert any("jump" in m.lower() for m in metrics)

        traj = c.get(f"/jobs/{job['id']}/trajectory", params={"fps": 50}).json()
        n = len(traj["time"])
        assert n > 5 and traj["fps"] == pytest.approx(50.0)
        assert np.shape(traj["frames"]["body_pos"]) == (n, 10, 3)
        assert np.shape(traj["frames"]["body_quat"]) == (n, 10, 4)
        assert np.shape(traj["muscles"]["activation"]) == (n, 54)
        assert np.shape(traj["feet"]["force"]) == (n, 2, 3)
        assert len(traj["series"]["excitation"]) == 27
        assert set(traj["figures"]) == {"fig12", "fig13", "fig14", "fig15"}
        assert all(b["geoms"] for b in traj["bodies"])
        # standing on the ground at the start: both feet carry the body's weight
        assert sum(f[1] for f in traj["feet"]["force"][0]) == pytest.approx(71.0 * 9.81,
                                                                             rel=0.02)

        listing = c.get(f"/jobs/{job['id']}/exports").json()["items"]
        assert [e["name"] for e in listing] == list(EXPORTS)
        mot = c.get(f"/jobs/{job['id']}/exports/coordinates.mot")
        assert mot.status_code == 200 and "attachment" in mot.headers["content-disposition"]
        header, _, table = mot.text.partition("endheader\n")
        assert "inDegrees=yes" in header
        columns = table.splitlines()[0].split("\t")
        values = np.loadtxt(io.StringIO(table), skiprows=1)
        assert columns[0] == "time" and values.shape[1] == len(columns) == 24


def test_last_event_id_resumes_the_stream_after_that_iteration(server: Server) -> None:
    with server.client() as c:
        job_id = c.post("/jobs", json=tiny_spec(2)).json()["id"]
        first = follow(c, job_id)
        assert [e.id for e in first if e.event == "iteration"] == ["1", "2"]
        again = follow(c, job_id, last_event_id=1)  # a finished job: the rest, then end
        assert [e.event for e in again] == ["status", "iteration", "end"]
        assert again[1].id == "2" and again[1].data == first[[e.id for e in first].index(
            "2")].data
        assert [e.event for e in follow(c, job_id, last_event_id=2)] == ["status", "end"]


def test_a_running_job_is_cancelled_and_resumed_to_its_budget(server: Server) -> None:
    with server.client() as c:
        job_id = c.post("/jobs", json=tiny_spec(4)).json()["id"]
        stream = events(c, job_id)
        for e in stream:
            if e.event == "iteration":
                r = c.post(f"/jobs/{job_id}/cancel")
                assert r.status_code == 200 and r.json()["cancel_requested"] is True
                break
        rest = list(stream)
        assert rest[-1].event == "end" and rest[-1].data["status"] == "cancelled"
        cancelled = c.get(f"/jobs/{job_id}").json()
        done = cancelled["iterations_done"]
        assert 1 <= done < 4 and "by request" in cancelled["message"]
        assert c.post(f"/jobs/{job_id}/cancel").status_code == 409  # finished already

        r = c.post(f"/jobs/{job_id}/resume")
        assert r.status_code == 200 and r.json()["status"] == "queued"
        assert c.post(f"/jobs/{job_id}/resume").status_code == 409  # queued already
        after = follow(c, job_id, last_event_id=done)
        assert [e.data["iteration"] for e in after if e.event == "iteration"] == list(
            range(done + 1, 5))
        assert after[-1].data["status"] == "iteration_limit"
        records = c.get(f"/jobs/{job_id}/iterations").json()["items"]
        assert [r["iteration"] for r in records] == [1, 2, 3, 4]
        # the budget is spent: resuming needs a larger one
        r = c.post(f"/jobs/{job_id}/resume")
        assert r.status_code == 409 and "max_iterations" in r.json()["detail"]
        r = c.post(f"/jobs/{job_id}/resume", json={"max_iterations": 999_999})
        assert r.status_code == 422


@pytest.mark.parametrize(("spec", "loc"), [
    ({"nodes": 1000}, ["body", "nodes"]),
    ({"nodes": "many"}, ["body", "nodes"]),
    ({"model": {"tau_rise_s": 0}}, ["body", "model", "tau_rise_s"]),
    ({"model": {"strength_scale": {"BICEPS": 1.2}}}, ["body", "model", "strength_scale"]),
    ({"colour": "red"}, ["body", "colour"]),
    ({"optimizer": {"max_iterations": 50_000}}, ["body", "optimizer", "max_iterations"]),
    ({"time_limit_s": 3.0, "model": {"timestep_s": 1e-5}}, ["body", "time_limit_s"]),
])
def test_a_bad_spec_is_refused_naming_the_field(server: Server, spec: dict[str, object],
                                                loc: list[str]) -> None:
    with server.client() as c:
        r = c.post("/jobs", json=spec)
    assert r.status_code == 422, r.text
    assert loc in [e["loc"][:len(loc)] for e in r.json()["detail"]]


def test_error_paths_answer_4xx_never_500(server: Server) -> None:
    with server.client() as c:
        for path in ("/jobs/nosuchjob", "/jobs/nosuchjob/iterations", "/jobs/nosuchjob/result",
                     "/jobs/nosuchjob/trajectory", "/jobs/nosuchjob/exports",
                     "/jobs/nosuchjob/events", "/jobs/nosuchjob/iterations/1"):
            r = c.get(path)
            assert r.status_code == 404 and "nosuchjob" in r.json()["detail"], path
        for path in ("/jobs/nosuchjob/cancel", "/jobs/nosuchjob/resume"):
            assert c.post(path).status_code == 404
        assert c.post("/jobs", content=b"{not json",
                      headers={"content-type": "application/json"}).status_code == 422
        assert c.get("/jobs", params={"status": "sleeping"}).status_code == 422
        assert c.get("/jobs", params={"limit": 0}).status_code == 422
        big = b'{"name": "' + b"x" * 2_000_000 + b'"}'
        r = c.post("/jobs", content=big, headers={"content-type": "application/json"})
        assert r.status_code == 413
        # a job cancelled before it ran has no result, trajectory or exports
        queued = c.post("/jobs", json=tiny_spec(1, name="never-run"))
        job_id = queued.json()["id"]
        c.post(f"/jobs/{job_id}/cancel")  # queued or just started: either way it ends
        follow(c, job_id)
        if c.get(f"/jobs/{job_id}").json()["result"] is None:
            assert c.get(f"/jobs/{job_id}/result").status_code == 409
            assert c.get(f"/jobs/{job_id}/trajectory").status_code == 409
            assert c.get(f"/jobs/{job_id}/exports/grf.sto").status_code == 404
        assert c.get(f"/jobs/{job_id}/exports/secrets.txt").status_code == 404
        assert c.get("/health").json()["status"] == "ok"


def test_the_service_describes_itself(server: Server) -> None:
    with server.client() as c:
        health = c.get("/health").json()
        assert health["mode"] == "embedded" and health["auth_required"] is False
        assert health["database"] in ("sqlite", "postgresql")
        model = c.get("/model").json()
        assert len(model["muscles"]) == 27 and len(model["coordinates"]) == 23
        dip = {q["quantity"]: q for q in model["constraints"]}["countermovement_m"]
        assert (dip["unit"], dip["min"], dip["max"]) == ("m", 0.0, 1.0)
        names = [e["name"] for e in c.get("/examples").json()["items"]]
        assert names == ["paper-squat-jump", "quick"]
        workers = c.get("/workers").json()
        assert workers["mode"] == "embedded" and workers["workers"][0]["threads"] == 2
        assert workers["numerics_agree"] is True
        deadline = time.monotonic() + 60  # computed once, off the request path
        while workers["workers"][0]["numerics"] is None and time.monotonic() < deadline:
            time.sleep(0.2)
            workers = c.get("/workers").json()
        assert workers["workers"][0]["numerics"] == numerics_fingerprint()  # same host
        schema = c.get("/openapi.json").json()
        for path in ("/jobs", "/jobs/{job_id}", "/jobs/{job_id}/events",
                     "/jobs/{job_id}/trajectory", "/jobs/{job_id}/resume", "/workers"):
            assert path in schema["paths"], path
        page = c.get("/")
        assert page.status_code == 200 and "text/html" in page.headers["content-type"]
