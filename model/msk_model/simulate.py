"""Forward simulation: one trajectory with everything recorded, or a batch.

Both run entirely in the compiled core (``csrc/msk_rollout.c``): excitations are
given as control nodes and linearly interpolated in C, the run stops at
lift-off or at the time limit, and divergence is detected there.
"""

from __future__ import annotations

import ctypes
import os
import time
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import mujoco
import numpy as np

from msk_model import native
from msk_model.layout import SAVE_EXTRA
from msk_model.model import JumpModel, ModelError

G = 9.81


class SimStatus(StrEnum):
    """How a simulation ended."""

    LIFTOFF = "liftoff"
    T_END = "t_end"
    DIVERGED = "diverged"


_STATUS = {1: SimStatus.LIFTOFF, 2: SimStatus.T_END, 3: SimStatus.DIVERGED}


@dataclass(frozen=True)
class Excitations:
    """Excitation histories: ``values`` (nnode, 54) at increasing ``times`` (nnode,),
    linearly interpolated, held constant outside the nodes. Columns follow
    ``JumpModel.muscle_names``."""

    times: np.ndarray
    values: np.ndarray

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=np.float64)
        v = np.asarray(self.values, dtype=np.float64)
        if t.ndim != 1 or t.size < 1:
            raise ModelError("excitations: times must be a non-empty 1-D array")
        if v.ndim != 2 or v.shape[0] != t.size:
            raise ModelError(
                f"excitations: values must have shape (len(times), nmuscle) = ({t.size}, n), "
                f"got {v.shape}")
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ModelError("excitations: times must be finite and strictly increasing")
        if not np.all(np.isfinite(v)):
            raise ModelError("excitations: values contain NaN or infinity")
        if np.any(v < 0.0) or np.any(v > 1.0):
            bad = np.argwhere((v < 0) | (v > 1))[0]
            raise ModelError(
                f"excitations: values must lie in [0, 1]; node {bad[0]}, column {bad[1]} "
                f"is {v[bad[0], bad[1]]:g}")
        object.__setattr__(self, "times", np.ascontiguousarray(t))
        object.__setattr__(self, "values", np.ascontiguousarray(v))

    @classmethod
    def constant(cls, values: np.ndarray) -> Excitations:
        """Excitations held at ``values`` (54,) for all time."""
        return cls(np.array([0.0]), np.asarray(values, dtype=np.float64)[None, :])

    def at(self, t: float) -> np.ndarray:
        """Interpolated excitations (54,) at time ``t``."""
        return np.array([np.interp(t, self.times, self.values[:, i])
                         for i in range(self.values.shape[1])])


@dataclass
class SimResult:
    """Outcome of one simulation. Heights are of the whole-body centre of mass."""

    status: SimStatus
    message: str
    steps: int
    t_final: float
    liftoff_time: float | None  # first instant the feet bore no load, if they did
    com_y: float  # at the scoring instant (the feet clear, an apex, or t_final)
    com_vy: float
    penalty_integral: float  # eq. 11's integral, ligament torques weighted as the score's w
    peak_vgrf: float  # peak vertical ground force of the push-off
    height: float = 0.0  # the score: eq. 10 less the ground force after lift-off (below)
    discounted: float = 0.0  # m: eq. 10's change after the feet began to leave that did not count
    clear_time: float | None = None  # when the feet cleared the ground and the score froze
    relanded: bool = False  # the feet bore load again after they cleared
    reland_time: float | None = None
    reland_peak_vgrf: float = 0.0  # N, peak vertical ground force of that renewed contact
    # m: the lowest centre-of-mass height before the score froze (a countermovement's
    # bottom), over this run and what a continued run carried in
    com_y_min: float = np.inf
    # (nsave, SAVE_EXTRA + nstate): time, penalty integral, peak vertical ground force
    # and lowest centre of mass so far, then the integration state at that time
    saved_states: np.ndarray | None = None

    def score_height(self) -> float:
        """The jump's score (docs/decisions/0021-objective.md): eq. 10 counting ground
        force only while the feet are still leaving the ground, so that renewed contact
        cannot raise it; ``objective.ballistic_height(com_y, com_vy) - discounted``."""
        return self.height


