"""The SQP against known optima: unconstrained, active bounds, Rosenbrock,
a nonlinear inequality; and resume reproduces an uninterrupted run bit for bit."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from msk_services.sqp import SQPOptions, SQPState, Status, minimize


@dataclass
class Analytic:
    """An oracle from closed-form f, grad f and optional constraints c(x) >= 0."""

    fun: Callable[[np.ndarray], float]
    grad: Callable[[np.ndarray], np.ndarray]
    dim: int
    cons: Callable[[np.ndarray], np.ndarray] | None = None
    cons_jac: Callable[[np.ndarray], np.ndarray] | None = None

    @property
    def n(self) -> int:
        return self.dim

    @property
    def m(self) -> int:
        return 0 if self.cons is None else int(self.cons(np.zeros(self.dim)).size)

    def value(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        return self.fun(x), (np.zeros(0) if self.cons is None else self.cons(x))

    def gradient(self, x: np.ndarray, radius: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        jac = np.zeros((0, self.dim)) if self.cons_jac is None else self.cons_jac(x)
        return self.grad(x), jac


def rosen(x: np.ndarray) -> float:
    return float(np.sum(100 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2))


def rosen_grad(x: np.ndarray) -> np.ndarray:
    out = np.zeros_like(x)
    out[:-1] = -400 * x[:-1] * (x[1:] - x[:-1] ** 2) - 2 * (1 - x[:-1])
    out[1:] += 200 * (x[1:] - x[:-1] ** 2)
    return out


OPTS = SQPOptions(max_iterations=500, gtol=1e-9, ftol=1e-14, xtol=1e-10, trust_radius=0.5,
                  max_trust_radius=2.0)


def test_quadratic_reaches_its_interior_minimum() -> None:
    rng = np.random.default_rng(1)
    M = rng.standard_normal((20, 20))
    H = M @ M.T + 20 * np.eye(20)
    xs = rng.uniform(-0.5, 0.5, 20)
    o = Analytic(lambda x: float(0.5 * (x - xs) @ H @ (x - xs)), lambda x: H @ (x - xs), 20)
    r = minimize(o, np.zeros(20), -np.ones(20), np.ones(20), OPTS)
    assert r.status is Status.CONVERGED, r.message
    np.testing.assert_allclose(r.x, xs, atol=1e-6)


def test_active_bounds_are_found() -> None:
    """min sum (x - t)^2 on [0, 1]^5: clip(t, 0, 1), some components on bounds."""
    target = np.array([2.0, -3.0, 0.25, 0.75, 1.5])
    o = Analytic(lambda x: float(np.sum((x - target) ** 2)), lambda x: 2 * (x - target), 5)
    r = minimize(o, np.full(5, 0.5), np.zeros(5), np.ones(5), OPTS)
    assert r.status is Status.CONVERGED, r.message
    np.testing.assert_allclose(r.x, np.clip(target, 0, 1), atol=1e-8)


def test_rosenbrock_reaches_one_one() -> None:
    r = minimize(Analytic(rosen, rosen_grad, 2), np.array([-1.2, 1.0]), np.full(2, -2.0),
                 np.full(2, 2.0), OPTS)
    assert r.status is Status.CONVERGED, r.message
    np.testing.assert_allclose(r.x, [1.0, 1.0], atol=1e-5)


def test_bounded_rosenbrock_stops_on_the_bound() -> None:
    """With x0 <= 0.5 the constrained optimum is (0.5, 0.25)."""
    r = minimize(Analytic(rosen, rosen_grad, 2), np.array([-1.2, 1.0]), np.array([-2.0, -2.0]),
                 np.array([0.5, 2.0]), OPTS)
    assert r.status is Status.CONVERGED, r.message
    np.testing.assert_allclose(r.x, [0.5, 0.25], atol=1e-6)


def test_nonlinear_inequality_on_the_unit_disc() -> None:
    """min x + y s.t. x^2 + y^2 <= 1: the optimum is -(1, 1)/sqrt(2)."""
    o = Analytic(lambda x: float(x[0] + x[1]), lambda x: np.ones(2), 2,
                 cons=lambda x: np.array([1.0 - x @ x]),
                 cons_jac=lambda x: -2.0 * x[None, :])
    r = minimize(o, np.array([0.1, 0.2]), np.full(2, -3.0), np.full(2, 3.0), OPTS)
    assert r.status is Status.CONVERGED, r.message
    np.testing.assert_allclose(r.x, -np.ones(2) / np.sqrt(2), atol=1e-4)


def test_a_constraint_out_of_reach_is_approached_not_ignored() -> None:
    """min x s.t. x >= 3 from x = 0 with a trust radius of 0.5: no step inside the region
    meets the linearized constraint. The elastic QP moves towards it by the whole radius
    each iteration (before, the constraint was dropped and the step went the other way),
    and the solve ends on the constrained optimum x = 3."""
    o = Analytic(lambda x: float(x[0]), lambda x: np.ones(1), 1,
                 cons=lambda x: np.array([x[0] - 3.0]), cons_jac=lambda x: np.ones((1, 1)))
    steps: list[float] = []
    r = minimize(o, np.zeros(1), np.full(1, -10.0), np.full(1, 10.0),
                 SQPOptions(max_iterations=50, gtol=1e-9, ftol=1e-14, xtol=1e-10,
                            trust_radius=0.5, max_trust_radius=0.5),
                 callback=lambda st: steps.append(float(st.x[0])) and False)
    assert steps[:3] == [0.5, 1.0, 1.5]
    assert r.status is Status.CONVERGED, r.message
    np.testing.assert_allclose(r.x, [3.0], atol=1e-8)


def test_resume_reproduces_the_uninterrupted_run_bit_for_bit(tmp_path: Path) -> None:
    x0, lb, ub = np.full(6, -0.5), np.full(6, -2.0), np.full(6, 2.0)
    opts = SQPOptions(max_iterations=40, gtol=1e-12, ftol=0.0, xtol=1e-14)
    whole = minimize(Analytic(rosen, rosen_grad, 6), x0, lb, ub, opts)

    def stop_after_17(state: SQPState) -> bool:
        state.save(tmp_path / "state")
        return state.iteration == 17

    first = minimize(Analytic(rosen, rosen_grad, 6), x0, lb, ub, opts, callback=stop_after_17)
    assert first.status is Status.CANCELLED and first.iterations == 17
    rest = minimize(Analytic(rosen, rosen_grad, 6), x0, lb, ub, opts,
                    state=SQPState.load(tmp_path / "state"))
    assert rest.iterations == whole.iterations
    assert np.array_equal(rest.x, whole.x)
    assert rest.f == whole.f
    assert [h.f for h in rest.history] == [h.f for h in whole.history]


def test_iteration_limit_is_reported() -> None:
    o = Analytic(lambda x: float(np.sum(x**4)), lambda x: 4 * x**3, 3)
    r = minimize(o, np.ones(3), -2 * np.ones(3), 2 * np.ones(3),
                 SQPOptions(max_iterations=2, gtol=1e-30, ftol=0.0, xtol=1e-30))
    assert r.status is Status.ITERATION_LIMIT and r.iterations == 2
    assert "iteration limit" in r.message


def test_a_failing_objective_is_reported_not_raised() -> None:
    calls = {"n": 0}

    def flaky(x: np.ndarray) -> float:
        calls["n"] += 1
        if calls["n"] > 1:
            raise RuntimeError("the model blew up")
        return float(x @ x)

    r = minimize(Analytic(flaky, lambda x: 2 * x, 2), np.ones(2), -np.ones(2), np.ones(2),
                 SQPOptions(max_iterations=3))
    assert r.status is Status.FAILED and "the model blew up" in r.message


def test_no_acceptable_step_away_from_a_stationary_point_is_stalled_not_converged() -> None:
    """A gradient that points the wrong way (a broken model of the objective) leaves no
    acceptable step: the SQP says it stalled, and does not claim convergence."""
    o = Analytic(lambda x: float(x @ x), lambda x: -2.0 * x, 2)
    r = minimize(o, np.array([1.0, 0.5]), np.full(2, -3.0), np.full(2, 3.0),
                 SQPOptions(max_iterations=50))
    assert r.status is Status.STALLED, r.message
    assert r.iterations == 0 and "stalled" in r.message and not r.success
