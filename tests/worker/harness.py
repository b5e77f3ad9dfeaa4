"""Real Redis, real worker processes: what the distributed tests (and the
evaluator contract suite) start and tear down.

Every cluster gets a queue and a key namespace of its own (``msk-test-<tag>``),
so tests never see each other's messages, and its keys are deleted at the end.
The broker is ``$MSK_TEST_BROKER_URL`` or the local Redis.
"""

from __future__ import annotations

import os
import re
import subprocess
import threading
import time
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from msk_worker.celery_app import create_app
from msk_worker.evaluator import CeleryEvaluator
from msk_worker.local import LocalWorkers, purge_namespace
from msk_worker.settings import WorkerSettings

BROKER = os.environ.get("MSK_TEST_BROKER_URL", "redis://127.0.0.1:6379/0")


def broker_reachable(url: str = BROKER) -> bool:
    import redis

    try:
        client = redis.Redis.from_url(url, socket_connect_timeout=0.5, socket_timeout=0.5)
        try:
            return bool(client.ping())
        finally:
            client.close()
    except (redis.RedisError, OSError):
        return False


def require_broker() -> None:
    if not broker_reachable():
        pytest.skip(f"no Redis at {BROKER} (start one: redis-server --port 6379, or set "
                    f"MSK_TEST_BROKER_URL); the distributed tests need a real broker")


def fresh_settings(**overrides: Any) -> WorkerSettings:
    tag = f"msk-test-{uuid.uuid4().hex[:8]}"
    return WorkerSettings(**{"broker_url": BROKER, "queue": tag, "namespace": tag, **overrides})


class Cluster:
    """``count`` single-process, single-thread workers on a queue of their own."""

    def __init__(self, count: int, *, log_dir: Path | None = None, threads: int = 1,
                 settings: WorkerSettings | None = None) -> None:
        if settings is None:
            require_broker()
        self.settings = settings or fresh_settings()
        self.app = create_app(self.settings)
        self.workers = LocalWorkers(self.settings, count, threads=threads, log_dir=log_dir)
        self.workers.start()
        try:
            self.workers.wait_ready(self.app)
        except BaseException:
            self.close()
            raise

    def evaluator(self, **options: Any) -> CeleryEvaluator:
        return CeleryEvaluator(self.app, workers=self.workers.count * self.workers.concurrency,
                               **options)

    def close(self) -> None:
        self.workers.stop()
        self.app.close()
        purge_namespace(self.settings)


class PrivateRedis:
    """A redis-server of the test's own on a free port, that the test may kill and
    restart (it keeps nothing on disk, like a restarted broker without persistence)."""

    def __init__(self) -> None:
        import shutil
        import socket

        exe = shutil.which("redis-server")
        if exe is None:
            pytest.skip("no redis-server binary here to run a private broker")
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            self.port = int(s.getsockname()[1])
        self.exe = exe
        self.url = f"redis://127.0.0.1:{self.port}/0"
        self.proc: subprocess.Popen[bytes] | None = None
        self.start()

    def start(self) -> None:
        self.proc = subprocess.Popen([self.exe, "--port", str(self.port), "--bind", "127.0.0.1",
                                      "--save", "", "--appendonly", "no"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 10
        while not broker_reachable(self.url):
            if time.monotonic() > deadline:
                raise TimeoutError(f"private redis-server on port {self.port} did not start")
            time.sleep(0.05)

    def kill(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(10)

    def close(self) -> None:
        self.kill()


class ClusterEvaluator(CeleryEvaluator):
    """A Celery evaluator that brings its workers and takes them down on close()."""

    def __init__(self, count: int = 2) -> None:
        self.cluster = Cluster(count)
        super().__init__(self.cluster.app, workers=count)

    def close(self) -> None:
        super().close()
        self.cluster.close()


def _task_ids(text: str, event: str) -> list[str]:
    return re.findall(rf"evaluate_batch\[([^\]]+)\] {event}", text)


def _read(log: Path) -> str:
    return log.read_text(errors="replace") if log.exists() else ""


class MidIterationTrigger(threading.Thread):
    """Runs ``action(task id)`` once a worker (whose log is ``log``) has been working for
    ``after_s`` on a message sent after the evaluator's first ``after_batches`` batches
    (by default 3: the start nominal, the first gradient and the trial step are in, so
    the message belongs to the iteration's last batch: an event in the middle of an
    iteration). Afterwards ``task`` is that message's id and ``held`` the number of
    messages the worker had received and not finished."""

    def __init__(self, log: Path, ev: CeleryEvaluator, action: Callable[[str], None],
                 after_s: float = 0.3, after_batches: int = 3) -> None:
        super().__init__(daemon=True)
        self.log, self.ev, self.action, self.after_s = log, ev, action, after_s
        self.after_batches = after_batches
        self.task: str | None = None
        self.held = 0
        self.stop = threading.Event()

    def run(self) -> None:
        seen: dict[str, float] = {}
        while not self.stop.wait(0.02):
            if self.ev.stats.batches < self.after_batches:
                continue
            text = _read(self.log)
            done = set(_task_ids(text, "succeeded"))
            now = time.monotonic()
            held = [t for t in _task_ids(text, "received") if t not in done]
            for tid in held:
                seen.setdefault(tid, now)
                if now - seen[tid] >= self.after_s:
                    self.action(tid)
                    self.task, self.held = tid, len(held)
                    return


class BrokerOutage:
    """A :class:`MidIterationTrigger` action: kills ``broker``, keeps it down until the
    worker's log (``log``) says what became of the held message (Celery abandons a
    message whose acknowledgement the lost connection makes impossible), and starts it
    again, empty. Events, not sleeps: the outage falls inside the message on a fast
    machine and a slow one alike (a fixed 0.5 s let a 0.49 s message finish first).
    ``ended_while_down``: whether that message's fate was logged before the restart."""

    def __init__(self, log: Path, broker: PrivateRedis, timeout_s: float = 60.0) -> None:
        self.log, self.broker, self.timeout_s = log, broker, timeout_s
        self.ended_while_down = False

    def __call__(self, task: str) -> None:
        self.broker.kill()
        deadline = time.monotonic() + self.timeout_s
        while time.monotonic() < deadline and not self.ended_while_down:
            lines = [ln for ln in _read(self.log).splitlines() if f"[{task}]" in ln]
            self.ended_while_down = any("received" not in ln for ln in lines)
            time.sleep(0.02)
        self.broker.start()
