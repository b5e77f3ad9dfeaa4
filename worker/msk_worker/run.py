"""Starting a worker: the argument list of ``celery worker``, and ``msk worker``."""

from __future__ import annotations

from collections.abc import Sequence

from msk_worker.settings import WorkerSettings


def worker_argv(settings: WorkerSettings, *, concurrency: int | None = None,
                queues: Sequence[str] | None = None, hostname: str | None = None,
                loglevel: str = "INFO") -> list[str]:
    """Arguments after ``celery -A msk_worker.app``: a prefork worker on the
    simulation queue (or ``queues``), ``concurrency`` processes (default: one
    per core), without gossip or mingle (workers never talk to each other)."""
    argv = ["worker", "--pool", "prefork", "--loglevel", loglevel, "--without-gossip",
            "--without-mingle", "--queues", ",".join(queues or [settings.queue])]
    if concurrency is not None:
        if concurrency < 1:
            raise ValueError(f"concurrency must be >= 1, got {concurrency}")
        argv += ["--concurrency", str(concurrency)]
    if hostname:
        argv += ["--hostname", hostname]
    return argv


def run_worker(settings: WorkerSettings, *, concurrency: int | None = None,
               queues: Sequence[str] | None = None, hostname: str | None = None,
               loglevel: str = "INFO") -> None:
    """Run a worker in this process until it is told to stop (SIGTERM: warm shutdown)."""
    from msk_worker.celery_app import create_app

    app = create_app(settings)
    app.worker_main(worker_argv(settings, concurrency=concurrency, queues=queues,
                                hostname=hostname, loglevel=loglevel))
