"""The layers around every route, and how errors become answers.

Outermost first: the ``Host`` check (400, docs/decisions/0024), cross-site writes to a
tokenless server (403), the body's size (413), gzip for large answers (event streams
are excluded by Starlette). Errors: 422 names the field, 404 an unknown job, 409 a
state change that is not allowed, 400 another job error; bad input never gives a 500
(docs/decisions/0023).
"""

from __future__ import annotations

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.middleware.gzip import GZipMiddleware
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from msk_api.body import BodyLimit
from msk_api.errors import http_error, validation_error
from msk_api.hosts import AllowedHosts, served_hosts
from msk_api.origin import CrossSiteWrites
from msk_api.settings import ApiSettings
from msk_services.jobs import JobError, JobStateError, UnknownJobError


def add_middleware(app: FastAPI, settings: ApiSettings) -> None:
    """The layers of ``settings`` (added innermost first: Starlette wraps in reverse)."""
    # trajectories are ~0.4 MB of JSON digits
    app.add_middleware(GZipMiddleware, minimum_size=1000)
    app.add_middleware(BodyLimit, limit=settings.max_body_bytes)
    if settings.api_token is None:
        app.add_middleware(CrossSiteWrites)
    app.add_middleware(AllowedHosts,
                       hosts=served_hosts(settings.allowed_hosts, settings.bind_host))


async def _unknown(_r: Request, exc: Exception) -> JSONResponse:
    return JSONResponse({"detail": str(exc)}, status_code=404)


async def _state(_r: Request, exc: Exception) -> JSONResponse:
    return JSONResponse({"detail": str(exc)}, status_code=409)


async def _job_error(_r: Request, exc: Exception) -> JSONResponse:
    return JSONResponse({"detail": str(exc)}, status_code=400)


def add_error_handlers(app: FastAPI) -> None:
    """Strict-JSON 422s and HTTP errors; job errors as 404, 409 and 400."""
    app.add_exception_handler(RequestValidationError, validation_error)
    app.add_exception_handler(StarletteHTTPException, http_error)
    app.add_exception_handler(UnknownJobError, _unknown)
    app.add_exception_handler(JobStateError, _state)
    app.add_exception_handler(JobError, _job_error)
