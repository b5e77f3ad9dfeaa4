"""This model as an OpenSim 4 model (``.osim`` XML), written without OpenSim itself.

What carries over exactly: the 10 bodies (Table II masses and principal inertias, frames at
the centres of mass), the 23 coordinates with gait2392's names (those of ``coordinates.mot``)
on CustomJoints whose rotation axes are the paper's (applied in the order of q1..q23, each
about the axis carried by the previous rotations, as MuJoCo's hinge chains do), the 54 muscle
paths (the same via points and wrap cylinders, ``data/muscle_paths.json``), every muscle's
F0 (Table III times calibration and strength scale), l0, tendon slack length (after the
slack adjustment of ``model.slack_adjustments``), pennation and v_max, and the ligament
torques of eq. 4 as expressions of the coordinate.

What is approximated, because OpenSim has no component with the same equations (also in
docs/decisions/0027-model-export.md and the comment at the top of the file):

- muscles: Thelen2003Muscle with this model's curve constants (active force-length width,
  passive strain at F0 and its shape, Hill's a, eccentric asymptote, tendon strain at F0).
  Thelen's tendon has an exponential toe region where ours is linear above slack, Thelen's
  v_max falls with activation ((0.25 + 0.75 a) v_max) where ours does not, and its
  activation dynamics are not eq. 7;
- ground springs: ExponentialContactForce (OpenSim 4.6), which has eq. 1's elastic
  exponential exactly but Hunt-Crossley damping (scaled by the elastic force) instead of
  eq. 1's gated linear damping, and a blended static/kinetic friction spring instead of the
  paper's anchor that slides to the friction limit within one step;
- wrap cylinders: OpenSim wraps on one half (quadrant ``+x``, towards the MuJoCo side site,
  turned for GMAXM and ILPSO) where MuJoCo uses the side site's homotopy rule. Over the jump
  both wrap alike and lengths agree to 0.01 mm; OpenSim's approximate tangent points move
  its ``computeMomentArm`` by up to 0.6 mm (docs/decisions/0028).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from typing import Any

import numpy as np

from msk_model import ligaments
from msk_model.export_osim_forces import add_forces
from msk_model.mjcf import default_paths
from msk_model.model import JumpModel
from msk_model.skeleton import SEGMENTS, SIDES, Segment, Vec3
from msk_model.xmlutil import (
    cross,
    frame_with_y,
    frame_with_z,
    perpendicular,
    side_axis,
    side_point,
    sub,
    text,
    unit,
    vec,
    xyz_body_fixed,
)

OSIM_DOCUMENT_VERSION = "40600"
# OpenSim stops wrapping when both tangent points lie beyond the cylinder's ends; MuJoCo
# wraps over an infinite cylinder. This length keeps every tangent point of the jump inside.
WRAP_CYLINDER_LENGTH = 0.3
# OpenSim's constrained wrap (quadrant +x) pairs the tangent points by the half they lie in
# and pairs them wrongly when both candidates at one end lie outside it; it also wraps
# whenever both ends lie outside. Turning the half about the axis (deg, from the side site
# towards the y axis of the right side) keeps OpenSim's wrapping equal to MuJoCo's where the
# side-site direction alone does not: GMAXM's arc lies ~90 deg from its side site, and in
# deep hip flexion both ILPSO ends pass behind the side site's half.
QUADRANT_TURN_DEG = {"GMAXM_ischium": 45.0, "ILPSO_pubic_ramus": 30.0}
JOINT_NAMES = {"pelvis": "ground_pelvis", "hat": "back", "thigh": "hip", "shank": "knee",
               "hindfoot": "ankle", "toes": "mtp"}
_RANGE_MARGIN = math.radians(20.0)


def _sided(name: str, side: str | None) -> str:
    return f"{name}_{side}" if side else name


def bodies() -> list[tuple[Segment, str | None]]:
    """(segment, side) of the 10 bodies, in ``skeleton.body_names()`` order."""
    out: list[tuple[Segment, str | None]] = [(s, None) for s in SEGMENTS if not s.sided]
    for side in SIDES:
        out += [(s, side) for s in SEGMENTS if s.sided]
    return out


def _offset_frame(parent: ET.Element, name: str, socket: str, translation: Vec3,
                  orientation: Vec3 = (0.0, 0.0, 0.0)) -> ET.Element:
    frame = ET.SubElement(parent, "PhysicalOffsetFrame", name=name)
    text(frame, "socket_parent", socket)
    text(frame, "translation", translation)
    text(frame, "orientation", orientation)
    return frame


def _shape(body: ET.Element, name: str, kind: str, dims: Mapping[str, Vec3 | float],
           at: Vec3, axes: tuple[Vec3, Vec3, Vec3] | None = None) -> None:
    """A display shape on its own offset frame of ``body`` (no mass, no contact)."""
    comps = body.find("components")
    if comps is None:
        comps = ET.SubElement(body, "components")
    frame = _offset_frame(comps, f"{name}_frame", "..", at,
                          xyz_body_fixed(*axes) if axes else (0.0, 0.0, 0.0))
    geom = ET.SubElement(ET.SubElement(frame, "attached_geometry"), kind, name=name)
    text(geom, "socket_frame", "..")
    for key, value in dims.items():
        text(geom, key, value)
    app = ET.SubElement(geom, "Appearance")
    text(app, "color", "0.8 0.7 0.6" if kind != "Brick" else "0.3 0.3 0.35")


def _display(body: ET.Element, seg: Segment, side: str | None) -> None:
    """The simple shapes of ``mjcf._visual_geoms``, so the body is recognisable."""
    if seg.name == "pelvis":
        _shape(body, "pelvis_shape", "Ellipsoid", {"radii": (0.07, 0.06, 0.12)},
               (0.0, 0.0, 0.0))
    elif seg.name == "hat":
        # from the top of the pelvis shape (0.06 above the pelvis origin, the back joint
        # 0.127 above it) to the top of mjcf's trunk capsule: an OpenSim cylinder has no
        # end spheres to meet the pelvis with
        base = seg.body_to_joint[1] - (seg.inboard_to_joint[1] - 0.06)
        _shape(body, "trunk_shape", "Cylinder",
               {"radius": 0.12, "half_height": 0.5 * (0.2 - base)},
               (0.0, 0.5 * (0.2 + base), 0.0))
        _shape(body, "head_shape", "Sphere", {"radius": 0.1}, (0.0, 0.42, 0.0))
    elif seg.name in ("thigh", "shank"):
        top = side_point(seg.body_to_joint, side)
        child = next(s for s in SEGMENTS if s.inboard == seg.name)
        bottom = side_point(child.inboard_to_joint, side)
        d = sub(top, bottom)
        mid = tuple(0.5 * (a + b) for a, b in zip(top, bottom, strict=True))
        _shape(body, f"{_sided(seg.name, side)}_shape", "Cylinder",
               {"radius": 0.05 if seg.name == "thigh" else 0.04,
                "half_height": 0.5 * math.sqrt(sum(c * c for c in d))},
               (mid[0], mid[1], mid[2]), frame_with_y(d))
    elif seg.name == "hindfoot":
        th = math.radians(16.0)
        z = side_point((-math.sin(th), 0.0, math.cos(th)), side)
        _shape(body, f"foot_{side}_shape", "Brick", {"half_lengths": (0.1, 0.028, 0.04)},
               side_point((0.0, -0.01, 0.0), side), frame_with_z(z, (1.0, 0.0, 0.0)))
    elif seg.name == "toes":
        _shape(body, f"toes_{side}_shape", "Brick", {"half_lengths": (0.03, 0.012, 0.04)},
               (0.0, 0.0, 0.0))


def wrap_cylinder_frame(cyl: Mapping[str, Any], sidesite: Vec3 | None, side: str, *,
                        turn_deg: float = 0.0) -> tuple[Vec3, tuple[Vec3, Vec3, Vec3]]:
    """Origin and axes (body frame) of a wrap cylinder: z along its axis, x towards the
    right-side ``sidesite`` that MuJoCo uses to pick the wrapping side (any perpendicular
    without one), turned by ``turn_deg`` about z on the right side (mirrored on the left)."""
    pos = vec(cyl["pos"])
    z = unit(vec(cyl["axis"]))
    x, y, _ = frame_with_z(z, sub(sidesite, pos) if sidesite is not None else perpendicular(z))
    th = math.radians(turn_deg)
    hint = tuple(math.cos(th) * a + math.sin(th) * b for a, b in zip(x, y, strict=True))
    # a line direction and a direction between points mirror like points
    return side_point(pos, side), frame_with_z(side_point(z, side), side_point(hint, side))


def _wrap_objects(body: ET.Element, base: str, side: str | None,
                  paths: Mapping[str, Any]) -> None:
    sidesites: dict[str, Vec3] = {}
    for mus in paths["muscles"].values():
        for wr in mus.get("wraps", []):
            if wr.get("sidesite"):
                sidesites.setdefault(wr["cylinder"], tuple(wr["sidesite"]["pos"]))
    objects = ET.SubElement(ET.SubElement(body, "WrapObjectSet", name="wrapobjectset"),
                            "objects")
    for cname, cyl in paths["cylinders"].items():
        if cyl["body"] != base:
            continue
        for sd in [side] if side else list(SIDES):
            ss = sidesites.get(cname)
            pos, axes = wrap_cylinder_frame(cyl, ss, sd, turn_deg=QUADRANT_TURN_DEG.get(cname, 0.0))
            w = ET.SubElement(objects, "WrapCylinder", name=f"wrap_{cname}_{sd}")
            text(w, "xyz_body_rotation", xyz_body_fixed(*axes))
            text(w, "translation", pos)
            text(w, "quadrant", "+x" if ss else "all")
            text(w, "radius", float(cyl["radius"]))
            text(w, "length", max(WRAP_CYLINDER_LENGTH, 2.0 * float(cyl["half_length"])))
            text(ET.SubElement(w, "Appearance"), "opacity", 0.3)


def _body(parent: ET.Element, seg: Segment, side: str | None,
          paths: Mapping[str, Any]) -> None:
    body = ET.SubElement(parent, "Body", name=_sided(seg.name, side))
    _display(body, seg, side)
    _wrap_objects(body, seg.name, side, paths)
    text(body, "mass", seg.mass)
    text(body, "mass_center", (0.0, 0.0, 0.0))
    text(body, "inertia", (*seg.inertia, 0.0, 0.0, 0.0))


def _coordinate_range(name: str) -> tuple[float, float]:
    base = name[:-2] if name[-2:] in ("_r", "_l") else name
    if base in ligaments.CURVES:
        c = ligaments.CURVES[base]
        return c.theta1 - _RANGE_MARGIN, c.theta2 + _RANGE_MARGIN
    if base == "pelvis_ty":
        return -0.5, 2.5
    if base in ("pelvis_tx", "pelvis_tz"):
        return -2.0, 2.0
    return -math.pi / 2, math.pi / 2


def _transform_axis(st: ET.Element, name: str, axis: Vec3, coordinate: str | None) -> None:
    ax = ET.SubElement(st, "TransformAxis", name=name)
    text(ax, "coordinates", coordinate or "")
    text(ax, "axis", axis)
    if coordinate:
        text(ET.SubElement(ax, "LinearFunction", name="function"), "coefficients", (1.0, 0.0))
    else:
        text(ET.SubElement(ax, "Constant", name="function"), "value", 0.0)


def _free_rotation_axes(axes: list[Vec3]) -> list[Vec3]:
    """Complete up to three independent rotation axes with unused perpendicular ones."""
    out = list(axes)
    if len(out) == 1:
        out.append(perpendicular(out[0]))
    if len(out) == 2:
        out.append(unit(cross(out[0], out[1])))
    return out


def _joint(parent: ET.Element, seg: Segment, side: str | None,
           defaults: Mapping[str, float]) -> None:
    child = _sided(seg.name, side)
    in_side = side if seg.inboard and any(s.name == seg.inboard and s.sided for s in SEGMENTS)\
        else None
    inboard = _sided(seg.inboard, in_side) if seg.inboard else None
    joint = ET.SubElement(parent, "CustomJoint", name=_sided(JOINT_NAMES[seg.name], side))
    pname = f"{inboard or 'ground'}_offset"
    text(joint, "socket_parent_frame", pname)
    text(joint, "socket_child_frame", f"{child}_offset")
    coords = ET.SubElement(joint, "coordinates")
    hinges: list[tuple[Vec3, str]] = []
    slides: dict[int, str] = {}
    for c in seg.coordinates:
        name = _sided(c.name, side if seg.sided else None)
        co = ET.SubElement(coords, "Coordinate", name=name)
        text(co, "default_value", defaults.get(name, 0.0))
        text(co, "default_speed_value", 0.0)
        text(co, "range", _coordinate_range(name))
        text(co, "clamped", "false")
        text(co, "locked", "false")
        if c.kind == "hinge":
            hinges.append((side_axis(c.axis, side), name))
        else:
            slides[c.axis.index(1.0)] = name
    frames = ET.SubElement(joint, "frames")
    _offset_frame(frames, pname, f"/bodyset/{inboard}" if inboard else "/ground",
                  side_point(seg.inboard_to_joint, side) if inboard else (0.0, 0.0, 0.0))
    _offset_frame(frames, f"{child}_offset", f"/bodyset/{child}",
                  side_point(seg.body_to_joint, side) if inboard else (0.0, 0.0, 0.0))
    st = ET.SubElement(joint, "SpatialTransform")
    axes = _free_rotation_axes([a for a, _ in hinges])
    for k, axis in enumerate(axes):
        _transform_axis(st, f"rotation{k + 1}", axis,
                        hinges[k][1] if k < len(hinges) else None)
    for k, axis in enumerate(((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))):
        _transform_axis(st, f"translation{k + 1}", axis, slides.get(k))


HEADER = """
Anderson & Pandy (1999) 3D jumping model, exported by msk-opt (msk model export).
Coordinates: gait2392's names, those of the .mot/.sto exports; x anterior, y up, z right.
Exact: bodies, inertias, joint axes and order, muscle paths (via points, wrap cylinders),
F0 (Table III x calibration x strength scale), l0, tendon slack length, pennation, v_max,
ligament torques (eq. 4), joint damping and the MTP stiffness.
Approximated (OpenSim has no component with the same equations; docs/decisions/0027):
- muscles are Thelen2003Muscle with this model's curve constants, but Thelen's tendon has
  an exponential toe (ours: linear above slack), its v_max scales with activation, and its
  activation dynamics differ from eq. 7;
