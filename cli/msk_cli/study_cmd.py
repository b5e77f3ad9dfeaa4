"""``msk study`` (a study from the command line), ``msk bench study``, and the
coordinator pool of ``msk coordinator`` / ``msk serve`` (``MSK_MAX_RUNNING``)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the command line imports what a command needs when it runs
    from msk_services.evaluators import Evaluator
    from msk_services.pool import CoordinatorPool, PoolSettings
    from msk_services.sqlstore import SqlJobStore


def pool_settings() -> PoolSettings:
    """``MSK_MAX_RUNNING``, ``MSK_LEASE_S``, ``MSK_HEARTBEAT_S``; a bad one ends the
    command with a one-line error naming it."""
    from msk_services.pool import PoolSettings

    try:
        return PoolSettings.from_env()
    except ValueError as exc:
        print(f"msk: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None


def embedded_pool(max_running: int) -> PoolSettings:
    """The pool of ``msk serve``: ``max_running`` (its settings' ``MSK_MAX_RUNNING``)
    slots, leases from the environment."""
    return dataclasses.replace(pool_settings(), max_running=max_running)


def pool_evaluator(broker: str | None, workers: int | None, max_running: int
                   ) -> Evaluator:
    """One slot's evaluator: this machine's threads, or Celery workers on ``broker``
    whose messages may wait behind those of ``max_running`` jobs (``shared_by``)."""
    if not broker:
        from msk_services.evaluators import LocalEvaluator

        return LocalEvaluator(workers)
    from msk_worker.evaluator import CeleryEvaluator
    from msk_worker.settings import WorkerSettings

    settings = WorkerSettings.from_env(broker_url=broker)
    settings.check_broker()
    return CeleryEvaluator.connect(settings, workers=workers, shared_by=max_running)


def make_pool(store: SqlJobStore, evaluator_for: Callable[[int], Evaluator], runs: Path,
              settings: PoolSettings, **options: Any) -> CoordinatorPool:
    """A pool over ``store``'s database: slot k's store has owner ``owner#k``; held
    study variants are released before every claim."""
    from msk_services.pool import CoordinatorPool, slot_owner
    from msk_services.sqlstore import SqlJobStore
    from msk_services.studies.store import StudyStore

    def store_for(k: int) -> SqlJobStore:
        return store if k == 0 else SqlJobStore(store.url, owner=slot_owner(store.owner, k))

    return CoordinatorPool(store_for, evaluator_for, runs, settings,
                           before_claim=StudyStore(store).release_ready, **options)


def serve_pool(store: SqlJobStore, args: argparse.Namespace) -> None:
    """``msk coordinator`` without ``--once``: ``MSK_MAX_RUNNING`` jobs at once until
    SIGTERM/SIGINT."""
    settings = pool_settings()
    pool = make_pool(store, lambda k: pool_evaluator(args.broker, args.workers,
                                                     settings.max_running),
                     _runs_dir(args), settings)
    try:
        pool.serve_forever(args.poll, handle_signals=True)
    finally:
        pool.close()


def _runs_dir(args: argparse.Namespace) -> Path:
    """``--runs``, else the shared settings' run directories."""
    from msk_cli import runtime

    return Path(runtime.settings(args).runs_dir)


def cmd_study(args: argparse.Namespace) -> int:
    from msk_cli.study_run import run_study

    return int(run_study(Path(args.spec), Path(args.out), broker=args.broker,
                     workers=args.workers, max_running=args.max_running, quiet=args.quiet))


def cmd_bench_study(args: argparse.Namespace) -> int:
    from msk_services.spec import load_spec
    from msk_worker.bench_study import bench_study, quick_spec
    from msk_worker.settings import WorkerSettings

    spec = load_spec(Path(args.spec)) if args.spec else quick_spec(args.iterations)
    settings = WorkerSettings.from_env(broker_url=args.broker)
    settings.check_broker()
    out = bench_study(spec, settings, workers=args.workers, jobs=args.jobs,
                      threads=args.threads)
    print(json.dumps(out) if args.json else json.dumps(out, indent=1))
    return 0


def register(commands: Any, parents: Any) -> None:
    """Add ``msk study`` (``msk bench study`` is added by the bench group:
    :func:`add_bench_study`)."""
    st = commands.add_parser("study", help="run a study (a base spec and its variants) and "
                                      "compare the variants")
    st.add_argument("spec", help="study JSON: name, base, grid or variants, warm_start")
    st.add_argument("--out", required=True, help="directory: one folder per variant, "
                                                 "comparison.csv and comparison.png")
    st.add_argument("--broker", default=os.environ.get("MSK_BROKER_URL"),
                    help="Redis URL: simulations on Celery workers (default: "
                         "$MSK_BROKER_URL; unset: this machine)")
    st.add_argument("--workers", type=int, default=None,
                    help="threads per running job, or with --broker the worker processes")
    st.add_argument("--max-running", type=int, default=None,
                    help="variants solved at once (default: $MSK_MAX_RUNNING, else 1 "
                         "here and 4 with --broker)")
    st.add_argument("--quiet", action="store_true")
    st.set_defaults(func=cmd_study)


def add_bench_study(bench: Any) -> None:
    """Add ``msk bench study`` to the bench group's subcommands ``bench``."""
    bs = bench.add_parser("study", help="K concurrent jobs on N Celery worker processes "
                                        "started here: pool busy fraction, jobs per hour")
    bs.add_argument("--workers", type=int, required=True, help="worker processes")
    bs.add_argument("--jobs", type=int, required=True, help="concurrent jobs")
    bs.add_argument("--threads", type=int, default=1, help="threads per worker process")
    bs.add_argument("--iterations", type=int, default=3,
                    help="iterations per job of the quick problem")
    bs.add_argument("--spec", default=None, help="problem spec (default: quick-sized)")
    bs.add_argument("--broker", default=os.environ.get("MSK_BROKER_URL"),
                    help="Redis URL (default: $MSK_BROKER_URL, else local Redis)")
    bs.add_argument("--json", action="store_true")
    bs.set_defaults(func=cmd_bench_study)


def warn(message: str) -> None:
    print(f"msk: {message}", file=sys.stderr)
