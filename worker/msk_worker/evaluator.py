"""The Celery-backed evaluator: the coordinator's side of distributed evaluation.

``evaluate`` splits a batch into messages of well over a second of work each
(sized from the simulation cost the workers report), sends them as one group
to the simulation queue, and collects the results by polling the result
backend. A message whose result is late (its worker died, or the broker lost
it) or that failed for a reason of infrastructure (a lost worker process, a
time limit) is sent again under a new id; the first result of each message
wins, and the others are revoked. Results are deterministic on workers of one
numerics fingerprint (msk_model.fingerprint), so a duplicate can only cost time, never
change an outcome; replies from workers of two fingerprints are logged once
(``stats.numerics``). Tasks never wait on tasks.
"""

from __future__ import annotations

import contextlib
import logging
import math
import time
import uuid
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from celery import Celery, group

from msk_services.evaluators import Batch, Evaluation, EvaluationError
from msk_services.spec import ProblemSpec
from msk_worker.codec import decode_evaluations, encode_batch
from msk_worker.settings import TASK_NAME, WorkerSettings

log = logging.getLogger(__name__)

# failures that say nothing about the batch: the message is sent again
TRANSIENT = frozenset({"WorkerLostError", "TimeLimitExceeded", "SoftTimeLimitExceeded",
                       "Terminated"})


class WorkersUnavailableError(RuntimeError):
    """No result for a message after every attempt, or within the time allowed."""


@dataclass
class _Message:
    rows: np.ndarray
    payload: dict[str, Any]
    rounds: int = 1  # how many messages' time it waits in the queue and runs, expected
    attempts: list[tuple[str, float]] = field(default_factory=list)
    # sends that count against max_attempts: a resend because the broker came back
    # empty is the broker's loss, not a sign that the message or the workers fail
    charged: int = 0
    done: bool = False


@dataclass
class DispatchStats:
    """What the evaluator has done so far (for benchmarks and logs)."""

    batches: int = 0
    messages: int = 0
    resubmitted: int = 0
    sims: int = 0
    wall_s: float = 0.0
    worker_s: float = 0.0  # summed wall time of the messages, as the workers measured it
    # the numerics fingerprints the replies carried (msk_model.fingerprint): more than one
    # means this job's iterates depend on which worker ran what
    numerics: set[str] = field(default_factory=set)


def discover_workers(app: Celery, queue: str, *, timeout_s: float = 1.0) -> int:
    """Worker processes now consuming ``queue`` (sum of pool sizes; 0 if none answer)."""
    insp = app.control.inspect(timeout=timeout_s)
    queues = insp.active_queues() or {}
    nodes = [n for n, qs in queues.items() if any(q.get("name") == queue for q in qs)]
    if not nodes:
        return 0
    stats = app.control.inspect(destination=nodes, timeout=timeout_s).stats() or {}
    return sum(int(s.get("pool", {}).get("max-concurrency", 1)) for s in stats.values())


