"""``msk serve``: the API and dashboard, running the jobs too when there is no broker."""

from __future__ import annotations

import argparse
import sys

from msk_cli import runtime
from msk_cli.argtypes import port, positive_int
from msk_cli.parents import Parents
from msk_cli.parser import Commands


def register(commands: Commands, parents: Parents) -> None:
    """Add ``msk serve``."""
    sv = commands.add_parser("serve", parents=[parents.loglevel],
                             help="the API and dashboard; without a broker it also runs "
                                  "the jobs (embedded mode)")
    sv.add_argument("--host", default="127.0.0.1")
    sv.add_argument("--port", type=port, default=8000)
    sv.add_argument("--data-dir", default=None,
                    help="SQLite database and run directories (default: $MSK_DATA_DIR or data)")
    sv.add_argument("--threads", type=positive_int, default=None,
                    help="embedded mode: simulation threads (default: one per core)")
    sv.add_argument("--no-report", action="store_true",
                    help="embedded mode: skip report.html for finished jobs")
    sv.add_argument("--access-log", action="store_true", help="log every request")
    sv.set_defaults(func=cmd_serve, broker=None)


def cmd_serve(args: argparse.Namespace) -> int:
    """Serve until stopped (SIGINT or SIGTERM)."""
    import logging

    import uvicorn

    from msk_api.app import create_app
    from msk_api.runner import EmbeddedRunner, embedded_owner
    from msk_api.settings import ApiSettings
    from msk_cli.study_cmd import embedded_pool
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
        workers = CeleryWorkers(celery_app(runtime.worker_settings(args)))
    app = create_app(settings, store, runner=runner, workers=workers)
    url = f"http://{args.host}:{args.port}/"
    print(f"msk: {settings.mode} mode, database {store.engine.url.render_as_string()}; "
          f"dashboard at {url}", file=sys.stderr, flush=True)
    if settings.api_token:
        print("msk: POST requests need 'Authorization: Bearer $MSK_API_TOKEN'", file=sys.stderr)
    uvicorn.run(app, host=args.host, port=args.port, log_level=args.loglevel.lower(),
                access_log=args.access_log, timeout_graceful_shutdown=5)
    return 0
