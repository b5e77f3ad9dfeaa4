"""Server-sent events: one feed per watched job, polled once for all its listeners.

A ``JobFeed`` polls the store (job, then the iterations it has not seen, then, if
anything changed, the job's ``progress``; in a worker thread) every ``poll_s`` while
anyone listens, and wakes its listeners when something changed; 50 browsers on one
job cost one poll, not 50.
``job_events`` turns a feed into the event sequence of docs/api.md: ``status``
first, ``iteration`` per recorded iteration (id = its number) after
``after``, ``status`` on every change, ``end`` when the job is terminal.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass, field
from typing import Any

from msk_services.iteration import Iteration
from msk_services.jobs import Job, JobProgress, JobStore

log = logging.getLogger(__name__)


@dataclass
class JobFeed:
    """The latest view of one job; ``version`` grows with every change."""

    job_id: str
    store: JobStore
    poll_s: float
    job: Job | None = None
    iterations: list[Iteration] = field(default_factory=list)
    progress: JobProgress | None = None
    version: int = 0
    listeners: int = 0
    _changed: asyncio.Condition = field(default_factory=asyncio.Condition)
    _task: asyncio.Task[None] | None = None

    def _poll(self) -> bool:
        job = self.store.get(self.job_id)  # the job first: a terminal job's iterations are all in
        last = self.iterations[-1].iteration if self.iterations else -1
        new = self.store.iterations(self.job_id, last)
        changed = bool(new) or self.job is None or _key(job) != _key(self.job)
        if changed:
            self.progress = self.store.progress([self.job_id]).get(self.job_id)
        self.job = job
        self.iterations.extend(new)
        return changed

    async def refresh(self) -> None:
        """Poll once now and wake listeners if anything changed."""
        try:
            changed = await asyncio.to_thread(self._poll)
        except Exception:  # the store is down: listeners keep what they have; next poll
            log.warning("job %s: polling the store failed", self.job_id, exc_info=True)
            return
        if changed:
            async with self._changed:
                self.version += 1
                self._changed.notify_all()

    async def _run(self) -> None:
        while self.listeners > 0:
            await asyncio.sleep(self.poll_s)
            if self.listeners > 0:
                await self.refresh()

    def attach(self) -> None:
        self.listeners += 1
        if self._task is None or self._task.done():
            self._task = asyncio.get_running_loop().create_task(self._run())

    def detach(self) -> None:
        self.listeners -= 1

    async def wait_newer(self, version: int, timeout: float) -> bool:
        """Wait until ``self.version > version``; False on timeout."""
        async with self._changed:
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(
                    self._changed.wait_for(lambda: self.version > version), timeout)
        return self.version > version


def _key(job: Job) -> tuple[str, bool, str, float | None]:
    return (job.status.value, job.cancel_requested, job.message, job.finished_at)


class EventHub:
    """The feeds of the jobs being watched (a feed lives while it has listeners)."""

    def __init__(self, store: JobStore, poll_s: float) -> None:
        self.store = store
        self.poll_s = poll_s
        self._feeds: dict[str, JobFeed] = {}

    async def feed(self, job_id: str) -> JobFeed:
        """The job's feed, attached (call ``release`` when done); polled before return
        when new, so its ``job`` is set (``UnknownJobError`` propagates)."""
        feed = self._feeds.get(job_id)
        if feed is None:
            feed = JobFeed(job_id, self.store, self.poll_s)
            await asyncio.to_thread(feed._poll)
            feed = self._feeds.setdefault(job_id, feed)
        feed.attach()
        return feed

    def release(self, feed: JobFeed) -> None:
        feed.detach()
        if feed.listeners <= 0 and self._feeds.get(feed.job_id) is feed:
            del self._feeds[feed.job_id]

    @property
    def listeners(self) -> int:
        return sum(f.listeners for f in self._feeds.values())


def sse(event: str, data: Any, event_id: int | None = None) -> dict[str, Any]:
    """One event as sse-starlette's dict (JSON data)."""
    out: dict[str, Any] = {"event": event, "data": json.dumps(data, allow_nan=False)}
    if event_id is not None:
        out["id"] = str(event_id)
    return out


async def job_events(hub: EventHub, job_id: str, after: int,
                     summary: Callable[[Job, JobProgress | None], dict[str, Any]],
                     keepalive_s: float) -> AsyncIterator[dict[str, Any]]:
    """docs/api.md's event sequence for ``job_id``, from iteration ``after`` on.
    ``summary(job, progress)`` renders a JobSummary. Ends after ``end``."""
    feed = await hub.feed(job_id)
    try:
        assert feed.job is not None
        version = feed.version
        job = feed.job
        yield sse("status", summary(job, feed.progress))
        last_key = _key(job)
        while True:
            for record in list(feed.iterations):
                if record.iteration > after:
                    yield sse("iteration", record.to_json(), record.iteration)
                    after = record.iteration
            job = feed.job
            if _key(job) != last_key:
                last_key = _key(job)
                yield sse("status", summary(job, feed.progress))
            if job.status.terminal:
                yield sse("end", summary(job, feed.progress))
                return
            if not await feed.wait_newer(version, keepalive_s):
                yield {"comment": "keep-alive"}
            version = feed.version
    finally:
        hub.release(feed)
