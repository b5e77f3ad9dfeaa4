"""``GET /jobs/{id}/events``: a job's server-sent events (``msk_api.events``)."""

from __future__ import annotations

import asyncio
import re
from typing import Annotated, Any

from fastapi import APIRouter, Header, Query
from sse_starlette.sse import EventSourceResponse

from msk_api.context import Ctx
from msk_api.events import job_events
from msk_api.routers.jobs import MAX_ITERATION
from msk_api.schemas import JobSummary
from msk_services.jobs import Job, JobProgress

_EVENT_ID = re.compile(r"-?[0-9]{1,12}")

router = APIRouter(tags=["jobs"])


def last_event_id(value: str | None) -> int | None:
    """The iteration a ``Last-Event-ID`` names, or None for one that does not parse
    (ignored, as the EventSource specification does with unknown ids)."""
    if value is None or not _EVENT_ID.fullmatch(value.strip()):
        return None
    return max(-1, min(int(value.strip()), MAX_ITERATION))


def _summary(job: Job, progress: JobProgress | None) -> dict[str, Any]:
    return JobSummary.of(job, progress).model_dump(mode="json")


@router.get("/jobs/{job_id}/events", responses={
    200: {"content": {"text/event-stream": {}},
          "description": "status, iteration (id = its number) and end events"},
    404: {}})
async def events(ctx: Ctx, job_id: str,
                 after: Annotated[int, Query(ge=-1, le=MAX_ITERATION)] = -1,
                 last_event_id_header: Annotated[str | None,
                                                 Header(alias="last-event-id")] = None
                 ) -> EventSourceResponse:
    """Server-sent events of the job; ``Last-Event-ID`` resumes after that iteration
    (one that is not an iteration number is ignored)."""
    resume_after = last_event_id(last_event_id_header)
    if resume_after is not None:
        after = max(after, resume_after)
    await asyncio.to_thread(ctx.store.get, job_id)  # 404 before the stream starts
    return EventSourceResponse(job_events(ctx.hub, job_id, after, _summary,
                                          ctx.settings.keepalive_s),
                               ping=None, headers={"Cache-Control": "no-store"})
