"""The optimal jump as arrays for plots and a 3D replay, stored with the job.

``build_replay`` turns a recorded ``Trajectory`` into named float arrays (body
poses, muscle paths, foot forces, the plotted series) plus a small JSON-ready
``meta`` (names, static geometry, figure panels); the coordinator stores both as
job artifacts (``replay/<name>``, ``replay/meta``), so whoever serves them needs
no model. ``replay_json`` assembles the document of docs/api.md's ``Trajectory``
from them, at any frame rate up to the recorded one; every thinning keeps each bucket's
extremes of every plotted series (docs/decisions/0033). World frame: metres, y up.
"""

from __future__ import annotations

import io
import json
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from msk_model import kinematics
from msk_model.model import JumpModel
from msk_model.objective import liftoff_time
from msk_model.simulate import Trajectory
from msk_services.results.decimate import keep_extremes
from msk_services.results.paper import ANGLE_FIGURES

REPLAY_FPS = 500.0
"""The bucket rate the replay is stored at (2 ms buckets of the 1 kHz record)."""


def build_replay(model: JumpModel, traj: Trajectory, standing_com_height: float,
                 fps: float = REPLAY_FPS) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The replay arrays and the JSON-ready meta: frames in buckets of ``1 / fps`` (or
    every recorded frame, if the record is sparser), thinned by :func:`plotted_frames`
    so that every plotted series keeps each bucket's extremes. Muscle paths are padded to
    one point count by repeating each path's last point."""
    t = np.asarray(traj.time)
    dt = max(float(np.median(np.diff(t))), 1e-9) if t.size > 1 else 0.0
    step = max(1, round((1.0 / fps) / dt)) if t.size > 1 else 1
    cop, _ = kinematics.center_of_pressure(model, traj.q, traj.spring_force)
    full = {
        "time": t, "activation": np.asarray(traj.activation),
        "excitation": np.asarray(traj.excitation), "cop": cop,
        "foot_force": np.stack([traj.grf_right, traj.grf_left], axis=1),
        "grf": traj.grf_total, "com": np.asarray(traj.com),
        "com_vel": np.asarray(traj.com_vel), "com_acc": traj.com_acc,
        "q_paper": model.to_paper_units(np.asarray(traj.q)),
    }
    idx = (plotted_frames(full, model.muscle_names, model.coordinates, step * dt)
           if step > 1 else np.arange(t.size))
    poses = kinematics.poses(model, np.asarray(traj.q)[idx])
    arrays = {name: a[idx] for name, a in full.items()}
    arrays.update(body_pos=poses.body_pos, body_quat=poses.body_quat,
                  muscle_paths=poses.muscle_paths)
    lift = liftoff_time(traj)
    meta = {
        "fps": round(1.0 / (step * dt), 3) if t.size > 1 else 0.0,
        "liftoff_time_s": None if not np.isfinite(lift) else float(lift),
        "lifted_off": traj.result.liftoff_time is not None,
        "standing_com_height_m": float(standing_com_height),
        "muscles": list(model.muscle_names),
        "coordinates": list(model.coordinates),
        "bodies": kinematics.body_geometry(model),
        "figures": {key: {"title": title, "panels": [list(p) for p in panels]}
                    for key, _png, title, panels in ANGLE_FIGURES},
    }
    return arrays, meta


def _series(arrays: Mapping[str, np.ndarray], muscles: Sequence[str],
            coordinates: Sequence[str]) -> dict[str, dict[str, tuple[np.ndarray, int]]]:
    """docs/api.md's ``series`` over all frames of ``arrays``: group -> name ->
    (values (nframe,), decimals served)."""
    right = [(i, m[:-2]) for i, m in enumerate(muscles) if m.endswith("_r")]
    exc, act = np.asarray(arrays["excitation"]), np.asarray(arrays["activation"])
    grf, q = np.asarray(arrays["grf"]), np.asarray(arrays["q_paper"])
    return {
        "excitation": {n: (exc[:, i], 4) for i, n in right},
        "activation": {n: (act[:, i], 4) for i, n in right},
        "grf": {"vertical_n": (grf[:, 1], 2), "fore_aft_n": (grf[:, 0], 2),
                "lateral_n": (grf[:, 2], 2)},
        "com": {"height_m": (np.asarray(arrays["com"])[:, 1], 5),
                "velocity_m_s": (np.asarray(arrays["com_vel"])[:, 1], 4),
                "acceleration_m_s2": (np.asarray(arrays["com_acc"])[:, 1], 3)},
        "angles_deg": {c: (q[:, k], 5 if k < 3 else 3)  # q1-q3 in metres
                       for k, c in enumerate(coordinates)},
    }


