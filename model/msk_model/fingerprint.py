"""A fingerprint of this process's floating point: the bits of a short reference run.

Two processes give the same fingerprint only if the same simulation gives them the same
bits (same MuJoCo build, compiled core, libm and CPU paths). Workers that disagree still
give valid results, but a job's iterates then depend on which worker ran what, so they are
no longer bit-reproducible (docs/decisions/0040-numerics-fingerprint.md).
"""

from __future__ import annotations

import hashlib
from functools import cache

import numpy as np

from msk_model.model import load_model
from msk_model.options import ModelOptions
from msk_model.posture import equilibrium
from msk_model.simulate import Excitations, Trajectory, simulate

REFERENCE_STEPS = 100
"""Integration steps of the reference run (20 ms of the push-off at the default step)."""


@cache
def numerics_fingerprint() -> str:
    """``fingerprint_of`` the default model, once per process (a few seconds the first
    time: the model's build and squat equilibrium)."""
    return fingerprint_of(ModelOptions())


def fingerprint_of(options: ModelOptions) -> str:
    """12 hex digits of ``trajectory_sha256`` of a reference run: the model of
    ``options`` from its squat equilibrium, every muscle excited at 0.5,
    ``REFERENCE_STEPS`` steps."""
    model = load_model(options)
    state0 = equilibrium(model).state
    exc = Excitations(np.array([0.0]), np.full((1, model.nmuscle), 0.5))
    t_end = REFERENCE_STEPS * model.options.timestep
    traj = simulate(model, exc, state0, t_end=t_end, liftoff_min_t=t_end)
    return trajectory_sha256(traj)[:12]


def trajectory_sha256(traj: Trajectory) -> str:
    """sha256 (hex) of every array of ``traj`` (time, q, qdot, excitations, activations,
    forces, ground forces, centre of mass, ligament torques), in name order."""
    h = hashlib.sha256()
    for _, v in sorted((k, v) for k, v in vars(traj).items() if isinstance(v, np.ndarray)):
        h.update(np.ascontiguousarray(v).tobytes())
    return h.hexdigest()
