"""The jump's objective: eq. 10 (jump height), eq. 11 (the ligament penalty) and lift-off.

Anderson & Pandy (1999) maximize J - phi, J = Y(t_f) + Ydot(t_f)^2 / 2g (eq. 10) at the
lift-off instant t_f, phi = w int_0^t_f sum_j T_lig_j^2 dt (eq. 11), w = 0.001. Table V
measures J above the centre-of-mass height standing (``posture.standing_com_height``).

The compiled core evaluates both during the run (``csrc/msk_rollout.c``): it must know
when the score freezes to stop the run there. Its lift-off rule (docs/decisions/0021):
the weight w(t) = clip(ln(E_min / F_lo) / ln(F_hi / F_lo), 0, 1) of the ground force, with
E_min the running minimum of the elastic ground force from 0.02 s on, F_hi =
``ModelOptions.liftoff_force`` and F_lo = ``ModelOptions.clear_force``; the score H - S
counts ground force only with weight w and freezes once w = 0, so renewed contact
cannot raise it; eq. 11's integrand and the peak force are weighted the same way. The
functions here read that result; they are the only place the services and the CLI get
the jump height, the penalty and the objective from.
"""

from __future__ import annotations

import numpy as np

from msk_model.simulate import G, SimResult, SimStatus, Trajectory

PENALTY_WEIGHT = 0.001
"""w of eq. 11, the paper's value (a problem spec may choose another)."""


def ballistic_height(com_y: float, com_vy: float) -> float:
    """Eq. 10 for a centre of mass at height ``com_y`` (m) rising at ``com_vy`` (m/s): the
    apex of its free flight. A falling one stays where it is."""
    vy = max(com_vy, 0.0)
    return com_y + vy * vy / (2.0 * G)


def jump_height(result: SimResult, standing_com_height: float) -> float:
    """Table V's jump height (m): the score (eq. 10 with the lift-off rule above) less the
    standing centre-of-mass height."""
    return result.score_height() - standing_com_height


def ligament_penalty(result: SimResult, weight: float = PENALTY_WEIGHT) -> float:
    """Eq. 11 (m): ``weight`` times the run's weighted ligament integral."""
    return weight * result.penalty_integral


def objective(result: SimResult, standing_com_height: float,
              weight: float = PENALTY_WEIGHT) -> float:
    """Eq. 10 less eq. 11 (m), to be maximized. A run that diverged has no meaningful
    value; the optimizer counts it as -inf (``msk_services.problem``)."""
    return jump_height(result, standing_com_height) - ligament_penalty(result, weight)


def countermovement(start_com_height: float, com_y_min: float) -> float:
    """How far (m, >= 0) the centre of mass sank below ``start_com_height`` before the
    score froze, ``com_y_min`` being the run's lowest (``SimResult.com_y_min``): 0 for a
    squat jump that only rises, the paper's task (its subjects jumped from a static squat).
    The core tracks the minimum every step, so it is continuous in the controls and may
    be constrained (docs/decisions/0045)."""
    if not np.isfinite(com_y_min):
        return 0.0
    return max(start_com_height - com_y_min, 0.0)


def liftoff_time(traj: Trajectory) -> float:
    """The time origin of the paper's figures: the lift-off instant
    (``result.liftoff_time``), else the last recorded frame."""
    if traj.result.status == SimStatus.LIFTOFF and traj.result.liftoff_time is not None:
        return float(traj.result.liftoff_time)
    return float(traj.time[-1])


def liftoff_frame(traj: Trajectory) -> int:
    """Index of the last recorded frame at or before :func:`liftoff_time`."""
    t = liftoff_time(traj)
    return max(int(np.searchsorted(traj.time, t + 1e-9, side="right")) - 1, 0)
