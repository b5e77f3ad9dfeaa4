"""The solve use case: run the SQP on a spec, reporting progress through a callback, and
return the solution (like Moco's ``MocoStudy.solve()``); writing files is its ``write()``.

Run directory layout: spec.json (the spec as given), state.npz/state.json (the SQP
state after the last completed iteration; with these a stopped run resumes bit for bit),
and, once the solution is written, result.json and the outputs of
``msk_services.results.write_outputs``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from msk_model.model import JumpModel
from msk_model.simulate import Excitations, Trajectory, simulate
from msk_services.evaluators import Evaluator
from msk_services.iteration import Iteration
from msk_services.oracle import JumpOracle
from msk_services.problem import JumpProblem, Outcome, constraint_status
from msk_services.results import (
    export_texts,
    jsonable,
    jump_metrics,
    step_check_metrics,
    write_outputs,
)
from msk_services.spec import ProblemSpec
from msk_services.sqp import OptimizationResult, SQPOptions, SQPState, Status, minimize


class RunDirError(ValueError):
    """The run directory does not hold a resumable run of this spec."""


def sqp_options(spec: ProblemSpec, max_iterations: int | None = None) -> SQPOptions:
    o = spec.optimizer
    return SQPOptions(max_iterations=max_iterations or o.max_iterations, gtol=o.gtol,
                      ftol=o.ftol, xtol=o.xtol, trust_radius=o.trust_radius,
                      max_trust_radius=o.max_trust_radius, qp_solver=o.qp_solver)


def _load_state(spec: ProblemSpec, outdir: Path, resume: bool) -> SQPState | None:
    """The saved state to resume from (checked against ``spec``), or None after writing
    ``spec.json`` for a fresh run."""
    spec_file = outdir / "spec.json"
    if not resume:
        spec_file.write_text(spec.model_dump_json(indent=2))
        return None
    if not (outdir / "state.npz").exists() or not spec_file.exists():
        raise RunDirError(f"{outdir}: nothing to resume (no state.npz / spec.json)")
    saved_spec = ProblemSpec.model_validate_json(spec_file.read_text())
    if saved_spec.model_dump(exclude={"optimizer"}) != spec.model_dump(exclude={"optimizer"}):
        raise RunDirError(f"{outdir}: the saved run is of a different problem spec")
    return SQPState.load(outdir / "state")


def _progress_callback(oracle: JumpOracle, outdir: Path | None, max_iterations: int,
                       on_progress: Callable[[Iteration], bool | None] | None
                       ) -> Callable[[SQPState], bool]:
    """The SQP's callback: save the state, complete the iteration's record (jump height,
    lift-off, penalty, time split), tell ``on_progress`` (the record with its iterate);
    True cancels."""
    last: dict[str, float] = {"t": time.perf_counter(), "sim": oracle.sim_wall_s,
                              "sims": oracle.sims}

    def save(st: SQPState) -> None:
        if outdir is not None:
            st.save(outdir / "state")

    def callback(st: SQPState) -> bool:
        save(st)
        if not st.history or st.history[-1].iteration != st.iteration:
            return False  # the SQP stopped without a new accepted step: nothing to report
        now = time.perf_counter()
        out = oracle.evaluate(st.x).outcome
        sim_s = oracle.sim_wall_s - last["sim"]
        it_s = now - last["t"]
        record = st.history[-1].with_problem(
            max_iterations=max_iterations, jump_height_m=out.jump_height_m,
            liftoff_time_s=out.liftoff_time_s, penalty=out.penalty, iteration_s=it_s,
            sim_s=sim_s, optimizer_s=it_s - sim_s, sims=int(oracle.sims - last["sims"]),
            node_start_saving=oracle.stats.node_start_saving)
        st.history[-1] = record
        save(st)
        last.update(t=now, sim=oracle.sim_wall_s, sims=oracle.sims)
        if on_progress is None:
            return False
        return bool(on_progress(record.with_problem(iterate=st.x.copy())))

    return callback


def solve(spec: ProblemSpec, evaluator: Evaluator, outdir: Path | None = None, *,
          resume: bool = False, max_iterations: int | None = None,
          on_progress: Callable[[Iteration], bool | None] | None = None) -> JumpSolution:
    """Solve ``spec``; ``on_progress(record)`` hears every iteration (``record.iterate``
    set) and returning True cancels after it.

    With ``outdir`` the SQP state is saved there after every iteration; with ``resume``
    the run continues from ``outdir``'s saved state, which must come from the same spec,
    and the iterates are then bit-identical to a run that was never interrupted. Nothing
    else is written: that is :meth:`JumpSolution.write`.
    """
    t0 = time.perf_counter()
    state: SQPState | None = None
    if outdir is not None:
        outdir = Path(outdir)
        outdir.mkdir(parents=True, exist_ok=True)
        state = _load_state(spec, outdir, resume)
    elif resume:
        raise RunDirError("resume needs the run directory")
    oracle = JumpOracle(spec, evaluator)
    options = sqp_options(spec, max_iterations)
    x0 = oracle.initial_guess()
    callback = _progress_callback(oracle, outdir, options.max_iterations, on_progress)
    result = minimize(oracle, x0, oracle.lb, oracle.ub, options, state=state,
                      callback=callback)
    return JumpSolution(spec=spec, problem=oracle.problem, optimization=result,
                        sims=oracle.sims, wall_s=time.perf_counter() - t0)


def _native(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


@dataclass(frozen=True, eq=False)
class JumpSolution:
    """A solved jump: the optimizer's result and, computed when first asked for, the
    final iterate simulated with everything recorded, its metrics and exports.

    ``write(outdir)`` writes them all (result.json, the exports, history, metrics, the
    report); ``summary()`` is result.json's content.
    """

    spec: ProblemSpec
    problem: JumpProblem
    optimization: OptimizationResult
    sims: int  # simulations the solve ran (this session's, after a resume)
    wall_s: float  # seconds the solve took (this session's)

    @property
    def status(self) -> Status:
        return self.optimization.status

    @property
    def message(self) -> str:
        return self.optimization.message

    @property
    def iterations(self) -> int:
        return self.optimization.iterations

    @property
    def x(self) -> np.ndarray:
        """The optimal unknowns (n,), in [0, 1]."""
        return self.optimization.x

    @property
    def f(self) -> float:
        """The minimized value: -(jump height - eq. 11 penalty)."""
        return self.optimization.f

    @property
    def model(self) -> JumpModel:
        return self.problem.model

    @property
    def standing_com_height_m(self) -> float:
        return self.problem.standing_height

    @cached_property
    def node_excitations(self) -> np.ndarray:
        """The optimal excitations at the control nodes (nnode, 54)."""
        return self.problem.node_u(self.optimization.x)

    @cached_property
    def trajectory(self) -> Trajectory:
        """The optimal jump, recorded every 5 steps, following the flight."""
        p = self.problem
        return simulate(p.model, Excitations(p.node_times, self.node_excitations),
                        p.equilibrium_state, t_end=self.spec.time_limit_s, record_every=5)

    @cached_property
    def outcome(self) -> Outcome:
        """The objective's parts for the recorded jump."""
        return self.problem.outcome(self.trajectory.result)

    @cached_property
    def metrics(self) -> Mapping[str, Any]:
        """``results.jump_metrics`` of the recorded jump, its step check
        (``results.step_check_metrics``: the objective and jump at 2x and 4x the steps) and
        ``constraints``, the spec's constraints there (``problem.constraint_status``)."""
        p = self.problem
        check = step_check_metrics(
            self.model, Excitations(p.node_times, self.node_excitations), p.equilibrium_state,
            t_end=self.spec.time_limit_s, standing_com_height=self.standing_com_height_m,
            penalty_weight=self.spec.penalty_weight)
        return {**jump_metrics(self.model, self.trajectory, self.standing_com_height_m),
                **check, "constraints": constraint_status(self.spec.constraints, self.outcome)}

    @cached_property
    def exports(self) -> Mapping[str, str]:
        """The ``results.EXPORTS`` as text, by file name."""
        return export_texts(self.model, self.trajectory, self.problem.node_times,
                            self.node_excitations)

    def summary(self) -> dict[str, Any]:
        """result.json: the metrics (``status`` as ``sim_status``; the objective's parts
        from :attr:`outcome`), the optimizer's status, message, iterations and objective,
        simulations, wall time and number of unknowns; JSON-ready values."""
        metrics = {("sim_status" if k == "status" else k): v for k, v in self.metrics.items()}
        out = self.outcome
        summary = {
            **{k: v for k, v in metrics.items() if k not in ("jump_height_m", "liftoff_time_s",
                                                              "peak_vgrf_n")},
            "status": self.status.value,
            "message": self.message,
            "iterations": self.iterations,
            "objective": -self.f,
            "jump_height_m": out.jump_height_m,
            "liftoff_time_s": out.liftoff_time_s,
            "peak_vgrf_n": out.peak_vgrf_n,
            "penalty": out.penalty,
            "sims": self.sims,
            "wall_s": self.wall_s,
            "n_unknowns": self.problem.n,
        }
        return {k: _native(v) for k, v in summary.items()}

    def write(self, outdir: Path, *, report: bool = True) -> Path:
        """Write result.json, the exports, history.json, metrics.json and (with ``report``)
        report.html with its figures into ``outdir``; returns result.json's path."""
        out = Path(outdir)
        out.mkdir(parents=True, exist_ok=True)
        write_outputs(out, self.model, self.trajectory, self.problem.node_times,
                      self.node_excitations, [h.to_dict() for h in self.optimization.history],
                      self.metrics,
                      exports=self.exports, report=report)
        path = out / "result.json"
        path.write_text(json.dumps(self.summary(), indent=2, default=jsonable))
        return path
