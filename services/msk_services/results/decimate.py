"""Decimation that keeps the peaks: the one way every plotted series is thinned.

Picking every k-th sample drops a peak that falls between picks (Figure 10's fore-aft
force read 85-89 N at 100 fps where the result says 121 N). :func:`keep_extremes` instead
keeps, in every time bucket, the first frame and the frames of each series' minimum and
maximum, so a plot of the kept frames reaches every bucket's extremes exactly
(docs/decisions/0033-plots-keep-their-peaks.md).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def _columns(n: int, series: np.ndarray | Sequence[np.ndarray]) -> np.ndarray:
    """The series as one (n, m) float array."""
    parts = [series] if isinstance(series, np.ndarray) else list(series)
    cols = [np.asarray(s, dtype=np.float64).reshape(n, -1) for s in parts]
    return np.concatenate(cols, axis=1) if cols else np.zeros((n, 0))


def keep_extremes(time: np.ndarray, series: np.ndarray | Sequence[np.ndarray], *,
                  bucket_s: float) -> np.ndarray:
    """Sorted unique frame indices that thin ``time`` (n,), increasing, to about one
    frame per ``bucket_s`` seconds while keeping every series' extremes.

    A bucket runs from the first frame at or after ``t0 + k bucket_s`` to the first frame
    of the next bucket, both included. Kept are each bucket's first frame, the last frame
    and, for every column of ``series`` (arrays of n rows, any trailing shape), the frames
    of its minimum and maximum within each bucket where they lie inside it (an end frame
    wins ties; NaN is ignored).
    So over any run of buckets the kept frames reach the same minimum and maximum of
    every column as all frames; a column monotone within a bucket adds no frame there.
    ``bucket_s`` must be a positive number.
    """
    t = np.asarray(time, dtype=np.float64).reshape(-1)
    n = t.size
    if not (np.isfinite(bucket_s) and bucket_s > 0.0):
        raise ValueError(f"bucket_s must be a positive number, got {bucket_s}")
    if n <= 2:
        return np.arange(n)
    bucket = np.floor((t - t[0]) / bucket_s + 1e-9).astype(np.int64)
    starts = np.flatnonzero(np.r_[True, np.diff(bucket) != 0])
    ends = np.r_[starts[1:], n - 1]  # inclusive: the next bucket's first frame
    y = _columns(n, series)
    keep = [starts, np.array([n - 1])]
    if y.shape[1]:
        lo = np.where(np.isnan(y), np.inf, y)
        hi = np.where(np.isnan(y), -np.inf, y)
        cols = np.arange(y.shape[1])
        for s, e in zip(starts, ends, strict=True):
            if e - s > 1:  # an inner frame counts only where it beats both ends
                imin = s + np.argmin(lo[s:e + 1], axis=0)
                imax = s + np.argmax(hi[s:e + 1], axis=0)
                keep.append(imin[lo[imin, cols] < np.minimum(lo[s], lo[e])])
                keep.append(imax[hi[imax, cols] > np.maximum(hi[s], hi[e])])
    return np.unique(np.concatenate(keep))
