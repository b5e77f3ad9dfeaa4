"""The parser assembled from the command modules keeps every option and default of the
single-module parser it replaced (issue 12), except the job store's defaults, which now
come from the one settings object (decision 0030); the study commands came after
(issue 13). A new command group is one module plus one name in ``COMMANDS``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pytest

import msk_cli
from msk_cli import parser as msk_parser
from msk_cli.main import main

ROOT = Path(__file__).resolve().parents[2]
SPEC = str(ROOT / "examples" / "quick.json")
CSV = str(ROOT / "examples" / "extensor-burst.csv")

# The options of each command before the split (printed from the old build_parser).
OPTIONS = {
    "model info": (["--json"], []),
    "model equilibrium": (["--json"], []),
    "model strength": (["--json", "--out"], []),
    "model export": (["--format", "--json", "--out", "--spec"], []),
    "simulate": (["--dt", "--excitations", "--json", "--out", "--t-end"], []),
    "solve": (["--broker", "--json", "--max-iter", "--out", "--quiet", "--resume", "--workers"],
              ["spec"]),
    "worker": (["--broker", "--concurrency", "--hostname", "--loglevel", "--queues",
                "--threads"], []),
    "serve": (["--access-log", "--data-dir", "--host", "--loglevel", "--no-report", "--port",
               "--threads"], []),
    "coordinator": (["--broker", "--db", "--loglevel", "--once", "--poll", "--runs",
                     "--workers"], []),
    "jobs submit": (["--db"], ["spec"]),
    "jobs list": (["--db", "--json", "--status"], []),
    "jobs show": (["--db", "--json"], ["id"]),
    "jobs cancel": (["--db"], ["id"]),
    "jobs delete": (["--db", "--runs"], ["id"]),
    "bench iteration": (["--json", "--spec", "--workers"], []),
    "bench distributed": (["--broker", "--json", "--rounds", "--spec", "--threads",
                           "--workers"], []),
    "bench sim": (["--dt", "--json", "--repeats", "--threads"], []),
    "study": (["--broker", "--max-running", "--out", "--quiet", "--workers"], ["spec"]),
    "bench study": (["--broker", "--iterations", "--jobs", "--json", "--spec", "--threads",
                     "--workers"], []),
}

# Minimal command lines and what the old parser made of them (no MSK_* environment); --db
# and the coordinator's --runs are None, for msk_services.settings to fill in.
DEFAULTS: list[tuple[list[str], dict[str, Any]]] = [
    (["model", "strength"], {"json": False, "out": None}),
    (["model", "export", "--format", "osim", "--out", "m.osim"],
     {"format": "osim", "out": "m.osim", "spec": None, "json": False}),
    (["simulate", "--excitations", CSV, "--t-end", "0.4"],
     {"excitations": CSV, "t_end": 0.4, "dt": None, "out": None, "json": False}),
    (["solve", SPEC, "--out", "r"],
     {"spec": SPEC, "out": "r", "workers": None, "broker": None, "max_iter": None,
      "resume": False, "json": False, "quiet": False}),
    (["worker"], {"broker": None, "concurrency": None, "threads": None, "queues": None,
                  "hostname": None, "loglevel": "INFO"}),
    (["serve"], {"host": "127.0.0.1", "port": 8000, "data_dir": None, "threads": None,
                 "no_report": False, "access_log": False, "loglevel": "INFO", "broker": None}),
    (["coordinator"], {"db": None, "runs": None, "broker": None,
                       "workers": None, "poll": 1.0, "once": False, "loglevel": "INFO"}),
    (["jobs", "submit", SPEC], {"spec": SPEC, "db": None}),
    (["jobs", "list"], {"db": None, "status": None, "json": False}),
    (["jobs", "delete", "i"], {"id": "i", "db": None, "runs": None}),
    (["bench", "distributed", "--workers", "2"],
     {"workers": 2, "threads": 1, "spec": None, "rounds": 2, "broker": None, "json": False}),
    (["bench", "sim"], {"json": False, "threads": None, "dt": None, "repeats": 3}),
]


@pytest.fixture(autouse=True)
def _no_msk_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("MSK_DATABASE_URL", "MSK_JOBS_DB", "MSK_BROKER_URL", "MSK_RUNS_DIR"):
        monkeypatch.delenv(name, raising=False)


def leaves(parser: argparse.ArgumentParser, prefix: str = "") -> dict[str, Any]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            out: dict[str, Any] = {}
            for name, sub in action.choices.items():
                out.update(leaves(sub, f"{prefix} {name}".strip()))
            return out
    return {prefix: parser}


def test_every_command_keeps_its_options() -> None:
    commands = leaves(msk_parser.build_parser())
    assert set(commands) == set(OPTIONS)
    for name, (options, positionals) in OPTIONS.items():
        p = commands[name]
        have = sorted(s for a in p._actions for s in a.option_strings if s not in ("-h", "--help"))
        assert have == options, name
        assert [a.dest for a in p._actions if not a.option_strings] == positionals, name


@pytest.mark.parametrize(("argv", "expected"), DEFAULTS)
def test_defaults_are_unchanged(argv: list[str], expected: dict[str, Any]) -> None:
    ns = vars(msk_parser.build_parser().parse_args(argv))
    assert callable(ns.pop("func"))
    assert {k: ns[k] for k in expected} == expected and set(ns) - set(expected) <= {
        "command", "what"}


def test_the_job_store_default_follows_the_environment(monkeypatch: pytest.MonkeyPatch,
                                                        tmp_path: Path) -> None:
    """Without --db every command opens the settings' database: $MSK_DATABASE_URL, else
    the old $MSK_JOBS_DB, else data/msk.db (as msk serve); --db wins over both."""
    from msk_cli import runtime

    def url(argv: list[str]) -> str:
        return str(runtime.settings(msk_parser.build_parser().parse_args(argv))
                   .resolved_database_url)

    assert url(["jobs", "list"]).endswith("data/msk.db")
    monkeypatch.setenv("MSK_JOBS_DB", str(tmp_path / "other.db"))
    assert url(["jobs", "list"]).endswith("other.db")
    monkeypatch.setenv("MSK_DATABASE_URL", "sqlite:///x.db")
    for argv in (["jobs", "list"], ["coordinator"]):
        assert url(argv) == "sqlite:///x.db"
    assert url(["jobs", "list", "--db", "sqlite:///y.db"]) == "sqlite:///y.db"


def test_a_command_group_is_one_module_and_one_name(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "hello_cmd.py").write_text(
        "from msk_cli import output\n\n"
        "def register(commands, parents):\n"
        "    p = commands.add_parser('hello', parents=[parents.json], help='greets')\n"
        "    p.add_argument('--height-m', type=float, default=0.35)\n"
        "    p.set_defaults(func=lambda args: output.emit({'jump_height_m': args.height_m},"
        " args.json) or 0)\n")
    monkeypatch.setattr(msk_cli, "__path__", [*msk_cli.__path__, str(tmp_path)])
    monkeypatch.setattr(msk_parser, "COMMANDS", (*msk_parser.COMMANDS, "hello"))
    assert main(["hello", "--height-m", "0.353210987"]) == 0
    shown = capsys.readouterr().out.splitlines()
    assert shown[0].split() == ["quantity", "value"]
    assert shown[-1].split() == ["jump_height", "(m)", "0.3532"]
    assert main(["hello", "--json"]) == 0
    assert capsys.readouterr().out.strip() == '{"jump_height_m": 0.35}'
