"""The solved jump of examples/paper-solution.csv replayed once per session, and five
postures spread over it, for the tests of the model exports."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

from msk_model import JumpModel
from msk_model.io import read_excitations
from msk_model.posture import equilibrium
from msk_model.simulate import Trajectory, simulate

SOLUTION = Path(__file__).resolve().parents[1] / "examples" / "paper-solution.csv"


@cache
def paper_jump(model: JumpModel) -> Trajectory:
    """The replay from the squat to 0.6 s (push-off and flight), every 2 ms."""
    return simulate(model, read_excitations(SOLUTION, model), equilibrium(model).state,
                    t_end=0.6, record_every=10)


def five_postures(model: JumpModel) -> dict[str, np.ndarray]:
    """qpos (23,) at the squat, 0.1 s, 0.2 s, lift-off and 0.1 s into the flight."""
    tr = paper_jump(model)
    liftoff = tr.result.liftoff_time
    assert liftoff is not None and 0.2 < liftoff < 0.45, "the solved jump must leave"
    times = {"squat": 0.0, "t=0.1 s": 0.1, "t=0.2 s": 0.2, "lift-off": liftoff,
             "flight": liftoff + 0.1}
    return {k: tr.q[int(np.argmin(np.abs(tr.time - t)))].copy() for k, t in times.items()}
