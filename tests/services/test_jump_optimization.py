"""The optimizer on the real model: gradients, determinism, resume, progress."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from msk_services.evaluators import LocalEvaluator, SerialEvaluator
from msk_services.oracle import JumpOracle
from msk_services.problem import EXTENSORS
from msk_services.solve import solve
from msk_services.spec import Constraint, InitialGuess, ProblemSpec
from msk_services.sqp import SQPState, Status
from tests.summaries import assert_summary_round_trips


@pytest.fixture(scope="module")
def evaluator() -> LocalEvaluator:
    return LocalEvaluator(2)


def test_specs_sharing_a_model_start_from_their_own_guesses(small_spec: ProblemSpec,
                                                            evaluator: LocalEvaluator) -> None:
    """Specs of one key share the process's JumpProblem (the model is built once), but
    each starts from its own initial guess: a study's variants that differ only in their
    start, or two jobs on one coordinator. Before, the second started from the first's."""
    flat = small_spec.model_copy(update={"initial_guess": InitialGuess(kind="constant",
                                                                       value=0.3)})
    assert flat.key() == small_spec.key()
    ramp, const = JumpOracle(small_spec, evaluator), JumpOracle(flat, evaluator)
    assert ramp.problem is const.problem
    assert np.all(const.initial_guess() == 0.3)
    assert not np.array_equal(ramp.initial_guess(), const.initial_guess())
    bounded = flat.model_validate({**flat.model_dump(), "excitation_bounds": [
        {"muscle": "GAS", "to_s": 0.08, "upper": 0.1}]})
    x0 = JumpOracle(bounded, evaluator).initial_guess()
    _lb, ub = bounded.bounds()
    assert np.all(x0 <= ub) and np.count_nonzero(x0 == 0.1) == 2  # GAS at 0 and 0.08 s


def test_a_perturbed_start_is_seeded_and_stays_in_the_bounds(small_spec: ProblemSpec,
                                                             evaluator: LocalEvaluator) -> None:
    """initial_guess.perturbation moves every unknown by a seeded uniform draw within the
    half-width, clipped into the bounds (decision 0048): one seed gives one start, another
    seed another, and a muscle held at 0 stays there."""
    bounded = small_spec.model_validate({**small_spec.model_dump(), "excitation_bounds": [
        {"muscle": "GAS", "to_s": 0.08, "upper": 0.0}]})
    lb, ub = bounded.bounds()
    plain = JumpOracle(bounded, evaluator).initial_guess()

    def start(perturbation: float, seed: int) -> np.ndarray:
        guess = bounded.initial_guess.model_copy(
            update={"perturbation": perturbation, "seed": seed})
        return JumpOracle(bounded.model_copy(update={"initial_guess": guess}),
                          evaluator).initial_guess()

    assert np.array_equal(start(0.0, 7), plain)
    a, b = start(0.05, 1), start(0.05, 2)
    assert np.array_equal(a, start(0.05, 1)) and not np.array_equal(a, b)
    for x in (a, b):
        assert np.all(x >= lb) and np.all(x <= ub)
        assert np.abs(x - plain).max() <= 0.05 + 1e-15
        inside = (plain > lb + 0.05) & (plain < ub - 0.05)
        assert np.all(x[inside] != plain[inside])
    assert np.all(a[ub == 0.0] == 0.0)


@pytest.mark.slow
def test_node_start_gradient_equals_the_gradient_from_t0(small_spec: ProblemSpec,
                                                         evaluator: LocalEvaluator) -> None:
    """Starting each perturbation at its node changes nothing but the cost."""
    x = JumpOracle(small_spec, evaluator).initial_guess()
    fast = JumpOracle(small_spec, evaluator)
    g_fast, _ = fast.gradient(x)
    slow = JumpOracle(small_spec, evaluator, node_start=False)
    g_slow, _ = slow.gradient(x)
    assert np.array_equal(g_fast, g_slow)
    # with 4 nodes only the last two start later (at 0.08 and 0.16 s): about 16 %
    assert fast.stats.steps < 0.9 * slow.stats.steps
    assert fast.stats.node_start_saving > 0.1


@pytest.mark.slow
def test_forward_differences_agree_with_central_differences(small_spec: ProblemSpec,
                                                            evaluator: LocalEvaluator) -> None:
    """On the components that matter (the largest), forward differences at the
    spec's step agree with central differences at a tenth of it. The push is cut
    at 0.25 s, before the feet leave the ground: contact events that make the
    objective steep (a toe brushing the ground after lift-off) are not what this
    checks."""
    spec = small_spec.model_copy(update={"time_limit_s": 0.25})
    oracle = JumpOracle(spec, evaluator)
    x = oracle.initial_guess()
    g, _ = oracle.gradient(x)
    top = np.argsort(-np.abs(g))[:6]
    h = spec.optimizer.fd_step / 10
    for i in top:
        lo, hi = x.copy(), x.copy()
        lo[i] = max(x[i] - h, 0.0)
        hi[i] = min(x[i] + h, 1.0)
        f_lo, _ = oracle.value(lo)
        f_hi, _ = oracle.value(hi)
        central = (f_hi - f_lo) / (hi[i] - lo[i])
        assert np.sign(central) == np.sign(g[i])
        assert g[i] == pytest.approx(central, rel=0.25, abs=2e-4), i


