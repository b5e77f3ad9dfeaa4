"""Every output of a solved jump in one folder: the exports, ``history.json``,
``metrics.json`` and (optionally) the report."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from msk_model.model import JumpModel
from msk_model.simulate import Trajectory
from msk_services.results.exports import export_texts, write_exports
from msk_services.results.metrics import jump_metrics
from msk_services.results.report import write_report


def jsonable(x: Any) -> Any:
    """``json.dumps`` default for numpy values and paths."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"not JSON serializable: {type(x).__name__}")


def write_outputs(outdir: Path, model: JumpModel, traj: Trajectory, node_times: np.ndarray,
                  node_values: np.ndarray, history: Sequence[Mapping[str, Any]],
                  metrics: Mapping[str, Any], *, exports: Mapping[str, str] | None = None,
                  report: bool = True) -> None:
    """Write into ``outdir`` (created if missing) the ``exports`` (file name -> text;
    computed when None), ``history.json``, ``metrics.json`` and, with ``report``,
    ``report.html`` and its PNGs."""
    out = Path(outdir)
    texts = exports if exports is not None else export_texts(model, traj, node_times,
                                                             node_values)
    write_exports(out, texts)
    (out / "history.json").write_text(
        json.dumps([dict(h) for h in history], indent=1, default=jsonable, allow_nan=True))
    (out / "metrics.json").write_text(json.dumps(metrics, indent=1, default=jsonable))
    if report:
        write_report(out, model, traj, node_times, node_values, history, metrics)


def write_all(outdir: Path, model: JumpModel, traj: Trajectory, node_times: np.ndarray,
              node_values: np.ndarray, history: Sequence[Mapping[str, Any]],
              standing_com_height: float, *, report: bool = True) -> dict[str, Any]:
    """:func:`write_outputs` for a recorded jump, its metrics computed here
    (``jump_metrics``, which it returns)."""
    metrics = jump_metrics(model, traj, standing_com_height)
    write_outputs(outdir, model, traj, node_times, node_values, history, metrics,
                  report=report)
    return metrics
