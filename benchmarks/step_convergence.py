"""How the jump's numbers converge as the integration step shrinks.

Replays excitation files (``msk simulate``'s CSV: time plus 27 or 54 muscles) from the
static squat at the step ``dt`` and at ``dt / 2``, ``dt / 4``, ... and prints, per step,
the objective (eq. 10 minus eq. 11), the jump, the centre of mass's vertical velocity at
the scoring instant (the feet clear the ground) and the lift-off time. From the last
three steps it estimates the order of convergence p (log2 of the ratio of successive
differences) and the limit as the step goes to zero (Richardson:
J(h) - (J(2h) - J(h)) / (2^p - 1), h the finest step); the error of each step is its
value less that limit.

The integrator is first order (docs/decisions/0006-integrator.md), so p should come out
near 1; a p far from 1 means the differences are not yet in the asymptotic range and the
limit is not to be trusted.

Run: ``PYTHONPATH=model .venv/bin/python benchmarks/step_convergence.py [--json]
[--levels 4] [--late-force] [FILE ...]`` (default: examples/paper-solution.csv and
examples/extensor-burst.csv; about 30 s on one core). See docs/results.md, "Step size".
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from msk_model import ModelOptions, load_model, objective
from msk_model.io import read_excitations
from msk_model.posture import equilibrium, standing_com_height
from msk_model.simulate import SimStatus
from msk_model.step_check import finer_steps, replay_at_finer_steps, richardson

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_FILES = (ROOT / "examples" / "paper-solution.csv", ROOT / "examples" / "extensor-burst.csv")
T_END = 0.6  # s, as the paper's problem
MEASURES = ("objective_m", "jump_height_m", "score_vcom_mps", "liftoff_time_s")


def convergence(path: Path, dt: float, levels: int, *, early_muscle_force: bool = True
                ) -> dict[str, Any]:
    """Replays at dt / 2^k, k < levels (``msk_model.step_check``), with each measure's
    order, limit and errors; raises on divergence. ``early_muscle_force=False``: the step
    applies the muscle forces of its start, as before decision 0042."""
    model = load_model(ModelOptions(timestep=dt, early_muscle_force=early_muscle_force))
    exc = read_excitations(path, model)
    standing = standing_com_height(model)
    results = replay_at_finer_steps(model, exc, equilibrium(model).state, t_end=T_END,
                                    levels=levels)
    rows = []
    for step, res in zip(finer_steps(dt, levels), results, strict=True):
        if res.status == SimStatus.DIVERGED:
            raise RuntimeError(f"{path.name} at dt={step:g}: {res.message}")
        rows.append({"dt_s": step,
                     "objective_m": objective.objective(res, standing),
                     "jump_height_m": objective.jump_height(res, standing),
                     "score_vcom_mps": res.com_vy,
                     "liftoff_time_s": res.liftoff_time})
    summary: dict[str, Any] = {}
    for m in MEASURES:
        vals = [r[m] for r in rows]
        if any(v is None for v in vals):
            continue
        p, limit = richardson(vals)
        summary[m] = {"order": p, "limit": limit, "error_at_dt": vals[0] - limit}
    return {"file": path.name, "rows": rows, "summary": summary}


def _print(result: dict[str, Any]) -> None:
    print(f"\n{result['file']}")
    print(f"{'dt (s)':>10} {'objective (cm)':>15} {'jump (cm)':>10} {'vcom (m/s)':>11} "
          f"{'lift-off (s)':>12}")
    for r in result["rows"]:
        print(f"{r['dt_s']:>10.3g} {100 * r['objective_m']:>15.4f} "
              f"{100 * r['jump_height_m']:>10.4f} {r['score_vcom_mps']:>11.5f} "
              f"{r['liftoff_time_s']:>12.5f}")
    for m, s in result["summary"].items():
        scale, unit = (100.0, "cm") if m.endswith("_m") else (1.0, m.rsplit("_", 1)[-1])
        print(f"  {m}: order {s['order']:.2f}, limit {scale * s['limit']:.4f} {unit}, "
              f"error at the first step {scale * s['error_at_dt']:+.4f} {unit}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", type=Path, default=list(DEFAULT_FILES))
    ap.add_argument("--dt", type=float, default=ModelOptions().timestep,
                    help="the coarsest step, s (default: the model's)")
    ap.add_argument("--levels", type=int, default=4, help="steps dt / 2^k, k < levels (>= 3)")
    ap.add_argument("--late-force", action="store_true",
                    help="apply the muscle forces of the step's start (before decision 0042)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.levels < 3:
        ap.error("--levels must be at least 3")
    results = [convergence(f, args.dt, args.levels, early_muscle_force=not args.late_force)
               for f in args.files]
    if args.json:
        json.dump(results, sys.stdout, indent=2)
        print()
    else:
        for r in results:
            _print(r)
    return 0


if __name__ == "__main__":
    sys.exit(main())
