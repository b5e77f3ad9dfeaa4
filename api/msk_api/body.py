"""ASGI middleware: a request body over the limit is answered 413, declared or streamed.

The body is read here in full (at most ``limit`` bytes) before the app sees it, so a
chunked body that grows past the limit is refused with 413 and never reaches FastAPI's
parser (which would turn the interruption into a 400). Requests that carry no body
(no Content-Length, no Transfer-Encoding: every GET, the event streams) pass straight
through.
"""

from __future__ import annotations

from starlette.datastructures import Headers
from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send

_BODY_HEADERS = frozenset({b"content-length", b"transfer-encoding"})


class BodyLimit:
    """Refuses bodies over ``limit`` bytes (413) and malformed Content-Length (400)."""

    def __init__(self, app: ASGIApp, limit: int) -> None:
        self.app, self.limit = app, limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        raw: list[tuple[bytes, bytes]] = list(scope.get("headers") or [])
        if not any(k in _BODY_HEADERS for k, _ in raw):  # no body: a GET, an event stream
            await self.app(scope, receive, send)
            return
        declared = Headers(raw=raw).get("content-length")
        if declared is not None:
            if not (declared.isascii() and declared.isdigit()):
                await _error(400, "Content-Length is not a number")(scope, receive, send)
                return
            if int(declared) > self.limit:
                await self._too_large(scope, receive, send)
                return
        body = await self._read(receive)
        if body is None:  # the client went away mid-body: nothing to answer
            return
        if len(body) > self.limit:
            await self._too_large(scope, receive, send)
            return
        replayed = False

        async def replay() -> Message:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    async def _read(self, receive: Receive) -> bytes | None:
        """The whole body, stopping as soon as it exceeds the limit (then longer than the
        limit); None when the client disconnects first."""
        chunks: list[bytes] = []
        size = 0
        while True:
            message = await receive()
            if message["type"] == "http.disconnect":
                return None
            chunk = message.get("body", b"")
            size += len(chunk)
            chunks.append(chunk)
            if size > self.limit or not message.get("more_body", False):
                return b"".join(chunks)

    async def _too_large(self, scope: Scope, receive: Receive, send: Send) -> None:
        await _error(413, f"request body larger than {self.limit} bytes")(scope, receive, send)


def _error(code: int, detail: str) -> JSONResponse:
    return JSONResponse({"detail": detail}, status_code=code)