@pytest.mark.slow
def test_a_short_optimization_raises_the_jump(small_spec: ProblemSpec,
                                              evaluator: LocalEvaluator, tmp_path: Path) -> None:
    heights: list[float] = []
    result = solve(small_spec, evaluator, tmp_path,
                   on_progress=lambda p: heights.append(p.jump_height_m) and None)
    first = JumpOracle(small_spec, evaluator)
    h0 = first.evaluate(first.initial_guess()).outcome.jump_height_m
    assert result.iterations == 2 and result.status is Status.ITERATION_LIMIT
    assert len(heights) == 2
    assert heights[-1] > h0 + 0.005  # at least 5 mm higher after two iterations
    assert (tmp_path / "state.npz").exists() and (tmp_path / "spec.json").exists()


WHAT_IFS: dict[str, dict[str, object]] = {
    "stronger vasti": {"strength_scale": {"VAS": 1.2}},
    "stronger plantarflexors": {"strength_scale": {"SOL": 1.5, "GAS": 1.5}},
    "narrow force-length curve": {"force_length_width": 0.45},
    "wide force-length curve": {"force_length_width": 1.0},
    "slow activation rise": {"tau_rise_s": 0.05},
    "free toes": {"mtp_stiffness_nm_per_rad": 0.0, "mtp_damping_nms_per_rad": 0.0},
    "slippery ground": {"ground": {"mu": 0.3}},
    # half as strong: the start is still on the ground at the time limit (no lift-off)
    "weak extensors": {"strength_scale": dict.fromkeys(
        ("SOL", "GAS", "VAS", "HAMS", "GMAXL", "GMAXM", "ADM", "ERCSPN"), 0.5)},
}


@pytest.mark.slow
@pytest.mark.parametrize("model", WHAT_IFS.values(), ids=WHAT_IFS.keys())
def test_every_what_if_optimizes_like_the_base_problem(small_spec: ProblemSpec,
                                                       evaluator: LocalEvaluator,
                                                       model: dict[str, object]) -> None:
    """Another strength, another curve, another activation, forefoot or ground: each
    takes an accepted step on every one of its iterations and raises the objective, as
    the base problem does. A what-if that stops after its first step (a kinked
    objective once stopped one before it began) fails here."""
    spec = small_spec.model_validate({**small_spec.model_dump(), "model": model,
                                      "optimizer": {**small_spec.optimizer.model_dump(),
                                                    "max_iterations": 4}})
    start = JumpOracle(spec, evaluator)
    objective0 = start.evaluate(start.initial_guess()).outcome.objective
    result = solve(spec, evaluator)
    assert result.status is Status.ITERATION_LIMIT, result.message
    assert result.iterations == 4
    objectives = [it.objective for it in result.optimization.history]
    assert all(b > a for a, b in zip([objective0, *objectives[:-1]], objectives, strict=True))
    assert -result.optimization.f > objective0 + 0.01  # at least 1 cm in four steps


@pytest.mark.slow
def test_a_solve_keeps_its_excitation_bounds(small_spec: ProblemSpec,
                                            evaluator: LocalEvaluator) -> None:
    """The start is clipped into the bounds and every iterate stays inside them, while
    the solve still optimizes (two accepted steps that raise the jump)."""
    spec = small_spec.model_validate({**small_spec.model_dump(), "excitation_bounds": [
        {"muscle": "GAS", "to_s": 0.08, "upper": 0.0},
        {"muscle": "VAS", "from_s": 0.08, "to_s": 0.24, "lower": 0.7}]})
    lb, ub = spec.bounds()
    iterates: list[np.ndarray] = []
    result = solve(spec, evaluator,
                   on_progress=lambda p: iterates.append(np.asarray(p.iterate)) and None)
    assert result.iterations == 2 and len(iterates) == 2
    for x in [*iterates, result.x]:
        assert np.all(x >= lb) and np.all(x <= ub)
    start = JumpOracle(spec, evaluator)
    x0 = start.initial_guess()
    assert result.metrics["jump_height_m"] > start.evaluate(x0).outcome.jump_height_m + 1e-3
    # the gradient's probes stay inside the bounds; an unknown they fix costs no run
    rows, _steps, batch = start._perturbations(x0, start.evaluate(x0), 0.01)
    assert batch is not None
    assert np.all(batch.controls >= lb) and np.all(batch.controls <= ub)
    fixed = np.flatnonzero(ub <= lb)
    assert fixed.size == 2 and not set(fixed.tolist()) & set(rows)  # GAS at 0 and 0.08 s
    vas = [k * 27 + 9 for k in (1, 2, 3)]
    assert all(x0[i] >= 0.7 for i in vas)


