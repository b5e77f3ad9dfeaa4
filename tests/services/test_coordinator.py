"""The coordinator on the real model (2 control nodes, LocalEvaluator(2)): a queued job
runs to its iteration limit with every iteration recorded; a cancelled job stops within
one iteration and says so; after a crash, a new coordinator resumes the running job and
ends bit for bit where an uninterrupted run ends."""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from msk_services.coordinator import Coordinator
from msk_services.evaluators import LocalEvaluator
from msk_services.iteration import Iteration
from msk_services.jobs import JobStatus, JobStore
from msk_services.replay import load_replay, replay_json
from msk_services.results import EXPORTS
from msk_services.spec import OptimizerSpec, ProblemSpec
from msk_services.sqlstore import SqlJobStore, sqlite_url
from msk_services.sqp import SQPState

pytestmark = pytest.mark.slow  # every test runs whole jobs (tests/services/test_solution.py
# runs the solution object they rely on in the fast loop)


def tiny(max_iterations: int) -> ProblemSpec:
    return ProblemSpec(name="tiny", nodes=2, node_spacing_s=0.15, time_limit_s=0.45,
                       optimizer=OptimizerSpec(max_iterations=max_iterations))


@pytest.fixture(scope="module")
def evaluator() -> LocalEvaluator:
    return LocalEvaluator(2)


def coordinator(store: JobStore, evaluator: LocalEvaluator, root: Path) -> Coordinator:
    return Coordinator(store, lambda: evaluator, root, write_report=False)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory: pytest.TempPathFactory, evaluator: LocalEvaluator
                  ) -> tuple[SqlJobStore, str, Path]:
    root = tmp_path_factory.mktemp("whole")
    store = SqlJobStore(sqlite_url(root / "jobs.db"))
    job_id = store.submit(tiny(2))
    coord = coordinator(store, evaluator, root / "runs")
    assert coord.run_once() is True
    assert coord.run_once() is False  # nothing left
    return store, job_id, coord.run_dir(job_id)


def test_a_queued_job_runs_to_its_limit_with_every_iteration_recorded(
        uninterrupted: tuple[SqlJobStore, str, Path]) -> None:
    store, job_id, run_dir = uninterrupted
    job = store.get(job_id)
    assert job.status is JobStatus.ITERATION_LIMIT, job.message
    assert "iteration limit" in job.message
    assert job.started_at is not None and job.finished_at is not None
    its = store.iterations(job_id)
    assert [r.iteration for r in its] == [1, 2]
    assert all(r.max_iterations == 2 and np.isfinite(r.objective) for r in its)
    assert job.result is not None and job.result["iterations"] == 2
    assert job.result["objective"] == pytest.approx(its[-1].objective)
    assert SQPState.load(run_dir / "state").iteration == 2


def test_a_job_cancelled_mid_run_stops_within_one_iteration(
        tmp_path: Path, evaluator: LocalEvaluator) -> None:
    store = SqlJobStore(sqlite_url(tmp_path / "jobs.db"))
    job_id = store.submit(tiny(3))
    asked: dict[str, int] = {}

    def cancel_after_first_iteration() -> None:
        while not store.iterations(job_id):
            time.sleep(0.01)
        asked["at"] = store.iterations(job_id)[-1].iteration
        store.request_cancel(job_id)

    canceller = threading.Thread(target=cancel_after_first_iteration, daemon=True)
    canceller.start()
    assert coordinator(store, evaluator, tmp_path / "runs").run_once()
    canceller.join(timeout=5)
    job = store.get(job_id)
    assert job.status is JobStatus.CANCELLED, job.message
    stopped_at = store.iterations(job_id)[-1].iteration
    assert asked["at"] <= stopped_at <= asked["at"] + 1 < 3
    assert job.message == f"cancelled at iteration {stopped_at} by request"
    assert job.result is not None and job.result["iterations"] == stopped_at


class Crash(BaseException):
    """The coordinator process dies (nothing inside it may catch this)."""


