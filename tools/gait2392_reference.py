"""Musculotendon lengths and moment arms of OpenSim gait2392 over the jumping range.

Uses the ``opensim`` package (pip, >= 4.5) and ../shared/reference/opensim/
gait2392_thelen2003muscle.osim; writes tests/data/gait2392_reference.json, which the test
suite reads (so the tests need neither opensim nor ../shared).

Grid: two base postures, ``neutral`` (all coordinates zero) and ``squat`` (the paper's
Table IV initial posture, right side); from each, one coordinate at a time is swept over
SWEEPS (degrees) with the others held at the base. For every actuator of the paper and
every grid point the file holds the musculotendon length (m) and the moment arm (m, OpenSim's
sign: r = -dL/dq) about each coordinate the actuator spans.

Lumping rule: an actuator made of several gait2392 muscles gets the weighted sums
L = sum w_i L_i and r = sum w_i r_i with w_i = F0_i * share_i / sum(F0 * share) (the
components and shares of tools/derive_muscle_paths.RECIPES).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
OSIM = ROOT / ".." / "shared" / "reference" / "opensim" / "gait2392_thelen2003muscle.osim"
OUT = ROOT / "tests" / "data" / "gait2392_reference.json"
sys.path.insert(0, str(ROOT / "tools"))

from derive_muscle_paths import ORDER, RECIPES  # noqa: E402

SWEEPS: dict[str, list[float]] = {
    "hip_flexion_r": [-15, 0, 15, 30, 45, 60, 75, 90, 100],
    "hip_adduction_r": [-20, -15, -10, -5, 0, 5, 10],
    "hip_rotation_r": [-20, -10, 0, 10, 20],
    "knee_angle_r": [-100, -90, -80, -65, -50, -35, -20, -10, 0],
    "ankle_angle_r": [-30, -20, -10, 0, 10, 20, 30],
    "subtalar_angle_r": [-20, -10, 0, 10, 20],
    "mtp_angle_r": [-10, 0, 10, 20, 30, 40],
    "lumbar_extension": [-30, -20, -10, 0, 10],
    "lumbar_bending": [-15, -7.5, 0, 7.5, 15],
    "lumbar_rotation": [-15, -7.5, 0, 7.5, 15],
}

BASES: dict[str, dict[str, float]] = {
    "neutral": {},
    "squat": {"lumbar_extension": -10.0, "hip_flexion_r": 76.7, "hip_adduction_r": -6.0,
              "hip_rotation_r": 3.0, "knee_angle_r": -80.3, "ankle_angle_r": 28.5,
              "subtalar_angle_r": 2.596, "mtp_angle_r": -0.31},
}


def _spanned(model: Any, state: Any, muscles: list[Any], coords: dict[str, Any]) -> list[str]:
    """Coordinates of SWEEPS with a nonzero moment arm for any muscle at any base posture."""
    out = []
    for cname, coord in coords.items():
        hit = False
        for base in BASES.values():
            _set(model, state, coords, base)
            hit = hit or any(abs(m.computeMomentArm(state, coord)) > 1e-6 for m in muscles)
        if hit:
            out.append(cname)
    return out


def _set(model: Any, state: Any, coords: dict[str, Any], values_deg: dict[str, float]) -> None:
    for cname, coord in coords.items():
        coord.setValue(state, math.radians(values_deg.get(cname, 0.0)), False)
    model.realizePosition(state)


def compute() -> dict[str, Any]:
    """The reference data set (see module docstring)."""
    import opensim as osim

    model = osim.Model(str(OSIM))
    state = model.initSystem()
    cs = model.getCoordinateSet()
    coords = {n: cs.get(n) for n in SWEEPS}
    ms = model.getMuscles()
    f0 = {ms.get(i).getName()[:-2]: ms.get(i).getMaxIsometricForce()
          for i in range(ms.getSize()) if ms.get(i).getName().endswith("_r")}
    acts: dict[str, Any] = {}
    for act in ORDER:
        rec = RECIPES[act]
        muscles = [ms.get(f"{name}_r") for name, _ in rec.components]
        raw = [f0[name] * share for name, share in rec.components]
        w = [x / sum(raw) for x in raw]
        span = _spanned(model, state, muscles, coords)
        sweeps: dict[str, Any] = {}
        for bname, base in BASES.items():
            sweeps[bname] = {}
            for cname in span:
                lengths: list[float] = []
                arms: dict[str, list[float]] = {c: [] for c in span}
                for val in SWEEPS[cname]:
                    _set(model, state, coords, {**base, cname: val})
                    lengths.append(round(sum(
                        wk * m.getLength(state) for wk, m in zip(w, muscles, strict=True)), 6))
                    for c in span:
                        arms[c].append(round(sum(
                            wk * m.computeMomentArm(state, coords[c])
                            for wk, m in zip(w, muscles, strict=True)), 6))
                sweeps[bname][cname] = {"length": lengths, "moment_arm": arms}
        acts[act] = {"components": [f"{n}_r" for n, _ in rec.components],
                     "weights": [round(x, 6) for x in w], "coordinates": span,
                     "sweeps": sweeps}
        print(f"{act}: {span}", flush=True)
    return {
        "source": "OpenSim gait2392_thelen2003muscle.osim (Delp et al. 1990; opensim-models, "
                  "CC BY 3.0), computed by tools/gait2392_reference.py",
        "opensim_version": osim.__version__,
        "units": "lengths and moment arms in m; grid angles in degrees; moment arm "
                 "r = -dL/dq (OpenSim computeMomentArm)",
        "lumping": "L = sum w_i L_i, r = sum w_i r_i, w_i = F0_i * share_i / sum(F0 * share)",
        "bases": BASES,
        "sweeps": SWEEPS,
        "actuators": acts,
    }


def main() -> None:
    data = compute()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(data, separators=(",", ":")) + "\n")
    print(f"wrote {OUT} ({OUT.stat().st_size / 1024:.0f} KB)")


if __name__ == "__main__":
    main()
