"""The job-store contract, one suite for every implementation (SQLite, PostgreSQL and
the in-memory store run the same tests): submission and claim order, atomic claims
across connections, iterations in order, progress and counts, artifacts, cancellation,
finishing, and errors that name an unknown id."""

from __future__ import annotations

import io
import json
import math
import os
import pickle
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import annotated_types
import numpy as np
import pytest
import sqlalchemy as sa
from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from pydantic import BaseModel, ValidationError
from pydantic.fields import FieldInfo

from msk_model.muscles import ACTUATORS
from msk_services.iteration import Iteration
from msk_services.jobs import (
    JobError,
    JobProgress,
    JobStateError,
    JobStatus,
    JobStore,
    UnknownArtifactError,
    UnknownJobError,
)
from msk_services.memstore import MemoryDatabase, MemoryJobStore
from msk_services.spec import (
    CONSTRAINT_RANGE,
    GROUND_LIMIT,
    Constraint,
    InitialGuess,
    ModelSpec,
    OptimizerSpec,
    ProblemSpec,
    examples,
    load_spec,
)
from msk_services.sqlstore import (
    SqlJobStore,
    alembic_config,
    artifacts,
    iterations,
    jobs,
    metadata,
    sqlite_url,
)
from msk_services.studies import store as _study_tables  # noqa: F401 (they join metadata)
from tests.postgres import Postgres

POSTGRES = Postgres(f"msk_test_{os.getpid()}")
_MEMORY: dict[Path, MemoryDatabase] = {}  # one in-memory "database" per test directory

# name -> factory(tmp_path) giving a new store on a fresh database; the factory may
# be called again with the same path for a second connection to the same database
STORES: dict[str, Callable[[Path], JobStore]] = {
    "sqlite": lambda tmp: SqlJobStore(sqlite_url(tmp / "sql.db")),
    "postgresql": lambda tmp: SqlJobStore(POSTGRES.url(tmp)),
    "memory": lambda tmp: MemoryJobStore(_MEMORY.setdefault(tmp, MemoryDatabase())),
}
# the SQL databases, for the cases beyond the protocol (artifacts, migrations)
SQL_URLS: dict[str, Callable[[Path], str]] = {
    "sqlite": lambda tmp: sqlite_url(tmp / "sql.db"),
    "postgresql": POSTGRES.url,
}


@pytest.fixture(scope="module", autouse=True)
def _drop_postgres_database() -> Iterator[None]:
    yield
    POSTGRES.drop()


@pytest.fixture(params=sorted(STORES))
def make_store(request: pytest.FixtureRequest,
               tmp_path: Path) -> Iterator[Callable[[], JobStore]]:
    factory = STORES[request.param]
    made: list[JobStore] = []

    def make() -> JobStore:
        made.append(factory(tmp_path))
        return made[-1]

    yield make
    for s in made:
        if isinstance(s, SqlJobStore):
            s.close()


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
        store.record_iteration(job_id, Iteration(iteration=k, objective=float(k)))
    store.record_iteration(other, Iteration(iteration=1, objective=-1.0))
    store.record_iteration(job_id, Iteration(iteration=3, objective=30.0))
    assert _json(store.iterations(job_id)) == _json([
        Iteration(iteration=1, objective=1.0), Iteration(iteration=2, objective=2.0),
        Iteration(iteration=3, objective=30.0)])
    assert _json(store.iterations(other)) == _json([Iteration(iteration=1, objective=-1.0)])
    with pytest.raises(JobError, match="iteration"):
        store.record_iteration(job_id, {"objective": 1.0})  # type: ignore[arg-type]


def _json(records: list[Iteration]) -> list[dict[str, Any]]:
    return [r.to_json() for r in records]


def test_a_record_comes_back_whole_with_its_numbers_exact(store: JobStore) -> None:
    job_id = store.submit(spec("a"))
    record = Iteration(iteration=1, objective=-0.31, f=0.31, decrease=1e-300,
                       step_norm=float("nan"), trust_radius=0.2, rho=-math.inf,
                       violation=0.0, projected_gradient=5e-324, gradient_s=0.5,
                       wall_s=12.0, max_iterations=5, jump_height_m=0.31,
                       liftoff_time_s=None, penalty=1.0 / 3.0, iteration_s=12.5, sim_s=11.0,
                       optimizer_s=1.5, sims=433, node_start_saving=0.25)
    store.record_iteration(job_id, record)
    (back,) = store.iterations(job_id)
    assert back.to_json() == record.to_json() and back.iterate is None
    assert math.isnan(back.step_norm) and back.rho == -math.inf


