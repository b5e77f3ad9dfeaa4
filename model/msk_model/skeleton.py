"""The 10-segment, 23-dof skeleton of Anderson & Pandy (1999), Table II.

Every body frame sits at the segment's centre of mass and is aligned with the
ground frame in the reference (anatomical) position; x is anterior, y is up,
z points to the right. Vectors are in metres. Only the right side is written
here; the left side is its mirror image through the sagittal (x-y) plane:
points mirror as (x, y, z) -> (x, y, -z), rotation axes (pseudovectors) as
(x, y, z) -> (-x, -y, z), which is exactly how Table II's left rows differ from
its right rows. Mirrored axes make a positive coordinate the same anatomical
motion on both sides, as Figure 2 requires.

Table II lost numbers in text extraction. Each value below says whether it was
read directly from the table, or how it was reconstructed. See also
docs/decisions/0002-table-ii-reconstruction.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Vec3 = tuple[float, float, float]


def _unit(v: Vec3) -> Vec3:
    n = math.sqrt(sum(c * c for c in v))
    return (v[0] / n, v[1] / n, v[2] / n)


def mirror_point(p: Vec3) -> Vec3:
    """Mirror a point through the sagittal plane (right side -> left side)."""
    return (p[0], p[1], -p[2])


def mirror_axis(a: Vec3) -> Vec3:
    """Mirror a rotation axis (a pseudovector) through the sagittal plane."""
    return (-a[0], -a[1], a[2])


@dataclass(frozen=True)
class Coordinate:
    """One generalized coordinate: a slide or hinge about ``axis``."""

    name: str
    kind: str  # "slide" or "hinge"
    axis: Vec3
    anatomical: str  # what a positive value means


@dataclass(frozen=True)
class Segment:
    """A rigid body of Table II; its joint coordinates are applied in order.

    ``inboard_to_joint``: joint centre relative to the inboard body's centre of
    mass. ``body_to_joint``: joint centre relative to this body's centre of mass.
    """

    name: str
    inboard: str | None
    inboard_to_joint: Vec3
    body_to_joint: Vec3
    coordinates: tuple[Coordinate, ...]
    mass: float
    inertia: Vec3  # principal moments about the centre of mass, kg m^2
    sided: bool


X: Vec3 = (1.0, 0.0, 0.0)
Y: Vec3 = (0.0, 1.0, 0.0)
Z: Vec3 = (0.0, 0.0, 1.0)

# Knee (shank row). Table II keeps only 0.0404 = sin(2.3 deg), the tilt of the
# axis out of the transverse plane (negated on the left, as a mirrored axis
# must be). The caption adds 4.6 deg posterior: the lateral (+z) end of the
# right axis turns backwards, x = -sin(4.6 deg). Positive rotation about this
# near-+z axis swings the shank forwards: extension, as Figure 15 requires.
KNEE_AXIS: Vec3 = _unit((-math.sin(math.radians(4.6)), 0.0404, 1.0))

# Ankle (hindfoot row, first axis). Not legible in Table II; rebuilt from the
# Figure 3 caption: projected on the transverse plane the axis is 22 deg
# clockwise (seen from above) from z, so its lateral end points posteriorly
# (x/z = -tan 22 deg); projected on the frontal plane it is 8 deg from z with the
# lateral end lower (y/z = -tan 8 deg), as the lateral malleolus is lower than
# the medial one (gait2392 tilts the same way). Positive = dorsiflexion. The other
# readings, tried against Table IV's squat, are in docs/decisions/0019-squat-rotators.md.
ANKLE_AXIS: Vec3 = _unit((-math.tan(math.radians(22.0)), -math.tan(math.radians(8.0)), 1.0))

# Subtalar (hindfoot row, second axis): read from Table II, 0.8147 0.5772 -0.0542;
# 35.3 deg above x in the sagittal plane and 93.8 deg from z in the transverse
# plane, as the caption says. Positive = inversion.
SUBTALAR_AXIS: Vec3 = _unit((0.8147, 0.5772, -0.0542))

# Metatarsal (toes row). Table II keeps 0.8829 as the z component; with y = 0
# (the axis "lies at the sole", in the transverse plane) a unit vector needs
# x = -0.4695, i.e. 28 deg clockwise from z with the lateral end posterior. The
# caption says 34 deg; we keep the table's surviving component (the caption's
# angle would need z = 0.829). Positive = toe extension (dorsiflexion).
MTP_AXIS: Vec3 = _unit((-0.4695, 0.0, 0.8829))

# The pelvis's orientation is the XYZ Euler chain of Figure 13 (list, rotation, tilt). Its
# middle angle, the rotation about the vertical, locks the chain at +-90 deg: list and
# tilt then turn about one axis, and their rates grow without bound as the lock nears
# (a quarter turn of the body about its long axis). The core names a divergence there.
EULER_LOCK_COORDINATE = "pelvis_rotation"

SEGMENTS: tuple[Segment, ...] = (
    Segment(
        name="pelvis",
        inboard=None,
        inboard_to_joint=(0.0, 0.0, 0.0),
        body_to_joint=(0.0, 0.0, 0.0),
        coordinates=(
            Coordinate("pelvis_tx", "slide", X, "forward"),
            Coordinate("pelvis_ty", "slide", Y, "up"),
            Coordinate("pelvis_tz", "slide", Z, "to the right"),
            Coordinate("pelvis_list", "hinge", X, "list to the right"),
            Coordinate("pelvis_rotation", "hinge", Y, "rotation to the left"),
            Coordinate("pelvis_tilt", "hinge", Z, "posterior tilt"),
        ),
        mass=11.150,
        inertia=(0.0973, 0.0825, 0.0548),
        sided=False,
    ),
    # HAT row: only "0.1270" survives of Inboard-To-Joint. We read it as the
    # height of the back joint (near L3) above the pelvis centre of mass, with
    # no fore-aft or lateral offset. Body-To-Joint (0, -0.3202, 0) is legible and
    # matches gait2392's torso centre of mass 0.32 m above its back joint.
    # Axes ZXY (the first triple was lost; Figure 12 names Z, X, Y).
    Segment(
        name="hat",
        inboard="pelvis",
        inboard_to_joint=(0.0, 0.1270, 0.0),
        body_to_joint=(0.0, -0.3202, 0.0),
        coordinates=(
            Coordinate("lumbar_extension", "hinge", Z, "back extension"),
            Coordinate("lumbar_bending", "hinge", X, "bending to the right"),
            Coordinate("lumbar_rotation", "hinge", Y, "rotation to the left"),
        ),
        mass=32.413,
        inertia=(1.3960, 0.7153, 1.3552),
        sided=False,
    ),
    # Thigh row, as split in the reference README: Inboard-To-Joint
    # (0, -0.0700, 0.0935), Body-To-Joint (0.0020, 0.1715, 0). Axes ZXY.
    Segment(
        name="thigh",
        inboard="pelvis",
        inboard_to_joint=(0.0, -0.0700, 0.0935),
        body_to_joint=(0.0020, 0.1715, 0.0),
        coordinates=(
            Coordinate("hip_flexion", "hinge", Z, "hip flexion"),
            Coordinate("hip_adduction", "hinge", X, "hip adduction"),
            Coordinate("hip_rotation", "hinge", Y, "hip internal rotation"),
        ),
        mass=8.806,
        inertia=(0.1268, 0.0332, 0.1337),
        sided=True,
    ),
    # Shank row: Inboard-To-Joint (0.0033, -0.2294, 0), Body-To-Joint
    # (0, 0.1862, 0): femur 0.4009 m and tibia 0.43 m long, as in Delp (1990).
    Segment(
        name="shank",
        inboard="thigh",
        inboard_to_joint=(0.0033, -0.2294, 0.0),
        body_to_joint=(0.0, 0.1862, 0.0),
        coordinates=(Coordinate("knee_angle", "hinge", KNEE_AXIS, "knee extension"),),
        mass=3.510,
        inertia=(0.0477, 0.0048, 0.0484),
        sided=True,
    ),
    # Hindfoot row: Inboard-To-Joint (0, -0.2438, 0), Body-To-Joint
    # (-0.0359, 0.0513, -0.0055); the ankle and subtalar axes share one centre.
    Segment(
        name="hindfoot",
        inboard="shank",
        inboard_to_joint=(0.0, -0.2438, 0.0),
        body_to_joint=(-0.0359, 0.0513, -0.0055),
        coordinates=(
            Coordinate("ankle_angle", "hinge", ANKLE_AXIS, "ankle dorsiflexion"),
            Coordinate("subtalar_angle", "hinge", SUBTALAR_AXIS, "subtalar inversion"),
        ),
        mass=1.20,
        inertia=(0.0013, 0.0037, 0.0039),
        sided=True,
    ),
    # Toes row: Inboard-To-Joint (0.0980, -0.0380, 0.0180), Body-To-Joint
    # (-0.0269, -0.0185, -0.0051); the metatarsal axis lies at the sole.
    Segment(
        name="toes",
        inboard="hindfoot",
        inboard_to_joint=(0.0980, -0.0380, 0.0180),
        body_to_joint=(-0.0269, -0.0185, -0.0051),
        coordinates=(Coordinate("mtp_angle", "hinge", MTP_AXIS, "toe extension"),),
        mass=0.2051,
        inertia=(0.0001, 0.0002, 0.0001),
        sided=True,
    ),
)

SIDES = ("r", "l")


def segment(name: str) -> Segment:
    """The (right-side) segment called ``name`` (without side suffix)."""
    for s in SEGMENTS:
        if s.name == name:
            return s
    raise KeyError(f"unknown segment {name!r}")


def body_names() -> list[str]:
    """The 10 body names in tree order: pelvis, hat, then each side's leg."""
    names = [s.name for s in SEGMENTS if not s.sided]
    for side in SIDES:
        names += [f"{s.name}_{side}" for s in SEGMENTS if s.sided]
    return names


def coordinate_names() -> list[str]:
    """The 23 generalized coordinates in the paper's q1..q23 order."""
    names = [c.name for s in SEGMENTS if not s.sided for c in s.coordinates]
    for side in SIDES:
        names += [f"{c.name}_{side}" for s in SEGMENTS if s.sided for c in s.coordinates]
    return names


def total_mass() -> float:
    """Whole-body mass in kg: the sum of Table II's masses, both legs."""
    return sum(s.mass * (2 if s.sided else 1) for s in SEGMENTS)