def plotted_frames(arrays: Mapping[str, np.ndarray], muscles: Sequence[str],
                   coordinates: Sequence[str], bucket_s: float) -> np.ndarray:
    """Indices of the frames of ``arrays`` to keep in buckets of ``bucket_s``: every
    series of :func:`_series`, as served (rounded), keeps each bucket's minimum and
    maximum (``results.decimate.keep_extremes``)."""
    cols = [np.round(v, d) for group in _series(arrays, muscles, coordinates).values()
            for v, d in group.values()]
    return keep_extremes(np.asarray(arrays["time"]), cols, bucket_s=bucket_s)


def _rounded(a: np.ndarray, decimals: int) -> Any:
    """Nested lists of ``a`` rounded to ``decimals``; NaN and infinity become None."""
    r = np.round(np.asarray(a, dtype=np.float64), decimals)
    if np.isfinite(r).all():
        return r.tolist()
    obj = r.astype(object)
    obj[~np.isfinite(r)] = None
    return obj.tolist()


def replay_json(arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any], *,
                job_id: str, fps: float | None = None) -> dict[str, Any]:
    """docs/api.md's ``Trajectory`` from stored replay arrays, thinned to buckets of
    ``1 / fps`` (None: as stored) by :func:`plotted_frames`, so that every series keeps
    each bucket's extremes. Positions are rounded to 0.1 mm, angles to 0.001 deg."""
    t = np.asarray(arrays["time"])
    stored_fps = float(meta.get("fps") or 0.0)
    muscles: list[str] = list(meta["muscles"])
    step = 1
    idx = np.arange(t.size)
    if fps is not None and stored_fps > 0 and fps < stored_fps:
        step = max(1, round(stored_fps / fps))
        idx = plotted_frames(arrays, muscles, meta["coordinates"], step / stored_fps)

    def pick(name: str) -> np.ndarray:
        out: np.ndarray = np.asarray(arrays[name])[idx]
        return out

    series = {group: {name: _rounded(v[idx], d) for name, (v, d) in named.items()}
              for group, named in _series(arrays, muscles, meta["coordinates"]).items()}
    return {
        "job_id": job_id,
        "fps": round(stored_fps / step, 3) if stored_fps else 0.0,
        "liftoff_time_s": meta.get("liftoff_time_s"),
        "lifted_off": meta.get("lifted_off"),
        "standing_com_height_m": meta.get("standing_com_height_m"),
        "time": _rounded(t[idx], 4),
        "series": series,
        "figures": meta["figures"],
        "bodies": meta["bodies"],
        "frames": {"body_pos": _rounded(pick("body_pos"), 4),
                   "body_quat": _rounded(pick("body_quat"), 5)},
        "muscles": {"names": muscles, "paths": _rounded(pick("muscle_paths"), 4),
                    "activation": _rounded(pick("activation"), 3)},
        "feet": {"cop": _rounded(pick("cop"), 4), "force": _rounded(pick("foot_force"), 1)},
    }


def store_replay(put: Callable[[str, bytes], None], arrays: Mapping[str, np.ndarray],
                 meta: Mapping[str, Any]) -> None:
    """Save the replay through ``put(name, data)``: ``replay/<name>`` per array (float64,
    as .npy bytes) and ``replay/meta`` as UTF-8 JSON."""
    for name, a in arrays.items():
        put(f"replay/{name}", npy_bytes(np.asarray(a, dtype=np.float64)))
    put("replay/meta", json.dumps(meta).encode("utf-8"))


def load_replay(get: Callable[[str], bytes],
                names: Callable[[], list[str]]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The arrays and meta saved by :func:`store_replay` (``KeyError`` if none were)."""
    stored = [n for n in names() if n.startswith("replay/")]
    if "replay/meta" not in stored:
        raise KeyError("replay/meta")
    meta = json.loads(get("replay/meta").decode("utf-8"))
    arrays = {n[len("replay/"):]: npy_array(get(n)) for n in stored if n != "replay/meta"}
    return arrays, meta


def npy_bytes(a: np.ndarray) -> bytes:
    """``a`` as .npy file bytes (no pickle)."""
    buf = io.BytesIO()
    np.save(buf, a, allow_pickle=False)
    return buf.getvalue()


def npy_array(data: bytes) -> np.ndarray:
    """The array of .npy bytes, loaded without pickle."""
    return np.asarray(np.load(io.BytesIO(data), allow_pickle=False))
