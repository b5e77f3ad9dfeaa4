"""Error bodies that always serialise: 422s that echo NaN, lone surrogates or huge
strings, and bodies the JSON parser could not read.

FastAPI's own 422 handler echoes each offending ``input``; a NaN or a lone surrogate
there makes the JSON encoder raise, and the client gets a 500 or a reset connection.
Here every echoed value is made JSON-safe first (non-finite numbers as the strings
``"NaN"``, ``"Infinity"``, ``"-Infinity"``; unencodable characters replaced; long
strings cut), and a body that is not JSON at all (invalid UTF-8, nesting too deep,
an integer of more digits than Python parses) is a 422 naming the body, not a 400.
"""

from __future__ import annotations

import math
from typing import Any

from fastapi import Request
from fastapi.exception_handlers import http_exception_handler
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from starlette.exceptions import HTTPException as StarletteHTTPException

ECHO_CHARS = 200
"""Longest string echoed back in an error (longer ones are cut, saying so)."""


def json_safe(value: Any, *, depth: int = 0) -> Any:
    """``value`` with everything strict JSON cannot hold made printable: non-finite
    floats as strings, lone surrogates replaced, long strings cut, unknown objects as
    their ``str``; nesting beyond 20 levels is elided."""
    if depth > 20:
        return "…"
    if isinstance(value, bool) or value is None or isinstance(value, int):
        return value
    if isinstance(value, float):
        if math.isfinite(value):
            return value
        return "NaN" if math.isnan(value) else ("Infinity" if value > 0 else "-Infinity")
    if isinstance(value, bytes):
        value = value.decode("utf-8", "replace")
    if isinstance(value, str):
        text = value.encode("utf-8", "replace").decode("utf-8")
        if len(text) > ECHO_CHARS:
            text = f"{text[:ECHO_CHARS]}… ({len(text)} characters)"
        return text
    if isinstance(value, dict):
        return {str(json_safe(k, depth=depth + 1)): json_safe(v, depth=depth + 1)
                for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v, depth=depth + 1) for v in value]
    return json_safe(str(value), depth=depth + 1)


def validation_entries(errors: Any) -> list[dict[str, Any]]:
    """FastAPI-style 422 entries (``loc``, ``msg``, ``type``, ``input``, ``ctx``), JSON-safe."""
    out = []
    for e in errors:
        entry = {"loc": json_safe(list(e.get("loc", ()))), "msg": json_safe(e.get("msg", "")),
                 "type": json_safe(e.get("type", "")), "input": json_safe(e.get("input"))}
        if e.get("ctx"):
            entry["ctx"] = json_safe(e["ctx"])
        out.append(entry)
    return out


async def validation_error(_request: Request, exc: Exception) -> Response:
    """The 422 of a request that failed validation, whatever it held."""
    assert isinstance(exc, RequestValidationError)
    return JSONResponse({"detail": validation_entries(exc.errors())}, status_code=422)


def _unreadable(cause: BaseException) -> str:
    if isinstance(cause, UnicodeDecodeError):
        return f"the body is not valid UTF-8 (byte {cause.start})"
    if isinstance(cause, RecursionError):
        return "the body is nested too deeply to parse"
    return f"the body is not JSON this server can read: {cause}"


async def http_error(request: Request, exc: Exception) -> Response:
    """HTTP errors as FastAPI answers them, except a body the parser could not read
    (FastAPI's 400 "error parsing the body"): 422 with the reason, as docs/api.md says."""
    assert isinstance(exc, StarletteHTTPException)
    cause = exc.__cause__
    if exc.status_code == 400 and isinstance(cause, ValueError | RecursionError):
        entry = {"loc": ["body"], "msg": json_safe(_unreadable(cause)), "type": "json_invalid",
                 "input": None}
        return JSONResponse({"detail": [entry]}, status_code=422)
    return await http_exception_handler(request, exc)
