"""Shared fixtures: the default model is compiled once per test session."""

from __future__ import annotations

import pytest

from msk_model import JumpModel, load_model


@pytest.fixture(scope="session")
def model() -> JumpModel:
    return load_model()
