"""``msk``: model information, equilibrium, simulation and benchmarks."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

from msk_cli.export_cmd import add_export_parser
from msk_cli.study_cmd import add_study_parsers, embedded_pool, serve_pool


def _emit(obj: dict[str, Any], as_json: bool) -> None:
    if as_json:
        print(json.dumps(obj, indent=None, default=float))
    else:
        for k, v in obj.items():
            if isinstance(v, list | dict) and len(v) > 8:
                v = f"[{len(v)} entries]"
            print(f"{k:28s} {v}")


def _model(args: argparse.Namespace) -> Any:
    from msk_model import ModelOptions, load_model

    kwargs: dict[str, Any] = {}
    if getattr(args, "dt", None):
        kwargs["timestep"] = args.dt
    return load_model(ModelOptions(**kwargs))


def cmd_model_info(args: argparse.Namespace) -> int:
    _emit(_model(args).info(), args.json)
    return 0


def cmd_model_equilibrium(args: argparse.Namespace) -> int:
    from msk_model.kinematics import com_height
    from msk_model.posture import TABLE_IV, equilibrium, standing_com_height

    model = _model(args)
    eq = equilibrium(model)
    q = model.to_paper_units(eq.qpos)
    out = {
        "q": [float(x) for x in q],
        "coordinates": model.coordinates,
        "units": "m for q1-q3, degrees otherwise",
        "activations": {n: float(a) for n, a in zip(model.muscle_names, eq.activations,
                                                     strict=True)},
        "forces": {n: float(f) for n, f in zip(model.muscle_names, eq.forces, strict=True)},
        "residual": eq.residual,
        "residual_units": "max |M qacc| over the 23 dofs, N or N m",
        "pose_cost_eq12": eq.pose_cost,
        "table_iv": {c: TABLE_IV[c[:-2] if c[-2:] in ("_r", "_l") else c]
                     for c in model.coordinates},
        "com_height_m": com_height(model, eq.qpos),
        "standing_com_height_m": standing_com_height(model),
    }
    _emit(out, args.json)
    return 0


def cmd_model_strength(args: argparse.Namespace) -> int:
    from msk_model.strength import isometric_strength
    from msk_services.strength import summary, write_figure

    model = _model(args)
    curves = isometric_strength(model)
    out = summary(curves, model.mass)
    if args.out:
        outdir = Path(args.out)
        outdir.mkdir(parents=True, exist_ok=True)
        write_figure(curves, outdir / "strength.png", mass_kg=model.mass)
        (outdir / "strength.json").write_text(json.dumps(out, indent=1))
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"{'direction':28s} {'model N m @ deg':>17s} {'gait2392':>17s} {'young men':>24s}")
    for name, p in out["peaks"].items():
        ref = out["reference"][name]
        g = ref.get("gait2392")
        y = ref.get("young_males")
        gs = f"{g['torque_nm']:7.1f} @ {g['angle_deg']:5.0f}" if g else ""
        ys = f"{y['torque_nm']:6.1f} +- {y['sd_nm']:4.1f} @ {y['angle_deg']:5.0f}" if y else ""
        print(f"{name:28s} {p['torque_nm']:7.1f} @ {p['angle_deg']:5.0f} {gs:>17s} {ys:>24s}")
    print(f"antagonists at a = {out['antagonist_activation']}; {out['includes']}")
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from msk_model import objective
    from msk_model.io import read_excitations, write_trajectory_csv
    from msk_model.posture import equilibrium, standing_com_height
    from msk_model.simulate import timed

    model = _model(args)
    exc = read_excitations(Path(args.excitations), model)
    eq = equilibrium(model)
    from msk_model.simulate import simulate

    tr, wall = timed(simulate, model, exc, eq.state, t_end=args.t_end, record_every=1)
    res = tr.result
    out = {
        "status": res.status.value,
        "message": res.message,
        "liftoff_time_s": res.liftoff_time,
        "jump_height_m": objective.jump_height(res, standing_com_height(model)),
        "score_com_height_m": res.score_height(),
        "penalty_eq11": objective.ligament_penalty(res),
        "objective_m": objective.objective(res, standing_com_height(model)),
        "peak_vgrf_n": res.peak_vgrf,
        "clear_time_s": res.clear_time,
        "relanded": res.relanded,
        "reland_time_s": res.reland_time,
        "reland_peak_vgrf_n": res.reland_peak_vgrf if res.relanded else None,
        "steps": res.steps,
        "dt": model.mj.opt.timestep,
        "wall_s": wall,
    }
    if args.out:
        outdir = Path(args.out)
        outdir.mkdir(parents=True, exist_ok=True)
        write_trajectory_csv(outdir / "trajectory.csv", model, tr)
        (outdir / "result.json").write_text(json.dumps(out, indent=2))
    _emit(out, args.json)
    return 0 if res.status.value != "diverged" else 3


def cmd_bench_sim(args: argparse.Namespace) -> int:
    from msk_model.bench import bench_sim

    _emit(bench_sim(_model(args), threads=args.threads), args.json)
    return 0


def _evaluator(args: argparse.Namespace) -> Any:
    broker = getattr(args, "broker", None)
    if not broker:
        from msk_services.evaluators import LocalEvaluator

        return LocalEvaluator(args.workers)
    from msk_worker.evaluator import CeleryEvaluator

    settings = _worker_settings(args)
    settings.check_broker()
    ev = CeleryEvaluator.connect(settings, workers=args.workers)
    if ev.answering == 0:
        print(f"msk: no worker answers on queue {ev.queue!r} yet; messages wait there "
              f"until one starts (msk worker --broker ...)", file=sys.stderr)
    return ev


def _worker_settings(args: argparse.Namespace, **overrides: Any) -> Any:
    """Worker settings from the environment (read here, at the entry point),
    with the command line's broker and overrides on top."""
    from msk_worker.settings import WorkerSettings

    return WorkerSettings.from_env(broker_url=getattr(args, "broker", None), **overrides)