def test_progress_is_the_definition_over_the_records(store: JobStore) -> None:
    job_id, other, idle = (store.submit(spec(n)) for n in ("a", "b", "idle"))
    records = [Iteration(iteration=1, objective=-0.2, jump_height_m=0.2, iteration_s=2.0),
               Iteration(iteration=2, objective=-0.3, jump_height_m=float("nan"),
                         iteration_s=math.inf),
               Iteration(iteration=4, objective=float("nan"), jump_height_m=0.25,
                         iteration_s=4.0)]
    for r in records:
        store.record_iteration(job_id, r)
    store.record_iteration(other, Iteration(iteration=1, objective=-0.1, jump_height_m=0.1))
    got = store.progress([job_id, other, idle, "nosuchjob"])
    assert set(got) == {job_id, other}
    assert got[job_id] == JobProgress.of(records) == JobProgress(
        iterations_done=3, last_iteration=4, best_jump_height_m=0.25, mean_iteration_s=3.0,
        last_objective=None)
    assert got[other].mean_iteration_s is None and got[other].last_objective == -0.1
    assert store.progress([]) == {}


def test_counts_name_every_status(store: JobStore) -> None:
    ids = [store.submit(spec(f"j{i}")) for i in range(3)]
    store.claim_next()
    store.request_cancel(ids[2])
    assert store.counts() == {**{s.value: 0 for s in JobStatus}, "queued": 1, "running": 1,
                              "cancelled": 1}


def test_artifacts_are_bytes_kept_exactly_and_a_repeat_replaces(store: JobStore) -> None:
    job_id = store.submit(spec("a"))
    other = store.submit(spec("b"))
    blobs = {"export/grf.sto": b"time\tFy\n0.0\t745.5\n",
             "replay/time": np.arange(5.0).tobytes(), "empty": b"",
             "binary": bytes(range(256)) * 40}
    for name, data in blobs.items():
        store.put_artifact(job_id, name, data)
    store.put_artifact(other, "binary", b"other")
    assert {n: store.get_artifact(job_id, n) for n in blobs} == blobs
    assert store.artifact_names(job_id) == sorted(blobs)
    store.put_artifact(job_id, "binary", b"again")
    assert store.get_artifact(job_id, "binary") == b"again"
    assert store.get_artifact(other, "binary") == b"other"
    with pytest.raises(UnknownArtifactError, match="nosuch"):
        store.get_artifact(job_id, "nosuch")
    with pytest.raises(UnknownJobError, match="nosuchjob"):
        store.put_artifact("nosuchjob", "x", b"")
    with pytest.raises(JobError, match="bytes"):
        store.put_artifact(job_id, "array", np.zeros(3))  # type: ignore[arg-type]
    with pytest.raises(JobError, match="name"):
        store.put_artifact(job_id, "x" * 201, b"")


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
    with pytest.raises(JobStateError, match="iteration_limit"):
        store.request_cancel(job_id)
    assert store.get(job_id).status is JobStatus.ITERATION_LIMIT  # left alone
    with pytest.raises(JobError, match="terminal"):
        store.finish(job_id, JobStatus.RUNNING, "no")


def test_a_stopped_job_is_requeued_to_continue_and_others_refuse(store: JobStore) -> None:
    job_id = store.submit(spec("a"))
    with pytest.raises(JobStateError, match="queued"):
        store.requeue(job_id)
    store.claim_next()
    with pytest.raises(JobStateError, match="running"):
        store.requeue(job_id)
    store.finish(job_id, JobStatus.CANCELLED, "cancelled at iteration 3 by request")
    more = spec("a").model_copy(update={"optimizer": spec("a").optimizer.model_copy(
        update={"max_iterations": 9})})
    job = store.requeue(job_id, more)
    assert job.status is JobStatus.QUEUED and job.finished_at is None and job.result is None
    assert not job.cancel_requested and "resumed" in job.message
    assert job.problem_spec().optimizer.max_iterations == 9
    claimed = store.claim_next()
    assert claimed is not None and claimed.id == job_id
    store.finish(job_id, JobStatus.CONVERGED, "converged")
    with pytest.raises(JobStateError, match="converged"):
        store.requeue(job_id)


