"""Distributed evaluation end to end: real Redis, real prefork workers.

A solve fanned out to workers gives the local solve's iterates bit for bit
(through ``msk worker`` and ``msk solve --broker`` on a micro problem; and on
the 4-node problem with a worker killed in the middle of an iteration); keys
stay in their namespace; the benchmark prints what it measured.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from msk_cli.main import main
from msk_services.evaluators import Batch, LocalEvaluator, SerialEvaluator, problem_for
from msk_services.solve import solve
from msk_services.spec import ProblemSpec
from msk_services.sqp import SQPState
from msk_worker.celery_app import create_app
from msk_worker.evaluator import CeleryEvaluator
from msk_worker.local import purge_namespace
from tests.worker.harness import (
    BROKER,
    BrokerOutage,
    Cluster,
    MidIterationTrigger,
    PrivateRedis,
    fresh_settings,
    require_broker,
)


@pytest.fixture(scope="module")
def local_run(tiny_solve_spec: ProblemSpec, tmp_path_factory: pytest.TempPathFactory
              ) -> SQPState:
    """The reference: the same solve on local threads."""
    require_broker()
    out = tmp_path_factory.mktemp("local")
    ev = LocalEvaluator(2)
    solve(tiny_solve_spec, ev, out)
    ev.close()
    return SQPState.load(out / "state")


def _same_iterates(a: SQPState, b: SQPState) -> None:
    assert a.iteration == b.iteration == 1
    assert np.array_equal(a.x, b.x) and a.f == b.f
    assert np.array_equal(a.g, b.g) and np.array_equal(a.B, b.B) and a.radius == b.radius


def test_msk_solve_over_celery_equals_the_local_solve_bit_for_bit(
        micro_spec: ProblemSpec, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    """``msk worker`` (one worker, a prefork pool of two processes) serves
    ``msk solve --broker``; the run directory holds the local run's state."""
    require_broker()
    solve(micro_spec, LocalEvaluator(2), tmp_path / "local")
    local = SQPState.load(tmp_path / "local" / "state")
    settings = fresh_settings()
    env = {**os.environ, **settings.to_env(), "PYTHONUNBUFFERED": "1"}
    name = f"{settings.queue}@localhost"
    with (tmp_path / "worker.log").open("wb") as log:
        proc = subprocess.Popen(
            [sys.executable, "-m", "msk_cli.main", "worker", "--concurrency", "2",
             "--threads", "1", "--hostname", name, "--loglevel", "INFO"],
            env=env, stdout=log, stderr=subprocess.STDOUT, process_group=0)
    app = create_app(settings)
    try:
        deadline = time.monotonic() + 60
        while not app.control.ping(destination=[name], timeout=0.5):
            assert proc.poll() is None, (tmp_path / "worker.log").read_text()[-2000:]
            assert time.monotonic() < deadline, "msk worker did not come up in 60 s"
        spec_file = tmp_path / "spec.json"
        spec_file.write_text(micro_spec.model_dump_json())
        monkeypatch.setenv("MSK_QUEUE", settings.queue)
        monkeypatch.setenv("MSK_NAMESPACE", settings.namespace)
        capsys.readouterr()
        rc = main(["solve", str(spec_file), "--out", str(tmp_path / "run"), "--broker", BROKER,
                   "--quiet", "--json"])
        assert rc == 0
        summary = json.loads(capsys.readouterr().out)
        assert summary["iterations"] == 1
        _same_iterates(SQPState.load(tmp_path / "run" / "state"), local)
        assert summary["objective"] == -local.f
        received = re.findall(r"evaluate_batch\[[^\]]+\] received",
                              (tmp_path / "worker.log").read_text())
        assert len(received) >= 4  # the nominals and the gradients went through the worker
    finally:
        os.killpg(proc.pid, 15)
        proc.wait(20)
        app.close()
        purge_namespace(settings)


def test_a_worker_killed_mid_iteration_costs_time_not_correctness(
        tiny_solve_spec: ProblemSpec, local_run: SQPState, tmp_path: Path) -> None:
    cluster = Cluster(2, log_dir=tmp_path)
    try:
        # messages of a quarter second: the last gradient (about 2.6 s of work on this
        # host) makes 4, so worker 0 takes one however fast the machine; with the
        # default 2 s a fast host sent one message, to either worker
        ev = cluster.evaluator(message_s=0.25, late_factor=2.0, min_late_s=1.0)
        log = cluster.workers.log(0)
        assert log is not None
        killer = MidIterationTrigger(log, ev, lambda _task: cluster.workers.kill(0), after_s=0.1)
        killer.start()
        solve(tiny_solve_spec, ev, tmp_path / "run")
        killer.stop.set()
        killer.join(5)
        assert killer.task is not None, "worker 0 never took a message to be killed in"
        assert cluster.workers.procs[0].poll() is not None  # it is dead
        log = (tmp_path / "worker-0.log").read_text()
        assert f"[{killer.task}] succeeded" not in log  # it died with the message
        assert killer.held == 1  # and with that one only: one message a process at a time
        assert ev.stats.resubmitted >= 1
        _same_iterates(SQPState.load(tmp_path / "run" / "state"), local_run)
    finally:
        cluster.close()


