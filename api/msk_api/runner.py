"""Embedded mode: the coordinator on a thread of the API process, simulations on this
machine's C threads (``LocalEvaluator``). Distributed mode leaves jobs to
``msk coordinator`` and the Celery workers instead."""

from __future__ import annotations

import logging
import socket
import threading
from pathlib import Path

from msk_services.coordinator import Coordinator
from msk_services.evaluators import LocalEvaluator
from msk_services.jobs import JobStore

log = logging.getLogger(__name__)


def embedded_owner(data_dir: Path) -> str:
    """The store owner of an embedded server: the same across restarts of a server on
    this data directory, so a restarted one takes its running job back at once."""
    return f"embedded@{socket.gethostname()}:{Path(data_dir).resolve()}"


class EmbeddedRunner:
    """Runs queued jobs one at a time in a background thread until ``stop``."""

    def __init__(self, store: JobStore, runs_dir: Path, *, threads: int | None = None,
                 write_report: bool = True, poll_s: float = 0.5) -> None:
        self.evaluator = LocalEvaluator(threads)
        self.coordinator = Coordinator(store, lambda: self.evaluator, runs_dir,
                                       write_report=write_report)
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
            self.coordinator.serve_forever(self.poll_s)
        except Exception:
            log.exception("the embedded runner stopped")

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def stop(self, timeout_s: float = 120.0) -> None:
        """Stop after the iteration in progress (the job stays running in the store and
        resumes when a server starts again on the same data directory)."""
        self.coordinator.stop()
        if self._thread is not None:
            self._thread.join(timeout_s)
            if self._thread.is_alive():
                log.warning("the runner did not stop within %.0f s", timeout_s)
        self.coordinator.close()
