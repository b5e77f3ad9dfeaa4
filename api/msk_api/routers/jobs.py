"""Routes of the ``jobs`` tag: submit, list, read, delete, cancel and resume jobs, and
read their iterations and iterates (docs/api.md)."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Path, Query
from fastapi.responses import JSONResponse, Response

from msk_api.context import AppContext, Auth, Ctx
from msk_api.schemas import (
    IterateOut,
    Iteration,
    IterationPage,
    JobDetail,
    JobPage,
    JobSummary,
    ResumeRequest,
)
from msk_api.settings import ApiSettings
from msk_services.jobs import Job, JobStateError, JobStatus, delete_job
from msk_services.spec import ProblemSpec

MAX_ITERATION = 10_000_000
"""The largest iteration number a query names (``after``, a path, ``Last-Event-ID``)."""
_WRITE: dict[int | str, dict[str, Any]] = {401: {}, 403: {}, 404: {}, 409: {}}

router = APIRouter(tags=["jobs"])


def budget_errors(spec: ProblemSpec, settings: ApiSettings) -> list[dict[str, Any]]:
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


def detail(ctx: AppContext, job: Job) -> JobDetail:
    return JobDetail.of_job(job, ctx.store.progress([job.id]).get(job.id))


@router.post("/jobs", status_code=201, response_model=JobDetail, dependencies=[Auth],
             responses={401: {}, 403: {}, 413: {}, 429: {}})
def submit(ctx: Ctx, spec: ProblemSpec) -> JSONResponse | JobDetail:
    errors = budget_errors(spec, ctx.settings)
    if errors:
        return JSONResponse({"detail": errors}, status_code=422)
    limit = ctx.settings.max_queued_jobs
    if ctx.store.count(JobStatus.QUEUED) >= limit:
        raise HTTPException(429, f"{limit} jobs are queued already; try again when some "
                                 "have run")
    return detail(ctx, ctx.store.get(ctx.store.submit(spec)))


@router.get("/jobs", response_model=JobPage)
def list_jobs(ctx: Ctx, status_: Annotated[JobStatus | None, Query(alias="status")] = None,
              limit: Annotated[int, Query(ge=1, le=500)] = 50,
              offset: Annotated[int, Query(ge=0, le=10_000_000)] = 0) -> JobPage:
    jobs = ctx.store.list(status_, limit=limit, offset=offset, newest_first=True)
    progress = ctx.store.progress([j.id for j in jobs])
    return JobPage(items=[JobSummary.of(j, progress.get(j.id)) for j in jobs],
                   total=ctx.store.count(status_), limit=limit, offset=offset)


@router.get("/jobs/{job_id}", response_model=JobDetail, responses={404: {}})
def get_job(ctx: Ctx, job_id: str) -> Response:
    # the most polled route: one primary-key read, then the rendered JSON of this
    # version of the job (every change bumps updated_at) comes from a cache
    job = ctx.store.get(job_id)
    version = (job.id, job.updated_at, job.status.value, job.cancel_requested, job.message)
    return Response(ctx.views.get(version, lambda: detail(ctx, job).model_dump_json().encode()),
                    media_type="application/json")


@router.delete("/jobs/{job_id}", status_code=204, dependencies=[Auth],
               response_class=Response, responses=_WRITE)
def delete(ctx: Ctx, job_id: str) -> Response:
    """Delete a job that is neither queued nor running, with its iterations and
    results (embedded mode: its run directory too)."""
    delete_job(ctx.store, job_id, ctx.run_root)
    return Response(status_code=204)


@router.get("/jobs/{job_id}/iterations", response_model=IterationPage, responses={404: {}})
def iterations(ctx: Ctx, job_id: str,
               after: Annotated[int, Query(ge=-1, le=MAX_ITERATION)] = -1) -> IterationPage:
    return IterationPage(items=[Iteration.of(r) for r in ctx.store.iterations(job_id, after)])


@router.get("/jobs/{job_id}/iterations/{iteration}", response_model=IterateOut,
            responses={404: {}})
def iterate(ctx: Ctx, job_id: str,
            iteration: Annotated[int, Path(ge=0, le=MAX_ITERATION)]) -> IterateOut:
    x = ctx.store.iterate(job_id, iteration)
    if x is None:
        raise HTTPException(404, f"job {job_id} has no iterate for iteration {iteration}")
    return IterateOut(iteration=iteration, iterate=[float(v) for v in x])


@router.post("/jobs/{job_id}/cancel", response_model=JobDetail, dependencies=[Auth],
             responses=_WRITE)
def cancel(ctx: Ctx, job_id: str) -> JobDetail:
    return detail(ctx, ctx.store.request_cancel(job_id))


@router.post("/jobs/{job_id}/resume", response_model=JobDetail, dependencies=[Auth],
             responses=_WRITE)
def resume(ctx: Ctx, job_id: str, body: ResumeRequest | None = None
           ) -> JobDetail | JSONResponse:
    job = ctx.store.get(job_id)
    if job.status is JobStatus.INVALID:
        raise JobStateError(job_id, f"job {job_id} is invalid ({job.error}); it can only "
                            "be deleted")
    spec = job.problem_spec()
    budget = body.max_iterations if body and body.max_iterations else None
    if budget is not None:
        spec = spec.model_copy(update={"optimizer": spec.optimizer.model_copy(
            update={"max_iterations": budget})})
        errors = budget_errors(spec, ctx.settings)
        if errors:
            return JSONResponse({"detail": errors}, status_code=422)
    progress = ctx.store.progress([job_id]).get(job_id)
    done = progress.last_iteration if progress else 0
    if job.status is JobStatus.ITERATION_LIMIT and spec.optimizer.max_iterations <= done:
        raise HTTPException(409, f"job {job_id} used its {done} iterations; resume it "
                                 "with a larger max_iterations")
    return detail(ctx, ctx.store.requeue(job_id, spec if budget is not None else None))