class CrashAfterFirstIteration:
    """A store that kills its coordinator once the first iteration is recorded."""

    def __init__(self, inner: JobStore) -> None:
        self.inner = inner

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def record_iteration(self, job_id: str, record: Iteration) -> None:
        self.inner.record_iteration(job_id, record)
        raise Crash


def test_a_restarted_coordinator_resumes_the_running_job_bit_for_bit(
        tmp_path: Path, evaluator: LocalEvaluator,
        uninterrupted: tuple[SqlJobStore, str, Path]) -> None:
    store = SqlJobStore(sqlite_url(tmp_path / "jobs.db"))
    job_id = store.submit(tiny(2))
    crashing = coordinator(CrashAfterFirstIteration(store), evaluator,  # type: ignore[arg-type]
                           tmp_path / "runs")
    with pytest.raises(Crash):
        crashing.run_once()
    assert store.get(job_id).status is JobStatus.RUNNING  # as a dead coordinator leaves it
    assert [r.iteration for r in store.iterations(job_id)] == [1]

    restarted = coordinator(store, evaluator, tmp_path / "runs")
    assert restarted.recover() == 1
    job = store.get(job_id)
    assert job.status is JobStatus.ITERATION_LIMIT, job.message
    assert [r.iteration for r in store.iterations(job_id)] == [1, 2]
    resumed = SQPState.load(restarted.run_dir(job_id) / "state")
    whole = SQPState.load(uninterrupted[2] / "state")
    assert resumed.iteration == whole.iteration == 2
    assert np.array_equal(resumed.x, whole.x) and resumed.f == whole.f
    assert np.array_equal(resumed.B, whole.B)


def test_a_stopped_coordinator_leaves_its_job_running_for_the_next(
        tmp_path: Path, evaluator: LocalEvaluator) -> None:
    store = SqlJobStore(sqlite_url(tmp_path / "jobs.db"))
    job_id = store.submit(tiny(1))  # one iteration: the restart only finishes it
    first = coordinator(store, evaluator, tmp_path / "runs")

    class StopAfterFirst(CrashAfterFirstIteration):
        def record_iteration(self, job_id: str, record: Iteration) -> None:
            self.inner.record_iteration(job_id, record)
            first.stop()

    first.store = StopAfterFirst(store)  # type: ignore[assignment]
    assert first.run_once() is True
    assert store.get(job_id).status is JobStatus.RUNNING
    assert first.run_once() is False  # a stopping coordinator claims nothing
    second = coordinator(store, evaluator, tmp_path / "runs")
    assert second.recover() == 1
    job = store.get(job_id)
    assert job.status is JobStatus.ITERATION_LIMIT, job.message
    assert job.result is not None and job.result["iterations"] == 1


def test_a_finished_job_keeps_its_iterates_exports_and_replay_in_the_store(
        uninterrupted: tuple[SqlJobStore, str, Path]) -> None:
    store, job_id, run_dir = uninterrupted
    final = SQPState.load(run_dir / "state")
    x2 = store.iterate(job_id, 2)
    assert x2 is not None and np.array_equal(x2, final.x)
    names = store.artifact_names(job_id)
    for export in EXPORTS:
        stored = store.get_artifact(job_id, f"export/{export}").decode("utf-8")
        assert stored == (run_dir / export).read_text()
    arrays, meta = load_replay(lambda n: store.get_artifact(job_id, n), lambda: names)
    doc = replay_json(arrays, meta, job_id=job_id, fps=50.0)
    nframe = len(doc["time"])
    assert nframe > 5 and doc["fps"] == pytest.approx(50.0)
    assert [b["name"] for b in doc["bodies"]][:2] == ["pelvis", "hat"]
    assert np.shape(doc["frames"]["body_pos"]) == (nframe, 10, 3)
    assert np.shape(doc["muscles"]["paths"])[:2] == (nframe, 54)
    assert len(doc["series"]["excitation"]) == 27
    # the replay's pelvis height is the trajectory's q2 (paper units: metres)
    pelvis_y = np.array(doc["frames"]["body_pos"])[:, 0, 1]
    assert np.allclose(pelvis_y, doc["series"]["angles_deg"]["pelvis_ty"], atol=2e-4)
