"""Overlay the variants of a solved study (``msk study SPEC --out DIR``) up to lift-off:
total vertical ground force (the paper's Figure 10), and the right HAMS and GAS
activations (the knee flexors of the rise-time what-if), the subjects' 0.30 s lift-off
dashed. Usage: ``python tools/study_overlay.py DIR OUT.png``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

PANELS = (("vertical ground force (Fig. 10)", "N"), ("HAMS activation", ""),
          ("GAS activation", ""))


def overlay(study_dir: Path, out: Path) -> None:
    """One line per variant folder (``NN-<overrides>``) that holds a result with lift-off."""
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for folder in sorted(p for p in study_dir.iterdir() if p.name[:2].isdigit()):
        result = json.loads((folder / "result.json").read_text())
        if result.get("liftoff_time_s") is None:
            continue
        t = pd.read_csv(folder / "trajectory.csv")
        t = t[t["time"] <= result["liftoff_time_s"] + 1e-3]
        label = folder.name.split("-", 1)[1]
        axes[0].plot(t["time"], t["grf_r_y"] + t["grf_l_y"], label=label)
        axes[1].plot(t["time"], t["activation_HAMS_r"], label=label)
        axes[2].plot(t["time"], t["activation_GAS_r"], label=label)
    for ax, (title, unit) in zip(axes, PANELS, strict=True):
        ax.set_title(title)
        ax.set_xlabel("time from the start (s), to lift-off")
        ax.set_ylabel(unit)
        ax.axvline(0.30, color="grey", ls="--", lw=1)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=100)


if __name__ == "__main__":
    overlay(Path(sys.argv[1]), Path(sys.argv[2]))
