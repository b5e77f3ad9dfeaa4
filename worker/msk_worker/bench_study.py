"""K concurrent jobs on N Celery worker processes started here, measured: how busy the
pool is, jobs per hour, each job's time, and the serial part of an iteration (the pool
idle but for one worker) measured on one job alone; figures printed, never asserted.

Busy fraction: the workers' summed message time (as they measured it) over N times the
makespan (the first job's start to the last one's end). The serial time per iteration
is what a job alone spends outside its gradient batches (the nominal and trial
simulations, the QP, the dispatch); with it the projection to P cores is
``T(P) = serial + gradient_cpu / P`` per iteration, and jobs per hour on P cores are
bounded by the pool, ``3600 P / (iterations * cpu per iteration)``, once at least
``T(P) / (gradient_cpu / P)`` jobs run at once.
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
import time
import uuid
from pathlib import Path
from typing import Any

from msk_services.evaluators import Batch, Evaluation, problem_for
from msk_services.pool import CoordinatorPool, PoolSettings, slot_owner
from msk_services.spec import OptimizerSpec, ProblemSpec
from msk_services.sqlstore import SqlJobStore, sqlite_url
from msk_services.studies.spec import StudySpec
from msk_services.studies.store import StudyStore
from msk_worker.celery_app import create_app
from msk_worker.evaluator import CeleryEvaluator
from msk_worker.local import LocalWorkers, purge_namespace
from msk_worker.settings import WorkerSettings


def quick_spec(iterations: int = 3) -> ProblemSpec:
    """examples/quick.json with ``iterations`` iterations."""
    return ProblemSpec(name="quick", nodes=8, node_spacing_s=0.04,
                       optimizer=OptimizerSpec(max_iterations=iterations))


class TimedEvaluator:
    """A Celery evaluator that keeps, per call, (simulations, wall s, worker s)."""

    def __init__(self, inner: CeleryEvaluator) -> None:
        self.inner = inner
        self.workers = inner.workers
        self.calls: list[tuple[int, float, float]] = []

    def evaluate(self, spec: ProblemSpec, batch: Batch) -> list[Evaluation]:
        before, t = self.inner.stats.worker_s, time.perf_counter()
        out = self.inner.evaluate(spec, batch)
        self.calls.append((len(batch), time.perf_counter() - t,
                           self.inner.stats.worker_s - before))
        return out

    def close(self) -> None:
        self.inner.close()


def _run(spec: ProblemSpec, own: WorkerSettings, workers: int, jobs: int, root: Path
         ) -> tuple[list[dict[str, Any]], list[TimedEvaluator], float]:
    """Solve ``jobs`` variants of ``spec`` (activation rise 22, 24, ... ms) at once."""
    store = SqlJobStore(sqlite_url(root / "bench.db"), owner="bench")
    rises = [round(0.022 + 0.002 * k, 3) for k in range(jobs)]
    study = StudyStore(store).create(StudySpec(name="bench", base=spec,
                                               grid={"model.tau_rise_s": rises}))
    evaluators: list[TimedEvaluator] = []

    def evaluator_for(k: int) -> TimedEvaluator:
        ev = TimedEvaluator(CeleryEvaluator(create_app(own), workers=workers,
                                            shared_by=jobs))
        ev.inner._owns_app = True
        evaluators.append(ev)
        return ev

    pool = CoordinatorPool(
        lambda k: store if k == 0 else SqlJobStore(store.url, owner=slot_owner("bench", k)),
        evaluator_for, root / "runs", PoolSettings(max_running=jobs), write_report=False)
    t0 = time.time()
    try:
        pool.serve_forever(0.02, until=lambda: store.count() == sum(
            store.get(v.job_id).status.terminal for v in study.variants))
    finally:
        pool.close()
    out = []
    for v in study.variants:
        job = store.get(v.job_id)
        its = store.iterations(v.job_id)
        out.append({"job_id": job.id, "tau_rise_s": v.overrides["model.tau_rise_s"],
                    "status": job.status.value, "message": job.message,
                    "started_s": (job.started_at or t0) - t0,
                    "wall_s": (job.finished_at or 0.0) - (job.started_at or 0.0),
                    "iterations": len(its),
                    "jump_height_m": (job.result or {}).get("jump_height_m")})
    store.close()
    return out, evaluators, t0


def _split(ev: TimedEvaluator, workers: int) -> tuple[float, float, float]:
    """(gradient wall s, gradient worker s, other worker s) of one evaluator's calls:
    a gradient batch is one of more simulations than workers."""
    grad = [c for c in ev.calls if c[0] > workers]
    other = [c for c in ev.calls if c[0] <= workers]
    return sum(c[1] for c in grad), sum(c[2] for c in grad), sum(c[2] for c in other)


def bench_study(spec: ProblemSpec, settings: WorkerSettings, *, workers: int, jobs: int,
                threads: int = 1, project_cores: int = 128) -> dict[str, Any]:
    """One job alone (the serial time per iteration), then ``jobs`` at once (the busy
    fraction), on ``workers`` processes of ``threads`` threads started here."""
    tag = f"msk-bench-{uuid.uuid4().hex[:8]}"
    own = dataclasses.replace(settings, queue=tag, namespace=tag, threads=threads)
    app = create_app(own)
    try:
        with LocalWorkers(own, workers, threads=threads) as pool, \
                tempfile.TemporaryDirectory(prefix="msk-bench-study-") as tmp:
            pool.wait_ready(app)
            warm = CeleryEvaluator(app, workers=workers)
            guess = problem_for(spec).initial_guess(spec.initial_guess)
            warm.evaluate(spec, Batch(guess[None, :].repeat(workers, axis=0)))  # models built
            alone, solo_evs, _ = _run(spec, own, workers, 1, Path(tmp) / "alone")
            rows, evs, _ = _run(spec, own, workers, jobs, Path(tmp) / "many")
    finally:
        purge_namespace(own)
        app.close()
    return _report(spec, rows, evs, alone, solo_evs, workers=workers, threads=threads,
                   project_cores=project_cores)


def _report(spec: ProblemSpec, rows: list[dict[str, Any]], evs: list[TimedEvaluator],
            alone: list[dict[str, Any]], solo_evs: list[TimedEvaluator], *, workers: int,
            threads: int, project_cores: int) -> dict[str, Any]:
    makespan = max(r["started_s"] + r["wall_s"] for r in rows) - min(r["started_s"]
                                                                     for r in rows)
    worker_s = sum(sum(c[2] for c in ev.calls) for ev in evs)
    solo = alone[0]
    g_wall, g_cpu, other_cpu = _split(solo_evs[0], workers)
    its = max(1, solo["iterations"])
    serial_s = (solo["wall_s"] - g_wall) / its
    grad_cpu = g_cpu / its
    cpu_per_it = (g_cpu + other_cpu) / its
    t_p = serial_s + grad_cpu / project_cores
    saturate = math.ceil(t_p / (grad_cpu / project_cores))
    return {
        "spec": spec.name, "n_unknowns": spec.n_unknowns, "worker_processes": workers,
        "threads_per_worker": threads, "jobs": len(rows),
        "pool_busy_fraction": worker_s / (workers * threads * makespan),
        "makespan_s": makespan, "jobs_per_hour": 3600.0 * len(rows) / makespan,
        "job_s": [r["wall_s"] for r in rows], "per_job": rows,
        "alone": {"wall_s": solo["wall_s"], "iterations": solo["iterations"],
                  "pool_busy_fraction": (g_cpu + other_cpu) / (workers * threads
                                                               * solo["wall_s"])},
        "serial_s_per_iteration": serial_s, "gradient_cpu_s_per_iteration": grad_cpu,
        "cpu_s_per_iteration": cpu_per_it,
        "projection": {"cores": project_cores, "iteration_s_one_job": t_p,
                       "jobs_to_fill_pool": saturate,
                       "jobs_per_hour_one_at_a_time": 3600.0 / (its * t_p),
                       "jobs_per_hour_pool_bound": 3600.0 * project_cores
                       / (its * cpu_per_it)},
    }
