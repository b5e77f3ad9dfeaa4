"""Problem specs: defaults are the paper's, JSON round trips, errors name the field."""

from __future__ import annotations

import json
from pathlib import Path
from typing import get_args

import numpy as np
import pytest
from pydantic import ValidationError

from msk_model.options import ModelOptions
from msk_services.spec import (
    CONSTRAINT_MEANING,
    CONSTRAINT_RANGE,
    Constraint,
    ModelSpec,
    ProblemSpec,
    SpecError,
    examples,
    load_spec,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_defaults_are_the_papers_problem() -> None:
    s = ProblemSpec()
    assert s.nodes == 16 and s.symmetric and s.n_unknowns == 432
    assert s.penalty_weight == 0.001
    assert s.model.tau_rise_s == 0.022 and s.model.tau_fall_s == 0.2
    assert ProblemSpec(symmetric=False).n_unknowns == 864


def test_the_model_options_reach_the_model() -> None:
    options = ModelSpec(toe_spring_offset_m=0.071, mtp_stiffness_nm_per_rad=50.0).options()
    assert options.toe_spring_offset == 0.071 and options.mtp_stiffness == 50.0
    assert ModelSpec().options().toe_spring_offset == ModelOptions().toe_spring_offset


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
    ({"model": {"toe_spring_offset_m": 0.2}}, "model.toe_spring_offset_m"),
    ({"optimizer": {"fd_step": 0.5}}, "optimizer.fd_step"),
    ({"optimizer": {"max_iterations": 0}}, "optimizer.max_iterations"),
    ({"initial_guess": {"kind": "values"}}, "initial_guess"),
    ({"initial_guess": {"perturbation": -0.1}}, "initial_guess.perturbation"),
    ({"initial_guess": {"perturbation": 0.6}}, "initial_guess.perturbation"),
    ({"initial_guess": {"seed": -1}}, "initial_guess.seed"),
    ({"constraints": [{"quantity": "peak_vgrf_n"}]}, "constraints.0"),
    ({"constraints": [{"quantity": "countermovement_m", "upper": -0.001}]}, "constraints.0"),
    ({"constraints": [{"quantity": "com_dip", "upper": 0.005}]}, "constraints.0.quantity"),
    ({"time_limit_s": 100}, "time_limit_s"),
    ({"excitation_bounds": [{"muscle": "BICEPS", "to_s": 0.1}]}, "excitation_bounds.0.muscle"),
    ({"excitation_bounds": [{"muscle": "GAS"}]}, "excitation_bounds.0.to_s"),
    ({"excitation_bounds": [{"muscle": "GAS", "to_s": 0.1, "upper": 1.5}]},
     "excitation_bounds.0.upper"),
    ({"excitation_bounds": [{"muscle": "GAS", "from_s": 0.2, "to_s": 0.1}]},
     "excitation_bounds.0"),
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


@pytest.mark.parametrize(("bounds", "message"), [
    ([{"muscle": "GAS", "from_s": 0.01, "to_s": 0.015}],
     r"excitation_bounds\[0\]: no control node from 0.01 to 0.015 s"),
    ([{"muscle": "GAS_r", "to_s": 0.1}], r"excitation_bounds\[0\]: 'GAS_r' names one side"),
    ([{"muscle": "GAS", "to_s": 0.1, "upper": 0.2},
      {"muscle": "GAS", "from_s": 0.06, "to_s": 0.2, "lower": 0.5}],
     r"excitation_bounds\[1\]: leaves GAS at 0.06 s no room"),
])
def test_bounds_that_cannot_hold_are_refused_naming_the_bound(
        bounds: list[dict[str, object]], message: str) -> None:
    with pytest.raises(ValidationError, match=message):
        ProblemSpec.model_validate({"excitation_bounds": bounds})


def test_excitation_bounds_narrow_the_nodes_of_their_window() -> None:
    gas, vas = 7, 9  # Table III order
    spec = ProblemSpec.model_validate({"excitation_bounds": [
        {"muscle": "GAS", "to_s": 0.06, "upper": 0.0},
        {"muscle": "VAS", "from_s": 0.1, "to_s": 0.3, "lower": 0.4, "upper": 0.9}]})
    lb, ub = spec.bounds()
    assert lb.shape == ub.shape == (432,)
    nodes = np.arange(16)
    assert np.all(ub.reshape(16, 27)[:, gas] == np.where(nodes <= 3, 0.0, 1.0))
    assert np.all(lb.reshape(16, 27)[:, vas] == np.where(nodes >= 5, 0.4, 0.0))
    assert np.all(ub.reshape(16, 27)[:, vas] == np.where(nodes >= 5, 0.9, 1.0))
    assert np.count_nonzero(lb) == 11 and np.count_nonzero(ub < 1) == 15
    assert spec.key() == ProblemSpec().key()  # bounds change no simulation
    one_side = ProblemSpec.model_validate({"symmetric": False, "excitation_bounds": [
        {"muscle": "GAS_l", "to_s": 0.0, "upper": 0.0},
        {"muscle": "SOL", "to_s": 0.0, "upper": 0.0}]}).bounds()[1].reshape(16, 54)
    assert [int(c) for c in np.flatnonzero(one_side[0] == 0)] == [6, 27 + 6, 27 + 7]


def test_initial_values_must_fit_the_node_grid() -> None:
    with pytest.raises(ValidationError, match="shape"):
        ProblemSpec(nodes=4, initial_guess={"kind": "values", "values": [[0.1] * 27] * 3})


def test_a_missing_file_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(SpecError, match="No such file"):
        load_spec(tmp_path / "nope.json")


def test_every_constraint_quantity_has_a_range_a_unit_and_a_meaning() -> None:
    """The quantities GET /model offers the form are exactly those a spec accepts."""
    quantities = set(get_args(Constraint.model_fields["quantity"].annotation))
    assert set(CONSTRAINT_RANGE) == quantities == set(CONSTRAINT_MEANING)
