"""Fixtures of the distributed tests: the small problem of the service tests."""

from __future__ import annotations

import pytest

from msk_services.spec import OptimizerSpec, ProblemSpec


@pytest.fixture(scope="session")
def tiny_solve_spec() -> ProblemSpec:
    """The full model, 4 nodes, one SQP iteration (about 220 simulations)."""
    return ProblemSpec(name="tiny", nodes=4, node_spacing_s=0.08, time_limit_s=0.45,
                       optimizer=OptimizerSpec(max_iterations=1))


@pytest.fixture(scope="session")
def micro_spec() -> ProblemSpec:
    """2 nodes, 0.1 s: 55 short simulations a gradient, for wiring tests."""
    return ProblemSpec(name="micro", nodes=2, node_spacing_s=0.05, time_limit_s=0.1,
                       optimizer=OptimizerSpec(max_iterations=1))
