"""Studies: the spec (grid, variants, errors naming the variant and field), the store on
SQLite and PostgreSQL (atomic creation, held variants released warm, cancel, delete),
and the pool: several jobs at once, each bit-identical to its run alone."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pydantic import ValidationError

from msk_services.evaluators import LocalEvaluator
from msk_services.iteration import Iteration
from msk_services.jobs import JobStateError, JobStatus
from msk_services.pool import CoordinatorPool, PoolSettings, claim_one_stale, slot_owner
from msk_services.spec import ProblemSpec
from msk_services.sqlstore import SqlJobStore, sqlite_url
from msk_services.studies.spec import StudySpec
from msk_services.studies.store import WAITING, StudyStore
from msk_services.studies.views import MEASURES, RESULT_FIELDS, comparison, study_view
from tests.postgres import Postgres

POSTGRES = Postgres(f"msk_study_test_{os.getpid()}")
TINY: dict[str, Any] = {"name": "tiny", "nodes": 2, "node_spacing_s": 0.15,
                        "time_limit_s": 0.45, "optimizer": {"max_iterations": 2}}


@pytest.fixture(scope="module", autouse=True)
def _drop_postgres() -> Iterator[None]:
    yield
    POSTGRES.drop()


@pytest.fixture(params=["sqlite", "postgresql"])
def store(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[SqlJobStore]:
    url = sqlite_url(tmp_path / "s.db") if request.param == "sqlite" else POSTGRES.url(tmp_path)
    s = SqlJobStore(url, owner="pool-a")
    yield s
    s.close()


def study(**fields: Any) -> StudySpec:
    return StudySpec.model_validate({"name": "rise", "base": TINY, **fields})


def _view(overrides: list[dict[str, Any]]) -> dict[str, Any]:
    spec = study(variants=overrides)
    return {"id": "s", "name": "s", "status": "finished", "parameters": spec.parameters(),
            "variants": [{"position": i, "job_id": f"j{i}", "status": "converged",
                          "overrides": o, "no_liftoff": False, "outside_subjects": [],
                          **dict.fromkeys((*MEASURES, *RESULT_FIELDS), 0.3)}
                         for i, o in enumerate(overrides)]}


def test_only_a_parameter_set_to_two_values_is_swept() -> None:
    """A measure can be drawn against a parameter only where the variants set it to two
    values or more; a one-at-a-time study sweeps nothing, and the comparison carries the
    paper's model and subjects for the per-variant plots."""
    one_at_a_time = comparison(_view([{}, {"model.strength_scale.VAS": 1.2},
                                      {"model.tau_rise_s": 0.05}]))
    assert one_at_a_time["parameters"] == ["model.strength_scale.VAS", "model.tau_rise_s"]
    assert one_at_a_time["swept"] == []
    assert one_at_a_time["rows"][0]["model.tau_rise_s"] is None  # the base spec's value
    refs = one_at_a_time["references"]
    assert set(refs) == set(MEASURES)
    assert refs["jump_height_m"]["model"] == 0.369 and refs["liftoff_time_s"]["model"] == 0.26
    mixed = comparison(_view([{"model.tau_rise_s": 0.03}, {"model.tau_rise_s": 0.05},
                              {"model.ground.mu": 0.3}, {"model.tau_rise_s": 0.05}]))
    assert mixed["swept"] == ["model.tau_rise_s"]
    bounds = [{"muscle": "GAS", "to_s": t, "upper": 0.0} for t in (0.04, 0.06)]
    listed = comparison(_view([{"excitation_bounds": [b]} for b in bounds]))
    assert listed["swept"] == ["excitation_bounds"]  # values compared as JSON


