"""The evaluator contract, run against every implementation: serial, local
threads, and Celery (two real worker processes on a real Redis; skipped, with
the reason, where no Redis answers)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace

import numpy as np
import pytest

from msk_model.layout import SAVE_EXTRA
from msk_services.evaluators import (
    Batch,
    EvaluationError,
    Evaluator,
    LocalEvaluator,
    SerialEvaluator,
    problem_for,
)
from msk_services.spec import ProblemSpec


def _celery() -> Evaluator:
    from tests.worker.harness import ClusterEvaluator

    return ClusterEvaluator(2)


IMPLEMENTATIONS = {
    "serial": SerialEvaluator,
    "local-2-threads": lambda: LocalEvaluator(2),
    "local-3-threads": lambda: LocalEvaluator(3),
    "celery-2-workers": _celery,
}


@pytest.fixture(params=[pytest.param(k, marks=pytest.mark.slow) if k.startswith("celery")
                        else k for k in IMPLEMENTATIONS], scope="module")
def evaluator(request: pytest.FixtureRequest) -> Iterator[Evaluator]:
    ev = IMPLEMENTATIONS[request.param]()
    yield ev
    ev.close()


def _controls(spec: ProblemSpec, nsim: int, seed: int = 0) -> np.ndarray:
    x0 = problem_for(spec).initial_guess(spec.initial_guess)
    rng = np.random.default_rng(seed)
    return np.clip(x0 + 0.1 * rng.standard_normal((nsim, x0.size)), 0.0, 1.0)


def _reference(spec: ProblemSpec, batch: Batch) -> list[tuple[float, ...]]:
    return [(e.outcome.objective, e.outcome.penalty, e.outcome.steps)
            for e in SerialEvaluator().evaluate(spec, batch)]


def test_results_come_back_in_order_and_bit_identical(evaluator: Evaluator,
                                                      small_spec: ProblemSpec) -> None:
    batch = Batch(_controls(small_spec, 5))
    got = evaluator.evaluate(small_spec, batch)
    assert len(got) == 5
    assert [(e.outcome.objective, e.outcome.penalty, e.outcome.steps) for e in got] == \
        _reference(small_spec, batch)
    # the same simulation alone gives the same bits as inside a batch
    alone = evaluator.evaluate(small_spec, Batch(batch.controls[3:4]))[0]
    assert alone.outcome == got[3].outcome


def test_outcomes_report_objective_penalty_liftoff_and_status(evaluator: Evaluator,
                                                              small_spec: ProblemSpec) -> None:
    e = evaluator.evaluate(small_spec, Batch(_controls(small_spec, 1)))[0].outcome
    assert e.status in ("liftoff", "t_end")
    assert e.objective == pytest.approx(e.jump_height_m - e.penalty)
    assert e.penalty >= 0.0
    assert e.liftoff_time_s is None or 0.0 < e.liftoff_time_s < small_spec.time_limit_s


def test_start_states_continue_the_nominal_bit_for_bit(evaluator: Evaluator,
                                                       small_spec: ProblemSpec) -> None:
    """A simulation started from the state saved at a node, carrying the penalty,
    peak and lowest centre of mass so far, ends exactly where the run from t = 0 ends."""
    x = _controls(small_spec, 1, seed=3)
    nominal = evaluator.evaluate(small_spec, Batch(x, save_states=True))[0]
    assert nominal.saved_states is not None and len(nominal.saved_states) >= 2
    row = nominal.saved_states[1]
    cont = evaluator.evaluate(small_spec, Batch(
        x, start_states=row[None, SAVE_EXTRA:], start_times=row[None, 0],
        start_penalty=row[None, 1], start_peak=row[None, 2], start_com_min=row[None, 3]))[0]
    assert replace(cont.outcome, steps=0) == replace(nominal.outcome, steps=0)
    dt = problem_for(small_spec).model.options.timestep
    assert cont.outcome.steps == nominal.outcome.steps - round(row[0] / dt)


def test_diverged_simulations_are_reported_not_dropped(evaluator: Evaluator,
                                                       small_spec: ProblemSpec) -> None:
    problem = problem_for(small_spec)
    bad = problem.equilibrium_state.copy()
    bad[23 + 1] = -50.0  # slammed into the ground at 50 m/s
    x = _controls(small_spec, 2)
    got = evaluator.evaluate(small_spec, Batch(
        x, start_states=np.stack([problem.equilibrium_state, bad]), start_times=np.zeros(2)))
    assert got[0].outcome.status != "diverged"
    assert got[1].outcome.status == "diverged" and got[1].outcome.objective == -np.inf
    assert "diverged" in got[1].outcome.message


@pytest.mark.parametrize(("controls", "match"), [
    (np.full((2, 5), 0.5), r"shape \(nsim, 108\)"),
    (np.full((1, 108), 1.5), r"within \[0, 1\]"),
    (np.full((1, 108), np.nan), r"within \[0, 1\]"),
])
def test_bad_batches_are_refused_with_the_reason(evaluator: Evaluator, small_spec: ProblemSpec,
                                                 controls: np.ndarray, match: str) -> None:
    with pytest.raises(EvaluationError, match=match):
        evaluator.evaluate(small_spec, Batch(controls))


def test_an_empty_batch_is_empty(evaluator: Evaluator, small_spec: ProblemSpec) -> None:
    assert evaluator.evaluate(small_spec, Batch(np.zeros((0, 108)))) == []