@dataclass
class Trajectory:
    """A recorded simulation: arrays over frames (nframe,) in SI units, angles in rad."""

    time: np.ndarray
    q: np.ndarray  # (nframe, 23)
    qdot: np.ndarray  # (nframe, 23)
    excitation: np.ndarray  # (nframe, 54)
    activation: np.ndarray  # (nframe, 54)
    force: np.ndarray  # (nframe, 54) musculotendon forces, N
    spring_force: np.ndarray  # (nframe, 10, 3) world-frame force of each spring on the foot
    com: np.ndarray  # (nframe, 3)
    com_vel: np.ndarray  # (nframe, 3)
    ligament_torque: np.ndarray  # (nframe, 17)
    result: SimResult
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def grf_right(self) -> np.ndarray:
        """(nframe, 3) total ground force on the right foot."""
        out: np.ndarray = self.spring_force[:, :5].sum(axis=1)
        return out

    @property
    def grf_left(self) -> np.ndarray:
        out: np.ndarray = self.spring_force[:, 5:].sum(axis=1)
        return out

    @property
    def grf_total(self) -> np.ndarray:
        out: np.ndarray = self.spring_force.sum(axis=1)
        return out

    @property
    def com_acc(self) -> np.ndarray:
        """(nframe, 3) centre-of-mass acceleration from the ground force (Figure 11's way)."""
        mass = self.extras["mass"]
        acc: np.ndarray = self.grf_total / mass
        acc[:, 1] -= G
        return acc


def _options(model: JumpModel, node_t: np.ndarray, t_end: float, *, record_every: int,
             max_rec: int, save_t: np.ndarray, liftoff_min_t: float,
             follow_flight: bool = False) -> native.MskOptions:
    dt = model.mj.opt.timestep
    opt = native.MskOptions()
    opt.t_end = float(t_end)
    opt.max_steps = int(np.ceil(t_end / dt)) + 10
    opt.nnode = int(node_t.size)
    opt.node_t = node_t.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    opt.liftoff_min_t = float(liftoff_min_t)
    opt.record_every = int(record_every)
    opt.max_rec = int(max_rec)
    opt.nsave = int(save_t.size)
    opt.save_t = save_t.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    opt.follow_flight = int(follow_flight)
    return opt


def _result(r: native.MskResult, saved: np.ndarray | None) -> SimResult:
    return SimResult(
        status=_STATUS.get(r.status, SimStatus.DIVERGED),
        message=r.message.decode(errors="replace"),
        steps=int(r.steps),
        t_final=float(r.t_final),
        liftoff_time=float(r.t_liftoff) if r.status == 1 else None,
        com_y=float(r.com_y),
        com_vy=float(r.com_vy),
        penalty_integral=float(r.penalty_integral),
        peak_vgrf=float(r.peak_fy),
        height=float(r.height),
        discounted=float(r.discounted),
        clear_time=float(r.t_clear) if r.t_clear >= 0 else None,
        relanded=bool(r.relanded),
        reland_time=float(r.t_reland) if r.relanded else None,
        reland_peak_vgrf=float(r.peak_reland),
        com_y_min=float(r.com_y_min),
        saved_states=None if saved is None else saved[: r.nsaved].copy(),
    )


def _check_state(model: JumpModel, state: np.ndarray) -> np.ndarray:
    s = np.ascontiguousarray(state, dtype=np.float64)
    if s.shape[-1] != model.nstate:
        raise ModelError(f"state must have {model.nstate} entries [qpos, qvel, act], "
                         f"got {s.shape[-1]}")
    if not np.all(np.isfinite(s)):
        raise ModelError("state contains NaN or infinity")
    return s


def _dp(a: np.ndarray) -> Any:
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def simulate(model: JumpModel, excitations: Excitations, state0: np.ndarray, *,
             t_end: float, t0: float = 0.0, record_every: int = 1,
             liftoff_min_t: float = 0.02, save_times: np.ndarray | None = None,
             penalty0: float = 0.0, peak0: float = 0.0, com_min0: float = np.inf,
             follow_flight: bool = True) -> Trajectory:
    """Integrate from ``state0`` at ``t0``, recording every ``record_every`` steps
    (and the last instant). With ``follow_flight`` the run goes on to ``t_end`` after
    the score froze, reporting renewed contact; otherwise it stops there, as the
    optimizer's batches do. The score is the same either way. ``penalty0``, ``peak0``
    and ``com_min0`` continue the ligament integral, peak force and lowest centre of
    mass of a run that reached ``t0``."""
    if excitations.values.shape[1] != model.nmuscle:
        raise ModelError(f"excitations need {model.nmuscle} columns, got "
                         f"{excitations.values.shape[1]}")
    s0 = _check_state(model, state0)
    lib = native.library()
    dt = model.mj.opt.timestep
    max_rec = int(np.ceil((t_end - t0) / dt / max(record_every, 1))) + 4
    recsize = lib.msk_record_size(native.address(model.mj))
    rec = np.zeros((max_rec, recsize))
    save_t = np.ascontiguousarray(save_times if save_times is not None else [], dtype=np.float64)
    saved = np.zeros((max(save_t.size, 1), SAVE_EXTRA + model.nstate))
    opt = _options(model, excitations.times, t_end, record_every=record_every, max_rec=max_rec,
                   save_t=save_t, liftoff_min_t=liftoff_min_t, follow_flight=follow_flight)
    data = mujoco.MjData(model.mj)
    res = native.MskResult()
    lib.msk_rollout(native.address(model.mj), native.address(data), _dp(s0), float(t0),
                    float(penalty0), float(peak0), float(com_min0), _dp(excitations.values),
                    ctypes.byref(opt),
                    _dp(rec), _dp(saved), ctypes.byref(res))
    result = _result(res, saved if save_t.size else None)
    return _unpack(model, rec[: res.nrec], result)


