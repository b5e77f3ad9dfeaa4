"""The OpenSim export, loaded in real OpenSim 4.6: structure, Table III parameters, and the
muscle paths against MuJoCo's at five postures of the solved jump (within 1 mm).

Run with ``-s`` to print the largest length and moment-arm differences. The moment arm is
OpenSim's ``computeMomentArm`` against MuJoCo's r = -dL/dq (``ten_J``).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
import pytest

from msk_model import JumpModel
from msk_model.export import export_model
from msk_model.ground import GroundParams
from msk_model.ligaments import curve_for, ligament_coordinates
from msk_model.mjcf import default_paths
from msk_model.muscles import CALIBRATION, params
from msk_model.posture import equilibrium
from msk_model.skeleton import SEGMENTS, total_mass
from tests.jump_replay import five_postures

osim = pytest.importorskip("opensim")
pytestmark = pytest.mark.slow
TOL_M = 1e-3


@pytest.fixture(scope="module")
def log() -> Any:
    osim.Logger.removeFileSink()  # no opensim.log in the working directory
    sink = osim.StringLogSink()
    osim.Logger.addSink(sink)
    yield sink
    osim.Logger.removeSink(sink)


@pytest.fixture(scope="module")
def loaded(model: JumpModel, log: Any, tmp_path_factory: pytest.TempPathFactory
           ) -> tuple[Any, Any]:
    path = tmp_path_factory.mktemp("osim") / "model.osim"
    path.write_text(export_model(model, "osim"))
    om = osim.Model(str(path))
    return om, om.initSystem()


def set_q(om: Any, s: Any, names: list[str], q: np.ndarray) -> None:
    cs = om.getCoordinateSet()
    for name, v in zip(names, q, strict=True):
        cs.get(name).setValue(s, float(v), False)
    om.realizePosition(s)


def test_loads_without_warnings(loaded: Any, log: Any) -> None:
    text = log.getString()
    assert "Loaded model anderson_pandy_1999" in text
    assert "[warning]" not in text.lower() and "[error]" not in text.lower(), text


def test_mass_bodies_and_names(model: JumpModel, loaded: Any) -> None:
    om, s = loaded
    assert om.getTotalMass(s) == pytest.approx(model.mass, abs=1e-9)
    assert om.getTotalMass(s) == pytest.approx(total_mass(), abs=1e-9)
    assert om.getBodySet().getSize() == 10
    cs = om.getCoordinateSet()
    # OpenSim lists a CustomJoint's rotations before its translations
    assert sorted(cs.get(i).getName() for i in range(cs.getSize())) == sorted(model.coordinates)
    ms = om.getMuscles()
    assert [ms.get(i).getName() for i in range(ms.getSize())] == model.muscle_names


def test_default_state_is_the_squat(model: JumpModel, loaded: Any) -> None:
    """Default coordinates and activations are the static squat's; there the ten
    ExponentialContactForces carry the body's weight, as the core's springs do."""
    om, _ = loaded
    s = om.initializeState()  # the defaults, whatever other tests set
    eq = equilibrium(model)
    cs = om.getCoordinateSet()
    q = [cs.get(n).getDefaultValue() for n in model.coordinates]
    np.testing.assert_allclose(q, eq.qpos, atol=1e-12)
    ms = om.getMuscles()
    a = [osim.Thelen2003Muscle.safeDownCast(ms.get(n)).getDefaultActivation()
         for n in model.muscle_names]
    np.testing.assert_allclose(a, eq.activations, atol=1e-12)
    om.realizeDynamics(s)
    fy = sum(osim.ExponentialContactForce.safeDownCast(om.getForceSet().get(
        f"spring_{n}_{side}")).getNormalForce(s, True).get(1)
        for side in "rl" for n in ("heel_med", "heel_lat", "met1", "met5", "toe"))
    weight = model.mass * -model.mj.opt.gravity[1]
    assert fy == pytest.approx(weight, rel=1e-4)


def test_muscle_parameters_are_table_iii_calibrated(model: JumpModel, loaded: Any) -> None:
    om, _ = loaded
    # the simulated model holds its parameters to 10 significant digits (mjcf.build_mjcf)
    for name in model.muscle_names:
        p = params(name)
        m = osim.Thelen2003Muscle.safeDownCast(om.getMuscles().get(name))
        f0 = p.f0 * CALIBRATION.get(name[:-2], 1.0)
        assert m.getMaxIsometricForce() == pytest.approx(f0, rel=1e-9), name
        assert m.getOptimalFiberLength() == pytest.approx(p.l0, rel=1e-9), name
        lst = model.slack_adjusted.get(name, p.lst)
        assert m.getTendonSlackLength() == pytest.approx(lst, rel=1e-9), name
        assert m.getPennationAngleAtOptimalFiberLength() == pytest.approx(
            math.radians(p.pennation_deg), rel=1e-9), name
        assert m.getMaxContractionVelocity() == pytest.approx(10.0), name
        assert m.getActivationTimeConstant() == pytest.approx(0.022)
        assert m.getDeactivationTimeConstant() == pytest.approx(0.200)


def _crossed() -> dict[str, list[str]]:
    """Per muscle, the coordinates of the joints between its first and last bodies."""
    parent = {s.name: s.inboard for s in SEGMENTS}
    sided = {s.name for s in SEGMENTS if s.sided}

    def chain(b: str | None) -> list[str]:
        out = []
        while b is not None:
            out.append(b)
            b = parent[b]
        return out

    out: dict[str, list[str]] = {}
    for base, mus in default_paths()["muscles"].items():
        a, z = chain(mus["points"][0]["body"]), chain(mus["points"][-1]["body"])
        segs = [b for b in a if b not in z] + [b for b in z if b not in a]
        for side in "rl":
            out[f"{base}_{side}"] = [f"{c.name}_{side}" if sg in sided else c.name
                                     for sg in segs for s in SEGMENTS if s.name == sg
                                     for c in s.coordinates]
    return out


def path_differences(model: JumpModel, om: Any, s: Any, q: np.ndarray
                     ) -> tuple[float, float, str]:
    """Largest |length| and |moment-arm| differences (m) over the 54 muscles and the
    coordinates each crosses at posture ``q``, and where the moment-arm one is."""
    d = mujoco.MjData(model.mj)
    d.qpos[:] = q
    mujoco.mj_fwdPosition(model.mj, d)
    jac = np.zeros((model.mj.ntendon, model.mj.nv))
    mujoco.mju_sparse2dense(jac, d.ten_J, model.mj.ten_J_rownnz, model.mj.ten_J_rowadr,
                            model.mj.ten_J_colind)
    set_q(om, s, model.coordinates, q)
    cs, ms = om.getCoordinateSet(), om.getMuscles()
    dl = dr = 0.0
    where = ""
    for name, coords in _crossed().items():
        k = model.muscle_names.index(name)
        assert model.mj.tendon(k).name == name
        dl = max(dl, abs(ms.get(name).getLength(s) - d.ten_length[k]))
        for c in coords:
            r = ms.get(name).computeMomentArm(s, cs.get(c))
            diff = abs(r + jac[k, model.coordinates.index(c)])
            if diff > dr:
                dr, where = diff, f"{name} about {c}"
    return dl, dr, where


def test_paths_match_mujoco_at_five_postures(model: JumpModel, loaded: Any) -> None:
    om, s = loaded
    worst_l = worst_r = 0.0
    for label, q in five_postures(model).items():
        dl, dr, where = path_differences(model, om, s, q)
        print(f"\n{label:9s} max |dL| {dl * 1e3:.4f} mm, max |dr| {dr * 1e3:.4f} mm ({where})")
        assert dl < TOL_M, f"{label}: length differs by {dl * 1e3:.3f} mm"
        assert dr < TOL_M, f"{label}: moment arm differs by {dr * 1e3:.3f} mm ({where})"
        worst_l, worst_r = max(worst_l, dl), max(worst_r, dr)
    print(f"\nover 5 postures x 54 muscles: length {worst_l * 1e3:.4f} mm, "
          f"moment arm {worst_r * 1e3:.4f} mm")


def test_ligament_torques_are_eq_4(model: JumpModel, loaded: Any) -> None:
    om, s = loaded
    q = five_postures(model)["squat"].copy()
    for coord, value in (("knee_angle_r", 0.25), ("hip_flexion_l", 1.9),
                         ("lumbar_extension", -0.6), ("mtp_angle_r", 0.3)):
        q2 = q.copy()
        q2[model.coordinates.index(coord)] = value
        set_q(om, s, model.coordinates, q2)
        om.realizeDynamics(s)
        f = osim.ExpressionBasedCoordinateForce.safeDownCast(
            om.getForceSet().get(f"ligament_{coord}"))
        assert f.getForceMagnitude(s) == pytest.approx(curve_for(coord).torque(value),
                                                       rel=1e-9, abs=1e-12)
    assert len(ligament_coordinates()) == 17


def test_ground_springs_have_eq_1_elastic_force(model: JumpModel, loaded: Any) -> None:
    """With every spring at the same height h (feet flat under the reference posture),
    each ExponentialContactForce gives eq. 1's elastic force at h."""
    om, s = loaded
    d = mujoco.MjData(model.mj)
    mujoco.mj_kinematics(model.mj, d)
    heels = d.site_xpos[model.spring_sites[:2]][:, 1]
    ground = GroundParams()
    for h in (0.0, 0.002, 0.01):
        q = np.zeros(23)
        q[1] = h - heels[0]
        set_q(om, s, model.coordinates, q)
        om.realizeDynamics(s)
        f = osim.ExponentialContactForce.safeDownCast(
            om.getForceSet().get("spring_heel_med_r"))
        fy = f.getNormalForceElasticPart(s, True).get(1)
        assert fy == pytest.approx(ground.vertical_force(h, 0.0), rel=1e-6)


def test_the_file_says_what_is_approximated(model: JumpModel) -> None:
    text = export_model(model, "osim")
    for phrase in ("Thelen2003Muscle", "ExponentialContactForce", "docs/decisions/0027",
                   "Not represented"):
        assert phrase in text
