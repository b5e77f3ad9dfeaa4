"""The study spec: a base problem plus variants, each a set of dotted-path overrides.

``StudySpec`` validates like a ``ProblemSpec``: every variant's spec is built and
validated when the study is, and a variant that does not validate fails the study with
a message naming the variant and the field (``variant 2 (model.tau_rise_s=2.0):
model.tau_rise_s: Input should be less than or equal to 1``). Variants come from a
``grid`` (the Cartesian product of the listed values, the first path varying slowest)
or an explicit ``variants`` list. ``warm_start``: ``true`` starts every variant from the
solution of the base job (solved first), a job id from that job's last iterate.
"""

from __future__ import annotations

import itertools
import json
import types
from dataclasses import dataclass
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from msk_services.spec import ProblemSpec, printable_name

MAX_VARIANTS = 256
"""The most variants one study may hold."""

Path = Annotated[str, Field(min_length=1, max_length=200)]
Overrides = dict[Path, Any]


class StudyError(ValueError):
    """A study that cannot be built; the message names the variant and the field."""


@dataclass(frozen=True)
class Variant:
    """One variant of a study: its place, its overrides and the spec they give."""

    index: int
    overrides: dict[str, Any]
    spec: ProblemSpec

    def label(self) -> str:
        """``path=value, ...`` (the base spec's name when there are no overrides)."""
        return ", ".join(f"{p}={json.dumps(v)}" for p, v in self.overrides.items()) \
            or self.spec.name


def _model_of(annotation: Any) -> type[BaseModel] | None:
    """The pydantic model type an annotation holds (``X``, ``X | None``), if any."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    if get_origin(annotation) in (Union, types.UnionType):
        for arg in get_args(annotation):
            found = _model_of(arg)
            if found is not None:
                return found
    return None


def check_path(path: str) -> None:
    """Refuse a dotted path that names no field of ``ProblemSpec`` (a key of a
    dict-valued field such as ``model.strength_scale.SOL`` is allowed)."""
    model: type[BaseModel] | None = ProblemSpec
    parts = path.split(".")
    for i, part in enumerate(parts):
        if model is None:
            raise StudyError(f"{path}: {'.'.join(parts[:i])} has no fields")
        field = model.model_fields.get(part)
        if field is None:
            raise StudyError(f"{path}: unknown field {part!r}"
                             + (f" of {'.'.join(parts[:i])}" if i else ""))
        if get_origin(field.annotation) is dict:
            if len(parts) > i + 2:
                raise StudyError(f"{path}: {'.'.join(parts[:i + 1])} holds plain values")
            return
        model = _model_of(field.annotation)


def apply(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """A copy of the JSON spec ``base`` with each dotted path set to its value."""
    out: dict[str, Any] = json.loads(json.dumps(base))
    for path, value in overrides.items():
        node = out
        *parents, last = path.split(".")
        for part in parents:
            child = node.get(part)
            if not isinstance(child, dict):
                child = node[part] = {}
            node = child
        node[last] = value
    return out


def _problem(e: Any) -> str:
    return f"{'.'.join(str(p) for p in e['loc']) or '(spec)'}: {e['msg']}"


def build_variant(index: int, base: ProblemSpec, overrides: dict[str, Any], name: str
                  ) -> Variant:
    """The variant's spec, validated; ``StudyError`` naming the variant and the field."""
    where = f"variant {index} ({', '.join(f'{p}={json.dumps(v)}' for p, v in overrides.items())})"
    for path in overrides:
        try:
            check_path(path)
        except StudyError as exc:
            raise StudyError(f"{where}: {exc}") from None
    data = apply(base.model_dump(mode="json"), overrides)
    if "name" not in overrides:
        label = ", ".join(f"{p}={json.dumps(v)}" for p, v in overrides.items())
        data["name"] = f"{name} [{index}] {label}"[:200].rstrip()
    try:
        spec = ProblemSpec.model_validate_json(json.dumps(data))
    except ValidationError as exc:
        problems = "; ".join(_problem(e) for e in exc.errors()[:3])
        raise StudyError(f"{where}: {problems}") from None
    return Variant(index, dict(overrides), spec)


class StudySpec(BaseModel):
    """A study: ``base`` plus ``grid`` or ``variants`` (one of them), optionally warm."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(min_length=1, max_length=200)
    base: ProblemSpec
    grid: dict[Path, Annotated[list[Any], Field(min_length=1, max_length=MAX_VARIANTS)]] \
        | None = None
    variants: Annotated[list[Overrides], Field(min_length=1, max_length=MAX_VARIANTS)] \
        | None = None
    warm_start: bool | Annotated[str, Field(min_length=1, max_length=32)] = Field(
        False, description="true: from the base job's solution (solved first); a job id: "
                           "from that job's last iterate")

    @field_validator("name")
    @classmethod
    def _printable(cls, v: str) -> str:
        return printable_name(v)

    @model_validator(mode="after")
    def _variants_valid(self) -> StudySpec:
        if (self.grid is None) == (self.variants is None):
            raise ValueError("give either grid or variants")
        self.expand()  # every variant validates, or the study does not
        return self

    def overrides(self) -> list[dict[str, Any]]:
        """The overrides of every variant, in variant order."""
        if self.variants is not None:
            return [dict(v) for v in self.variants]
        grid = self.grid or {}
        size = 1
        for values in grid.values():
            size *= len(values)
        if size > MAX_VARIANTS:
            raise StudyError(f"grid: {size} variants; a study holds at most {MAX_VARIANTS}")
        return [dict(zip(grid, combo, strict=True))
                for combo in itertools.product(*grid.values())]

    def expand(self) -> list[Variant]:
        """Every variant with its validated spec (``StudyError`` for the first that fails)."""
        return [build_variant(i, self.base, o, self.name)
                for i, o in enumerate(self.overrides())]

    def parameters(self) -> list[str]:
        """The dotted paths the variants set, in first-seen order."""
        seen: dict[str, None] = {}
        for o in self.overrides():
            seen.update(dict.fromkeys(o))
        return list(seen)
