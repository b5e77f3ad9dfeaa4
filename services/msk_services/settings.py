"""What every entry point shares: where the jobs are kept and who runs their simulations.

Defaults live here, once: the data directory ``data``, its SQLite database
``data/msk.db`` and its run directories ``data/runs``, so ``make run``, ``msk serve``,
``msk jobs`` and ``msk coordinator`` find the same jobs unless told otherwise. An entry
point reads the environment once (``Settings.from_env``, or a subclass's: the API's
``ApiSettings``) and passes the object on (docs/decisions/0030-one-settings-object.md).

Environment: ``MSK_<FIELD>`` for every field (``MSK_DATA_DIR``, ``MSK_DATABASE_URL``,
``MSK_RUNS_DIR``, ``MSK_BROKER_URL``, and a subclass's own); ``MSK_JOBS_DB``, the
coordinator's older name, stands for ``MSK_DATABASE_URL`` where that is unset. Empty
variables count as unset; keyword overrides (command-line flags) that are not None win.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Self

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

DATA_DIR = Path("data")
ALIASES = {"MSK_JOBS_DB": "database_url"}
"""Older variable names, read where the field's own variable is unset."""


class SettingsError(ValueError):
    """A setting that cannot be used; the message names it."""


def sqlite_url(path: Path | str) -> str:
    """The SQLAlchemy URL of an SQLite file."""
    return f"sqlite:///{Path(path)}"


def database_url(value: str | Path) -> str:
    """``value`` if it is a database URL (has ``://``), else the URL of that SQLite file;
    a ``postgresql://`` URL gets the psycopg 3 driver."""
    text = str(value)
    if "://" not in text:
        return sqlite_url(Path(text))
    if text.startswith(("postgresql://", "postgres://")):
        return "postgresql+psycopg://" + text.split("://", 1)[1]
    return text


class Settings(BaseModel):
    """The settings every process shares; frozen once read."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    data_dir: Path = Field(DATA_DIR, description="SQLite database and run directories")
    database_url: str | None = Field(None, description="a database URL or an SQLite "
                                                       "file; default data_dir/msk.db")
    runs_dir: Path = Field(DATA_DIR / "runs", description="run directories, one per job; "
                                                          "default data_dir/runs")
    broker_url: str | None = Field(None, description="Redis: simulations on Celery "
                                                     "workers (unset: this machine)")

    @model_validator(mode="before")
    @classmethod
    def _runs_in_data_dir(cls, values: Any) -> Any:
        if isinstance(values, dict) and values.get("runs_dir") is None:
            values = {**values, "runs_dir": Path(values.get("data_dir") or DATA_DIR) / "runs"}
        return values

    @property
    def resolved_database_url(self) -> str:
        """The SQLAlchemy URL of the job store."""
        return database_url(self.database_url or self.data_dir / "msk.db")

    @classmethod
    def from_env(cls, env: Mapping[str, str] | None = None, **overrides: object) -> Self:
        """Settings from ``MSK_<FIELD>`` variables of ``env`` (default ``os.environ``) with
        ``overrides`` on top; ``SettingsError`` names a variable that does not parse."""
        e = os.environ if env is None else env
        values: dict[str, object] = {}
        for alias, key in ALIASES.items():
            if key in cls.model_fields and e.get(alias):
                values[key] = e[alias]
        for key in cls.model_fields:
            value = e.get(f"MSK_{key.upper()}")
            if value:
                values[key] = value
        values.update({k: v for k, v in overrides.items() if v is not None})
        try:
            return cls.model_validate(values)
        except ValidationError as exc:
            first = exc.errors()[0]
            name = ".".join(str(p) for p in first["loc"])
            raise SettingsError(f"MSK_{name.upper()} (or --{name.replace('_', '-')}): "
                                f"{first['msg']}") from exc
