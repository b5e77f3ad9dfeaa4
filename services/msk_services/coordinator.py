"""The coordinator: takes queued jobs from a job store and solves them, one at a time.

Each job runs ``msk_services.solve.solve`` in ``run_root/<job id>`` (state saved
there after every iteration); every iteration is recorded in the store with its
iterate; a cancellation request is honoured after the iteration in progress; a
finished job's exports (.mot, .sto, .csv) and 3D replay are stored as artifacts,
so the API needs neither the run directory nor the model. A running job carries a
lease the coordinator renews (``heartbeat``); a job whose coordinator restarted
(same owner) or went quiet for ``lease_s`` is taken over and resumed from its run
directory, bit for bit; a requeued (resumed) job continues from its saved state
(docs/decisions/0012-coordinator.md, 0014-job-api.md).
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from pathlib import Path

from msk_services.evaluators import Evaluator
from msk_services.iteration import Iteration
from msk_services.jobs import Job, JobStore, UnknownJobError
from msk_services.replay import build_replay, store_replay
from msk_services.solve import JumpSolution, solve
from msk_services.sqp import SQPState
from msk_services.status import Status

log = logging.getLogger(__name__)


class Coordinator:
    """Runs the store's jobs on evaluators from ``evaluator_factory`` (made once, on
    first use, and kept: a process builds each model once).

    ``write_report`` also writes report.html with its figures into each finished
    job's run directory (the exports and replay are always stored). The lease is
    renewed every ``heartbeat_s`` while a job runs; ``recover`` takes over running
    jobs of this store's owner and those whose lease is older than ``lease_s``.
    """

    def __init__(self, store: JobStore, evaluator_factory: Callable[[], Evaluator],
                 run_root: Path, *, write_report: bool = True, lease_s: float = 120.0,
                 heartbeat_s: float = 10.0) -> None:
        self.store = store
        self.run_root = Path(run_root)
        self.write_report = write_report
        self.lease_s = lease_s
        self.heartbeat_s = heartbeat_s
        self._factory = evaluator_factory
        self._evaluator: Evaluator | None = None
        self._stop = threading.Event()

    @property
    def evaluator(self) -> Evaluator:
        if self._evaluator is None:
            self._evaluator = self._factory()
        return self._evaluator

    def run_dir(self, job_id: str) -> Path:
        return self.run_root / job_id

    def stop(self) -> None:
        """Stop after the current iteration; a job interrupted so stays running in
        the store and is resumed by the next coordinator's ``recover``."""
        self._stop.set()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    def _resumable(self, job_id: str) -> bool:
        outdir = self.run_dir(job_id)
        return (outdir / "state.npz").exists() and (outdir / "spec.json").exists()

    def recover(self) -> int:
        """Take over and resume the running jobs whose coordinator is gone (this
        owner's after a restart, or any whose lease ran out); returns how many. A job
        without saved state starts again from the beginning."""
        jobs = self.store.claim_stale(self.lease_s)
        for job in jobs:
            if self.stopping:
                break
            resume = self._resumable(job.id)
            if resume:
                self._backfill(job, self.run_dir(job.id))
            log.info("job %s: %s after a restart", job.id, "resuming" if resume else "restarting")
            self._run(job, resume=resume)
        return len(jobs)

    def run_once(self) -> bool:
        """Claim the oldest queued job and run it to the end; False when none was queued.
        A job queued again after it stopped continues from its saved state."""
        if self.stopping:
            return False
        job = self.store.claim_next()
        if job is None:
            return False
        self._run(job, resume=self._resumable(job.id))
        return True

    def close(self) -> None:
        if self._evaluator is not None:
            self._evaluator.close()
            self._evaluator = None

    def _backfill(self, job: Job, outdir: Path) -> None:
        """Record iterations saved in the state but missing from the store (the
        coordinator died between saving the state and recording the iteration)."""
        state = SQPState.load(outdir / "state")
        done = {r.iteration for r in self.store.iterations(job.id)}
        for h in state.history:
            if h.iteration not in done:
                self.store.record_iteration(job.id, h)

    def _heartbeat(self, job_id: str, done: threading.Event) -> None:
        while not done.wait(self.heartbeat_s):
            try:
                self.store.heartbeat(job_id)
            except Exception:  # the next beat, or the iteration record, retries
                log.warning("job %s: heartbeat failed", job_id, exc_info=True)

    def _store_artifacts(self, job_id: str, solution: JumpSolution) -> None:
        """The exports (``export/<file>``, UTF-8 bytes) and the replay."""
        for name, text in solution.exports.items():
            self.store.put_artifact(job_id, f"export/{name}", text.encode("utf-8"))
        arrays, meta = build_replay(solution.model, solution.trajectory,
                                    solution.standing_com_height_m)
        store_replay(lambda n, a: self.store.put_artifact(job_id, n, a), arrays, meta)

    def _run(self, job: Job, *, resume: bool) -> None:
        beating = threading.Event()
        beat = threading.Thread(target=self._heartbeat, args=(job.id, beating), daemon=True,
                                name=f"lease-{job.id}")
        beat.start()
        try:
            self._solve(job, resume=resume)
        except UnknownJobError:  # deleted under us (only possible from an older version)
            log.warning("job %s disappeared from the store while it ran", job.id)
        finally:
            beating.set()
            beat.join()

    def _solve(self, job: Job, *, resume: bool) -> None:
        outdir = self.run_dir(job.id)
        seen = {"iteration": 0, "cancelled": False}

        def on_progress(record: Iteration) -> bool:
            seen["iteration"] = record.iteration
            self.store.record_iteration(job.id, record)
            if self.store.cancel_requested(job.id):
                seen["cancelled"] = True
                return True
            return self.stopping

        try:
            spec = job.problem_spec()
            solution = solve(spec, self.evaluator, outdir, resume=resume,
                             on_progress=on_progress)
            if solution.status is Status.CANCELLED and not seen["cancelled"]:
                log.info("job %s: interrupted at iteration %d by shutdown; it resumes on "
                         "restart", job.id, solution.iterations)
                return
            solution.write(outdir, report=self.write_report)
            self._store_artifacts(job.id, solution)
        except Exception as exc:
            log.exception("job %s failed", job.id)
            self.store.finish(job.id, Status.FAILED, f"{type(exc).__name__}: {exc}")
            return
        status = solution.status
        message = solution.message
        if status is Status.CANCELLED:
            message = f"cancelled at iteration {solution.iterations} by request"
        record = {**solution.summary(), "run_dir": str(outdir), "message": message}
        self.store.finish(job.id, status, message, record)
        log.info("job %s: %s", job.id, message)