def test_paging_newest_first_filters_and_counts(store: JobStore) -> None:
    ids = [store.submit(spec(f"j{i}")) for i in range(5)]
    store.claim_next()
    assert [j.id for j in store.list(limit=2, offset=1, newest_first=True)] == [ids[3], ids[2]]
    assert [j.id for j in store.list(limit=2)] == ids[:2]
    assert [j.id for j in store.list(JobStatus.QUEUED, newest_first=True)] == ids[:0:-1]
    assert store.count() == 5 and store.count(JobStatus.RUNNING) == 1


def test_iterates_round_trip_bit_for_bit(store: JobStore) -> None:
    job_id = store.submit(spec("a"))
    x = np.random.default_rng(1).random(432)
    x[3] = 1.0 / 3.0
    store.record_iteration(job_id, Iteration(iteration=1, objective=-0.2, iterate=x))
    store.record_iteration(job_id, Iteration(iteration=2, objective=-0.3))
    back = store.iterate(job_id, 1)
    assert back is not None and back.dtype == np.float64 and np.array_equal(back, x)
    assert store.iterate(job_id, 2) is None and store.iterate(job_id, 7) is None
    assert [r.iteration for r in store.iterations(job_id, after=1)] == [2]


def test_a_lease_passes_on_only_when_its_holder_goes_quiet(
        make_store: Callable[[], JobStore]) -> None:
    first, second = make_store(), make_store()
    first.owner, second.owner = "coordinator-a", "coordinator-b"
    job_id = first.submit(spec("a"))
    assert first.claim_next() is not None
    assert second.claim_stale(lease_s=60.0) == []  # a's lease is fresh
    first.heartbeat(job_id)
    (taken,) = second.claim_stale(lease_s=0.0)  # a went quiet: b takes over
    assert taken.id == job_id and taken.owner == "coordinator-b"
    assert first.claim_stale(lease_s=60.0) == []  # b holds a fresh lease now
    again = second.claim_stale(lease_s=60.0)  # its own job after a restart: at once
    assert [j.id for j in again] == [job_id]


def test_unknown_ids_raise_an_error_naming_the_id(store: JobStore) -> None:
    calls: list[Callable[[], object]] = [
        lambda: store.get("nosuchjob"), lambda: store.iterations("nosuchjob"),
        lambda: store.requeue("nosuchjob"), lambda: store.heartbeat("nosuchjob"),
        lambda: store.iterate("nosuchjob", 1),
        lambda: store.request_cancel("nosuchjob"), lambda: store.cancel_requested("nosuchjob"),
        lambda: store.record_iteration("nosuchjob", Iteration(iteration=1)),
        lambda: store.finish("nosuchjob", JobStatus.FAILED, "x")]
    for call in calls:
        with pytest.raises(UnknownJobError, match="nosuchjob"):
            call()


# -- the SQL store beyond the protocol -------------------------------------------------


@pytest.fixture(params=sorted(SQL_URLS))
def sql_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    return SQL_URLS[request.param](tmp_path)


@pytest.fixture
def sql_store(sql_url: str) -> Iterator[SqlJobStore]:
    s = SqlJobStore(sql_url, owner="coordinator-1")
    yield s
    s.close()


def test_an_older_versions_array_artifacts_read_as_bytes(sql_store: SqlJobStore) -> None:
    job_id = sql_store.submit(spec("a"))
    text = "time\tFy\n0.0\t745.5\n"
    poses = np.random.default_rng(7).standard_normal((3, 10, 3))
    for name, a in (("export/grf.sto", np.frombuffer(text.encode(), dtype=np.uint8)),
                    ("replay/body_pos", poses)):
        buf = io.BytesIO()
        np.savez_compressed(buf, allow_pickle=False, array=a)  # how they were stored
        with sql_store.engine.begin() as conn:
            conn.execute(sa.insert(artifacts).values(job_id=job_id, name=name,
                                                     dtype=a.dtype.str, shape="[]",
                                                     data=buf.getvalue(), created_at=0.0))
    assert sql_store.get_artifact(job_id, "export/grf.sto").decode() == text
    back = np.load(io.BytesIO(sql_store.get_artifact(job_id, "replay/body_pos")),
                   allow_pickle=False)
    assert back.dtype == poses.dtype and np.array_equal(back, poses)


