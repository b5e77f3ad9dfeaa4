"""Comparing a solve's summary with what result.json gives back."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import pytest


def assert_summary_round_trips(read: Mapping[str, Any], summary: Mapping[str, Any]) -> None:
    """``read`` (parsed from JSON) is ``summary``: its numbers to rounding (NaN equal to
    NaN), its nested rows (``constraints``) exactly."""
    assert read.keys() == summary.keys()
    nested = {k for k, v in summary.items() if isinstance(v, (list, dict))}
    for key in nested:
        assert read[key] == summary[key], key
    flat = {k: v for k, v in summary.items() if k not in nested}
    assert {k: v for k, v in read.items() if k not in nested} == pytest.approx(
        flat, nan_ok=True)
