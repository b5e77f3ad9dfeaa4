"""Every bad argument gets one line on stderr naming it, never a traceback; usage errors
exit 2. Each case runs the real ``msk`` command."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from tests.cli.terminal import MSK, clean_env, msk

ROOT = Path(__file__).resolve().parents[2]
BURST = str(ROOT / "examples" / "extensor-burst.csv")


def one_line_error(run: subprocess.CompletedProcess[str], *words: str, code: int = 2) -> str:
    """The error line, after checking the exit status, that it is one line and names
    ``words``."""
    err = run.stderr
    assert run.returncode == code, (run.returncode, err)
    assert "Traceback" not in err and err.count("\n") == 1 and err.endswith("\n"), err
    assert run.stdout == ""
    for word in words:
        assert word in err, (word, err)
    return err.strip()


@pytest.mark.parametrize(("value", "says"), [
    ("-1", "greater than 0"), ("0", "greater than 0"), ("nan", "finite"), ("inf", "finite"),
    ("4", "less than or equal to 3"), ("soon", "expected a number"),
])
def test_simulate_refuses_a_bad_t_end(value: str, says: str) -> None:
    err = one_line_error(msk("simulate", "--excitations", BURST, "--t-end", value),
                         "argument --t-end", says)
    assert err.startswith("msk simulate: error:")


def test_simulate_refuses_a_step_a_spec_would_refuse() -> None:
    one_line_error(msk("simulate", "--excitations", BURST, "--t-end", "0.1", "--dt", "0.01"),
                   "argument --dt", "0.0005", "model.timestep_s")


def test_simulate_names_a_missing_or_unreadable_excitations_file(tmp_path: Path) -> None:
    one_line_error(msk("simulate", "--excitations", str(tmp_path / "none.csv"),
                       "--t-end", "0.1"), "argument --excitations", "no such file")
    one_line_error(msk("simulate", "--excitations", str(tmp_path), "--t-end", "0.1"),
                   "argument --excitations", "is a directory")
    bad = tmp_path / "bad.csv"
    bad.write_text("time,VAS\n0,lots\n")
    one_line_error(msk("simulate", "--excitations", str(bad), "--t-end", "0.1"),
                   f"excitations file {bad}", "non-numeric")


def test_a_bad_spec_file_is_one_line_naming_each_field(tmp_path: Path) -> None:
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"nodes": 1, "time_limit_s": 9, "colour": "red"}))
    err = one_line_error(msk("solve", str(spec), "--out", str(tmp_path / "run")),
                         str(spec), "nodes:", "time_limit_s:", "colour:")
    assert err.startswith("msk: error:")
    spec.write_text("{not json")
    one_line_error(msk("jobs", "submit", str(spec), "--db", str(tmp_path / "jobs.db")),
                   str(spec), "Invalid JSON")
    one_line_error(msk("solve", str(tmp_path / "none.json"), "--out", str(tmp_path / "r")),
                   "argument spec", "no such file")


def test_an_unreachable_broker_is_named(tmp_path: Path) -> None:
    one_line_error(msk("solve", str(ROOT / "examples" / "quick.json"), "--out",
                       str(tmp_path / "run"), "--broker", "redis://127.0.0.1:1/0"),
                   "cannot reach the broker at redis://127.0.0.1:1/0")


def test_an_unreachable_database_is_named_without_its_password() -> None:
    err = one_line_error(msk("jobs", "list", "--db",
                             "postgresql://msk:s3cret@127.0.0.1:1/msk"),
                         "--db postgresql://msk:***@127.0.0.1:1/msk", "cannot open")
    assert "s3cret" not in err
    one_line_error(msk("jobs", "list", "--db", "nosuchdriver://x"), "--db nosuchdriver://x")


def test_an_unknown_job_is_named(tmp_path: Path) -> None:
    one_line_error(msk("jobs", "show", "0123456789ab", "--db", str(tmp_path / "jobs.db")),
                   "unknown job id '0123456789ab'")


@pytest.mark.parametrize(("argv", "names"), [
    (["serve", "--port", "70000"], "argument --port"),
    (["serve", "--loglevel", "loud"], "argument --loglevel"),
    (["worker", "--concurrency", "0"], "argument --concurrency"),
    (["coordinator", "--poll", "-1"], "argument --poll"),
    (["solve", str(ROOT / "examples" / "quick.json"), "--out", "r", "--workers", "two"],
     "argument --workers"),
    (["solve", str(ROOT / "examples" / "quick.json"), "--out", "r", "--max-iter", "0"],
     "argument --max-iter"),
    (["jobs", "list", "--status", "done"], "argument --status"),
    (["bench", "sim", "--threads", "-2"], "argument --threads"),
    (["model", "nosuch"], "argument what"),
    ([], "required: command"),
])
def test_usage_errors_are_one_line_with_status_2(argv: list[str], names: str) -> None:
    one_line_error(msk(*argv), names, "--help")


def test_a_closed_pipe_ends_quietly() -> None:
    with subprocess.Popen([MSK, "model", "info", "--json"], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, env=clean_env()) as proc:
        assert proc.stdout is not None and proc.stderr is not None
        proc.stdout.close()  # as ``| head`` does when it has read enough
        err = proc.stderr.read().decode()
        code = proc.wait(timeout=120)
    assert "Traceback" not in err and "BrokenPipe" not in err, err
    assert code in (0, 141)
