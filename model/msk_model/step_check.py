"""The integration step's error in a jump: the same excitations replayed at finer steps.

The integrator is first order (docs/decisions/0006-integrator.md), so a measure J(h)
computed at step h approaches its limit as J(h) = J* + c h + o(h). Replays at h, h/2 and
h/4 give the order of convergence and, by Richardson extrapolation, the limit J* and the
error J(h) - J* of the step a result was computed at.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from msk_model.model import JumpModel, load_model
from msk_model.simulate import Excitations, SimResult, simulate

ASYMPTOTIC_ORDERS = (0.5, 4.0)
"""Orders of convergence for which an extrapolation is trusted; the integrator's is 1."""


def richardson(values: Sequence[float]) -> tuple[float, float]:
    """``(order, limit)`` from a measure at steps h0, h0/2, h0/4, ... (its last three).

    The order is log2 of the ratio of the last two differences. When they do not shrink
    in one direction (ratio <= 0) the order is NaN and the limit is the finest value.
    When the order lies outside ``ASYMPTOTIC_ORDERS`` the steps are not yet in the
    asymptotic range and the extrapolation would be meaningless: the limit is NaN.
    """
    if len(values) < 3:
        raise ValueError(f"need values at three steps, got {len(values)}")
    a, b, c = (float(v) for v in values[-3:])
    d1, d2 = a - b, b - c
    if d2 == 0.0 or d1 / d2 <= 0.0:
        return math.nan, c
    p = math.log2(d1 / d2)
    lo, hi = ASYMPTOTIC_ORDERS
    if not lo <= p <= hi:
        return p, math.nan
    return p, c - d2 / (2.0 ** p - 1.0)


def finer_steps(dt: float, levels: int = 3) -> list[float]:
    """``[dt, dt/2, ..., dt/2^(levels-1)]``."""
    return [dt / 2 ** k for k in range(levels)]


def replay_at_finer_steps(model: JumpModel, excitations: Excitations, state0: np.ndarray, *,
                          t_end: float, levels: int = 3) -> list[SimResult]:
    """The simulation of ``excitations`` from ``state0`` at ``model``'s step and at
    ``levels - 1`` halvings of it, every other option unchanged (one result per step).

    ``state0`` serves every step: the static squat does not depend on the step.
    """
    out = []
    for dt in finer_steps(model.options.timestep, levels):
        m = model if dt == model.options.timestep else load_model(
            replace(model.options, timestep=dt))
        out.append(simulate(m, excitations, state0, t_end=t_end).result)
    return out