class _Boom:
    def __reduce__(self) -> tuple[object, tuple[str]]:
        return (os.system, ("false",))


def test_a_pickled_artifact_is_refused(sql_store: SqlJobStore) -> None:
    job_id = sql_store.submit(spec("a"))
    objects = io.BytesIO()
    np.savez_compressed(objects, array=np.array([_Boom()], dtype=object))
    payloads = {"npz-of-objects": objects.getvalue(), "raw-pickle": pickle.dumps(_Boom())}
    with sql_store.engine.begin() as conn:
        for name, data in payloads.items():
            conn.execute(sa.insert(artifacts).values(job_id=job_id, name=name, dtype="|O",
                                                     shape="[1]", data=data, created_at=0.0))
    for name in payloads:
        with pytest.raises(JobError, match="without pickle"):
            sql_store.get_artifact(job_id, name)


def test_the_claiming_store_is_recorded_as_owner(sql_store: SqlJobStore) -> None:
    job_id = sql_store.submit(spec("a"))
    assert sql_store.owner_of(job_id) is None
    assert sql_store.claim_next() is not None
    assert sql_store.owner_of(job_id) == "coordinator-1"


def test_iteration_fields_are_columns_and_the_rest_round_trips(sql_store: SqlJobStore) -> None:
    job_id = sql_store.submit(spec("a"))
    record = Iteration(iteration=1, max_iterations=5, objective=-0.31, jump_height_m=0.31,
                       step_norm=float("nan"), trust_radius=0.2, iteration_s=12.5,
                       sim_s=11.0, optimizer_s=1.5, sims=433, liftoff_time_s=None)
    sql_store.record_iteration(job_id, record)
    (back,) = sql_store.iterations(job_id)
    assert back.to_json() == record.to_json() and np.isnan(back.step_norm)
    with sql_store.engine.connect() as conn:
        row = conn.execute(sa.text("SELECT objective, jump_height_m, iteration_s "
                                   "FROM iterations")).one()
    assert tuple(row) == (-0.31, 0.31, 12.5)


def test_migrations_upgrade_an_empty_database_and_downgrade_to_nothing(sql_url: str) -> None:
    engine = sa.create_engine(sql_url)
    try:
        with engine.begin() as conn:
            assert sa.inspect(conn).get_table_names() == []
            command.upgrade(alembic_config(conn), "head")
            assert set(sa.inspect(conn).get_table_names()) == {
                "alembic_version", "jobs", "iterations", "artifacts", "studies",
                "study_variants"}
            # the store's tables are what the migrations build
            assert compare_metadata(MigrationContext.configure(conn), metadata) == []
            command.downgrade(alembic_config(conn), "base")
            assert sa.inspect(conn).get_table_names() == ["alembic_version"]
    finally:
        engine.dispose()


# -- a spec that is valid once is valid forever ----------------------------------------

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _bounds(field: FieldInfo) -> tuple[float | None, float | None]:
    """The least and greatest value a numeric field accepts (open bounds stepped in)."""
    low = high = None
    step_int = field.annotation is int
    for m in field.metadata:
        if isinstance(m, annotated_types.Ge):
            low = m.ge
        elif isinstance(m, annotated_types.Gt):
            low = m.gt + 1 if step_int else math.nextafter(m.gt, math.inf)
        elif isinstance(m, annotated_types.Le):
            high = m.le
        elif isinstance(m, annotated_types.Lt):
            high = m.lt - 1 if step_int else math.nextafter(m.lt, -math.inf)
    return low, high  # type: ignore[return-value]


def _at(cls: type[BaseModel], end: int) -> dict[str, Any]:
    """Every bounded number of ``cls`` at its least (end 0) or greatest (end 1) value."""
    out = {}
    for name, f in cls.model_fields.items():
        if f.annotation in (int, float):
            value = _bounds(f)[end]
            if value is not None:
                out[name] = value
    return out


