"""Simulation speed benchmark: figures measured in one run, never asserted."""

from __future__ import annotations

import os
import time
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout

from msk_model.model import JumpModel, load_bare_model
from msk_model.posture import equilibrium
from msk_model.simulate import BatchSimulator, Excitations, simulate


def _jump_like_excitations(model: JumpModel, t_end: float) -> Excitations:
    """Equilibrium activations, ramping the extensors up over the first 0.1 s."""
    eq = equilibrium(model)
    extensors = {"SOL", "GAS", "VAS", "GMAXL", "GMAXM", "HAMS", "ERCSPN", "ADM"}
    late = eq.activations.copy()
    for j, name in enumerate(model.muscle_names):
        if name[:-2] in extensors:
            late[j] = max(late[j], 0.6)
    times = np.array([0.0, 0.1, t_end])
    return Excitations(times, np.vstack([eq.activations, late, late]))


def _batch_rates(model: JumpModel, exc: Excitations, state: np.ndarray, t_end: float,
                 threads: int, repeats: int) -> dict[int, tuple[float, float]]:
    """Steps per second of batches of 4 x ``threads`` runs on 1 and ``threads`` threads:
    (best, median) over ``repeats`` timings of each."""
    nsim = 4 * threads
    node_u = np.broadcast_to(exc.values, (nsim, *exc.values.shape)).copy()
    rates = {}
    for n in sorted({1, threads}):
        sim = BatchSimulator(model, n)
        times = []
        total = 0
        for _ in range(repeats):
            t = time.perf_counter()
            res = sim.run(exc.times, node_u, state, t_end=t_end, liftoff_min_t=t_end)
            times.append(time.perf_counter() - t)
            total = sum(r.steps for r in res)
        rates[n] = (total / min(times), total / float(np.median(times)))
    return rates


def _bare_rate(model: JumpModel, qpos: np.ndarray, t_end: float, repeats: int) -> float:
    """Steps per second of bare MuJoCo (``mujoco.rollout``) on the same skeleton."""
    bare = load_bare_model(model.options)
    d = mujoco.MjData(bare)
    d.qpos[:] = qpos
    mujoco.mj_forward(bare, d)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    st = np.zeros(mujoco.mj_stateSize(bare, spec))
    mujoco.mj_getState(bare, d, st, spec)
    nstep = round(t_end / model.mj.opt.timestep)
    ctrl = np.zeros((1, nstep, bare.nu))
    best_bare = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        rollout.rollout(bare, d, st[None], ctrl, skip_checks=False)
        best_bare = min(best_bare, time.perf_counter() - t)
    return float(nstep / best_bare)


def bench_sim(model: JumpModel, *, t_end: float = 0.3, repeats: int = 3,
              threads: int | None = None) -> dict[str, Any]:
    """Steps per second of the full model on one thread and on all threads (the best of
    ``repeats`` timings, and on one thread also their median: this host's speed drifts),
    the bare MuJoCo step of the same skeleton and tendons, and a 0.3 s simulation."""
    threads = threads or os.cpu_count() or 1
    eq = equilibrium(model)
    exc = _jump_like_excitations(model, t_end)
    dt = model.mj.opt.timestep

    best_single = np.inf
    steps = 0
    status = ""
    for _ in range(repeats):
        t = time.perf_counter()
        tr = simulate(model, exc, eq.state, t_end=t_end, record_every=0, liftoff_min_t=t_end)
        best_single = min(best_single, time.perf_counter() - t)
        steps, status = tr.result.steps, tr.result.status.value

    rates = _batch_rates(model, exc, eq.state, t_end, threads, repeats)
    bare_rate = _bare_rate(model, eq.qpos, t_end, repeats)
    return {
        "steps_per_s_1thread": rates[1][0],
        "steps_per_s_1thread_median": rates[1][1],
        "steps_per_s_all_threads": rates[threads][0],
        "threads": threads,
        "repeats": repeats,
        "parallel_speedup": rates[threads][0] / rates[1][0],
        "dt": dt,
        "sim_0p3s_ms_1thread": 1000 * best_single * (0.3 / t_end),
        "sim_steps": steps,
        "sim_status": status,
        "bare_mujoco_steps_per_s": bare_rate,
        "full_over_bare_cost": bare_rate / rates[1][0],
        "cpu_count": os.cpu_count(),
        "mujoco_version": mujoco.__version__,
    }
