"""The initial squat (eqs. 12-14, Table IV): muscle effort, foot placement, hip rotators.

See docs/decisions/0008-initial-squat.md and 0019-squat-rotators.md. Both checks run with
and without the passive MTP spring (ModelOptions.mtp_stiffness), which changes the toes'
share of eq. 12 and, before eq. 12 was started from two points, which local minimum SLSQP
stopped in.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from msk_model import JumpModel, ModelOptions, load_model
from msk_model.ground import spring_sites
from msk_model.posture import TABLE_IV, equilibrium, flat_sole_angles

# N m/rad: the paper's, ours (0018), a stiff forefoot
MTP_STIFFNESS = sorted({0.0, ModelOptions().mtp_stiffness, 200.0})


@pytest.fixture(scope="module", params=MTP_STIFFNESS, ids=lambda k: f"mtp{k:g}")
def squat_model(request: pytest.FixtureRequest) -> JumpModel:
    return load_model(ModelOptions(mtp_stiffness=request.param))


def _spring_heights_mm(model: JumpModel, qpos: np.ndarray) -> dict[str, float]:
    """Height (mm) of each right-foot spring site above the ground at ``qpos``."""
    d = mujoco.MjData(model.mj)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(model.mj, d)
    names = [n for n, _, _ in spring_sites()]
    return {n: 1000.0 * float(d.site_xpos[model.spring_sites[k]][1])
            for k, n in enumerate(names)}


def _solved(model: JumpModel, qpos: np.ndarray) -> np.ndarray:
    idx = model.coordinates.index
    return np.array([qpos[1], qpos[5], qpos[idx("subtalar_angle_r")], qpos[idx("mtp_angle_r")]])


def test_no_muscle_strains_to_hold_the_squat(squat_model: JumpModel) -> None:
    """Eq. 14 holds the squat with every activation at or below 0.5. With the piriformis
    path alone, hip external rotation at 77 deg of flexion fell to GMAXM (a = 0.93) and
    SAR (0.50): piriformis turns into an internal rotator in deep flexion."""
    eq = equilibrium(squat_model)
    worst = int(np.argmax(eq.activations))
    assert eq.activations[worst] <= 0.5, squat_model.muscle_names[worst]
    assert eq.residual < 1e-6


def test_the_deep_rotators_rotate_the_flexed_hip_externally(squat_model: JumpModel) -> None:
    """PIRI (piriformis, gemelli, quadratus femoris) keeps an external-rotation moment
    arm in the squat, as the group does in gait2392 (-10.6 mm there; piriformis alone
    +11.1 mm)."""
    eq = equilibrium(squat_model)
    d = mujoco.MjData(squat_model.mj)
    d.qpos[:] = eq.qpos
    mujoco.mj_forward(squat_model.mj, d)
    moment = np.zeros((squat_model.mj.nu, squat_model.mj.nv))
    mujoco.mju_sparse2dense(moment, d.actuator_moment, d.moment_rownnz, d.moment_rowadr,
                            d.moment_colind)
    i = squat_model.muscle_names.index("PIRI_r")
    j = squat_model.coordinates.index("hip_rotation_r")
    arm = -moment[i, j]  # r = -dL/dq; internal rotation is positive
    assert -0.016 < arm < -0.006


def test_eq12_puts_the_soles_flat_which_table_iv_does_not(squat_model: JumpModel) -> None:
    """Why subtalar and tilt differ from Table IV (2.596 and -25 deg). Table IV's hip, knee
    and ankle angles with Table II's axes roll each sole 8 deg onto its medial edge (the
    lateral springs ~9-12 mm up) and pitch it 3 deg; eq. 12 prefers the soles flat, which
    takes 10.3 deg more subtalar inversion and 3.3 deg less anterior tilt. The solution is
    that flat-sole posture within 0.2 deg, and its departure from Table IV is no more than
    that correction (+0.5 deg)."""
    eq = equilibrium(squat_model)
    x = _solved(squat_model, eq.qpos)
    h = _spring_heights_mm(squat_model, eq.qpos)
    hind = [h[n] for n in ("heel_med", "heel_lat", "met1", "met5")]
    assert max(hind) - min(hind) < 1.0  # flat: the four hindfoot springs within 1 mm
    flat = flat_sole_angles(squat_model, x)
    assert math.degrees(abs(x[1] - flat[1])) < 0.2
    assert math.degrees(abs(x[2] - flat[2])) < 0.2

    q = eq.qpos.copy()
    q[5] = math.radians(TABLE_IV["pelvis_tilt"])
    for side in ("r", "l"):
        q[squat_model.coordinates.index(f"subtalar_angle_{side}")] = math.radians(
            TABLE_IV["subtalar_angle"])
    t4 = _spring_heights_mm(squat_model, q)
    assert t4["heel_lat"] - t4["heel_med"] > 8.0
    assert t4["met5"] - t4["met1"] > 8.0

    correction = np.degrees(flat[1:3] - _solved(squat_model, q)[1:3])
    tilt, subtalar = np.degrees(x[1:3])
    assert abs(tilt - TABLE_IV["pelvis_tilt"]) < abs(correction[0]) + 0.5 < 4.0
    assert abs(subtalar - TABLE_IV["subtalar_angle"]) < abs(correction[1]) + 0.5 < 11.0
