"""The bearer token of ``MSK_API_TOKEN``: any case of the scheme (RFC 7235), compared in
constant time."""

from __future__ import annotations

import hmac

from fastapi import HTTPException, status


def bearer_token(authorization: str | None) -> str | None:
    """The credentials of an ``Authorization: Bearer <token>`` header (the scheme in any
    case, any run of spaces after it); None for another scheme or none."""
    if not authorization:
        return None
    scheme, _, credentials = authorization.strip().partition(" ")
    if scheme.lower() != "bearer":
        return None
    return credentials.strip() or None


def token_matches(given: str | None, expected: str) -> bool:
    """Whether ``given`` is ``expected``, in time that does not depend on where they
    differ. Header text arrives as Latin-1, so both sides are compared as bytes."""
    if given is None:
        return False
    return hmac.compare_digest(given.encode("latin-1", "replace"), expected.encode("utf-8"))


def refuse_without(token: str | None, authorization: str | None) -> None:
    """Raise 401 unless ``authorization`` carries ``token``; None: no check."""
    if token is None:
        return
    if not token_matches(bearer_token(authorization), token):
        raise HTTPException(status.HTTP_401_UNAUTHORIZED,
                            "this server needs 'Authorization: Bearer <MSK_API_TOKEN>'",
                            headers={"WWW-Authenticate": "Bearer"})
