"""The live Celery workers and how busy they are, for ``GET /workers`` in distributed mode."""

from __future__ import annotations

import threading
import time
from typing import Any

from celery import Celery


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
            found = []
            for name in sorted(stats):
                s = stats[name]
                pool = s.get("pool", {}) if isinstance(s, dict) else {}
                concurrency = int(pool.get("max-concurrency") or 1)
                busy_tasks = len(active.get(name) or [])
                total = s.get("total", {}) if isinstance(s, dict) else {}
                found.append({
                    "name": name, "kind": "celery", "concurrency": concurrency,
                    "threads": int(_threads(s) or 1), "active_tasks": busy_tasks,
                    "busy": min(1.0, busy_tasks / concurrency),
                    "processed": int(sum(total.values())) if isinstance(total, dict) else None,
                })
            self._cached, self._at = found, time.monotonic()
            return found


def _threads(stats: dict[str, Any]) -> int | None:
    """Simulation threads per process, if the worker reported them (``msk_threads``)."""
    value = stats.get("msk_threads") if isinstance(stats, dict) else None
    return int(value) if isinstance(value, int | float) else None
