"""Several jobs at once: a pool of coordinators, each on a thread of its own, each
holding the leases of the job it runs (docs/decisions/0036-many-jobs-at-once.md).

Slot ``k`` of a pool is a ``Coordinator`` with a job store of its own whose ``owner``
is the pool's owner (slot 0) or ``owner#k``, so the leases of two slots never mix; it
runs one job at a time: first a running job whose lease ran out (or that this slot's
owner held before a restart), then the oldest queued job. ``MSK_MAX_RUNNING`` slots run
that many jobs concurrently; their simulation batches share the evaluator's pool (each
job has at most one batch out at a time, and a FIFO queue serves the batches in the
order they were sent: no job starves). A pool killed outright loses nothing: its jobs
are taken over by a live pool's free slot when their leases expire, and resume from
their run directories bit for bit.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import sqlalchemy as sa

from msk_services.coordinator import Coordinator
from msk_services.evaluators import Evaluator
from msk_services.jobs import Job, JobStatus
from msk_services.sqlstore import SqlJobStore, jobs

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PoolSettings:
    """``max_running`` jobs at once per pool; a lease expires after ``lease_s`` without
    a heartbeat, renewed every ``heartbeat_s`` (and by every recorded iteration)."""

    max_running: int = 1
    lease_s: float = 120.0
    heartbeat_s: float = 10.0

    @classmethod
    def from_env(cls, env: Mapping[str, str] | None = None) -> PoolSettings:
        """From ``MSK_MAX_RUNNING``, ``MSK_LEASE_S``, ``MSK_HEARTBEAT_S`` (unset or empty:
        the defaults); a bad value raises ``ValueError`` naming the variable."""
        e = os.environ if env is None else env
        values: dict[str, Any] = {}
        for name, kind, least in (("max_running", int, 1), ("lease_s", float, 0.1),
                                  ("heartbeat_s", float, 0.05)):
            text = e.get(f"MSK_{name.upper()}", "").strip()
            if not text:
                continue
            try:
                value = kind(text)
            except ValueError:
                raise ValueError(f"MSK_{name.upper()}: not a number: {text!r}") from None
            if not value >= least:
                raise ValueError(f"MSK_{name.upper()} must be at least {least}, got {text}")
            values[name] = value
        settings = cls(**values)
        if settings.heartbeat_s >= settings.lease_s:
            raise ValueError("MSK_HEARTBEAT_S must be below MSK_LEASE_S")
        return settings


def claim_one_stale(store: SqlJobStore, lease_s: float) -> Job | None:
    """Take over the oldest running job that ``store.owner`` held before or whose
    lease ran out (``claim_stale``'s rule, one job at a time); None if there is none."""
    now = time.time()
    stale = sa.or_(jobs.c.owner == store.owner, jobs.c.owner.is_(None),
                   jobs.c.heartbeat_at.is_(None), jobs.c.heartbeat_at < now - lease_s)
    query = (sa.select(jobs.c.id).where(jobs.c.status == JobStatus.RUNNING.value, stale)
             .order_by(jobs.c.seq).limit(1).with_for_update(skip_locked=True))
    with store._write() as conn:
        job_id = conn.execute(query).scalar()
        if job_id is None:
            return None
        conn.execute(sa.update(jobs).where(jobs.c.id == job_id).values(
            owner=store.owner, heartbeat_at=now, updated_at=now))
    job = store.get(job_id)
    return job if job.status is JobStatus.RUNNING else None


class PoolCoordinator(Coordinator):
    """A coordinator that takes over stale jobs one at a time (``take_over_one``) and
    may name run directories its own way (``run_dir_of``)."""

    def __init__(self, store: SqlJobStore, evaluator_factory: Callable[[], Evaluator],
                 run_root: Path, *, run_dir_of: Callable[[str], Path] | None = None,
                 **options: Any) -> None:
        super().__init__(store, evaluator_factory, run_root, **options)
        self.sql_store = store
        self._run_dir_of = run_dir_of

    def run_dir(self, job_id: str) -> Path:
        return self._run_dir_of(job_id) if self._run_dir_of else super().run_dir(job_id)

    def take_over_one(self) -> bool:
        """Resume one stale running job (from its saved state when there is one);
        False when there was none."""
        if self.stopping:
            return False
        job = claim_one_stale(self.sql_store, self.lease_s)
        if job is None:
            return False
        resume = self._resumable(job.id)
        if resume:
            self._backfill(job, self.run_dir(job.id))
        log.info("job %s: taken over by %s (%s)", job.id, self.sql_store.owner,
                 "resuming" if resume else "restarting")
        self._run(job, resume=resume)
        return True


class CoordinatorPool:
    """``settings.max_running`` coordinators on threads. ``store_for(k)`` gives slot
    ``k`` its store (slot k > 0 needs an owner of its own), ``evaluator_for(k)`` its
    evaluator (made on first use); ``before_claim`` runs before each slot looks for a
    job (studies release their held variants there)."""

    def __init__(self, store_for: Callable[[int], SqlJobStore],
                 evaluator_for: Callable[[int], Evaluator], run_root: Path,
                 settings: PoolSettings, *, write_report: bool = True,
                 before_claim: Callable[[], object] | None = None,
                 run_dir_of: Callable[[str], Path] | None = None) -> None:
        self.settings = settings
        self.before_claim = before_claim
        self._stop = threading.Event()
        self.coordinators = [
            PoolCoordinator(store_for(k), _factory(evaluator_for, k), Path(run_root),
                            run_dir_of=run_dir_of, write_report=write_report,
                            lease_s=settings.lease_s, heartbeat_s=settings.heartbeat_s)
            for k in range(settings.max_running)]

    def stop(self) -> None:
        """Every slot stops after its current iteration (the jobs stay running and
        resume when a pool of the same owner starts again, or by lease takeover)."""
        self._stop.set()
        for c in self.coordinators:
            c.stop()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    def step(self, k: int) -> bool:
        """Slot ``k`` runs one job to its end: a stale one, else a queued one; False
        when there was none."""
        c = self.coordinators[k]
        if self.before_claim is not None:
            self.before_claim()
        return c.take_over_one() or c.run_once()

    def _serve_slot(self, k: int, poll_s: float, until: Callable[[], bool] | None) -> None:
        while not self.stopping:
            try:
                if self.step(k):
                    continue
            except Exception:  # the store is down, say: this slot tries again
                log.exception("slot %d: looking for a job failed", k)
            if until is not None and until():
                return
            self._stop.wait(poll_s)

    def serve_forever(self, poll_s: float = 1.0, *, handle_signals: bool = False,
                      until: Callable[[], bool] | None = None) -> None:
        """Run every slot until ``stop()`` (or SIGTERM/SIGINT with ``handle_signals``,
        from the main thread), or until ``until()`` holds when a slot finds no job."""
        previous: dict[int, Any] = {}
        if handle_signals:
            def on_signal(signum: int, frame: Any) -> None:
                if self.stopping:
                    raise KeyboardInterrupt
                log.warning("stopping after the current iterations (signal %d)", signum)
                self.stop()

            for sig in (signal.SIGTERM, signal.SIGINT):
                previous[sig] = signal.signal(sig, on_signal)
        threads = [threading.Thread(target=self._serve_slot, args=(k, poll_s, until),
                                    name=f"msk-slot-{k}", daemon=True)
                   for k in range(len(self.coordinators))]
        try:
            for t in threads:
                t.start()
            while any(t.is_alive() for t in threads):
                for t in threads:
                    t.join(0.2)
        finally:
            for num, handler in previous.items():
                signal.signal(num, handler)

    def close(self) -> None:
        for c in self.coordinators:
            c.close()


def _factory(evaluator_for: Callable[[int], Evaluator], k: int) -> Callable[[], Evaluator]:
    return lambda: evaluator_for(k)


def slot_owner(owner: str, k: int) -> str:
    """The store owner of slot ``k`` of a pool whose owner is ``owner``."""
    return owner if k == 0 else f"{owner}#{k}"
