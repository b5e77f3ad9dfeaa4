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


class MidIterationTrigger(threading.Thread):
    """Runs ``action`` once a worker (whose log is ``log``) has been working for
    ``after_s`` on a message of the iteration's last batch (the start nominal, the
    first gradient and the trial step are in): an event in the middle of an
    iteration. Afterwards ``task`` is that message's id and ``held`` the number of
    messages the worker had received and not finished."""

    def __init__(self, log: Path, ev: CeleryEvaluator, action: Callable[[], None],
                 after_s: float = 0.3) -> None:
        super().__init__(daemon=True)
        self.log, self.ev, self.action, self.after_s = log, ev, action, after_s
        self.task: str | None = None
        self.held = 0
        self.stop = threading.Event()

    def run(self) -> None:
        seen: dict[str, float] = {}
        while not self.stop.wait(0.02):
            if self.ev.stats.batches < 3:
                continue
            text = self.log.read_text(errors="replace") if self.log.exists() else ""
            done = set(re.findall(r"evaluate_batch\[([^\]]+)\] succeeded", text))
            now = time.monotonic()
            held = [t for t in re.findall(r"evaluate_batch\[([^\]]+)\] received", text)
                    if t not in done]
            for tid in held:
                seen.setdefault(tid, now)
                if now - seen[tid] >= self.after_s:
                    self.action()
                    self.task, self.held = tid, len(held)
                    return


def _task_ids(text: str, event: str) -> list[str]:
    return re.findall(rf"evaluate_batch\[([^\]]+)\] {event}", text)


class BrokerOutage(threading.Thread):
    """Kills ``broker`` once the worker whose log is ``log`` has held a message
    received after this thread started for ``after_s``, keeps it down until the
    worker's log says what became of that message (Celery abandons a message whose
    acknowledgement the lost connection makes impossible), and starts it again,
    empty. Events, not sleeps: the outage falls inside the message on a fast machine
    and a slow one alike (a fixed 0.5 s let a 0.49 s message finish first). Afterwards
    ``task`` is that message's id and ``ended_while_down`` whether its fate was logged
    before the restart."""

    def __init__(self, log: Path, broker: PrivateRedis, after_s: float = 0.05,
                 timeout_s: float = 60.0) -> None:
        super().__init__(daemon=True)
        self.log, self.broker, self.after_s, self.timeout_s = log, broker, after_s, timeout_s
        self.before = set(_task_ids(self._text(), "received"))
        self.task: str | None = None
        self.ended_while_down = False

    def _text(self) -> str:
        return self.log.read_text(errors="replace") if self.log.exists() else ""

    def run(self) -> None:
        deadline = time.monotonic() + self.timeout_s
        seen: dict[str, float] = {}
        while self.task is None and time.monotonic() < deadline:
            time.sleep(0.01)
            text = self._text()
            done = set(_task_ids(text, "succeeded"))
            now = time.monotonic()
            for tid in _task_ids(text, "received"):
                if tid in self.before or tid in done:
                    continue
                if now - seen.setdefault(tid, now) >= self.after_s:
                    self.broker.kill()
                    self.task = tid
                    break
        if self.task is None:
            return
        while time.monotonic() < deadline:
            lines = [ln for ln in self._text().splitlines() if f"[{self.task}]" in ln]
            if any("received" not in ln for ln in lines):
                self.ended_while_down = True
                break
            time.sleep(0.02)
        self.broker.start()
