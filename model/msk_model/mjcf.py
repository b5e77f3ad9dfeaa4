"""Assemble the MJCF (MuJoCo XML) of the model from the project's tables.

The generalized coordinates are MuJoCo's qpos, in the paper's q1..q23 order:
3-dof joints are chains of hinges in one body (applied in order, body-fixed),
the pelvis is three slides then three hinges. Each body frame sits at the
segment's centre of mass (Table II).
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from functools import cache
from importlib import resources
from typing import Any

from msk_model import layout, ligaments, muscles
from msk_model.ground import spring_sites
from msk_model.options import ModelOptions
from msk_model.skeleton import (
    EULER_LOCK_COORDINATE,
    SEGMENTS,
    SIDES,
    Segment,
    Vec3,
    coordinate_names,
    mirror_axis,
    mirror_point,
)

NUSERDATA = layout.NUSERDATA
# userdata flag (MSK_U_STATE_FORCES): 1 makes the core give the ground forces of the state
# itself (continuous-time equations of motion) instead of those the implicit step applies
U_STATE_FORCES = layout.USERDATA["state_forces"]
MAX_SPRINGS = layout.MAX_SPRINGS
GROUND_ACTUATOR = "ground_anchors"


@cache
def _default_paths_text() -> str:
    return resources.files("msk_model.data").joinpath("muscle_paths.json").read_text()


def default_paths() -> dict[str, Any]:
    """The committed muscle path table (model/msk_model/data/muscle_paths.json)."""
    data: dict[str, Any] = json.loads(_default_paths_text())
    return data


def _fmt(v: Vec3 | list[float] | tuple[float, ...]) -> str:
    return " ".join(f"{x:.10g}" for x in v)


def _sided(name: str, side: str | None) -> str:
    return f"{name}_{side}" if side else name


def _side_point(p: Vec3 | list[float], side: str | None) -> Vec3:
    q = (float(p[0]), float(p[1]), float(p[2]))
    return mirror_point(q) if side == "l" else q


def _side_axis(a: Vec3, side: str | None) -> Vec3:
    return mirror_axis(a) if side == "l" else a


def _side_line(a: Vec3 | list[float], side: str | None) -> Vec3:
    """A line direction (not a rotation axis) mirrors like a point."""
    return _side_point(a, side)


def _sub(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _children(name: str) -> list[Segment]:
    return [s for s in SEGMENTS if s.inboard == name]


def _visual_geoms(body: ET.Element, seg: Segment, side: str | None) -> None:
    """Simple shapes that make the segment recognisable; they have no mass."""
    attrs = {"contype": "0", "conaffinity": "0", "group": "1", "mass": "0"}
    if seg.name == "pelvis":
        ET.SubElement(body, "geom", type="ellipsoid", size="0.07 0.06 0.12",
                      rgba="0.8 0.7 0.6 1", attrib=attrs)
    elif seg.name == "hat":
        # the trunk's lower end sphere is centred on the back joint, as the thigh's and
        # shank's are on theirs, so it meets the pelvis in every posture
        ET.SubElement(body, "geom", type="capsule",
                      fromto=_fmt(seg.body_to_joint) + " 0 0.2 0", size="0.12",
                      rgba="0.8 0.7 0.6 1", attrib=attrs)
        ET.SubElement(body, "geom", type="sphere", pos="0 0.42 0", size="0.1",
                      rgba="0.85 0.75 0.65 1", attrib=attrs)
    elif seg.name in ("thigh", "shank"):
        top = _side_point(seg.body_to_joint, side)
        child = _children(seg.name)[0]
        bottom = _side_point(child.inboard_to_joint, side)
        ET.SubElement(body, "geom", type="capsule", fromto=_fmt(top) + " " + _fmt(bottom),
                      size="0.05" if seg.name == "thigh" else "0.04",
                      rgba="0.8 0.7 0.6 1", attrib=attrs)
    elif seg.name == "hindfoot":
        ET.SubElement(body, "geom", type="box", pos=_fmt(_side_point((0.0, -0.01, 0.0), side)),
                      size="0.1 0.028 0.04", rgba="0.3 0.3 0.35 1",
                      zaxis=_fmt(_side_line((-math.sin(math.radians(16)), 0.0,
                                             math.cos(math.radians(16))), side)), attrib=attrs)
    elif seg.name == "toes":
        ET.SubElement(body, "geom", type="box", size="0.03 0.012 0.04", rgba="0.3 0.3 0.35 1",
                      attrib=attrs)


def _add_joints(body: ET.Element, seg: Segment, side: str | None,
                options: ModelOptions) -> None:
    """The segment's coordinates as joints, with eq. 5's damping and the MTP spring."""
    jpos = _side_point(seg.body_to_joint, side)
    for c in seg.coordinates:
        jname = _sided(c.name, side if seg.sided else None)
        attrs = {"name": jname, "type": c.kind, "pos": _fmt(jpos),
                 "axis": _fmt(_side_axis(c.axis, side)), "limited": "false"}
        if seg.inboard is not None:
            attrs["damping"] = f"{ligaments.joint_damping(options, c.name):.6g}"
        if c.name == "mtp_angle" and options.mtp_stiffness > 0.0:
            attrs["stiffness"] = f"{options.mtp_stiffness:.6g}"
            attrs["springref"] = "0"
        ET.SubElement(body, "joint", attrib=attrs)


def _add_springs_and_cylinders(body: ET.Element, seg: Segment, side: str | None,
                               paths: dict[str, Any], options: ModelOptions) -> None:
    """The segment's ground-spring sites and the muscles' wrapping cylinders on it."""
    for sname, sbody, spos in spring_sites(options.toe_spring_offset):
        if sbody == seg.name and side:
            ET.SubElement(body, "site", name=f"spring_{sname}_{side}",
                          pos=_fmt(_side_point(spos, side)), size="0.006", rgba="1 0.3 0.1 1")
    for cname, cyl in paths["cylinders"].items():
        if cyl["body"] == seg.name:
            for sd in ([side] if side else list(SIDES)):
                ET.SubElement(body, "geom", name=f"wrap_{cname}_{sd}", type="cylinder",
                              pos=_fmt(_side_point(cyl["pos"], sd)),
                              zaxis=_fmt(_side_line(cyl["axis"], sd)),
                              size=f"{cyl['radius']:.6g} {cyl['half_length']:.6g}",
                              contype="0", conaffinity="0", group="3", mass="0",
                              rgba="0.5 0.5 0.9 0.3")


def _add_path_sites(body: ET.Element, seg: Segment, side: str | None,
                    paths: dict[str, Any]) -> None:
    """The muscle path points and wrapping side sites on the segment."""
    if not (side or not seg.sided):
        return
    sides = [side] if side else list(SIDES)
    for mname, mus in paths["muscles"].items():
        for k, pt in enumerate(mus["points"]):
            if pt["body"] == seg.name:
                for sd in sides:
                    ET.SubElement(body, "site", name=f"{mname}_{sd}_p{k}",
                                  pos=_fmt(_side_point(pt["pos"], sd)), size="0.004",
                                  group="4")
        for k, wr in enumerate(mus.get("wraps", [])):
            ss = wr.get("sidesite")
            if ss and ss["body"] == seg.name:
                for sd in sides:
                    ET.SubElement(body, "site", name=f"{mname}_{sd}_side{k}",
                                  pos=_fmt(_side_point(ss["pos"], sd)), size="0.003",
                                  group="4")


def _add_segment(parent: ET.Element, seg: Segment, side: str | None, options: ModelOptions,
                 paths: dict[str, Any]) -> None:
    name = _sided(seg.name, side if seg.sided else None)
    pos = _sub(seg.inboard_to_joint, seg.body_to_joint) if seg.inboard else (0.0, 0.0, 0.0)
    body = ET.SubElement(parent, "body", name=name, pos=_fmt(_side_point(pos, side)))
    ET.SubElement(body, "inertial", pos="0 0 0", mass=f"{seg.mass:.6g}",
                  diaginertia=_fmt(seg.inertia))
    _add_joints(body, seg, side, options)
    _visual_geoms(body, seg, side)
    _add_springs_and_cylinders(body, seg, side, paths, options)
    _add_path_sites(body, seg, side, paths)
    for child in _children(seg.name):
        if child.sided and not seg.sided:
            for sd in SIDES:
                _add_segment(body, child, sd, options, paths)
        else:
            _add_segment(body, child, side, options, paths)


def _tendons(root: ET.Element, paths: dict[str, Any]) -> None:
    tendon = ET.SubElement(root, "tendon")
    for side in SIDES:
        for mname in muscles.ACTUATORS:
            mus = paths["muscles"][mname]
            sp = ET.SubElement(tendon, "spatial", name=f"{mname}_{side}", width="0.003",
                               rgba="0.8 0.1 0.1 1")
            wraps = {int(w["between"][0]): (k, w) for k, w in enumerate(mus.get("wraps", []))}
            for k in range(len(mus["points"])):
                ET.SubElement(sp, "site", site=f"{mname}_{side}_p{k}")
                if k in wraps:
                    wk, w = wraps[k]
                    attrs = {"geom": f"wrap_{w['cylinder']}_{side}"}
                    if w.get("sidesite"):
                        attrs["sidesite"] = f"{mname}_{side}_side{wk}"
                    ET.SubElement(sp, "geom", attrib=attrs)


def _core_numeric(options: ModelOptions, nmuscle: int, site_ids: list[int],
                  lig_dofs: list[tuple[int, ligaments.LigamentCurve]]) -> list[float]:
    """The ``msk_core`` numeric: the sections of ``layout.NUMERIC_SECTIONS`` in order,
    then one ``layout.LIGAMENT_ROW`` per ligament."""
    g = options.ground
    c = options.curves
    sections: dict[str, list[float]] = {
        "magic": [layout.MAGIC], "version": [layout.VERSION], "nmuscle": [nmuscle],
        "muscle0": [0], "groundact": [nmuscle], "nspring": [len(site_ids)],
        "nlig": [len(lig_dofs)],
        "ground": [g.a, g.b, g.y0, g.cy, g.g0, g.ga, g.gb, g.kh, g.ch, g.mu],
        "curves": [c.fl_width, c.fpe_k, c.fpe_e0, c.fv_a, c.fv_eccentric, c.fv_c],
        "exp_clamp": [options.exp_clamp], "liftoff_fy": [options.liftoff_force],
        "implicit_ground": [1.0 if options.implicit_ground_damping else 0.0],
        "clear_fy": [options.clear_force],
        "ground_pull": [1.0 if options.ground_can_pull else 0.0],
        "euler_lock": [float(coordinate_names().index(EULER_LOCK_COORDINATE))],
        "sites": [float(s) for s in site_ids] + [0.0] * (MAX_SPRINGS - len(site_ids)),
    }
    data: list[float] = []
    for name, size in layout.NUMERIC_SECTIONS:
        if len(sections[name]) != size:
            raise ValueError(f"msk_core numeric: section {name} needs {size} values")
        data += sections[name]
    for dof, cur in lig_dofs:
        data += [float(dof), cur.k1, cur.k2, cur.k3, cur.k4, cur.theta1, cur.theta2]
    return data


def build_mjcf(options: ModelOptions | None = None, *, paths: dict[str, Any] | None = None,
               bare: bool = False) -> str:
    """The model as an MJCF string.

    ``bare=True`` builds the same skeleton, sites and tendons with plain motors
    on the tendons and none of the muscle, ground or ligament work, to measure
    what the compiled core costs on top of MuJoCo.
    """
    options = options or ModelOptions()
    paths = paths if paths is not None else default_paths()
    root = ET.Element("mujoco", model="anderson_pandy_1999" + ("_bare" if bare else ""))
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    opt = ET.SubElement(root, "option", timestep=f"{options.timestep:.6g}", gravity="0 -9.81 0",
                        integrator="Euler")
    # no contacts (the ground is the core's springs), no joint limits, equalities or friction
    # loss: the model has no constraint, so MuJoCo's constraint stage is skipped (0038)
    ET.SubElement(opt, "flag", contact="disable", constraint="disable")
    ET.SubElement(root, "size", nuserdata=str(NUSERDATA))
    ET.SubElement(root, "visual").append(ET.Element("global", offwidth="1280",
                                                    offheight="960"))
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "geom", name="floor", type="plane", size="3 3 0.1", zaxis="0 1 0",
                  contype="0", conaffinity="0", rgba="0.85 0.88 0.9 1")
    ET.SubElement(world, "light", pos="1 3 2", dir="-0.3 -1 -0.6", diffuse="0.8 0.8 0.8")
    _add_segment(world, SEGMENTS[0], None, options, paths)
    _tendons(root, paths)

    act = ET.SubElement(root, "actuator")
    names = muscles.muscle_names()
    for name in names:
        p = muscles.params(name)
        base = name[:-2]
        if bare:
            ET.SubElement(act, "motor", name=name, tendon=name, ctrlrange="-1 0",
                          gear=f"{p.f0:.6g}")
            continue
        f0 = p.f0 * options.strength_scale.get(base, 1.0) * (
            muscles.CALIBRATION.get(base, 1.0) if options.calibrated_strength else 1.0)
        prm = {"f0": f0, "l0": p.l0, "lst": p.lst, "pennation": math.radians(p.pennation_deg),
               "vmax": options.vmax_per_l0 * p.l0, "tau_rise": options.tau_rise,
               "tau_fall": options.tau_fall, "tendon_strain": options.tendon_strain_at_f0,
               "a_min": options.a_min, "implicit": 1.0 if options.implicit_force else 0.0}
        dynprm = [prm[k] for k in layout.DYNPRM]
        ET.SubElement(act, "general", name=name, tendon=name, dyntype="user", actdim="2",
                      gaintype="fixed", gainprm="-1" if options.muscles else "0",
                      biastype="none", ctrlrange="0 1", dynprm=_fmt(dynprm),
                      actearly="true" if options.early_muscle_force else "false")
    if not bare:
        ET.SubElement(act, "general", name=GROUND_ACTUATOR, joint="pelvis_tx", gear="0",
                      dyntype="user", actdim=str(2 * MAX_SPRINGS), gaintype="fixed", gainprm="0",
                      biastype="none", ctrlrange="0 1")
        # placeholder numeric, filled with ids after a first compile (see model.py)
        custom = ET.SubElement(root, "custom")
        ET.SubElement(custom, "numeric", name="msk_core",
                      data=_fmt(_core_numeric(options, len(names), [0] * MAX_SPRINGS,
                                              _lig_rows(options))))
    return ET.tostring(root, encoding="unicode")


def _lig_rows(options: ModelOptions) -> list[tuple[int, ligaments.LigamentCurve]]:
    if not options.ligaments:
        return []
    coords = coordinate_names()
    return [(coords.index(c), ligaments.curve_for(c)) for c in ligaments.ligament_coordinates()]


def spring_site_names() -> list[str]:
    """The 10 ground-spring site names, right foot then left."""
    return [f"spring_{n}_{side}" for side in SIDES for n, _, _ in spring_sites()]


def finalize_numeric(xml: str, site_ids: list[int], options: ModelOptions,
                     slack: dict[str, float] | None = None) -> str:
    """Write the compiled spring site ids into the ``msk_core`` numeric, and
    replace the tendon slack length of the muscles named in ``slack``."""
    root = ET.fromstring(xml)
    for name, lst in (slack or {}).items():
        act = root.find(f"actuator/general[@name='{name}']")
        if act is None:
            raise ValueError(f"no muscle actuator {name!r}")
        prm = [float(x) for x in act.get("dynprm", "").split()]
        prm[layout.DYNPRM_INDEX["lst"]] = lst
        act.set("dynprm", _fmt(prm))
    num = root.find("custom/numeric[@name='msk_core']")
    if num is None:
        raise ValueError("not an msk model: no numeric msk_core")
    num.set("data", _fmt(_core_numeric(options, len(muscles.muscle_names()), site_ids,
                                       _lig_rows(options))))
    return ET.tostring(root, encoding="unicode")