- the 10 ground springs are ExponentialContactForce: eq. 1's exponential exactly, but
  Hunt-Crossley damping (normal_viscosity chosen to give eq. 1's 1000 N s/m at the static
  load of one spring) and Simbody's blended static/kinetic friction spring instead of the
  paper's sliding anchor; no spring pulls in either;
- wrap cylinders use quadrant +x (towards MuJoCo's side site, turned for two of them) and a
  length that holds every tangent point; OpenSim's spiral wrap approximates MuJoCo's exact
  geodesic, which moves computeMomentArm by up to 0.6 mm over the jump (docs/decisions/0028).
Not represented: the initial-squat solver, the eq. 11 penalty and the jump score, the
semi-implicit integrator with implicit muscle-force and ground-spring updates.
"""


def osim_xml(model: JumpModel, *, default_qpos: np.ndarray | None = None,
             default_activations: np.ndarray | None = None,
             paths: Mapping[str, Any] | None = None) -> str:
    """The OpenSim 4 model document of ``model`` (its options and slack adjustments);
    ``default_qpos`` (23,) sets the coordinates' default values (m, rad) and
    ``default_activations`` (54,) the muscles' (default: the least activation)."""
    paths = paths if paths is not None else default_paths()
    q = np.zeros(23) if default_qpos is None else np.asarray(default_qpos, dtype=float)
    defaults = dict(zip(model.coordinates, (float(v) for v in q), strict=True))
    doc = ET.Element("OpenSimDocument", Version=OSIM_DOCUMENT_VERSION)
    doc.append(ET.Comment(HEADER))
    root = ET.SubElement(doc, "Model", name="anderson_pandy_1999")
    text(root, "credits", "Anderson & Pandy (1999), rebuilt by msk-opt; muscle paths from "
                          "Delp et al. (1990) / OpenSim gait2392 (CC BY 3.0)")
    text(root, "publications", "Anderson F.C. & Pandy M.G. (1999) A dynamic optimization "
                               "solution for vertical jumping in three dimensions. Comput "
                               "Methods Biomech Biomed Engin 2:201-231")
    text(root, "length_units", "meters")
    text(root, "force_units", "N")
    text(root, "gravity", tuple(float(v) for v in model.mj.opt.gravity))
    ET.SubElement(root, "Ground", name="ground")
    bset = ET.SubElement(ET.SubElement(root, "BodySet", name="bodyset"), "objects")
    jset = ET.SubElement(ET.SubElement(root, "JointSet", name="jointset"), "objects")
    for seg, side in bodies():
        _body(bset, seg, side, paths)
        _joint(jset, seg, side, defaults)
    add_forces(ET.SubElement(ET.SubElement(root, "ForceSet", name="forceset"), "objects"),
               model, paths,
               None if default_activations is None else [float(a) for a in default_activations])
    ET.indent(doc, space="\t")
    return '<?xml version="1.0" encoding="UTF-8" ?>\n' + ET.tostring(doc, encoding="unicode")

