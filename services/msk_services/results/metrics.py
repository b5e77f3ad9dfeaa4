"""The numbers of the paper's Results section for a recorded jump."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from msk_model import objective
from msk_model.model import JumpModel
from msk_model.simulate import SimStatus, Trajectory
from msk_services.results.paper import DISTAL, ONSET_MUSCLES, PAPER, PROXIMAL

ONSET_MIN_PEAK = 0.1
"""A muscle whose excitation never reaches this is never "on"."""

ONSET_TIE_S = 1e-3
"""Onsets closer than this are a tie, not an order (docs/decisions/0026): the solve's
trajectory is recorded every 1 ms, and no EMG resolves less."""


def onset_time(time: np.ndarray, u: np.ndarray, fraction: float = 0.5,
               min_peak: float = ONSET_MIN_PEAK) -> float | None:
    """The time (s, as in ``time``) at which ``u`` first rises above ``fraction`` of its
    maximum, interpolated linearly between the two frames around the crossing (exact for
    the piecewise-linear controls when their nodes fall on frames); ``time[0]`` if it
    starts above; None when ``u`` never reaches ``min_peak``."""
    peak = float(np.max(u))
    if peak < min_peak:
        return None
    level = fraction * peak
    idx = int(np.argmax(u > level))
    if idx == 0:
        return float(time[0])
    u0, u1 = float(u[idx - 1]), float(u[idx])  # u0 <= level < u1
    t0, t1 = float(time[idx - 1]), float(time[idx])
    return t0 + (level - u0) / (u1 - u0) * (t1 - t0)


def at_liftoff(traj: Trajectory, series: np.ndarray) -> Any:
    """``series`` (one row per frame) at the lift-off instant (``objective.liftoff_time``),
    interpolated linearly between the frames around it, so that a value read "at lift-off"
    does not depend on how often the trajectory was recorded (the solve records every 5th
    step, ``msk simulate`` every step); the last frame for a run that never left."""
    k = objective.liftoff_frame(traj)
    t = objective.liftoff_time(traj)
    if k + 1 >= traj.time.size or t <= traj.time[k]:
        return series[k]
    a = (t - traj.time[k]) / (traj.time[k + 1] - traj.time[k])
    return (1.0 - a) * series[k] + a * series[k + 1]


def _paper_values(model: JumpModel, traj: Trajectory, standing: float,
                  k: int) -> dict[str, Any]:
    """The :data:`~msk_services.results.paper.PAPER` keys, then the context."""
    r = traj.result
    y = float(at_liftoff(traj, traj.com[:, 1]))
    vy = float(at_liftoff(traj, traj.com_vel[:, 1]))
    grf = traj.grf_total[:k + 1]  # peaks of the push-off: a foot touching down again after
    ifx = int(np.argmax(np.abs(grf[:, 0])))  # lift-off (a failed hop) is not the jump's
    qp = model.to_paper_units(traj.q)
    back = model.coordinates.index("lumbar_extension")
    return {
        "jump_height_m": objective.jump_height(r, float(standing)),
        "liftoff_time_s": r.liftoff_time if r.status == SimStatus.LIFTOFF else None,
        "peak_vgrf_n": float(np.max(grf[:, 1])),
        "peak_foreaft_n": float(abs(grf[ifx, 0])),
        "liftoff_vcom_mps": vy,
        "peak_acom_mps2": float(np.max(traj.com_acc[:k + 1, 1])),
        "back_extension_deg": float(at_liftoff(traj, qp[:, back]) - qp[0, back]),
        "status": str(r.status.value),
        "t_final_s": float(r.t_final),
        "standing_com_height_m": float(standing),
        "liftoff_com_height_m": y,
        "peak_foreaft_signed_n": float(grf[ifx, 0]),
        "penalty_integral": float(r.penalty_integral),
        "mass_kg": float(model.mass),
        "relanded": bool(r.relanded),
        "reland_time_s": r.reland_time,
        "reland_peak_vgrf_n": float(r.reland_peak_vgrf) if r.relanded else None,
        "clear_time_s": r.clear_time,
        "discounted_m": float(r.discounted),
        "countermovement_m": countermovement_depth(traj),
    }


COUNTERMOVEMENT_NOTE_M = 0.005
"""A dip of the centre of mass deeper than this before lift-off is named a countermovement
(the report; the dashboard's "Countermovement" uses the same 5 mm): the paper's jump and its
subjects' start from a static squat and only rise (our choice of threshold, ten times what
the optimum of its day sank while it settled; the optimum of 2026-12-24 sinks 1.7 mm, a
start that relaxes first 30 mm)."""


def never_left_ground(metrics: Mapping[str, Any]) -> bool:
    """Whether the run reached its time limit with the feet still on the ground: the
    simulation's status (``sim_status`` in a solve's summary, ``status`` in
    :func:`jump_metrics`) is ``t_end``. Its jump height is then eq. 10 read at the time
    limit, a projection of the centre of mass's height and upward speed there, not a jump.
    False after a lift-off (or a divergence, which says so itself)."""
    return bool(metrics.get("sim_status", metrics.get("status")) == SimStatus.T_END.value)


def no_liftoff_text(metrics: Mapping[str, Any], limit: str = "time_limit_s") -> str | None:
    """One plain sentence for a run that :func:`never_left_ground`, naming ``limit`` (the
    setting to raise); None for any other run."""
    if not never_left_ground(metrics):
        return None
    t = metrics.get("t_final_s")
    at = f" ({float(t):.3f} s)" if isinstance(t, int | float) else ""
    return (f"No lift-off: the feet were still on the ground at the time limit{at}, so the "
            "jump height is eq. 10 read there (the centre of mass's height plus the rise "
            f"its upward speed would give), not a jump. Raise {limit}.")


def within_subjects(metrics: Mapping[str, Any], key: str) -> bool | None:
    """Whether ``metrics[key]`` lies in the paper's subjects' range (:data:`PAPER`); None
    where they give no range, the value is missing, or the run never left the ground (no
    jump to compare: :func:`never_left_ground`)."""
    p = PAPER[key]
    value, lo, hi = metrics.get(key), p["subjects_min"], p["subjects_max"]
    if value is None or lo is None or hi is None or never_left_ground(metrics):
        return None
    return bool(lo <= float(value) <= hi)


def outside_subjects(metrics: Mapping[str, Any]) -> list[str]:
    """The :data:`PAPER` keys whose value lies outside the subjects' range, in PAPER's
    order: what a what-if gained its jump with that no subject showed (a stronger model
    may jump higher by pushing harder than anyone measured)."""
    return [k for k in PAPER if within_subjects(metrics, k) is False]


def countermovement_depth(traj: Trajectory) -> float:
    """How far (m, >= 0) the centre of mass sank below its height at the first frame
    before the score froze, from the core's every-step minimum
    (``objective.countermovement``): 0 for a squat jump that only rises, the paper's task
    and its subjects' protocol (they jumped from a static squat). The paper's problem does
    not forbid a dip, and from some starts the optimum takes one (docs/results.md); a
    ``countermovement_m`` constraint can (docs/decisions/0045)."""
    return objective.countermovement(float(traj.com[0, 1]), traj.result.com_y_min)


def _onsets(model: JumpModel, traj: Trajectory, fraction: float) -> dict[str, Any]:
    """``onset_<M>_s`` for :data:`ONSET_MUSCLES` and GMAX, and ``proximal_to_distal``."""
    mcol = {n: i for i, n in enumerate(model.muscle_names)}
    out: dict[str, Any] = {}
    onsets: dict[str, float | None] = {}
    for m in ONSET_MUSCLES:
        onsets[m] = onset_time(traj.time, traj.excitation[:, mcol[f"{m}_r"]], fraction)
        out[f"onset_{m}_s"] = onsets[m]
    gmax = [t for t in (onsets["GMAXL"], onsets["GMAXM"]) if t is not None]
    onsets["GMAX"] = min(gmax) if gmax else None
    out["onset_GMAX_s"] = onsets["GMAX"]
    prox = [t for t in (onsets[m] for m in PROXIMAL) if t is not None]
    dist = [math.inf if t is None else t for t in (onsets[m] for m in DISTAL)]
    gap = min(dist) - max(prox) if len(prox) == len(PROXIMAL) else -math.inf
    out["onset_gap_s"] = gap if math.isfinite(gap) else None
    out["proximal_to_distal"] = bool(gap >= ONSET_TIE_S)
    return out


def jump_metrics(model: JumpModel, traj: Trajectory, standing_com_height: float, *,
                 onset_fraction: float = 0.5) -> dict[str, Any]:
    """The numbers of the paper's Results section for ``traj`` (SI units; angles in deg).

    Keys of ``PAPER``: ``jump_height_m`` (``objective.jump_height``: eq. 10 once the feet
    have cleared the ground, counting no ground force after they leave, above
    ``standing_com_height``; docs/decisions/0021-objective.md), ``liftoff_time_s`` (the
    lift-off instant, else None), ``peak_vgrf_n`` (max total vertical ground force up to
    lift-off), ``peak_foreaft_n`` (max |total fore-aft force|), ``liftoff_vcom_mps`` (COM
    vertical velocity at lift-off), ``peak_acom_mps2`` (max of ``traj.com_acc`` y up to
    lift-off), ``back_extension_deg`` (q7 at lift-off minus q7 at the first frame;
    extension > 0). Values "at lift-off" are at the lift-off instant (:func:`at_liftoff`),
    not at the frame recorded before it.
    Also ``onset_<M>_s`` for ``ONSET_MUSCLES`` (right-side excitation, s from the start,
    see :func:`onset_time`; None for a muscle never above ``ONSET_MIN_PEAK``),
    ``onset_GMAX_s`` (earlier of GMAXL/GMAXM), ``onset_gap_s`` (the earliest onset of
    ``DISTAL`` less the latest of ``PROXIMAL``; None when a proximal muscle never turns on
    or no distal one does), ``proximal_to_distal`` (that gap is at least ``ONSET_TIE_S``:
    closer onsets are a tie; a distal muscle that never turns on counts as later), and
    context: ``status``, ``t_final_s``,
    ``standing_com_height_m``, ``liftoff_com_height_m``, ``peak_foreaft_signed_n``,
    ``penalty_integral``, ``mass_kg``, ``<coord>_liftoff_deg`` for the right hip
    flexion, knee and ankle angles, and renewed contact: ``relanded``, ``reland_time_s``,
    ``reland_peak_vgrf_n`` (None unless the feet bore load again after they cleared),
    ``clear_time_s`` and ``discounted_m`` (eq. 10's change after the feet began to leave
    that the score did not count: ground force and the step's drift, either sign), and
    ``countermovement_m`` (:func:`countermovement_depth`).
    """
    k = objective.liftoff_frame(traj)
    out = _paper_values(model, traj, standing_com_height, k)
    qp = model.to_paper_units(traj.q)
    for c in ("hip_flexion_r", "knee_angle_r", "ankle_angle_r"):
        out[f"{c}_liftoff_deg"] = float(at_liftoff(traj, qp[:, model.coordinates.index(c)]))
    out.update(_onsets(model, traj, onset_fraction))
    return out
