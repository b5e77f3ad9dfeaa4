"""The jump problem spec: data, JSON round-trippable, defaults equal to the paper.

A spec fully determines a solve: the same spec gives bit-identical iterates on
any evaluator and any number of workers.
"""

from __future__ import annotations

import hashlib
import json
import unicodedata
from dataclasses import fields, replace
from pathlib import Path
from typing import Annotated, Literal, TypeVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from msk_model import ModelOptions
from msk_model.ground import GroundParams
from msk_model.muscles import ACTUATORS
from msk_model.objective import PENALTY_WEIGHT
from msk_model.options import MuscleCurves

_Model = TypeVar("_Model", bound=BaseModel)


class _Strict(BaseModel):
    """No unknown fields, no coercion ("8" is not 8, "yes" is not true), finite floats only:
    a spec that validates once serialises to JSON and validates again, forever."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


# ground constants may move within two orders of magnitude of the paper's (eqs. 1-3)
GROUND_LIMIT = {f.name: 100.0 * float(getattr(GroundParams(), f.name))
                 for f in fields(GroundParams)}
GROUND_LIMIT["mu"] = 5.0
# the range a constraint bound may take, per quantity (s, N, eq. 11 penalty, m)
CONSTRAINT_RANGE = {"liftoff_time_s": (0.0, 3.0), "peak_vgrf_n": (0.0, 1.0e5),
                     "penalty": (0.0, 1.0e6), "countermovement_m": (0.0, 1.0)}
# what each constraint quantity is, and its unit, for people (GET /model, the form)
CONSTRAINT_MEANING = {
    "liftoff_time_s": ("s", "lift-off time"),
    "peak_vgrf_n": ("N", "peak vertical ground force of the push-off"),
    "penalty": ("m", "ligament penalty (eq. 11)"),
    "countermovement_m": ("m", "countermovement: how far the centre of mass sinks below "
                               "the squat"),
}
# characters a name may not hold: controls, lone surrogates, line and paragraph separators,
# and the bidirectional controls that make a name display other than it reads (U+202E)
_BIDI_CONTROLS = frozenset("\u061c\u200e\u200f\u202a\u202b\u202c\u202d\u202e"
                           "\u2066\u2067\u2068\u2069")
_REFUSED_CATEGORIES = frozenset({"Cc", "Cs", "Zl", "Zp"})


def refused_name_character(name: str) -> str | None:
    """The first character of ``name`` a job name may not hold, as U+XXXX (None: none)."""
    for ch in name:
        if ch in _BIDI_CONTROLS or unicodedata.category(ch) in _REFUSED_CATEGORIES:
            return f"U+{ord(ch):04X}"
    return None


class ModelSpec(_Strict):
    """Model options a problem may change (the rest are the paper's)."""

    tau_rise_s: float = Field(0.022, ge=1.0e-3, le=1.0, description="activation rise, eq. 7")
    tau_fall_s: float = Field(0.200, ge=1.0e-3, le=2.0, description="activation fall, eq. 7")
    strength_scale: dict[str, float] = Field(
        default_factory=dict, description="F0 factor per actuator of Table III, e.g. {'VAS': 1.2}")
    ligaments: bool = True
    ground: dict[str, float] = Field(
        default_factory=dict, description="overrides of eqs. 1-3 constants, e.g. {'mu': 0.7}")
    timestep_s: float = Field(2.0e-4, gt=1.0e-6, le=5.0e-4, description="integration step")
    mtp_stiffness_nm_per_rad: float = Field(
        ModelOptions().mtp_stiffness, ge=0.0, le=5000.0,
        description="passive extension stiffness of each toe (MTP) joint, outside eq. 11")
    mtp_damping_nms_per_rad: float = Field(
        ModelOptions().mtp_damping, ge=0.0, le=100.0,
        description="passive damping of each toe (MTP) joint, added to eq. 5's")
    toe_spring_offset_m: float = Field(
        ModelOptions().toe_spring_offset, ge=0.02, le=0.12,
        description="m, the toe spring in front of the metatarsal joint centre along the "
                    "foot's midline: the toes' lever (Figure 3C)")
    force_length_width: float = Field(
        MuscleCurves().fl_width, ge=0.2, le=2.0,
        description="width w of the active force-length curve exp(-((l/l0 - 1)/w)^2)")

    @field_validator("strength_scale")
    @classmethod
    def _known_muscles(cls, v: dict[str, float]) -> dict[str, float]:
        for name, factor in v.items():
            if name not in ACTUATORS:
                raise ValueError(f"unknown muscle {name!r}; use one of {', '.join(ACTUATORS)}")
            if not 0.0 < factor <= 10.0:
                raise ValueError(f"strength_scale[{name!r}] must be in (0, 10], got {factor}")
        return v

    @field_validator("ground")
    @classmethod
    def _known_ground(cls, v: dict[str, float]) -> dict[str, float]:
        allowed = set(GroundParams.__dataclass_fields__)
        for name, value in v.items():
            if name not in allowed:
                raise ValueError(f"unknown ground parameter {name!r}; use {sorted(allowed)}")
            if not 0.0 <= value <= GROUND_LIMIT[name]:
                raise ValueError(f"ground[{name!r}] must be in [0, {GROUND_LIMIT[name]:g}], "
                                 f"got {value}")
        return v

    def options(self) -> ModelOptions:
        """The msk_model options of this spec."""
        return ModelOptions(timestep=self.timestep_s, tau_rise=self.tau_rise_s,
                            tau_fall=self.tau_fall_s, strength_scale=dict(self.strength_scale),
                            ligaments=self.ligaments, ground=GroundParams(**self.ground),
                            mtp_stiffness=self.mtp_stiffness_nm_per_rad,
                            mtp_damping=self.mtp_damping_nms_per_rad,
                            toe_spring_offset=self.toe_spring_offset_m,
                            curves=replace(MuscleCurves(), fl_width=self.force_length_width))


class OptimizerSpec(_Strict):
    """SQP options (trust-region SQP with damped BFGS; docs/decisions/0010)."""

    max_iterations: int = Field(300, ge=1, le=100_000)
    gtol: float = Field(1e-6, gt=0.0, le=1.0,
                        description="projected gradient, inf-norm, m per unit")
    ftol: float = Field(2e-6, gt=0.0, le=1.0,
                        description="objective change (m) over 5 iterations")
    xtol: float = Field(1e-4, gt=0.0, le=1.0,
                        description="trust radius below which the solve stops")
    fd_step: float = Field(1e-2, gt=0.0, le=0.2, description="largest finite-difference step")
    fd_min_step: float = Field(
        1e-4, gt=0.0, le=0.2,
        description="smallest finite-difference step: the step follows half the trust radius "
                    "between fd_min_step and fd_step")
    trust_radius: float = Field(0.2, gt=0.0, le=1.0, description="initial, inf-norm")
    max_trust_radius: float = Field(0.5, gt=0.0, le=1.0)
    qp_solver: Literal["daqp", "proxqp", "osqp"] = "daqp"


class InitialGuess(_Strict):
    """Starting excitations at the nodes.

    ``extensor_ramp``: the equilibrium activations, with the back, hip, knee and
    ankle extensors ramping to ``value`` by the third node; ``equilibrium``:
    the equilibrium activations held; ``constant``: ``value`` everywhere;
    ``values``: explicit (nodes, 27 or 54) excitations, e.g. an earlier result.
    ``perturbation`` > 0 adds to every unknown a uniform draw from [-perturbation,
    perturbation] (numpy's default generator seeded with ``seed``), clipped into the
    bounds: a restart from near a point where an SQP stalled (docs/decisions/0048).
    """

    kind: Literal["extensor_ramp", "equilibrium", "constant", "values"] = "extensor_ramp"
    value: float = Field(0.6, ge=0.0, le=1.0)
    values: Annotated[list[Annotated[list[float], Field(max_length=54)]],
                      Field(max_length=64)] | None = None
    perturbation: float = Field(0.0, ge=0.0, le=0.5, description=(
        "half-width of a seeded uniform perturbation of every unknown of the guess"))
    seed: int = Field(0, ge=0, le=2**32 - 1, description="seed of the perturbation")

    @model_validator(mode="after")
    def _values_given(self) -> InitialGuess:
        if self.kind == "values" and not self.values:
            raise ValueError("initial_guess.values is required when kind is 'values'")
        if self.values is not None:
            a = np.asarray(self.values, dtype=float)
            if a.ndim != 2 or not np.all(np.isfinite(a)) or np.any(a < 0) or np.any(a > 1):
                raise ValueError("initial_guess.values must be a (nodes, muscles) table in [0, 1]")
        return self


class Constraint(_Strict):
    """A nonlinear inequality on a simulation outcome: lower <= quantity <= upper."""

    quantity: Literal["liftoff_time_s", "peak_vgrf_n", "penalty", "countermovement_m"]
    lower: float | None = None
    upper: float | None = None

    @model_validator(mode="after")
    def _a_bound(self) -> Constraint:
        low, high = CONSTRAINT_RANGE[self.quantity]
        for side in ("lower", "upper"):
            value = getattr(self, side)
            if value is not None and not low <= value <= high:
                raise ValueError(f"constraint on {self.quantity}: {side} must be in "
                                 f"[{low:g}, {high:g}], got {value}")
        if self.lower is None and self.upper is None:
            raise ValueError(f"constraint on {self.quantity}: give lower, upper or both")
        if self.lower is not None and self.upper is not None and self.lower > self.upper:
            raise ValueError(f"constraint on {self.quantity}: lower > upper")
        return self


class ExcitationBound(_Strict):
    """Bounds on one actuator's excitation at the control nodes from ``from_s`` to
    ``to_s`` (inclusive): a what-if on timing ("GAS may not turn on before 60 ms").

    ``muscle`` is a Table III name (both sides), or for a problem that is not symmetric
    also one side's (``GAS_r``). Bounds on the same node and muscle intersect."""

    muscle: str = Field(min_length=1, max_length=16)
    from_s: float = Field(0.0, ge=0.0, le=10.0, description="first node time it bounds, s")
    to_s: float = Field(ge=0.0, le=10.0, description="last node time it bounds, s")
    lower: float = Field(0.0, ge=0.0, le=1.0, description="least excitation there")
    upper: float = Field(1.0, ge=0.0, le=1.0, description="greatest excitation there")

    @field_validator("muscle")
    @classmethod
    def _known_muscle(cls, v: str) -> str:
        base = v[:-2] if v[-2:] in ("_r", "_l") else v
        if base not in ACTUATORS:
            raise ValueError(f"unknown muscle {v!r}; use one of {', '.join(ACTUATORS)}, "
                             f"or one side of one (GAS_r, GAS_l)")
        return v

    @model_validator(mode="after")
    def _ordered(self) -> ExcitationBound:
        if self.from_s > self.to_s:
            raise ValueError(f"from_s ({self.from_s}) is after to_s ({self.to_s})")
        if self.lower > self.upper:
            raise ValueError(f"lower ({self.lower}) is above upper ({self.upper})")
        return self


class ProblemSpec(_Strict):
    """The paper's problem by default: 16 nodes, symmetric, 432 unknowns, eqs. 10-11."""

    name: str = Field("paper-squat-jump", min_length=1, max_length=200)
    nodes: int = Field(16, ge=2, le=64, description="control nodes per muscle")
    node_spacing_s: float = Field(0.02, ge=1.0e-3, le=0.2, description="time between nodes")
    symmetric: bool = Field(True, description="left = right excitations (432 unknowns)")
    time_limit_s: float = Field(0.6, gt=0.0, le=3.0, description="simulation time limit")
    penalty_weight: float = Field(PENALTY_WEIGHT, ge=0.0, le=1.0, description="w of eq. 11")
    model: ModelSpec = Field(default_factory=ModelSpec)
    optimizer: OptimizerSpec = Field(default_factory=OptimizerSpec)
    initial_guess: InitialGuess = Field(default_factory=InitialGuess)
    constraints: list[Constraint] = Field(default_factory=list, max_length=16)
    excitation_bounds: list[ExcitationBound] = Field(
        default_factory=list, max_length=64,
        description="bounds on excitations at the nodes within a time window (default [0, 1])")

    @field_validator("name")
    @classmethod
    def _printable_name(cls, v: str) -> str:
        return printable_name(v)

    @model_validator(mode="after")
    def _consistent(self) -> ProblemSpec:
        if self.initial_guess.values is not None:
            a = np.asarray(self.initial_guess.values)
            if a.shape != (self.nodes, self.muscles_per_node) and a.shape != (self.nodes, 54):
                raise ValueError(
                    f"initial_guess.values must have shape ({self.nodes}, "
                    f"{self.muscles_per_node}), got {a.shape}")
        self.bounds()  # every window holds a node, every bound names a column
        return self

    @property
    def muscles_per_node(self) -> int:
        return 27 if self.symmetric else 54

    @property
    def n_unknowns(self) -> int:
        return self.nodes * self.muscles_per_node

    def node_times(self) -> np.ndarray:
        return np.arange(self.nodes, dtype=np.float64) * self.node_spacing_s

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds (n,) of the unknowns: [0, 1] narrowed by
        ``excitation_bounds``; ValueError naming the bound for one that reaches no node,
        names a side of a symmetric problem, or leaves a node no room."""
        lb, ub = np.zeros(self.n_unknowns), np.ones(self.n_unknowns)
        times = self.node_times()
        m = self.muscles_per_node
        for i, b in enumerate(self.excitation_bounds):
            where = f"excitation_bounds[{i}]"
            nodes = np.flatnonzero((times >= b.from_s - 1e-9) & (times <= b.to_s + 1e-9))
            if nodes.size == 0:
                raise ValueError(f"{where}: no control node from {b.from_s:g} to {b.to_s:g} s "
                                 f"(nodes every {self.node_spacing_s:g} s from 0 to "
                                 f"{times[-1]:g} s)")
            sided = b.muscle[-2:] in ("_r", "_l")
            if sided and self.symmetric:
                raise ValueError(f"{where}: {b.muscle!r} names one side of a symmetric "
                                 f"problem; name the muscle ({b.muscle[:-2]!r})")
            j = ACTUATORS.index(b.muscle[:-2] if sided else b.muscle)
            left = len(ACTUATORS) + j  # columns: the right side's 27, then the left's
            if sided:
                cols = [j] if b.muscle.endswith("_r") else [left]
            else:
                cols = [j] if self.symmetric else [j, left]
            for k in nodes:
                for col in cols:
                    lb[k * m + col] = max(lb[k * m + col], b.lower)
                    ub[k * m + col] = min(ub[k * m + col], b.upper)
                    if lb[k * m + col] > ub[k * m + col]:
                        raise ValueError(f"{where}: leaves {b.muscle} at {times[k]:g} s "
                                         f"no room between the bounds on it")
        return lb, ub

    def key(self) -> str:
        """A hash of everything that changes a simulation (not the optimizer, the start or
        the bounds)."""
        data = self.model_dump(mode="json", exclude={"optimizer", "name", "initial_guess",
                                                      "excitation_bounds"})
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


class SpecError(ValueError):
    """A spec that cannot be read; the message names the field."""


def printable_name(v: str) -> str:
    """``v``, or ValueError if it holds a character a name may not (for validators)."""
    bad = refused_name_character(v)
    if bad is not None:
        raise ValueError(f"the name may not hold control, surrogate or bidirectional "
                         f"characters; it holds {bad}")
    return v


def load_json_file(path: Path, model: type[_Model], what: str) -> _Model:
    """Read and validate a JSON file as ``model``; a SpecError names the failing fields
    (``what``: "problem spec", "study", for the message)."""
    from pydantic import ValidationError

    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise SpecError(f"{path}: {exc.strerror}") from exc
    try:
        return model.model_validate_json(text)
    except ValidationError as exc:
        root = f"({what.split()[-1]})"
        lines = [f"{'.'.join(str(p) for p in e['loc']) or root}: {e['msg']}"
                 for e in exc.errors()]
        raise SpecError(f"{path}: invalid {what}\n  " + "\n  ".join(lines)) from exc


def load_spec(path: Path) -> ProblemSpec:
    """Read and validate a spec file; errors name the failing field."""
    return load_json_file(path, ProblemSpec, "problem spec")


def examples() -> dict[str, ProblemSpec]:
    """The specs offered to new users (examples/*.json holds the same, as files): the
    paper's problem (the defaults) and ``quick``, the full model on 8 nodes for 2
    iterations (about 20 s)."""
    return {
        "paper-squat-jump": ProblemSpec(),
        "quick": ProblemSpec(name="quick", nodes=8, node_spacing_s=0.04,
                             optimizer=OptimizerSpec(max_iterations=2)),
    }
