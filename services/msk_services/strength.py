"""The isometric strength report (``msk model strength``): the model's curves beside OpenSim
gait2392's and published young-male norms, as JSON and as one figure.

matplotlib is imported only by :func:`write_figure` (Agg canvas, no pyplot state).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from msk_model.strength import PROTOCOLS, Protocol, StrengthCurves, sided
from msk_model.strength_reference import SUBJECT_HEIGHT_M, YOUNG_MALES, gait2392

# What a positive coordinate value means, for the figure's axis labels.
_POSITIVE = {"hip_flexion": "flexion", "hip_adduction": "adduction",
             "knee_angle": "extension", "ankle_angle": "dorsiflexion",
             "lumbar_extension": "extension", "lumbar_bending": "bending right",
             "lumbar_rotation": "rotation left"}


def summary(curves: StrengthCurves, mass_kg: float) -> dict[str, Any]:
    """``curves.to_jsonable()`` plus ``reference``: per direction, gait2392's peak and the
    published peak (mean, SD, the angle of the curve's maximum) where there is one."""
    g2392 = gait2392()
    g = g2392["curves"]
    ref: dict[str, Any] = {}
    for name in curves.curves:
        entry: dict[str, Any] = {}
        if name in g:
            entry["gait2392"] = g[name]["peak"]
        norm = YOUNG_MALES.get(name)
        if norm is not None:
            mean, sd = norm.peak_nm(mass_kg)
            entry["young_males"] = {"torque_nm": round(mean, 2), "sd_nm": round(sd, 2),
                                    "angle_deg": round(norm.peak_angle_deg, 2)}
        ref[name] = entry
    out = curves.to_jsonable()
    out["reference"] = ref
    out["reference_sources"] = {
        "gait2392": g2392["source"] + "; " + g2392["includes"],
        "young_males": "Anderson, Madigan & Nussbaum (2007) J Biomech 40:3105, Table 3, "
                       f"males 18-25: c1 m g h with m = {mass_kg:.3f} kg (the model), "
                       f"h = {SUBJECT_HEIGHT_M} m (Anderson & Pandy's subjects); their own "
                       "postures",
    }
    return out


def _panel(ax: Any, prot: Protocol, curves: StrengthCurves, g: dict[str, Any], *,
           mass_kg: float) -> None:
    """One protocol's panel: the model's net torque, gait2392's and the young-male band."""
    base = prot.coordinate.removesuffix("_r")
    for k, direction in enumerate((prot.positive, prot.negative)):
        c = curves.curves[direction]
        first = k == 0  # one legend entry per source
        ax.plot(c.angle_deg, c.sign * c.torque_nm, color="k", lw=1.6,
                label="model (net, with ligaments)" if first else None)
        if direction in g:
            ax.plot(g[direction]["angle_deg"], c.sign * np.asarray(g[direction]["torque_nm"]),
                    color="tab:blue", lw=1.2, ls="--",
                    label="gait2392 (muscles)" if first else None)
        norm = YOUNG_MALES.get(direction.removesuffix("_knee0"))
        if norm is not None:
            x = np.linspace(prot.start_deg, prot.stop_deg, 121)
            lo = norm.torque_nm(x, mass_kg, c1=norm.c1_mean - norm.c1_sd)
            hi = norm.torque_nm(x, mass_kg, c1=norm.c1_mean + norm.c1_sd)
            ax.fill_between(x, c.sign * lo, c.sign * hi, color="tab:orange", alpha=0.25,
                            lw=0, label="young men (2007), mean +- 1 SD" if first else None)
            ax.plot(x, c.sign * norm.torque_nm(x, mass_kg), color="tab:orange", lw=1.0)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.margins(y=0.14)
    ax.grid(True, lw=0.3, alpha=0.5)
    held = ", ".join(f"{sided(k, curves.side)} {v:g}" for k, v in prot.posture_deg.items())
    ax.set_title(prot.name + (f" ({held})" if held else ""), fontsize=9)
    for y, va, text in ((0.97, "top", prot.positive), (0.03, "bottom", prot.negative)):
        ax.text(0.02, y, ("+ " if va == "top" else "- ") + text, transform=ax.transAxes,
                va=va, ha="left", fontsize=7.5, color="0.3")
    ax.set_xlabel(f"{sided(prot.coordinate, curves.side)} (deg, "
                  f"{_POSITIVE.get(base, '+')} +)", fontsize=8)
    ax.tick_params(labelsize=7.5)
    if ax.get_subplotspec().is_first_col():
        ax.set_ylabel("isometric torque (N m)", fontsize=8)


def write_figure(curves: StrengthCurves, path: Path, *, mass_kg: float) -> Path:
    """One panel per protocol: torque about the coordinate (positive direction up) against
    its angle, for the model, gait2392 and, where published, the young-male mean +- 1 SD."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    g = gait2392()["curves"]
    ncol = 4
    nrow = -(-len(PROTOCOLS) // ncol)
    fig = Figure(figsize=(4.0 * ncol, 3.3 * nrow), dpi=90)
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.05, right=0.99, bottom=0.08, top=0.86, wspace=0.25, hspace=0.45)
    axes = list(fig.subplots(nrow, ncol, squeeze=False).flat)
    for ax, prot in zip(axes, PROTOCOLS, strict=False):
        _panel(ax, prot, curves, g, mass_kg=mass_kg)
    for ax in axes[len(PROTOCOLS):]:
        ax.set_visible(False)
    handles, labels = fig.axes[0].get_legend_handles_labels()
    for ax in fig.axes[1:]:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.955),
               ncol=len(labels), fontsize=8.5, frameon=False)
    fig.suptitle("Maximum isometric joint torque about each coordinate, Appendix protocols "
                 f"(antagonists at a = {curves.a_min:g}; right side)", y=0.995, fontsize=10)
    path = Path(path)
    fig.savefig(path)
    return path