def extreme_specs() -> dict[str, ProblemSpec]:
    """Every field at its least and at its greatest accepted value (two specs)."""
    out = {}
    for end, nodes_side, fill in ((0, 27, [5e-324, 0.0]), (1, 54, [1.0, 1.0 / 3.0])):
        top = _at(ProblemSpec, end)
        nodes = int(top["nodes"])
        out[("least", "greatest")[end]] = ProblemSpec(
            **top, name=("x", "Zürich • 跳躍 • قفز 🦘 " * 9)[end][:200],
            symmetric=nodes_side == 27,
            model=ModelSpec(
                **_at(ModelSpec, end), ligaments=bool(end),
                strength_scale={m: (math.nextafter(0.0, 1.0), 10.0)[end] for m in ACTUATORS},
                ground={k: (0.0, limit)[end] for k, limit in GROUND_LIMIT.items()}),
            optimizer=OptimizerSpec(**_at(OptimizerSpec, end),
                                    qp_solver=("daqp", "osqp")[end]),
            initial_guess=InitialGuess(**_at(InitialGuess, end), kind="values",
                                       values=[[fill[(i + j) % 2] for j in range(nodes_side)]
                                               for i in range(nodes)]),
            constraints=[Constraint(quantity=q, lower=r[end], upper=r[end])  # type: ignore[arg-type]
                         for q, r in CONSTRAINT_RANGE.items()])
    return out


ROUND_TRIP = {**{f"example-{p.stem}": load_spec(p) for p in sorted(EXAMPLES.glob("*.json"))
                 if not p.name.startswith("study-")},  # study-*.json: studies
              **examples(), **extreme_specs()}


@pytest.mark.parametrize("name", sorted(ROUND_TRIP))
def test_every_example_and_every_extreme_stores_and_reloads_exactly(
        store: JobStore, name: str) -> None:
    s = ROUND_TRIP[name]
    job = store.get(store.submit(s))
    assert job.status is JobStatus.QUEUED and job.error is None
    assert job.problem_spec() == s and job.spec == s.model_dump_json()
    assert ProblemSpec.model_validate_json(job.spec).model_dump_json() == job.spec
    listed = {j.id: j for j in store.list()}[job.id]
    assert listed.problem_spec() == s and listed.status is JobStatus.QUEUED


def test_the_extremes_are_the_bounds() -> None:
    least, greatest = extreme_specs()["least"], extreme_specs()["greatest"]
    assert least.nodes == 2 and greatest.nodes == 64 and greatest.n_unknowns == 64 * 54
    assert least.model.tau_rise_s == 1e-3 and greatest.optimizer.max_iterations == 100_000
    assert least.optimizer.ftol == 5e-324 and greatest.optimizer.ftol == 1.0
    for spec, end in ((least, 0), (greatest, 1)):
        bumped = spec.model_dump(mode="json")
        bumped["nodes"] = (1, 65)[end]
        with pytest.raises(ValidationError, match="nodes"):
            ProblemSpec.model_validate(bumped)


# -- delete, and rows that no longer parse -----------------------------------------------


def test_a_finished_job_is_deleted_with_its_records_and_others_stay(store: JobStore) -> None:
    done, other, waiting = (store.submit(spec(n)) for n in ("done", "other", "waiting"))
    for job_id in (done, other):
        assert store.claim_next() is not None
        store.record_iteration(job_id, Iteration(iteration=1, objective=-0.1,
                                                 iterate=np.arange(3.0)))
        store.finish(job_id, JobStatus.ITERATION_LIMIT, "iteration limit reached", {"a": 1})
    store.put_artifact(done, "excitations", b"done")
    store.put_artifact(other, "excitations", b"other")
    store.delete(done)
    with pytest.raises(UnknownJobError, match=done):
        store.get(done)
    with pytest.raises(UnknownJobError):
        store.iterations(done)
    with pytest.raises(UnknownJobError):
        store.delete(done)
    assert _json(store.iterations(other)) == _json([Iteration(iteration=1, objective=-0.1)])
    assert np.array_equal(store.iterate(other, 1), np.arange(3.0))  # type: ignore[arg-type]
    assert store.get_artifact(other, "excitations") == b"other"
    assert [j.id for j in store.list()] == [other, waiting]
    with pytest.raises(JobStateError, match="queued"):
        store.delete(waiting)
    assert store.claim_next() is not None
    with pytest.raises(JobStateError, match="running"):
        store.delete(waiting)
    assert store.get(waiting).status is JobStatus.RUNNING


