"""The solve's progress: a bar no wider than 80 columns on a terminal, one line per
iteration on a pipe or on a terminal that reports 0 columns.

The fast tests drive :class:`msk_cli.progress.SolveProgress` with the solver's own
``Progress`` records on real pseudo-terminals and pipes; the slow ones run ``msk solve``
as a user would."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest

from msk_cli.progress import MAX_COLUMNS, SolveProgress
from msk_services.iteration import Iteration as Progress
from tests.cli.terminal import (
    displayed_lines,
    msk,
    msk_on_terminal,
    open_terminal,
    read_all,
    text_stream,
)
from tests.cli.test_tables import over_rounded

LINE = re.compile(r"^tiny-problem (\d+)/3: obj 0\.\d{4} m, jump \d+\.\d cm, step \S+, "
                  r"radius \S+, \d+\.\d s/it$")
TINY = {"name": "tiny", "nodes": 2, "node_spacing_s": 0.1, "time_limit_s": 0.25,
        "model": {"timestep_s": 0.0005}, "optimizer": {"max_iterations": 2}}


def records(n: int) -> list[Progress]:
    return [Progress(iteration=i, max_iterations=n, objective=0.1 + 0.01 * i,
                     jump_height_m=0.11 + 0.01 * i, step_norm=0.2 / i, trust_radius=0.4,
                     iteration_s=12.25, sim_s=11.5, optimizer_s=0.75, sims=166,
                     liftoff_time_s=0.27) for i in range(1, n + 1)]


def show_on_terminal(columns: int, name: str = "tiny-problem-with-a-long-name") -> str:
    master, slave = open_terminal(columns)
    stream = text_stream(slave)
    progress = SolveProgress(name, 3, stream=stream)
    for p in records(3):
        progress.update(p)
    progress.close()
    stream.close()
    try:
        return read_all(master, timeout_s=10)
    finally:
        os.close(master)


@pytest.mark.parametrize("columns", [80, 200, 60])
def test_the_bar_fits_the_terminal_and_80_columns(columns: int) -> None:
    shown = displayed_lines(show_on_terminal(columns))
    assert shown and max(len(s) for s in shown) <= min(columns, MAX_COLUMNS)
    last = shown[-1]
    assert last.startswith("tiny-problem: 3/3 |")
    # a narrower terminal cuts the end off; 80 columns show it whole
    assert ("obj 0.1300 m, jump 14.0 cm" if columns >= 80 else "obj 0.1300 m") in last


def test_a_terminal_of_0_columns_gets_one_line_per_iteration() -> None:
    lines = [s for s in show_on_terminal(0).splitlines() if s.strip()]
    assert [int(LINE.match(s).group(1)) for s in lines if LINE.match(s)] == [1, 2, 3]
    assert len(lines) == 3 and all(len(s) <= MAX_COLUMNS for s in lines)


def test_a_pipe_gets_one_line_per_iteration() -> None:
    read_fd, write_fd = os.pipe()
    stream = text_stream(write_fd)
    progress = SolveProgress("tiny-problem", 3, stream=stream)
    assert not progress.bar
    for p in records(3):
        progress.update(p)
    progress.close()
    stream.close()
    with open(read_fd, encoding="utf-8") as r:
        lines = r.read().splitlines()
    assert [int(LINE.match(s).group(1)) for s in lines] == [1, 2, 3]


def test_quiet_shows_nothing() -> None:
    master, slave = open_terminal(80)
    stream = text_stream(slave)
    progress = SolveProgress("tiny", 3, quiet=True, stream=stream)
    for p in records(3):
        progress.update(p)
    progress.close()
    stream.write("end\n")
    stream.close()
    try:
        assert read_all(master, timeout_s=10).strip() == "end"
    finally:
        os.close(master)


@pytest.fixture(scope="module")
def tiny_spec(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("spec") / "tiny.json"
    path.write_text(json.dumps(TINY))
    return path


@pytest.mark.slow
def test_msk_solve_draws_its_bar_within_80_columns(tiny_spec: Path, tmp_path: Path) -> None:
    code, out, screen = msk_on_terminal(
        ["solve", str(tiny_spec), "--out", str(tmp_path / "run"), "--workers", "2",
         "--json"], columns=120)
    assert code == 0, screen
    assert json.loads(out)["iterations"] == 2
    shown = displayed_lines(screen)
    assert max(len(s) for s in shown) <= MAX_COLUMNS
    assert any(s.startswith("tiny: 2/2 |") and "obj 0." in s for s in shown), shown


@pytest.mark.slow
def test_msk_solve_prints_a_line_per_iteration_without_a_terminal(
        tiny_spec: Path, tmp_path: Path) -> None:
    run = msk("solve", str(tiny_spec), "--out", str(tmp_path / "run"), "--workers", "2",
              timeout_s=300)
    assert run.returncode == 0, run.stderr
    lines = run.stderr.splitlines()
    assert [ln.split(":")[0] for ln in lines[:2]] == ["tiny 1/2", "tiny 2/2"], run.stderr
    # this tiny problem is still on the ground at its 0.25 s limit, and is told so
    assert lines[2].startswith("msk: No lift-off") and "time_limit_s" in " ".join(lines[2:])
    assert all(len(ln) <= MAX_COLUMNS for ln in lines)
    # without --json: a table, every number rounded
    assert "jump_height (m)" in run.stdout
    assert over_rounded(run.stdout) == [], run.stdout
