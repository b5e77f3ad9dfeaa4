"""The jump problem as an optimizer sees it: values and finite-difference
gradients, with every perturbation of an iteration sent as one batch.

A perturbation of control node k changes the excitations only after node k-1,
so its simulation starts from the nominal trajectory's state saved at node k-1
(with the ligament integral and peak force accumulated until then) instead of
from t = 0. The result is bit-identical to a simulation from t = 0.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from msk_model.layout import SAVE_EXTRA
from msk_services.evaluators import Batch, Evaluation, Evaluator, problem_for
from msk_services.problem import Outcome, SimStatus
from msk_services.spec import ProblemSpec


@dataclass
class GradientStats:
    """What the last gradient cost."""

    sims: int = 0
    skipped: int = 0  # perturbations after the nominal lift-off: exactly zero effect
    diverged: int = 0
    steps: int = 0
    steps_from_zero: int = 0  # what the same simulations would take from t = 0
    wall_s: float = 0.0

    @property
    def node_start_saving(self) -> float:
        """Fraction of integration steps saved by starting at the node."""
        return 1.0 - self.steps / self.steps_from_zero if self.steps_from_zero else 0.0


def probe_step(x: float, lo: float, hi: float, h: float) -> float:
    """The signed difference step at ``x`` that stays in [lo, hi]: +h if it fits, else -h
    if that fits (on [0, 1] the rule is always one of these), else the larger room left."""
    up, down = hi - x, x - lo
    if up >= h:
        return h
    if down >= h:
        return -h
    return up if up >= down else -down


@dataclass
class JumpOracle:
    """f(x) = -(jump height - eq. 11 penalty) to minimize; constraints c(x) >= 0."""

    spec: ProblemSpec
    evaluator: Evaluator
    node_start: bool = True
    nominal_x: np.ndarray | None = None
    nominal: Evaluation | None = None
    stats: GradientStats = field(default_factory=GradientStats)
    sims: int = 0
    sim_wall_s: float = 0.0

    def __post_init__(self) -> None:
        self.problem = problem_for(self.spec)
        self.lb, self.ub = self.spec.bounds()

    @property
    def n(self) -> int:
        return self.problem.n

    @property
    def m(self) -> int:
        return sum((c.lower is not None) + (c.upper is not None) for c in self.spec.constraints)

    def initial_guess(self) -> np.ndarray:
        """x0 of this oracle's spec: its initial guess, clipped into its bounds, plus the
        guess's seeded perturbation (if any), clipped again."""
        g = self.spec.initial_guess
        x0: np.ndarray = np.clip(self.problem.initial_guess(g), self.lb, self.ub)
        if g.perturbation > 0.0:
            draw = np.random.default_rng(g.seed).uniform(-1.0, 1.0, x0.size)
            x0 = np.clip(x0 + draw * g.perturbation, self.lb, self.ub)
        return x0

    def constraints(self, out: Outcome) -> np.ndarray:
        """c >= 0 form of the spec's constraints."""
        vals: list[float] = []
        for c in self.spec.constraints:
            q = out.quantity(c.quantity)
            if c.lower is not None:
                vals.append(q - c.lower)
            if c.upper is not None:
                vals.append(c.upper - q)
        return np.array(vals, dtype=np.float64)

    def evaluate(self, x: np.ndarray) -> Evaluation:
        """The nominal simulation at ``x`` (cached for the gradient)."""
        x = np.asarray(x, dtype=np.float64)
        if self.nominal_x is not None and np.array_equal(x, self.nominal_x):
            assert self.nominal is not None
            return self.nominal
        t = time.perf_counter()
        ev = self.evaluator.evaluate(self.spec, Batch(x[None, :], save_states=True))[0]
        self.sim_wall_s += time.perf_counter() - t
        self.sims += 1
        self.nominal_x, self.nominal = x.copy(), ev
        return ev

    def value(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        out = self.evaluate(x).outcome
        return -out.objective, self.constraints(out)

    def fd_step(self, radius: float | None) -> float:
        """The difference step for a gradient used within ``radius``: the spec's
        ``fd_step``, or half the radius when that is smaller (never below
        ``fd_min_step``), so the gradient describes the region the next step lies in."""
        h = self.spec.optimizer.fd_step
        if radius is None:
            return h
        return float(min(h, max(0.5 * radius, self.spec.optimizer.fd_min_step)))

    def _perturbations(self, x: np.ndarray, nominal: Evaluation, h: float
                       ) -> tuple[list[int], list[float], Batch | None]:
        """The unknowns to perturb (those the nominal run can feel and the bounds let move),
        their signed steps (inside the bounds),
        and the batch of perturbed runs, each from the nominal state saved at the node
        before its own (None when there is nothing to run)."""
        saved = nominal.saved_states if nominal.saved_states is not None else np.zeros((0, 1))
        nominal_end = nominal.outcome.steps * self.problem.model.options.timestep
        rows: list[int] = []
        steps: list[float] = []
        xs, states, times, pens, peaks, lows = [], [], [], [], [], []
        eq = self.problem.equilibrium_state
        for i in range(self.n):
            k = self.problem.node_of(i)
            s = max(k - 1, 0) if self.node_start else 0
            if s >= saved.shape[0] and s > 0:
                if nominal_end < self.problem.node_times[s]:
                    continue  # the nominal run ended before node k-1: no effect at all
                # states are saved only during the push-off: start from the last one
                s = saved.shape[0] - 1
            if self.ub[i] <= self.lb[i]:
                continue  # fixed by its excitation bounds: no step can move it
            step = probe_step(float(x[i]), float(self.lb[i]), float(self.ub[i]), h)
            xi = x.copy()
            xi[i] += step
            rows.append(i)
            steps.append(step)
            xs.append(xi)
            row = saved[s] if s else None
            states.append(eq if row is None else row[SAVE_EXTRA:])
            times.append(0.0 if row is None else row[0])
            pens.append(0.0 if row is None else row[1])
            peaks.append(0.0 if row is None else row[2])
            lows.append(np.inf if row is None else row[3])
        if not rows:
            return rows, steps, None
        return rows, steps, Batch(np.array(xs), np.array(states), np.array(times),
                                  np.array(pens), np.array(peaks),
                                  start_com_min=np.array(lows))

    def gradient(self, x: np.ndarray, radius: float | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Forward differences of f and c at ``x``: (n,), (m, n), with the step
        :meth:`fd_step` gives for ``radius``."""
        t0 = time.perf_counter()
        x = np.asarray(x, dtype=np.float64)
        nominal = self.evaluate(x)
        f0 = -nominal.outcome.objective
        c0 = self.constraints(nominal.outcome)
        rows, steps_sign, batch = self._perturbations(x, nominal, self.fd_step(radius))
        g = np.zeros(self.n)
        A = np.zeros((self.m, self.n))
        stats = GradientStats(skipped=self.n - len(rows))
        if batch is not None:
            dt = self.problem.model.options.timestep
            t = time.perf_counter()
            evs = self.evaluator.evaluate(self.spec, batch)
            self.sim_wall_s += time.perf_counter() - t
            self.sims += len(rows)
            stats.sims = len(rows)
            assert batch.start_times is not None
            for i, step, t_start, ev in zip(rows, steps_sign, batch.start_times, evs,
                                            strict=True):
                out = ev.outcome
                stats.steps += out.steps
                stats.steps_from_zero += out.steps + round(t_start / dt)
                if out.status is SimStatus.DIVERGED:
                    stats.diverged += 1
                    continue  # no information: leave the component at zero
                g[i] = (-out.objective - f0) / step
                if self.m:
                    A[:, i] = (self.constraints(out) - c0) / step
        stats.wall_s = time.perf_counter() - t0
        self.stats = stats
        return g, A
