"""The study routes: ``studies_router(store, settings, run_root)`` (an ``APIRouter``).

``POST /studies`` takes a ``StudySpec`` and answers 201 ``{"id", "jobs"}`` (422 naming
the variant and field; 429 when its jobs would overfill the queue); ``GET /studies``,
``GET /studies/{id}`` (variants with status, progress, measures), ``GET
/studies/{id}/compare`` (table and plot series), ``POST /studies/{id}/cancel``,
``DELETE /studies/{id}`` (409 while a job is queued or running) and ``GET
/studies/{id}/events``: server-sent ``status`` (the study), ``iteration`` (one per
recorded iteration of every variant, with its ``job_id`` and ``position``) and ``end``.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Query
from fastapi.responses import JSONResponse, Response
from sse_starlette.sse import EventSourceResponse

from msk_api.context import Auth
from msk_api.events import sse
from msk_api.settings import ApiSettings
from msk_api.study_schemas import StudyComparison, StudyCreated, StudyOut, StudyPage
from msk_model.io import finite_or_none
from msk_services.jobs import JobError, JobStatus, UnknownJobError
from msk_services.sqlstore import SqlJobStore
from msk_services.studies.spec import StudySpec
from msk_services.studies.store import StudyStore
from msk_services.studies.views import comparison, study_view

ACTIVE = ("queued", "running")


def _budget(spec: StudySpec, settings: ApiSettings) -> list[dict[str, Any]]:
    """The server's per-job budgets, checked on every variant (422 entries)."""
    from msk_api.routers.jobs import budget_errors  # the same rule as POST /jobs

    errors = []
    for v in spec.expand():
        for e in budget_errors(v.spec, settings):
            e["loc"] = ["body", "variants", v.index, *e["loc"][1:]]
            e["msg"] = f"variant {v.index} ({v.label()}): {e['msg']}"
            errors.append(e)
    return errors


def _admit(spec: StudySpec, store: SqlJobStore, settings: ApiSettings
           ) -> JSONResponse | None:
    """None if the server takes the study; else its 422 (a budget), or 429 raised when
    its jobs would overfill the queue."""
    errors = _budget(spec, settings)
    if errors:
        return JSONResponse({"detail": errors}, status_code=422)
    count = len(spec.overrides()) + (1 if spec.warm_start is True else 0)
    if store.count(JobStatus.QUEUED) + count > settings.max_queued_jobs:
        raise HTTPException(429, f"the study's {count} jobs would pass the limit of "
                                 f"{settings.max_queued_jobs} queued jobs")
    return None


def _create(studies: StudyStore, spec: StudySpec) -> StudyCreated | JSONResponse:
    """The stored study's ids, or a 422 naming ``warm_start`` for a job without an
    iterate."""
    try:
        study = studies.create(spec)
        return StudyCreated(id=study.id, jobs=[v.job_id for v in study.variants],
                            base_job_id=study.base_job_id)
    except JobError as exc:  # the warm-start job is unknown or has no iterate
        if not isinstance(spec.warm_start, str):
            raise
        return JSONResponse({"detail": [{"loc": ["body", "warm_start"], "msg": str(exc),
                                         "type": "value_error"}]}, status_code=422)


