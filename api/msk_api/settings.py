"""What ``msk serve`` is configured with: read from the environment once, at the entry point."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from msk_services.sqlstore import database_url


class ApiSettings(BaseModel):
    """The API's settings. Defaults live here; ``from_env`` applies ``MSK_*`` overrides."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    data_dir: Path = Field(Path("data"), description="SQLite database and run directories")
    database_url: str | None = Field(None, description="default: SQLite in data_dir")
    broker_url: str | None = Field(None, description="set: distributed mode (Celery)")
    api_token: str | None = Field(None, description="bearer token for mutating requests")
    allowed_hosts: tuple[str, ...] | None = Field(
        None, description="Host header names served besides the loopback names "
                          "(comma-separated in the environment; '*.example.org' for "
                          "subdomains, '*' for any); default: the bind address")
    bind_host: str | None = Field(None, description="the address `msk serve` binds")
    max_body_bytes: int = Field(1_000_000, gt=0, description="largest accepted request body")
    max_iterations: int = Field(2000, ge=1, description="largest iteration budget per job")
    max_steps_per_simulation: int = Field(15_000, ge=1,
                                          description="time_limit_s / timestep_s cap")
    max_queued_jobs: int = Field(100, ge=1, description="queued jobs beyond this: 429")
    events_poll_s: float = Field(0.5, gt=0.0, description="how often event feeds poll")
    keepalive_s: float = Field(15.0, gt=0.0, description="SSE comment interval")
    runner_threads: int | None = Field(None, ge=1, description="embedded: C threads")
    write_report: bool = Field(True, description="embedded: report.html per finished job")
    max_running: int = Field(1, ge=1, le=256, description="embedded: jobs run at once")

    @field_validator("allowed_hosts", mode="before")
    @classmethod
    def _split_hosts(cls, v: object) -> object:
        if isinstance(v, str):
            return tuple(h.strip() for h in v.split(",") if h.strip())
        return v

    @property
    def mode(self) -> Literal["embedded", "distributed"]:
        return "distributed" if self.broker_url else "embedded"

    @property
    def resolved_database_url(self) -> str:
        return database_url(self.database_url or self.data_dir / "msk.db")

    @property
    def runs_dir(self) -> Path:
        return self.data_dir / "runs"

    @classmethod
    def from_env(cls, env: Mapping[str, str] | None = None, **overrides: object
                 ) -> ApiSettings:
        """Settings from ``MSK_<FIELD>`` variables (``MSK_DATA_DIR``, ``MSK_DATABASE_URL``,
        ``MSK_BROKER_URL``, ``MSK_API_TOKEN``, ``MSK_ALLOWED_HOSTS``, ...); keyword
        ``overrides`` (command-line flags) win. Empty variables count as unset."""
        e = os.environ if env is None else env
        values: dict[str, object] = {}
        for key in cls.model_fields:
            value = e.get(f"MSK_{key.upper()}")
            if value:
                values[key] = value
        values.update({k: v for k, v in overrides.items() if v is not None})
        return cls.model_validate(values)
