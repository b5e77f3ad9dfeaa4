"""Problem specs: defaults are the paper's, JSON round trips, errors name the field."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from pydantic import ValidationError

from msk_services.spec import ProblemSpec, SpecError, examples, load_spec

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_defaults_are_the_papers_problem() -> None:
    s = ProblemSpec()
    assert s.nodes == 16 and s.symmetric and s.n_unknowns == 432
    assert s.penalty_weight == 0.001
    assert s.model.tau_rise_s == 0.022 and s.model.tau_fall_s == 0.2
    assert ProblemSpec(symmetric=False).n_unknowns == 864


def test_json_round_trip_is_exact() -> None:
    s = ProblemSpec(nodes=10, model={"strength_scale": {"VAS": 1.1}, "tau_rise_s": 0.04},
                    constraints=[{"quantity": "liftoff_time_s", "lower": 0.25}])
    again = ProblemSpec.model_validate_json(s.model_dump_json())
    assert again == s and again.key() == s.key()


def test_the_examples_are_valid() -> None:
    paper = load_spec(EXAMPLES / "paper-squat-jump.json")
    assert paper == ProblemSpec()
    quick = load_spec(EXAMPLES / "quick.json")
    assert quick.optimizer.max_iterations <= 3
    assert examples() == {"paper-squat-jump": paper, "quick": quick}  # what the API offers


@pytest.mark.parametrize(("patch", "field"), [
    ({"nodes": 1}, "nodes"),
    ({"nodes": "many"}, "nodes"),
    ({"bogus": 1}, "bogus"),
    ({"model": {"tau_rise_s": -0.01}}, "model.tau_rise_s"),
    ({"model": {"strength_scale": {"BICEPS": 1.0}}}, "model.strength_scale"),
    ({"model": {"strength_scale": {"VAS": 0.0}}}, "model.strength_scale"),
    ({"model": {"ground": {"stiffness": 1.0}}}, "model.ground"),
    ({"optimizer": {"fd_step": 0.5}}, "optimizer.fd_step"),
    ({"optimizer": {"max_iterations": 0}}, "optimizer.max_iterations"),
    ({"initial_guess": {"kind": "values"}}, "initial_guess"),
    ({"constraints": [{"quantity": "peak_vgrf_n"}]}, "constraints.0"),
    ({"time_limit_s": 100}, "time_limit_s"),
])
def test_bad_specs_are_refused_naming_the_field(tmp_path: Path, patch: dict[str, object],
                                                field: str) -> None:
    with pytest.raises(ValidationError) as err:
        ProblemSpec.model_validate(patch)
    locs = [".".join(str(p) for p in e["loc"]) for e in err.value.errors()]
    assert any(loc.startswith(field) for loc in locs), locs
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(patch))
    with pytest.raises(SpecError, match=field.split(".")[0]):
        load_spec(path)


def test_initial_values_must_fit_the_node_grid() -> None:
    with pytest.raises(ValidationError, match="shape"):
        ProblemSpec(nodes=4, initial_guess={"kind": "values", "values": [[0.1] * 27] * 3})


def test_a_missing_file_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(SpecError, match="No such file"):
        load_spec(tmp_path / "nope.json")
