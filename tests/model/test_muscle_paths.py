"""Muscle paths of the MuJoCo model against OpenSim gait2392 (tests/data/gait2392_reference.json).

For each actuator and each coordinate it spans, the musculotendon length (tendon length) and
the moment arm r = -dL/dq (central differences of the tendon length) are compared with the
reference over the reference grid (two base postures, one coordinate swept at a time). Run
with ``-s`` to print the per-muscle table of RMS differences.

Residuals that come from the skeleton, not from the paths, and are kept rather than hidden:
- knee: ours is a hinge about an axis tilted 4.6 deg posterior / 2.3 deg distal through a
  fixed centre; gait2392's tibia translates ~1 cm with flexion (Yamaguchi & Zajac splines)
  and the quadriceps act through a moving patellar point, here a cylinder and a fixed
  insertion. Knee-crossing muscles differ by several mm in moment arm.
- ankle: our axis (Figure 3: 22 deg from z in the transverse plane, 8 deg in the frontal plane)
  is ~16 deg away from gait2392's, so muscles with a medial/lateral line of action (peronei,
  tibialis posterior and anterior) get different dorsiflexion moment arms; the subtalar axes
  agree within ~4 deg.
- foot: ankle and subtalar centres coincide (gait2392's subtalar axis passes within ~3 mm
  of the ankle centre, so this costs little); our foot is deeper (mtp ~9 cm below the ankle,
  gait2392 4.4 cm), absorbed by a linear foot map that moves the forefoot points down.
- the via cylinders (GMAXL, GMAXM, ILPSO, HAMS, GAS, quadriceps) replace gait2392's via and
  conditional points, which changes moment arms where the two disagree by design.
- pelvis/back: the trunk muscles' pelvis points are anchored on the back joint; our back joint
  sits 4.6 cm higher above the hips than gait2392's.
- PIRI lumps piriformis, gemelli and quadratus femoris into one straight line (their F0-weighted
  average points); the reference is their weighted moment arms, which no single line matches
  exactly (hip flexion arm up to 9 mm off near neutral; rotation within ~2 mm).
"""

from __future__ import annotations

import json
import math
from functools import cache
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from msk_model import muscles
from msk_model.mjcf import build_mjcf
from msk_model.skeleton import coordinate_names

REF_PATH = Path(__file__).resolve().parents[1] / "data" / "gait2392_reference.json"
H = 1e-5  # rad, finite-difference step

# Per-actuator limits (mm): (RMS moment-arm difference, RMS length difference) over all grid
# points and spanned coordinates; 1.25 x what the committed paths reach + 0.3 mm, rounded up to
# 0.5 mm. Largest: GMAXL/GMAXM (the paper's ischial cylinders lift the moment arm above
# gait2392's in deep hip flexion, by design), DFIN/DFEV/PFEV (ankle axis 16 deg apart).
TOLERANCE_MM: dict[str, tuple[float, float]] = {
    "FDH": (4.0, 2.0), "EDH": (3.5, 1.5), "DFIN": (7.0, 3.5), "DFEV": (6.0, 2.5),
    "PFIN": (5.0, 2.5), "PFEV": (5.5, 3.0), "SOL": (5.0, 2.0), "GAS": (4.0, 3.0),
    "BFSH": (2.0, 1.0), "VAS": (1.5, 0.5), "RF": (3.5, 4.0), "HAMS": (1.5, 1.0),
    "GRA": (4.0, 2.5), "TFL": (4.0, 1.5), "SAR": (1.0, 1.5), "GMAXL": (9.5, 4.0),
    "GMAXM": (4.5, 2.0), "GMEDA": (1.5, 1.0), "GMEDP": (1.5, 1.0), "ADM": (3.0, 2.5),
    "ADLB": (2.0, 1.5), "ILPSO": (3.0, 1.5), "PECT": (0.5, 0.5), "PIRI": (4.5, 2.0),
    "ERCSPN": (0.5, 0.5), "INTOBL": (0.5, 0.5), "EXTOBL": (0.5, 0.5),
}


@cache
def reference() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(REF_PATH.read_text())
    return data


@cache
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(build_mjcf(bare=True))


def _qadr(m: mujoco.MjModel, joint: str) -> int:
    return int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, joint)])


def _side_name(coord: str, side: str) -> str:
    return coord[:-2] + "_" + side if coord.endswith("_r") else coord


