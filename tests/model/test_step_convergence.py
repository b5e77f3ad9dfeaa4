"""The jump's numbers converge at first order in the step, and the default step's error
is what docs/results.md ("Step size") reports.

The committed optimum (examples/paper-solution.csv) replayed at 2e-4, 1e-4 and 5e-5 s
(benchmarks/step_convergence.py). Measured 2026-12-17: objective 35.3705, 35.2264,
35.1549 cm, so the differences halve (order 1.01) and the limit is 35.08 cm: the default
step overstates the objective and the jump by 0.29 cm, the vertical velocity at the
scoring instant by 0.010-0.012 m/s. The bounds allow about 1.4x that, so that a change which
makes the default step much less accurate (or the convergence no longer first order)
fails here and is then reported.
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
    assert 0.0 < s["jump_height_m"]["error_at_dt"] < 0.004
    assert 0.0 < s["objective_m"]["error_at_dt"] < 0.004
    assert 0.0 < s["score_vcom_mps"]["error_at_dt"] < 0.015
    # every step lands on the same lift-off frame or the next (0.2625 s)
    assert {round(r["liftoff_time_s"], 4) for r in optimum["rows"]} <= {0.2625, 0.2626}
