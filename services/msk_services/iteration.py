"""One iteration of a solve, as one frozen record from the SQP to the browser.

The SQP makes the record when it accepts a step (its own fields); ``solve`` completes
it with the jump's fields (``with_problem``) and hands it to the listener, the
coordinator records it in the job store, the store gives the same record back, and
the API sends ``to_json()`` as an ``iteration`` event and in ``GET
/jobs/{id}/iterations`` (docs/decisions/0029-one-iteration-record.md). Its JSON
names are docs/api.md's ``Iteration``. A number not known (an older version stored
fewer fields, or the SQP ran without a problem) is NaN here and null in JSON.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

import numpy as np

NAN = math.nan


@dataclass(frozen=True)
class Iteration:
    """One accepted SQP iteration (``objective`` = -f, to be maximized).

    ``iterate`` (the unknowns after it, float64 (n,)) travels with the record to the
    listener and the store, which keeps it apart; it is never part of the JSON.
    """

    iteration: int
    objective: float = NAN
    f: float = NAN
    decrease: float = NAN  # f before - f after
    step_norm: float = NAN  # |p|_inf
    trust_radius: float = NAN  # after the step
    rho: float = NAN  # actual / predicted decrease of the merit
    violation: float = NAN  # sum(max(0, -c))
    projected_gradient: float = NAN
    gradient_s: float = NAN  # the new gradient's seconds
    wall_s: float = NAN  # the SQP's seconds for the iteration
    # the problem's side, filled by ``solve``
    max_iterations: int | None = None
    jump_height_m: float = NAN
    liftoff_time_s: float | None = None  # None: no lift-off
    penalty: float = NAN  # eq. 11
    iteration_s: float = NAN  # since the previous record
    sim_s: float = NAN  # of which simulating
    optimizer_s: float = NAN  # of which everything else
    sims: int | None = None  # simulations run in the iteration
    node_start_saving: float = NAN  # fraction of steps saved by starting at a node
    invalid: str | None = None  # why a stored record did not parse (None: it did)
    iterate: np.ndarray | None = field(default=None, compare=False, repr=False)

    def with_problem(self, **values: Any) -> Iteration:
        """This record with the problem's fields (any of those after ``wall_s``) set."""
        return replace(self, **values)

    def to_json(self) -> dict[str, Any]:
        """The JSON-ready fields (no ``iterate``), non-finite numbers as None."""
        out = asdict(replace(self, iterate=None))
        del out["iterate"]
        return {k: None if isinstance(v, float) and not math.isfinite(v) else v
                for k, v in out.items()}

    def to_dict(self) -> dict[str, Any]:
        """The fields (no ``iterate``) as they are, NaN included (state.json, history.json)."""
        out = asdict(replace(self, iterate=None))
        del out["iterate"]
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Iteration:
        """The record of ``data`` (``to_dict``'s or ``to_json``'s, or an older version's
        subset of it); missing numbers read as NaN (ints and lift-off as None), unknown
        keys are dropped, a value of the wrong kind reads as missing."""
        values: dict[str, Any] = {"iteration": int(data["iteration"])}
        for f in _FIELDS:
            if f.name in data and f.name != "iteration":
                values[f.name] = _coerce(f.name, data[f.name])
        return cls(**values)


_FIELDS = tuple(f for f in fields(Iteration) if f.name != "iterate")
_INTS = ("max_iterations", "sims")
_OPTIONAL = ("liftoff_time_s",)
_TEXT = ("invalid",)

NAMES: tuple[str, ...] = tuple(f.name for f in _FIELDS)
"""The record's JSON names, in order."""


def _coerce(name: str, value: Any) -> Any:
    """``value`` as field ``name`` holds it (NaN / None where it is not a number)."""
    if name in _TEXT:
        return None if value is None else str(value)
    number = isinstance(value, int | float) and not isinstance(value, bool)
    if name in _INTS:
        return int(value) if number and math.isfinite(value) else None
    if name in _OPTIONAL:
        return float(value) if number else None
    return float(value) if number else NAN
