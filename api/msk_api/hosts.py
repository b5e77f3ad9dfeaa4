"""ASGI middleware: only requests addressed to a configured host name are served.

A page on ``evil.example`` whose DNS name is made to point at 127.0.0.1 (DNS
rebinding) reaches a local server as a same-origin request; its ``Host`` header
still says ``evil.example``, and that is refused (400). The hosts are
the loopback names (always: a browser sends them only to a server on this machine)
and ``MSK_ALLOWED_HOSTS`` (comma-separated; ``*.example.org`` matches subdomains,
``*`` everything), by default the address the server binds, as Jupyter does
(docs/decisions/0024-who-may-write.md).
"""

from __future__ import annotations

import socket
from collections.abc import Iterable

from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Receive, Scope, Send

LOOPBACK = ("localhost", "127.0.0.1", "::1")
_WILDCARD_BINDS = ("", "0.0.0.0", "::")


def host_name(host: str) -> str:
    """The name in a ``Host`` header: without its port, brackets or trailing dot,
    lower case (``[::1]:8000`` -> ``::1``)."""
    host = host.strip().lower()
    if host.startswith("["):
        end = host.find("]")
        name = host[1:end] if end > 0 else host[1:]
    elif host.count(":") == 1:
        name = host.partition(":")[0]
    else:
        name = host  # a bare name, or an IPv6 address without brackets
    return name.rstrip(".")


def served_hosts(configured: Iterable[str] | None, bind: str | None) -> list[str]:
    """The loopback names and ``configured`` or, if that is None, the address ``bind``
    and, when that is a wildcard (0.0.0.0, ::), this machine's host name and the
    addresses it resolves to."""
    hosts = list(LOOPBACK)
    if configured is not None:
        return [*hosts, *configured]
    if bind is None:
        return hosts
    if bind not in _WILDCARD_BINDS:
        return [*hosts, host_name(bind)]
    names = {socket.gethostname(), socket.getfqdn()}
    for name in list(names):
        try:
            names.update(str(info[4][0]) for info in socket.getaddrinfo(name, None))
        except OSError:
            continue
    return [*hosts, *sorted(host_name(n) for n in names if n)]


class AllowedHosts:
    """Answers 400 to a request whose ``Host`` is not one of ``hosts``."""

    def __init__(self, app: ASGIApp, hosts: Iterable[str]) -> None:
        self.app = app
        names = [host_name(h) for h in hosts if h.strip()]
        self.any = "*" in names
        self.exact = frozenset(n for n in names if not n.startswith("*."))
        self.suffixes = tuple(n[1:] for n in names if n.startswith("*."))
        self._seen: dict[str, bool] = {}  # Host header -> allowed (a few values, in practice)

    def allows(self, host: str) -> bool:
        known = self._seen.get(host)
        if known is not None:
            return known
        name = host_name(host)
        verdict = self.any or name in self.exact or (bool(name) and name.endswith(self.suffixes))
        if len(self._seen) < 256:  # a flood of odd hosts is answered, not remembered
            self._seen[host] = verdict
        return verdict

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        host = next((v.decode("latin-1") for k, v in scope.get("headers") or ()
                     if k == b"host"), "")
        if self.any or self.allows(host):
            await self.app(scope, receive, send)
            return
        response = JSONResponse(
            {"detail": f"host {host!r} is not served here; the server's MSK_ALLOWED_HOSTS "
                       "lists the names it answers to"}, status_code=400)
        await response(scope, receive, send)
