"""``comparison.png`` of a study: every variant's jump and lift-off side by side, beside
the paper's model and its subjects, then each measure against each swept parameter.

A one-at-a-time study (each variant changes something else) has nothing to draw a
measure against, so its figure is the per-variant bars alone; a sweep (the activation
rise study) adds a row per parameter it sets to two values or more.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from msk_services.results.paper import PAPER
from msk_services.studies.views import MEASURES

# how each measure is shown: factor from SI, unit, decimals
SHOWN = {"jump_height_m": (100.0, "cm", 1), "liftoff_time_s": (1.0, "s", 3)}
MAX_SWEPT_ROWS = 6  # rows of "measure against parameter" at most; the CSV has the rest


def variant_label(row: dict[str, Any], parameters: list[str]) -> str:
    """``N: path=value, ...`` of what the variant sets; ``N: base spec`` for none."""
    set_here = [(p, row[p]) for p in parameters if row.get(p) is not None]
    text = ", ".join(f"{p}={_short(v)}" for p, v in set_here)
    return f"{row['position']}: {text or 'base spec'}"


def panels(table: dict[str, Any]) -> list[tuple[str, str]]:
    """(parameter or ``"variants"``, measure) of each panel, row by row, two a row."""
    swept = table["swept"][:MAX_SWEPT_ROWS]
    return [(p, m) for p in ("variants", *swept) for m in MEASURES]


def draw(table: dict[str, Any], path: Path) -> None:
    """Write the figure of ``table`` (``studies.views.comparison``) to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = table["rows"]
    layout = panels(table)
    n_rows = len(layout) // len(MEASURES)
    bar_height = max(2.4, 0.32 * len(rows) + 1.2)
    fig, axes = plt.subplots(n_rows, len(MEASURES), squeeze=False, layout="constrained",
                             figsize=(13.0, bar_height + 3.0 * (n_rows - 1)),
                             gridspec_kw={"height_ratios": [bar_height] + [3.0] * (n_rows - 1)})
    for k, (param, measure) in enumerate(layout):
        ax = axes[k // len(MEASURES)][k % len(MEASURES)]
        if param == "variants":
            _bars(ax, rows, table["parameters"], measure)
        else:
            _against(ax, table["series"][param], param, measure)
    fig.suptitle(table["name"])
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _bars(ax: Any, rows: list[dict[str, Any]], parameters: list[str], measure: str) -> None:
    """One horizontal bar per variant (first at the top), the paper's model and the
    subjects' range or mean as references."""
    scale, unit, decimals = SHOWN[measure]
    ref = PAPER[measure]
    ys = list(range(len(rows)))
    values = [None if r.get("no_liftoff") else r[measure] for r in rows]
    marks = [ref["model"], ref["subjects_max"], ref["subjects_mean"]]
    finite = [scale * v for v in [*values, *marks] if v is not None]
    lo = 0.8 * min(finite)  # the scale starts here, not at zero: the bars start with it
    ax.barh(ys, [0.0 if v is None else scale * v - lo for v in values], left=lo,
            color="#2b6cb0")
    for y, v, r in zip(ys, values, rows, strict=True):
        empty = " no lift-off" if r.get("no_liftoff") else " no result"
        ax.text(lo if v is None else scale * v, y,
                empty if v is None else f" {scale * v:.{decimals}f}", va="center", fontsize=8)
    ax.set_yticks(ys, [variant_label(r, parameters) for r in rows], fontsize=8)
    ax.set_ylim(len(rows) + 1.6, -0.6)  # first variant on top, room below for the legend
    if ref["subjects_min"] is not None and ref["subjects_max"] is not None:
        ax.axvspan(scale * ref["subjects_min"], scale * ref["subjects_max"], color="grey",
                   alpha=0.15, label="subjects' range")
    if ref["subjects_mean"] is not None:
        ax.axvline(scale * ref["subjects_mean"], color="grey", ls="--", lw=1,
                   label=f"subjects' mean ({scale * ref['subjects_mean']:g} {unit})")
    ax.axvline(scale * ref["model"], color="#c05621", lw=1.2,
               label=f"paper's model ({scale * ref['model']:g} {unit})")
    ax.set_xlim(lo, 1.08 * max(finite))
    ax.set_xlabel(f"{ref['label']} ({unit})")
    ax.legend(fontsize=7, loc="lower right")


def _against(ax: Any, series: dict[str, list[Any]], param: str, measure: str) -> None:
    """A measure against a swept parameter: numbers on their axis, anything else as
    categories in variant order."""
    xs_raw = series["x"]
    numeric = all(isinstance(x, int | float) and not isinstance(x, bool) for x in xs_raw)
    xs = xs_raw if numeric else list(range(len(xs_raw)))
    scale, unit, _ = SHOWN[measure]
    pts = sorted((x, scale * y) for x, y in zip(xs, series[measure], strict=True)
                 if y is not None)
    ax.plot([x for x, _ in pts], [y for _, y in pts], "o-")
    if measure == "liftoff_time_s":
        mean = PAPER[measure]["subjects_mean"]
        ax.axhline(mean, color="grey", ls="--", lw=1, label=f"subjects ({mean:g} s)")
        ax.legend(fontsize=8)
    if not numeric:
        ax.set_xticks(xs, [_short(x) for x in xs_raw], rotation=30, fontsize=7)
    ax.set_xlabel(param)
    ax.set_ylabel(f"{'jump height' if measure == 'jump_height_m' else 'lift-off'} ({unit})")


def _short(value: Any, limit: int = 40) -> str:
    text = json.dumps(value) if isinstance(value, list | dict) else str(value)
    return text if len(text) <= limit else text[: limit - 1] + "…"
