"""Plots that keep their peaks (issue 14, docs/decisions/0033): every thinned series keeps
each bucket's extremes, so the peaks the result reports (vertical and fore-aft ground
force, centre-of-mass acceleration) are the peaks plotted, in the API's trajectory and in
the report's figures; on the committed paper solution, replayed."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient

from msk_api.app import create_app
from msk_api.settings import ApiSettings
from msk_model.io import read_excitations
from msk_model.objective import liftoff_time
from msk_model.simulate import Trajectory, simulate
from msk_services.jobs import JobStatus
from msk_services.problem import JumpProblem
from msk_services.replay import build_replay, replay_json, store_replay
from msk_services.results import jump_metrics, keep_extremes
from msk_services.results.figures import paper_figures
from msk_services.spec import ProblemSpec, load_spec
from msk_services.sqlstore import SqlJobStore, sqlite_url

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PEAKS = ("peak_vgrf_n", "peak_foreaft_n", "peak_acom_mps2")


@pytest.fixture(scope="module")
def jump() -> tuple[JumpProblem, Trajectory, dict[str, Any]]:
    """The paper's optimum, recorded every millisecond as a solve records its result."""
    problem = JumpProblem(load_spec(EXAMPLES / "paper-squat-jump.json"))
    exc = read_excitations(EXAMPLES / "paper-solution.csv", problem.model)
    traj = simulate(problem.model, exc, problem.equilibrium_state, t_end=0.6, record_every=5)
    return problem, traj, jump_metrics(problem.model, traj, problem.standing_height)


def _peaks(vertical: Any, fore_aft: Any, acc: Any) -> dict[str, float]:
    return {"peak_vgrf_n": float(np.max(vertical)),
            "peak_foreaft_n": float(np.max(np.abs(fore_aft))),
            "peak_acom_mps2": float(np.max(acc))}


def _assert_within(plotted: dict[str, float], metrics: dict[str, Any]) -> None:
    for key in PEAKS:
        assert plotted[key] == pytest.approx(metrics[key], rel=0.005), key


def test_every_bucket_keeps_its_minimum_and_maximum() -> None:
    rng = np.random.default_rng(7)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 900))
    y = np.cumsum(rng.normal(size=(900, 3)), axis=0)
    y[455, 1] = 1e3  # a one-frame spike that every-k-th picking misses
    idx = keep_extremes(t, y, bucket_s=0.01)
    assert np.all(np.diff(idx) > 0) and idx[0] == 0 and idx[-1] == 899 and 455 in idx
    assert idx.size < 0.6 * t.size
    edges = np.flatnonzero(np.r_[True, np.diff(np.floor((t - t[0]) / 0.01 + 1e-9)) != 0])
    for s, e in zip(edges, np.r_[edges[1:], t.size - 1], strict=True):
        kept = idx[(idx >= s) & (idx <= e)]
        assert np.array_equal(y[kept].max(axis=0), y[s:e + 1].max(axis=0))
        assert np.array_equal(y[kept].min(axis=0), y[s:e + 1].min(axis=0))
    picked = np.arange(0, 900, 10)
    assert y[picked, 1].max() < 100.0  # what the old resampling served


def test_a_monotone_series_keeps_one_frame_per_bucket() -> None:
    t = np.linspace(0.0, 1.0, 1001)
    idx = keep_extremes(t, [t**2, -t], bucket_s=0.1)
    assert idx.tolist() == list(range(0, 1001, 100))
    with pytest.raises(ValueError, match="bucket_s"):
        keep_extremes(t, [t], bucket_s=0.0)


# picking every k-th frame of the stored replay misses the fore-aft peak by 6 % at 50 fps
# and by 40 % at 10 fps (measured on this jump)
@pytest.mark.parametrize("fps", [100.0, 50.0, 10.0])
def test_the_trajectory_document_plots_the_results_peaks(
        jump: tuple[JumpProblem, Trajectory, dict[str, Any]], fps: float) -> None:
    problem, traj, metrics = jump
    arrays, meta = build_replay(problem.model, traj, problem.standing_height)
    doc = replay_json(arrays, meta, job_id="paper", fps=fps)
    s = doc["series"]
    _assert_within(_peaks(s["grf"]["vertical_n"], s["grf"]["fore_aft_n"],
                          s["com"]["acceleration_m_s2"]), metrics)
    assert doc["fps"] == pytest.approx(fps)
    assert len(doc["time"]) < 0.7 * len(arrays["time"])  # it does thin
    assert np.all(np.diff(doc["time"]) > 0)


def test_the_reports_figures_plot_the_results_peaks(
        jump: tuple[JumpProblem, Trajectory, dict[str, Any]]) -> None:
    problem, traj, metrics = jump
    nodes = problem.node_times
    figs = paper_figures(problem.model, traj, liftoff_time(traj), problem.standing_height,
                         nodes, np.zeros((nodes.size, problem.model.nmuscle)))
    vertical, fore_aft = (figs["fig10"].axes[i].lines[0].get_ydata() for i in (0, 1))
    acc = figs["fig11"].axes[0].lines[0].get_ydata()
    _assert_within(_peaks(vertical, fore_aft, acc), metrics)
    ticks = [ln for ln in figs["fig10"].axes[1].lines
             if ln.get_label() == "a spring leaves or slides"]  # the corners, explained
    assert len(ticks) == 1 and len(ticks[0].get_xdata()) >= 4


@pytest.fixture(scope="module")
def served(jump: tuple[JumpProblem, Trajectory, dict[str, Any]],
           tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[TestClient, str]]:
    """A real SQLite store holding a finished job whose replay is the paper's optimum,
    stored as the coordinator stores it, and the API over it."""
    problem, traj, metrics = jump
    root: Path = tmp_path_factory.mktemp("peaks-api")
    store = SqlJobStore(sqlite_url(root / "msk.db"))
    job_id = store.submit(ProblemSpec(name="paper-replay"))
    assert store.claim_next() is not None
    arrays, meta = build_replay(problem.model, traj, problem.standing_height)
    store_replay(lambda n, a: store.put_artifact(job_id, n, a), arrays, meta)
    store.finish(job_id, JobStatus.CONVERGED, "replayed", result=metrics)
    with TestClient(create_app(ApiSettings(data_dir=root), store),
                    base_url="http://127.0.0.1") as client:
        yield client, job_id


def test_the_trajectory_endpoint_plots_the_results_peaks(
        served: tuple[TestClient, str]) -> None:
    client, job_id = served
    result = client.get(f"/jobs/{job_id}/result").json()["summary"]
    doc = client.get(f"/jobs/{job_id}/trajectory", params={"fps": 100}).json()
    s = doc["series"]
    _assert_within(_peaks(s["grf"]["vertical_n"], s["grf"]["fore_aft_n"],
                          s["com"]["acceleration_m_s2"]), result)
    n = len(doc["time"])
    assert np.shape(doc["frames"]["body_pos"]) == (n, 10, 3)
    assert all(len(v) == n for v in s["angles_deg"].values())
