"""``msk worker``: a Celery worker serving simulation batches."""

from __future__ import annotations

import argparse

from msk_cli import runtime
from msk_cli.argtypes import positive_int
from msk_cli.parents import Parents
from msk_cli.parser import Commands


def register(commands: Commands, parents: Parents) -> None:
    """Add ``msk worker``."""
    wk = commands.add_parser("worker", parents=[parents.broker, parents.loglevel],
                             help="a Celery worker serving simulation batches")
    wk.add_argument("--concurrency", type=positive_int, default=None,
                    help="worker processes (default: one per core)")
    wk.add_argument("--threads", type=positive_int, default=None,
                    help="simulation threads per process (default: cores / concurrency)")
    wk.add_argument("--queues", default=None,
                    help="comma-separated queues (default: $MSK_QUEUE or msk.simulations)")
    wk.add_argument("--hostname", default=None, help="node name, e.g. w1@%%h")
    wk.set_defaults(func=cmd_worker)


def cmd_worker(args: argparse.Namespace) -> int:
    """Run until told to stop; Celery retries an unreachable broker meanwhile."""
    from msk_worker.run import run_worker

    queues = [q for q in (args.queues or "").split(",") if q] or None
    settings = runtime.worker_settings(args, threads=args.threads)
    run_worker(settings, concurrency=args.concurrency, queues=queues, hostname=args.hostname,
               loglevel=args.loglevel)
    return 0
