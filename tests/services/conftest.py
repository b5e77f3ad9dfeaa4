"""A small real problem (the full model, 4 control nodes) shared by service tests."""

from __future__ import annotations

import pytest

from msk_services.spec import OptimizerSpec, ProblemSpec


@pytest.fixture(scope="session")
def small_spec() -> ProblemSpec:
    return ProblemSpec(name="small", nodes=4, node_spacing_s=0.08, time_limit_s=0.45,
                       optimizer=OptimizerSpec(max_iterations=2, trust_radius=0.2))
