"""Worker and coordinator settings: defaults in code, read from the environment
once, at an entry point (``from_env``), and turned into Celery configuration.

Environment (all optional except the broker where there is no local Redis):

- ``MSK_BROKER_URL``: Redis broker, default ``redis://127.0.0.1:6379/0``.
- ``MSK_RESULT_BACKEND``: Redis result backend, default the broker URL.
- ``MSK_QUEUE``: the simulation queue, default ``msk.simulations``.
- ``MSK_NAMESPACE``: prefix of every broker and result key, so that several
  deployments (or test runs) can share one Redis; default none.
- ``MSK_WORKER_THREADS``: simulation threads per worker process; default the
  process's cores divided by the worker's concurrency.
- ``MSK_TASK_TIME_LIMIT_S``: hard limit of one message's work (default 600 s;
  the soft limit is 90 % of it). Must stay below half the broker's visibility
  timeout (``MSK_VISIBILITY_TIMEOUT_S``, default 3600 s) so that a message
  still being worked on is never handed to a second worker by the broker.
- ``MSK_RESULT_EXPIRES_S``: results left uncollected expire after this (3600 s).
- ``MSK_MAX_STEPS_PER_SIMULATION``: a worker refuses a message whose spec asks for
  more integration steps per simulation (``time_limit_s / model.timestep_s``) than
  this (15 000, the API's default budget); ``MSK_MAX_SIMULATIONS_PER_MESSAGE``: or
  more simulations in one message than this (4096; the coordinator splits batches
  to fit). Workers check every message, whoever sent it.

Broker TLS: a ``rediss://`` URL verifies the server's certificate unless it says
otherwise (``ssl_cert_reqs=required`` is the default here, for the broker and the
result backend alike; ``ssl_ca_certs=/path/ca.pem`` names the CA, ``ssl_certfile``
and ``ssl_keyfile`` a client certificate). Passwords belong in the URL in the
environment (``MSK_BROKER_URL``), never on a command line, where ``ps`` shows them.
"""

from __future__ import annotations

import os
import re
import ssl
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import parse_qsl, urlsplit

from msk_services.settings import Settings, SettingsError

__all__ = ["DEFAULT_BROKER", "DEFAULT_QUEUE", "TASK_NAME", "SettingsError", "WorkerSettings",
           "tls_options"]

DEFAULT_BROKER = "redis://127.0.0.1:6379/0"
DEFAULT_QUEUE = "msk.simulations"
TASK_NAME = "msk.evaluate_batch"


def _redact(url: str) -> str:
    """``url`` without its password."""
    return re.sub(r"://([^:/@]*):[^@/]*@", r"://\1:***@", url)


_CERT_REQS = {"required": ssl.CERT_REQUIRED, "optional": ssl.CERT_OPTIONAL,
              "none": ssl.CERT_NONE, "cert_required": ssl.CERT_REQUIRED,
              "cert_optional": ssl.CERT_OPTIONAL, "cert_none": ssl.CERT_NONE}
_TLS_FILES = ("ssl_ca_certs", "ssl_certfile", "ssl_keyfile")


def tls_options(url: str) -> dict[str, Any] | None:
    """The TLS options of a ``rediss://`` URL for Celery (``broker_use_ssl``,
    ``redis_backend_use_ssl``): certificates are checked unless the URL's
    ``ssl_cert_reqs`` says otherwise; None for a URL without TLS."""
    parts = urlsplit(url)
    if parts.scheme != "rediss":
        return None
    query = dict(parse_qsl(parts.query))
    reqs = query.get("ssl_cert_reqs", "required")
    if reqs.lower() not in _CERT_REQS:
        raise SettingsError(f"ssl_cert_reqs must be required, optional or none, got {reqs!r}")
    options: dict[str, Any] = {"ssl_cert_reqs": _CERT_REQS[reqs.lower()]}
    options.update({k: query[k] for k in _TLS_FILES if query.get(k)})
    return options


