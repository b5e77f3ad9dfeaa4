"""Rows of the SQL job store to values and back: a jobs row to a ``Job`` (one that
does not parse reads as ``invalid``, docs/decisions/0023-poison-proof-specs.md), an
``Iteration`` to an iterations row (finite ``ITERATION_COLUMNS`` as columns, the rest
as JSON) and back, and artifact bytes to a stored blob and back.
"""

from __future__ import annotations

import io
import json
import math
import zlib
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import numpy as np
from pydantic import ValidationError

from msk_services.iteration import Iteration
from msk_services.jobs import Job, JobError, JobStatus
from msk_services.spec import ProblemSpec
from msk_services.sqltables import ITERATION_COLUMNS

INT32 = 2**31 - 1  # the iteration column's range on every backend
BYTES = "bytes+zlib"
"""The ``dtype`` column of an artifact stored as bytes (older versions stored .npz
arrays and named their numpy dtype there)."""


def _spec_problem(exc: ValidationError) -> str:
    """A short account of why a stored spec does not validate (no input echoed)."""
    errors = exc.errors()
    parts = [f"{'.'.join(str(p) for p in e['loc']) or '(spec)'}: {e['msg']}"
             for e in errors[:3]]
    more = f" (and {len(errors) - 3} more)" if len(errors) > 3 else ""
    return "spec: " + "; ".join(parts) + more


def _time(value: Any, name: str, problems: list[str], *, required: bool = False
          ) -> float | None:
    """A stored timestamp as a finite float (None if missing); problems noted."""
    if value is None and not required:
        return None
    if isinstance(value, int | float) and not isinstance(value, bool) \
            and math.isfinite(value):
        return float(value)
    problems.append(f"{name}: not a finite number")
    return 0.0 if required else None


@lru_cache(maxsize=256)
def _parse_spec(text: str) -> ProblemSpec | str:
    """The spec in ``text``, or why it does not parse (specs are frozen: shared safely;
    a watched job's row is read every poll, its spec parsed once; 256 specs, at most
    ~0.2 MB each with a full initial guess)."""
    try:
        return ProblemSpec.model_validate_json(text)
    except ValidationError as exc:
        return _spec_problem(exc)


def job_from_row(row: Sequence[Any]) -> Job:
    """The ``Job`` of a jobs row (``JOB_COLUMNS`` order); a row that does not parse
    gives a job with status ``invalid`` and the reasons in ``error``."""
    (jid, name, spec, status, created, started, finished, message, result,
     cancel, owner, error, heartbeat, updated) = row
    problems: list[str] = []
    try:
        state = JobStatus(status)
    except ValueError:
        state = JobStatus.INVALID
        problems.append(f"status {status!r} is not one of {', '.join(JobStatus)}")
    parsed = _parse_spec(spec) if isinstance(spec, str) else "spec: not JSON text"
    if isinstance(parsed, str):
        problems.append(parsed)
    outcome: dict[str, Any] | None = None
    if result is not None:
        try:
            loaded = json.loads(result)
        except (ValueError, RecursionError) as exc:
            problems.append(f"result: not JSON ({type(exc).__name__})")
        else:
            if isinstance(loaded, dict):
                outcome = loaded
            else:
                problems.append("result: not a JSON object")
    times = {"created_at": _time(created, "created_at", problems, required=True),
             "started_at": _time(started, "started_at", problems),
             "finished_at": _time(finished, "finished_at", problems),
             "heartbeat_at": _time(heartbeat, "heartbeat_at", problems),
             "updated_at": _time(updated, "updated_at", problems)}
    if problems:
        state = JobStatus.INVALID
        error = "this job's stored record does not parse: " + "; ".join(problems)
    return Job(id=str(jid), name=str(name), spec=str(spec), status=state,
               created_at=times["created_at"] or 0.0, started_at=times["started_at"],
               finished_at=times["finished_at"], message=str(message or ""),
               result=outcome, cancel_requested=bool(cancel),
               owner=owner if isinstance(owner, str) else None, error=error,
               heartbeat_at=times["heartbeat_at"], updated_at=times["updated_at"],
               parsed_spec=parsed if isinstance(parsed, ProblemSpec) and not problems else None)


def plausible_id(job_id: object) -> bool:
    """Whether ``job_id`` could name a stored job (the column holds 32 characters)."""
    return isinstance(job_id, str) and 0 < len(job_id) <= 32 and "\x00" not in job_id


def _extra(text: Any) -> dict[str, Any]:
    """The JSON ``extra`` of an iteration row; one that does not parse says so."""
    try:
        loaded = json.loads(text)
    except (TypeError, ValueError, RecursionError):
        return {"invalid": "this iteration's stored record does not parse"}
    return loaded if isinstance(loaded, dict) else {"invalid": "not a JSON object"}


def iteration_values(job_id: str, record: Iteration) -> dict[str, Any]:
    """The iterations row of ``record``: finite column fields as columns, every other
    field in the JSON ``extra``, the iterate as little-endian float64 bytes."""
    values: dict[str, Any] = {"job_id": job_id, "iteration": record.iteration}
    extra: dict[str, Any] = {}
    for key, value in record.to_dict().items():
        if key == "iteration":
            continue
        if key in ITERATION_COLUMNS and isinstance(value, float) and math.isfinite(value):
            values[key] = float(value)  # a numpy float is not every driver's
        else:
            extra[key] = value
    for key in ITERATION_COLUMNS:
        values.setdefault(key, None)
    values["extra"] = json.dumps(extra)
    values["iterate"] = (None if record.iterate is None else
                         np.ascontiguousarray(record.iterate, dtype="<f8").ravel().tobytes())
    return values


def iteration_of_row(row: Sequence[Any]) -> Iteration:
    """The record of an iterations row (``iteration``, the columns, ``extra``)."""
    data: dict[str, Any] = {"iteration": row[0]}
    data.update({c: v for c, v in zip(ITERATION_COLUMNS, row[1:-1], strict=True)
                 if v is not None})
    data.update(_extra(row[-1]))
    return Iteration.from_dict(data)


def artifact_blob(data: bytes) -> bytes:
    """How ``data`` is stored (compressed)."""
    return zlib.compress(bytes(data))


def artifact_bytes(job_id: str, name: str, dtype: str, blob: bytes) -> bytes:
    """The bytes of a stored artifact. An older version's .npz array reads as what
    its successor would store: uint8 text as its bytes, any other array as .npy
    bytes (loaded and written without pickle)."""
    if dtype == BYTES:
        return zlib.decompress(blob)
    try:
        loaded = np.load(io.BytesIO(blob), allow_pickle=False)
        if not isinstance(loaded, np.lib.npyio.NpzFile):
            raise ValueError("not an .npz archive")
        with loaded as npz:
            array = np.asarray(npz["array"])
    except (ValueError, KeyError, OSError, EOFError) as exc:
        raise JobError(f"artifact {name!r} of job {job_id!r} cannot be loaded "
                       f"without pickle: {exc}") from exc
    if array.dtype == np.uint8 and array.ndim == 1:
        return array.tobytes()
    buf = io.BytesIO()
    np.save(buf, array, allow_pickle=False)
    return buf.getvalue()
