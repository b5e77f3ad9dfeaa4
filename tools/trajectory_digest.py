"""A digest of one simulated jump, every recorded step: to show that a change of the
build or of MuJoCo's options leaves the results unchanged to the last bit.

Usage: ``python tools/trajectory_digest.py [EXCITATIONS.csv] [--t-end S]`` (default:
examples/paper-solution.csv, 0.6 s). Run it before and after the change and compare the
first line; the second prints the jump, its steps and its status. The digest covers each
trajectory array's bytes (time, q, qdot, excitations, activations, forces, ground
forces, centre of mass, ligament torques) in name order.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from msk_model.fingerprint import trajectory_sha256
from msk_model.io import read_excitations
from msk_model.model import load_model
from msk_model.posture import equilibrium
from msk_model.simulate import simulate

DEFAULT = Path(__file__).resolve().parents[1] / "examples" / "paper-solution.csv"


def digest(excitations: Path, t_end: float) -> tuple[str, str]:
    """(sha256 of the recorded arrays, a line with the jump, steps and status)."""
    model = load_model()
    exc = read_excitations(excitations, model)
    tr = simulate(model, exc, equilibrium(model).state, t_end=t_end, record_every=1)
    arrays = sum(isinstance(v, np.ndarray) for v in vars(tr).values())
    r = tr.result
    return trajectory_sha256(tr), (f"height {r.height!r} m, {r.steps} steps, "
                                   f"{r.status.value}, {arrays} arrays")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("excitations", nargs="?", type=Path, default=DEFAULT)
    ap.add_argument("--t-end", type=float, default=0.6)
    args = ap.parse_args()
    sha, line = digest(args.excitations, args.t_end)
    print(sha)
    print(line)


if __name__ == "__main__":
    main()
