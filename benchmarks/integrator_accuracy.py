"""Accuracy and stability of the fixed-step integrator against a stiff reference.

The reference integrates the same right-hand side with scipy's Radau IIA (order 5) at
rtol 1e-8 and per-state atol: x = [qpos(23), qvel(23), a(54), F(54)], with
- qacc from ``mujoco.mj_forward`` (the compiled core's ground, ligament and muscle forces),
- da/dt from eq. 7 evaluated here (the core's act_dot of activation is an implicit update),
- dF/dt from ``msk_force_rate`` of the core (eq. 6) at the exact activation.
The ground springs' horizontal anchors are held fixed, which makes it an ODE; that equals the
model's sliding anchors exactly while no loaded spring reaches |F_h| = 0.7 F_y. The check is
done along the reference: every spring that reaches the friction limit must carry less than
``MAX_FY_AT_LIMIT`` newtons (a spring that hangs above the floor slides freely, but its
clipped force is negligible either way). In this case none reaches the limit.

The motion: the static squat (``msk_model.posture.equilibrium_state``), the extensors,
PECT (tendon slack length 1 mm, the stiffest tendon) and FDH (which keeps the loaded toes
from sliding) ramped up linearly over 0.1 s, the left side at 90 % of the right so the
motion is three-dimensional. The body rises ~12 cm in 0.3 s,
forces reach ~2.5 kN, the feet stay planted.

Stability: the fastest explicitly integrated rate (the ground dampers on the toes) and the
eigenvalues of one linearized step, standing and in the squat, plus 0.3 s runs.

Run: ``PYTHONPATH=model .venv/bin/python benchmarks/integrator_accuracy.py [--json]
[--check-reference]`` (~20 s on 2 cores). See docs/decisions/0006-integrator.md.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np
from scipy.integrate import solve_ivp

from msk_model import native
from msk_model.io import finite_or_none
from msk_model.layout import SAVE_EXTRA
from msk_model.model import JumpModel, load_model
from msk_model.options import ModelOptions
from msk_model.simulate import Excitations, SimStatus, simulate

JOINTS = slice(6, 23)  # the 17 joint coordinates (lumbar, hips, knees, ankles, ...)
PELVIS_POS = slice(0, 3)
PELVIS_ROT = slice(3, 6)
MAX_FY_AT_LIMIT = 0.5  # N: the most a spring at the friction limit may carry in the reference
# excitation each muscle ramps to (right side; left side LEFT_SCALE of it)
PUSH: dict[str, float] = {"VAS": 0.5, "GMAXL": 0.4, "GMAXM": 0.45, "SOL": 0.25, "GAS": 0.2,
                          "HAMS": 0.2, "ERCSPN": 0.4, "PECT": 0.6, "DFIN": 0.1, "FDH": 0.3}
LEFT_SCALE = 0.9
T_RAMP = 0.1
STABILITY_DTS = (1.25e-4, 1.5e-4, 1.6e-4, 1.7e-4)


# ------------------------------------------------------------------ the case


def standing_state(model: JumpModel, pelvis_height: float = 0.9926, a: float = 0.01
                   ) -> np.ndarray:
    """Upright reference posture at rest: activations ``a``, isometric forces, anchors
    under the springs. The toe springs are loaded here."""
    lib = native.library()
    d = mujoco.MjData(model.mj)
    d.qpos[:] = 0.0
    d.qpos[1] = pelvis_height
    adr = model.muscle_act_adr
    d.act[adr] = a
    mujoco.mj_forward(model.mj, d)
    for i in range(model.nmuscle):
        d.act[adr[i] + 1] = lib.msk_isometric_force(native.address(model.mj), i, a,
                                                    d.actuator_length[i])
    g = model.ground_act_adr
    for k, s in enumerate(model.spring_sites):
        d.act[g + 2 * k] = d.site_xpos[s][0]
        d.act[g + 2 * k + 1] = d.site_xpos[s][2]
    return model.state_from(np.array(d.qpos), np.zeros(model.mj.nv), np.array(d.act))


def squat_state(model: JumpModel) -> np.ndarray:
    """The static squat, or standing if ``msk_model.posture`` is not available."""
    try:
        from msk_model.posture import equilibrium_state
    except ImportError:  # pragma: no cover - older trees
        return standing_state(model)
    return equilibrium_state(model)


def push_excitations(model: JumpModel, state0: np.ndarray, t_ramp: float = T_RAMP
                     ) -> Excitations:
    """Start at the state's activations (so the squat is at rest), ramp ``PUSH`` up
    linearly over ``t_ramp``, then hold."""
    u0 = np.clip(state0[model.mj.nq + model.mj.nv + model.muscle_act_adr], 0.0, 1.0)
    u1 = u0.copy()
    for j, name in enumerate(model.muscle_names):
        level = PUSH.get(name[:-2])
        if level is not None:
            u1[j] = max(u0[j], level * (1.0 if name.endswith("_r") else LEFT_SCALE))
    return Excitations(np.array([0.0, t_ramp]), np.vstack([u0, u1]))


# ------------------------------------------------------------- the reference


def is_reference_model(model: JumpModel) -> bool:
    """Whether ``model``'s core gives the state's own rates and forces: the force act_dot is
    dF/dt (no implicit update) and the step applies the state's muscle forces."""
    return not (model.options.implicit_force or model.options.early_muscle_force)


