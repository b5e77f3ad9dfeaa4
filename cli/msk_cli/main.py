"""``msk``: the entry point. Parses the arguments (:mod:`msk_cli.parser`), runs the
command, and answers every bad input with one line on stderr.

Exit statuses: 0 done; 2 a bad argument, file, spec, database or broker (the message
names it); 1 an unexpected error (one line; ``MSK_TRACEBACK=1`` shows the traceback);
130 interrupted; 3 and 4 as the commands document (a diverged simulation, a solve that
did not finish cleanly).
"""

from __future__ import annotations

import argparse
import os
import sys

from msk_cli.parser import build_parser
from msk_cli.runtime import UsageError, first_line


def _usage_errors() -> tuple[type[BaseException], ...]:
    """The domain errors whose message names the bad input."""
    from msk_model.model import ModelError
    from msk_services.jobs import JobError
    from msk_services.solve import RunDirError
    from msk_services.spec import SpecError
    from msk_worker.settings import SettingsError

    return (UsageError, ModelError, SpecError, RunDirError, SettingsError, JobError)


def describe(exc: BaseException, args: argparse.Namespace) -> tuple[int, str]:
    """(exit status, one-line message) for an error a command raised."""
    from sqlalchemy.exc import SQLAlchemyError

    if isinstance(exc, _usage_errors()):
        # a spec's field errors come one per line: joined, so the answer is one line
        return 2, "; ".join(line.strip() for line in str(exc).splitlines() if line.strip())
    if isinstance(exc, SQLAlchemyError):
        where = "--db" if hasattr(args, "db") else "the database"
        return 2, f"{where}: {first_line(exc)}"
    if isinstance(exc, OSError) and exc.strerror:
        name = exc.filename if exc.filename is not None else ""
        return 2, f"{name}: {exc.strerror}" if name else exc.strerror
    return 1, f"unexpected {type(exc).__name__}: {first_line(exc)} (MSK_TRACEBACK=1 shows " \
              f"where)"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``msk`` console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        code = int(args.func(args))
        sys.stdout.flush()  # a closed pipe shows here, not at exit
        return code
    except BrokenPipeError:
        # the reader went away (``msk ... | head``): stop quietly, as other tools do
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except Exception as exc:
        if os.environ.get("MSK_TRACEBACK"):
            raise
        code, message = describe(exc, args)
        print(f"msk: error: {message}", file=sys.stderr)
        return code


if __name__ == "__main__":
    sys.exit(main())
