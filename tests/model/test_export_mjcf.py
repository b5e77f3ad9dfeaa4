"""The standalone MJCF export: it loads in plain MuJoCo (no compiled core), keeps the
simulated model's tendons, mass and options, and can be simulated by MuJoCo alone."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from msk_model import JumpModel
from msk_model.export import export_model
from msk_model.muscles import CALIBRATION, params
from msk_model.posture import equilibrium
from tests.jump_replay import five_postures


@pytest.fixture(scope="module")
def xml(model: JumpModel) -> str:
    return export_model(model, "mjcf")


@pytest.fixture(scope="module")
def exported(xml: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(xml)


def test_loads_without_the_core(xml: str, exported: mujoco.MjModel) -> None:
    assert "msk_core" not in xml and 'dyntype="user"' not in xml
    assert exported.nnumeric == 0 and exported.nuserdata == 0
    assert exported.nu == exported.ntendon == exported.na == 54


def test_mass_options_and_names(model: JumpModel, exported: mujoco.MjModel) -> None:
    assert mujoco.mj_getTotalmass(exported) == pytest.approx(model.mass, abs=1e-12)
    assert exported.opt.timestep == model.mj.opt.timestep
    np.testing.assert_array_equal(exported.opt.gravity, model.mj.opt.gravity)
    assert exported.opt.integrator == model.mj.opt.integrator
    np.testing.assert_array_equal(exported.dof_damping, model.mj.dof_damping)
    np.testing.assert_array_equal(exported.jnt_stiffness, model.mj.jnt_stiffness)
    for kind, n in ((mujoco.mjtObj.mjOBJ_JOINT, exported.njnt),
                    (mujoco.mjtObj.mjOBJ_TENDON, exported.ntendon),
                    (mujoco.mjtObj.mjOBJ_SITE, exported.nsite)):
        assert [mujoco.mj_id2name(exported, kind, i) for i in range(n)] == \
            [mujoco.mj_id2name(model.mj, kind, i) for i in range(n)]


def test_tendon_lengths_equal_the_simulated_model(model: JumpModel,
                                                  exported: mujoco.MjModel) -> None:
    a, b = mujoco.MjData(model.mj), mujoco.MjData(exported)
    for label, q in five_postures(model).items():
        a.qpos[:] = b.qpos[:] = q
        mujoco.mj_fwdPosition(model.mj, a)
        mujoco.mj_fwdPosition(exported, b)
        assert np.max(np.abs(a.ten_length - b.ten_length)) < 1e-12, label
        np.testing.assert_allclose(b.subtree_com[1], a.subtree_com[1], atol=1e-12)
        np.testing.assert_allclose(b.site_xpos, a.site_xpos, atol=1e-12)


def test_one_muscle_per_tendon(model: JumpModel, exported: mujoco.MjModel) -> None:
    for i, name in enumerate(model.muscle_names):
        act = exported.actuator(i)
        assert act.name == name and exported.tendon(int(act.trnid[0])).name == name
        assert exported.actuator_gaintype[i] == mujoco.mjtGain.mjGAIN_MUSCLE
        p = params(name)
        alpha = math.radians(p.pennation_deg)
        f0 = p.f0 * CALIBRATION.get(name[:-2], 1.0)
        assert exported.actuator_gainprm[i][2] == pytest.approx(f0 * math.cos(alpha),
                                                                 rel=1e-9)
        lst = model.slack_adjusted.get(name, p.lst)
        lo, hi = exported.actuator_lengthrange[i]
        assert lo == pytest.approx(lst + 0.75 * p.l0 * math.cos(alpha), rel=1e-9)
        assert hi == pytest.approx(lst + 1.05 * p.l0 * math.cos(alpha), rel=1e-9)
        np.testing.assert_allclose(exported.actuator_dynprm[i][:2], [0.022, 0.2])


def test_keyframes_stand_and_squat(model: JumpModel, exported: mujoco.MjModel) -> None:
    d = mujoco.MjData(exported)
    sites = model.spring_sites
    mujoco.mj_kinematics(exported, d)  # qpos0 = the keyframe "standing"
    assert exported.qpos0[1] == pytest.approx(exported.key("standing").qpos[1])
    assert np.min(d.site_xpos[sites][:, 1]) == pytest.approx(0.002, abs=1e-9)
    eq = equilibrium(model)
    key = exported.key("squat")
    np.testing.assert_allclose(key.qpos, eq.qpos, atol=1e-12)
    np.testing.assert_allclose(key.act, eq.activations, atol=1e-12)


def test_mujoco_alone_simulates_it(exported: mujoco.MjModel) -> None:
    """From the squat with its activations held, 0.2 s stay finite (MuJoCo's muscles are not
    the core's, so the motion itself is not the model's)."""
    d = mujoco.MjData(exported)
    mujoco.mj_resetDataKeyframe(exported, d, exported.key("squat").id)
    for _ in range(1000):
        mujoco.mj_step(exported, d)
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))


def test_the_feet_stand_on_the_floor(model: JumpModel, exported: mujoco.MjModel) -> None:
    """From standing (qpos0) with no muscle force the body sinks onto its feet for 0.5 s;
    the contact spheres keep every spring site above the floor (MuJoCo's soft contact lets
    them in by millimetres)."""
    d = mujoco.MjData(exported)
    lowest = np.inf
    for _ in range(2500):
        mujoco.mj_step(exported, d)
        lowest = min(lowest, float(np.min(d.site_xpos[model.spring_sites][:, 1])))
    assert np.all(np.isfinite(d.qpos)) and d.ncon > 0
    assert d.qpos[1] < exported.qpos0[1] - 0.05  # it fell: no muscles, no ligaments
    assert lowest > -0.003


def test_the_file_says_what_the_core_adds(xml: str) -> None:
    for phrase in ("What the compiled core", "ligaments", "eq. 7", "keyframe"):
        assert phrase in xml
