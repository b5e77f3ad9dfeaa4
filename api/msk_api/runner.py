"""Embedded mode: the coordinators on threads of the API process (``MSK_MAX_RUNNING`` jobs
at once, ``msk_services.pool``), simulations on this machine's C threads
(``LocalEvaluator``, one per running job). Distributed mode leaves jobs to
``msk coordinator`` and the Celery workers instead."""

from __future__ import annotations

import logging
import socket
import threading
from pathlib import Path

from msk_services.evaluators import LocalEvaluator
from msk_services.pool import CoordinatorPool, PoolSettings, slot_owner
from msk_services.sqlstore import SqlJobStore
from msk_services.studies.store import StudyStore

log = logging.getLogger(__name__)


def embedded_owner(data_dir: Path) -> str:
    """The store owner of an embedded server: the same across restarts of a server on
    this data directory, so a restarted one takes its running job back at once."""
    return f"embedded@{socket.gethostname()}:{Path(data_dir).resolve()}"


class EmbeddedRunner:
    """Runs queued jobs, ``pool.max_running`` at a time, on background threads until
    ``stop``; held study variants are released as their base jobs end."""

    def __init__(self, store: SqlJobStore, runs_dir: Path, *, threads: int | None = None,
                 write_report: bool = True, poll_s: float = 0.5,
                 pool: PoolSettings | None = None) -> None:
        self.evaluator = LocalEvaluator(threads)

        def store_for(k: int) -> SqlJobStore:
            return store if k == 0 else SqlJobStore(store.url, owner=slot_owner(store.owner, k))

        def evaluator_for(k: int) -> LocalEvaluator:
            return self.evaluator if k == 0 else LocalEvaluator(threads)

        self.pool = CoordinatorPool(store_for, evaluator_for, runs_dir, pool or PoolSettings(),
                                    write_report=write_report,
                                    before_claim=StudyStore(store).release_ready)
        self.coordinator = self.pool.coordinators[0]
        self.poll_s = poll_s
        self._thread: threading.Thread | None = None

    @property
    def threads(self) -> int:
        return self.evaluator.workers

    def start(self) -> None:
        self._thread = threading.Thread(target=self._serve, name="msk-embedded-runner",
                                        daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        try:
            self.pool.serve_forever(self.poll_s)
        except Exception:
            log.exception("the embedded runner stopped")

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def stop(self, timeout_s: float = 120.0) -> None:
        """Stop after the iteration in progress (the job stays running in the store and
        resumes when a server starts again on the same data directory)."""
        self.pool.stop()
        if self._thread is not None:
            self._thread.join(timeout_s)
            if self._thread.is_alive():
                log.warning("the runner did not stop within %.0f s", timeout_s)
        self.pool.close()
