"""solve() returns the solution; writing it is a separate step (a one-iteration solve of a
two-node problem, fast enough for the quick loop)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from msk_model import objective
from msk_services.evaluators import LocalEvaluator
from msk_services.results import EXPORTS
from msk_services.solve import JumpSolution, RunDirError, solve
from msk_services.spec import OptimizerSpec, ProblemSpec
from msk_services.sqp import Status
from tests.summaries import assert_summary_round_trips

SPEC = ProblemSpec(name="two-nodes", nodes=2, node_spacing_s=0.15, time_limit_s=0.3,
                   optimizer=OptimizerSpec(max_iterations=1))


@pytest.fixture(scope="module")
def solution() -> JumpSolution:
    ev = LocalEvaluator(2)
    try:
        return solve(SPEC, ev)
    finally:
        ev.close()


def test_a_solve_without_a_run_directory_writes_nothing(solution: JumpSolution,
                                                        tmp_path: Path) -> None:
    assert solution.status is Status.ITERATION_LIMIT and solution.iterations == 1
    assert solution.x.shape == (SPEC.n_unknowns,) and np.all((solution.x >= 0) & (solution.x <= 1))
    assert solution.sims > SPEC.n_unknowns and solution.wall_s > 0
    with pytest.raises(RunDirError):
        solve(SPEC, LocalEvaluator(1), resume=True)


def test_the_solution_holds_the_recorded_jump_and_its_numbers(solution: JumpSolution) -> None:
    traj = solution.trajectory
    assert solution.node_excitations.shape == (SPEC.nodes, 54)
    assert traj.time[0] == 0.0 and traj.time[-1] == pytest.approx(SPEC.time_limit_s, abs=1e-3)
    standing = solution.standing_com_height_m
    assert solution.outcome.jump_height_m == objective.jump_height(traj.result, standing)
    assert solution.metrics["jump_height_m"] == solution.outcome.jump_height_m
    assert tuple(solution.exports) == EXPORTS
    summary = solution.summary()
    assert summary["status"] == "iteration_limit" and summary["iterations"] == 1
    assert summary["objective"] == -solution.f and summary["sims"] == solution.sims
    assert summary["sim_status"] == traj.result.status.value
    assert_summary_round_trips(json.loads(json.dumps(summary)), summary)


def test_write_puts_result_json_and_the_exports_in_the_folder(solution: JumpSolution,
                                                             tmp_path: Path) -> None:
    path = solution.write(tmp_path, report=False)
    assert path == tmp_path / "result.json"
    assert_summary_round_trips(json.loads(path.read_text()), solution.summary())
    for name in EXPORTS:
        assert (tmp_path / name).read_text() == solution.exports[name], name
    history = json.loads((tmp_path / "history.json").read_text())
    assert [h["iteration"] for h in history] == [1]
    assert not (tmp_path / "report.html").exists() and not (tmp_path / "state.npz").exists()


def test_the_solution_carries_its_step_check(solution: JumpSolution) -> None:
    """The optimum replayed at dt/2 and dt/4: first order, and the error is the value at
    the solve's step less Richardson's limit (results/step.py)."""
    m = solution.metrics
    assert m["step_check"] == "ok" and m["step_check_dt_s"] == solution.model.options.timestep
    assert m["objective_at_step_m"] == pytest.approx(-solution.f, rel=1e-9)
    assert 0.7 < m["step_order"] < 1.3
    assert m["objective_step_error_m"] == pytest.approx(
        m["objective_at_step_m"] - m["objective_step_limit_m"], abs=1e-15)
    assert m["jump_height_step_error_m"] == pytest.approx(
        m["jump_height_m"] - m["jump_height_step_limit_m"], abs=1e-15)
    # the quarter step lies between the half step and the limit
    lo, hi = sorted((m["objective_half_step_m"], m["objective_step_limit_m"]))
    assert lo <= m["objective_quarter_step_m"] <= hi
    assert solution.summary()["jump_height_step_limit_m"] == m["jump_height_step_limit_m"]