class CeleryEvaluator:
    """Serves batches on the Celery workers of ``queue``.

    ``workers`` is the number of worker processes to spread a batch over
    (default: those answering now, at least 1). ``message_s``: the least work,
    in seconds of a worker's wall time, worth a message. A message is late
    after ``late_factor`` times its expected turnaround (its work times the
    rounds of messages it queues behind; at least ``min_late_s``;
    ``first_late_s`` before any cost is known) and is sent at
    most ``max_attempts`` times; ``timeout_s`` bounds one ``evaluate`` call, and
    ``outage_s`` how long the broker may be unreachable within it (what was
    pending when it comes back is sent again, a restarted Redis may have lost it,
    and that resend is not one of the ``max_attempts``);
    results are polled every ``poll_s`` at first, every 50 ms at most; no message
    holds more than ``max_message_sims`` simulations (the workers' budget,
    ``MSK_MAX_SIMULATIONS_PER_MESSAGE``). ``shared_by``: how many jobs send batches to
    the queue at once (a coordinator pool's slots); a message may wait behind a batch of
    each of the others (sized as this job's largest), and is not late for that.
    """

    def __init__(self, app: Celery, *, queue: str | None = None, workers: int | None = None,
                 message_s: float = 2.0, messages_per_worker: int = 2, late_factor: float = 3.0,
                 min_late_s: float = 10.0, first_late_s: float = 120.0, max_attempts: int = 4,
                 timeout_s: float = 3600.0, outage_s: float = 300.0,
                 poll_s: float = 0.005, max_message_sims: int = 4096,
                 shared_by: int = 1) -> None:
        if message_s <= 0 or late_factor <= 1 or max_attempts < 1 or poll_s <= 0:
            raise ValueError("message_s and poll_s must be > 0, late_factor > 1, "
                             "max_attempts >= 1")
        self.app = app
        self.queue = queue or str(app.conf.task_default_queue)
        # worker processes that answered at construction (None: ``workers`` was given)
        self.answering = None if workers is not None else discover_workers(app, self.queue)
        self.workers = max(1, workers if workers is not None else self.answering or 0)
        self.message_s = message_s
        self.messages_per_worker = max(1, messages_per_worker)
        self.late_factor = late_factor
        self.min_late_s = min_late_s
        self.first_late_s = first_late_s
        self.max_attempts = max_attempts
        self.timeout_s = timeout_s
        self.outage_s = outage_s
        self.poll_s = poll_s
        self.max_message_sims = max(1, max_message_sims)
        self.shared_by = max(1, shared_by)
        self._largest = 0  # the largest batch seen: what another job may have queued
        self.stats = DispatchStats()
        self._sim_s: float | None = None  # thread-seconds per simulation, running mean
        self._threads = 1  # threads per worker process, as reported
        # the longest model build seen, allowed on top of lateness: a message may reach a
        # process that has not built the model yet (a new worker, a restarted pool process)
        self._load_s = 0.0
        self._spec_json: dict[int, tuple[ProblemSpec, str]] = {}
        self._owns_app = False
        self._settled: set[str] = set()  # ids whose result was read, this batch

    @classmethod
    def connect(cls, settings: WorkerSettings, **options: Any) -> CeleryEvaluator:
        """An evaluator on an app of its own for ``settings`` (closed with it)."""
        from msk_worker.celery_app import create_app

        options.setdefault("max_message_sims", settings.max_simulations_per_message)
        ev = cls(create_app(settings), queue=settings.queue, **options)
        ev._owns_app = True
        return ev

    # -- sizing ----------------------------------------------------------
    def split(self, nsim: int) -> list[np.ndarray]:
        """Row indices of each message: interleaved, so that cheap and dear
        simulations (late and early node starts) mix in every message."""
        if nsim == 0:
            return []
        most = self.workers * self.messages_per_worker
        if self._sim_s is None:
            count = min(nsim, self.workers)
        else:
            least = max(1, math.ceil(self.message_s * self._threads / self._sim_s))
            count = max(1, min(most, nsim // least))
        count = min(nsim, max(count, math.ceil(nsim / self.max_message_sims)))
        return [np.arange(j, nsim, count) for j in range(count)]

    def _lateness(self, msg: _Message) -> float:
        """Seconds after sending at which ``msg`` counts as lost: ``late_factor``
        times the time of the rounds of messages it waits for and runs in."""
        if self._sim_s is None:
            return self.first_late_s * self.shared_by
        expected = msg.rounds * len(msg.rows) * self._sim_s / self._threads
        others = ((self.shared_by - 1) * self._largest * self._sim_s
                  / (self._threads * self.workers))
        return max(self.min_late_s, self.late_factor * (expected + others)) + self._load_s

    def _learn(self, reply: dict[str, Any], nsim: int) -> None:
        numerics = reply.get("numerics")
        if isinstance(numerics, str) and numerics not in self.stats.numerics:
            self.stats.numerics.add(numerics)
            if len(self.stats.numerics) > 1:
                log.warning("workers disagree in their numerics (%s): results stay valid, "
                            "but this job's iterates are no longer bit-reproducible",
                            ", ".join(sorted(self.stats.numerics)))
        threads = int(reply.get("threads", 1))
        self._threads = threads
        self._load_s = max(self._load_s, float(reply.get("load_s", 0.0)))
        if nsim:
            cost = float(reply.get("sim_s", reply.get("wall_s", 0.0))) * threads / nsim
            self._sim_s = cost if self._sim_s is None else 0.7 * self._sim_s + 0.3 * cost

    # -- serving ---------------------------------------------------------
    def _json(self, spec: ProblemSpec) -> str:
        cached = self._spec_json.get(id(spec))
        if cached is None or cached[0] is not spec:
            cached = (spec, spec.model_dump_json())
            self._spec_json = {id(spec): cached}
        return cached[1]

    def _send(self, spec_json: str, msgs: list[_Message], owner: dict[str, _Message],
              *, charge: bool = True) -> None:
        sigs = []
        for m in msgs:
            tid = f"msk-{uuid.uuid4().hex}"
            m.attempts.append((tid, time.monotonic()))
            m.charged += charge
            owner[tid] = m
            sigs.append(self.app.signature(TASK_NAME, args=(spec_json, m.payload),
                                           queue=self.queue, task_id=tid,
                                           expires=self.timeout_s))
        self.stats.messages += len(msgs)
        group(sigs).apply_async()

    def _connection_errors(self) -> tuple[type[BaseException], ...]:
        from kombu.exceptions import OperationalError

        return (OSError, OperationalError, *getattr(self.app.backend, "connection_errors", ()))

    def evaluate(self, spec: ProblemSpec, batch: Batch) -> list[Evaluation]:
        nsim = len(batch)
        if nsim == 0:
            return []
        t0 = time.monotonic()
        self._largest = max(self._largest, nsim)
        spec_json = self._json(spec)
        # one process takes one message at a time: message i runs in round i // workers
        msgs = [_Message(rows, encode_batch(batch, rows), rounds=i // self.workers + 1)
                for i, rows in enumerate(self.split(nsim))]
        owner: dict[str, _Message] = {}
        self._settled.clear()
        results: list[Evaluation | None] = [None] * nsim
        lost = self._connection_errors()
        unsent = list(msgs)
        outage: float | None = None
        try:
            while not all(m.done for m in msgs):
                try:
                    if unsent:
                        self._send(spec_json, unsent, owner)
                        unsent = []
                    self._poll(spec_json, owner, results, t0)
                    if outage is not None:
                        # the broker is back, and may have lost what was queued before
                        outage = None
                        for m in msgs:
                            if not m.done:
                                self._resend(spec_json, m, owner, why="lost", count=False)
                    self._resend_late(spec_json, msgs, owner, t0)
                except lost as exc:
                    now = time.monotonic()
                    outage = now if outage is None else outage
                    if now - outage > self.outage_s:
                        raise WorkersUnavailableError(
                            f"the broker has not answered for {self.outage_s:.0f} s: "
                            f"{exc}") from exc
                    time.sleep(0.2)
        finally:
            with contextlib.suppress(*lost):
                self._clean(owner)
        self.stats.batches += 1
        self.stats.sims += nsim
        self.stats.wall_s += time.monotonic() - t0
        assert all(r is not None for r in results)
        return [r for r in results if r is not None]

    def _poll(self, spec_json: str, owner: dict[str, _Message],
              results: list[Evaluation | None], t0: float) -> None:
        """Collect what has arrived; resend what failed for a reason of infrastructure."""
        pending = [tid for tid, m in owner.items() if not m.done and tid not in self._settled]
        # poll often at first (a nominal takes a fraction of a second), then at most every
        # 50 ms: the wait adds at most 5 % of a batch's time
        interval = min(max(self.poll_s, (time.monotonic() - t0) / 20), 0.05)
        for tid, meta in self.app.backend.get_many(pending, interval=interval,
                                                   max_iterations=1):
            self._settled.add(tid)
            m = owner[tid]
            if not m.done and self._collect(m, meta, results):
                self._resend(spec_json, m, owner, why="failed")

    def _resend_late(self, spec_json: str, msgs: list[_Message], owner: dict[str, _Message],
                     t0: float) -> None:
        now = time.monotonic()
        if now - t0 > self.timeout_s:
            raise WorkersUnavailableError(
                f"no result for {sum(not m.done for m in msgs)} of {len(msgs)} messages "
                f"after {self.timeout_s:.0f} s on queue {self.queue!r}")
        for m in msgs:
            if not m.done and now - m.attempts[-1][1] > self._lateness(m):
                self._resend(spec_json, m, owner, why="late")

    def _collect(self, m: _Message, meta: dict[str, Any],
                 results: list[Evaluation | None]) -> bool:
        """Store a message's result; True when it must be sent again."""
        status = meta.get("status")
        value: Any = meta.get("result")
        if status == "SUCCESS":
            if "error" in value:
                raise EvaluationError(str(value["error"]))
            evs = decode_evaluations(value["evaluations"])
            if len(evs) != len(m.rows):
                raise WorkersUnavailableError(f"a worker returned {len(evs)} results for "
                                         f"{len(m.rows)} simulations")
            for i, ev in zip(m.rows, evs, strict=True):
                results[int(i)] = ev
            m.done = True
            self.stats.worker_s += float(value.get("wall_s", 0.0))
            self._learn(value, len(m.rows))
            return False
        name = type(value).__name__ if isinstance(value, BaseException) else str(status)
        if status == "REVOKED" or name in TRANSIENT:
            return True
        raise WorkersUnavailableError(f"a worker failed a message: {name}: {value}")

    def _resend(self, spec_json: str, m: _Message, owner: dict[str, _Message],
                *, why: str, count: bool = True) -> None:
        if count and m.charged >= self.max_attempts:
            raise WorkersUnavailableError(
                f"a message of {len(m.rows)} simulations was {why} {m.charged} times on "
                f"queue {self.queue!r}; are workers running?")
        self.stats.resubmitted += 1
        # it queues behind what is still out: a round for every `workers` of those
        pending = len({id(o) for o in owner.values() if not o.done})
        m.rounds = max(1, math.ceil(pending / self.workers))
        self._send(spec_json, [m], owner, charge=count)

    def _clean(self, owner: dict[str, _Message]) -> None:
        """Revoke duplicates still out there and delete every collected result."""
        stale = [tid for tid, m in owner.items() if len(m.attempts) > 1]
        if stale:
            self.app.control.revoke(stale)
        for tid in owner:
            self.app.backend.forget(tid)

    def close(self) -> None:
        """Release the broker connections of an app this evaluator made."""
        self._spec_json.clear()
        if self._owns_app:
            self.app.close()
