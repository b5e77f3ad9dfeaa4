"""Trust-region SQP with damped BFGS, for bound-constrained problems with
optional nonlinear inequalities c(x) >= 0 (docs/decisions/0010-sqp.md).

One iteration (the paper's Figure 7): the nominal value and finite-difference
gradient at x (the oracle batches the perturbations), then the QP

    min_p  g'p + 1/2 p'Bp   s.t.  lb <= x + p <= ub,  |p|_inf <= radius,
                                 c + A p >= 0

(or, where the linearized constraints cannot be met inside the region, its elastic
form, which minimizes the QP model of the L1 merit) solved by a well-kept QP solver
(qpsolvers: daqp by default). The step is taken if the actual decrease of the L1
merit f + mu sum(max(0, -c)) is at least 10 % of the predicted one; the radius
grows after good steps and shrinks after poor ones. The whole state is explicit and
serializable; a run stopped between iterations resumes bit for bit.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import qpsolvers
from scipy.optimize import nnls

from msk_services.iteration import Iteration
from msk_services.status import Status

__all__ = ["Iteration", "OptimizationResult", "Oracle", "SQPOptions", "SQPState", "Status",
           "iterate", "kkt_residual", "minimize", "projected_gradient", "start"]


class Oracle(Protocol):
    """The problem: values and gradients (gradient(x) follows value(x))."""

    @property
    def n(self) -> int: ...

    @property
    def m(self) -> int: ...

    def value(self, x: np.ndarray) -> tuple[float, np.ndarray]: ...

    def gradient(self, x: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """(g, A) at x, for steps up to ``radius`` (a finite-difference oracle takes
        no difference step larger than the region the gradient is used in)."""
        ...


@dataclass(frozen=True)
class SQPOptions:
    max_iterations: int = 300
    gtol: float = 1e-6
    ftol: float = 2e-6
    ftol_window: int = 5
    xtol: float = 1e-4
    trust_radius: float = 0.2
    max_trust_radius: float = 0.5
    qp_solver: str = "daqp"
    merit_mu: float = 10.0
    max_rejections: int = 12
    max_restarts: int = 3  # quasi-Newton restarts within one iteration before it stalls
    max_gradient_refreshes: int = 2  # per iteration, when the radius shrinks far below the
    # one the gradient's difference step was chosen for
    # a tiny trust radius means convergence only where the projected gradient is this small;
    # elsewhere the solve has stalled
    stationary_pg: float = 1e-2


@dataclass
class SQPState:
    """Everything an iteration needs; arrays are float64."""

    x: np.ndarray
    f: float
    c: np.ndarray
    g: np.ndarray
    A: np.ndarray
    B: np.ndarray
    radius: float
    grad_radius: float = 0.0  # the radius g was computed for (its difference step); 0: radius
    iteration: int = 0
    evaluations: int = 0
    restarts: int = 0
    status: Status = Status.RUNNING
    message: str = ""
    history: list[Iteration] = field(default_factory=list)

    def save(self, path: Path) -> None:
        """Write the state to ``path`` (.npz of arrays + JSON of the rest)."""
        path = Path(path)
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, x=self.x, c=self.c, g=self.g, A=self.A, B=self.B,
                 scalars=np.array([self.f, self.radius, self.grad_radius]))
        meta = {"iteration": self.iteration, "evaluations": self.evaluations,
                "restarts": self.restarts,
                "status": self.status.value, "message": self.message,
                "history": [h.to_dict() for h in self.history]}
        tmp.replace(path.with_suffix(".npz"))
        path.with_suffix(".json").write_text(json.dumps(meta, indent=1))

    @classmethod
    def load(cls, path: Path) -> SQPState:
        path = Path(path)
        with np.load(path.with_suffix(".npz"), allow_pickle=False) as z:
            arrays = {k: np.array(z[k]) for k in ("x", "c", "g", "A", "B", "scalars")}
        meta = json.loads(path.with_suffix(".json").read_text())
        return cls(x=arrays["x"], f=float(arrays["scalars"][0]), c=arrays["c"], g=arrays["g"],
                   A=arrays["A"], B=arrays["B"], radius=float(arrays["scalars"][1]),
                   grad_radius=float(arrays["scalars"][2] if arrays["scalars"].size > 2
                                     else arrays["scalars"][1]),
                   iteration=int(meta["iteration"]), evaluations=int(meta["evaluations"]),
                   restarts=int(meta.get("restarts", 0)),
                   status=Status(meta["status"]), message=str(meta["message"]),
                   history=[Iteration.from_dict(h) for h in meta["history"]])


@dataclass(frozen=True)
class OptimizationResult:
    """The outcome of a solve, as scipy's OptimizeResult: status and message."""

    x: np.ndarray
    f: float
    status: Status
    message: str
    iterations: int
    evaluations: int
    history: list[Iteration]

    @property
    def success(self) -> bool:
        return self.status is Status.CONVERGED

    def summary(self) -> dict[str, Any]:
        d = asdict(self)
        d["x"] = self.x.tolist()
        d["status"] = self.status.value
        d["history"] = [h.to_dict() for h in self.history]
        return d


