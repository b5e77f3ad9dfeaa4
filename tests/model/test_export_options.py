"""Both exports follow the model's options: strength scale, ligaments off, muscles off."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import mujoco
import pytest

from msk_model import ModelOptions, load_model
from msk_model.export_mjcf import mjcf_xml
from msk_model.export_osim import osim_xml
from msk_model.muscles import CALIBRATION, params


@pytest.fixture(scope="module")
def options() -> ModelOptions:
    return ModelOptions(strength_scale={"VAS": 0.5}, ligaments=False, mtp_stiffness=0.0,
                        muscles=False)


def test_osim_follows_the_options(options: ModelOptions) -> None:
    root = ET.fromstring(osim_xml(load_model(options)))
    vas = root.find(".//Thelen2003Muscle[@name='VAS_l']")
    assert vas is not None
    assert float(vas.findtext("max_isometric_force", "nan")) == pytest.approx(
        params("VAS").f0 * CALIBRATION["VAS"] * 0.5, rel=1e-9)
    assert vas.findtext("appliesForce") == "false"
    names = [f.get("name", "") for f in root.iter("ExpressionBasedCoordinateForce")]
    assert names and not any(n.startswith(("ligament_", "stiffness_")) for n in names)
    assert len([n for n in names if n.startswith("damping_")]) == 17


def test_mjcf_follows_the_options(options: ModelOptions) -> None:
    m = mujoco.MjModel.from_xml_string(mjcf_xml(load_model(options)))
    assert m.actuator("VAS_r").gainprm[2] == 0.0  # muscles off: no force
    assert m.jnt_stiffness.max() == 0.0
    full = mujoco.MjModel.from_xml_string(mjcf_xml(load_model(
        ModelOptions(strength_scale={"VAS": 0.5}))))
    f0 = params("VAS").f0 * CALIBRATION["VAS"] * 0.5
    alpha = math.radians(params("VAS").pennation_deg)
    assert full.actuator("VAS_r").gainprm[2] == pytest.approx(f0 * math.cos(alpha), rel=1e-9)
