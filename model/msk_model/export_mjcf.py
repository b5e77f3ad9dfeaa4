"""This model as a standalone MJCF: what MuJoCo alone can load, view and simulate.

The simulated model (``JumpModel.xml``) keeps its muscles, ground and ligaments in the
compiled core (``csrc/``), behind user actuators and a numeric block that plain MuJoCo cannot
run. The export keeps the skeleton, joints (damping, MTP stiffness), spatial tendons with their
wrap cylinders and side sites, spring sites and options of that model, and replaces what the
core computes with MuJoCo's nearest elements: one ``<muscle>`` actuator per tendon (rigid
tendon) and small contact spheres at the spring sites. Its tendon lengths are those of the
simulated model at every posture; its dynamics are not (see ``CORE_NOTE``).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping

import mujoco
import numpy as np

from msk_model.export_osim_forces import muscle_parameters
from msk_model.mjcf import GROUND_ACTUATOR, spring_site_names
from msk_model.model import JumpModel
from msk_model.xmlutil import fmt

# MuJoCo's muscle: operating range and the ends of its force-length curve (normalized)
MUSCLE_RANGE = (0.75, 1.05)
MUSCLE_LMIN, MUSCLE_LMAX = 0.5, 1.6
CONTACT_RADIUS = 0.002  # m, the spheres standing in for the ground springs
# stiffer than MuJoCo's default (0.02 s) so the feet sink by millimetres, not centimetres,
# and still 10 time steps of 0.2 ms
CONTACT_SOLREF = (0.002, 1.0)

CORE_NOTE = """
Anderson & Pandy (1999) 3D jumping model, exported by msk-opt (msk model export --format mjcf).
Coordinates q1..q23 (qpos) are those of the simulated model and of coordinates.mot; the
tendon lengths equal the simulated model's at every posture.

