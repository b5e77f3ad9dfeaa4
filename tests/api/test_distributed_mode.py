"""Distributed mode end to end: ``msk serve`` with a broker only stores and serves,
``msk coordinator`` runs the job, a real Celery worker on Redis simulates; the API
follows the job to its end and ``GET /workers`` shows the live worker."""

from __future__ import annotations

import subprocess
from pathlib import Path

from msk_model.fingerprint import numerics_fingerprint
from msk_services.sqlstore import sqlite_url
from tests.api.server import MSK, Server, follow, tiny_spec
from tests.worker.harness import Cluster


def test_a_job_runs_on_celery_workers_behind_the_api(tmp_path: Path) -> None:
    cluster = Cluster(1, threads=2, log_dir=tmp_path)
    env = {**cluster.settings.to_env(), "MSK_DATABASE_URL": sqlite_url(tmp_path / "jobs.db")}
    server = Server(tmp_path / "data", env=env).start()
    with open(tmp_path / "coordinator.log", "wb") as log:
        coordinator = subprocess.Popen(
            [MSK, "coordinator", "--runs", str(tmp_path / "runs"), "--poll", "0.2"],
            env={**_base_env(), **env}, stdout=log, stderr=log)
    try:
        with server.client() as c:
            health = c.get("/health").json()
            assert health["mode"] == "distributed"
            workers = c.get("/workers").json()
            assert workers["mode"] == "distributed" and workers["error"] is None
            (worker,) = workers["workers"]
            assert worker["kind"] == "celery" and worker["threads"] == 2
            assert worker["numerics"] == numerics_fingerprint() and workers["numerics_agree"]
            assert worker["concurrency"] == 1

            job_id = c.post("/jobs", json=tiny_spec(1)).json()["id"]
            seen = follow(c, job_id)
            assert [e.event for e in seen if e.event == "iteration"] == ["iteration"]
            assert seen[-1].data["status"] == "iteration_limit", seen[-1].data
            assert c.get(f"/jobs/{job_id}").json()["owner"].count(":") == 1  # host:pid
            traj = c.get(f"/jobs/{job_id}/trajectory", params={"fps": 20}).json()
            assert len(traj["frames"]["body_pos"]) > 3
            processed = c.get("/workers").json()["workers"][0]["processed"]
            assert processed is None or processed >= 1
    finally:
        coordinator.terminate()
        coordinator.wait(60)
        server.stop()
        cluster.close()


def _base_env() -> dict[str, str]:
    import os

    return {k: v for k, v in os.environ.items() if not k.startswith("MSK_")}
