"""The jump's numbers converge at first order in the step, and the default step's error
is what docs/results.md ("Step size") reports.

The committed optimum (examples/paper-solution.csv) replayed at 2e-4, 1e-4 and 5e-5 s
(benchmarks/step_convergence.py). Measured 2026-12-23, with the step applying each
muscle's force one step ahead (decision 0042): the differences halve (order 1.00) and the
default step overstates the objective and the jump by 0.13 cm, the vertical velocity at
the scoring instant by about 0.006 m/s. Applying the force of the step's start (before
0042) doubled the error toward the same limit. The bounds allow about 1.5x the error, so
that a change which makes the default step much less accurate (or the convergence no
longer first order) fails here and is then reported.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("step_convergence",
                                                  ROOT / "benchmarks" / "step_convergence.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def optimum() -> dict[str, Any]:
    result: dict[str, Any] = _bench().convergence(ROOT / "examples" / "paper-solution.csv",
                                                  2e-4, 3)
    return result


def test_the_optimum_converges_at_first_order_in_the_step(optimum: dict[str, Any]) -> None:
    """The ballistic measures only: the velocity at the scoring instant also moves with that
    instant, which falls on a step (0.7 at these steps, 1.0 from 5e-5 s down)."""
    for m in ("objective_m", "jump_height_m"):
        assert 0.8 < optimum["summary"][m]["order"] < 1.2, (m, optimum["summary"][m])


def test_the_default_step_overstates_the_jump_by_what_results_md_reports(
        optimum: dict[str, Any]) -> None:
    s = optimum["summary"]
    assert 0.0 < s["jump_height_m"]["error_at_dt"] < 0.002
    assert 0.0 < s["objective_m"]["error_at_dt"] < 0.002
    assert 0.0 < s["score_vcom_mps"]["error_at_dt"] < 0.009
    # lift-off moves by at most one default step (0.2838 s at 2e-4 and 1e-4 s, then 0.28375)
    times = [r["liftoff_time_s"] for r in optimum["rows"]]
    assert max(times) - min(times) <= 2e-4 + 1e-9


def test_the_force_at_the_steps_end_halves_the_error(optimum: dict[str, Any]) -> None:
    """The same replay with the force of the step's start: the same limit (to 0.01 cm),
    about twice the error (0.29 against 0.13 cm on the optimum of 2026-12-17)."""
    late = _bench().convergence(ROOT / "examples" / "paper-solution.csv", 2e-4, 3,
                                early_muscle_force=False)["summary"]["objective_m"]
    early = optimum["summary"]["objective_m"]
    assert abs(late["limit"] - early["limit"]) < 1e-4
    assert late["error_at_dt"] > 1.8 * early["error_at_dt"] > 0.0
