"""The live Celery workers and how busy they are, for ``GET /workers`` in distributed mode."""

from __future__ import annotations

import threading
import time
from typing import Any

from celery import Celery

from msk_worker.tasks import THREADS_COMMAND


class CeleryWorkers:
    """Asks the workers (a broadcast, ``timeout_s``) at most every ``cache_s`` seconds,
    so many dashboards polling cost one broadcast."""

    def __init__(self, app: Celery, *, timeout_s: float = 1.0, cache_s: float = 3.0) -> None:
        self.app, self.timeout_s, self.cache_s = app, timeout_s, cache_s
        self._lock = threading.Lock()
        self._at = -float("inf")
        self._cached: list[dict[str, Any]] = []

    def workers(self) -> list[dict[str, Any]]:
        with self._lock:
            if time.monotonic() - self._at < self.cache_s:
                return self._cached
            inspect = self.app.control.inspect(timeout=self.timeout_s)
            stats = inspect.stats() or {}
            active = inspect.active() or {}
            threads: dict[str, Any] = {}
            for reply in self.app.control.broadcast(THREADS_COMMAND, reply=True,
                                                    timeout=self.timeout_s) or []:
                threads.update(reply)
            found = []
            for name in sorted(stats):
                s = stats[name]
                pool = s.get("pool", {}) if isinstance(s, dict) else {}
                concurrency = int(pool.get("max-concurrency") or 1)
                busy_tasks = len(active.get(name) or [])
                total = s.get("total", {}) if isinstance(s, dict) else {}
                found.append({
                    "name": name, "kind": "celery", "concurrency": concurrency,
                    "threads": _threads(threads.get(name)), "active_tasks": busy_tasks,
                    "numerics": _numerics(threads.get(name)),
                    "busy": min(1.0, busy_tasks / concurrency),
                    "processed": int(sum(total.values())) if isinstance(total, dict) else None,
                })
            self._cached, self._at = found, time.monotonic()
            return found


def _threads(reply: Any) -> int:
    """Simulation threads per process from a worker's ``msk_threads`` reply (1 if none)."""
    value = reply.get("threads") if isinstance(reply, dict) else None
    return int(value) if isinstance(value, int | float) and value >= 1 else 1


def _numerics(reply: Any) -> str | None:
    """The worker's numerics fingerprint from its ``msk_threads`` reply (None if none)."""
    value = reply.get("numerics") if isinstance(reply, dict) else None
    return value if isinstance(value, str) and 0 < len(value) <= 64 else None
