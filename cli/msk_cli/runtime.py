"""The implementations a command runs on, chosen from its arguments: the model, the
evaluator (this machine's threads or Celery workers), the worker settings, the job store.

Heavy packages are imported inside the functions, so that ``msk --help`` stays fast.
"""

from __future__ import annotations

import argparse
import sys
from contextlib import closing
from typing import Any


class UsageError(Exception):
    """A bad argument found after parsing; the message names it (exit status 2)."""


def model(args: argparse.Namespace) -> Any:
    """The model, with ``--dt`` as its step where the command has one."""
    from msk_model import ModelOptions, load_model

    kwargs: dict[str, Any] = {}
    if getattr(args, "dt", None):
        kwargs["timestep"] = args.dt
    return load_model(ModelOptions(**kwargs))


def worker_settings(args: argparse.Namespace, **overrides: Any) -> Any:
    """Worker settings from the environment (read here, at the entry point),
    with the command line's broker and overrides on top."""
    from msk_worker.settings import WorkerSettings

    return WorkerSettings.from_env(broker_url=getattr(args, "broker", None), **overrides)


def evaluator(args: argparse.Namespace) -> Any:
    """Celery workers behind ``--broker`` (checked to answer), else this machine's
    ``--workers`` threads."""
    broker = getattr(args, "broker", None)
    if not broker:
        from msk_services.evaluators import LocalEvaluator

        return LocalEvaluator(args.workers)
    from msk_worker.evaluator import CeleryEvaluator

    settings = worker_settings(args)
    settings.check_broker()
    ev = CeleryEvaluator.connect(settings, workers=args.workers)
    if ev.answering == 0:
        print(f"msk: no worker answers on queue {ev.queue!r} yet; messages wait there "
              f"until one starts (msk worker --broker ...)", file=sys.stderr)
    return ev


def settings(args: argparse.Namespace) -> Any:
    """The shared settings (``msk_services.settings``: default data/msk.db and data/runs,
    as ``msk serve``), with ``--db`` and ``--runs`` on top."""
    from msk_services.settings import Settings

    return Settings.from_env(database_url=getattr(args, "db", None),
                             runs_dir=getattr(args, "runs", None))


def store(args: argparse.Namespace) -> Any:
    """The job store at ``--db`` (else the settings' database); a database that cannot
    be opened is a UsageError naming ``--db`` (the password hidden)."""
    from sqlalchemy.exc import SQLAlchemyError

    from msk_services.sqlstore import SqlJobStore

    url = settings(args).resolved_database_url
    try:
        return SqlJobStore(url)
    except (SQLAlchemyError, ValueError) as exc:
        raise UsageError(f"--db {redact(getattr(args, 'db', None) or url)}: cannot open the "
                         f"job store: "
                         f"{first_line(exc)}") from None


def opened_store(args: argparse.Namespace) -> closing[Any]:
    """``store(args)`` for one command, closed (its connections returned) when it ends."""
    return closing(store(args))


def redact(url: str) -> str:
    """``url`` with any password replaced by ``***``."""
    if "://" not in url or "@" not in url:
        return url
    scheme, rest = url.split("://", 1)
    creds, host = rest.rsplit("@", 1)
    user = creds.split(":", 1)[0]
    return f"{scheme}://{user}:***@{host}" if ":" in creds else url


def first_line(exc: BaseException) -> str:
    """The first line of an exception's message (a driver's own message when SQLAlchemy
    wraps one), without SQLAlchemy's background link."""
    inner = getattr(exc, "orig", None) or exc
    text = str(inner).strip() or type(inner).__name__
    return text.splitlines()[0]