def test_a_variant_that_never_left_the_ground_is_no_point_on_a_curve() -> None:
    """Its height is eq. 10 read at the time limit, not a jump: the row says so and the
    series drawn against a parameter leave its measures out (its objective stays)."""
    view = _view([{"time_limit_s": 0.1}, {"time_limit_s": 0.45}])
    view["variants"][0]["no_liftoff"] = True
    table = comparison(view)
    assert [r["no_liftoff"] for r in table["rows"]] == [True, False]
    assert [r["outside_subjects"] for r in table["rows"]] == [[], []]
    series = table["series"]["time_limit_s"]
    assert series["jump_height_m"] == [None, 0.3] and series["liftoff_time_s"] == [None, 0.3]
    assert series["objective"] == [0.3, 0.3]


def test_a_grid_is_the_cartesian_product_first_path_slowest() -> None:
    s = study(grid={"model.tau_rise_s": [0.022, 0.04], "model.strength_scale.SOL": [1.0, 1.2]})
    variants = s.expand()
    assert [v.overrides for v in variants] == [
        {"model.tau_rise_s": 0.022, "model.strength_scale.SOL": 1.0},
        {"model.tau_rise_s": 0.022, "model.strength_scale.SOL": 1.2},
        {"model.tau_rise_s": 0.04, "model.strength_scale.SOL": 1.0},
        {"model.tau_rise_s": 0.04, "model.strength_scale.SOL": 1.2}]
    assert variants[3].spec.model.tau_rise_s == 0.04
    assert variants[3].spec.model.strength_scale == {"SOL": 1.2}
    assert variants[3].spec.nodes == 2 and variants[3].spec.name.startswith("rise [3]")
    assert s.parameters() == ["model.tau_rise_s", "model.strength_scale.SOL"]
    # a study survives its JSON, as it does in the database
    assert StudySpec.model_validate_json(s.model_dump_json()) == s


@pytest.mark.parametrize(("fields", "message"), [
    ({"variants": [{"nodes": 3}, {"model.tau_rise_s": 2.0}]},
     r"variant 1 \(model.tau_rise_s=2.0\): model.tau_rise_s: Input should be less"),
    ({"variants": [{"model.tau_rse_s": 0.03}]}, r"variant 0 .*unknown field 'tau_rse_s'"),
    ({"variants": [{"nodes": "8"}]}, r"variant 0 \(nodes=\"8\"\): nodes: Input should be"),
    ({"variants": [{"model.strength_scale.XYZ": 1.0}]}, r"variant 0 .*unknown muscle"),
    ({"grid": {"nodes": [2]}, "variants": [{}]}, "either grid or variants"),
    ({}, "either grid or variants"),
    ({"grid": {"nodes": list(range(2, 20)), "model.tau_rise_s": [0.02 + i / 1000
                                                                  for i in range(20)]}},
     "at most 256"),
])
def test_a_bad_variant_is_refused_naming_the_variant_and_field(fields: dict[str, Any],
                                                               message: str) -> None:
    with pytest.raises(ValidationError, match=message):
        study(**fields)


def test_a_study_is_stored_with_its_jobs_in_variant_order(store: SqlJobStore) -> None:
    studies = StudyStore(store)
    made = studies.create(study(variants=[{"model.tau_rise_s": t} for t in (0.03, 0.022)]))
    ids = [v.job_id for v in made.variants]
    assert [store.get(i).status for i in ids] == [JobStatus.QUEUED] * 2
    assert [store.get(i).problem_spec().model.tau_rise_s for i in ids] == [0.03, 0.022]
    assert store.claim_next() is not None and store.claim_next().id == ids[1]  # type: ignore[union-attr]
    assert studies.study_of(ids[0]) == made.id and studies.study_of("nope") is None
    assert [s.id for s in studies.list()] == [made.id] and studies.count() == 1
    view = study_view(store, studies.get(made.id))
    assert view["status"] == "running"
    assert [v["status"] for v in view["variants"]] == ["running", "running"]
    with pytest.raises(JobStateError, match="cancel it first"):
        studies.delete(made.id)
    studies.cancel(made.id)
    assert store.get(ids[0]).cancel_requested
    # VAS x1.2's optimum (docs/results.md): past the subjects' forces and acceleration
    stronger = {"sim_status": "liftoff", "jump_height_m": 0.3712, "liftoff_time_s": 0.264,
                "peak_vgrf_n": 2117.0, "peak_foreaft_n": 283.0, "liftoff_vcom_mps": 2.39,
                "peak_acom_mps2": 20.0, "back_extension_deg": 18.0}
    store.finish(ids[0], JobStatus.CANCELLED, "cancelled", result=stronger)
    store.finish(ids[1], JobStatus.CANCELLED, "cancelled")
    view = study_view(store, studies.get(made.id))
    assert view["status"] == "cancelled"
    first, second = view["variants"]
    assert first["outside_subjects"] == ["peak_vgrf_n", "peak_foreaft_n", "peak_acom_mps2"]
    assert first["outside_subjects_short"] == ["vertical force", "fore-aft force",
                                               "acceleration"]
    assert second["outside_subjects"] == second["outside_subjects_short"] == []  # no result
    studies.delete(made.id)
    assert store.count() == 0 and studies.count() == 0


