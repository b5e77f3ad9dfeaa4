"""A job survives a restart of ``msk serve`` in the middle of its run, killed (SIGKILL)
or stopped (SIGTERM): the restarted server on the same data directory resumes it from
its last iteration, and it ends bit for bit where an uninterrupted run ends."""

from __future__ import annotations

import signal
from pathlib import Path

import pytest

from tests.api.server import Server, events, follow, tiny_spec


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["kill", "term"])
def test_a_job_survives_a_restart_of_the_server(tmp_path: Path, sig: signal.Signals) -> None:
    data = tmp_path / "data"
    first = Server(data).start()
    with first.client() as c:
        job_id = c.post("/jobs", json=tiny_spec(3)).json()["id"]
        for e in events(c, job_id):
            if e.event == "iteration":
                break
    code = first.stop(sig)
    if sig == signal.SIGKILL:
        assert code == -signal.SIGKILL
    else:  # uvicorn shuts down gracefully, then exits by the signal it caught
        assert code in (0, -signal.SIGTERM)
        log = (tmp_path / f"serve-{first.port}.log").read_text()
        assert "resumes on restart" in log

    second = Server(data).start()
    try:
        with second.client() as c:
            job = c.get(f"/jobs/{job_id}").json()
            assert job["status"] in ("running", "iteration_limit")  # resumed at once
            done = follow(c, job_id)
            assert done[-1].data["status"] == "iteration_limit", done[-1].data
            records = c.get(f"/jobs/{job_id}/iterations").json()["items"]
            assert [r["iteration"] for r in records] == [1, 2, 3]

            whole_id = c.post("/jobs", json=tiny_spec(3)).json()["id"]
            follow(c, whole_id)
            resumed = c.get(f"/jobs/{job_id}/iterations/3").json()["iterate"]
            whole = c.get(f"/jobs/{whole_id}/iterations/3").json()["iterate"]
            assert resumed == whole  # bit for bit (JSON floats round-trip exactly)
            r1 = c.get(f"/jobs/{job_id}/result").json()["summary"]
            r2 = c.get(f"/jobs/{whole_id}/result").json()["summary"]
            assert r1["objective"] == r2["objective"]
            assert r1["jump_height_m"] == r2["jump_height_m"]
    finally:
        second.stop()
