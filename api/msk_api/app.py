"""The FastAPI app: ``create_app(settings, store, ...)`` builds it; nothing is made at import.

Routes are those of docs/api.md. Store calls are synchronous, so plain ``def``
routes run on the thread pool; the event stream is asynchronous and shares one
poll per job among its listeners (``msk_api.events``). Errors: 422 names the
field, 404 an unknown job, 409 a state change that is not allowed, 401 a
missing token, 403 a cross-site write to a tokenless server, 400 a foreign
``Host``, 413 a body over the limit, 429 a full queue; bad input never gives a
500 (docs/decisions/0023, 0024).
"""

from __future__ import annotations

import asyncio
import logging
import math
import re
import threading
from collections import OrderedDict
from collections.abc import AsyncIterator, Callable, Hashable
from contextlib import asynccontextmanager
from typing import Annotated, Any, Protocol

import numpy as np
from fastapi import Depends, FastAPI, Header, HTTPException, Path, Query, Request
from fastapi.exceptions import RequestValidationError
from fastapi.middleware.gzip import GZipMiddleware
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from sse_starlette.sse import EventSourceResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from msk_api.auth import require_token
from msk_api.body import BodyLimit
from msk_api.errors import http_error, validation_error
from msk_api.events import EventHub, job_events
from msk_api.hosts import AllowedHosts, served_hosts
from msk_api.model_export import router as model_export_router
from msk_api.origin import CrossSiteWrites
from msk_api.runner import EmbeddedRunner
from msk_api.schemas import (
    ExampleList,
    ExportItem,
    ExportList,
    Health,
    IterateOut,
    Iteration,
    IterationPage,
    JobDetail,
    JobPage,
    JobSummary,
    ModelInfo,
    ResultOut,
    ResumeRequest,
    Worker,
    WorkerList,
)
from msk_api.settings import ApiSettings
from msk_api.studies_routes import studies_router
from msk_model.io import finite_or_none
from msk_model.muscles import ACTUATORS
from msk_model.skeleton import coordinate_names
from msk_services.jobs import (
    Job,
    JobError,
    JobStateError,
    JobStatus,
    UnknownJobError,
    delete_job,
)
from msk_services.outputs import EXPORTS, comparison_rows
from msk_services.replay import REPLAY_FPS, load_replay, replay_json
from msk_services.spec import ProblemSpec, examples
from msk_services.sqlstore import SqlJobStore, UnknownArtifactError
from msk_web import STATIC_DIR

log = logging.getLogger(__name__)

VERSION = "0.1.0"
_MEDIA = {".mot": "text/plain", ".sto": "text/plain", ".csv": "text/csv"}
MAX_ITERATION = 10_000_000
"""The largest iteration number a query names (``after``, a path, ``Last-Event-ID``)."""
_EVENT_ID = re.compile(r"-?[0-9]{1,12}")


class WorkerSource(Protocol):
    """Who evaluates simulations, and how busy they are (``Worker`` dicts)."""

    def workers(self) -> list[dict[str, Any]]:
        ...


class LocalWorkers:
    """Embedded mode: this process's C threads, busy while a job simulates."""

    def __init__(self, runner: EmbeddedRunner, store: SqlJobStore, name: str) -> None:
        self.runner, self.store, self.name = runner, store, name

    def workers(self) -> list[dict[str, Any]]:
        running = self.store.list(JobStatus.RUNNING, limit=1)
        busy, active, processed = 0.0, 0, 0
        mine = [j for j in running if j.owner == self.store.owner]
        if mine and self.runner.alive:
            active = 1
            its = self.store.iterations(mine[0].id)
            if its:
                last = its[-1]
                total = float(last.get("iteration_s") or 0.0)
                busy = min(1.0, float(last.get("sim_s") or 0.0) / total) if total > 0 else 1.0
                processed = int(sum(int(r.get("sims") or 0) for r in its))
            else:
                busy = 1.0
        return [{"name": self.name, "kind": "local", "concurrency": 1,
                 "threads": self.runner.threads, "active_tasks": active, "busy": busy,
                 "processed": processed}]