def _violation(c: np.ndarray) -> float:
    return float(np.sum(np.maximum(0.0, -c))) if c.size else 0.0


def projected_gradient(x: np.ndarray, g: np.ndarray, lb: np.ndarray, ub: np.ndarray
                       ) -> float:
    """inf-norm of x - clip(x - g): zero exactly at a bound-constrained stationary point."""
    return float(np.max(np.abs(x - np.clip(x - g, lb, ub)))) if x.size else 0.0


def kkt_residual(state: SQPState, lb: np.ndarray, ub: np.ndarray, tol: float = 1e-6) -> float:
    """Projected gradient of the Lagrangian g - A_act' lambda, with lambda >= 0 fitted
    by least squares over the nearly active constraints (|c| <= tol): zero at a KKT
    point, and equal to :func:`projected_gradient` where no constraint is active."""
    g = state.g
    if state.c.size:
        act = np.abs(state.c) <= tol
        if np.any(act):
            lam, _ = nnls(state.A[act].T, g)
            g = g - state.A[act].T @ lam
    return projected_gradient(state.x, g, lb, ub)


def _initial_hessian(g: np.ndarray, radius: float) -> np.ndarray:
    """B0 = |g|_inf / radius I: the first unconstrained step just reaches the radius."""
    scale = max(float(np.max(np.abs(g))) / radius, 1e-8) if g.size else 1.0
    return scale * np.eye(g.size)


def start(oracle: Oracle, x0: np.ndarray, lb: np.ndarray, ub: np.ndarray,
          options: SQPOptions) -> SQPState:
    """The state before the first iteration: value and gradient at x0."""
    x = np.clip(np.asarray(x0, dtype=np.float64), lb, ub)
    f, c = oracle.value(x)
    g, A = oracle.gradient(x, options.trust_radius)
    return SQPState(x=x, f=float(f), c=np.asarray(c, dtype=np.float64), g=g, A=A,
                    B=_initial_hessian(g, options.trust_radius), radius=options.trust_radius,
                    grad_radius=options.trust_radius,
                    evaluations=1)


def _solve_qp(state: SQPState, lb: np.ndarray, ub: np.ndarray, radius: float,
              options: SQPOptions) -> np.ndarray | None:
    lo = np.maximum(lb - state.x, -radius)
    hi = np.minimum(ub - state.x, radius)
    kwargs: dict[str, Any] = {}
    if state.c.size:
        kwargs = {"G": -state.A, "h": state.c + 1e-12}  # c + A p >= 0
    P = 0.5 * (state.B + state.B.T)
    p = qpsolvers.solve_qp(P, state.g, lb=lo, ub=hi, solver=options.qp_solver, **kwargs)
    if p is None and state.c.size:
        p = _elastic_qp(state, P, lo, hi, options)
    return None if p is None else np.clip(np.asarray(p, dtype=np.float64), lo, hi)


def _elastic_qp(state: SQPState, P: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                options: SQPOptions) -> np.ndarray | None:
    """The step where c + A p >= 0 cannot be met inside the region: the QP model of the
    L1 merit itself, min g'p + p'Bp/2 + mu sum(t) over c + A p + t >= 0, t >= 0 (the
    elastic mode of SNOPT-like SQPs). It reduces the linearized violation as far as the
    region allows, instead of ignoring the constraints."""
    n, m = state.x.size, state.c.size
    scale = max(float(np.max(np.abs(np.diag(P)))), 1.0)
    Pz = np.zeros((n + m, n + m))
    Pz[:n, :n] = P
    Pz[n:, n:] = 1e-9 * scale * np.eye(m)  # the slacks: strictly convex for the solver
    q = np.concatenate([state.g, np.full(m, options.merit_mu)])
    G = np.hstack([-state.A, -np.eye(m)])
    t_max = np.maximum(-state.c, 0.0) + float(np.sum(np.abs(state.A) @ np.maximum(-lo, hi)))
    z = qpsolvers.solve_qp(Pz, q, G=G, h=state.c + 1e-12,
                           lb=np.concatenate([lo, np.zeros(m)]),
                           ub=np.concatenate([hi, t_max + 1.0]), solver=options.qp_solver)
    return None if z is None else np.asarray(z[:n], dtype=np.float64)


