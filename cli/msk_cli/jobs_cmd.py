"""``msk jobs``: the job store: submit, list, show, cancel, delete."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from msk_cli import output, runtime
from msk_cli.argtypes import readable_file
from msk_cli.parents import Parents
from msk_cli.parser import Commands
from msk_services.status import Status

STATUSES = [s.value for s in Status]
LIST_COLUMNS = {"id": "id", "status": "status", "name": "name", "created_at": "created",
                "message": "message"}
ITERATION_COLUMNS = {"iteration": "iteration", "objective": "objective (m)",
                     "jump_height_m": "jump (m)", "step_norm": "step",
                     "trust_radius": "radius", "iteration_s": "time (s)", "sim_s": "sim (s)"}
"""The columns of ``msk jobs list`` and of the iterations of ``msk jobs show``."""


def register(commands: Commands, parents: Parents) -> None:
    """Add ``msk jobs submit|list|show|cancel|delete``."""
    jobs = commands.add_parser("jobs", help="the job store: submit, list, show, cancel, delete"
                               ).add_subparsers(dest="what", required=True)
    js = jobs.add_parser("submit", parents=[parents.db],
                         help="queue a solve of a problem spec; prints its id")
    js.add_argument("spec", type=readable_file, help="problem spec JSON")
    js.set_defaults(func=cmd_jobs_submit)
    jl = jobs.add_parser("list", parents=[parents.db, parents.json], help="jobs, oldest first")
    jl.add_argument("--status", default=None, choices=STATUSES)
    jl.set_defaults(func=cmd_jobs_list)
    jsh = jobs.add_parser("show", parents=[parents.db, parents.json],
                          help="one job and its recorded iterations")
    jsh.add_argument("id")
    jsh.set_defaults(func=cmd_jobs_show)
    jc = jobs.add_parser("cancel", parents=[parents.db],
                         help="cancel a queued job, or stop a running one after its current "
                              "iteration")
    jc.add_argument("id")
    jc.set_defaults(func=cmd_jobs_cancel)
    jd = jobs.add_parser("delete", parents=[parents.db],
                         help="delete a job that is neither queued nor running, with its "
                              "iterations and results")
    jd.add_argument("id")
    jd.add_argument("--runs", default=None,
                    help="also remove its run directory under RUNS (the coordinator's --runs)")
    jd.set_defaults(func=cmd_jobs_delete)


def cmd_jobs_submit(args: argparse.Namespace) -> int:
    from msk_services.spec import load_spec

    with runtime.opened_store(args) as store:
        job_id = store.submit(load_spec(Path(args.spec)))
    print(job_id)
    return 0


def cmd_jobs_list(args: argparse.Namespace) -> int:
    from msk_services.jobs import JobStatus

    with runtime.opened_store(args) as store:
        jobs = store.list(status=JobStatus(args.status) if args.status else None)
    if args.json:
        print(json.dumps([j.summary() for j in jobs], default=float))
        return 0
    output.records_table([j.summary() for j in jobs], columns=LIST_COLUMNS,
                         title=f"{len(jobs)} job(s)")
    return 0


def cmd_jobs_show(args: argparse.Namespace) -> int:
    with runtime.opened_store(args) as store:
        job = store.get(args.id)
        out = {**job.summary(), "iterations": store.iterations(args.id)}
    if args.json:
        print(json.dumps(out, default=float))
        return 0
    show_job(out)
    return 0


def show_job(out: dict[str, Any]) -> None:
    """The job's fields, its result (and on stderr why it is no jump, if it never left
    the ground), then its iterations."""
    from msk_services.results import no_liftoff_text

    iterations = out["iterations"]
    result = out.get("result") or {}
    output.render({**{k: v for k, v in out.items() if k not in ("iterations", "result")},
                   "iterations": len(iterations)})
    if isinstance(result, dict) and result:
        output.render(result, title="result")
        missing = no_liftoff_text(result)
        if missing:
            output.note(missing)
    if iterations:
        present = {k: h for k, h in ITERATION_COLUMNS.items() if any(k in r for r in iterations)}
        output.records_table(iterations, columns=present, title="iterations")


def cmd_jobs_delete(args: argparse.Namespace) -> int:
    from msk_services.jobs import delete_job

    with runtime.opened_store(args) as store:
        delete_job(store, args.id, Path(args.runs) if args.runs else None)
    print(f"{args.id}: deleted")
    return 0


def cmd_jobs_cancel(args: argparse.Namespace) -> int:
    with runtime.opened_store(args) as store:
        job = store.request_cancel(args.id)
    if job.status.value == "running":
        print(f"{job.id}: cancel requested; it stops after the current iteration")
    else:
        print(f"{job.id}: {job.status.value} ({job.message})")
    return 0
