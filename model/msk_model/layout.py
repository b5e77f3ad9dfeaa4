"""Where the compiled core finds its parameters and keeps its per-simulation values.

The Python half of the layout in ``csrc/msk_core.h``: the ``msk_core`` numeric that
``mjcf`` writes, the ``mjData.userdata`` slots, the muscle ``actuator_dynprm`` order and
the saved-state rows. ``native.library()`` compares every entry (and the ctypes mirrors of
``msk_options`` / ``msk_result``) with the table the library exports (``msk_layout_*``)
and refuses to load a core that disagrees.
"""

from __future__ import annotations

from collections.abc import Sequence

MAGIC = 7357.0  # numeric "msk_core"[0]: marks a model the callbacks act on
VERSION = 1
MAX_SPRINGS = 10
MAX_LIGAMENTS = 17
MAX_MUSCLES = 64
MUSCLE_NEXT_ROW = 8  # a muscle update's inputs (a, F, u, lmt, vmt, dt) and result (a+, F+)
LIGAMENT_ROW = 7  # per ligament: dof K1 K2 K3 K4 theta1 theta2 (eq. 4)
SAVE_EXTRA = 4  # saved-state rows: time, penalty, peak force, lowest COM so far; the state


def _offsets(sections: Sequence[tuple[str, int]]) -> dict[str, int]:
    out: dict[str, int] = {}
    at = 0
    for name, size in sections:
        out[name] = at
        at += size
    out["size"] = at
    return out


# numeric "msk_core": one section after another; the ligament rows follow "sites"
NUMERIC_SECTIONS: tuple[tuple[str, int], ...] = (
    ("magic", 1), ("version", 1), ("nmuscle", 1), ("muscle0", 1), ("groundact", 1),
    ("nspring", 1), ("nlig", 1),
    ("ground", 10),  # eqs. 1-3: a b y0 cy g0 ga gb kh ch mu
    ("curves", 6),  # fl_width fpe_k fpe_e0 fv_A fv_ecc fv_c
    ("exp_clamp", 1), ("liftoff_fy", 1), ("implicit_ground", 1), ("clear_fy", 1),
    ("ground_pull", 1), ("euler_lock", 1), ("sites", MAX_SPRINGS),
)
NUMERIC = _offsets(NUMERIC_SECTIONS)
"""Offset of each section; ``NUMERIC["size"]`` is where the ligament rows start."""

# mjData.userdata
USERDATA_SECTIONS: tuple[tuple[str, int], ...] = (
    ("anchor", 2 * MAX_SPRINGS),  # the springs' anchor targets x0, z0
    ("grf", 3 * MAX_SPRINGS),  # each spring's world force on the foot
    ("ligament", MAX_LIGAMENTS),  # each ligament torque (eq. 4)
    ("ligament_sq", 1),  # their summed squares (eq. 11's integrand)
    ("fy", 1),  # total vertical ground force
    ("fy_elastic", 1),  # its elastic part
    ("state_forces", 1),  # set to 1: the ground forces of the state itself, not of a step
    ("muscle_next", MUSCLE_NEXT_ROW * MAX_MUSCLES),  # each muscle's update, computed once
)
USERDATA = _offsets(USERDATA_SECTIONS)
NUSERDATA = USERDATA["size"]

# muscle actuator_dynprm, in this order
DYNPRM: tuple[str, ...] = ("f0", "l0", "lst", "pennation", "vmax", "tau_rise", "tau_fall",
                           "tendon_strain", "a_min", "implicit")
DYNPRM_INDEX = {name: i for i, name in enumerate(DYNPRM)}


def expected() -> dict[str, int]:
    """The entries the compiled core exports, by the names it gives them."""
    out = {f"numeric.{k}": v for k, v in NUMERIC.items()}
    out |= {f"userdata.{k}": v for k, v in USERDATA.items()}
    out |= {f"dynprm.{k}": v for k, v in DYNPRM_INDEX.items()}
    out |= {"const.max_spring": MAX_SPRINGS, "const.max_lig": MAX_LIGAMENTS,
            "const.max_muscle": MAX_MUSCLES, "const.muscle_next_row": MUSCLE_NEXT_ROW,
            "const.lig_row": LIGAMENT_ROW, "const.save_extra": SAVE_EXTRA,
            "const.version": VERSION, "const.magic": int(MAGIC)}
    return out
