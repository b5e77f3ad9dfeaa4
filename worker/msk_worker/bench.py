"""Distributed against local evaluation of the same iterations, measured on this
machine: figures printed, never asserted."""

from __future__ import annotations

import dataclasses
import os
import time
import uuid
from typing import Any

import numpy as np

from msk_services.evaluators import Batch, Evaluator, LocalEvaluator, problem_for
from msk_services.oracle import JumpOracle
from msk_services.spec import ProblemSpec
from msk_worker.celery_app import create_app
from msk_worker.evaluator import CeleryEvaluator
from msk_worker.local import LocalWorkers, purge_namespace
from msk_worker.settings import WorkerSettings


def _iterations(spec: ProblemSpec, evaluator: Evaluator, rounds: int) -> tuple[float, int]:
    """Wall time and simulations of ``rounds`` iterations' worth of evaluation
    (the nominal with saved states, then every perturbation) at the initial guess."""
    x0 = problem_for(spec).initial_guess(spec.initial_guess)
    wall, sims = 0.0, 0
    for _ in range(rounds):
        oracle = JumpOracle(spec, evaluator)
        t = time.perf_counter()
        oracle.gradient(x0)
        wall += time.perf_counter() - t
        sims += oracle.sims
    return wall, sims


def bench_distributed(spec: ProblemSpec, settings: WorkerSettings, *, workers: int,
                      threads: int = 1, rounds: int = 2) -> dict[str, Any]:
    """Time ``rounds`` iterations' evaluations on a LocalEvaluator of
    ``workers * threads`` threads and on ``workers`` Celery worker processes
    (``threads`` threads each) started here on a queue of their own, the two
    alternating round by round so that both see the same machine."""
    load_before = os.getloadavg()[0]
    problem = problem_for(spec)
    x0 = problem.initial_guess(spec.initial_guess)
    local = LocalEvaluator(workers * threads)
    local.evaluate(spec, Batch(x0[None, :]))  # the model and the threads' data, before timing
    tag = f"msk-bench-{uuid.uuid4().hex[:8]}"
    own = dataclasses.replace(settings, queue=tag, namespace=tag, threads=threads)
    app = create_app(own)
    local_wall = celery_wall = 0.0
    sims = 0
    try:
        with LocalWorkers(own, workers, threads=threads) as pool:
            pool.wait_ready(app)
            ev = CeleryEvaluator(app, workers=workers)
            # one simulation a process, at once: every process builds its model
            ev.evaluate(spec, Batch(np.tile(x0, (workers, 1))))
            before = dataclasses.replace(ev.stats)
            for _ in range(rounds):
                wall, n = _iterations(spec, local, 1)
                local_wall += wall
                sims += n
                celery_wall += _iterations(spec, ev, 1)[0]
            messages = ev.stats.messages - before.messages
            worker_s = ev.stats.worker_s - before.worker_s
            resubmitted = ev.stats.resubmitted - before.resubmitted
    finally:
        purge_namespace(own)
        app.close()
    local_rate, celery_rate = sims / local_wall, sims / celery_wall
    return {
        "spec": spec.name,
        "n_unknowns": spec.n_unknowns,
        "sims_per_iteration": sims / rounds,
        "rounds": rounds,
        "worker_processes": workers,
        "threads_per_worker": threads,
        "local_threads": workers * threads,
        "cores": os.cpu_count(),
        "load_average_before": load_before,
        "local_sims_per_s": local_rate,
        "celery_sims_per_s": celery_rate,
        "efficiency": celery_rate / local_rate,
        "overhead_s_per_iteration": (celery_wall - local_wall) / rounds,
        "messages_per_iteration": messages / rounds,
        "worker_busy_fraction": worker_s / (celery_wall * workers),
        "resubmitted": resubmitted,
        "local_iteration_s": local_wall / rounds,
        "celery_iteration_s": celery_wall / rounds,
    }
