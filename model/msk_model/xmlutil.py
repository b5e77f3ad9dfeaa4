"""Small helpers shared by the model exporters: numbers, vectors, frames, XML."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence

from msk_model.skeleton import Vec3, mirror_axis, mirror_point


def fmt(v: float | Sequence[float]) -> str:
    """Numbers as XML text, space separated, each the shortest text that reads back as
    the same double."""
    if isinstance(v, int | float):
        return repr(float(v))
    return " ".join(repr(float(x)) for x in v)


def vec(v: Sequence[float]) -> Vec3:
    return (float(v[0]), float(v[1]), float(v[2]))


def side_point(p: Sequence[float], side: str | None) -> Vec3:
    """A right-side point, mirrored onto the left when ``side == "l"``."""
    q = vec(p)
    return mirror_point(q) if side == "l" else q


def side_axis(a: Sequence[float], side: str | None) -> Vec3:
    """A right-side rotation axis (pseudovector), mirrored for the left."""
    q = vec(a)
    return mirror_axis(q) if side == "l" else q


def sub(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def unit(a: Vec3) -> Vec3:
    n = math.sqrt(dot(a, a))
    if n < 1e-12:
        raise ValueError("cannot normalize a zero vector")
    return (a[0] / n, a[1] / n, a[2] / n)


def perpendicular(a: Vec3) -> Vec3:
    """A unit vector perpendicular to ``a``."""
    helper: Vec3 = (1.0, 0.0, 0.0) if abs(a[0]) < 0.9 else (0.0, 1.0, 0.0)
    return unit(cross(a, helper))


def xyz_body_fixed(x: Vec3, y: Vec3, z: Vec3) -> Vec3:
    """Body-fixed X-Y-Z Euler angles (rad) of the frame whose axes, in the parent
    frame, are the orthonormal columns ``x, y, z``: R = Rx(a) Ry(b) Rz(c)."""
    b = math.asin(max(-1.0, min(1.0, z[0])))
    a = math.atan2(-z[1], z[2])
    c = math.atan2(-y[0], x[0])
    return (a, b, c)


def frame_with_z(z: Vec3, x_hint: Vec3) -> tuple[Vec3, Vec3, Vec3]:
    """An orthonormal right-handed frame with z along ``z`` and x along the part of
    ``x_hint`` perpendicular to it."""
    zz = unit(z)
    k = dot(x_hint, zz)
    xx = unit((x_hint[0] - k * zz[0], x_hint[1] - k * zz[1], x_hint[2] - k * zz[2]))
    return xx, cross(zz, xx), zz


def frame_with_y(y: Vec3) -> tuple[Vec3, Vec3, Vec3]:
    """An orthonormal right-handed frame whose y axis points along ``y``."""
    yy = unit(y)
    xx = perpendicular(yy)
    return xx, yy, cross(xx, yy)


def text(parent: ET.Element, tag: str, value: str | float | Sequence[float],
         **attrib: str) -> ET.Element:
    """Append ``<tag>value</tag>`` to ``parent``."""
    el = ET.SubElement(parent, tag, attrib)
    el.text = value if isinstance(value, str) else fmt(value)
    return el
