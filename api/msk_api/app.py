"""The FastAPI app: ``create_app(settings, store, ...)`` builds it; nothing is made at import.

Routes are those of docs/api.md, one router per tag in ``msk_api.routers``; the layers
around them (hosts, origins, body size) and the error answers are ``msk_api.middleware``;
what routes share is the ``msk_api.context.AppContext``. Store calls are synchronous, so
plain ``def`` routes run on the thread pool; the event stream is asynchronous and shares
one poll per job among its listeners (``msk_api.events``).
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI

from msk_api.context import AppContext, WorkerSource
from msk_api.events import EventHub
from msk_api.middleware import add_error_handlers, add_middleware
from msk_api.model_export import router as model_export_router
from msk_api.routers import dashboard, events, jobs, meta, results
from msk_api.runner import EmbeddedRunner
from msk_api.settings import ApiSettings
from msk_api.studies_routes import studies_router
from msk_services.jobs import JobStore
from msk_services.sqlstore import SqlJobStore

VERSION = meta.VERSION
__all__ = ["VERSION", "WorkerSource", "create_app"]


def create_app(settings: ApiSettings, store: JobStore, *,
               runner: EmbeddedRunner | None = None,
               workers: WorkerSource | None = None) -> FastAPI:
    """The API over ``store``. With ``runner`` (embedded mode) jobs run in this
    process, started and stopped with the app; ``workers`` reports the worker pool."""
    if workers is None and runner is not None:
        workers = meta.LocalWorkers(runner, store, f"embedded@{store.owner.split('@')[-1]}")
    ctx = AppContext(settings=settings, store=store, runner=runner, workers=workers,
                     hub=EventHub(store, settings.events_poll_s))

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
    app.state.ctx = ctx
    add_middleware(app, settings)
    add_error_handlers(app)
    for router in (meta.router, model_export_router, jobs.router, results.router,
                   events.router, dashboard.router):
        app.include_router(router)
    if isinstance(store, SqlJobStore):  # studies live in SQL tables beside the jobs
        app.include_router(studies_router(store, settings, ctx.run_root))
    dashboard.mount_static(app)
    return app
