"""Batches and evaluations as JSON-safe payloads, exact to the bit.

Arrays travel as base64 of their little-endian float64 bytes (exact, and a
third the size of decimal text); outcomes as one float64 row each plus their
status and message strings. A lift-off time of None travels as NaN.
"""

from __future__ import annotations

import base64
from typing import Any

import numpy as np

from msk_services.evaluators import Batch, Evaluation
from msk_services.problem import Outcome, SimStatus

Payload = dict[str, Any]

CODEC_VERSION = 2
"""The payloads' layout; each carries it, and a payload of another version is refused by
name. 2: batches carry ``start_com_min`` and outcomes ``countermovement_m``
(docs/decisions/0045)."""


class CodecVersionError(ValueError):
    """A payload from a coordinator or worker of another release."""


def _check_version(p: Payload, what: str) -> None:
    got = p.get("codec", 1) if isinstance(p, dict) else None
    if got != CODEC_VERSION:
        raise CodecVersionError(
            f"{what} payload of codec version {got}, this process reads {CODEC_VERSION}: "
            "run the coordinator and the workers from the same release")

_OUTCOME_NUMBERS = ("objective", "jump_height_m", "penalty", "liftoff_time_s", "peak_vgrf_n",
                    "countermovement_m", "steps")


def encode_array(a: np.ndarray) -> Payload:
    """{"shape", "b64"} of a float64 array."""
    arr = np.ascontiguousarray(a, dtype="<f8")
    return {"shape": list(arr.shape), "b64": base64.b64encode(arr.tobytes()).decode("ascii")}


def decode_array(p: Payload) -> np.ndarray:
    """Inverse of ``encode_array`` (a writable float64 array)."""
    raw = base64.b64decode(p["b64"])
    return np.frombuffer(raw, dtype="<f8").reshape(p["shape"]).astype(np.float64)


def _opt(a: np.ndarray | None) -> Payload | None:
    return None if a is None else encode_array(np.asarray(a))


def _unopt(p: Payload | None) -> np.ndarray | None:
    return None if p is None else decode_array(p)


def encode_batch(batch: Batch, rows: np.ndarray | None = None) -> Payload:
    """The payload of ``batch``, or of its ``rows`` (indices) only."""

    def take(a: np.ndarray | None) -> np.ndarray | None:
        if a is None:
            return None
        a = np.asarray(a)
        return a if rows is None else a[rows]

    return {"codec": CODEC_VERSION,
            "controls": encode_array(take(batch.controls)),  # type: ignore[arg-type]
            "start_states": _opt(take(batch.start_states)),
            "start_times": _opt(take(batch.start_times)),
            "start_penalty": _opt(take(batch.start_penalty)),
            "start_peak": _opt(take(batch.start_peak)),
            "start_com_min": _opt(take(batch.start_com_min)),
            "save_states": bool(batch.save_states)}


def decode_batch(p: Payload) -> Batch:
    """Inverse of ``encode_batch``; ``CodecVersionError`` for another release's."""
    _check_version(p, "batch")
    return Batch(decode_array(p["controls"]), _unopt(p["start_states"]),
                 _unopt(p["start_times"]), _unopt(p["start_penalty"]),
                 _unopt(p["start_peak"]), bool(p["save_states"]),
                 _unopt(p["start_com_min"]))


def encode_evaluations(evs: list[Evaluation]) -> Payload:
    """Outcomes (and saved states where present) of ``evs``, in order."""
    numbers = np.array([[getattr(e.outcome, k) if getattr(e.outcome, k) is not None else np.nan
                         for k in _OUTCOME_NUMBERS] for e in evs], dtype=np.float64)
    return {"codec": CODEC_VERSION,
            "numbers": encode_array(numbers.reshape(len(evs), len(_OUTCOME_NUMBERS))),
            "status": [str(e.outcome.status) for e in evs],
            "message": [e.outcome.message for e in evs],
            "saved_states": [_opt(e.saved_states) for e in evs]}


def decode_evaluations(p: Payload) -> list[Evaluation]:
    """Inverse of ``encode_evaluations``; ``CodecVersionError`` for another release's."""
    _check_version(p, "result")
    numbers = decode_array(p["numbers"])
    out = []
    for row, status, message, saved in zip(numbers, p["status"], p["message"],
                                           p["saved_states"], strict=True):
        objective, height, penalty, liftoff, peak, dip, steps = (float(v) for v in row)
        outcome = Outcome(objective=objective, jump_height_m=height, penalty=penalty,
                          liftoff_time_s=None if np.isnan(liftoff) else liftoff,
                          peak_vgrf_n=peak, countermovement_m=dip,
                          status=SimStatus(status), message=str(message),
                          steps=int(steps))
        out.append(Evaluation(outcome, _unopt(saved)))
    return out