def test_out_of_range_arguments_read_as_nothing(store: JobStore) -> None:
    job_id = store.submit(spec("a"))
    store.record_iteration(job_id, Iteration(iteration=1))
    assert store.iterations(job_id, after=2**63) == []
    assert [r.iteration for r in store.iterations(job_id, after=-(2**63))] == [1]
    assert store.iterate(job_id, 2**63) is None and store.iterate(job_id, -1) is None
    for odd in ("a\x00b", "x" * 40, ""):
        with pytest.raises(UnknownJobError):
            store.get(odd)


def _raw_job(sql_store: SqlJobStore, job_id: str, **values: Any) -> None:
    row = {"id": job_id, "name": job_id, "spec": spec("ok").model_dump_json(),
           "status": "queued", "created_at": 1.0, "message": "", "cancel_requested": False,
           **values}
    with sql_store.engine.begin() as conn:
        conn.execute(sa.insert(jobs).values(**row))


def test_rows_that_no_longer_parse_read_as_invalid(sql_store: SqlJobStore) -> None:
    good = sql_store.submit(spec("good"))
    nulled = json.loads(spec("old").model_dump_json())
    nulled["optimizer"]["ftol"] = None  # what Infinity became when an older version stored it
    bad = {"poison": dict(spec=json.dumps(nulled)), "paused": dict(status="paused"),
           "result": dict(status="converged", result="[1, 2"),
           "notspec": dict(status="failed", spec="{"),
           "when": dict(status="cancelled", created_at=math.inf)}
    for job_id, values in bad.items():
        _raw_job(sql_store, job_id, **values)
    jobs_read = {j.id: j for j in sql_store.list()}
    assert jobs_read[good].status is JobStatus.QUEUED
    for job_id in bad:
        job = jobs_read[job_id]
        assert job.status is JobStatus.INVALID and job.parsed_spec is None
        assert job.error is not None and "does not parse" in job.error
        assert sql_store.get(job_id).status is JobStatus.INVALID
    assert "optimizer.ftol" in jobs_read["poison"].error  # type: ignore[operator]
    assert "paused" in jobs_read["paused"].error  # type: ignore[operator]
    assert [j.id for j in sql_store.list(JobStatus.INVALID)] == list(bad)
    assert sql_store.count(JobStatus.INVALID) == len(bad)
    assert [j.id for j in sql_store.list(JobStatus.QUEUED)] == [good]  # "poison" reads invalid
    assert sql_store.counts()["invalid"] >= 1  # "paused" is counted as invalid
    # a coordinator never claims one: the poison row is marked invalid and skipped
    claimed = sql_store.claim_next()
    assert claimed is not None and claimed.id == good
    assert sql_store.claim_next() is None
    with sql_store.engine.connect() as conn:
        assert conn.execute(sa.select(jobs.c.status).where(jobs.c.id == "poison")).scalar() \
            == "invalid"
    for job_id in bad:
        with pytest.raises(JobStateError):
            sql_store.request_cancel(job_id)
        with pytest.raises(JobStateError):
            sql_store.requeue(job_id)
        sql_store.delete(job_id)
    assert [j.id for j in sql_store.list()] == [good]


def test_an_iteration_row_that_no_longer_parses_reads_as_such(sql_store: SqlJobStore) -> None:
    job_id = sql_store.submit(spec("a"))
    sql_store.record_iteration(job_id, Iteration(iteration=1, objective=-0.1))
    with sql_store.engine.begin() as conn:
        conn.execute(sa.insert(iterations).values(job_id=job_id, iteration=2, objective=-0.2,
                                                  extra="{broken"))
    first, second = sql_store.iterations(job_id)
    assert first.to_json() == Iteration(iteration=1, objective=-0.1).to_json()
    assert second.iteration == 2 and second.objective == -0.2 and second.invalid is not None