What the compiled core (model/msk_model/csrc) adds when msk-opt simulates, and what stands
in for it here:
- muscles: Hill-type fibres with pennation (constant width) in series with a compliant
  linear tendon (3.3 % strain at F0), the tendon force as a state (eq. 6) and the paper's
  activation dynamics (eq. 7), curves of docs/decisions/0005 and 0017. Here: MuJoCo's
  <muscle> on the same tendon, with a rigid tendon at the core's slack length, optimal
  length l0 cos(pennation), force F0 cos(pennation), v_max 10 optimal lengths/s, the same
  activation time constants (MuJoCo's activation-dependent form, not eq. 7) and MuJoCo's
  piecewise-quadratic curves.
- ground: five exponential spring-dampers per foot at the spring_* sites (eqs. 1-3), with
  friction-limited sliding anchors and no pulling, solved implicitly each step. Here:
  contact is enabled for small spheres at those sites touching the floor plane (MuJoCo's
  soft contact, friction 0.7, time constant 2 ms); the simulated model disables contact.
- ligaments: the passive torques of eq. 4 on the 17 joint coordinates. Not represented.
- integration: semi-implicit Euler (this timestep) with a linearly implicit muscle-force
  update and implicit ground springs; lift-off detection and the jump score (eq. 10-11).
- the initial squat in static equilibrium: keyframe "squat" holds its posture, activations
  and (as controls) excitations; keyframe "standing" is the reference posture on the floor.
"""


def _muscles(act: ET.Element, model: JumpModel) -> None:
    for gen in list(act):
        act.remove(gen)
    for name, p in muscle_parameters(model).items():
        along = p["l0"] * math.cos(p["pennation"])
        lr = (p["lst"] + MUSCLE_RANGE[0] * along, p["lst"] + MUSCLE_RANGE[1] * along)
        ET.SubElement(act, "muscle", name=name, tendon=name,
                      force=fmt(p["f0"] * math.cos(p["pennation"]) if model.options.muscles
                                else 0.0),
                      lengthrange=fmt(lr), range=fmt(MUSCLE_RANGE),
                      lmin=fmt(MUSCLE_LMIN), lmax=fmt(MUSCLE_LMAX),
                      vmax=fmt(p["vmax"] / p["l0"]), fpmax="1",
                      fvmax=fmt(model.options.curves.fv_eccentric),
                      timeconst=fmt((p["tau_rise"], p["tau_fall"])), ctrlrange="0 1")


def _contact_spheres(root: ET.Element) -> None:
    names = set(spring_site_names())
    for body in root.iter("body"):
        for site in body.findall("site"):
            if site.get("name") in names:
                ET.SubElement(body, "geom", name=f"contact_{site.get('name')}",
                              type="sphere", size=fmt(CONTACT_RADIUS), pos=site.get("pos", ""),
                              mass="0", contype="1", conaffinity="0", condim="3",
                              friction="0.7 0.005 0.0001", solref=fmt(CONTACT_SOLREF),
                              group="3", rgba="1 0.3 0.1 0.5")
    floor = root.find("worldbody/geom[@name='floor']")
    if floor is not None:
        floor.set("contype", "0")
        floor.set("conaffinity", "1")


def standing_pelvis_height(model: JumpModel) -> float:
    """Pelvis height (m) that sets the lowest spring site of the reference posture at
    the floor (y = 0)."""
    d = mujoco.MjData(model.mj)
    d.qpos[:] = 0.0
    mujoco.mj_kinematics(model.mj, d)
    return -float(np.min(d.site_xpos[model.spring_sites][:, 1])) + CONTACT_RADIUS


def _stand(root: ET.Element, height: float) -> None:
    """Open standing: the pelvis body sits at ``height`` and pelvis_ty's reference is the
    same height, so qpos keeps its meaning (pelvis_ty is the pelvis height) while qpos0,
    where the viewer starts and resets, stands on the floor."""
    pelvis = root.find("worldbody/body[@name='pelvis']")
    joint = root.find(".//joint[@name='pelvis_ty']")
    if pelvis is None or joint is None:
        raise ValueError("not this model: no pelvis body or pelvis_ty joint")
    pelvis.set("pos", fmt((0.0, height, 0.0)))
    joint.set("ref", fmt(height))


def _keyframes(root: ET.Element, keys: Mapping[str, Mapping[str, np.ndarray]]) -> None:
    if not keys:
        return
    frame = ET.SubElement(root, "keyframe")
    for name, arrays in keys.items():
        ET.SubElement(frame, "key", name=name,
                      attrib={k: fmt(np.asarray(v, dtype=float).tolist())
                              for k, v in arrays.items()})


def mjcf_xml(model: JumpModel, *, squat_qpos: np.ndarray | None = None,
             squat_activations: np.ndarray | None = None) -> str:
    """The standalone MJCF of ``model`` (its options and slack adjustments). With
    ``squat_qpos`` (23,) a keyframe ``squat`` holds it, with ``squat_activations`` (54,) as
    both activations and controls."""
    root = ET.fromstring(model.xml)
    root.set("model", "anderson_pandy_1999")
    root.insert(0, ET.Comment(CORE_NOTE))
    for tag in ("size", "custom"):
        for el in root.findall(tag):
            root.remove(el)
    flag = root.find("option/flag")
    if flag is not None:
        flag.set("contact", "enable")
        flag.set("constraint", "enable")
    act = root.find("actuator")
    if act is None or act.find(f"general[@name='{GROUND_ACTUATOR}']") is None:
        raise ValueError("not a simulated msk model: no ground actuator")
    _muscles(act, model)
    _contact_spheres(root)
    height = standing_pelvis_height(model)
    _stand(root, height)
    standing = np.zeros(model.mj.nq)
    standing[1] = height
    keys: dict[str, dict[str, np.ndarray]] = {"standing": {"qpos": standing}}
    if squat_qpos is not None:
        keys["squat"] = {"qpos": np.asarray(squat_qpos, dtype=float)}
        if squat_activations is not None:
            keys["squat"]["act"] = keys["squat"]["ctrl"] = np.asarray(squat_activations)
    _keyframes(root, keys)
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"
