"""Richardson's limit on sequences with a known limit, and replays at finer steps that are
the model's own simulation at each step (msk_model.step_check)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from msk_model import JumpModel, load_model
from msk_model.io import read_excitations
from msk_model.posture import equilibrium
from msk_model.simulate import simulate
from msk_model.step_check import finer_steps, replay_at_finer_steps, richardson

BURST = Path(__file__).resolve().parents[2] / "examples" / "extensor-burst.csv"


@pytest.mark.parametrize("order", [1.0, 2.0, 0.75])
def test_richardson_recovers_the_limit_and_order_of_a_power_law(order: float) -> None:
    values = [3.0 + 0.7 * (0.01 / 2 ** k) ** order for k in range(4)]
    p, limit = richardson(values)
    assert p == pytest.approx(order, rel=1e-9)
    assert limit == pytest.approx(3.0, abs=1e-12)


def test_richardson_uses_the_last_three_values() -> None:
    p, limit = richardson([100.0, 2.0 + 0.4, 2.0 + 0.2, 2.0 + 0.1])
    assert (p, limit) == pytest.approx((1.0, 2.0))


def test_differences_that_do_not_shrink_one_way_give_no_order() -> None:
    p, limit = richardson([1.0, 1.1, 1.0])
    assert math.isnan(p) and limit == 1.0
    p, limit = richardson([1.0, 1.0, 1.0])
    assert math.isnan(p) and limit == 1.0


def test_richardson_needs_three_values() -> None:
    with pytest.raises(ValueError, match="three steps"):
        richardson([1.0, 2.0])


def test_finer_steps_halve() -> None:
    assert finer_steps(2e-4, 3) == [2e-4, 1e-4, 5e-5]


def test_each_replay_is_the_models_own_simulation_at_its_step(model: JumpModel) -> None:
    state0 = equilibrium(model).state
    exc = read_excitations(BURST, model)
    results = replay_at_finer_steps(model, exc, state0, t_end=0.3, levels=3)
    assert [r.steps for r in results] == [1500, 3000, 6000]
    for dt, r in zip(finer_steps(model.options.timestep, 3), results, strict=True):
        own = simulate(load_model(replace(model.options, timestep=dt)), exc, state0,
                       t_end=0.3).result
        assert (r.com_y, r.com_vy, r.height, r.penalty_integral) == \
            (own.com_y, own.com_vy, own.height, own.penalty_integral)
    assert np.isfinite([r.height for r in results]).all()


@pytest.mark.parametrize("values", [[1.0, 1.0001, 1.0003], [1.0, 1.1, 1.1001]])
def test_an_order_outside_the_trusted_range_gives_no_limit(values: list[float]) -> None:
    """Differences that grow (order -1) or collapse (order ~10) are not in the
    asymptotic range: the order is reported, the limit is not (NaN)."""
    p, limit = richardson(values)
    assert math.isfinite(p) and not 0.5 <= p <= 4.0
    assert math.isnan(limit)
