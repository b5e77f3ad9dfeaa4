"""The step applies each muscle's force one step ahead, the force the core computes
(docs/decisions/0042-early-muscle-force.md); statics applies the state's own force."""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np

from msk_model import JumpModel, load_model
from msk_model.mjcf import U_STATE_FORCES
from msk_model.posture import equilibrium


def _moving_squat(model: JumpModel, state_forces: bool = False) -> mujoco.MjData:
    """mj_forward at the squat with every dof moving and every muscle excited at 0.7, so
    that each force changes over the step."""
    mj, eq = model.mj, equilibrium(model)
    d = mujoco.MjData(mj)
    d.userdata[U_STATE_FORCES] = 1.0 if state_forces else 0.0
    d.qpos[:], d.act[:] = eq.state[: mj.nq], eq.state[mj.nq + mj.nv:]
    d.qvel[:] = 0.05
    d.ctrl[: model.nmuscle] = 0.7
    mujoco.mj_forward(mj, d)
    return d


def _applied(model: JumpModel, d: mujoco.MjData) -> np.ndarray:
    return -np.array(d.actuator_force[: model.nmuscle])  # gain -1: a tendon pulls


def test_the_step_applies_the_force_one_step_ahead(model: JumpModel) -> None:
    d = _moving_squat(model)
    adr = np.asarray(model.muscle_act_adr)
    state, rate = d.act[adr + 1], d.act_dot[adr + 1]
    ahead = state + rate * model.options.timestep
    assert np.abs(rate).max() * model.options.timestep > 0.1  # the forces do move, by N
    np.testing.assert_array_equal(_applied(model, d), ahead)


def test_without_the_option_the_step_applies_the_states_force(model: JumpModel) -> None:
    late = load_model(replace(model.options, early_muscle_force=False))
    d = _moving_squat(late)
    np.testing.assert_array_equal(_applied(late, d), d.act[np.asarray(late.muscle_act_adr) + 1])


def test_statics_applies_the_states_own_force(model: JumpModel) -> None:
    """In state-forces mode (eqs. 12-14) the force state is what acts, and the squat's
    equilibrium balances to MuJoCo's precision."""
    d = _moving_squat(model, state_forces=True)
    adr = np.asarray(model.muscle_act_adr)
    np.testing.assert_array_equal(_applied(model, d), d.act[adr + 1])
    assert np.all(d.act_dot[adr + 1] == 0.0)
    assert np.any(d.act_dot[adr] != 0.0)  # activations still follow eq. 7
    assert equilibrium(model).residual < 1e-6


def test_a_stage_skipped_by_the_caller_cannot_leave_a_stale_update(model: JumpModel) -> None:
    """The update is computed once a step and reused by the actuation stage while its
    inputs are the same (decision 0042). mjd_transitionFD changes ctrl and act and skips
    the passive stage: the muscles' actuation must then see the new inputs, to the bit of
    a full mj_forward."""
    mj = model.mj
    d = _moving_squat(model)
    adr = np.asarray(model.muscle_act_adr)
    d.ctrl[: model.nmuscle] = 0.2
    d.act[adr + 1] *= 1.01
    mujoco.mj_forwardSkip(mj, d, mujoco.mjtStage.mjSTAGE_VEL, 0)
    skipped = np.array(d.act_dot), _applied(model, d)
    fresh = mujoco.MjData(mj)
    fresh.qpos[:], fresh.qvel[:], fresh.act[:] = d.qpos, d.qvel, d.act
    fresh.ctrl[:] = d.ctrl
    mujoco.mj_forward(mj, fresh)
    muscles = np.concatenate([adr, adr + 1])  # the ground anchors' act_dot comes from the
    np.testing.assert_array_equal(skipped[0][muscles], fresh.act_dot[muscles])  # skipped stage
    np.testing.assert_array_equal(skipped[1], _applied(model, fresh))
