"""Worker processes on this machine, for tests and benchmarks: each one a real
``celery -A msk_worker.app worker`` (prefork pool) in its own process group, in
the caller's session (so that with autogrouping the scheduler gives workers and
caller one share, and a benchmark compares like with like)."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path
from types import TracebackType

from celery import Celery

from msk_worker.run import worker_argv
from msk_worker.settings import WorkerSettings


class LocalWorkers:
    """``count`` workers of ``concurrency`` processes on ``threads`` threads each,
    serving ``settings.queue``; logs go to ``log_dir`` (default: discarded)."""

    def __init__(self, settings: WorkerSettings, count: int, *, concurrency: int = 1,
                 threads: int = 1, log_dir: Path | None = None) -> None:
        self.settings = settings
        self.count = count
        self.concurrency = concurrency
        self.threads = threads
        self.log_dir = log_dir
        self.tag = uuid.uuid4().hex[:8]
        self.names = [f"msk-{self.tag}-{i}@localhost" for i in range(count)]
        self.procs: list[subprocess.Popen[bytes]] = []

    def log(self, i: int) -> Path | None:
        return None if self.log_dir is None else self.log_dir / f"worker-{i}.log"

    def start(self) -> LocalWorkers:
        env = {**os.environ, **self.settings.to_env(), "MSK_WORKER_THREADS": str(self.threads),
               "PYTHONUNBUFFERED": "1"}
        for i, name in enumerate(self.names):
            argv = [sys.executable, "-m", "celery", "-A", "msk_worker.app",
                    *worker_argv(self.settings, concurrency=self.concurrency, hostname=name)]
            log = self.log(i)
            if log is None:
                proc = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL,
                                        stderr=subprocess.STDOUT, process_group=0)
            else:
                with open(log, "wb") as out:
                    proc = subprocess.Popen(argv, env=env, stdout=out,
                                            stderr=subprocess.STDOUT, process_group=0)
            self.procs.append(proc)
        return self

    def wait_ready(self, app: Celery, *, timeout_s: float = 60.0,
                   names: list[str] | None = None) -> None:
        """Return once every worker (or ``names``) answers a ping."""
        want = set(names or self.names)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            replies = app.control.ping(destination=sorted(want), timeout=0.5) or []
            if want <= {name for r in replies for name in r}:
                return
            dead = [p.args for p in self.procs if p.poll() is not None]
            if dead:
                raise RuntimeError(f"a worker exited while starting: {dead[0]!r}")
        raise TimeoutError(f"workers not ready after {timeout_s:.0f} s: {sorted(want)}")

    def kill(self, i: int, sig: int = signal.SIGKILL) -> None:
        """Send ``sig`` to worker ``i`` and all its pool processes."""
        p = self.procs[i]
        if p.poll() is None:
            os.killpg(p.pid, sig)
            if sig == signal.SIGKILL:
                p.wait(10)

    def stop(self, *, grace_s: float = 10.0) -> None:
        """Warm shutdown (SIGTERM), then SIGKILL whatever is left after ``grace_s``."""
        for i, p in enumerate(self.procs):
            if p.poll() is None:
                self.kill(i, signal.SIGTERM)
        deadline = time.monotonic() + grace_s
        for p in self.procs:
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.wait(max(0.1, deadline - time.monotonic()))
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.pid, signal.SIGKILL)  # pool children left behind, if any
            if p.poll() is None:
                p.wait(10)

    def __enter__(self) -> LocalWorkers:
        return self.start()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.stop()


def purge_namespace(settings: WorkerSettings) -> int:
    """Delete every broker and result key under ``settings.namespace``; returns
    how many. Refuses settings without a namespace (that would be everyone's)."""
    import redis

    if not settings.namespace:
        raise ValueError("purge_namespace needs settings with a namespace")
    deleted = 0
    for url in {settings.broker_url, settings.backend_url}:
        client = redis.Redis.from_url(url)
        try:
            keys = list(client.scan_iter(match=f"{settings.key_prefix}*", count=1000))
            if keys:
                deleted += int(client.delete(*keys))
        finally:
            client.close()
    return deleted
