"""Evaluators: run a batch of jump simulations and return their outcomes.

The contract (tests/services/test_evaluator_contract.py runs it against every
implementation): results come back in batch order, one per row; each result is
bit-identical whatever evaluator or number of workers produced it; a diverged
simulation is reported as such (status "diverged", objective -inf), never
dropped; bad input raises ``EvaluationError`` naming the problem.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from msk_model.simulate import BatchSimulator
from msk_services.problem import JumpProblem, Outcome
from msk_services.spec import ProblemSpec


class EvaluationError(ValueError):
    """A batch that cannot be evaluated."""


@dataclass(frozen=True)
class Batch:
    """Simulations to run: unknowns (nsim, n), optionally each from a saved state.

    ``start_penalty`` / ``start_peak`` / ``start_com_min`` carry the ligament integral,
    the peak vertical force and the lowest centre of mass reached before
    ``start_times``; ``save_states``
    asks for the integration state at every control node.
    """

    controls: np.ndarray
    start_states: np.ndarray | None = None
    start_times: np.ndarray | None = None
    start_penalty: np.ndarray | None = None
    start_peak: np.ndarray | None = None
    save_states: bool = False
    start_com_min: np.ndarray | None = None

    def __len__(self) -> int:
        return int(np.shape(self.controls)[0])


@dataclass(frozen=True)
class Evaluation:
    """One simulation's outcome, and its states at the nodes when asked for:
    (nsaved, SAVE_EXTRA + nstate) rows of time, penalty, peak force and lowest centre of
    mass so far, then the state."""

    outcome: Outcome
    saved_states: np.ndarray | None = None


class Evaluator(Protocol):
    """Anything that serves a batch of simulations."""

    workers: int

    def evaluate(self, spec: ProblemSpec, batch: Batch) -> list[Evaluation]:
        """Outcomes of ``batch`` for ``spec``, in batch order."""
        ...

    def close(self) -> None:
        """Release workers and threads."""
        ...


_PROBLEMS: dict[str, JumpProblem] = {}


def problem_for(spec: ProblemSpec) -> JumpProblem:
    """The process's JumpProblem for this spec's model (built once per model)."""
    key = spec.key()
    if key not in _PROBLEMS:
        _PROBLEMS[key] = JumpProblem(spec)
    return _PROBLEMS[key]


def _validate(problem: JumpProblem, batch: Batch) -> None:
    c = np.asarray(batch.controls)
    if c.ndim != 2 or c.shape[1] != problem.n:
        raise EvaluationError(f"controls must have shape (nsim, {problem.n}), got {c.shape}")
    if not np.all(np.isfinite(c)) or np.any(c < 0.0) or np.any(c > 1.0):
        raise EvaluationError("controls must be finite excitations within [0, 1]")
    nsim = c.shape[0]
    for name in ("start_states", "start_times", "start_penalty", "start_peak",
                 "start_com_min"):
        v = getattr(batch, name)
        if v is not None and np.shape(v)[0] != nsim:
            raise EvaluationError(f"{name} must have one row per simulation ({nsim})")
    if batch.start_states is not None and np.shape(batch.start_states)[1] != problem.model.nstate:
        raise EvaluationError(f"start_states rows must have {problem.model.nstate} entries")


def run_batch(problem: JumpProblem, simulator: BatchSimulator, batch: Batch
              ) -> list[Evaluation]:
    """Evaluate ``batch`` on ``simulator`` (the shared body of local evaluators)."""
    _validate(problem, batch)
    nsim = len(batch)
    if nsim == 0:
        return []
    node_u = problem.node_u(np.asarray(batch.controls, dtype=np.float64))
    states = (batch.start_states if batch.start_states is not None
              else np.broadcast_to(problem.equilibrium_state, (nsim, problem.model.nstate)))
    results = simulator.run(problem.node_times, node_u, np.asarray(states), batch.start_times,
                            t_end=problem.spec.time_limit_s,
                            save_times=problem.node_times if batch.save_states else None,
                            penalty0=batch.start_penalty, peak0=batch.start_peak,
                            com_min0=batch.start_com_min)
    return [Evaluation(problem.outcome(r), r.saved_states) for r in results]


class LocalEvaluator:
    """Runs batches on this machine's cores, on C threads (one MjData each)."""

    def __init__(self, workers: int | None = None) -> None:
        self.workers = max(1, workers or os.cpu_count() or 1)
        self._simulators: dict[str, BatchSimulator] = {}

    def evaluate(self, spec: ProblemSpec, batch: Batch) -> list[Evaluation]:
        problem = problem_for(spec)
        key = spec.key()
        if key not in self._simulators:
            self._simulators[key] = BatchSimulator(problem.model, self.workers)
        return run_batch(problem, self._simulators[key], batch)

    def close(self) -> None:
        self._simulators.clear()


class SerialEvaluator(LocalEvaluator):
    """One simulation after another on the calling thread."""

    def __init__(self) -> None:
        super().__init__(workers=1)
