"""The exports of a jump that other tools read: OpenSim Storage files and CSV, as text.

- ``excitations.csv``: the control nodes (``time`` + 54 muscles), readable by
  ``msk_model.io.read_excitations``;
- ``trajectory.csv``: ``msk_model.io.trajectory_csv_text``;
- ``coordinates.mot``: the 23 coordinates, OpenSim Storage (version 1), degrees;
- ``activations.sto``, ``forces.sto``, ``grf.sto``: OpenSim Storage, radians/SI.

Each is built as text with ``\\n`` line ends (:func:`export_texts`); only writing it to a
file (:func:`write_exports`) gives ``trajectory.csv`` the CSV standard's CRLF.
World frame: x fore-aft (anterior positive), y up, z to the right.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from msk_model.io import trajectory_csv_text
from msk_model.kinematics import center_of_pressure
from msk_model.model import JumpModel, ModelError
from msk_model.simulate import Trajectory

EXPORTS = ("coordinates.mot", "activations.sto", "forces.sto", "grf.sto", "trajectory.csv",
           "excitations.csv")
"""The files other tools read (OpenSim, spreadsheets), by name."""

NEWLINES: Mapping[str, str] = {"trajectory.csv": "\r\n"}
"""Line ends of an export written to a file, where not ``\\n``."""


def _fmt(x: float) -> str:
    return f"{x:.10g}"


def storage_text(name: str, labels: Sequence[str], time: np.ndarray, table: np.ndarray, *,
                 in_degrees: bool) -> str:
    """An OpenSim Storage file (version 1): header, ``endheader``, tab-separated rows of
    ``time`` (nrow,) then ``labels`` (``table`` (nrow, len(labels))). ``nColumns`` counts
    the time column, as OpenSim writes it."""
    t = np.asarray(time, dtype=np.float64)
    v = np.asarray(table, dtype=np.float64).reshape(t.size, -1)
    if v.shape[1] != len(labels):
        raise ModelError(f"{name}: {len(labels)} labels for {v.shape[1]} columns")
    if not np.all(np.isfinite(v)) or not np.all(np.isfinite(t)):
        raise ModelError(f"{name}: values contain NaN or infinity")
    lines = [
        name, "version=1", f"nRows={t.size}", f"nColumns={len(labels) + 1}",
        f"inDegrees={'yes' if in_degrees else 'no'}", "",
        "Units are S.I. units (second, meters, Newtons, ...)",
        "If the header above contains a line with 'inDegrees', this indicates whether "
        "rotational values are in degrees (yes) or radians (no).",
        "", "endheader", "\t".join(["time", *labels]),
    ]
    lines += ["\t".join([_fmt(ti), *map(_fmt, row)]) for ti, row in zip(t, v, strict=True)]
    return "\n".join(lines) + "\n"


def read_storage(path: Path) -> tuple[dict[str, str], list[str], np.ndarray]:
    """Read a file of :func:`storage_text`: (header key=value pairs plus ``name``,
    column labels including ``time``, values (nRows, nColumns))."""
    lines = Path(path).read_text().splitlines()
    end = lines.index("endheader")
    header = {"name": lines[0]}
    for ln in lines[1:end]:
        if "=" in ln:
            k, _, val = ln.partition("=")
            header[k.strip()] = val.strip()
    labels = lines[end + 1].split("\t")
    rows = [[float(x) for x in ln.split("\t")] for ln in lines[end + 2:] if ln.strip()]
    return header, labels, np.array(rows, dtype=np.float64).reshape(len(rows), len(labels))


def excitations_csv(model: JumpModel, times: np.ndarray, node_values: np.ndarray) -> str:
    """The control nodes as CSV: a ``time`` column (s) then the 54 ``model.muscle_names``
    columns of ``node_values`` (nnode, 54), excitations in [0, 1]."""
    t = np.asarray(times, dtype=np.float64).reshape(-1)
    u = np.asarray(node_values, dtype=np.float64)
    if u.shape != (t.size, model.nmuscle):
        raise ModelError(f"node_values must have shape ({t.size}, {model.nmuscle}), "
                         f"got {u.shape}")
    lines = [",".join(["time", *model.muscle_names])]
    lines += [",".join([f"{ti:.9g}", *(f"{x:.9g}" for x in row)])
              for ti, row in zip(t, u, strict=True)]
    return "\n".join(lines) + "\n"


def coordinates_mot(model: JumpModel, traj: Trajectory) -> str:
    """The 23 coordinates as an OpenSim motion file (Storage version 1, name
    ``Coordinates``, ``inDegrees=yes``): ``time`` (s) then ``model.coordinates`` by name,
    the pelvis translations in metres and every angle in degrees. Loads with
    ``opensim.Storage`` and ``opensim.TimeSeriesTable``."""
    return storage_text("Coordinates", model.coordinates, traj.time,
                        model.to_paper_units(traj.q), in_degrees=True)


def grf_labels() -> list[str]:
    """Columns of ``grf.sto`` after ``time``: per foot (``r`` then ``l``) the force on the
    foot (N), its centre of pressure on the ground (m) and the moment about it (N m)."""
    out: list[str] = []
    for side in ("r", "l"):
        out += [f"ground_force_{side}_v{a}" for a in "xyz"]
        out += [f"ground_force_{side}_p{a}" for a in "xyz"]
        out += [f"ground_torque_{side}_{a}" for a in "xyz"]
    return out


def storage_texts(model: JumpModel, traj: Trajectory) -> dict[str, str]:
    """Three OpenSim Storage files (version 1, ``inDegrees=no``) by file name:

    - ``activations.sto`` (name ``Activations``): ``time`` + the 54 muscle names, in [0, 1];
    - ``forces.sto`` (name ``MuscleForces``): ``time`` + the 54 muscle names, musculotendon
      force in N;
    - ``grf.sto`` (name ``GroundReactions``): ``time`` + :func:`grf_labels`, the summed
      spring forces on each foot, centre of pressure and moment
      (``msk_model.kinematics.center_of_pressure``).
    """
    cop, moment = center_of_pressure(model, traj.q, traj.spring_force)
    cols = []
    for k, grf in enumerate((traj.grf_right, traj.grf_left)):
        cols += [grf, cop[:, k], moment[:, k]]
    return {
        "activations.sto": storage_text("Activations", model.muscle_names, traj.time,
                                        traj.activation, in_degrees=False),
        "forces.sto": storage_text("MuscleForces", model.muscle_names, traj.time, traj.force,
                                   in_degrees=False),
        "grf.sto": storage_text("GroundReactions", grf_labels(), traj.time,
                                np.column_stack(cols), in_degrees=False),
    }


def export_texts(model: JumpModel, traj: Trajectory, node_times: np.ndarray,
                 node_values: np.ndarray) -> dict[str, str]:
    """Every one of :data:`EXPORTS` as text, by file name."""
    texts = {"coordinates.mot": coordinates_mot(model, traj), **storage_texts(model, traj),
             "trajectory.csv": trajectory_csv_text(model, traj),
             "excitations.csv": excitations_csv(model, node_times, node_values)}
    return {name: texts[name] for name in EXPORTS}


def write_exports(outdir: Path, texts: Mapping[str, str]) -> dict[str, Path]:
    """Write ``texts`` (file name -> text) into ``outdir`` (created if missing), each with
    its :data:`NEWLINES`; returns the paths by file name."""
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {name: out / name for name in texts}
    for name, text in texts.items():
        paths[name].write_text(text, newline=NEWLINES.get(name))
    return paths


def write_excitations_csv(path: Path, model: JumpModel, times: np.ndarray,
                          node_values: np.ndarray) -> None:
    """Write :func:`excitations_csv` to ``path``."""
    Path(path).write_text(excitations_csv(model, times, node_values))


def write_mot(path: Path, model: JumpModel, traj: Trajectory) -> None:
    """Write :func:`coordinates_mot` to ``path``."""
    Path(path).write_text(coordinates_mot(model, traj))


def write_sto(path: Path, model: JumpModel, traj: Trajectory) -> dict[str, Path]:
    """Write :func:`storage_texts` into the folder ``path`` (created if missing); returns
    the files by kind (``activations``, ``forces``, ``grf``)."""
    files = write_exports(Path(path), storage_texts(model, traj))
    return {name.removesuffix(".sto"): p for name, p in files.items()}
