"""``msk solve``: solve a jump problem with the SQP here, simulating here or on workers."""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path
from typing import Any

from msk_cli import output, runtime
from msk_cli.argtypes import readable_file, spec_field
from msk_cli.parents import Parents
from msk_cli.parser import Commands
from msk_cli.progress import SolveProgress
from msk_services.status import Status

DONE = (Status.CONVERGED, Status.ITERATION_LIMIT, Status.CANCELLED)
"""Optimizer statuses that exit 0; any other exits 4."""


def register(commands: Commands, parents: Parents) -> None:
    """Add ``msk solve``."""
    solve = commands.add_parser("solve", parents=[parents.evaluator, parents.json],
                                help="solve a jump problem (SQP) on this machine")
    solve.add_argument("spec", type=readable_file,
                       help="problem spec JSON, e.g. examples/paper-squat-jump.json")
    solve.add_argument("--out", required=True, help="run directory")
    solve.add_argument("--max-iter", type=spec_field("OptimizerSpec", "max_iterations"),
                       default=None, help="iterations at most (default: the spec's)")
    solve.add_argument("--resume", action="store_true", help="continue the run in --out")
    solve.add_argument("--quiet", action="store_true", help="no progress bar")
    solve.set_defaults(func=cmd_solve)


class _Stop:
    """The SIGINT handler: the first Ctrl-C asks to stop after this iteration, the
    second stops at once."""

    def __init__(self) -> None:
        self.requested = False

    def __call__(self, signum: int, frame: Any) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        print("\nmsk: stopping after this iteration (state is saved; Ctrl-C again to stop "
              "now)", file=sys.stderr)


def cmd_solve(args: argparse.Namespace) -> int:
    """Exit status 130 when interrupted, 4 when the optimizer did not finish cleanly."""
    from msk_services.results import no_liftoff_text
    from msk_services.solve import solve
    from msk_services.spec import load_spec

    spec = load_spec(Path(args.spec))
    outdir = Path(args.out)
    evaluator = runtime.evaluator(args)
    max_iter = args.max_iter or spec.optimizer.max_iterations
    stop = _Stop()
    previous = signal.signal(signal.SIGINT, stop)
    progress = SolveProgress(spec.name, max_iter, quiet=args.quiet)

    def on_progress(p: Any) -> bool:
        progress.update(p)
        return stop.requested

    try:
        solution = solve(spec, evaluator, outdir, resume=args.resume,
                         max_iterations=max_iter, on_progress=on_progress)
    except KeyboardInterrupt:
        progress.close()
        print(f"msk: interrupted; the last completed iteration is saved in {outdir}; "
              f"continue with --resume", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGINT, previous)
        evaluator.close()
    progress.close()
    solution.write(outdir)
    summary = solution.summary()
    if args.json:
        print(json.dumps(summary, default=float))
    else:
        output.render(summary)
    missing = no_liftoff_text(summary)
    if missing:
        output.note(missing)
    return 0 if solution.status in DONE else 4
