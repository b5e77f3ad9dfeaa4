"""The committed optimum of the paper's problem (examples/paper-solution.csv, docs/results.md):
its replay reproduces the solve's metrics, and those fall inside the paper's and the
subjects' ranges (Table V, Results)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from msk_model.io import read_excitations
from msk_model.simulate import simulate
from msk_services.problem import JumpProblem
from msk_services.results import jump_metrics
from msk_services.results.metrics import COUNTERMOVEMENT_NOTE_M
from msk_services.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
SOLVED = ROOT / "tests" / "data" / "paper-solution-metrics.json"


@pytest.fixture(scope="module")
def replayed() -> dict[str, Any]:
    problem = JumpProblem(load_spec(EXAMPLES / "paper-squat-jump.json"))
    exc = read_excitations(EXAMPLES / "paper-solution.csv", problem.model)
    # recorded every 5th step, as the solve's final trajectory (solve.finish)
    traj = simulate(problem.model, exc, problem.equilibrium_state, t_end=0.6, record_every=5)
    return jump_metrics(problem.model, traj, problem.standing_height)


def test_the_replay_reproduces_the_solve(replayed: dict[str, Any]) -> None:
    """The CSV holds the solved nodes to 1e-12; a model change that moves the committed
    optimum must come with a new solve (the file says which)."""
    solved = json.loads(SOLVED.read_text())["metrics"]
    for key, value in solved.items():
        if isinstance(value, bool):
            assert replayed[key] is value, key
        else:
            assert replayed[key] == pytest.approx(value, rel=1e-6, abs=1e-6), key


@pytest.mark.parametrize(("key", "lo", "hi"), [
    # the paper's model, 36.9 +- 1.5 cm (issue 10): 35.46 cm at the default step since the
    # perturbed restarts of 2026-12-24 (decision 0048), 0.06 cm inside; in the step limit
    # it is 35.34 cm, 0.06 cm short (docs/results.md, "Step size")
    ("jump_height_m", 0.369 - 0.015, 0.369 + 0.015),
    ("peak_vgrf_n", 1500.0, 2100.0),  # subjects (Results)
    ("peak_foreaft_n", 120.0, 270.0),  # subjects (Results); 268.5 N, 1.5 N inside
    ("liftoff_vcom_mps", 2.0, 2.5),  # subjects, Table V
    ("peak_acom_mps2", 15.0, 19.0),  # subjects, Table V
    ("back_extension_deg", 10.0, 30.0),  # subjects (Figure 12)
    ("knee_angle_r_liftoff_deg", -5.0, 5.0),  # "over-extended ... before leaving the ground"
])
def test_the_optimum_is_inside_the_papers_ranges(replayed: dict[str, Any], key: str,
                                                 lo: float, hi: float) -> None:
    assert lo <= replayed[key] <= hi, (key, replayed[key])


def test_the_optimum_does_not_land_again(replayed: dict[str, Any]) -> None:
    assert replayed["relanded"] is False
    assert np.isfinite(replayed["liftoff_time_s"])


def test_the_optimum_keeps_the_proximal_to_distal_order(replayed: dict[str, Any]) -> None:
    """The paper's order (decision 0026): the committed optimum turns GAS on 20 ms after
    ADM, past the 1 ms that counts as a tie."""
    assert replayed["proximal_to_distal"] is True
    assert replayed["onset_gap_s"] > 0.01


def test_the_optimum_is_a_squat_jump(replayed: dict[str, Any]) -> None:
    """From the static squat it only rises: its COM settles by 1.7 mm (0.7 mm at the
    optimum before 2026-12-24), within the 5 mm past which the report and the dashboard
    name a countermovement, where a start that relaxes first (the ramp to 0.45,
    docs/results.md) dips 30 mm."""
    assert replayed["countermovement_m"] < COUNTERMOVEMENT_NOTE_M
