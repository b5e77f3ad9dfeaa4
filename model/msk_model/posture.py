"""Standing and the initial squat in static equilibrium (Table IV, eqs. 12-14).

The squat is found in the paper's two steps:
1. With q from Table IV, find pelvis height q2, pelvic tilt q6, subtalar
   q15 = q22 and metatarsal q16 = q23 that minimize the summed squared joint
   torques (eq. 12) subject to zero accelerations (eq. 13). Joint torques come
   from MuJoCo's inverse dynamics with the ground springs and ligaments acting
   and no muscle force; the pelvis dofs carry no actuator, so their residual
   must vanish. SLSQP starts from Table IV and from Table IV with the soles
   turned flat, and the lower eq. 12 wins.
2. Find the 54 musculotendon forces minimizing sum (F/F0)^2 (eq. 14) that
   supply those torques, each between its isometric force at activation 0.01
   and at 1, then the activations that hold them isometrically.
The ground springs' horizontal anchors sit under the springs, so the springs
push only vertically at the start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import mujoco
import numpy as np
from scipy.optimize import minimize

from msk_model import kinematics, native
from msk_model.layout import DYNPRM_INDEX
from msk_model.mjcf import U_STATE_FORCES
from msk_model.model import JumpModel

# Table IV, right and left sides alike; angles in degrees, pelvis in metres.
TABLE_IV: dict[str, float] = {
    "pelvis_tx": 0.0, "pelvis_ty": 0.7805, "pelvis_tz": 0.0,
    "pelvis_list": 0.0, "pelvis_rotation": 0.0, "pelvis_tilt": -25.0,
    "lumbar_extension": -10.0, "lumbar_bending": 0.0, "lumbar_rotation": 0.0,
    "hip_flexion": 76.7, "hip_adduction": -6.0, "hip_rotation": 3.0,
    "knee_angle": -80.3, "ankle_angle": 28.5, "subtalar_angle": 2.596, "mtp_angle": -0.31,
}
# entries the paper solved for (the daggered ones that are not fixed by symmetry)
SOLVED = ("pelvis_ty", "pelvis_tilt", "subtalar_angle", "mtp_angle")
# N^2 m^2 per rad^2 of departure of the solved angles from Table IV. In this model the
# toe springs carry little load in the squat, so eq. 12 hardly depends on the metatarsal
# angle (0.01 % over 35 deg) and alone leaves it undetermined; this small term picks the
# Table IV value among near-equal optima (docs/decisions/0008-initial-squat.md).
TIE_BREAK = 30.0


def _base(name: str) -> str:
    return name[:-2] if name[-2:] in ("_r", "_l") else name


def table_iv_qpos(model: JumpModel) -> np.ndarray:
    """Table IV as qpos (m, rad) in q1..q23 order."""
    q = np.array([TABLE_IV[_base(c)] for c in model.coordinates])
    return model.from_paper_units(q)


def _anchors_under_springs(model: JumpModel, d: mujoco.MjData) -> None:
    adr = model.ground_act_adr
    for s, sid in enumerate(model.spring_sites):
        d.act[adr + 2 * s] = d.site_xpos[sid][0]
        d.act[adr + 2 * s + 1] = d.site_xpos[sid][2]


def _static_data(model: JumpModel) -> mujoco.MjData:
    """MjData whose ground forces are those of the state itself (eqs. 1-3 at its
    velocities), not those one implicit step applies: the statics of eqs. 12-14."""
    d = mujoco.MjData(model.mj)
    d.userdata[U_STATE_FORCES] = 1.0
    return d


def _inverse(model: JumpModel, d: mujoco.MjData, qpos: np.ndarray) -> np.ndarray:
    """Generalized forces (23,) that hold ``qpos`` at rest with no muscle force."""
    d.qpos[:] = qpos
    d.qvel[:] = 0.0
    d.qacc[:] = 0.0
    d.act[:] = 0.0
    mujoco.mj_kinematics(model.mj, d)
    _anchors_under_springs(model, d)
    mujoco.mj_inverse(model.mj, d)
    return np.array(d.qfrc_inverse)


def _set_solved(model: JumpModel, q: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = q.copy()
    idx = {c: i for i, c in enumerate(model.coordinates)}
    out[idx["pelvis_ty"]] = x[0]
    out[idx["pelvis_tilt"]] = x[1]
    for side in ("r", "l"):
        out[idx[f"subtalar_angle_{side}"]] = x[2]
        out[idx[f"mtp_angle_{side}"]] = x[3]
    return out


@dataclass
class Equilibrium:
    """The static squat: state, its parts, and how well it balances."""

    qpos: np.ndarray  # (23,) m, rad
    activations: np.ndarray  # (54,)
    forces: np.ndarray  # (54,) N
    state: np.ndarray  # (nstate,) [qpos, qvel, act]
    joint_torques: np.ndarray  # (23,) generalized forces the muscles supply
    residual: float  # max |generalized force| left unbalanced, N or N m
    pose_cost: float  # eq. 12 at the solution, N^2 m^2


def _sole_normal(model: JumpModel, d: mujoco.MjData, qpos: np.ndarray) -> np.ndarray:
    """Normal (3,) of the right hindfoot's sole plane (its y axis) in the ground frame."""
    d.qpos[:] = qpos
    mujoco.mj_kinematics(model.mj, d)
    bid = mujoco.mj_name2id(model.mj, mujoco.mjtObj.mjOBJ_BODY, "hindfoot_r")
    return np.array(d.xmat[bid].reshape(3, 3)[:, 1])