def cmd_solve(args: argparse.Namespace) -> int:
    import signal

    from tqdm import tqdm

    from msk_services.solve import solve
    from msk_services.spec import load_spec

    spec = load_spec(Path(args.spec))
    outdir = Path(args.out)
    evaluator = _evaluator(args)
    max_iter = args.max_iter or spec.optimizer.max_iterations
    stop = {"requested": False}

    def on_sigint(signum: int, frame: Any) -> None:
        if stop["requested"]:
            raise KeyboardInterrupt
        stop["requested"] = True
        print("\nmsk: stopping after this iteration (state is saved; Ctrl-C again to stop "
              "now)", file=sys.stderr)

    previous = signal.signal(signal.SIGINT, on_sigint)
    bar = tqdm(total=max_iter, desc=spec.name, unit="it", file=sys.stderr,
               disable=args.quiet, dynamic_ncols=True)

    def on_progress(p: Any) -> bool:
        bar.n = p.iteration
        bar.set_postfix_str(
            f"obj {p.objective:.4f} m, jump {100 * p.jump_height_m:.1f} cm, step "
            f"{p.step_norm:.3g}, radius {p.trust_radius:.3g}, {p.iteration_s:.1f} s/it "
            f"(sim {p.sim_s:.1f} s)", refresh=True)
        bar.refresh()
        return stop["requested"]

    try:
        solution = solve(spec, evaluator, outdir, resume=args.resume,
                         max_iterations=max_iter, on_progress=on_progress)
    except KeyboardInterrupt:
        bar.close()
        print(f"msk: interrupted; the last completed iteration is saved in {outdir}; "
              f"continue with --resume", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGINT, previous)
        evaluator.close()
    bar.close()
    solution.write(outdir)
    summary = solution.summary()
    if args.json:
        print(json.dumps(summary, default=float))
    else:
        _emit(summary, False)
    return 0 if solution.status.value in ("converged", "iteration_limit", "cancelled") else 4


def cmd_bench_iteration(args: argparse.Namespace) -> int:
    from msk_services.bench import bench_iteration
    from msk_services.spec import ProblemSpec, load_spec

    spec = load_spec(Path(args.spec)) if args.spec else ProblemSpec()
    _emit(bench_iteration(spec, _evaluator(args)), args.json)
    return 0


