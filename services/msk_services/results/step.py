"""The step check of a result: its objective and jump at the solve's step and at two
halvings of it, and what the step adds to each (docs/results.md, "Step size").

The integrator is first order, so the error halves with the step; Richardson's limit of
the three replays (``msk_model.step_check``) says how far the reported numbers are from
those of the exact equations. The check costs two replays of the optimum, at 2x and 4x
its steps: about a second for the paper's problem.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from msk_model import objective
from msk_model.io import finite_or_none
from msk_model.model import JumpModel
from msk_model.simulate import Excitations, SimStatus
from msk_model.step_check import finer_steps, replay_at_finer_steps, richardson

STEP_LEVELS = 3
"""Replays at dt, dt/2 and dt/4."""
LIMIT_KEYS = ("step_order", "jump_step_order", "objective_step_limit_m",
              "jump_height_step_limit_m", "objective_step_error_m", "jump_height_step_error_m")
"""The metrics extrapolated from the replays (None when not defined)."""


def step_check_metrics(model: JumpModel, excitations: Excitations, state0: np.ndarray, *,
                       t_end: float, standing_com_height: float, penalty_weight: float
                       ) -> dict[str, Any]:
    """The step check's metrics, every one a scalar (JSON-ready; None where a value is
    not defined):

    - ``step_check``: ``"ok"``, or why a limit is missing: a replay diverged, or the
      differences do not yet shrink at a trusted order (``ASYMPTOTIC_ORDERS``), so that
      one limit (or both) is None;
    - ``step_check_dt_s``: the solve's step (the result's own numbers are at it), and
      ``objective_at_step_m``, the objective there;
    - ``objective_half_step_m``, ``objective_quarter_step_m``, ``jump_height_half_step_m``,
      ``jump_height_quarter_step_m``: the objective (eq. 10 - eq. 11) and the jump at
      dt/2 and dt/4;
    - ``step_order``, ``jump_step_order``: the orders of convergence (about 1);
    - ``objective_step_limit_m``, ``jump_height_step_limit_m``: the limits;
    - ``objective_step_error_m``, ``jump_height_step_error_m``: the value at the solve's
      step less the limit (positive: the step overstates it).
    """
    steps = finer_steps(model.options.timestep, STEP_LEVELS)
    results = replay_at_finer_steps(model, excitations, state0, t_end=t_end,
                                    levels=STEP_LEVELS)
    diverged = [dt for dt, r in zip(steps, results, strict=True)
                if r.status == SimStatus.DIVERGED]
    obj = [objective.objective(r, standing_com_height, penalty_weight) for r in results]
    jump = [objective.jump_height(r, standing_com_height) for r in results]
    out: dict[str, Any] = {
        "step_check": "ok", "step_check_dt_s": steps[0],
        "objective_at_step_m": finite_or_none(obj[0]),
        "objective_half_step_m": finite_or_none(obj[1]),
        "objective_quarter_step_m": finite_or_none(obj[2]),
        "jump_height_half_step_m": finite_or_none(jump[1]),
        "jump_height_quarter_step_m": finite_or_none(jump[2]),
    }
    if diverged:
        out["step_check"] = f"the replay at dt = {diverged[0]:g} s diverged"
        return {**out, **dict.fromkeys(LIMIT_KEYS)}
    order, obj_limit = richardson(obj)
    jump_order, jump_limit = richardson(jump)
    values = (order, jump_order, obj_limit, jump_limit, obj[0] - obj_limit,
              jump[0] - jump_limit)
    out.update(zip(LIMIT_KEYS, (finite_or_none(v) for v in values), strict=True))
    if out["objective_step_limit_m"] is None or out["jump_height_step_limit_m"] is None:
        out["step_check"] = (f"not in the asymptotic range (order {order:.2f} for the "
                             f"objective, {jump_order:.2f} for the jump)")
    return out
