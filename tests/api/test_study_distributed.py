"""Distributed mode over real HTTP, on SQLite and PostgreSQL: ``msk serve`` with a broker,
two ``msk coordinator`` processes (two jobs at once each, short leases) and two Celery
workers on Redis run a 3-variant study; one coordinator is killed with SIGKILL while it
runs a variant; its jobs are taken over when their leases expire, and every variant
ends equal bit for bit, iterate by iterate, to its run alone on this process's threads."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from msk_services.evaluators import LocalEvaluator
from msk_services.iteration import Iteration as Progress
from msk_services.solve import solve
from msk_services.sqlstore import sqlite_url
from msk_services.studies.spec import StudySpec
from tests.api.server import MSK, Server, tiny_spec
from tests.api.test_studies import study_events
from tests.postgres import Postgres
from tests.worker.harness import Cluster

POSTGRES = Postgres(f"msk_study_dist_{os.getpid()}")
ITERATIONS = 4


def _alone(spec: dict[str, Any]) -> list[np.ndarray]:
    """The iterates of the variant solved alone, here."""
    seen: list[np.ndarray] = []

    def keep(p: Progress) -> bool:
        assert p.iterate is not None
        seen.append(p.iterate)
        return False

    solve(StudySpec.model_validate(spec).expand()[0].spec, LocalEvaluator(2),
          on_progress=keep)
    return seen


def _coordinator(env: dict[str, str], runs: Path, log: Path) -> subprocess.Popen[bytes]:
    with open(log, "wb") as out:
        return subprocess.Popen([MSK, "coordinator", "--runs", str(runs), "--poll", "0.2"],
                                env=env, stdout=out, stderr=out)


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["sqlite", "postgresql"])
def test_a_study_survives_a_coordinator_killed_mid_study(backend: str, tmp_path: Path) -> None:
    url = sqlite_url(tmp_path / "jobs.db") if backend == "sqlite" else POSTGRES.url(tmp_path)
    cluster = Cluster(2, threads=1, log_dir=tmp_path)
    env = {**cluster.settings.to_env(), "MSK_DATABASE_URL": url}
    base_env = {k: v for k, v in os.environ.items() if not k.startswith("MSK_")}
    pool_env = {**base_env, **env, "MSK_MAX_RUNNING": "2", "MSK_LEASE_S": "4",
                "MSK_HEARTBEAT_S": "0.5"}
    server = Server(tmp_path / "data", env=env).start()
    coordinators = [_coordinator(pool_env, tmp_path / "runs", tmp_path / f"coord-{i}.log")
                    for i in range(2)]
    body = {"name": "rise", "base": tiny_spec(ITERATIONS),
            "grid": {"model.tau_rise_s": [0.022, 0.04, 0.06]}}
    try:
        with server.client() as c:
            made = c.post("/studies", json=body)
            assert made.status_code == 201, made.text
            jobs = made.json()["jobs"]
            victim = coordinators[0]
            deadline = time.monotonic() + 300
            while True:  # until the victim runs a variant past its first iteration
                assert time.monotonic() < deadline, "the first coordinator never ran a job"
                mine = [j for j in jobs if f":{victim.pid}" in (c.get(f"/jobs/{j}").json()
                                                                ["owner"] or "")]
                done = {j: c.get(f"/jobs/{j}").json()["iterations_done"] for j in mine}
                if any(0 < n < ITERATIONS for n in done.values()):
                    break
                time.sleep(0.2)
            victim.send_signal(signal.SIGKILL)
            victim.wait(10)
            end = study_events(c, made.json()["id"])[-1]
            assert end.data["status"] == "finished", end.data
            survivor = f":{coordinators[1].pid}"
            for v, rise in zip(end.data["variants"], [0.022, 0.04, 0.06], strict=True):
                job = c.get(f"/jobs/{v['job_id']}").json()
                assert job["status"] == "iteration_limit"
                if v["job_id"] in mine:
                    assert survivor in job["owner"]  # taken over
                alone = _alone({**body, "grid": None,
                                "variants": [{"model.tau_rise_s": rise}]})
                assert len(alone) == ITERATIONS
                for k, x in enumerate(alone, start=1):
                    got = c.get(f"/jobs/{v['job_id']}/iterations/{k}").json()["iterate"]
                    assert np.array_equal(np.asarray(got), x), (v["job_id"], k)
    finally:
        for proc in coordinators:
            if proc.poll() is None:
                proc.terminate()
                proc.wait(60)
        server.stop()
        cluster.close()
        if backend == "postgresql":
            POSTGRES.drop()