def test_warm_variants_wait_for_the_base_job_and_start_from_its_iterate(
        store: SqlJobStore) -> None:
    studies = StudyStore(store)
    made = studies.create(study(variants=[{"model.tau_rise_s": 0.03}, {"nodes": 3}],
                                warm_start=True))
    assert made.base_job_id is not None
    held = [v.job_id for v in made.variants]
    assert [store.get(i).status for i in held] == [JobStatus.WAITING] * 2
    view = study_view(store, studies.get(made.id))
    assert [v["status"] for v in view["variants"]] == [WAITING, WAITING]
    assert view["status"] == "queued"
    base = store.claim_next()
    assert base is not None and base.id == made.base_job_id
    assert store.claim_next() is None  # held variants are not claimed
    assert studies.release_ready() == 0  # the base job still runs
    x = np.linspace(0.1, 0.9, 54)
    store.record_iteration(base.id, Iteration(iteration=1, iterate=x))
    store.finish(base.id, JobStatus.ITERATION_LIMIT, "done", {"jump_height_m": 0.3})
    assert studies.release_ready() == 2 and studies.release_ready() == 0
    first, second = (store.get(i).problem_spec() for i in held)
    assert store.get(held[0]).status is JobStatus.QUEUED
    assert first.initial_guess.kind == "values"
    assert np.array_equal(np.asarray(first.initial_guess.values).ravel(), x)  # bit for bit
    assert np.asarray(second.initial_guess.values).shape == (3, 27)  # resampled to 3 nodes
    assert np.array_equal(np.asarray(second.initial_guess.values)[0], x[:27])
    # a named job's iterate, at once
    named = studies.create(study(variants=[{"model.tau_fall_s": 0.25}],
                                 warm_start=base.id))
    spec = store.get(named.variants[0].job_id).problem_spec()
    assert np.array_equal(np.asarray(spec.initial_guess.values).ravel(), x)
    # a variant's own perturbation still applies on top of the iterate it starts from
    hopped = studies.create(study(variants=[{"initial_guess.perturbation": 0.05,
                                             "initial_guess.seed": 3}], warm_start=base.id))
    guess = store.get(hopped.variants[0].job_id).problem_spec().initial_guess
    assert (guess.kind, guess.perturbation, guess.seed) == ("values", 0.05, 3)
    assert np.array_equal(np.asarray(guess.values).ravel(), x)


def test_a_stale_job_is_taken_over_one_at_a_time(store: SqlJobStore) -> None:
    other = SqlJobStore(store.url, owner="pool-b")
    try:
        a, b = store.submit(ProblemSpec(**TINY)), store.submit(ProblemSpec(**TINY))
        assert other.claim_next() is not None and other.claim_next() is not None
        assert claim_one_stale(store, lease_s=60.0) is None  # their leases hold
        taken = claim_one_stale(store, lease_s=0.0)
        assert taken is not None and taken.id == a and taken.owner == "pool-a"
        assert store.owner_of(b) == "pool-b"
    finally:
        other.close()


