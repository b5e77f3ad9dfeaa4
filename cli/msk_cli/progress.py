"""The progress of a solve on stderr: a bar on a terminal, one line per iteration elsewhere.

On a terminal that reports its width, a tqdm bar at most :data:`MAX_COLUMNS` wide (the
terminal's width when narrower) shows iterations, time and the latest objective and
jump height. When stderr is not a terminal (a pipe, a file, a CI log) or the terminal
reports 0 columns, each iteration prints one line with the objective, jump height, step,
trust radius and seconds per iteration.
"""

from __future__ import annotations

import os
import sys
from typing import Any, Protocol, TextIO

MAX_COLUMNS = 80
NAME_CHARS = 12
"""The spec's name is cut to this many characters in the bar and the lines."""


class IterationReport(Protocol):
    """What the reporter reads of an iteration (``msk_services.iteration.Iteration``)."""

    @property
    def iteration(self) -> int: ...
    @property
    def objective(self) -> float: ...
    @property
    def jump_height_m(self) -> float: ...
    @property
    def step_norm(self) -> float: ...
    @property
    def trust_radius(self) -> float: ...
    @property
    def iteration_s(self) -> float: ...


def terminal_columns(stream: TextIO) -> int:
    """The width of the terminal ``stream`` writes to; 0 when it is not a terminal or
    the terminal does not say."""
    try:
        if not stream.isatty():
            return 0
        return os.get_terminal_size(stream.fileno()).columns
    except (OSError, ValueError, AttributeError):
        return 0


def iteration_line(name: str, total: int, p: IterationReport) -> str:
    """One iteration as one line, e.g. ``quick 3/10: obj 0.0957 m, jump 14.5 cm,
    step 0.012, radius 0.2, 4.2 s/it``."""
    return (f"{name[:NAME_CHARS]} {p.iteration}/{total}: obj {p.objective:.4f} m, "
            f"jump {100 * p.jump_height_m:.1f} cm, step {p.step_norm:.2g}, "
            f"radius {p.trust_radius:.2g}, {p.iteration_s:.1f} s/it")


class SolveProgress:
    """Shows ``update(p)`` for each iteration of a solve of ``total`` iterations."""

    def __init__(self, name: str, total: int, *, quiet: bool = False,
                 stream: TextIO | None = None) -> None:
        self.name = name
        self.total = total
        self.stream = stream if stream is not None else sys.stderr
        self.quiet = quiet
        columns = 0 if quiet else terminal_columns(self.stream)
        self._bar: Any = None
        if columns > 0:
            from tqdm import tqdm

            self._bar = tqdm(
                total=total, desc=name[:NAME_CHARS], unit="it", file=self.stream,
                ncols=min(columns, MAX_COLUMNS), dynamic_ncols=False, mininterval=0,
                bar_format="{desc}: {n_fmt}/{total_fmt} |{bar}| {elapsed}<{remaining}"
                           "{postfix}")

    @property
    def bar(self) -> bool:
        """Whether a bar is shown (else lines, or nothing when quiet)."""
        return self._bar is not None

    def update(self, p: IterationReport) -> None:
        """Show iteration ``p``."""
        if self.quiet:
            return
        if self._bar is None:
            print(iteration_line(self.name, self.total, p), file=self.stream, flush=True)
            return
        self._bar.set_postfix_str(
            f"obj {p.objective:.4f} m, jump {100 * p.jump_height_m:.1f} cm", refresh=False)
        self._bar.update(max(0, p.iteration - self._bar.n))

    def close(self) -> None:
        """End the bar (a newline after it); idempotent."""
        if self._bar is not None:
            self._bar.close()
