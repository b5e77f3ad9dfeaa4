"""The README's Python API example, run as written: extracted from README.md and
executed on the quick problem (one SQP iteration), first on this machine's threads, then
on a real Redis with real Celery worker processes, which must give the same iterate."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from msk_services.results import read_storage
from tests.worker.harness import Cluster, require_broker

ROOT = Path(__file__).resolve().parents[2]


def readme_blocks() -> list[str]:
    """The ```python blocks of README.md's "Python API" section, in order."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index("\n## Python API\n"):]
    section = section[:section.index("\n## ", 1)]
    return re.findall(r"```python\n(.*?)```", section, re.S)


@pytest.fixture(scope="module")
def local_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], Path, str]:
    """The first block's namespace, the folder it ran in and what it printed."""
    import contextlib
    import io
    import os

    blocks = readme_blocks()
    assert len(blocks) == 2, "the section shows a local and a broker example"
    where = tmp_path_factory.mktemp("readme")
    (where / "examples").symlink_to(ROOT / "examples")
    ns: dict[str, Any] = {"__name__": "readme"}
    out = io.StringIO()
    cwd = Path.cwd()
    os.chdir(where)
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(blocks[0], "README.md (local)", "exec"), ns)
    finally:
        os.chdir(cwd)
    return ns, where, out.getvalue()


def test_the_local_example_solves_and_reports_progress(
        local_run: tuple[dict[str, Any], Path, str]) -> None:
    ns, _, printed = local_run
    sol = ns["sol"]
    assert sol.iterations == 1 and sol.status in ("iteration_limit", "converged")
    assert re.search(r"^iteration 1: jump \d+\.\d cm", printed, re.M), printed
    assert f"{100 * sol.jump_height_m:.1f} cm" in printed
    assert 0.0 < sol.jump_height_m < 1.0


def test_the_dataframe_is_the_trajectory_csv(
        local_run: tuple[dict[str, Any], Path, str]) -> None:
    ns, where, _ = local_run
    df = ns["df"]
    assert isinstance(df, pd.DataFrame)
    written = pd.read_csv(where / "runs" / "notebook" / "trajectory.csv")
    assert list(df.columns) == list(written.columns)
    assert np.allclose(df.to_numpy(), written.to_numpy(), rtol=1e-8, atol=1e-9)
    metrics = ns["sol"].metrics
    grf_y = df["grf_r_y"] + df["grf_l_y"]
    assert float(grf_y.max()) == pytest.approx(metrics["peak_vgrf_n"], rel=1e-9)


def test_the_figures_are_matplotlib_figures_that_keep_the_peaks(
        local_run: tuple[dict[str, Any], Path, str]) -> None:
    from matplotlib.figure import Figure

    ns, where, _ = local_run
    figs, metrics = ns["figs"], ns["sol"].metrics
    assert {"sticks", "fig9", "fig10", "fig11", "fig12", "fig15", "history"} <= set(figs)
    assert all(isinstance(f, Figure) for f in figs.values())
    vertical = figs["fig10"].axes[0].lines[0].get_ydata()
    fore_aft = figs["fig10"].axes[1].lines[0].get_ydata()
    acc = figs["fig11"].axes[0].lines[0].get_ydata()
    assert float(np.max(vertical)) == pytest.approx(metrics["peak_vgrf_n"], rel=0.005)
    assert float(np.max(np.abs(fore_aft))) == pytest.approx(metrics["peak_foreaft_n"],
                                                            rel=0.005)
    assert float(np.max(acc)) == pytest.approx(metrics["peak_acom_mps2"], rel=0.005)
    assert (where / "fig10.png").read_bytes()[:4] == b"\x89PNG"


def test_the_files_are_written(local_run: tuple[dict[str, Any], Path, str]) -> None:
    _, where, _ = local_run
    run = where / "runs" / "notebook"
    for name in ("result.json", "coordinates.mot", "activations.sto", "forces.sto",
                 "grf.sto", "trajectory.csv", "excitations.csv", "report.html"):
        assert (run / name).stat().st_size > 0, name
    header, labels, values = read_storage(run / "coordinates.mot")
    assert header["inDegrees"] == "yes" and labels[0] == "time" and values.shape[1] == 24
    model = ET.parse(run / "model.osim").getroot()
    assert model.tag == "OpenSimDocument"
    assert len(model.findall(".//Thelen2003Muscle")) == 54


def test_the_broker_example_gives_the_local_iterate(
        local_run: tuple[dict[str, Any], Path, str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Two real worker processes on the real Redis, on a queue and key namespace of
    their own (set, as a user would, through MSK_QUEUE and MSK_NAMESPACE)."""
    require_broker()
    ns = dict(local_run[0])
    block = readme_blocks()[1]
    cluster = Cluster(2)
    try:
        settings = cluster.settings
        block = block.replace("redis://127.0.0.1:6379/0", settings.broker_url)
        monkeypatch.setenv("MSK_QUEUE", settings.queue)
        monkeypatch.setenv("MSK_NAMESPACE", settings.namespace or "")
        exec(compile(block, "README.md (broker)", "exec"), ns)
    finally:
        cluster.close()
    local, remote = local_run[0]["sol"], ns["sol"]
    assert remote.iterations == 1 and remote is not local
    assert np.array_equal(remote.raw.x, local.raw.x) and remote.raw.f == local.raw.f
