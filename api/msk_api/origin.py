"""ASGI middleware: on a server without a token, no state change from another site.

A web page the user visits can send a ``no-cors`` POST to ``http://127.0.0.1:8000``;
the browser does not let it read the answer, but the request is made. Browsers say
where such a request comes from: ``Sec-Fetch-Site`` (``cross-site``, ``same-site``,
``same-origin`` or ``none``) and ``Origin``. A state-changing request (any method
but GET, HEAD and OPTIONS) is refused (403) when ``Sec-Fetch-Site`` is anything but
``same-origin`` or ``none``, or, without it, when ``Origin`` is not this server's own
``Host``. A request with neither header is not a browser's (curl, the CLI, scripts)
and passes. With ``MSK_API_TOKEN`` set the token already stops such pages (they cannot
read it or set the header), so the app adds this only to tokenless servers.
"""

from __future__ import annotations

from urllib.parse import urlsplit

from starlette.datastructures import Headers
from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Receive, Scope, Send

SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
_SAME_SITE_VALUES = frozenset({"same-origin", "none"})
_DEFAULT_PORTS = {"http": "80", "https": "443"}


def _authority(host: str, scheme: str) -> str:
    """``host[:port]`` lower case, without the scheme's default port."""
    host = host.strip().lower()
    port = _DEFAULT_PORTS.get(scheme)
    if port and host.endswith(f":{port}") and not host.endswith("]"):
        host = host[: -len(port) - 1]
    return host


def same_origin(origin: str, host: str) -> bool:
    """Whether an ``Origin`` header names the server that ``host`` (its ``Host``
    header) addresses. ``null`` (a sandboxed or file page) never does."""
    try:
        parts = urlsplit(origin.strip())
    except ValueError:
        return False
    if parts.scheme not in _DEFAULT_PORTS or not parts.netloc:
        return False
    return _authority(parts.netloc, parts.scheme) == _authority(host, parts.scheme)


def cross_site_reason(method: str, headers: Headers) -> str | None:
    """Why a request must be refused as cross-site (None: it may pass)."""
    if method.upper() in SAFE_METHODS:
        return None
    site = headers.get("sec-fetch-site")
    if site is not None:
        if site.strip().lower() in _SAME_SITE_VALUES:
            return None
        return f"Sec-Fetch-Site is {site!r}"
    origin = headers.get("origin")
    if origin is not None and not same_origin(origin, headers.get("host", "")):
        return f"Origin {origin!r} is not this server"
    return None


class CrossSiteWrites:
    """Answers 403 to state-changing requests a browser sent from another site."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and scope["method"] not in SAFE_METHODS:
            reason = cross_site_reason(scope["method"], Headers(scope=scope))
            if reason is not None:
                response = JSONResponse(
                    {"detail": f"cross-site request refused: {reason}; this server has no "
                               "token, so it takes state changes only from its own pages "
                               "and from clients that are not browsers"}, status_code=403)
                await response(scope, receive, send)
                return
        await self.app(scope, receive, send)