def flat_sole_angles(model: JumpModel, x: np.ndarray) -> np.ndarray:
    """``x`` (4,) = [pelvis height, tilt, subtalar, metatarsal] with tilt and subtalar
    replaced by the values that put the hindfoot soles (the right, and by symmetry the left)
    parallel to the ground, the other coordinates at Table IV (kinematics, 2 x 2 Newton)."""
    d = mujoco.MjData(model.mj)
    q0 = table_iv_qpos(model)
    y = np.array(x, dtype=float)
    for _ in range(30):
        n = _sole_normal(model, d, _set_solved(model, q0, y))
        r = np.array([n[0], n[2]])
        if np.max(np.abs(r)) < 1e-13:
            break
        jac = np.zeros((2, 2))
        for k, j in enumerate((1, 2)):
            y1 = y.copy()
            y1[j] += 1e-7
            n1 = _sole_normal(model, d, _set_solved(model, q0, y1))
            jac[:, k] = (np.array([n1[0], n1[2]]) - r) / 1e-7
        y[[1, 2]] -= np.linalg.solve(jac, r)
    return y


def _solve_pose(model: JumpModel) -> tuple[np.ndarray, float]:
    """Eq. 12 from two starts, Table IV's solved values and the same with the soles turned
    flat (docs/decisions/0019-squat-rotators.md): in this skeleton eq. 12 has a local
    minimum between them, so one local search can stop short of the better one."""
    d = _static_data(model)
    q0 = table_iv_qpos(model)
    weight = model.mass * 9.81

    def torques(x: np.ndarray) -> np.ndarray:
        return _inverse(model, d, _set_solved(model, q0, x))

    def cost(x: np.ndarray) -> float:
        t = torques(x)
        tie = TIE_BREAK * float(np.sum((x[1:] - x_table[1:]) ** 2))
        return (float(np.sum(t[6:] ** 2)) + tie) / weight

    def pelvis(x: np.ndarray) -> np.ndarray:
        t = torques(x)
        return np.array([t[1] / weight, t[5] / weight])  # vertical force, tilt moment

    def loaded(x: np.ndarray) -> np.ndarray:
        """``x`` with the pelvis height Newton-solved onto the loaded spring height, from
        the height that puts the springs' mean at the rest height under body weight."""
        x = x.copy()
        d.qpos[:] = _set_solved(model, q0, x)
        mujoco.mj_kinematics(model.mj, d)
        heights = [d.site_xpos[s][1] for s in model.spring_sites]
        x[0] -= float(np.mean(heights)) - model.options.ground.rest_height(
            weight / len(heights))
        for _ in range(60):
            r = pelvis(x)[0]
            dx = 1e-6
            x1 = x.copy()
            x1[0] += dx
            slope = (pelvis(x1)[0] - r) / dx
            if abs(r) < 1e-12 or slope == 0:
                break
            x[0] -= r / slope
        return x

    x_table = np.array([TABLE_IV["pelvis_ty"], math.radians(TABLE_IV["pelvis_tilt"]),
                        math.radians(TABLE_IV["subtalar_angle"]),
                        math.radians(TABLE_IV["mtp_angle"])])
    best: np.ndarray | None = None
    for start in (x_table, flat_sole_angles(model, x_table)):
        res = minimize(cost, loaded(start), method="SLSQP",
                       constraints=[{"type": "eq", "fun": pelvis}],
                       bounds=[(0.6, 1.0), (-1.0, 0.5), (-0.6, 0.6), (-0.6, 0.6)],
                       options={"ftol": 1e-14, "maxiter": 500})
        if np.max(np.abs(pelvis(res.x))) < 1e-9 and (best is None or cost(res.x) < cost(best)):
            best = res.x
    if best is None:
        raise RuntimeError("eq. 12: no start reached pelvis equilibrium")
    q = _set_solved(model, q0, best)
    return q, float(np.sum(torques(best)[6:] ** 2))


