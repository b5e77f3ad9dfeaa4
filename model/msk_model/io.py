"""Reading excitations and writing trajectories as CSV."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from msk_model import muscles
from msk_model.model import JumpModel, ModelError
from msk_model.simulate import Excitations, Trajectory


def read_excitations(path: Path, model: JumpModel) -> Excitations:
    """Excitations from a CSV with a ``time`` column and either the 27 actuator
    names (applied to both sides) or the 54 side-suffixed names."""
    try:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    except OSError as exc:
        raise ModelError(f"excitations file {path}: {exc.strerror}") from exc
    if len(rows) < 2:
        raise ModelError(f"excitations file {path}: needs a header and at least one row")
    header = [h.strip() for h in rows[0]]
    if "time" not in header:
        raise ModelError(f"excitations file {path}: no 'time' column")
    cols = [h for h in header if h != "time"]
    known27, known54 = set(muscles.ACTUATORS), set(model.muscle_names)
    unknown = [c for c in cols if c not in known27 and c not in known54]
    if unknown:
        raise ModelError(f"excitations file {path}: unknown muscle column(s) {unknown}; "
                         f"use the 27 names of Table III or the 54 suffixed _r/_l")
    try:
        data = np.array([[float(x) for x in r] for r in rows[1:] if r], dtype=np.float64)
    except ValueError as exc:
        raise ModelError(f"excitations file {path}: non-numeric value ({exc})") from exc
    if data.shape[1] != len(header):
        raise ModelError(f"excitations file {path}: rows must have {len(header)} values")
    t = data[:, header.index("time")]
    return Excitations(t, _muscle_columns(path, model, header, data))


def _muscle_columns(path: Path, model: JumpModel, header: list[str], data: np.ndarray
                    ) -> np.ndarray:
    """The (nrow, 54) excitations of ``data`` in ``model.muscle_names`` order, from all 27
    actuator columns (both sides alike) or all 54 sided ones."""
    cols = [h for h in header if h != "time"]
    known27, known54 = set(muscles.ACTUATORS), set(model.muscle_names)
    values = np.zeros((data.shape[0], model.nmuscle))
    if set(cols) == known27 and len(cols) == 27:
        for j, name in enumerate(model.muscle_names):
            values[:, j] = data[:, header.index(name[:-2])]
    elif set(cols) == known54 and len(cols) == 54:
        for j, name in enumerate(model.muscle_names):
            values[:, j] = data[:, header.index(name)]
    else:
        missing = sorted(known27 - set(cols)) if not (set(cols) & known54) else sorted(
            known54 - set(cols))
        raise ModelError(f"excitations file {path}: give all 27 or all 54 muscles; "
                         f"missing {missing}")
    return values


def trajectory_columns(model: JumpModel) -> list[str]:
    """Column names of ``write_trajectory_csv``."""
    cols = ["time"] + [f"q{i + 1}" for i in range(23)] + list(model.coordinates)
    for side in ("r", "l"):
        cols += [f"grf_{side}_x", f"grf_{side}_y", f"grf_{side}_z"]
    cols += ["com_x", "com_y", "com_z", "com_vx", "com_vy", "com_vz"]
    cols += [f"activation_{n}" for n in model.muscle_names]
    cols += [f"force_{n}" for n in model.muscle_names]
    return cols


def trajectory_table(model: JumpModel, tr: Trajectory) -> np.ndarray:
    """The values of ``trajectory.csv``, (nframe, len(:func:`trajectory_columns`)): time,
    q1..q23 in metres and degrees, the same under their names, per-foot ground forces (N),
    centre of mass (m, m/s), activations, forces (N)."""
    qp = model.to_paper_units(tr.q)
    return np.column_stack([tr.time, qp, qp, tr.grf_right, tr.grf_left, tr.com, tr.com_vel,
                            tr.activation, tr.force])


def trajectory_csv_text(model: JumpModel, tr: Trajectory) -> str:
    """The trajectory as CSV text, one ``\\n``-terminated line per row: q1..q23 in metres
    and degrees, then named aliases, per-foot ground forces (N), centre of mass (m, m/s),
    activations, forces (columns: :func:`trajectory_columns`)."""
    table = trajectory_table(model, tr)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(trajectory_columns(model))
    for row in table:
        w.writerow([f"{x:.9g}" for x in row])
    return buf.getvalue()


def write_trajectory_csv(path: Path, model: JumpModel, tr: Trajectory) -> None:
    """Write :func:`trajectory_csv_text` with the CSV standard's line ends (CRLF)."""
    Path(path).write_text(trajectory_csv_text(model, tr), newline="\r\n")


def finite_or_none(value: Any) -> Any:
    """``value`` with every NaN and infinity (in dicts, lists and tuples too) as None, so
    that strict JSON (``allow_nan=False``) can carry it."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_or_none(v) for v in value]
    return value
