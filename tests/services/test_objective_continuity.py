"""The objective is continuous in the controls at the scale of finite differences, on the
paper's model and on what-if variants, from the initial guess and from the optimum
(docs/decisions/0021-objective.md)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from msk_model.io import read_excitations
from msk_services.evaluators import Batch, LocalEvaluator
from msk_services.problem import JumpProblem, Outcome
from msk_services.spec import ProblemSpec, load_spec

ROOT = Path(__file__).resolve().parents[2]
STEPS = (1e-5, 1e-4, 1e-3, 1e-2)
# Each [0, h] is quartered down to W_FINE, into the quarter that stands out: a slope
# leaves at most slope * W_FINE there, so any slope up to NOISE / W_FINE = 1000 m per unit of
# an inf-norm direction passes (the steepest measured is 57, from the initial guess); a step
# of the objective larger than NOISE stays. NOISE covers the freeze-step shift (0.04 um, below).
W_FINE = 1e-9
NOISE = 1e-6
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


def directions(x: np.ndarray, seed: int, ndir: int = 3) -> np.ndarray:
    """(ndir, x.size) random unit (inf-norm) directions, pointing into the box where x sits
    on a bound."""
    rng = np.random.default_rng(seed)
    d = rng.uniform(-1.0, 1.0, (ndir, x.size))
    d[:, x >= 1.0] = -np.abs(d[:, x >= 1.0])
    d[:, x <= 0.0] = np.abs(d[:, x <= 0.0])
    return d / np.abs(d).max(axis=1, keepdims=True)


Along = Callable[[np.ndarray, np.ndarray], np.ndarray]


def along(spec: ProblemSpec, x: np.ndarray, d: np.ndarray,
          read: Callable[[Outcome], float] = lambda o: o.objective) -> Along:
    """``f(rows, ts)``: ``read`` of the outcome at clip(x + ts[k] * d[rows[k]]), one batch."""
    evaluator = LocalEvaluator(2)

    def f(rows: np.ndarray, ts: np.ndarray) -> np.ndarray:
        xs = np.clip(x + ts[:, None] * d[rows], 0.0, 1.0)
        evs = evaluator.evaluate(spec, Batch(xs))
        values = np.array([read(e.outcome) for e in evs], dtype=float)
        assert np.all(np.isfinite(values)), [e.outcome.message for e in evs]
        return values

    return f


Interval = tuple[int, float, float, float, float]  # direction, t_lo, t_hi, f_lo, f_hi


def refine(f: Along, intervals: list[Interval]) -> list[Interval]:
    """Quarter each interval down to W_FINE, keeping at each level the quarter whose change
    departs most from the median of the four (all intervals of a level in one batch of f),
    and return the last ones kept. Where f is linear the four changes are equal; a kink
    makes them differ by its change of slope times the width, which shrinks; a step of f
    makes one of them differ by its size, which does not, so it stays inside."""
    frac = np.array([0.25, 0.5, 0.75])
    done = [iv for iv in intervals if iv[2] - iv[1] <= W_FINE]
    todo = [iv for iv in intervals if iv[2] - iv[1] > W_FINE]
    while todo:
        rows = np.repeat([iv[0] for iv in todo], 3)
        ts = np.concatenate([iv[1] + frac * (iv[2] - iv[1]) for iv in todo])
        inner = f(rows, ts).reshape(len(todo), 3)
        kept = []
        for (row, lo, hi, flo, fhi), fm in zip(todo, inner, strict=True):
            t = lo + np.array([0.0, 0.25, 0.5, 0.75, 1.0]) * (hi - lo)
            v = np.array([flo, *fm, fhi])
            dv = np.diff(v)
            k = int(np.argmax(np.abs(dv - np.median(dv))))
            kept.append((row, float(t[k]), float(t[k + 1]), float(v[k]), float(v[k + 1])))
        done += [iv for iv in kept if iv[2] - iv[1] <= W_FINE]
        todo = [iv for iv in kept if iv[2] - iv[1] > W_FINE]
    return done


def steps_of(f: Along, intervals: list[Interval]) -> list[Interval]:
    """The intervals of :func:`refine` over which f still changes by more than NOISE: each
    holds a step of f (or a slope above NOISE / W_FINE)."""
    return [iv for iv in refine(f, intervals) if abs(iv[4] - iv[3]) > NOISE]


def unexplained(f: Along, ndir: int) -> list[Interval]:
    """Along each of ``ndir`` directions, the steps of f that :func:`steps_of` finds in
    [0, h] for each h in STEPS: none means the changes at those steps are slopes."""
    rows = np.repeat(np.arange(ndir), len(STEPS))
    h = np.tile(np.array(STEPS), ndir)
    f0 = float(f(np.array([0]), np.zeros(1))[0])
    fh = f(rows, h)
    return steps_of(f, [(int(r), 0.0, float(t), f0, float(v))
                        for r, t, v in zip(rows, h, fh, strict=True)])


@pytest.mark.slow
@pytest.mark.parametrize("name", list(VARIANTS))
def test_continuous_from_the_initial_guess(name: str) -> None:
    spec = variant(name)
    x0 = JumpProblem(spec).initial_guess(spec.initial_guess)
    assert not unexplained(along(spec, x0, directions(x0, seed=1)), ndir=3)


@pytest.mark.parametrize("name", [n if n == "paper" else pytest.param(n, marks=pytest.mark.slow)
                                  for n in VARIANTS])
def test_continuous_from_the_optimum(name: str) -> None:
    spec = variant(name)
    x = optimum(JumpProblem(spec))
    assert not unexplained(along(spec, x, directions(x, seed=2)), ndir=3)


def test_a_shift_of_the_freeze_step_does_not_move_the_score() -> None:
    """The score freezes at a discrete step (the feet have cleared, w = 0), and the
    semi-implicit step lets H = y + vy^2/2g drift by a few um a step in flight. A fine scan
    of one excitation across a one-step shift of the freeze must show no jump there: on the
    committed optimum of 2026-12-17 this scan crossed the shift from step 1351 to 1352, where
    the former discount (ground force only) jumped by 11.3 um (then 0.04 um), a slope of 0.01
    to a forward difference of 1e-3 (docs/decisions/0021-objective.md); on that of
    2026-12-23 it crossed 1350 to 1351 (second differences up to 0.05 um), on that of
    2026-12-24 it crosses 1457 to 1458 (up to 0.07 um)."""
    spec = variant("paper")
    problem = JumpProblem(spec)
    x = optimum(problem)
    i = problem.model.muscle_names.index("RF_r")  # node 0, interior (0.345)
    assert 0.05 < x[i] < 0.95
    xs = np.tile(x, (81, 1))
    xs[:, i] += np.linspace(-0.02, 0.02, 81)
    evs = LocalEvaluator(2).evaluate(spec, Batch(xs))
    f = np.array([e.outcome.objective for e in evs])
    steps = np.array([e.outcome.steps for e in evs])
    assert len(set(steps.tolist())) > 1, "the scan no longer crosses a freeze-step shift"
    second = np.abs(f[2:] - 2.0 * f[1:-1] + f[:-2])
    assert second.max() < 1e-6, (second.max(), np.flatnonzero(np.diff(steps)))


def test_refinement_tells_a_step_from_a_kink() -> None:
    """Analytic cases for :func:`unexplained`. The kinks measured along one direction from
    the 2026-12-24 candidate in the VAS x1.2 variant (slope -0.37 per unit to 1.5e-4, flat,
    then +3 per unit from 1.9e-3 to 2.1e-3) pass, and so does a slope of 500 per unit. A
    step of 2 um on the line of slope -0.37 is found, within W_FINE, by every h that spans
    it. On the kinked line a 5 um step at 5e-5 is found by h = 1e-4, where the line is
    straight; from 1e-3 on, the kinks stand out more and hide it: a probe, not a proof."""
    def kinked(t: np.ndarray) -> np.ndarray:
        return (-0.37 * np.minimum(t, 1.5e-4) + 3.0 * np.clip(t - 1.9e-3, 0.0, 2e-4))

    def line(g: Callable[[np.ndarray], np.ndarray]) -> Along:
        return lambda rows, ts: g(ts)

    assert not unexplained(line(kinked), ndir=1)
    assert not unexplained(line(lambda t: 500.0 * t), ndir=1)
    for at in (7.77e-6, 5e-5, 3.3e-3):
        found = unexplained(line(lambda t, at=at: -0.37 * t + 2e-6 * (t > at)), ndir=1)
        assert len(found) == sum(h >= at for h in STEPS), (at, found)
        assert all(hi - lo <= W_FINE and lo <= at <= hi for _, lo, hi, _, _ in found)
    found = unexplained(line(lambda t: kinked(t) + 5e-6 * (t > 5e-5)), ndir=1)
    assert [(lo <= 5e-5 <= hi) for _, lo, hi, _, _ in found] == [True]


def test_refinement_finds_the_freeze_steps_staircase_but_not_in_the_score() -> None:
    """Known truth from the model: the step at which the score freezes is an integer, so a
    line across a shift of it (the RF scan of the test below) is a staircase, and
    :func:`refine` must find its unit step; the objective along the same line has none."""
    spec = variant("paper")
    problem = JumpProblem(spec)
    x = optimum(problem)
    d = np.zeros((1, x.size))
    d[0, problem.model.muscle_names.index("RF_r")] = 1.0
    start = x - 0.02 * d[0]
    for read, has_step in ((lambda o: float(o.steps), True), (lambda o: o.objective, False)):
        f = along(spec, start, d, read)
        ends = f(np.array([0, 0]), np.array([0.0, 0.04]))
        found = steps_of(f, [(0, 0.0, 0.04, float(ends[0]), float(ends[1]))])
        assert bool(found) == has_step, found
        if has_step:
            assert abs(found[0][4] - found[0][3]) == 1.0