def cmd_worker(args: argparse.Namespace) -> int:
    from msk_worker.run import run_worker

    queues = [q for q in (args.queues or "").split(",") if q] or None
    settings = _worker_settings(args, threads=args.threads)
    run_worker(settings, concurrency=args.concurrency, queues=queues, hostname=args.hostname,
               loglevel=args.loglevel)
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    import logging

    import uvicorn

    from msk_api.app import create_app
    from msk_api.runner import EmbeddedRunner, embedded_owner
    from msk_api.settings import ApiSettings
    from msk_services.sqlstore import SqlJobStore

    logging.basicConfig(level=args.loglevel, format="%(asctime)s %(name)s %(message)s",
                        stream=sys.stderr)
    logging.getLogger("alembic").setLevel(logging.WARNING)
    settings = ApiSettings.from_env(data_dir=args.data_dir, runner_threads=args.threads,
                                    write_report=False if args.no_report else None,
                                    bind_host=args.host)
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    runner = workers = None
    if settings.mode == "embedded":
        store = SqlJobStore(settings.resolved_database_url,
                            owner=embedded_owner(settings.data_dir))
        runner = EmbeddedRunner(store, settings.runs_dir, threads=settings.runner_threads,
                                write_report=settings.write_report,
                                pool=embedded_pool(settings.max_running))
    else:
        from msk_worker.celery_app import create_app as celery_app
        from msk_worker.inspect import CeleryWorkers

        store = SqlJobStore(settings.resolved_database_url)
        workers = CeleryWorkers(celery_app(_worker_settings(args)))
    app = create_app(settings, store, runner=runner, workers=workers)
    url = f"http://{args.host}:{args.port}/"
    print(f"msk: {settings.mode} mode, database {store.engine.url.render_as_string()}; "
          f"dashboard at {url}", file=sys.stderr, flush=True)
    if settings.api_token:
        print("msk: POST requests need 'Authorization: Bearer $MSK_API_TOKEN'", file=sys.stderr)
    uvicorn.run(app, host=args.host, port=args.port, log_level=args.loglevel.lower(),
                access_log=args.access_log, timeout_graceful_shutdown=5)
    return 0


def cmd_bench_distributed(args: argparse.Namespace) -> int:
    from msk_services.spec import ProblemSpec, load_spec
    from msk_worker.bench import bench_distributed

    spec = load_spec(Path(args.spec)) if args.spec else ProblemSpec()
    settings = _worker_settings(args)
    settings.check_broker()
    _emit(bench_distributed(spec, settings, workers=args.workers, threads=args.threads,
                            rounds=args.rounds), args.json)
    return 0


def _store(args: argparse.Namespace) -> Any:
    from msk_services.sqlstore import SqlJobStore, database_url

    return SqlJobStore(database_url(args.db))


def cmd_coordinator(args: argparse.Namespace) -> int:
    import logging

    from msk_services.coordinator import Coordinator

    logging.basicConfig(level=args.loglevel, format="%(asctime)s %(name)s %(message)s",
                        stream=sys.stderr)
    store = _store(args)
    coord = Coordinator(store, lambda: _evaluator(args), Path(args.runs))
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


def cmd_jobs_submit(args: argparse.Namespace) -> int:
    from msk_services.spec import load_spec

    job_id = _store(args).submit(load_spec(Path(args.spec)))
    print(job_id)
    return 0


def cmd_jobs_list(args: argparse.Namespace) -> int:
    from msk_services.jobs import JobStatus

    jobs = _store(args).list(status=JobStatus(args.status) if args.status else None)
    if args.json:
        print(json.dumps([j.summary() for j in jobs], default=float))
        return 0
    for j in jobs:
        print(f"{j.id}  {j.status.value:16s} {j.name:24s} {j.message}")
    return 0


def cmd_jobs_show(args: argparse.Namespace) -> int:
    store = _store(args)
    job = store.get(args.id)
    out = {**job.summary(), "iterations": store.iterations(args.id)}
    if args.json:
        print(json.dumps(out, default=float))
    else:
        _emit({**job.summary(), "iterations": len(out["iterations"])}, False)
    return 0


def cmd_jobs_delete(args: argparse.Namespace) -> int:
    from msk_services.jobs import delete_job

    delete_job(_store(args), args.id, Path(args.runs) if args.runs else None)
    print(f"{args.id}: deleted")
    return 0