def _bfgs(B: np.ndarray, s: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Self-scaled, Powell-damped BFGS update; keeps B symmetric positive definite.

    Where the measured curvature s'y is below the model's s'Bs, B is first scaled by
    s'y / s'Bs (Oren and Luenberger's self-scaling): curvature learnt far away (the
    exponential ligament penalty of a hyperextending start) then no longer holds the steps
    short once the iterates have left it."""
    Bs = B @ s
    sBs = float(s @ Bs)
    if sBs <= 1e-300:
        return B
    sy = float(s @ y)
    if 0.0 < sy < sBs:
        tau = sy / sBs
        B, Bs, sBs = tau * B, tau * Bs, sy
    theta = 1.0 if sy >= 0.2 * sBs else 0.8 * sBs / (sBs - sy)
    r = theta * y + (1.0 - theta) * Bs
    sr = float(s @ r)
    if sr <= 1e-300:
        return B
    updated: np.ndarray = B - np.outer(Bs, Bs) / sBs + np.outer(r, r) / sr
    return updated


def _predicted_decrease(state: SQPState, p: np.ndarray, mu: float) -> float:
    """The decrease of the L1 merit the quadratic model predicts for step ``p``."""
    lin_c = state.c + state.A @ p if state.c.size else state.c
    return -(float(state.g @ p) + 0.5 * float(p @ state.B @ p)) + mu * (
        _violation(state.c) - _violation(lin_c))


def _accept(oracle: Oracle, state: SQPState, x_new: np.ndarray, f_new: float,
            c_new: np.ndarray, *, step: float, radius: float, rho: float, lb: np.ndarray,
            ub: np.ndarray, options: SQPOptions, t0: float) -> SQPState:
    """Take the step to ``x_new``: the new radius, the gradient there, the BFGS update,
    the history entry and the convergence test."""
    if rho > 0.75 and step > 0.9 * radius:
        radius = min(2.0 * radius, options.max_trust_radius)
    elif rho < 0.25:
        radius *= 0.5
    t_grad = time.perf_counter()
    g_new, A_new = oracle.gradient(x_new, radius)
    state.grad_radius = radius
    grad_s = time.perf_counter() - t_grad
    state.B = _bfgs(state.B, x_new - state.x, g_new - state.g)
    df = state.f - float(f_new)
    state.x, state.f, state.c, state.g, state.A = (x_new, float(f_new),
                                                   np.asarray(c_new), g_new, A_new)
    state.radius = radius
    state.iteration += 1
    state.history.append(Iteration(
        iteration=state.iteration, objective=-state.f, f=state.f, decrease=df,
        step_norm=step, trust_radius=radius, rho=float(rho), violation=_violation(state.c),
        projected_gradient=projected_gradient(state.x, state.g, lb, ub),
        gradient_s=grad_s, wall_s=time.perf_counter() - t0))
    _check_convergence(state, lb, ub, options)
    return state


def _no_step(state: SQPState, radius: float, restarts: int, lb: np.ndarray, ub: np.ndarray,
             options: SQPOptions) -> SQPState:
    """End the solve where no step was acceptable: converged if the point is stationary,
    else stalled."""
    state.radius = radius
    pg = kkt_residual(state, lb, ub)
    stationary = pg <= options.stationary_pg and _violation(state.c) <= 1e-8
    state.status = Status.CONVERGED if stationary else Status.STALLED
    state.message = (f"no acceptable step above the trust radius floor {options.xtol:g} after "
                     f"{restarts} quasi-Newton restarts in iteration {state.iteration + 1} "
                     f"(projected gradient {pg:.3g})" +
                     (": converged to within the step tolerance" if stationary else
                      ": stalled away from a stationary point"))
    return state


def iterate(oracle: Oracle, state: SQPState, lb: np.ndarray, ub: np.ndarray,
            options: SQPOptions) -> SQPState:
    """One SQP iteration from ``state``; returns the new state (status set when done)."""
    t0 = time.perf_counter()
    mu = options.merit_mu
    merit0 = state.f + mu * _violation(state.c)
    radius = state.radius
    rejections = restarts = refreshes = 0
    while True:
        if rejections >= options.max_rejections or radius < options.xtol:
            # the quadratic model no longer predicts the objective: restart it
            if restarts >= options.max_restarts:
                break
            restarts += 1
            state.restarts += 1
            state.B = _initial_hessian(state.g, 0.5 * options.trust_radius)
            radius = 0.5 * options.trust_radius
            rejections = 0
        if radius < 0.25 * (state.grad_radius or state.radius) and (
                refreshes < options.max_gradient_refreshes):
            # the gradient's difference step was chosen for a region much larger than the
            # one left: difference again at this scale
            refreshes += 1
            state.g, state.A = oracle.gradient(state.x, radius)
            state.grad_radius = radius
        rejections += 1
        p = _solve_qp(state, lb, ub, radius, options)
        if p is None or not np.any(p):
            radius *= 0.25
            continue
        pred = _predicted_decrease(state, p, mu)
        x_new = np.clip(state.x + p, lb, ub)
        f_new, c_new = oracle.value(x_new)
        state.evaluations += 1
        actual = merit0 - (f_new + mu * _violation(np.asarray(c_new)))
        rho = actual / pred if pred > 0 else -np.inf
        if np.isfinite(f_new) and rho >= 0.1:
            return _accept(oracle, state, x_new, f_new, c_new, step=float(np.max(np.abs(p))),
                           radius=radius, rho=rho, lb=lb, ub=ub, options=options, t0=t0)
        radius *= 0.25 if rho < 0.0 or not np.isfinite(f_new) else 0.5
    return _no_step(state, radius, restarts, lb, ub, options)


def _check_convergence(state: SQPState, lb: np.ndarray, ub: np.ndarray,
                       options: SQPOptions) -> None:
    pg = projected_gradient(state.x, state.g, lb, ub)
    feasible = _violation(state.c) <= 1e-8
    if feasible and pg <= options.gtol:
        state.status = Status.CONVERGED
        state.message = f"projected gradient {pg:.3g} <= gtol {options.gtol:g}"
        return
    w = options.ftol_window
    if len(state.history) >= w and feasible:
        recent = sum(h.decrease for h in state.history[-w:])
        if abs(recent) <= options.ftol:
            kkt = kkt_residual(state, lb, ub)
            stationary = kkt <= options.stationary_pg
            state.status = Status.CONVERGED if stationary else Status.STALLED
            state.message = (f"objective changed {recent:.3g} over the last {w} iterations "
                             f"(<= ftol {options.ftol:g}), projected gradient {kkt:.3g}"
                             + ("" if stationary else ": stalled away from a stationary point"))
            return
    if state.iteration >= options.max_iterations:
        state.status = Status.ITERATION_LIMIT
        state.message = f"stopped at the iteration limit ({options.max_iterations})"


def minimize(oracle: Oracle, x0: np.ndarray, lb: np.ndarray, ub: np.ndarray,
             options: SQPOptions | None = None, *, state: SQPState | None = None,
             callback: Callable[[SQPState], bool | None] | None = None) -> OptimizationResult:
    """Minimize from ``x0`` (or continue ``state``). ``callback(state)`` runs after
    every iteration; returning True (or raising StopIteration) cancels."""
    options = options or SQPOptions()
    lb = np.asarray(lb, dtype=np.float64)
    ub = np.asarray(ub, dtype=np.float64)
    if state is None:
        state = start(oracle, x0, lb, ub, options)
    elif state.status is not Status.CONVERGED:
        state.status = Status.RUNNING
    if state.iteration >= options.max_iterations:
        state.status, state.message = Status.ITERATION_LIMIT, "iteration limit reached"
    while state.status is Status.RUNNING:
        try:
            state = iterate(oracle, state, lb, ub, options)
            if callback is not None and callback(state) is True:
                raise StopIteration
        except StopIteration:
            state.status, state.message = Status.CANCELLED, "cancelled"
        except Exception as exc:
            state.status, state.message = Status.FAILED, f"{type(exc).__name__}: {exc}"
    return OptimizationResult(x=state.x, f=state.f, status=state.status, message=state.message,
                              iterations=state.iteration, evaluations=state.evaluations,
                              history=state.history)
