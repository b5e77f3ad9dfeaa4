"""The job-store contract, one suite for every implementation (add PostgreSQL to
``STORES`` and it runs the same tests): submission and claim order, atomic
claims across connections, iterations in order, cancellation, finishing, and
errors that name an unknown id."""

from __future__ import annotations

import threading
from collections.abc import Callable
from pathlib import Path

import pytest

from msk_services.jobs import JobError, JobStatus, JobStore, SqliteJobStore, UnknownJobError
from msk_services.spec import ProblemSpec

# name -> factory(tmp_path) giving a new store on a fresh database; the factory may
# be called again with the same path for a second connection to the same database
STORES: dict[str, Callable[[Path], JobStore]] = {
    "sqlite": lambda tmp: SqliteJobStore(tmp / "jobs.db"),
}


@pytest.fixture(params=sorted(STORES))
def make_store(request: pytest.FixtureRequest, tmp_path: Path) -> Callable[[], JobStore]:
    factory = STORES[request.param]
    return lambda: factory(tmp_path)


@pytest.fixture
def store(make_store: Callable[[], JobStore]) -> JobStore:
    return make_store()


def spec(name: str) -> ProblemSpec:
    return ProblemSpec(name=name, nodes=2, time_limit_s=0.45)


def test_submitted_jobs_are_queued_and_keep_their_spec(store: JobStore) -> None:
    s = spec("a")
    job_id = store.submit(s)
    job = store.get(job_id)
    assert job.id == job_id and job.status is JobStatus.QUEUED and job.name == "a"
    assert job.problem_spec() == s
    assert job.started_at is None and job.finished_at is None and job.result is None
    assert not job.cancel_requested


def test_claims_come_oldest_first_and_mark_running(store: JobStore) -> None:
    ids = [store.submit(spec(f"j{i}")) for i in range(3)]
    assert [j.id for j in store.list()] == ids
    first = store.claim_next()
    assert first is not None and first.id == ids[0]
    assert first.status is JobStatus.RUNNING and first.started_at is not None
    assert store.get(ids[0]).status is JobStatus.RUNNING
    assert [j.id for j in store.list(status=JobStatus.QUEUED)] == ids[1:]
    assert [j.id for j in store.list(status=JobStatus.RUNNING)] == ids[:1]
    second = store.claim_next()
    third = store.claim_next()
    assert second is not None and third is not None
    assert (second.id, third.id) == (ids[1], ids[2])
    assert store.claim_next() is None


def test_a_claim_is_atomic_across_connections(make_store: Callable[[], JobStore]) -> None:
    a, b = make_store(), make_store()
    ids = {a.submit(spec(f"j{i}")) for i in range(24)}
    claimed: dict[str, list[str]] = {"a": [], "b": []}
    start = threading.Barrier(2)

    def drain(name: str, s: JobStore) -> None:
        start.wait()
        while (job := s.claim_next()) is not None:
            claimed[name].append(job.id)

    threads = [threading.Thread(target=drain, args=(n, s)) for n, s in (("a", a), ("b", b))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    together = claimed["a"] + claimed["b"]
    assert len(together) == len(ids) and set(together) == ids  # each job exactly once


def test_iterations_come_back_in_order_and_a_repeat_replaces(store: JobStore) -> None:
    job_id = store.submit(spec("a"))
    other = store.submit(spec("b"))
    for k in (2, 1, 3):
        store.record_iteration(job_id, {"iteration": k, "objective": float(k)})
    store.record_iteration(other, {"iteration": 1, "objective": -1.0})
    store.record_iteration(job_id, {"iteration": 3, "objective": 30.0})
    assert store.iterations(job_id) == [{"iteration": 1, "objective": 1.0},
                                        {"iteration": 2, "objective": 2.0},
                                        {"iteration": 3, "objective": 30.0}]
    assert store.iterations(other) == [{"iteration": 1, "objective": -1.0}]
    with pytest.raises(JobError, match="iteration"):
        store.record_iteration(job_id, {"objective": 1.0})


def test_cancel_flags_a_running_job_and_cancels_a_queued_one(store: JobStore) -> None:
    running = store.submit(spec("run"))
    queued = store.submit(spec("wait"))
    assert store.claim_next() is not None
    assert not store.cancel_requested(running)
    job = store.request_cancel(running)
    assert job.status is JobStatus.RUNNING and job.cancel_requested
    assert store.cancel_requested(running)
    job = store.request_cancel(queued)
    assert job.status is JobStatus.CANCELLED and job.finished_at is not None
    assert "before it started" in job.message
    assert store.claim_next() is None  # a cancelled job is never claimed


def test_finish_records_status_message_and_result(store: JobStore) -> None:
    job_id = store.submit(spec("a"))
    store.claim_next()
    job = store.finish(job_id, JobStatus.ITERATION_LIMIT, "iteration limit reached",
                       {"iterations": 2, "jump_height_m": 0.1})
    assert job.status is JobStatus.ITERATION_LIMIT and job.message == "iteration limit reached"
    assert store.get(job_id).result == {"iterations": 2, "jump_height_m": 0.1}
    assert store.get(job_id).finished_at is not None
    assert store.request_cancel(job_id).status is JobStatus.ITERATION_LIMIT  # left alone
    with pytest.raises(JobError, match="terminal"):
        store.finish(job_id, JobStatus.RUNNING, "no")


def test_unknown_ids_raise_an_error_naming_the_id(store: JobStore) -> None:
    calls: list[Callable[[], object]] = [
        lambda: store.get("nosuchjob"), lambda: store.iterations("nosuchjob"),
        lambda: store.request_cancel("nosuchjob"), lambda: store.cancel_requested("nosuchjob"),
        lambda: store.record_iteration("nosuchjob", {"iteration": 1}),
        lambda: store.finish("nosuchjob", JobStatus.FAILED, "x")]
    for call in calls:
        with pytest.raises(UnknownJobError, match="nosuchjob"):
            call()
