"""The option groups several commands share, as argparse parent parsers.

A command takes a group with ``sub.add_parser(name, parents=[parents.json, ...])``.
The defaults are read from the environment when the parser is built (at the entry point).
"""

from __future__ import annotations

import argparse
import os
from dataclasses import dataclass

from msk_cli.argtypes import log_level, positive_int


def _parent() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(add_help=False)


@dataclass(frozen=True)
class Parents:
    """One parent parser per shared option group."""

    json: argparse.ArgumentParser
    """``--json``: print the result as one JSON document instead of tables."""
    db: argparse.ArgumentParser
    """``--db``: the job store."""
    evaluator: argparse.ArgumentParser
    """``--broker`` (unset: this machine's threads) and ``--workers``."""
    broker: argparse.ArgumentParser
    """``--broker`` of a command that needs one (unset: local Redis)."""
    loglevel: argparse.ArgumentParser
    """``--loglevel`` of a long-running service."""


def build_parents() -> Parents:
    """The shared groups, with their defaults from the environment."""
    js = _parent()
    js.add_argument("--json", action="store_true",
                    help="print one JSON document (the machine-readable output)")

    db = _parent()  # the default is msk_services.settings': $MSK_DATABASE_URL, else data/msk.db
    db.add_argument("--db", default=None,
                    help="job store: a database URL (sqlite:///..., postgresql://...) or an SQLite "
                         "file (default: $MSK_DATABASE_URL, else data/msk.db as msk serve)")

    ev = _parent()
    ev.add_argument("--broker", default=os.environ.get("MSK_BROKER_URL"),
                    help="Redis URL: run the SQP here and the simulations on Celery "
                         "workers (default: $MSK_BROKER_URL; unset: this machine)")
    ev.add_argument("--workers", type=positive_int, default=None,
                    help="threads (default: all); with --broker, the worker processes to "
                         "spread each batch over (default: those answering)")

    broker = _parent()
    broker.add_argument("--broker", default=os.environ.get("MSK_BROKER_URL"),
                        help="Redis URL (default: $MSK_BROKER_URL, else local Redis)")

    loglevel = _parent()
    loglevel.add_argument("--loglevel", default="INFO", type=log_level,
                          help="DEBUG, INFO, WARNING, ERROR or CRITICAL (default: INFO)")
    return Parents(json=js, db=db, evaluator=ev, broker=broker, loglevel=loglevel)
