"""Distributed evaluation across hosts: the broker and two workers each in a
network namespace of their own (made by the test, on a private link of its
own; tests/worker/netns.py), the coordinator (this process) in the root
namespace. Worker 1's link is cut while it works on a message in the middle of
an iteration; the solve completes anyway, with the local solve's iterates bit
for bit. Skipped with the reason where namespaces cannot be made.
"""

from __future__ import annotations

import os
import shutil
import sys
import time
import uuid
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from msk_services.evaluators import LocalEvaluator
from msk_services.solve import solve
from msk_services.spec import OptimizerSpec, ProblemSpec
from msk_services.sqp import SQPState
from msk_worker.celery_app import create_app
from msk_worker.evaluator import CeleryEvaluator
from msk_worker.settings import WorkerSettings
from tests.worker.harness import MidIterationTrigger, broker_reachable
from tests.worker.netns import PrivateLink

SPEC = ProblemSpec(name="xhost", nodes=2, node_spacing_s=0.08, time_limit_s=0.45,
                   optimizer=OptimizerSpec(max_iterations=1))


@pytest.fixture
def link() -> Iterator[PrivateLink]:
    if shutil.which("redis-server") is None:
        pytest.skip("no redis-server binary here to run the broker host")
    made = PrivateLink.make(workers=2)
    try:
        yield made
    finally:
        made.close()


def test_a_worker_host_cut_off_mid_iteration_costs_time_not_correctness(
        link: PrivateLink, tmp_path: Path) -> None:
    t_start = time.monotonic()
    tag = f"msk-xhost-{uuid.uuid4().hex[:8]}"
    url = f"redis://{link.broker_addr}:6379/0"
    settings = WorkerSettings(broker_url=url, queue=tag, namespace=tag)
    link.popen(link.broker_ns, [str(shutil.which("redis-server")), "--bind", link.broker_addr,
                                "--port", "6379", "--save", "", "--appendonly", "no",
                                "--daemonize", "no",
                                # reached from other hosts without a password: bound to
                                # the test link only
                                "--protected-mode", "no"], log=tmp_path / "redis.log")
    deadline = time.monotonic() + 15
    while not broker_reachable(url):
        assert time.monotonic() < deadline, (
            f"redis-server in {link.broker_ns} not reachable at {url}: "
            + (tmp_path / "redis.log").read_text()[-2000:])
        time.sleep(0.05)
    msk = str(Path(sys.executable).parent / "msk")
    # this run's settings only: nothing of an MSK_* environment the tests run in
    env = {**{k: v for k, v in os.environ.items() if not k.startswith("MSK_")},
           "PYTHONUNBUFFERED": "1", **settings.to_env()}
    names = [f"{tag}-w{i + 1}@xhost" for i in range(2)]
    logs = [tmp_path / f"worker-{i + 1}.log" for i in range(2)]
    workers = [link.popen(ns, [msk, "worker", "--broker", url, "--concurrency", "1",
                               "--threads", "1", "--hostname", name, "--loglevel", "INFO"],
                          env=env, log=log)
               for ns, name, log in zip(link.worker_ns, names, logs, strict=True)]
    app = create_app(settings)
    try:
        deadline = time.monotonic() + 60
        while True:
            replies = app.control.ping(destination=names, timeout=0.5) or []
            if set(names) <= {n for r in replies for n in r}:
                break
            for w, log in zip(workers, logs, strict=True):
                assert w.poll() is None, log.read_text()[-2000:]
            assert time.monotonic() < deadline, "the workers did not answer in 60 s"
        t_ready = time.monotonic()

        # messages of half a second: a gradient makes 4 (2 a worker) however fast the
        # machine, so worker 1 gets one of the last batch to be cut off in
        ev = CeleryEvaluator(app, workers=2, message_s=0.5, late_factor=2.0, min_late_s=1.0)
        cutter = MidIterationTrigger(logs[0], ev, lambda _task: link.cut(0))
        cutter.start()
        solve(SPEC, ev, tmp_path / "run")
        cutter.stop.set()
        cutter.join(5)
        t_solved = time.monotonic()

        assert cutter.task is not None, "worker 1 never took a message to be cut off in"
        assert cutter.held == 1
        assert ev.stats.resubmitted >= 1
        # cut off, not dead: alive in its namespace, unreachable; worker 2 still answers
        assert workers[0].poll() is None
        replies = app.control.ping(destination=names, timeout=1.0) or []
        assert {n for r in replies for n in r} == {names[1]}
        # the broker still holds the message worker 1 received: its ack never came
        import redis

        client = redis.Redis.from_url(url)
        try:
            unacked = b"".join(v if isinstance(v, bytes) else v.encode()
                               for v in client.hvals(f"{settings.key_prefix}unacked"))
        finally:
            client.close()
        assert cutter.task.encode() in unacked

        local_out = tmp_path / "local"
        lev = LocalEvaluator(2)
        try:
            solve(SPEC, lev, local_out)
        finally:
            lev.close()
        a, b = SQPState.load(tmp_path / "run" / "state"), SQPState.load(local_out / "state")
        assert a.iteration == b.iteration == 1
        assert np.array_equal(a.x, b.x) and a.f == b.f
        assert np.array_equal(a.g, b.g) and np.array_equal(a.B, b.B) and a.radius == b.radius
        print(f"cross-host: workers ready {t_ready - t_start:.1f} s, solve "
              f"{t_solved - t_ready:.1f} s, {ev.stats.resubmitted} resent of "
              f"{ev.stats.messages} messages; cut "
              f"{cutter.task} on {link.worker_ns[0]} (10.201.{link.x}.0/24)")
    finally:
        app.close()
        link.close()