def _budget_errors(spec: ProblemSpec, settings: ApiSettings) -> list[dict[str, Any]]:
    """FastAPI-style 422 entries for a spec over this server's budgets."""
    errors = []
    if spec.optimizer.max_iterations > settings.max_iterations:
        errors.append({"loc": ["body", "optimizer", "max_iterations"],
                       "msg": f"at most {settings.max_iterations} iterations per job on this "
                              "server", "type": "budget", "input": spec.optimizer.max_iterations})
    steps = spec.time_limit_s / spec.model.timestep_s
    if steps > settings.max_steps_per_simulation:
        errors.append({"loc": ["body", "time_limit_s"],
                       "msg": f"time_limit_s / model.timestep_s = {steps:.0f} steps per "
                              f"simulation; this server allows "
                              f"{settings.max_steps_per_simulation}",
                       "type": "budget", "input": spec.time_limit_s})
    return errors


def last_event_id(value: str | None) -> int | None:
    """The iteration a ``Last-Event-ID`` names, or None for one that does not parse
    (ignored, as the EventSource specification does with unknown ids)."""
    if value is None or not _EVENT_ID.fullmatch(value.strip()):
        return None
    return max(-1, min(int(value.strip()), MAX_ITERATION))


def _progress_of(iterations: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The progress fields of a JobSummary from a job's iteration records."""
    if not iterations:
        return None
    heights = [r["jump_height_m"] for r in iterations
               if isinstance(r.get("jump_height_m"), float)
               and math.isfinite(r["jump_height_m"])]
    times = [r["iteration_s"] for r in iterations if isinstance(r.get("iteration_s"), float)]
    objective = iterations[-1].get("objective")
    return {"iterations_done": len(iterations), "last_iteration": iterations[-1]["iteration"],
            "best_jump_height_m": max(heights) if heights else None,
            "mean_iteration_s": sum(times) / len(times) if times else None,
            "last_objective": objective if isinstance(objective, float)
            and math.isfinite(objective) else None}


class _LruCache:
    """The ``size`` most recently used values by key, each made once by ``make``."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._items: OrderedDict[Hashable, Any] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: Hashable, make: Callable[[], Any]) -> Any:
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return self._items[key]
        value = make()
        with self._lock:
            self._items[key] = value
            while len(self._items) > self.size:
                self._items.popitem(last=False)
        return value


def create_app(settings: ApiSettings, store: SqlJobStore, *,
               runner: EmbeddedRunner | None = None,
               workers: WorkerSource | None = None) -> FastAPI:
    """The API over ``store``. With ``runner`` (embedded mode) jobs run in this
    process, started and stopped with the app; ``workers`` reports the worker pool."""
    hub = EventHub(store.get, store.iterations, settings.events_poll_s)
    replays = _LruCache(8)  # decoded replays by (job, finish time)
    views = _LruCache(256)  # rendered JobDetail bytes by job version
    if workers is None and runner is not None:
        workers = LocalWorkers(runner, store, f"embedded@{store.owner.split('@')[-1]}")

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        if runner is not None:
            runner.start()
        try:
            yield
        finally:
            if runner is not None:
                await asyncio.to_thread(runner.stop)

    app = FastAPI(title="msk-opt", version=VERSION, lifespan=lifespan,
                  description="Predictive simulation of the maximal vertical jump "
                              "(Anderson & Pandy 1999): submit problems, follow the "
                              "optimization, fetch results. docs/api.md in the repository.")
    # outermost last: the Host check, then cross-site writes, then the body's size
    # trajectories are ~0.4 MB of JSON digits; event streams are excluded by Starlette
    app.add_middleware(GZipMiddleware, minimum_size=1000)
    app.add_middleware(BodyLimit, limit=settings.max_body_bytes)
    if settings.api_token is None:
        app.add_middleware(CrossSiteWrites)
    app.add_middleware(AllowedHosts,
                       hosts=served_hosts(settings.allowed_hosts, settings.bind_host))
    app.add_exception_handler(RequestValidationError, validation_error)
    app.add_exception_handler(StarletteHTTPException, http_error)

    Auth = Depends(require_token(settings.api_token))
    run_root = runner.coordinator.run_root if runner is not None else None

    @app.exception_handler(UnknownJobError)
    async def _unknown(_r: Request, exc: UnknownJobError) -> JSONResponse:
        return JSONResponse({"detail": str(exc)}, status_code=404)

    @app.exception_handler(JobStateError)
    async def _state(_r: Request, exc: JobStateError) -> JSONResponse:
        return JSONResponse({"detail": str(exc)}, status_code=409)

    @app.exception_handler(JobError)
    async def _job_error(_r: Request, exc: JobError) -> JSONResponse:
        return JSONResponse({"detail": str(exc)}, status_code=400)

    def detail(job: Job) -> JobDetail:
        return JobDetail.of_job(job, store.progress([job.id]).get(job.id))

    def finished(job_id: str) -> Job:
        job = store.get(job_id)
        if job.result is None:
            raise HTTPException(409, f"job {job_id} is {job.status.value}; it has no result "
                                     "yet")
        return job

    # -- service -------------------------------------------------------------------

    @app.get("/health", response_model=Health, tags=["service"])
    def health() -> Health:
        counts = store.counts()
        return Health(status="ok", mode=settings.mode, database=store.engine.dialect.name,
                      auth_required=settings.api_token is not None, version=VERSION,
                      jobs={"queued": counts["queued"], "running": counts["running"]})

    @app.get("/model", response_model=ModelInfo, tags=["service"])
    def model_info() -> ModelInfo:
        return ModelInfo(muscles=list(ACTUATORS), coordinates=coordinate_names(),
                         defaults=ProblemSpec())

    app.include_router(model_export_router)
    app.include_router(studies_router(store, settings, run_root))

    @app.get("/examples", response_model=ExampleList, tags=["service"])
    def example_specs() -> ExampleList:
        return ExampleList(items=[{"name": n, "spec": s} for n, s in examples().items()])

    @app.get("/workers", response_model=WorkerList, tags=["service"])
    def worker_list() -> WorkerList:
        if workers is None:
            return WorkerList(mode=settings.mode, workers=[])
        try:
            found = [Worker(**w) for w in workers.workers()]
        except Exception as exc:  # the broker is down: say so, not 500
            log.warning("listing workers failed: %s", exc)
            return WorkerList(mode=settings.mode, workers=[],
                              error=f"{type(exc).__name__}: {exc}")
        return WorkerList(mode=settings.mode, workers=found)

    # -- jobs ----------------------------------------------------------------------

    @app.post("/jobs", status_code=201, response_model=JobDetail, dependencies=[Auth],
              tags=["jobs"], responses={401: {}, 403: {}, 413: {}, 429: {}})
    def submit(spec: ProblemSpec) -> JSONResponse | JobDetail:
        errors = _budget_errors(spec, settings)
        if errors:
            return JSONResponse({"detail": errors}, status_code=422)
        if store.count(JobStatus.QUEUED) >= settings.max_queued_jobs:
            raise HTTPException(429, f"{settings.max_queued_jobs} jobs are queued already; "
                                     "try again when some have run")
        return detail(store.get(store.submit(spec)))

    @app.get("/jobs", response_model=JobPage, tags=["jobs"])
    def list_jobs(status_: Annotated[JobStatus | None, Query(alias="status")] = None,
                  limit: Annotated[int, Query(ge=1, le=500)] = 50,
                  offset: Annotated[int, Query(ge=0, le=10_000_000)] = 0) -> JobPage:
        jobs = store.list(status_, limit=limit, offset=offset, newest_first=True)
        progress = store.progress([j.id for j in jobs])
        return JobPage(items=[JobSummary.of(j, progress.get(j.id)) for j in jobs],
                       total=store.count(status_), limit=limit, offset=offset)

    @app.get("/jobs/{job_id}", response_model=JobDetail, tags=["jobs"],
             responses={404: {}})
    def get_job(job_id: str) -> Response:
        # the most polled route: one primary-key read, then the rendered JSON of this
        # version of the job (every change bumps updated_at) comes from a cache
        job = store.get(job_id)
        version = (job.id, job.updated_at, job.status.value, job.cancel_requested, job.message)
        return Response(views.get(version, lambda: detail(job).model_dump_json().encode()),
                        media_type="application/json")

    @app.delete("/jobs/{job_id}", status_code=204, dependencies=[Auth], tags=["jobs"],
                response_class=Response, responses={401: {}, 403: {}, 404: {}, 409: {}})
    def delete(job_id: str) -> Response:
        """Delete a job that is neither queued nor running, with its iterations and
        results (embedded mode: its run directory too)."""
        delete_job(store, job_id, run_root)
        return Response(status_code=204)

    @app.get("/jobs/{job_id}/iterations", response_model=IterationPage, tags=["jobs"],
             responses={404: {}})
    def iterations(job_id: str, after: Annotated[int, Query(ge=-1, le=MAX_ITERATION)] = -1
                   ) -> IterationPage:
        return IterationPage(items=[Iteration(**finite_or_none(r))
                                    for r in store.iterations(job_id, after)])

    @app.get("/jobs/{job_id}/iterations/{iteration}", response_model=IterateOut,
             tags=["jobs"], responses={404: {}})
    def iterate(job_id: str, iteration: Annotated[int, Path(ge=0, le=MAX_ITERATION)]
                ) -> IterateOut:
        x = store.iterate(job_id, iteration)
        if x is None:
            raise HTTPException(404, f"job {job_id} has no iterate for iteration {iteration}")
        return IterateOut(iteration=iteration, iterate=[float(v) for v in x])

    @app.post("/jobs/{job_id}/cancel", response_model=JobDetail, dependencies=[Auth],
              tags=["jobs"], responses={401: {}, 403: {}, 404: {}, 409: {}})
    def cancel(job_id: str) -> JobDetail:
        return detail(store.request_cancel(job_id))

    @app.post("/jobs/{job_id}/resume", response_model=JobDetail, dependencies=[Auth],
              tags=["jobs"], responses={401: {}, 403: {}, 404: {}, 409: {}})
    def resume(job_id: str, body: ResumeRequest | None = None) -> JobDetail | JSONResponse:
        job = store.get(job_id)
        if job.status is JobStatus.INVALID:
            raise JobStateError(job_id, f"job {job_id} is invalid ({job.error}); it can only "
                                "be deleted")
        spec = job.problem_spec()
        budget = body.max_iterations if body and body.max_iterations else None
        if budget is not None:
            spec = spec.model_copy(update={"optimizer": spec.optimizer.model_copy(
                update={"max_iterations": budget})})
            errors = _budget_errors(spec, settings)
            if errors:
                return JSONResponse({"detail": errors}, status_code=422)
        done = store.progress([job_id]).get(job_id, {}).get("last_iteration", 0)
        if job.status is JobStatus.ITERATION_LIMIT and spec.optimizer.max_iterations <= done:
            raise HTTPException(409, f"job {job_id} used its {done} iterations; resume it "
                                     "with a larger max_iterations")
        return detail(store.requeue(job_id, spec if budget is not None else None))

    @app.get("/jobs/{job_id}/result", response_model=ResultOut, tags=["results"],
             responses={404: {}, 409: {}})
    def result(job_id: str) -> ResultOut:
        job = finished(job_id)
        summary = job.result or {}
        return ResultOut(summary=finite_or_none(summary), comparison=comparison_rows(summary))

    @app.get("/jobs/{job_id}/trajectory", tags=["results"], responses={404: {}, 409: {}})
    def trajectory(job_id: str, fps: Annotated[float, Query(
            gt=0.0, le=REPLAY_FPS, allow_inf_nan=False,
            description="frames per second, at most the stored 500")] = 100.0
                   ) -> JSONResponse:
        """The optimal jump for plots and 3D replay (docs/api.md, ``Trajectory``)."""
        job = finished(job_id)

        def load() -> Any:
            return load_replay(lambda n: store.get_artifact(job_id, n),
                               lambda: store.artifact_names(job_id))

        try:
            arrays, meta = replays.get((job_id, job.finished_at or 0.0), load)
        except (KeyError, UnknownArtifactError) as exc:
            raise HTTPException(409, f"job {job_id} finished without a stored trajectory"
                                ) from exc
        return JSONResponse(replay_json(arrays, meta, job_id=job_id, fps=fps))

    @app.get("/jobs/{job_id}/exports", response_model=ExportList, tags=["results"],
             responses={404: {}})
    def exports(job_id: str) -> ExportList:
        names = {n[len("export/"):] for n in store.artifact_names(job_id)
                 if n.startswith("export/")}
        return ExportList(items=[ExportItem(name=n, url=f"/jobs/{job_id}/exports/{n}",
                                            media_type=_MEDIA[n[n.rindex("."):]])
                                 for n in EXPORTS if n in names])

    @app.get("/jobs/{job_id}/exports/{name}", tags=["results"], responses={404: {}},
             response_class=Response)
    def export_file(job_id: str, name: str) -> Response:
        if name not in EXPORTS:
            raise HTTPException(404, f"no export {name!r}; there are {', '.join(EXPORTS)}")
        try:
            data = store.get_artifact(job_id, f"export/{name}")
        except UnknownArtifactError as exc:
            raise HTTPException(404, f"job {job_id} has no {name} (not finished?)") from exc
        return Response(np.asarray(data, dtype=np.uint8).tobytes(),
                        media_type=_MEDIA[name[name.rindex("."):]],
                        headers={"Content-Disposition":
                                 f'attachment; filename="{job_id}-{name}"'})

    @app.get("/jobs/{job_id}/events", tags=["jobs"], responses={
        200: {"content": {"text/event-stream": {}},
              "description": "status, iteration (id = its number) and end events"},
        404: {}})
    async def events(job_id: str, request: Request,
                     after: Annotated[int, Query(ge=-1, le=MAX_ITERATION)] = -1,
                     last_event_id_header: Annotated[str | None,
                                                     Header(alias="last-event-id")] = None
                     ) -> EventSourceResponse:
        """Server-sent events of the job; ``Last-Event-ID`` resumes after that iteration
        (one that is not an iteration number is ignored)."""
        resume_after = last_event_id(last_event_id_header)
        if resume_after is not None:
            after = max(after, resume_after)
        await asyncio.to_thread(store.get, job_id)  # 404 before the stream starts

        def summary(job: Job, its: list[dict[str, Any]]) -> dict[str, Any]:
            return JobSummary.of(job, _progress_of(its)).model_dump(mode="json")

        return EventSourceResponse(job_events(hub, job_id, after, summary,
                                              settings.keepalive_s),
                                   ping=None, headers={"Cache-Control": "no-store"})

    # -- the dashboard -------------------------------------------------------------

    index = STATIC_DIR / "index.html"

    @app.get("/", include_in_schema=False, response_model=None)
    def dashboard() -> FileResponse | HTMLResponse:
        if index.exists():
            return FileResponse(index, headers={"Cache-Control": "no-cache"})
        return HTMLResponse("<p>msk-opt API: see <a href='/docs'>/docs</a></p>")

    if STATIC_DIR.is_dir():
        app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")
    return app
