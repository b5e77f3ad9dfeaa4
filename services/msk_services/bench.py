"""One SQP iteration of a problem, measured: figures printed, never asserted."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from msk_services.evaluators import Evaluator
from msk_services.oracle import JumpOracle
from msk_services.solve import sqp_options
from msk_services.spec import ProblemSpec
from msk_services.sqp import iterate, start


def bench_iteration(spec: ProblemSpec, evaluator: Evaluator) -> dict[str, Any]:
    """Time one full iteration (nominal, all perturbations, QP step) from the
    initial guess, and the same gradient with every perturbation from t = 0."""
    oracle = JumpOracle(spec, evaluator)
    x0 = oracle.initial_guess()
    lb, ub = np.zeros(oracle.n), np.ones(oracle.n)
    opts = sqp_options(spec, 1)
    t = time.perf_counter()
    state = start(oracle, x0, lb, ub, opts)
    first_gradient = oracle.stats
    t_iter = time.perf_counter()
    sims_before = oracle.sims
    state = iterate(oracle, state, lb, ub, opts)
    iteration_wall = time.perf_counter() - t_iter
    grad = oracle.stats

    full = JumpOracle(spec, evaluator, node_start=False)
    tf = time.perf_counter()
    full.gradient(x0)
    full_wall = time.perf_counter() - tf
    return {
        "n_unknowns": oracle.n,
        "sims_per_iteration": oracle.sims - sims_before,
        "iteration_wall_s": iteration_wall,
        "gradient_wall_s": grad.wall_s,
        "qp_and_overhead_s": iteration_wall - oracle.stats.wall_s,
        "workers": evaluator.workers,
        "steps_per_iteration": grad.steps,
        "steps_per_iteration_from_zero": grad.steps_from_zero,
        "node_start_step_saving": grad.node_start_saving,
        "gradient_wall_from_zero_s": full_wall,
        "node_start_wall_saving": 1.0 - first_gradient.wall_s / full_wall,
        "objective_before": -state.f - state.history[-1].decrease
        if state.history else None,
        "objective_after": -state.f,
        "dt": oracle.problem.model.options.timestep,
        "setup_s": t_iter - t - first_gradient.wall_s,
    }
