"""Routes of the ``results`` tag: a finished job's summary with the paper's comparison,
its trajectory for plots and replay, and its export files (docs/api.md)."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Query
from fastapi.responses import JSONResponse, Response

from msk_api.context import AppContext, Ctx
from msk_api.schemas import ExportItem, ExportList, ResultOut
from msk_model.io import finite_or_none
from msk_services.jobs import Job, UnknownArtifactError
from msk_services.replay import REPLAY_FPS, load_replay, replay_json
from msk_services.results import EXPORTS, comparison_rows, no_liftoff_text

_MEDIA = {".mot": "text/plain", ".sto": "text/plain", ".csv": "text/csv"}

router = APIRouter(tags=["results"])


def finished(ctx: AppContext, job_id: str) -> Job:
    """The job, if it has a result (else 409)."""
    job = ctx.store.get(job_id)
    if job.result is None:
        raise HTTPException(409, f"job {job_id} is {job.status.value}; it has no result yet")
    return job


@router.get("/jobs/{job_id}/result", response_model=ResultOut, responses={404: {}, 409: {}})
def result(ctx: Ctx, job_id: str) -> ResultOut:
    summary = finished(ctx, job_id).result or {}
    return ResultOut(summary=finite_or_none(summary), comparison=comparison_rows(summary),
                     no_liftoff=no_liftoff_text(summary))


@router.get("/jobs/{job_id}/trajectory", responses={404: {}, 409: {}})
def trajectory(ctx: Ctx, job_id: str, fps: Annotated[float, Query(
        gt=0.0, le=REPLAY_FPS, allow_inf_nan=False,
        description="frames per second, at most the stored 500")] = 100.0) -> JSONResponse:
    """The optimal jump for plots and 3D replay (docs/api.md, ``Trajectory``)."""
    job = finished(ctx, job_id)

    def load() -> Any:
        return load_replay(lambda n: ctx.store.get_artifact(job_id, n),
                           lambda: ctx.store.artifact_names(job_id))

    try:
        arrays, meta = ctx.replays.get((job_id, job.finished_at or 0.0), load)
    except (KeyError, UnknownArtifactError) as exc:
        raise HTTPException(409, f"job {job_id} finished without a stored trajectory"
                            ) from exc
    return JSONResponse(replay_json(arrays, meta, job_id=job_id, fps=fps))


@router.get("/jobs/{job_id}/exports", response_model=ExportList, responses={404: {}})
def exports(ctx: Ctx, job_id: str) -> ExportList:
    names = {n[len("export/"):] for n in ctx.store.artifact_names(job_id)
             if n.startswith("export/")}
    return ExportList(items=[ExportItem(name=n, url=f"/jobs/{job_id}/exports/{n}",
                                        media_type=_MEDIA[n[n.rindex("."):]])
                             for n in EXPORTS if n in names])


@router.get("/jobs/{job_id}/exports/{name}", responses={404: {}}, response_class=Response)
def export_file(ctx: Ctx, job_id: str, name: str) -> Response:
    if name not in EXPORTS:
        raise HTTPException(404, f"no export {name!r}; there are {', '.join(EXPORTS)}")
    try:
        data = ctx.store.get_artifact(job_id, f"export/{name}")
    except UnknownArtifactError as exc:
        raise HTTPException(404, f"job {job_id} has no {name} (not finished?)") from exc
    return Response(data, media_type=_MEDIA[name[name.rindex("."):]],
                    headers={"Content-Disposition": f'attachment; filename="{job_id}-{name}"'})