def set_posture(m: mujoco.MjModel, d: mujoco.MjData, deg: dict[str, float]) -> None:
    """qpos from named coordinates in degrees (others zero), then kinematics and tendons."""
    d.qpos[:] = 0.0
    for name, val in deg.items():
        d.qpos[_qadr(m, name)] = math.radians(val)
    mujoco.mj_fwdPosition(m, d)


def length_and_arms(m: mujoco.MjModel, d: mujoco.MjData, tendon: str, deg: dict[str, float],
                    coords: list[str]) -> tuple[float, dict[str, float]]:
    """Tendon length (m) and moment arms r = -dL/dq (m) about ``coords`` at posture ``deg``."""
    tid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, tendon)
    set_posture(m, d, deg)
    length = float(d.ten_length[tid])
    arms = {}
    for c in coords:
        lv = []
        for s in (1.0, -1.0):
            set_posture(m, d, {**deg, c: deg.get(c, 0.0) + s * math.degrees(H)})
            lv.append(float(d.ten_length[tid]))
        arms[c] = -(lv[0] - lv[1]) / (2 * H)
    return length, arms


@cache
def comparison() -> dict[str, dict[str, Any]]:
    """Per actuator: RMS moment-arm and length differences (m), worst cases, sample count."""
    ref = reference()
    m = model()
    d = mujoco.MjData(m)
    out: dict[str, dict[str, Any]] = {}
    for act, entry in ref["actuators"].items():
        coords = entry["coordinates"]
        dl, dr = [], []
        per_coord: dict[str, list[float]] = {c: [] for c in coords}
        for bname, sweeps in entry["sweeps"].items():
            base = ref["bases"][bname]
            for cname, sw in sweeps.items():
                for k, val in enumerate(ref["sweeps"][cname]):
                    deg = {**base, cname: val}
                    length, arms = length_and_arms(m, d, f"{act}_r", deg, coords)
                    dl.append(length - sw["length"][k])
                    for c in coords:
                        diff = arms[c] - sw["moment_arm"][c][k]
                        dr.append(diff)
                        per_coord[c].append(diff)
        out[act] = {
            "rms_arm": float(np.sqrt(np.mean(np.square(dr)))),
            "rms_len": float(np.sqrt(np.mean(np.square(dl)))),
            "max_arm": float(np.max(np.abs(dr))),
            "mean_len": float(np.mean(dl)),
            "per_coord": {c: float(np.sqrt(np.mean(np.square(v)))) for c, v in per_coord.items()},
        }
    return out


def test_the_agreement_table_covers_every_actuator() -> None:
    """The comparison covers each of Table III's 27 actuators, every one with a tolerance,
    and its per-coordinate figures make up its overall RMS (each coordinate is sampled at
    every grid point). The table prints with ``pytest -s``."""
    rows = comparison()
    assert set(rows) == set(TOLERANCE_MM) == set(muscles.ACTUATORS)
    print("\nactuator  RMS arm [mm]  max arm [mm]  RMS len [mm]  mean len [mm]  per coord RMS arm")
    for act, r in rows.items():
        pc = " ".join(f"{c.removesuffix('_r').replace('_angle', '')}={v * 1e3:.1f}"
                      for c, v in r["per_coord"].items())
        print(f"{act:8s} {r['rms_arm'] * 1e3:10.1f} {r['max_arm'] * 1e3:13.1f} "
              f"{r['rms_len'] * 1e3:13.1f} {r['mean_len'] * 1e3:13.1f}   {pc}")
        per = np.array(list(r["per_coord"].values()))
        assert per.size > 0 and np.all(np.isfinite(per)), act
        assert r["rms_arm"] == pytest.approx(float(np.sqrt(np.mean(per**2))), rel=1e-9), act
        assert r["rms_arm"] <= r["max_arm"] and abs(r["mean_len"]) <= r["rms_len"] + 1e-15, act


@pytest.mark.parametrize("act", list(json.loads(REF_PATH.read_text())["actuators"]))
def test_agreement_with_gait2392(act: str) -> None:
    """RMS moment-arm and length differences stay within the per-muscle limits."""
    r = comparison()[act]
    tol_arm, tol_len = TOLERANCE_MM[act]
    assert r["rms_arm"] * 1e3 <= tol_arm, f"{act}: RMS moment-arm diff {r['rms_arm'] * 1e3:.1f} mm"
    assert r["rms_len"] * 1e3 <= tol_len, f"{act}: RMS length diff {r['rms_len'] * 1e3:.1f} mm"


