"""`msk bench sim`'s figures: measured, never asserted against a speed; here only that each
is there and consistent with the others."""

from __future__ import annotations

import pytest

from msk_model import JumpModel
from msk_model.bench import bench_sim


def test_bench_sim_reports_best_and_median_of_its_repeats(model: JumpModel) -> None:
    out = bench_sim(model, t_end=0.15, repeats=3, threads=1)
    assert out["repeats"] == 3 and out["threads"] == 1
    assert out["sim_steps"] == 750 and out["sim_status"] == "t_end"
    best, median = out["steps_per_s_1thread"], out["steps_per_s_1thread_median"]
    assert 0.0 < median <= best
    assert out["steps_per_s_all_threads"] == best  # one thread: the same timings
    assert out["parallel_speedup"] == pytest.approx(1.0)
    assert out["full_over_bare_cost"] == pytest.approx(out["bare_mujoco_steps_per_s"] / best)