def _iterates(store: SqlJobStore, job_id: str) -> list[bytes]:
    out = []
    for r in store.iterations(job_id):
        x = store.iterate(job_id, r.iteration)
        assert x is not None
        out.append(x.tobytes())
    return out


def _run_pool(store: SqlJobStore, runs: Path, slots: int, threads: int,
              until: Any) -> None:
    pool = CoordinatorPool(
        lambda k: store if k == 0 else SqlJobStore(store.url, owner=slot_owner(store.owner, k)),
        lambda k: LocalEvaluator(threads), runs, PoolSettings(max_running=slots),
        write_report=False, before_claim=StudyStore(store).release_ready)
    try:
        pool.serve_forever(0.05, until=until)
    finally:
        pool.close()


@pytest.mark.slow
def test_variants_run_at_once_are_bit_identical_to_each_run_alone(tmp_path: Path) -> None:
    store = SqlJobStore(sqlite_url(tmp_path / "s.db"), owner="pool")
    studies = StudyStore(store)
    spec = study(variants=[{"model.tau_rise_s": t} for t in (0.022, 0.04, 0.06)])
    together = studies.create(spec)

    def done() -> bool:
        return store.count(JobStatus.QUEUED) + store.count(JobStatus.RUNNING) == 0

    _run_pool(store, tmp_path / "r1", 3, 1, done)
    jobs = [store.get(v.job_id) for v in together.variants]
    # the three ran at once: each started before any finished
    assert max(j.started_at or 0 for j in jobs) < min(j.finished_at or 0 for j in jobs)
    alone = {}
    for v in reversed(spec.expand()):  # another order, one at a time, on 2 threads
        job_id = store.submit(v.spec)
        _run_pool(store, tmp_path / "r2", 1, 2, done)
        alone[v.index] = job_id
    for v in together.variants:
        assert store.get(v.job_id).status is JobStatus.ITERATION_LIMIT
        assert _iterates(store, v.job_id) == _iterates(store, alone[v.position])
        assert len(_iterates(store, v.job_id)) == 2
    view = study_view(store, studies.get(together.id))
    assert view["status"] == "finished"
    table = comparison(view)
    assert table["series"]["model.tau_rise_s"]["x"] == [0.022, 0.04, 0.06]
    assert all(h is not None for h in table["series"]["model.tau_rise_s"]["jump_height_m"])
    store.close()


@pytest.mark.slow
def test_variants_that_differ_only_in_their_start_each_start_from_their_own(
        tmp_path: Path) -> None:
    """Variants of one model (one ``spec.key()``) share the process's JumpProblem; each
    still starts from its own guess, and its iterates are those of a run alone in a
    process that never built the problem before."""
    from msk_services import evaluators

    store = SqlJobStore(sqlite_url(tmp_path / "s.db"), owner="pool")
    spec = StudySpec.model_validate({"name": "starts",
                                     "base": {**TINY, "initial_guess": {"kind": "constant"}},
                                     "grid": {"initial_guess.value": [0.3, 0.8]}})
    assert len({v.spec.key() for v in spec.expand()}) == 1
    evaluators.problem_for(spec.base)  # the process has built the model for another start
    together = StudyStore(store).create(spec)

    def done() -> bool:
        return store.count(JobStatus.QUEUED) + store.count(JobStatus.RUNNING) == 0

    _run_pool(store, tmp_path / "r1", 2, 1, done)
    runs = [_iterates(store, v.job_id) for v in together.variants]
    assert len(runs[0]) == 2 and runs[0][0] != runs[1][0]
    for v, run in zip(spec.expand(), runs, strict=True):
        evaluators._PROBLEMS.clear()  # as in a fresh process
        job_id = store.submit(v.spec)
        _run_pool(store, tmp_path / "r2", 1, 1, done)
        assert _iterates(store, job_id) == run
    store.close()