def _unpack(model: JumpModel, rec: np.ndarray, result: SimResult) -> Trajectory:
    nq, nv, nm = model.mj.nq, model.mj.nv, model.nmuscle
    ns = len(model.spring_sites)
    o = 0

    def take(n: int) -> np.ndarray:
        nonlocal o
        out = rec[:, o: o + n]
        o += n
        return out

    t = take(1)[:, 0]
    q, qd = take(nq), take(nv)
    u, a, f = take(nm), take(nm), take(nm)
    springs = take(3 * ns).reshape(-1, ns, 3)
    com, vcom = take(3), take(3)
    lig = take(rec.shape[1] - o)
    return Trajectory(time=t, q=q, qdot=qd, excitation=u, activation=a, force=f,
                      spring_force=springs, com=com, com_vel=vcom, ligament_torque=lig,
                      result=result, extras={"mass": model.mass})


class BatchSimulator:
    """Runs many simulations of one model on ``nthread`` threads (C pthreads).

    Holds one MjData per thread; not itself thread-safe.
    """

    def __init__(self, model: JumpModel, nthread: int | None = None) -> None:
        self.model = model
        self.nthread = max(1, nthread or os.cpu_count() or 1)
        self._datas = [mujoco.MjData(model.mj) for _ in range(self.nthread)]
        ptrs = [native.address(d) for d in self._datas]
        self._ptrs = (ctypes.c_void_p * self.nthread)(*ptrs)

    def run(self, node_t: np.ndarray, node_u: np.ndarray, state0: np.ndarray,
            t0: np.ndarray | None = None, *, t_end: float, liftoff_min_t: float = 0.02,
            save_times: np.ndarray | None = None, penalty0: np.ndarray | None = None,
            peak0: np.ndarray | None = None, com_min0: np.ndarray | None = None
            ) -> list[SimResult]:
        """Simulate ``node_u`` (nsim, nnode, 54) from ``state0`` (nsim, nstate) at
        ``t0`` (nsim,), continuing ``penalty0`` / ``peak0`` / ``com_min0`` (nsim,) when
        given;
        returns one result per simulation, in order."""
        node_t = np.ascontiguousarray(node_t, dtype=np.float64)
        u = np.ascontiguousarray(node_u, dtype=np.float64)
        if u.ndim != 3 or u.shape[1:] != (node_t.size, self.model.nmuscle):
            raise ModelError(f"node_u must have shape (nsim, {node_t.size}, "
                             f"{self.model.nmuscle}), got {u.shape}")
        if not np.all(np.isfinite(u)) or np.any(u < 0) or np.any(u > 1):
            raise ModelError("node_u must be finite and within [0, 1]")
        nsim = u.shape[0]
        s0 = _check_state(self.model, np.broadcast_to(state0, (nsim, self.model.nstate)))
        s0 = np.ascontiguousarray(s0)
        t0a = np.ascontiguousarray(np.zeros(nsim) if t0 is None else t0, dtype=np.float64)
        pen = np.ascontiguousarray(np.zeros(nsim) if penalty0 is None else penalty0,
                                   dtype=np.float64)
        peak = np.ascontiguousarray(np.zeros(nsim) if peak0 is None else peak0,
                                    dtype=np.float64)
        low = np.ascontiguousarray(np.full(nsim, np.inf) if com_min0 is None else com_min0,
                                   dtype=np.float64)
        save_t = np.ascontiguousarray(save_times if save_times is not None else [],
                                      dtype=np.float64)
        saved = np.zeros((nsim, max(save_t.size, 1), SAVE_EXTRA + self.model.nstate))
        opt = _options(self.model, node_t, t_end, record_every=0, max_rec=0, save_t=save_t,
                       liftoff_min_t=liftoff_min_t)
        res = (native.MskResult * nsim)()
        native.library().msk_rollout_batch(
            native.address(self.model.mj), self._ptrs, self.nthread, nsim, _dp(s0), _dp(t0a),
            _dp(pen), _dp(peak), _dp(low), _dp(u), ctypes.byref(opt), _dp(saved), res)
        return [_result(res[i], saved[i] if save_t.size else None) for i in range(nsim)]


def timed(fn: Any, *args: Any, **kwargs: Any) -> tuple[Any, float]:
    """Call ``fn`` and return (its value, wall seconds)."""
    t = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t