def cmd_jobs_cancel(args: argparse.Namespace) -> int:
    job = _store(args).request_cancel(args.id)
    if job.status.value == "running":
        print(f"{job.id}: cancel requested; it stops after the current iteration")
    else:
        print(f"{job.id}: {job.status.value} ({job.message})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="msk", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    model = sub.add_parser("model", help="the musculoskeletal model").add_subparsers(
        dest="what", required=True)
    info = model.add_parser("info", help="bodies, dofs, muscles, states, mass, names")
    info.add_argument("--json", action="store_true")
    info.set_defaults(func=cmd_model_info)
    eq = model.add_parser("equilibrium", help="the initial squat (Table IV, eqs. 12-14)")
    eq.add_argument("--json", action="store_true")
    eq.set_defaults(func=cmd_model_equilibrium)
    st = model.add_parser("strength", help="maximum isometric joint torque against angle "
                                           "(the Appendix protocols)")
    st.add_argument("--json", action="store_true")
    st.add_argument("--out", default=None,
                    help="directory for strength.png (model, gait2392, young men) and "
                         "strength.json")
    st.set_defaults(func=cmd_model_strength)
    add_export_parser(model)

    sim = sub.add_parser("simulate", help="one forward simulation from the squat")
    sim.add_argument("--excitations", required=True, help="CSV: time + 27 or 54 muscles")
    sim.add_argument("--t-end", type=float, required=True, help="time limit, s")
    sim.add_argument("--dt", type=float, default=None, help="integration step, s")
    sim.add_argument("--out", default=None, help="directory for trajectory.csv")
    sim.add_argument("--json", action="store_true")
    sim.set_defaults(func=cmd_simulate)

    solve = sub.add_parser("solve", help="solve a jump problem (SQP) on this machine")
    solve.add_argument("spec", help="problem spec JSON, e.g. examples/paper-squat-jump.json")
    solve.add_argument("--out", required=True, help="run directory")
    solve.add_argument("--workers", type=int, default=None,
                       help="threads (default: all); with --broker, the worker processes to "
                            "spread each batch over (default: those answering)")
    solve.add_argument("--broker", default=os.environ.get("MSK_BROKER_URL"),
                       help="Redis URL: run the SQP here and the simulations on Celery "
                            "workers (default: $MSK_BROKER_URL; unset: this machine)")
    solve.add_argument("--max-iter", type=int, default=None)
    solve.add_argument("--resume", action="store_true", help="continue the run in --out")
    solve.add_argument("--json", action="store_true")
    solve.add_argument("--quiet", action="store_true", help="no progress bar")
    solve.set_defaults(func=cmd_solve)

    wk = sub.add_parser("worker", help="a Celery worker serving simulation batches")
    wk.add_argument("--broker", default=os.environ.get("MSK_BROKER_URL"),
                    help="Redis URL (default: $MSK_BROKER_URL, else local Redis)")
    wk.add_argument("--concurrency", type=int, default=None,
                    help="worker processes (default: one per core)")
    wk.add_argument("--threads", type=int, default=None,
                    help="simulation threads per process (default: cores / concurrency)")
    wk.add_argument("--queues", default=None,
                    help="comma-separated queues (default: $MSK_QUEUE or msk.simulations)")
    wk.add_argument("--hostname", default=None, help="node name, e.g. w1@%%h")
    wk.add_argument("--loglevel", default="INFO")
    wk.set_defaults(func=cmd_worker)

    sv = sub.add_parser("serve", help="the API and dashboard; without a broker it also runs "
                                      "the jobs (embedded mode)")
    sv.add_argument("--host", default="127.0.0.1")
    sv.add_argument("--port", type=int, default=8000)
    sv.add_argument("--data-dir", default=None,
                    help="SQLite database and run directories (default: $MSK_DATA_DIR or data)")
    sv.add_argument("--threads", type=int, default=None,
                    help="embedded mode: simulation threads (default: one per core)")
    sv.add_argument("--no-report", action="store_true",
                    help="embedded mode: skip report.html for finished jobs")
    sv.add_argument("--access-log", action="store_true", help="log every request")
    sv.add_argument("--loglevel", default="INFO")
    sv.set_defaults(func=cmd_serve, broker=None)

    db_default = os.environ.get("MSK_DATABASE_URL") or os.environ.get("MSK_JOBS_DB",
                                                                      "runs/jobs.db")
    co = sub.add_parser("coordinator", help="run queued jobs from the job store, resuming "
                                             "any left running")
    co.add_argument("--db", default=db_default,
                    help="job store: a database URL (sqlite:///..., postgresql://...) or an SQLite "
                         "file (default: $MSK_DATABASE_URL, $MSK_JOBS_DB or runs/jobs.db)")
    co.add_argument("--runs", default=os.environ.get("MSK_RUNS_DIR", "runs/jobs"),
                    help="run directories, one per job (default: $MSK_RUNS_DIR or runs/jobs)")
    co.add_argument("--broker", default=os.environ.get("MSK_BROKER_URL"),
                    help="Redis URL: simulations on Celery workers (default: "
                         "$MSK_BROKER_URL; unset: this machine's threads)")
    co.add_argument("--workers", type=int, default=None,
                    help="threads, or with --broker the worker processes to spread over")
    co.add_argument("--poll", type=float, default=1.0, help="seconds between queue checks")
    co.add_argument("--once", action="store_true",
                    help="resume running jobs, run everything queued, then exit")
    co.add_argument("--loglevel", default="INFO")
    co.set_defaults(func=cmd_coordinator)

    jobs = sub.add_parser("jobs", help="the job store: submit, list, show, cancel, delete"
                          ).add_subparsers(dest="what", required=True)
    js = jobs.add_parser("submit", help="queue a solve of a problem spec; prints its id")
    js.add_argument("spec", help="problem spec JSON")
    js.add_argument("--db", default=db_default)
    js.set_defaults(func=cmd_jobs_submit)
    jl = jobs.add_parser("list", help="jobs, oldest first")
    jl.add_argument("--db", default=db_default)
    jl.add_argument("--status", default=None,
                    choices=["queued", "running", "converged", "stalled", "iteration_limit",
                             "cancelled", "failed", "invalid"])
    jl.add_argument("--json", action="store_true")
    jl.set_defaults(func=cmd_jobs_list)
    jsh = jobs.add_parser("show", help="one job and its recorded iterations")
    jsh.add_argument("id")
    jsh.add_argument("--db", default=db_default)
    jsh.add_argument("--json", action="store_true")
    jsh.set_defaults(func=cmd_jobs_show)
    jc = jobs.add_parser("cancel", help="cancel a queued job, or stop a running one after "
                                        "its current iteration")
    jc.add_argument("id")
    jc.add_argument("--db", default=db_default)
    jc.set_defaults(func=cmd_jobs_cancel)
    jd = jobs.add_parser("delete", help="delete a job that is neither queued nor running, "
                                        "with its iterations and results")
    jd.add_argument("id")
    jd.add_argument("--db", default=db_default)
    jd.add_argument("--runs", default=None,
                    help="also remove its run directory under RUNS (the coordinator's --runs)")
    jd.set_defaults(func=cmd_jobs_delete)

    bench = sub.add_parser("bench", help="benchmarks").add_subparsers(dest="what",
                                                                     required=True)
    bi = bench.add_parser("iteration", help="one full SQP iteration of the paper problem")
    bi.add_argument("--spec", default=None)
    bi.add_argument("--workers", type=int, default=None)
    bi.add_argument("--json", action="store_true")
    bi.set_defaults(func=cmd_bench_iteration)
    bd = bench.add_parser("distributed", help="Celery workers on this machine vs local "
                                              "threads, on the same iterations")
    bd.add_argument("--workers", type=int, required=True, help="worker processes")
    bd.add_argument("--threads", type=int, default=1, help="threads per worker process")
    bd.add_argument("--spec", default=None, help="problem spec (default: the paper's)")
    bd.add_argument("--rounds", type=int, default=2, help="iterations timed")
    bd.add_argument("--broker", default=os.environ.get("MSK_BROKER_URL"),
                    help="Redis URL (default: $MSK_BROKER_URL, else local Redis)")
    bd.add_argument("--json", action="store_true")
    bd.set_defaults(func=cmd_bench_distributed)
    bs = bench.add_parser("sim", help="integration steps per second")
    bs.add_argument("--json", action="store_true")
    bs.add_argument("--threads", type=int, default=None)
    bs.add_argument("--dt", type=float, default=None)
    bs.set_defaults(func=cmd_bench_sim)
    add_study_parsers(sub, bench)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``msk`` console script."""
    from msk_model.model import ModelError
    from msk_services.jobs import JobError
    from msk_services.solve import RunDirError
    from msk_services.spec import SpecError
    from msk_worker.settings import SettingsError

    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (ModelError, SpecError, RunDirError, SettingsError, JobError) as exc:
        print(f"msk: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