def _muscle_forces(model: JumpModel, q: np.ndarray, torques: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Forces minimizing eq. 14 that supply ``torques`` (23,), and their activations."""
    lib = native.library()
    mjp = native.address(model.mj)
    d = mujoco.MjData(model.mj)
    d.qpos[:] = q
    mujoco.mj_forward(model.mj, d)
    nm = model.nmuscle
    lmt = np.array(d.actuator_length[:nm])
    f0 = np.array([model.mj.actuator_dynprm[i, DYNPRM_INDEX["f0"]] for i in range(nm)])
    amin = float(model.mj.actuator_dynprm[0, DYNPRM_INDEX["a_min"]])
    lo = np.array([lib.msk_isometric_force(mjp, i, amin, lmt[i]) for i in range(nm)])
    hi = np.array([lib.msk_isometric_force(mjp, i, 1.0, lmt[i]) for i in range(nm)])
    # generalized force of a muscle with tension F: -F * dL/dq
    moment = np.zeros((model.mj.nu, model.mj.nv))
    mujoco.mju_sparse2dense(moment, d.actuator_moment, d.moment_rownnz, d.moment_rowadr,
                            d.moment_colind)
    R = -moment[:nm].T  # (nv, nm)
    A, b = R[6:], torques[6:]
    scale = 1.0 / f0
    res = minimize(lambda f: float(np.sum((f * scale) ** 2)), 0.5 * (lo + hi),
                   jac=lambda f: 2.0 * f * scale**2, method="SLSQP",
                   constraints=[{"type": "eq", "fun": lambda f: (A @ f - b) / 100.0,
                                 "jac": lambda f: A / 100.0}],
                   bounds=list(zip(lo, hi, strict=True)),
                   options={"ftol": 1e-15, "maxiter": 1000})
    forces = _mirror_average(model, q, np.clip(res.x, lo, hi))
    acts = np.array([_activation_for(lib, mjp, i, forces[i], lmt[i], amin) for i in range(nm)])
    forces = np.array([lib.msk_isometric_force(mjp, i, acts[i], lmt[i]) for i in range(nm)])
    return forces, acts


def _mirror_average(model: JumpModel, q: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """Eq. 14 is strictly convex, so in a mirror-symmetric pose its one optimum is symmetric;
    SLSQP stops up to ~1e-5 off it, which would make left and right differ. The average of
    the forces and their mirror image is feasible (bounds and torques are symmetric) and no
    costlier, so it is returned; in an asymmetric pose the forces are returned as they are."""
    if not np.array_equal(q[9:16], q[16:23]) or np.any(q[[2, 3, 4, 7, 8]] != 0.0):
        return forces
    half = forces.size // 2  # the right side's muscles, then the left's in the same order
    averaged: np.ndarray = 0.5 * (forces + np.roll(forces, half))
    return averaged


def _activation_for(lib: object, mjp: int, i: int, force: float, lmt: float, amin: float
                    ) -> float:
    lo, hi = amin, 1.0
    iso = lib.msk_isometric_force  # type: ignore[attr-defined]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if iso(mjp, i, mid, lmt) > force:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


@cache
def _equilibrium_cached(model: JumpModel) -> Equilibrium:
    q, pose_cost = _solve_pose(model)
    d = _static_data(model)
    torques = _inverse(model, d, q)
    forces, acts = _muscle_forces(model, q, torques)
    d.qpos[:] = q
    d.qvel[:] = 0.0
    mujoco.mj_kinematics(model.mj, d)
    _anchors_under_springs(model, d)
    for i, adr in enumerate(model.muscle_act_adr):
        d.act[adr] = acts[i]
        d.act[adr + 1] = forces[i]
    mujoco.mj_forward(model.mj, d)
    residual = float(np.max(np.abs(_generalized_residual(model, d))))
    state = model.state_from(np.array(d.qpos), np.zeros(model.mj.nv), np.array(d.act))
    return Equilibrium(qpos=q, activations=acts, forces=forces, state=state,
                       joint_torques=torques, residual=residual, pose_cost=pose_cost)


def _generalized_residual(model: JumpModel, d: mujoco.MjData) -> np.ndarray:
    """M qacc at the current state: the unbalanced generalized force (N, N m)."""
    out = np.zeros(model.mj.nv)
    mujoco.mj_mulM(model.mj, d, out, d.qacc)
    return out


def equilibrium(model: JumpModel) -> Equilibrium:
    """The static initial squat for ``model`` (computed once per model)."""
    return _equilibrium_cached(model)


def equilibrium_state(model: JumpModel) -> np.ndarray:
    """The integration state [qpos, qvel, act] of the static squat."""
    return equilibrium(model).state.copy()


@cache
def _standing_cached(model: JumpModel) -> float:
    d = _static_data(model)
    lo, hi = 0.8, 1.2
    q = np.zeros(model.mj.nq)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        q = np.zeros(model.mj.nq)
        q[1] = mid
        t = _inverse(model, d, q)
        if t[1] < 0:  # the springs carry more than the body weight: raise the body
            lo = mid
        else:
            hi = mid
    return kinematics.com_height(model, q)


def standing_com_height(model: JumpModel) -> float:
    """Centre-of-mass height (m) standing in the reference posture, the feet
    resting on the springs: the zero of Table V's jump height."""
    return _standing_cached(model)
