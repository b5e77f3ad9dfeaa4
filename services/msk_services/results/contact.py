"""When each ground spring of the right foot leaves the ground or starts to slide.

Each one is a corner in the total ground force: the load that spring carried moves to
the others within a few milliseconds. Between about -0.15 and -0.08 s before lift-off
the heel leaves the ground spring by spring and the fifth metatarsal head slides before
it leaves too; the report marks these instants on Figure 10, where they read as
"chatter" (docs/decisions/0034-ground-force-corners.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from msk_model.ground import spring_sites
from msk_model.model import JumpModel
from msk_model.simulate import Trajectory

LOADED_N = 1e-3
"""A spring bears load while its vertical force exceeds this (N)."""


@dataclass(frozen=True)
class SpringEvent:
    """One change of a right-foot spring: ``kind`` is ``leaves`` (its vertical force
    falls to zero), ``lands`` (it rises again), ``slides`` (its horizontal force reaches
    the friction limit mu F_y) or ``sticks`` (it falls below it again)."""

    time_s: float
    spring: str
    kind: str


def spring_events(model: JumpModel, traj: Trajectory, *, until_s: float | None = None
                  ) -> list[SpringEvent]:
    """The changes of the five right-foot springs (the left mirrors them in a symmetric
    jump) from the second frame up to ``until_s`` (default: the end), in time order;
    a change is dated at the first frame that shows it."""
    t = np.asarray(traj.time)
    sp = np.asarray(traj.spring_force)[:, :5]
    fy = sp[..., 1]
    fh = np.hypot(sp[..., 0], sp[..., 2])
    loaded = fy > LOADED_N
    sliding = loaded & (fh >= model.options.ground.mu * fy * (1.0 - 1e-6))
    names = [n for n, _, _ in spring_sites()]
    end = np.inf if until_s is None else until_s
    out: list[SpringEvent] = []
    for state, on, off in ((loaded, "lands", "leaves"), (sliding, "slides", "sticks")):
        change = np.diff(state.astype(np.int8), axis=0)
        for i, k in zip(*np.nonzero(change), strict=True):
            if t[i + 1] <= end:
                out.append(SpringEvent(float(t[i + 1]), names[k], on if change[i, k] > 0
                                       else off))
    return sorted(out, key=lambda e: (e.time_s, e.spring, e.kind))
