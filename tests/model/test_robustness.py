"""No excitation pattern diverges at the default settings (docs/decisions/0020-stability.md).

The patterns (benchmarks/robustness.py): all 54 muscles, new values in [0, 1] every
20-50 ms, interpolated or held, 0.6 s from the static squat. Before the implicit ground
step 30 / 49 / 46 of these 100 diverged with an MTP stiffness of 0 / 100 (the default) /
200 N m/rad, most through the toes' stick-slip chatter, and the extensor-burst jump diverged
after lift-off at either step.
"""

from __future__ import annotations

import importlib.util
import sys
from dataclasses import replace
from pathlib import Path
from types import ModuleType

import mujoco
import numpy as np
import pytest

from msk_model import ModelOptions, load_model
from msk_model.io import read_excitations
from msk_model.layout import SAVE_EXTRA
from msk_model.mjcf import U_STATE_FORCES
from msk_model.model import JumpModel
from msk_model.posture import equilibrium
from msk_model.simulate import Excitations, SimStatus, simulate
from msk_model.skeleton import EULER_LOCK_COORDINATE

ROOT = Path(__file__).resolve().parents[2]


def _bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("robustness", ROOT / "benchmarks" /
                                                  "robustness.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


rb = _bench()


MTP_STIFFNESS = sorted({0.0, ModelOptions().mtp_stiffness, 200.0})  # N m/rad
# the default stiffness in the fast loop, the others only in the full suite
MTP_STIFFNESS_FAST_DEFAULT = [s if s == ModelOptions().mtp_stiffness
                              else pytest.param(s, marks=pytest.mark.slow)
                              for s in MTP_STIFFNESS]


@pytest.mark.slow
@pytest.mark.parametrize("mtp_stiffness", MTP_STIFFNESS)
def test_random_excitations_never_diverge(mtp_stiffness: float) -> None:
    """100 random patterns, batch runs to lift-off or 0.6 s on 2 threads (~4 s per 100 on an
    idle 2-core machine, plus the equilibrium solve)."""
    model = load_model(replace(ModelOptions(), mtp_stiffness=mtp_stiffness))
    results = rb.run_batch(model, range(100), threads=2)
    assert len(results) == 100
    diverged = [(s, r.message) for s, r in enumerate(results)
                if r.status is SimStatus.DIVERGED]
    assert diverged == []


@pytest.mark.parametrize("mtp_stiffness", MTP_STIFFNESS_FAST_DEFAULT)
def test_the_landing_of_a_jump_is_resolved(mtp_stiffness: float) -> None:
    """The extensor-burst jump followed through its landing (~0.75 s, ~5 kN): no
    divergence, and the same landing at half the step (measured within 1.5 % and 3 mm)."""
    runs = {}
    options = replace(ModelOptions(), mtp_stiffness=mtp_stiffness)
    state0 = equilibrium(load_model(options)).state  # the statics do not depend on the step
    for dt in (2e-4, 1e-4):
        model = load_model(replace(options, timestep=dt))
        exc = read_excitations(ROOT / "examples" / "extensor-burst.csv", model)
        runs[dt] = simulate(model, exc, state0, t_end=1.0, record_every=5)
    for tr in runs.values():
        assert tr.result.status is SimStatus.LIFTOFF, tr.result.message
        assert tr.result.relanded
        assert np.abs(tr.qdot).max() < 300.0  # rad/s; the toes at impact reach ~170
    peak = {dt: tr.spring_force[:, :, 1].sum(axis=1).max() for dt, tr in runs.items()}
    assert peak[2e-4] > 3000.0  # a real landing
    assert peak[2e-4] == pytest.approx(peak[1e-4], rel=0.05)
    assert runs[2e-4].com[-1] == pytest.approx(runs[1e-4].com[-1], abs=0.01)


def _stepped(model: JumpModel, state: np.ndarray, u: np.ndarray) -> dict[str, np.ndarray]:
    """One step from ``state``: the spring forces and anchors it applied, the springs'
    positions, Jacobians and anchors at its start, and the velocity it reached."""
    mj = model.mj
    d = mujoco.MjData(mj)
    nq, nv = mj.nq, mj.nv
    d.qpos[:], d.qvel[:], d.act[:] = state[:nq], state[nq: nq + nv], state[nq + nv:]
    d.ctrl[: model.nmuscle] = u
    mujoco.mj_step1(mj, d)
    jac = np.zeros((len(model.spring_sites), 3, nv))
    for k, s in enumerate(model.spring_sites):
        mujoco.mj_jacSite(mj, d, jac[k], None, s)
    pos = np.array([d.site_xpos[s] for s in model.spring_sites])
    g = model.ground_act_adr
    anchors = np.array(d.act[g: g + 20]).reshape(-1, 2)
    force = np.array(d.userdata[20:50]).reshape(-1, 3)
    mujoco.mj_step2(mj, d)
    return {"jac": jac, "pos": pos, "anchors": anchors, "force": force,
            "qvel": np.array(d.qvel)}


@pytest.mark.parametrize("mtp_stiffness", MTP_STIFFNESS)
def test_spring_forces_are_their_law_at_the_velocity_the_step_reaches(
        mtp_stiffness: float) -> None:
    """Backward Euler: each spring applies eqs. 1-3 (friction limit, no pulling) at its
    point's velocity at the END of the step, where the other springs, muscles, gravity,
    ligaments and joint stiffness took it; checked at sliding and sticking springs."""
    model = load_model(replace(ModelOptions(), mtp_stiffness=mtp_stiffness))
    g = model.options.ground
    eq = equilibrium(model)
    t, u = rb.random_pattern(5, model.nmuscle)
    exc = Excitations(t, u)
    tr = simulate(model, exc, eq.state, t_end=0.3, record_every=0, follow_flight=False,
                  liftoff_min_t=1.0, save_times=np.arange(0.02, 0.3, 0.02))
    saved = tr.result.saved_states
    assert saved is not None and len(saved) == 14
    sliding = sticking = 0
    for row in saved:
        st = _stepped(model, row[SAVE_EXTRA:], exc.at(float(row[0])))
        uvel = st["jac"] @ st["qvel"]  # (nspring, 3)
        y = st["pos"][:, 1]
        elastic = g.a * np.exp(-g.b * (y - g.y0))
        gate = 1.0 / (1.0 + g.ga * np.exp(g.gb * (y - g.g0)))
        fy = np.maximum(elastic - g.cy * gate * uvel[:, 1], 0.0)
        lim = g.mu * fy
        for r, c in ((0, 0), (2, 1)):
            trial = -g.kh * (st["pos"][:, r] - st["anchors"][:, c]) - g.ch * uvel[:, r]
            f = np.clip(trial, -lim, lim)
            np.testing.assert_allclose(st["force"][:, r], f, atol=1e-5, rtol=1e-7)
            sliding += int(np.sum((np.abs(trial) > lim) & (fy > 1.0)))
            sticking += int(np.sum(np.abs(trial) < lim))
        np.testing.assert_allclose(st["force"][:, 1], fy, atol=1e-5, rtol=1e-7)
    assert sliding > 0 and sticking > 0  # both laws were exercised


def test_state_forces_are_the_equations_of_motion() -> None:
    """With MSK_U_STATE_FORCES set the core gives eqs. 1-3 at the state's own velocities
    (what statics and a reference ODE need); at rest in the squat, under the excitations
    that hold its activations, both kinds agree."""
    model = load_model()
    mj = model.mj
    eq = equilibrium(model)
    nq, nv = mj.nq, mj.nv
    forces = {}
    for flag in (0.0, 1.0):
        d = mujoco.MjData(mj)
        d.userdata[U_STATE_FORCES] = flag
        d.qpos[:], d.qvel[:], d.act[:] = eq.state[:nq], 0.0, eq.state[nq + nv:]
        d.ctrl[: model.nmuscle] = eq.activations  # u = a: no muscle force changes over a step
        mujoco.mj_forward(mj, d)
        forces[flag] = np.array(d.userdata[20:50])
        d.qvel[:] = 0.1  # moving: the step's forces differ from the state's
        mujoco.mj_forward(mj, d)
        forces[flag + 2] = np.array(d.userdata[20:50])
    np.testing.assert_allclose(forces[0.0], forces[1.0], atol=1e-6)
    assert np.abs(forces[2.0] - forces[3.0]).max() > 1.0


def test_a_quarter_turn_of_the_pelvis_is_reported_as_its_euler_lock() -> None:
    """The pelvis's XYZ Euler chain (Figure 13) locks at 90 deg of rotation about the
    vertical: a body thrown up spinning about its long axis (15 rad/s, with some tilt) gets
    there after ~0.1 s, its list and tilt rates blow up, and the run ends as diverged with
    a message that names the lock, not the step (benchmarks/robustness.py --jumps: 1 of
    1000 patterns, twisted by random excitations after landing, ends so)."""
    model = load_model(ModelOptions())
    names = model.coordinates
    state = equilibrium(model).state.copy()
    state[names.index("pelvis_ty")] += 0.5  # in the air
    state[model.mj.nq + names.index(EULER_LOCK_COORDINATE)] = 15.0  # rad/s
    state[model.mj.nq + names.index("pelvis_tilt")] = 0.5
    quiet = Excitations(np.array([0.0, 1.0]), np.full((2, model.nmuscle), 0.01))
    tr = simulate(model, quiet, state, t_end=0.4, record_every=10, follow_flight=True)
    assert tr.result.status is SimStatus.DIVERGED
    assert 0.1 < tr.result.t_final < 0.15
    assert "pelvis rotation" in tr.result.message
    assert "Euler angles lock at 90 deg" in tr.result.message
    assert abs(np.degrees(tr.q[-1, names.index(EULER_LOCK_COORDINATE)])) > 80.0
