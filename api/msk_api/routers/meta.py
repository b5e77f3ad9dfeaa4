"""Routes of the ``service`` tag: health, the model, example specs, the workers and the
job statuses (docs/api.md)."""

from __future__ import annotations

import logging
import math
import threading
from typing import Any

from fastapi import APIRouter

from msk_api.context import Ctx
from msk_api.runner import EmbeddedRunner
from msk_api.schemas import (
    ConstraintQuantity,
    ExampleList,
    Health,
    ModelInfo,
    StatusList,
    Worker,
    WorkerList,
)
from msk_model.fingerprint import numerics_fingerprint
from msk_model.muscles import ACTUATORS
from msk_model.skeleton import coordinate_names
from msk_services.jobs import JobStore
from msk_services.spec import CONSTRAINT_MEANING, CONSTRAINT_RANGE, ProblemSpec, examples
from msk_services.status import RESUMABLE, TERMINAL, Status, ordered

log = logging.getLogger(__name__)
VERSION = "0.1.0"

router = APIRouter(tags=["service"])


class LocalWorkers:
    """Embedded mode: this process's C threads, busy while a job simulates."""

    def __init__(self, runner: EmbeddedRunner, store: JobStore, name: str) -> None:
        self.runner, self.store, self.name = runner, store, name

    def workers(self) -> list[dict[str, Any]]:
        running = self.store.list(Status.RUNNING, limit=1)
        busy, active, processed = 0.0, 0, 0
        mine = [j for j in running if j.owner == self.store.owner]
        if mine and self.runner.alive:
            active = 1
            its = self.store.iterations(mine[0].id)
            if its:
                last = its[-1]
                total = last.iteration_s if math.isfinite(last.iteration_s) else 0.0
                sim = last.sim_s if math.isfinite(last.sim_s) else 0.0
                busy = min(1.0, sim / total) if total > 0 else 1.0
                processed = sum(r.sims or 0 for r in its)
            else:
                busy = 1.0
        return [{"name": self.name, "kind": "local", "concurrency": 1,
                 "threads": self.runner.threads, "active_tasks": active, "busy": busy,
                 "processed": processed, "numerics": _FINGERPRINT.get()}]


class _Fingerprint:
    """This process's numerics fingerprint, computed once on a background thread so that
    no request waits the few seconds of the model's build (None until then, or if it
    failed, which is logged)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self.value: str | None = None

    def get(self) -> str | None:
        with self._lock:
            if self._thread is None:
                self._thread = threading.Thread(target=self._compute, daemon=True,
                                                name="numerics-fingerprint")
                self._thread.start()
        return self.value

    def _compute(self) -> None:
        try:
            self.value = numerics_fingerprint()
        except Exception:
            log.exception("the numerics fingerprint could not be computed")


_FINGERPRINT = _Fingerprint()


@router.get("/health", response_model=Health)
def health(ctx: Ctx) -> Health:
    counts = ctx.store.counts()
    return Health(status="ok", mode=ctx.settings.mode, database=ctx.store.backend,
                  auth_required=ctx.settings.api_token is not None, version=VERSION,
                  jobs={"queued": counts["queued"], "running": counts["running"]})


@router.get("/statuses", response_model=StatusList)
def statuses() -> StatusList:
    """Every job status, those a job may be resumed from, and those of a finished job:
    the one definition (``msk_services.status``) the dashboard reads."""
    return StatusList(statuses=list(Status), resumable=ordered(RESUMABLE),
                      terminal=ordered(TERMINAL))


@router.get("/model", response_model=ModelInfo)
def model_info() -> ModelInfo:
    """The muscles, coordinates, default spec and constrainable quantities."""
    quantities = [ConstraintQuantity(quantity=q, unit=unit, description=text,
                                     min=CONSTRAINT_RANGE[q][0], max=CONSTRAINT_RANGE[q][1])
                  for q, (unit, text) in CONSTRAINT_MEANING.items()]
    return ModelInfo(muscles=list(ACTUATORS), coordinates=coordinate_names(),
                     defaults=ProblemSpec(), constraints=quantities)


@router.get("/examples", response_model=ExampleList)
def example_specs() -> ExampleList:
    return ExampleList(items=[{"name": n, "spec": s} for n, s in examples().items()])


@router.get("/workers", response_model=WorkerList)
def worker_list(ctx: Ctx) -> WorkerList:
    if ctx.workers is None:
        return WorkerList(mode=ctx.settings.mode, workers=[])
    try:
        found = [Worker(**w) for w in ctx.workers.workers()]
    except Exception as exc:  # the broker is down: say so, not 500
        log.warning("listing workers failed: %s", exc)
        return WorkerList(mode=ctx.settings.mode, workers=[],
                          error=f"{type(exc).__name__}: {exc}")
    prints = {w.numerics for w in found if w.numerics is not None}
    return WorkerList(mode=ctx.settings.mode, workers=found, numerics_agree=len(prints) <= 1)