@pytest.mark.slow
def test_a_countermovement_bound_makes_a_squat_jump(small_spec: ProblemSpec,
                                                   evaluator: LocalEvaluator) -> None:
    """A start that relaxes for 0.16 s sinks 11 mm before its push. With the paper's
    protocol as a constraint (``countermovement_m`` <= 2 mm) three iterations make it a
    squat jump. The lowest centre of mass is carried into node-start perturbations, so
    their constraint gradient equals the one from t = 0 to the bit."""
    names = [n[:-2] for n in JumpOracle(small_spec, evaluator).problem.model.muscle_names]
    x = np.full((small_spec.nodes, 27), 0.05)
    x[2:, [j for j, n in enumerate(names[:27]) if n in EXTENSORS]] = 0.6
    spec = small_spec.model_copy(update={
        "optimizer": small_spec.optimizer.model_copy(update={"max_iterations": 3}),
        "initial_guess": InitialGuess(kind="values", values=x.tolist()),
        "constraints": [Constraint(quantity="countermovement_m", upper=0.002)]})
    oracle = JumpOracle(spec, evaluator)
    x0 = oracle.initial_guess()
    assert oracle.evaluate(x0).outcome.countermovement_m > 0.01
    _g, A = oracle.gradient(x0)
    _g, A_t0 = JumpOracle(spec, evaluator, node_start=False).gradient(x0)
    assert np.array_equal(A, A_t0) and np.any(A != 0)
    result = solve(spec, evaluator)
    assert result.iterations == 3
    assert result.metrics["countermovement_m"] <= 0.002 + 1e-5
    [shown] = result.summary()["constraints"]  # result.json, the report, the dashboard
    assert shown["quantity"] == "countermovement_m" and shown["upper"] == 0.002
    assert shown["value"] == result.metrics["countermovement_m"]
    assert shown["met"] is (shown["value"] <= 0.002 + 1e-6)
    assert result.outcome.countermovement_m == pytest.approx(result.metrics["countermovement_m"],
                                                           abs=1e-12)


@pytest.mark.slow
def test_resume_after_interruption_is_bit_for_bit(small_spec: ProblemSpec,
                                                  evaluator: LocalEvaluator,
                                                  tmp_path: Path) -> None:
    whole = solve(small_spec, evaluator, tmp_path / "whole")
    stopped = solve(small_spec, evaluator, tmp_path / "cut", on_progress=lambda p: True)
    assert stopped.status is Status.CANCELLED and stopped.iterations == 1
    resumed = solve(small_spec, evaluator, tmp_path / "cut", resume=True)
    assert resumed.iterations == whole.iterations
    assert np.array_equal(resumed.x, whole.x) and resumed.f == whole.f
    a = SQPState.load(tmp_path / "whole" / "state")
    b = SQPState.load(tmp_path / "cut" / "state")
    assert np.array_equal(a.B, b.B) and np.array_equal(a.g, b.g)


@pytest.mark.slow
def test_iterates_are_identical_on_any_evaluator(small_spec: ProblemSpec, tmp_path: Path
                                                 ) -> None:
    spec = small_spec.model_copy(update={"optimizer": small_spec.optimizer.model_copy(
        update={"max_iterations": 1})})
    a = solve(spec, SerialEvaluator(), tmp_path / "serial")
    b = solve(spec, LocalEvaluator(3), tmp_path / "three")
    assert np.array_equal(a.x, b.x) and a.f == b.f


@pytest.mark.slow
def test_a_solve_that_stalls_before_its_first_step_ends_cleanly(
        small_spec: ProblemSpec, evaluator: LocalEvaluator, tmp_path: Path,
        monkeypatch: pytest.MonkeyPatch) -> None:
    """With a gradient that points uphill no step is acceptable: the solve reports
    'stalled' with no iteration, and its outputs are still written."""
    true_gradient = JumpOracle.gradient

    def uphill(self: JumpOracle, x: np.ndarray, radius: float | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        g, a = true_gradient(self, x, radius)
        return -g, a

    monkeypatch.setattr(JumpOracle, "gradient", uphill)
    seen: list[object] = []
    result = solve(small_spec, evaluator, tmp_path, on_progress=seen.append)
    assert result.status is Status.STALLED and result.iterations == 0, result.message
    assert seen == []  # no iteration to report
    result.write(tmp_path, report=False)
    summary = json.loads((tmp_path / "result.json").read_text())
    assert summary["status"] == "stalled" and summary["iterations"] == 0
    assert_summary_round_trips(summary, result.summary())
    assert (tmp_path / "coordinates.mot").is_file() and not (tmp_path / "report.html").exists()