@dataclass(frozen=True)
class WorkerSettings:
    """Everything a worker or a coordinator needs to reach the others."""

    broker_url: str = DEFAULT_BROKER
    result_backend: str | None = None
    queue: str = DEFAULT_QUEUE
    namespace: str = ""
    threads: int | None = None
    task_time_limit_s: float = 600.0
    visibility_timeout_s: float = 3600.0
    result_expires_s: float = 3600.0
    max_steps_per_simulation: int = 15_000
    max_simulations_per_message: int = 4096
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._check_urls()
        self._check_names_and_limits()

    def _check_urls(self) -> None:
        for name in ("broker_url", "result_backend"):
            url = getattr(self, name)
            if url is not None and not url.startswith(("redis://", "rediss://", "redis+socket://")):
                raise SettingsError(f"{name} must be a redis:// URL, got {url!r}")
            if url is not None:
                tls_options(url)  # an unknown ssl_cert_reqs is named now, not on first use

    def _check_names_and_limits(self) -> None:
        if not re.fullmatch(r"[A-Za-z0-9_.:-]+", self.queue):
            raise SettingsError(f"queue must be a plain name ([A-Za-z0-9_.:-]), got "
                                f"{self.queue!r}")
        if self.namespace and not re.fullmatch(r"[A-Za-z0-9_.-]+", self.namespace):
            raise SettingsError(f"namespace must be a plain name, got {self.namespace!r}")
        if self.threads is not None and self.threads < 1:
            raise SettingsError(f"threads must be >= 1, got {self.threads}")
        if not 0 < self.task_time_limit_s <= self.visibility_timeout_s / 2:
            raise SettingsError(
                f"task_time_limit_s ({self.task_time_limit_s}) must be positive and at most "
                f"half of visibility_timeout_s ({self.visibility_timeout_s})")
        if self.result_expires_s <= 0:
            raise SettingsError("result_expires_s must be positive")
        for name in ("max_steps_per_simulation", "max_simulations_per_message"):
            if getattr(self, name) < 1:
                raise SettingsError(f"{name} must be >= 1, got {getattr(self, name)}")

    @classmethod
    def from_env(cls, env: Mapping[str, str] | None = None, *, shared: Settings | None = None,
                 **overrides: Any) -> WorkerSettings:
        """Settings from ``env`` (default ``os.environ``): the broker from the process's
        ``shared`` settings (read from ``env`` when not given), the rest from the
        variables above; ``overrides`` that are not None win (command-line options)."""
        env = os.environ if env is None else env
        shared = Settings.from_env(env) if shared is None else shared
        values: dict[str, Any] = {}
        if shared.broker_url:
            values["broker_url"] = shared.broker_url
        names = {"result_backend": "MSK_RESULT_BACKEND",
                 "queue": "MSK_QUEUE", "namespace": "MSK_NAMESPACE"}
        for attr, var in names.items():
            if env.get(var):
                values[attr] = env[var]
        numbers = {"threads": ("MSK_WORKER_THREADS", int),
                   "task_time_limit_s": ("MSK_TASK_TIME_LIMIT_S", float),
                   "visibility_timeout_s": ("MSK_VISIBILITY_TIMEOUT_S", float),
                   "result_expires_s": ("MSK_RESULT_EXPIRES_S", float),
                   "max_steps_per_simulation": ("MSK_MAX_STEPS_PER_SIMULATION", int),
                   "max_simulations_per_message": ("MSK_MAX_SIMULATIONS_PER_MESSAGE", int)}
        for attr, (var, kind) in numbers.items():
            if env.get(var):
                try:
                    values[attr] = kind(env[var])
                except ValueError as exc:
                    raise SettingsError(f"{var} must be a number, got {env[var]!r}") from exc
        values.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**values)

    def to_env(self) -> dict[str, str]:
        """The environment that ``from_env`` reads back as these settings."""
        env = {"MSK_BROKER_URL": self.broker_url, "MSK_QUEUE": self.queue,
               "MSK_TASK_TIME_LIMIT_S": repr(self.task_time_limit_s),
               "MSK_VISIBILITY_TIMEOUT_S": repr(self.visibility_timeout_s),
               "MSK_RESULT_EXPIRES_S": repr(self.result_expires_s),
               "MSK_MAX_STEPS_PER_SIMULATION": str(self.max_steps_per_simulation),
               "MSK_MAX_SIMULATIONS_PER_MESSAGE": str(self.max_simulations_per_message)}
        if self.result_backend:
            env["MSK_RESULT_BACKEND"] = self.result_backend
        if self.namespace:
            env["MSK_NAMESPACE"] = self.namespace
        if self.threads is not None:
            env["MSK_WORKER_THREADS"] = str(self.threads)
        return env

    def check_broker(self, *, timeout_s: float = 2.0) -> None:
        """Raise SettingsError naming the URL when the broker or the result backend
        does not answer a PING within ``timeout_s``."""
        import redis

        for name, url in (("broker", self.broker_url), ("result backend", self.backend_url)):
            try:
                client = redis.Redis.from_url(url, socket_connect_timeout=timeout_s,
                                              socket_timeout=timeout_s)
                try:
                    client.ping()
                finally:
                    client.close()
            except (redis.RedisError, OSError, ValueError) as exc:
                raise SettingsError(f"cannot reach the {name} at {_redact(url)}: {exc}") from exc

    @property
    def backend_url(self) -> str:
        return self.result_backend or self.broker_url

    @property
    def key_prefix(self) -> str:
        return f"{self.namespace}:" if self.namespace else ""

    def celery_config(self) -> dict[str, Any]:
        """Celery settings (see docs/decisions/0011-celery.md for each choice)."""
        transport: dict[str, Any] = {"visibility_timeout": self.visibility_timeout_s}
        backend_transport: dict[str, Any] = {}
        if self.namespace:
            transport["global_keyprefix"] = self.key_prefix
            backend_transport["global_keyprefix"] = self.key_prefix
        tls: dict[str, Any] = {}
        broker_tls, backend_tls = tls_options(self.broker_url), tls_options(self.backend_url)
        if broker_tls is not None:  # kombu would otherwise skip the certificate check
            tls["broker_use_ssl"] = broker_tls
        if backend_tls is not None:  # Celery's backend would otherwise refuse to start
            tls["redis_backend_use_ssl"] = backend_tls
        return {
            "broker_url": self.broker_url,
            "result_backend": self.backend_url,
            "broker_transport_options": transport,
            "result_backend_transport_options": backend_transport,
            "broker_connection_retry_on_startup": True,
            # JSON only: a message is data (spec JSON, base64 arrays), never code
            "task_serializer": "json",
            "result_serializer": "json",
            "accept_content": ["json"],
            "result_accept_content": ["json"],
            # a message is acknowledged when its work is done, one at a time per process
            "task_acks_late": True,
            "worker_prefetch_multiplier": 1,
            # on Redis, prefetch counts are approximate: never reserve more than the pool
            "worker_disable_prefetch": True,
            # a crashed process fails its task (the coordinator resubmits), rather than
            # requeueing a message that may crash every worker it reaches
            "task_reject_on_worker_lost": False,
            "task_time_limit": self.task_time_limit_s,
            "task_soft_time_limit": 0.9 * self.task_time_limit_s,
            "result_expires": self.result_expires_s,
            "result_extended": False,
            "task_default_queue": self.queue,
            "task_create_missing_queues": True,
            "task_track_started": False,
            "worker_send_task_events": False,
            "worker_cancel_long_running_tasks_on_connection_loss": True,
            **tls,
            **dict(self.extra),
        }
