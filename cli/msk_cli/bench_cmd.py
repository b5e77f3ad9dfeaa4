"""``msk bench``: timings of one SQP iteration, of Celery against threads, of the simulator."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from msk_cli import output, runtime
from msk_cli.argtypes import positive_int, readable_file, spec_field
from msk_cli.parents import Parents
from msk_cli.parser import Commands
from msk_cli.study_cmd import add_bench_study


def register(commands: Commands, parents: Parents) -> None:
    """Add ``msk bench iteration|distributed|sim|study``."""
    bench = commands.add_parser("bench", help="benchmarks").add_subparsers(dest="what",
                                                                          required=True)
    bi = bench.add_parser("iteration", parents=[parents.json],
                          help="one full SQP iteration of the paper problem")
    bi.add_argument("--spec", type=readable_file, default=None)
    bi.add_argument("--workers", type=positive_int, default=None)
    bi.set_defaults(func=cmd_bench_iteration)
    bd = bench.add_parser("distributed", parents=[parents.broker, parents.json],
                          help="Celery workers on this machine vs local threads, on the same "
                               "iterations")
    bd.add_argument("--workers", type=positive_int, required=True, help="worker processes")
    bd.add_argument("--threads", type=positive_int, default=1,
                    help="threads per worker process")
    bd.add_argument("--spec", type=readable_file, default=None,
                    help="problem spec (default: the paper's)")
    bd.add_argument("--rounds", type=positive_int, default=2, help="iterations timed")
    bd.set_defaults(func=cmd_bench_distributed)
    bs = bench.add_parser("sim", parents=[parents.json], help="integration steps per second")
    bs.add_argument("--threads", type=positive_int, default=None)
    bs.add_argument("--dt", type=spec_field("ModelSpec", "timestep_s"), default=None)
    bs.add_argument("--repeats", type=positive_int, default=3,
                    help="timings of each figure (default 3): the best is reported, and on "
                         "one thread the median too")
    bs.set_defaults(func=cmd_bench_sim)
    add_bench_study(bench)


def _spec(args: argparse.Namespace) -> Any:
    from msk_services.spec import ProblemSpec, load_spec

    return load_spec(Path(args.spec)) if args.spec else ProblemSpec()


def cmd_bench_iteration(args: argparse.Namespace) -> int:
    from msk_services.bench import bench_iteration

    output.emit(bench_iteration(_spec(args), runtime.evaluator(args)), args.json)
    return 0


def cmd_bench_distributed(args: argparse.Namespace) -> int:
    from msk_worker.bench import bench_distributed

    spec = _spec(args)
    settings = runtime.worker_settings(args)
    settings.check_broker()
    output.emit(bench_distributed(spec, settings, workers=args.workers, threads=args.threads,
                                  rounds=args.rounds), args.json)
    return 0


def cmd_bench_sim(args: argparse.Namespace) -> int:
    from msk_model.bench import bench_sim

    output.emit(bench_sim(runtime.model(args), threads=args.threads, repeats=args.repeats),
                args.json)
    return 0