def test_messages_and_results_stay_in_their_namespace(tiny_solve_spec: ProblemSpec) -> None:
    """Two deployments on one Redis, with the same queue name: a message sent in
    one namespace is queued under its prefix only (no worker: nothing runs)."""
    import redis

    require_broker()
    a = fresh_settings()
    b = fresh_settings(queue=a.queue)
    client = redis.Redis.from_url(BROKER)
    app = create_app(a)
    try:
        ev = CeleryEvaluator(app, workers=1, timeout_s=0.3, first_late_s=10.0)
        x = problem_for(tiny_solve_spec).initial_guess(tiny_solve_spec.initial_guess)[None, :]
        with pytest.raises(Exception, match="no result"):
            ev.evaluate(tiny_solve_spec, Batch(x))
        assert client.llen(f"{a.namespace}:{a.queue}") == 1
        assert client.llen(a.queue) == 0 and client.llen(f"{b.namespace}:{a.queue}") == 0
        assert not list(client.scan_iter(match=f"{b.namespace}:*"))
    finally:
        app.close()
        assert purge_namespace(a) >= 1
        client.close()


def test_a_broker_restart_mid_batch_costs_time_not_correctness(
        tiny_solve_spec: ProblemSpec, tmp_path: Path) -> None:
    """Redis is killed while the workers hold a batch and comes back empty; the
    workers reconnect, the coordinator sends again what was pending, and the
    outcomes are those of a serial run."""
    broker = PrivateRedis()
    try:
        cluster = Cluster(1, log_dir=tmp_path, settings=fresh_settings(broker_url=broker.url))
        try:
            # late after 3 s at least: a worker that lost its broker tries again 2 s
            # later (Celery's first reconnect interval), and is not late for that
            ev = cluster.evaluator(late_factor=1.5, min_late_s=3.0, outage_s=60.0)
            x = problem_for(tiny_solve_spec).initial_guess(tiny_solve_spec.initial_guess)
            ev.evaluate(tiny_solve_spec, Batch(x[None, :]))  # the worker builds the model
            rng = np.random.default_rng(7)
            batch = Batch(np.clip(x + 0.05 * rng.standard_normal((16, x.size)), 0.0, 1.0))
            log = cluster.workers.log(0)
            assert log is not None
            outage = BrokerOutage(log, broker)
            trigger = MidIterationTrigger(log, ev, outage, after_s=0.05, after_batches=1)
            trigger.start()
            got = ev.evaluate(tiny_solve_spec, batch)
            trigger.stop.set()
            trigger.join(10)
            assert trigger.task is not None, "the worker never held a message of the batch"
            assert outage.ended_while_down, "the worker did not finish its message in the outage"
            assert ev.stats.resubmitted >= 1
            ref = SerialEvaluator().evaluate(tiny_solve_spec, batch)
            assert [e.outcome for e in got] == [e.outcome for e in ref]
        finally:
            cluster.close()
    finally:
        broker.close()


def test_msk_bench_distributed_prints_what_it_measured(micro_spec: ProblemSpec, tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]
                                                       ) -> None:
    require_broker()
    spec = micro_spec
    spec_file = tmp_path / "spec.json"
    spec_file.write_text(spec.model_dump_json())
    capsys.readouterr()
    assert main(["bench", "distributed", "--workers", "1", "--spec", str(spec_file),
                 "--rounds", "1", "--broker", BROKER, "--json"]) == 0
    out: dict[str, Any] = json.loads(capsys.readouterr().out)
    assert out["sims_per_iteration"] == spec.n_unknowns + 1  # the nominal and every unknown
    for key in ("local_sims_per_s", "celery_sims_per_s", "efficiency",
                "overhead_s_per_iteration"):
        assert np.isfinite(out[key]), key
    assert out["local_sims_per_s"] > 0 and out["celery_sims_per_s"] > 0
    assert out["efficiency"] == pytest.approx(out["celery_sims_per_s"] / out["local_sims_per_s"])
