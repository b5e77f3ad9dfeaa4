"""Passive joint torques: ligaments (eq. 4) on the 17 joint coordinates q7..q23, and the
joint damping of eq. 5.

T(q) = K1 exp(K2 (q - theta2)) + K3 exp(K4 (q - theta1)), q in radians, T in N m.
Coefficients: Anderson (1999) dissertation, as tabulated for gait2392's
coordinates (shared/reference/derived/passive_joint_torques_anderson1999.csv).
gait2392's sign conventions equal this model's for every coordinate below
(hip flexion, adduction and internal rotation positive; knee extension,
ankle dorsiflexion, subtalar inversion and toe extension positive; lumbar
extension, bending to the right and rotation to the left positive), and the
left-side axes are mirrored, so one row serves both sides. Eq. 4's k0 is zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from msk_model.options import ModelOptions
from msk_model.skeleton import SIDES


@dataclass(frozen=True)
class LigamentCurve:
    """eq. 4 coefficients: theta1 is the lower and theta2 the upper soft limit."""

    k1: float
    k2: float
    k3: float
    k4: float
    theta1: float
    theta2: float

    def torque(self, q: float) -> float:
        """Ligament torque in N m at coordinate value ``q`` (rad)."""
        return self.k1 * math.exp(self.k2 * (q - self.theta2)) + self.k3 * math.exp(
            self.k4 * (q - self.theta1)
        )


CURVES: dict[str, LigamentCurve] = {
    "lumbar_extension": LigamentCurve(-0.35, 30.72, 0.25, -20.36, -0.5235987756, 0.17),
    "lumbar_bending": LigamentCurve(-0.25, 20.36, 0.25, -20.36, -0.3490658504, 0.3490658504),
    "lumbar_rotation": LigamentCurve(-0.25, 20.36, 0.25, -20.36, -0.3490658504, 0.3490658504),
    "hip_flexion": LigamentCurve(-2.44, 5.05, 1.51, -21.88, -0.6981, 1.81),
    "hip_adduction": LigamentCurve(-0.03, 14.94, 0.03, -14.94, -0.5, 0.5),
    "hip_rotation": LigamentCurve(-0.03, 14.94, 0.03, -14.94, -0.92, 0.92),
    "knee_angle": LigamentCurve(-6.09, 33.94, 11.03, -11.33, -2.4, 0.13),
    "ankle_angle": LigamentCurve(-2.03, 38.11, 0.18, -12.12, -0.74, 0.52),
    "subtalar_angle": LigamentCurve(-60.21, 16.32, 60.21, -16.32, -0.65, 0.65),
    "mtp_angle": LigamentCurve(-0.9, 14.87, 0.18, -70.08, 0.0, 1.1344640138),
}


def ligament_coordinates() -> list[str]:
    """The 17 coordinates that carry ligament torques, in q7..q23 order."""
    names = ["lumbar_extension", "lumbar_bending", "lumbar_rotation"]
    leg = ["hip_flexion", "hip_adduction", "hip_rotation", "knee_angle", "ankle_angle",
           "subtalar_angle", "mtp_angle"]
    for side in SIDES:
        names += [f"{n}_{side}" for n in leg]
    return names


def curve_for(coordinate: str) -> LigamentCurve:
    """The eq. 4 curve for a coordinate name (side suffix optional)."""
    base = coordinate[:-2] if coordinate[-2:] in ("_r", "_l") else coordinate
    return CURVES[base]


def joint_damping(options: ModelOptions, coordinate: str) -> float:
    """Eq. 5's eta (N m s/rad) at a joint coordinate: T_damp = -eta qdot, with the MTP
    joints' extra damping (docs/decisions/0018-forefoot.md). MuJoCo applies it as joint
    damping, implicitly in its Euler step; the pelvis dofs have none."""
    base = coordinate[:-2] if coordinate[-2:] in ("_r", "_l") else coordinate
    return options.damping + (options.mtp_damping if base == "mtp_angle" else 0.0)