def _fine_sweep(coord: str) -> np.ndarray:
    """1-degree sweep over the reference grid's range of ``coord`` (the jumping range)."""
    vals = reference()["sweeps"][coord]
    return np.arange(min(vals), max(vals) + 0.5, 1.0)


@pytest.mark.parametrize("act", list(json.loads(REF_PATH.read_text())["actuators"]))
def test_lengths_continuous(act: str) -> None:
    """No length jump (wrap snapping, endpoint inside a cylinder) on 1-degree sweeps of every
    spanned coordinate from both base postures: neighbours differ by < 2 mm and the second
    difference (departure from the local trend) stays < 0.3 mm."""
    ref = reference()
    m = model()
    d = mujoco.MjData(m)
    tid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, f"{act}_r")
    for bname, base in ref["bases"].items():
        for coord in ref["actuators"][act]["coordinates"]:
            lengths = []
            for v in _fine_sweep(coord):
                set_posture(m, d, {**base, coord: float(v)})
                lengths.append(float(d.ten_length[tid]))
            dl = np.diff(lengths)
            d2 = np.diff(lengths, 2)
            assert np.max(np.abs(dl)) < 2e-3, f"{act} {bname} {coord}: step {np.max(np.abs(dl))}"
            assert np.max(np.abs(d2)) < 3e-4, f"{act} {bname} {coord}: kink {np.max(np.abs(d2))}"


def _random_postures(n: int, seed: int = 3) -> list[dict[str, float]]:
    """Postures with independent right and left legs inside the reference ranges (deg)."""
    rng = np.random.default_rng(seed)
    sweeps = reference()["sweeps"]
    out = []
    for _ in range(n):
        deg: dict[str, float] = {}
        for c, vals in sweeps.items():
            for side in ("r", "l"):
                name = _side_name(c, side)
                if name in deg:
                    continue
                deg[name] = float(rng.uniform(min(vals), max(vals)))
        out.append(deg)
    return out


def test_left_is_mirror_of_right() -> None:
    """Every left tendon has the right tendon's length at the mirrored posture (legs swapped,
    lumbar bending and rotation negated)."""
    m = model()
    d = mujoco.MjData(m)
    names = coordinate_names()
    acts = list(reference()["actuators"])
    for deg in _random_postures(12):
        mirrored: dict[str, float] = {}
        for k, v in deg.items():
            if k.endswith("_r"):
                mirrored[k[:-2] + "_l"] = v
            elif k.endswith("_l"):
                mirrored[k[:-2] + "_r"] = v
            else:
                mirrored[k] = -v if k in ("lumbar_bending", "lumbar_rotation") else v
        assert set(mirrored) <= set(names)
        set_posture(m, d, deg)
        right = {a: float(d.ten_length[m.tendon(f"{a}_r").id]) for a in acts}
        set_posture(m, d, mirrored)
        left = {a: float(d.ten_length[m.tendon(f"{a}_l").id]) for a in acts}
        for a in acts:
            assert left[a] == pytest.approx(right[a], abs=1e-9), a


def test_lengths_continuous_on_random_paths() -> None:
    """No length jump along straight lines in joint space from the squat posture to random
    postures (all coordinates move at once), 200 steps each."""
    ref = reference()
    m = model()
    d = mujoco.MjData(m)
    squat = {k: v for k, v in ref["bases"]["squat"].items()}
    squat.update({_side_name(k, "l"): v for k, v in ref["bases"]["squat"].items()
                  if k.endswith("_r")})
    for target in _random_postures(10, seed=11):
        lengths = []
        for t in np.linspace(0.0, 1.0, 201):
            deg = {k: (1 - t) * squat.get(k, 0.0) + t * target[k] for k in target}
            set_posture(m, d, deg)
            lengths.append(np.array(d.ten_length))
        dl = np.abs(np.diff(np.array(lengths), axis=0))
        d2 = np.abs(np.diff(np.array(lengths), 2, axis=0))
        assert dl.max() < 2e-3 and d2.max() < 3e-4, (dl.max(), d2.max())
