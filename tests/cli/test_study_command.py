"""``msk study``: a warm-started 2-variant study solved from the command line writes one
folder per variant (and the base job's), comparison.csv and comparison.png; run again on
the same directory it finds the study done; a bad variant is a one-line error naming
the variant and the field. The shipped rise-time, GAS-onset and starts studies validate."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from msk_cli.main import main
from msk_cli.study_figure import panels, variant_label
from msk_cli.study_run import load_study, write_comparison
from msk_services.evaluators import SerialEvaluator
from msk_services.oracle import JumpOracle
from msk_services.spec import load_spec
from msk_services.sqlstore import SqlJobStore, sqlite_url
from msk_services.studies.store import StudyStore

ROOT = Path(__file__).resolve().parents[2]
TINY = {"name": "tiny", "nodes": 2, "node_spacing_s": 0.15, "time_limit_s": 0.45,
        "optimizer": {"max_iterations": 1}}


def test_the_rise_time_example_is_the_papers_problem_at_four_rise_times() -> None:
    """The base is the paper's spec started from its committed optimum
    (examples/paper-solution.csv, the right side), so the base job converges at once and
    every variant starts from the paper's solution."""
    study = load_study(ROOT / "examples" / "study-activation-rise.json")
    paper = load_spec(ROOT / "examples" / "paper-squat-jump.json")
    assert study.base.model_copy(update={"initial_guess": paper.initial_guess}) == paper
    with open(ROOT / "examples" / "paper-solution.csv") as f:
        rows = list(csv.DictReader(f))
    right = [c for c in rows[0] if c.endswith("_r")]
    assert study.base.initial_guess.kind == "values"
    assert study.base.initial_guess.values == [[float(r[c]) for c in right] for r in rows]
    assert [v.spec.model.tau_rise_s for v in study.expand()] == [0.022, 0.030, 0.040, 0.050]
    assert study.warm_start is True


def test_the_gas_onset_example_bounds_gas_from_the_start(tmp_path: Path) -> None:
    """Same base as the rise study; each variant keeps GAS at 0 up to a later node, and
    its bounds reach the comparison table as JSON."""
    study = load_study(ROOT / "examples" / "study-gas-onset.json")
    rise = load_study(ROOT / "examples" / "study-activation-rise.json")
    assert study.base == rise.base and study.warm_start is True
    gas = 7  # Table III order
    for variant, last in zip(study.expand(), (3, 4, 5), strict=True):
        ub = variant.spec.bounds()[1].reshape(16, 27)
        assert [int(k) for k in (ub[:, gas] == 0).nonzero()[0]] == list(range(last + 1))
        assert np.count_nonzero(ub < 1) == last + 1
    write_comparison(tmp_path, {"name": "gas", "parameters": ["excitation_bounds"],
                                "swept": [], "series": {}, "rows": [
        {"position": 0, "excitation_bounds": study.overrides()[0]["excitation_bounds"],
         "jump_height_m": 0.35, "liftoff_time_s": 0.26}]})
    with open(tmp_path / "comparison.csv") as f:
        cell = next(csv.DictReader(f))["excitation_bounds"]
    assert json.loads(cell) == [{"muscle": "GAS", "from_s": 0.0, "to_s": 0.06, "upper": 0.0}]


def test_the_figure_draws_a_measure_only_against_a_swept_parameter() -> None:
    """Every study gets the per-variant row (jump and lift-off of each variant beside the
    paper); only a swept parameter adds a row of measures against it."""
    assert panels({"swept": []}) == [("variants", "jump_height_m"),
                                     ("variants", "liftoff_time_s")]
    assert panels({"swept": ["model.tau_rise_s"]})[2:] == [
        ("model.tau_rise_s", "jump_height_m"), ("model.tau_rise_s", "liftoff_time_s")]
    params = ["model.strength_scale.VAS", "excitation_bounds"]
    assert variant_label({"position": 0, "model.strength_scale.VAS": None,
                          "excitation_bounds": None}, params) == "0: base spec"
    bounds = [{"muscle": "GAS", "from_s": 0.0, "to_s": 0.06, "upper": 0.0}]
    label = variant_label({"position": 3, "model.strength_scale.VAS": 1.2,
                           "excitation_bounds": bounds}, params)
    assert label.startswith("3: model.strength_scale.VAS=1.2, excitation_bounds=[{")
    assert len(label) <= len("3: model.strength_scale.VAS=1.2, excitation_bounds=") + 40
    assert label.endswith("…")  # a long value is cut, not the figure