def studies_router(store: SqlJobStore, settings: ApiSettings,
                   run_root: Path | None = None) -> APIRouter:
    """The study routes over ``store`` (``run_root``: embedded mode's run directories,
    removed with a deleted study's jobs)."""
    router = APIRouter(tags=["studies"])
    studies = StudyStore(store)
    auth = Auth

    def view(study_id: str) -> dict[str, Any]:
        return _view(store, studies, study_id)

    @router.post("/studies", status_code=201, response_model=StudyCreated,
                 dependencies=[auth], responses={401: {}, 403: {}, 413: {}, 429: {}})
    def create(spec: StudySpec) -> JSONResponse | StudyCreated:
        return _admit(spec, store, settings) or _create(studies, spec)

    @router.get("/studies", response_model=StudyPage)
    def list_studies(limit: Annotated[int, Query(ge=1, le=200)] = 20,
                     offset: Annotated[int, Query(ge=0, le=10_000_000)] = 0) -> StudyPage:
        found = studies.list(limit=limit, offset=offset)
        items = [StudyOut(**finite_or_none(study_view(store, s))) for s in found]
        return StudyPage(items=items, total=studies.count(), limit=limit, offset=offset)

    @router.get("/studies/{study_id}", response_model=StudyOut, responses={404: {}})
    def get_study(study_id: str) -> StudyOut:
        return StudyOut(**view(study_id))

    @router.get("/studies/{study_id}/compare", response_model=StudyComparison, responses={404: {}})
    def compare(study_id: str) -> StudyComparison:
        return StudyComparison(**comparison(view(study_id)))

    @router.post("/studies/{study_id}/cancel", response_model=StudyOut, dependencies=[auth],
                 responses={401: {}, 403: {}, 404: {}})  # held variants stay held for good
    def cancel(study_id: str) -> StudyOut:
        studies.cancel(study_id)
        return StudyOut(**view(study_id))

    @router.delete("/studies/{study_id}", status_code=204, dependencies=[auth],
                   response_class=Response, responses={401: {}, 403: {}, 404: {}, 409: {}})
    def delete(study_id: str) -> Response:
        """Delete a study none of whose jobs is queued or running, with its jobs."""
        studies.delete(study_id, run_root)
        return Response(status_code=204)

    @router.get("/studies/{study_id}/events", responses={
        200: {"content": {"text/event-stream": {}},
              "description": "status, iteration (every variant's) and end events"},
        404: {}})
    async def events(study_id: str) -> EventSourceResponse:
        await asyncio.to_thread(studies.get, study_id)  # 404 before the stream starts
        return EventSourceResponse(study_events(store, studies, study_id, settings),
                                   ping=None,
                                   headers={"Cache-Control": "no-store"})

    return router


def _view(store: SqlJobStore, studies: StudyStore, study_id: str) -> dict[str, Any]:
    out: dict[str, Any] = finite_or_none(study_view(store, studies.get(study_id)))
    return out


def _poll(store: SqlJobStore, studies: StudyStore, study_id: str, seen: dict[str, int]
          ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The study's view and the iterations of its jobs recorded after ``seen`` (the
    last iteration seen per job, updated)."""
    study = studies.get(study_id)
    new = []
    base = [(-1, study.base_job_id)] if study.base_job_id else []
    for position, job_id in base + [(v.position, v.job_id) for v in study.variants]:
        try:
            records = store.iterations(job_id, seen.get(job_id, -1))
        except UnknownJobError:
            continue
        for r in records:
            new.append({"job_id": job_id, "position": position, **r.to_json()})
            seen[job_id] = r.iteration
    return _view(store, studies, study_id), new


async def study_events(store: SqlJobStore, studies: StudyStore, study_id: str,
                       settings: ApiSettings) -> AsyncIterator[dict[str, Any]]:
    """``status`` (the study view) first and on every change, ``iteration`` per new
    iteration record of any of its jobs (position -1: the base job), ``end`` once no
    job is queued, waiting or running; a keep-alive comment when quiet."""
    seen: dict[str, int] = {}
    last: Any = None
    idle = 0.0
    while True:
        try:
            current, new = await asyncio.to_thread(_poll, store, studies, study_id, seen)
        except UnknownJobError:  # the study was deleted while watched
            return
        for record in new:
            yield sse("iteration", finite_or_none(record))
        key = (current["status"], [(v["status"], v["message"]) for v in current["variants"]])
        if key != last:
            yield sse("status", current)
            last = key
        if current["status"] not in ACTIVE:
            yield sse("end", current)
            return
        await asyncio.sleep(settings.events_poll_s)
        idle = 0.0 if new else idle + settings.events_poll_s
        if idle >= settings.keepalive_s:
            idle = 0.0
            yield {"comment": "keep-alive"}
