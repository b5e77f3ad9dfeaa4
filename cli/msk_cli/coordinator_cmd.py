"""``msk coordinator``: run the job store's queued jobs, resuming any left running."""

from __future__ import annotations

import argparse
import sys

from msk_cli import runtime
from msk_cli.argtypes import positive_float
from msk_cli.parents import Parents
from msk_cli.parser import Commands


def register(commands: Commands, parents: Parents) -> None:
    """Add ``msk coordinator``."""
    co = commands.add_parser("coordinator",
                             parents=[parents.db, parents.evaluator, parents.loglevel],
                             help="run queued jobs from the job store, resuming any left "
                                  "running")
    co.add_argument("--runs", default=None,
                    help="run directories, one per job (default: $MSK_RUNS_DIR, else "
                         "data/runs as msk serve)")
    co.add_argument("--poll", type=positive_float, default=1.0,
                    help="seconds between queue checks")
    co.add_argument("--once", action="store_true",
                    help="resume running jobs, run everything queued, then exit")
    co.set_defaults(func=cmd_coordinator)


def cmd_coordinator(args: argparse.Namespace) -> int:
    """Exit status 130 when interrupted (running jobs resume at the next start)."""
    import logging

    from msk_cli.study_cmd import serve_pool
    from msk_services.coordinator import Coordinator

    logging.basicConfig(level=args.loglevel, format="%(asctime)s %(name)s %(message)s",
                        stream=sys.stderr)
    store = runtime.store(args)
    coord = Coordinator(store, lambda: runtime.evaluator(args), runtime.settings(args).runs_dir)
    try:
        if args.once:
            coord.recover()
            while coord.run_once():
                pass
        else:
            serve_pool(store, args)  # MSK_MAX_RUNNING jobs at once
    except KeyboardInterrupt:
        print("msk: coordinator interrupted; running jobs resume when it starts again",
              file=sys.stderr)
        return 130
    finally:
        coord.close()
    return 0
