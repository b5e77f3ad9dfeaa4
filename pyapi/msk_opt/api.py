"""The public Python API: :func:`load_spec`, :func:`examples`, :func:`solve` and the
:class:`Solution` it returns."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from functools import cached_property
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from msk_model.export import ExportFormat, export_model
from msk_model.io import trajectory_columns, trajectory_table
from msk_model.model import ModelError
from msk_model.objective import liftoff_time
from msk_model.simulate import Trajectory
from msk_services import spec as specs
from msk_services.evaluators import Evaluator, LocalEvaluator
from msk_services.iteration import Iteration as Progress
from msk_services.results.figures import paper_figures
from msk_services.solve import JumpSolution
from msk_services.solve import solve as solve_spec
from msk_services.spec import ProblemSpec

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

ProgressCallback = Callable[[Progress], bool | None]
"""Called after every SQP iteration; returning True stops after that iteration."""

_SUFFIXES = {".osim": ExportFormat.OSIM, ".xml": ExportFormat.MJCF,
             ".mjcf": ExportFormat.MJCF}


def load_spec(path: str | PathLike[str]) -> ProblemSpec:
    """The problem spec in the JSON file ``path`` (``examples/*.json``); a
    ``SpecError`` naming the field otherwise."""
    return specs.load_spec(Path(path))


def examples() -> dict[str, ProblemSpec]:
    """The specs offered to new users by name: ``paper-squat-jump`` and ``quick``."""
    return specs.examples()


def _evaluator(broker: str | None, workers: int | None) -> Evaluator:
    """Local threads (``workers`` of them, default all cores) or, with ``broker``, the
    Celery workers on it (``workers`` processes to spread over, default those that
    answer); the other worker settings come from the environment (``MSK_QUEUE``,
    ``MSK_NAMESPACE``, ``MSK_RESULT_BACKEND``, ...), as for ``msk solve --broker``."""
    if not broker:
        return LocalEvaluator(workers)
    from msk_worker.evaluator import CeleryEvaluator
    from msk_worker.settings import WorkerSettings

    settings = WorkerSettings.from_env(broker_url=broker)
    settings.check_broker()
    ev = CeleryEvaluator.connect(settings, workers=workers)
    if ev.answering == 0:
        warnings.warn(f"no worker answers on queue {ev.queue!r} yet; the simulations wait "
                      "there until one starts (msk worker --broker ...)", stacklevel=3)
    return ev


def solve(spec: ProblemSpec | str | PathLike[str], *, broker: str | None = None,
          workers: int | None = None, on_progress: ProgressCallback | None = None,
          max_iterations: int | None = None, run_dir: str | PathLike[str] | None = None,
          resume: bool = False) -> Solution:
    """Solve ``spec`` (a spec or its JSON file) and return the :class:`Solution`.

    Simulations run on this machine's threads, or with ``broker`` (a Redis URL such as
    ``redis://127.0.0.1:6379/0``) on the Celery workers serving it; both give the same
    iterates. ``on_progress`` hears every iteration (a ``Progress``); returning True
    stops after it. ``max_iterations`` overrides the spec's. With ``run_dir`` the
    optimizer's state is saved there after every iteration and ``resume`` continues from
    it. Nothing else is written: that is :meth:`Solution.write`.
    """
    problem = spec if isinstance(spec, ProblemSpec) else load_spec(spec)
    evaluator = _evaluator(broker, workers)
    try:
        solved = solve_spec(problem, evaluator, None if run_dir is None else Path(run_dir),
                            resume=resume, max_iterations=max_iterations,
                            on_progress=on_progress)
    finally:
        evaluator.close()
    return Solution(solved)


class Solution:
    """A solved jump: the optimizer's outcome, the optimal jump simulated and recorded
    every millisecond, its metrics, tables, figures and files.

    Everything is computed from the solve when first asked for; nothing is read back
    from files. ``raw`` is the services' ``JumpSolution`` underneath.
    """

    def __init__(self, solved: JumpSolution) -> None:
        self.raw = solved

    def __repr__(self) -> str:
        return (f"Solution({self.raw.spec.name!r}, status={self.status!r}, "
                f"iterations={self.iterations}, jump_height_m={self.jump_height_m:.4f})")

    @property
    def spec(self) -> ProblemSpec:
        return self.raw.spec

    @property
    def status(self) -> str:
        """``converged``, ``stalled``, ``iteration_limit``, ``cancelled`` or ``failed``."""
        return str(self.raw.status.value)

    @property
    def message(self) -> str:
        return self.raw.message

    @property
    def iterations(self) -> int:
        return self.raw.iterations

    @property
    def jump_height_m(self) -> float:
        """The score: eq. 10 once the feet have cleared the ground (docs/decisions/0021)."""
        return float(self.raw.outcome.jump_height_m)

    @property
    def controls(self) -> np.ndarray:
        """The optimal excitations at the control nodes (nnode, 54), model muscle order."""
        return self.raw.node_excitations

    @property
    def node_times(self) -> np.ndarray:
        """Times of the control nodes (nnode,), s."""
        return self.raw.problem.node_times

    @property
    def recording(self) -> Trajectory:
        """The recorded optimal jump as arrays (``msk_model.simulate.Trajectory``)."""
        return self.raw.trajectory

    @property
    def metrics(self) -> Mapping[str, Any]:
        """The numbers of the paper's Results section (``results.jump_metrics``)."""
        return self.raw.metrics

    def summary(self) -> dict[str, Any]:
        """result.json's content: metrics, optimizer status, iterations, timings."""
        return self.raw.summary()

    @cached_property
    def trajectory(self) -> pd.DataFrame:
        """The recorded jump as a DataFrame with trajectory.csv's columns and units
        (docs/outputs.md): ``time`` (s), q1..q23 and their names (m, deg), per-foot
        ground force (N), centre of mass (m, m/s), activations and forces (N)."""
        import pandas as pd

        model = self.raw.model
        return pd.DataFrame(trajectory_table(model, self.recording),
                            columns=trajectory_columns(model))

    def figures(self) -> dict[str, Figure]:
        """The report's figures as matplotlib figures, by key: ``sticks``, ``fig9``
        (excitations) ... ``fig15``, ``history``; time runs from lift-off."""
        tr = self.recording
        return paper_figures(self.raw.model, tr, liftoff_time(tr),
                             self.raw.standing_com_height_m, self.node_times,
                             self.controls,
                             [h.to_dict() for h in self.raw.optimization.history])

    def write(self, outdir: str | PathLike[str], *, report: bool = True) -> Path:
        """Write result.json, the exports (coordinates.mot, activations.sto, forces.sto,
        grf.sto, trajectory.csv, excitations.csv), history.json, metrics.json and, with
        ``report``, report.html and its figures into ``outdir``; returns result.json."""
        return self.raw.write(Path(outdir), report=report)

    def export_model(self, path: str | PathLike[str], fmt: str | None = None) -> Path:
        """Write this solution's model, posed in its initial squat, for OpenSim
        (``fmt="osim"``) or MuJoCo alone (``"mjcf"``); by default the format follows
        the suffix (``.osim``, ``.xml``). Returns the path (docs/decisions/0027)."""
        out = Path(path)
        name = fmt if fmt is not None else _SUFFIXES.get(out.suffix.lower())
        if name is None:
            raise ModelError(f"path {out}: give fmt='osim' or 'mjcf', or a .osim or .xml "
                             "suffix")
        text = export_model(self.raw.model, name)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
        return out
