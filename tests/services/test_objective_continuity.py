"""The objective is continuous in the controls at the scale of finite differences, on the
paper's model and on what-if variants, from the initial guess and from the optimum
(docs/decisions/0021-objective.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from msk_model.io import read_excitations
from msk_services.evaluators import Batch, LocalEvaluator
from msk_services.problem import JumpProblem
from msk_services.spec import ProblemSpec, load_spec

ROOT = Path(__file__).resolve().parents[2]
STEPS = (1e-5, 1e-4, 1e-3, 1e-2)
VARIANTS = {
    "paper": {},
    "VAS x1.2": {"strength_scale": {"VAS": 1.2}},
    "narrow force-length (w = 0.45)": {"force_length_width": 0.45},
}


def variant(name: str) -> ProblemSpec:
    base = load_spec(ROOT / "examples" / "paper-squat-jump.json")
    return base.model_copy(update={"model": base.model.model_copy(update=VARIANTS[name])})


def optimum(problem: JumpProblem) -> np.ndarray:
    """The committed solution of the paper problem as unknowns."""
    exc = read_excitations(ROOT / "examples" / "paper-solution.csv", problem.model)
    node_u = np.stack([exc.at(t) for t in problem.node_times])
    return problem.unknowns_of(node_u)


def changes(spec: ProblemSpec, x: np.ndarray, seed: int, ndir: int = 3) -> np.ndarray:
    """(ndir, len(STEPS)) changes of the objective along random unit (inf-norm) directions,
    pointing into the box where x sits on a bound."""
    rng = np.random.default_rng(seed)
    xs = []
    for _ in range(ndir):
        d = rng.uniform(-1.0, 1.0, x.size)
        d[x >= 1.0] = -np.abs(d[x >= 1.0])
        d[x <= 0.0] = np.abs(d[x <= 0.0])
        d /= np.abs(d).max()
        xs += [np.clip(x + h * d, 0.0, 1.0) for h in STEPS]
    evs = LocalEvaluator(2).evaluate(spec, Batch(np.array([x, *xs])))
    obj = np.array([e.outcome.objective for e in evs])
    assert np.all(np.isfinite(obj)), [e.outcome.message for e in evs]
    return (obj[1:] - obj[0]).reshape(ndir, len(STEPS))


def assert_explained_by_the_step(dj: np.ndarray) -> None:
    """A change must be what a slope explains: no more than 5 times the larger of the
    slopes seen at 1e-3 and 1e-2 (and 0.05 m per unit) times the step, plus 1 um."""
    for row in dj:
        slope = max(abs(row[2]) / STEPS[2], abs(row[3]) / STEPS[3], 0.05)
        for h, d in zip(STEPS[:2], row[:2], strict=True):
            assert abs(d) <= 5.0 * slope * h + 1e-6, (h, d, slope, row)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(VARIANTS))
def test_continuous_from_the_initial_guess(name: str) -> None:
    spec = variant(name)
    x0 = JumpProblem(spec).initial_guess(spec.initial_guess)
    assert_explained_by_the_step(changes(spec, x0, seed=1))


@pytest.mark.parametrize("name", [n if n == "paper" else pytest.param(n, marks=pytest.mark.slow)
                                  for n in VARIANTS])
def test_continuous_from_the_optimum(name: str) -> None:
    spec = variant(name)
    assert_explained_by_the_step(changes(spec, optimum(JumpProblem(spec)), seed=2))


def test_a_shift_of_the_freeze_step_does_not_move_the_score() -> None:
    """The score freezes at a discrete step (the feet have cleared, w = 0), and the
    semi-implicit step lets H = y + vy^2/2g drift by a few um a step in flight. A fine scan
    of one excitation across a one-step shift of the freeze must show no jump there: on the
    committed optimum of 2026-12-17 this scan crossed the shift from step 1351 to 1352, where
    the former discount (ground force only) jumped by 11.3 um (then 0.04 um), a slope of 0.01
    to a forward difference of 1e-3 (docs/decisions/0021-objective.md); on that of
    2026-12-23 it crosses 1350 to 1351 (second differences up to 0.05 um)."""
    spec = variant("paper")
    problem = JumpProblem(spec)
    x = optimum(problem)
    i = problem.model.muscle_names.index("RF_r")  # node 0, interior (0.097)
    assert 0.05 < x[i] < 0.95
    xs = np.tile(x, (81, 1))
    xs[:, i] += np.linspace(-0.02, 0.02, 81)
    evs = LocalEvaluator(2).evaluate(spec, Batch(xs))
    f = np.array([e.outcome.objective for e in evs])
    steps = np.array([e.outcome.steps for e in evs])
    assert len(set(steps.tolist())) > 1, "the scan no longer crosses a freeze-step shift"
    second = np.abs(f[2:] - 2.0 * f[1:-1] + f[:-2])
    assert second.max() < 1e-6, (second.max(), np.flatnonzero(np.diff(steps)))
