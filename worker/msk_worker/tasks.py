"""The worker's one task: evaluate a batch of simulations of a spec.

A message carries the spec's JSON and a batch payload (msk_worker.codec) and
comes back as small results: outcomes, and saved states only when the batch
asks for them (the nominal). Each worker process keeps one LocalEvaluator on
its threads, and problem_for keeps one model per model configuration, so the
model is built once per process, on the first message that needs it.

A worker trusts no message: anyone who reaches the broker can queue one. Before
any model is built, a message is refused (an ``error`` of kind ``BudgetError``)
when its spec asks for more integration steps per simulation, or its batch for more
simulations, than this worker's budget (``WorkerSettings``), or when its arrays do
not match their declared shapes and the spec's unknowns.
"""

from __future__ import annotations

import binascii
import math
import os
import socket
import time
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from celery import Celery

from msk_model.fingerprint import numerics_fingerprint
from msk_services.evaluators import EvaluationError, LocalEvaluator, problem_for
from msk_services.spec import ProblemSpec
from msk_worker.codec import Payload, decode_batch, encode_evaluations
from msk_worker.settings import TASK_NAME

_EVALUATORS: dict[int, LocalEvaluator] = {}
THREADS_COMMAND = "msk_threads"
"""The remote-control command a worker answers with its simulation threads per process."""


@dataclass(frozen=True)
class Budget:
    """What one message may ask of a worker."""

    max_steps_per_simulation: int = 15_000
    max_simulations_per_message: int = 4096


class BudgetError(ValueError):
    """A message over this worker's budget, or whose arrays are not what they say."""


@lru_cache(maxsize=16)
def _spec(spec_json: str) -> ProblemSpec:
    return ProblemSpec.model_validate_json(spec_json)


def check_budget(spec: ProblemSpec, batch: Payload, budget: Budget) -> None:
    """Raise ``BudgetError`` saying why, for a message this worker must not run."""
    steps = spec.time_limit_s / spec.model.timestep_s
    if steps > budget.max_steps_per_simulation:
        raise BudgetError(
            f"refused: time_limit_s / model.timestep_s = {steps:.0f} integration steps per "
            f"simulation; this worker allows {budget.max_steps_per_simulation} "
            "(MSK_MAX_STEPS_PER_SIMULATION)")
    controls = batch["controls"]
    shape = controls["shape"]
    wanted = f"refused: controls must have shape (nsim, {spec.n_unknowns})"
    if not (isinstance(shape, list) and len(shape) == 2
            and all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape)):
        raise BudgetError(f"{wanted}, got {shape!r}")
    nsim, nx = shape
    if nsim > budget.max_simulations_per_message:
        raise BudgetError(f"refused: {nsim} simulations in one message; this worker allows "
                          f"{budget.max_simulations_per_message} "
                          "(MSK_MAX_SIMULATIONS_PER_MESSAGE)")
    if nx != spec.n_unknowns:  # worded as every evaluator words it (the contract suite)
        raise BudgetError(f"{wanted}, got ({nsim}, {nx})")
    text = controls["b64"]
    if not isinstance(text, str) or len(text) != 4 * math.ceil(8 * nsim * nx / 3):
        raise BudgetError("refused: the controls' data does not match their shape")


def evaluate_payload(spec_json: str, batch: Payload, *, threads: int,
                     budget: Budget | None = None) -> Payload:
    """Outcomes of ``batch`` for the spec in ``spec_json`` on ``threads`` threads.

    Returns {"evaluations", "sim_s", "load_s", "wall_s", "threads", "pid", "host",
    "numerics"} (load_s: building the model, on a process's first message of it;
    numerics: ``numerics_fingerprint()``), or {"error",
    "kind"} for a batch or spec that cannot be evaluated or is over ``budget``
    (default ``Budget()``; retried by no one).
    """
    t0 = time.perf_counter()
    try:
        if not isinstance(spec_json, str) or not isinstance(batch, dict):
            raise BudgetError("refused: a message is (spec JSON, batch payload)")
        spec = _spec(spec_json)
        check_budget(spec, batch, budget or Budget())
        b = decode_batch(batch)
        problem_for(spec).equilibrium_state  # noqa: B018  (the model, built once per process)
        t1 = time.perf_counter()
        if threads not in _EVALUATORS:
            _EVALUATORS[threads] = LocalEvaluator(threads)
        evs = _EVALUATORS[threads].evaluate(spec, b)
    except (EvaluationError, ValueError, KeyError, TypeError, IndexError, AttributeError,
            binascii.Error) as exc:
        return {"error": str(exc), "kind": type(exc).__name__}
    t2 = time.perf_counter()
    return {"evaluations": encode_evaluations(evs), "sim_s": t2 - t1, "load_s": t1 - t0,
            "wall_s": t2 - t0, "threads": threads, "pid": os.getpid(),
            "host": socket.gethostname(), "numerics": numerics_fingerprint()}


def register(app: Celery, *, threads: int | None, budget: Budget | None = None) -> None:
    """Register the evaluation task on ``app``; ``threads`` None: the process's
    cores divided by the worker's concurrency (decided when the worker starts);
    every message is checked against ``budget`` (default ``Budget()``)."""
    from celery.signals import worker_init

    chosen: dict[str, int | None] = {"threads": threads}

    @worker_init.connect(weak=False)
    def _size_threads(sender: Any = None, **_: Any) -> None:
        # before the pool forks, so every child inherits the decision
        if getattr(sender, "app", None) is not app:
            return
        if chosen["threads"] is None:
            cores = len(os.sched_getaffinity(0))
            chosen["threads"] = max(1, cores // max(1, int(sender.concurrency or 1)))
        numerics_fingerprint()  # the children inherit it, and the inspect reply is instant

    from celery.worker.control import inspect_command

    @inspect_command(name=THREADS_COMMAND)
    def _report_threads(state: Any) -> dict[str, int | str | None]:
        """``GET /workers`` asks each worker how many simulation threads it runs, and
        its numerics fingerprint."""
        return {"threads": chosen["threads"], "numerics": numerics_fingerprint()}

    @app.task(name=TASK_NAME, bind=True, shared=False, acks_late=True, ignore_result=False)
    def evaluate_batch(self: Any, spec_json: str, batch: Payload) -> Payload:
        return evaluate_payload(spec_json, batch, threads=chosen["threads"] or 1,
                                budget=budget)
