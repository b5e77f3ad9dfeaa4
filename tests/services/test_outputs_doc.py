"""docs/outputs.md names every column of every export with a unit: the six files, the
trajectory JSON and the stored replay, as the exporters write them for a short real jump."""

from __future__ import annotations

import itertools
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from msk_model import JumpModel
from msk_model.posture import equilibrium, standing_com_height
from msk_model.simulate import Excitations, Trajectory, simulate
from msk_services.replay import build_replay, replay_json
from msk_services.results import EXPORTS, export_texts

DOC = Path(__file__).resolve().parents[2] / "docs" / "outputs.md"


@pytest.fixture(scope="module")
def traj(model: JumpModel) -> Trajectory:
    u = np.full((2, model.nmuscle), 0.3)
    return simulate(model, Excitations(np.array([0.0, 0.05]), u), equilibrium(model).state,
                    t_end=0.05, record_every=5)


def documented(model: JumpModel) -> dict[str, dict[str, str]]:
    """Section title -> documented column (placeholders expanded) -> unit."""
    values = {"<muscle>": list(model.muscle_names),
              "<name>": [m[:-2] for m in model.muscle_names if m.endswith("_r")],
              "<coordinate>": list(model.coordinates), "<n>": [str(i) for i in range(1, 24)],
              "<side>": ["r", "l"], "<a>": ["x", "y", "z"],
              "<figure>": ["fig12", "fig13", "fig14", "fig15"]}
    out: dict[str, dict[str, str]] = {}
    section = ""
    for line in DOC.read_text().splitlines():
        if line.startswith("## "):
            section = line[3:].strip()
            out[section] = {}
        m = re.match(r"\| `([^`]+)` \| ([^|]*) \|", line)
        if not section or not m:
            continue
        pattern, unit = m.group(1), m.group(2).strip()
        holes = re.findall(r"<[a-z]+>", pattern)
        for combo in itertools.product(*(values[h] for h in holes)):
            name = pattern
            for h, v in zip(holes, combo, strict=True):
                name = name.replace(h, v, 1)
            out[section][name] = unit
    return out


def _header(name: str, text: str) -> list[str]:
    lines = text.splitlines()
    if name.endswith((".mot", ".sto")):
        return lines[lines.index("endheader") + 1].split("\t")
    return lines[0].split(",")


def _paths(doc: Any, prefix: str = "") -> list[str]:
    """Dotted paths to the leaves of a JSON document (``[]`` for a list of objects)."""
    if isinstance(doc, dict):
        return [p for k, v in doc.items() for p in _paths(v, f"{prefix}{k}.")]
    if isinstance(doc, list) and doc and isinstance(doc[0], dict):
        return sorted({p for item in doc for p in _paths(item, f"{prefix[:-1]}[].")})
    return [prefix[:-1]]


def _assert_covered(section: str, columns: list[str], doc: dict[str, dict[str, str]]) -> None:
    assert section in doc, f"docs/outputs.md has no section {section!r}"
    missing = [c for c in columns if c not in doc[section]]
    assert not missing, f"{section}: undocumented columns {missing[:10]}"
    assert all(doc[section][c] for c in columns), f"{section}: a column without a unit"


def test_every_file_column_is_documented(model: JumpModel, traj: Trajectory) -> None:
    doc = documented(model)
    texts = export_texts(model, traj, np.array([0.0, 0.05]), np.zeros((2, model.nmuscle)))
    assert set(texts) == set(EXPORTS)
    for name, text in texts.items():
        _assert_covered(name, _header(name, text), doc)


def test_every_trajectory_json_and_replay_field_is_documented(
        model: JumpModel, traj: Trajectory) -> None:
    doc = documented(model)
    arrays, meta = build_replay(model, traj, standing_com_height(model))
    _assert_covered("Trajectory JSON", _paths(replay_json(arrays, meta, job_id="j", fps=100)),
                    doc)
    _assert_covered("Replay arrays", [*arrays, *(f"meta.{k}" for k in meta)], doc)


def test_a_placeholder_stands_for_what_the_files_hold(model: JumpModel) -> None:
    """The documented names are real ones: the doc cannot cover a column by a typo'd
    pattern that matches nothing."""
    doc = documented(model)
    assert "activation_GMAXL_r" in doc["trajectory.csv"]
    assert "ground_force_l_vy" in doc["grf.sto"]
    assert "series.angles_deg.knee_angle_r" in doc["Trajectory JSON"]