class ReferenceRHS:
    """dx/dt of x = [qpos, qvel, a, F] with the ground anchors of ``state0`` held fixed."""

    def __init__(self, model: JumpModel, state0: np.ndarray, excitations: Excitations) -> None:
        if not is_reference_model(model):
            raise ValueError("the reference needs a model with implicit_force=False and "
                             "early_muscle_force=False (qacc of the state's own forces)")
        self.model = model
        self.mj = model.mj
        self.d = mujoco.MjData(model.mj)
        self.lib = native.library()
        self.ptr = native.address(model.mj)
        self.exc = excitations
        self.nm = model.nmuscle
        self.adr = np.asarray(model.muscle_act_adr)
        nqv = model.mj.nq + model.mj.nv
        self.act0 = np.array(state0[nqv:], dtype=np.float64)
        p = model.mj.actuator_dynprm[: self.nm]
        self.f0 = np.array(p[:, 0])
        self.tau_rise, self.tau_fall, self.amin = np.array(p[:, 5]), np.array(p[:, 6]), p[0, 8]
        self.ganchor = slice(model.ground_act_adr, model.ground_act_adr + 20)
        self.nfev = 0

    def pack(self, state: np.ndarray) -> np.ndarray:
        """[qpos, qvel, act] -> x."""
        nqv = self.mj.nq + self.mj.nv
        act = state[nqv:]
        return np.concatenate([state[:nqv], act[self.adr], act[self.adr + 1]])

    def scale(self) -> np.ndarray:
        """Per-state magnitude for the absolute tolerance: m or rad, m/s or rad/s, 1, F0."""
        nq, nv = self.mj.nq, self.mj.nv
        return np.concatenate([np.ones(nq), 10.0 * np.ones(nv), np.ones(self.nm), self.f0])

    def _controls(self, t: float) -> np.ndarray:
        """Excitations at ``t``, interpolated as the compiled driver does."""
        nt, nu = self.exc.times, self.exc.values
        if t <= nt[0] or nt.size == 1:
            u = nu[0]
        elif t >= nt[-1]:
            u = nu[-1]
        else:
            k = int(np.searchsorted(nt, t, side="right")) - 1
            w = (t - nt[k]) / (nt[k + 1] - nt[k])
            u = (1.0 - w) * nu[k] + w * nu[k + 1]
        return np.clip(u, 0.0, 1.0)

    def _load(self, t: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        nq, nv, nm = self.mj.nq, self.mj.nv, self.nm
        d = self.d
        a = x[nq + nv: nq + nv + nm]
        f = x[nq + nv + nm:]
        d.time = t
        d.qpos[:] = x[:nq]
        d.qvel[:] = x[nq: nq + nv]
        act = self.act0.copy()
        act[self.adr] = a
        act[self.adr + 1] = f
        d.act[:] = act
        u = self._controls(t)
        d.ctrl[:nm] = u
        mujoco.mj_forward(self.mj, d)
        return a, u

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        self.nfev += 1
        nq, nv, nm = self.mj.nq, self.mj.nv, self.nm
        a, u = self._load(t, x)
        d = self.d
        # eq. 7, with a kept in [amin, 1]
        adot = (u * u - u * a) / self.tau_rise + (u - a) / self.tau_fall
        adot = np.where((a <= self.amin) & (adot < 0.0), 0.0, adot)
        adot = np.where((a >= 1.0) & (adot > 0.0), 0.0, adot)
        ac = np.clip(a, self.amin, 1.0)
        f = x[nq + nv + nm:]
        fr = self.lib.msk_force_rate
        fdot = np.array([fr(self.ptr, i, ac[i], f[i], d.actuator_length[i],
                            d.actuator_velocity[i]) for i in range(nm)])
        return np.concatenate([x[nq: nq + nv], d.qacc, adot, fdot])

    def at_friction_limit(self, t: float, x: np.ndarray) -> np.ndarray:
        """(nspring,) vertical force of each spring whose horizontal force the friction
        limit clips at (t, x), 0 for the others."""
        self._load(t, x)
        d = self.d
        target = d.userdata[:20]
        clipped = np.abs(target - self.act0[self.ganchor]).reshape(-1, 2).max(axis=1) > 0.0
        fy = np.array(d.userdata[20:50]).reshape(-1, 3)[:, 1]
        return np.where(clipped[: fy.size], np.abs(fy), 0.0)


@dataclass
class Reference:
    """Reference states at ``t`` (nt, nx) and how they were obtained."""

    t: np.ndarray
    x: np.ndarray
    nfev: int
    wall_s: float
    max_fy_at_limit: float
    method: str
    rtol: float


def reference(model: JumpModel, state0: np.ndarray, excitations: Excitations,
              t_eval: np.ndarray, *, rtol: float = 1e-8, atol: float = 1e-9,
              method: str = "Radau", check_dt: float = 5e-4) -> Reference:
    """Integrate the reference from ``state0`` at t = 0, piecewise between excitation
    nodes (the ramp has kinks there), and check the no-sliding condition every
    ``check_dt`` seconds."""
    ref_model = model if is_reference_model(model) else load_model(
        replace(model.options, implicit_force=False, early_muscle_force=False))
    rhs = ReferenceRHS(ref_model, state0, excitations)
    t_end = float(t_eval[-1])
    cuts = [0.0, *[float(t) for t in excitations.times if 0.0 < t < t_end], t_end]
    x = rhs.pack(state0)
    atol_v = atol * rhs.scale()
    out = np.zeros((t_eval.size, x.size))
    max_fy = 0.0
    t0 = time.perf_counter()
    for lo, hi in itertools.pairwise(cuts):
        sol = solve_ivp(rhs, (lo, hi), x, method=method, rtol=rtol, atol=atol_v,
                        dense_output=True)
        if not sol.success:
            raise RuntimeError(f"reference failed on [{lo}, {hi}]: {sol.message}")
        sel = (t_eval >= lo) & (t_eval <= hi)
        if np.any(sel):
            out[sel] = sol.sol(t_eval[sel]).T
        for tc in np.arange(lo, hi, check_dt):
            max_fy = max(max_fy, float(rhs.at_friction_limit(tc, sol.sol(tc)).max()))
        x = sol.y[:, -1]
    wall = time.perf_counter() - t0
    return Reference(t=t_eval, x=out, nfev=rhs.nfev, wall_s=wall, max_fy_at_limit=max_fy,
                     method=method, rtol=rtol)


# ------------------------------------------------------------ the fixed step


@dataclass
class FixedStep:
    """Fixed-step states at the comparison times, packed like the reference."""

    dt: float
    t: np.ndarray
    x: np.ndarray
    wall_s: float
    status: str
    anchor_drift_mm: float  # largest horizontal anchor slide of any spring


def fixed_step(options: ModelOptions, state0: np.ndarray, excitations: Excitations,
               t_eval: np.ndarray) -> FixedStep:
    """Run ``msk_model.simulate.simulate`` (the compiled semi-implicit Euler) and sample
    it at ``t_eval`` (NaN past a divergence)."""
    model = load_model(options)
    t_end = float(t_eval[-1])
    # liftoff_min_t beyond t_end: we compare the whole interval
    t0 = time.perf_counter()
    tr = simulate(model, excitations, state0, t_end=t_end, record_every=1,
                  liftoff_min_t=2.0 * t_end, save_times=np.array([t_end]))
    wall = time.perf_counter() - t0
    nq = model.mj.nq
    frames = np.hstack([tr.q, tr.qdot, tr.activation, tr.force])
    x = np.full((t_eval.size, frames.shape[1]), np.nan)
    if tr.result.status is SimStatus.DIVERGED:
        ok = t_eval < tr.time[-1]
    else:  # the run ends within dt/2 of t_end
        ok = np.ones(t_eval.size, dtype=bool)
    for j in range(frames.shape[1]):  # linear between steps: exact on the step grid
        x[ok, j] = np.interp(t_eval[ok], tr.time, frames[:, j])
    drift = np.nan
    saved = tr.result.saved_states
    if saved is not None and len(saved):
        g = 2 * nq + model.ground_act_adr  # anchors in the state
        drift = 1000 * float(np.max(np.abs(saved[-1, SAVE_EXTRA + g: SAVE_EXTRA + g + 20]
                                           - state0[g: g + 20])))
    return FixedStep(dt=options.timestep, t=t_eval, x=x, wall_s=wall,
                     status=tr.result.message, anchor_drift_mm=drift)


def errors(model: JumpModel, ref_x: np.ndarray, x: np.ndarray) -> dict[str, np.ndarray]:
    """Per-time errors (nt,) of ``x`` against ``ref_x``, both (nt, nx)."""
    nq, nv, nm = model.mj.nq, model.mj.nv, model.nmuscle
    f0 = model.mj.actuator_dynprm[:nm, 0]
    fs = slice(nq + nv + nm, nq + nv + 2 * nm)
    dq = x[:, :nq] - ref_x[:, :nq]
    df = x[:, fs] - ref_x[:, fs]
    pect = [model.muscle_names.index(n) for n in ("PECT_r", "PECT_l")]
    return {
        "pelvis_mm": 1000.0 * np.linalg.norm(dq[:, PELVIS_POS], axis=1),
        "pelvis_rot_deg": np.degrees(np.abs(dq[:, PELVIS_ROT]).max(axis=1)),
        "joint_deg": np.degrees(np.abs(dq[:, JOINTS]).max(axis=1)),
        "qdot_max": np.abs(x[:, nq: nq + nv] - ref_x[:, nq: nq + nv]).max(axis=1),
        "activation": np.abs(x[:, nq + nv: nq + nv + nm] - ref_x[:, nq + nv: nq + nv + nm]
                             ).max(axis=1),
        "force_N": np.abs(df).max(axis=1),
        "force_rel_f0": (np.abs(df) / f0).max(axis=1),
        "pect_force_N": np.abs(df[:, pect]).max(axis=1),
    }


# ---------------------------------------------------------------- stability


def settled(options: ModelOptions, state: np.ndarray, u: np.ndarray, t: float = 0.002
            ) -> np.ndarray:
    """``state`` after ``t`` seconds at a fine timestep: muscles whose start force is not a
    rest point of eq. 6 (see ``docs/decisions/0006-integrator.md``) settle within ~1 ms, so
    a linearization there shows the integrator, not that transient."""
    model = load_model(replace(options, timestep=1e-5))
    tr = simulate(model, Excitations.constant(u), state, t_end=t, record_every=0,
                  liftoff_min_t=2.0 * t, save_times=np.array([t]))
    saved = tr.result.saved_states
    if saved is None or not len(saved):
        raise RuntimeError(f"settling failed: {tr.result.message}")
    return np.array(saved[-1, SAVE_EXTRA:])


def stability(options: ModelOptions, state: np.ndarray, u: np.ndarray) -> dict[str, Any]:
    """Linear stability of one step at ``state`` under controls ``u``: the spectral radius
    of the step map (``mjd_transitionFD``), its most negative real eigenvalue (< -1: a
    growing step-to-step sign flip, a numerical mode), and the fastest explicitly
    integrated damping rate -eig(d qacc / d qvel) with its bound 2 / rate on the timestep
    (MuJoCo's Euler treats only joint damping implicitly; the ground dampers are
    explicit)."""
    model = load_model(options)
    mj = model.mj
    d = mujoco.MjData(mj)
    nq, nv = mj.nq, mj.nv

    def load() -> None:
        d.qpos[:] = state[:nq]
        d.qvel[:] = state[nq: nq + nv]
        d.act[:] = state[nq + nv:]
        d.ctrl[: model.nmuscle] = u
        mujoco.mj_forward(mj, d)

    load()
    qacc0 = d.qacc.copy()
    J = np.zeros((nv, nv))
    h = 1e-6
    for j in range(nv):
        d.qvel[j] += h
        mujoco.mj_forward(mj, d)
        J[:, j] = (d.qacc - qacc0) / h
        d.qvel[j] -= h
    ev = np.linalg.eig(J)
    k = int(np.argmin(ev.eigenvalues.real))
    rate = float(-ev.eigenvalues[k].real)
    dof = model.coordinates[int(np.argmax(np.abs(ev.eigenvectors[:, k])))]
    load()
    nx = 2 * nv + mj.na
    A = np.zeros((nx, nx))
    mujoco.mjd_transitionFD(mj, d, 1e-7, 1, A, None, None, None)
    z = np.linalg.eigvals(A)
    return {"dt": options.timestep, "spectral_radius": float(np.max(np.abs(z))),
            "most_negative_eig": float(np.min(z.real)), "damping_rate": rate,
            "damping_dof": dof,
            "explicit_dt_bound": 2.0 / rate if rate > 0 else float("inf")}


def survives(options: ModelOptions, state: np.ndarray, excitations: Excitations,
             t_end: float = 0.3) -> str:
    """Status message of a ``t_end`` simulation (lift-off not declared)."""
    model = load_model(options)
    tr = simulate(model, excitations, state, t_end=t_end, record_every=0,
                  liftoff_min_t=2.0 * t_end)
    return tr.result.message


def tiptoe_excitations(model: JumpModel) -> Excitations:
    """From standing, plantarflexors to 1 and FDH to 0.5 over 50 ms: the heels lift
    and the toes carry the body."""
    u0 = np.full(model.nmuscle, 0.01)
    u1 = u0.copy()
    for j, name in enumerate(model.muscle_names):
        u1[j] = {"SOL": 1.0, "GAS": 1.0, "FDH": 0.5}.get(name[:-2], 0.01)
    return Excitations(np.array([0.0, 0.05]), np.vstack([u0, u1]))


# --------------------------------------------------------------------- main


def run(t_end: float = 0.3, factors: tuple[float, ...] = (0.5, 1.0, 2.0),
        extra_dts: tuple[float, ...] = (1.5e-4, 1.7e-4), n_times: int = 6, rtol: float = 1e-8,
        check_reference: bool = False) -> dict[str, Any]:
    """Everything the report needs, as plain data."""
    base = ModelOptions()
    model = load_model(base)
    state0 = squat_state(model)
    exc = push_excitations(model, state0)
    dts = sorted({base.timestep * f for f in factors} | set(extra_dts))
    t_eval = np.round(np.linspace(t_end / n_times, t_end, n_times), 10)
    ref = reference(model, state0, exc, t_eval, rtol=rtol, atol=0.1 * rtol)
    ref_check = None
    if check_reference:  # the reference's own error: against one at a tenth of the tolerance
        fine = reference(model, state0, exc, t_eval, rtol=0.1 * rtol, atol=0.01 * rtol)
        ref_check = {"rtol": 0.1 * rtol, "wall_s": fine.wall_s,
                     "max_over_t": {k: float(np.max(v))
                                    for k, v in errors(model, fine.x, ref.x).items()}}
    rows = []
    for dt in dts:
        fs = fixed_step(replace(base, timestep=dt), state0, exc, t_eval)
        e = errors(model, ref.x, fs.x)
        rows.append({"dt": dt, "factor": dt / base.timestep, "status": fs.status,
                     "wall_s": fs.wall_s, "anchor_drift_mm": fs.anchor_drift_mm,
                     "at_t_end": {k: float(v[-1]) for k, v in e.items()},
                     "max_over_t": {k: float(np.nanmax(v)) if np.any(np.isfinite(v))
                                    else float("nan") for k, v in e.items()},
                     "per_time": {k: [float(y) for y in v] for k, v in e.items()}})
    # stability: standing (toes loaded), the squat, and rising onto the toes
    stand = standing_state(model)
    u_stand = np.full(model.nmuscle, 0.01)
    u_squat = exc.values[0]
    stand_s = settled(base, stand, u_stand)
    squat_s = settled(base, state0, u_squat)
    tiptoe = tiptoe_excitations(model)
    stab = []
    for dt in sorted({*dts, *STABILITY_DTS}):
        opt = replace(base, timestep=dt)
        stab.append({**stability(opt, stand_s, u_stand), "posture": "standing",
                     "at_rest_0p3s": survives(opt, stand, Excitations.constant(u_stand)),
                     "moving_0p3s": survives(opt, stand, tiptoe)})
        stab.append({**stability(opt, squat_s, u_squat), "posture": "squat",
                     "at_rest_0p3s": survives(opt, state0, Excitations.constant(u_squat)),
                     "moving_0p3s": survives(opt, state0, exc)})
    # the explicit force update at the default timestep, for contrast
    fs = fixed_step(replace(base, implicit_force=False), state0, exc, t_eval)
    e = errors(model, ref.x, fs.x)
    explicit = {"dt": base.timestep, "status": fs.status,
                "max_over_t": {k: float(np.nanmax(v)) if np.any(np.isfinite(v))
                               else float("nan") for k, v in e.items()}}
    return {
        "case": {"t_end": t_end, "t_eval": [float(t) for t in t_eval], "push": PUSH,
                 "left_scale": LEFT_SCALE, "t_ramp": T_RAMP,
                 "pelvis_rise_m": float(ref.x[-1, 1] - state0[1]),
                 "max_force_N": float(np.max(ref.x[:, -model.nmuscle:]))},
        "reference": {"method": ref.method, "rtol": ref.rtol, "nfev": ref.nfev,
                      "wall_s": ref.wall_s, "max_fy_at_friction_limit_N": ref.max_fy_at_limit,
                      "anchors_fixed_ok": ref.max_fy_at_limit < MAX_FY_AT_LIMIT,
                      "self_check": ref_check},
        "default_dt": base.timestep,
        "rows": rows,
        "stability": stab,
        "explicit_force_update": explicit,
    }


def _table(res: dict[str, Any]) -> str:
    lines = [f"reference: {res['reference']['method']} rtol {res['reference']['rtol']:g}, "
             f"{res['reference']['nfev']} evaluations, {res['reference']['wall_s']:.1f} s; "
             f"largest load on a spring at the friction limit "
             f"{res['reference']['max_fy_at_friction_limit_N']:.3g} N",
             *([f"reference error (against rtol {res['reference']['self_check']['rtol']:g}): "
                + ", ".join(f"{k} {v:.1e}" for k, v in
                            res["reference"]["self_check"]["max_over_t"].items())]
               if res["reference"]["self_check"] else []),
             f"motion: pelvis rises {100 * res['case']['pelvis_rise_m']:.1f} cm, "
             f"peak force {res['case']['max_force_N']:.0f} N",
             "", f"errors at t = {res['case']['t_end']} s (max over the comparison times "
             "in brackets)",
             f"{'dt [s]':>9} {'x':>5} {'pelvis mm':>16} {'joint deg':>16} {'pelvis rot deg':>16}"
             f" {'force N':>16} {'force/F0':>18} {'PECT N':>14} {'wall s':>7}  status"]
    for r in res["rows"]:
        a, m = r["at_t_end"], r["max_over_t"]

        def cell(k: str, fmt: str, w: int, a: dict[str, float] = a, m: dict[str, float] = m
                 ) -> str:
            return f"{format(a[k], fmt)} [{format(m[k], fmt)}]".rjust(w)

        lines.append(f"{r['dt']:9.2e} {r['factor']:5.2f} {cell('pelvis_mm', '.4f', 16)} "
                     f"{cell('joint_deg', '.4f', 16)} {cell('pelvis_rot_deg', '.4f', 16)} "
                     f"{cell('force_N', '.3f', 16)} {cell('force_rel_f0', '.2e', 18)} "
                     f"{cell('pect_force_N', '.3f', 14)} {r['wall_s']:7.3f}  {r['status']}")
    x = res["explicit_force_update"]
    lines += ["", f"explicit force update (implicit_force=False) at dt {x['dt']:.2e}: "
              f"pelvis {x['max_over_t']['pelvis_mm']:.3f} mm, joints "
              f"{x['max_over_t']['joint_deg']:.3f} deg, forces {x['max_over_t']['force_N']:.1f}"
              f" N (PECT {x['max_over_t']['pect_force_N']:.1f} N); {x['status']}"]
    lines += ["", "stability: one step linearized after 2 ms of settling; 'min eig' < -1 is a "
              "growing step-to-step sign flip",
              f"{'posture':>9} {'dt [s]':>9} {'radius':>7} {'min eig':>8} {'damp rate':>10} "
              f"{'2/rate':>9} {'(dof)':>12}  0.3 s at rest | moving (standing: onto the toes;"
              " squat: the push)"]
    for s in res["stability"]:
        lines.append(f"{s['posture']:>9} {s['dt']:9.2e} {s['spectral_radius']:7.4f} "
                     f"{s['most_negative_eig']:8.3f} {s['damping_rate']:10.0f} "
                     f"{s['explicit_dt_bound']:9.2e} {s['damping_dof']:>12}  "
                     f"{s['at_rest_0p3s']} | {s['moving_0p3s']}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ap.add_argument("--t-end", type=float, default=0.3)
    ap.add_argument("--factors", type=float, nargs="+", default=[0.5, 1.0, 2.0],
                    help="timesteps as multiples of the default")
    ap.add_argument("--dt", type=float, nargs="*", default=[1.5e-4, 1.7e-4],
                    help="extra timesteps, s")
    ap.add_argument("--rtol", type=float, default=1e-8, help="reference rtol (atol rtol/10)")
    ap.add_argument("--check-reference", action="store_true",
                    help="also integrate the reference at rtol/10 and report the difference")
    args = ap.parse_args(argv)
    res = run(args.t_end, tuple(args.factors), tuple(args.dt), rtol=args.rtol,
              check_reference=args.check_reference)
    print(json.dumps(finite_or_none(res), indent=1) if args.json else _table(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
