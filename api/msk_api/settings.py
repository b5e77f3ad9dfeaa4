"""What ``msk serve`` is configured with: the shared ``msk_services.settings.Settings``
(data directory, database, run directories, broker) and the API's own limits, read
from the environment once, at the entry point (``ApiSettings.from_env``)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from msk_services.settings import Settings


class ApiSettings(Settings):
    """The API's settings. Defaults live here and in ``Settings``; ``from_env`` applies
    ``MSK_*`` overrides (``MSK_API_TOKEN``, ``MSK_ALLOWED_HOSTS``, ...)."""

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
