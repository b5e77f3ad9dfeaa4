"""Ablation of the model changes of December 2026 (docs/results.md): undo one change at a
time and re-optimize, warm-started from the solved optimum, for a fixed number of SQP
iterations; prints the jump each variant reaches.

    python benchmarks/ablation.py --solution runs/paper/excitations.csv [--iterations 20]

Variants: the paper problem as it stands; Table III's F0 as printed (strength calibration
undone, through spec strength factors 1 / muscles.CALIBRATION); no passive MTP stiffness
or damping; the former forefoot (100 N m/rad, chosen by a screen, docs/decisions/0018); the
former active force-length width 0.45.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from msk_model.io import read_excitations
from msk_model.muscles import CALIBRATION
from msk_services.evaluators import LocalEvaluator
from msk_services.oracle import JumpOracle
from msk_services.problem import JumpProblem
from msk_services.solve import solve
from msk_services.spec import InitialGuess, ProblemSpec, load_spec

ROOT = Path(__file__).resolve().parents[1]

VARIANTS: dict[str, dict[str, Any]] = {
    "as solved": {},
    "Table III F0 (no calibration)": {
        "strength_scale": {k: round(1.0 / v, 6) for k, v in CALIBRATION.items()}},
    "no passive forefoot (MTP stiffness and damping 0)": {
        "mtp_stiffness_nm_per_rad": 0.0, "mtp_damping_nms_per_rad": 0.0},
    "former forefoot (100 N m/rad, no damping)": {
        "mtp_stiffness_nm_per_rad": 100.0, "mtp_damping_nms_per_rad": 0.0},
    "force-length width 0.45": {"force_length_width": 0.45},
}


def warm_spec(base: ProblemSpec, model: dict[str, Any], x: np.ndarray) -> ProblemSpec:
    guess = InitialGuess(kind="values", values=x.reshape(base.nodes, -1).tolist())
    return base.model_copy(update={"model": base.model.model_copy(update=model),
                                   "initial_guess": guess})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(ROOT / "examples" / "paper-squat-jump.json"))
    ap.add_argument("--solution", required=True, help="excitations.csv of the solved jump")
    ap.add_argument("--iterations", type=int, default=20)
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args()
    base = load_spec(args.spec)
    problem = JumpProblem(base)
    exc = read_excitations(Path(args.solution), problem.model)
    x = problem.unknowns_of(np.stack([exc.at(t) for t in problem.node_times]))
    evaluator = LocalEvaluator(args.workers)
    rows = []
    for name, model in VARIANTS.items():
        spec = warm_spec(base, model, x)
        t = time.perf_counter()
        with tempfile.TemporaryDirectory() as tmp:
            result = solve(spec, evaluator, Path(tmp), max_iterations=args.iterations)
            oracle = JumpOracle(spec, evaluator)
            out = oracle.evaluate(result.x).outcome
            start = oracle.evaluate(np.clip(x, 0, 1)).outcome
        rows.append({"variant": name, "start_cm": 100 * start.jump_height_m,
                     "after_cm": 100 * out.jump_height_m, "iterations": result.iterations,
                     "status": result.status.value, "wall_s": time.perf_counter() - t})
        print(json.dumps(rows[-1]), flush=True)


if __name__ == "__main__":
    main()
