"""Argument types: each turns one command-line string into a checked value or raises
``argparse.ArgumentTypeError`` with a one-line reason (argparse adds the option's name).

Bounds that a problem spec also holds are read from the spec's pydantic field, so the
command line and a spec file refuse the same values with the same words.
"""

from __future__ import annotations

import argparse
import logging
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

LOG_LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR", "CRITICAL")


def finite_float(text: str) -> float:
    """A finite number (no nan, no inf)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be greater than 0, got {text}")
    return value


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None


def positive_int(text: str) -> int:
    """A whole number >= 1."""
    value = _int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text}")
    return value


def port(text: str) -> int:
    """A TCP port, 0-65535 (0: any free port)."""
    value = _int(text)
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"must be a port number in 0-65535, got {text}")
    return value


def log_level(text: str) -> str:
    """A logging level name, any case; returned upper case."""
    name = text.upper()
    if name not in LOG_LEVELS or not isinstance(logging.getLevelName(name), int):
        raise argparse.ArgumentTypeError(
            f"expected one of {', '.join(LOG_LEVELS)}, got {text!r}")
    return name


def readable_file(text: str) -> str:
    """The path of an existing file (not a directory)."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a directory, not a file")
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"no such file: {text}")
    return text


def spec_field(model: str, field: str) -> Callable[[str], Any]:
    """A type checking the value as the problem spec's ``model``.``field`` would (for
    example ``("ModelSpec", "timestep_s")``); nan and inf are refused first. The spec is
    imported only when the option is given."""

    def check(text: str) -> Any:
        from pydantic import ValidationError

        from msk_services import spec

        cls = getattr(spec, model)
        info = cls.model_fields[field]
        value: Any = finite_float(text) if info.annotation is float else _int(text)
        try:
            return getattr(cls.model_validate({field: value}), field)
        except ValidationError as exc:
            msg = exc.errors()[0]["msg"]
            raise argparse.ArgumentTypeError(
                f"{msg[0].lower()}{msg[1:]} (as a spec's {_spec_path(model, field)}), "
                f"got {text}") from None

    check.__name__ = field  # argparse names the type in "invalid <name> value"
    return check


def _spec_path(model: str, field: str) -> str:
    prefix = {"ProblemSpec": "", "ModelSpec": "model.", "OptimizerSpec": "optimizer."}
    return prefix.get(model, f"{model}.") + field