def test_a_study_without_results_still_gets_its_figure(tmp_path: Path) -> None:
    """A study cancelled before any variant finished has no measure to draw: the figure
    says "no result" for each variant, beside the paper's references, and lays out
    without a warning (a label once sat outside the scale and collapsed the layout)."""
    import warnings

    rows = [{"position": i, "job_id": str(i), "status": "cancelled", "model.tau_rise_s": t,
             "jump_height_m": None, "liftoff_time_s": None} for i, t in enumerate((0.03, 0.05))]
    table = {"name": "cancelled", "parameters": ["model.tau_rise_s"],
             "swept": ["model.tau_rise_s"], "rows": rows, "series": {"model.tau_rise_s": {
                 "x": [0.03, 0.05], "jump_height_m": [None, None],
                 "liftoff_time_s": [None, None]}}}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        write_comparison(tmp_path, table)
    assert (tmp_path / "comparison.png").stat().st_size > 10_000


def test_the_what_if_example_changes_one_thing_per_variant_from_the_papers_problem() -> None:
    """The paper's spec from its default guess, 20 iterations per variant: the base, then
    a strength, a curve, an activation, the forefoot, the ground, eq. 11's weight, the
    ligaments and the step, each alone."""
    study = load_study(ROOT / "examples" / "study-what-ifs.json")
    paper = load_spec(ROOT / "examples" / "paper-squat-jump.json")
    assert study.base.optimizer.max_iterations == 20
    assert study.base.model_copy(update={"optimizer": paper.optimizer}) == paper
    assert study.warm_start is False
    overrides = study.overrides()
    assert overrides[0] == {} and len(overrides) == 13
    def topic(path: str) -> str:  # model.strength_scale.SOL -> strength, model.mtp_* -> mtp
        return path.removeprefix("model.").split("_")[0].split(".")[0]

    assert all(len({topic(p) for p in o}) == 1 for o in overrides[1:])


def test_the_starts_example_is_the_papers_problem_from_four_starts() -> None:
    """The base is the paper's spec as shipped; the variants change only the extensor
    ramp's level, so they share one model and each starts from its own guess."""
    study = load_study(ROOT / "examples" / "study-starts.json")
    assert study.base == load_spec(ROOT / "examples" / "paper-squat-jump.json")
    assert study.warm_start is False
    variants = study.expand()
    assert [v.spec.initial_guess.value for v in variants] == [0.45, 0.6, 0.8, 1.0]
    assert all(v.spec.initial_guess.kind == "extensor_ramp" for v in variants)
    assert len({v.spec.key() for v in variants}) == 1
    starts = [JumpOracle(v.spec, SerialEvaluator()).initial_guess() for v in variants]
    vas = 9  # Table III order: the extensors ramp to the level by the third node
    assert [x.reshape(16, 27)[2, vas] for x in starts] == [0.45, 0.6, 0.8, 1.0]


def test_a_bad_variant_is_one_line_naming_it(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"name": "x", "base": TINY,
                                "variants": [{"nodes": 3}, {"model.tau_fall_s": -1}]}))
    assert main(["study", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "variant 1 (model.tau_fall_s=-1): model.tau_fall_s" in err


@pytest.mark.slow
def test_a_variant_that_never_left_the_ground_is_named_in_the_comparison(
        tmp_path: Path) -> None:
    """A time limit before lift-off, solved for real: the comparison flags the variant
    and its figure says "no lift-off" where the variant's bar would be."""
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"name": "grounded", "base": {**TINY, "optimizer": {
        "max_iterations": 1}}, "variants": [{}, {"time_limit_s": 0.1}]}))
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "1",
                 "--max-running", "2", "--quiet"]) == 0
    with open(out / "comparison.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["no_liftoff"] for r in rows] == ["False", "True"]
    grounded = json.loads((out / "01-time_limit_s=0.1" / "result.json").read_text())
    assert grounded["sim_status"] == "t_end" and grounded["liftoff_time_s"] is None
    assert (out / "comparison.png").stat().st_size > 10_000


@pytest.mark.slow
def test_a_study_from_the_command_line(tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"name": "cli-rise", "base": TINY, "warm_start": True,
                                "grid": {"model.tau_rise_s": [0.022, 0.05]}}))
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "1",
                 "--max-running", "2", "--quiet"]) == 0
    folders = sorted(p.name for p in out.iterdir() if p.is_dir() and p.name != "runs")
    assert folders == ["00-model.tau_rise_s=0.022", "01-model.tau_rise_s=0.05", "base"]
    for name in folders:
        assert json.loads((out / name / "result.json").read_text())["iterations"] == 1
    with open(out / "comparison.csv") as f:
        rows = list(csv.DictReader(f))
    assert [float(r["model.tau_rise_s"]) for r in rows] == [0.022, 0.05]
    assert all(0.0 < float(r["jump_height_m"]) < 1.0 for r in rows)
    assert (out / "comparison.png").stat().st_size > 10_000
    # warm: each variant started from the base job's solution
    spec = json.loads((out / folders[1] / "spec.json").read_text())
    assert spec["initial_guess"]["kind"] == "values"
    assert main(["study", str(path), "--out", str(out), "--quiet"]) == 0  # done already
    store = SqlJobStore(sqlite_url(out / "study.db"))
    assert StudyStore(store).count() == 1 and store.count() == 3  # nothing solved again
    store.close()
