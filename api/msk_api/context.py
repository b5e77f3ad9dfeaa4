"""What every route reads: the app's ``AppContext`` (settings, the job store, the
embedded runner, the worker pool, the event feeds, caches), made once by
``create_app`` and handed to routes as a dependency (``Ctx``); and the token check
of state-changing routes (``Auth``)."""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Protocol

from fastapi import Depends, Header, Request

from msk_api.auth import refuse_without
from msk_api.events import EventHub
from msk_api.runner import EmbeddedRunner
from msk_api.settings import ApiSettings
from msk_services.jobs import JobStore


class WorkerSource(Protocol):
    """Who evaluates simulations, and how busy they are (``Worker`` dicts)."""

    def workers(self) -> list[dict[str, Any]]:
        ...


class LruCache:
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


@dataclass
class AppContext:
    """One app's parts. ``run_root`` is the embedded runner's run directories (None in
    distributed mode: the coordinator's are elsewhere)."""

    settings: ApiSettings
    store: JobStore
    hub: EventHub
    runner: EmbeddedRunner | None = None
    workers: WorkerSource | None = None
    replays: LruCache = field(default_factory=lambda: LruCache(8))  # by (job, finish time)
    views: LruCache = field(default_factory=lambda: LruCache(256))  # JobDetail bytes

    @property
    def run_root(self) -> Path | None:
        return self.runner.coordinator.run_root if self.runner is not None else None


def context(request: Request) -> AppContext:
    """The ``AppContext`` of the app serving ``request``."""
    ctx: AppContext = request.app.state.ctx
    return ctx


Ctx = Annotated[AppContext, Depends(context)]


def authorize(ctx: Ctx, authorization: Annotated[str | None, Header()] = None) -> None:
    """Refuse (401) a request without this server's token, if it has one."""
    refuse_without(ctx.settings.api_token, authorization)


Auth = Depends(authorize)
