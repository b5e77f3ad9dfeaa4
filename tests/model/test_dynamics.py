"""Whole-model behaviour: equilibrium, symmetry, mirroring, energy, bad input."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from msk_model import JumpModel, ModelError, ModelOptions, load_model
from msk_model.posture import SOLVED, equilibrium, table_iv_qpos
from msk_model.simulate import BatchSimulator, Excitations, SimStatus, simulate


def test_structure_matches_the_paper(model: JumpModel) -> None:
    info = model.info()
    assert info["bodies"] == 10 and info["dof"] == 23 and info["muscles"] == 54
    assert info["states"] == 154  # 23 q + 23 qdot + 54 forces + 54 activations
    assert model.mj.nq == model.mj.nv == 23
    assert info["coordinates"][:6] == ["pelvis_tx", "pelvis_ty", "pelvis_tz", "pelvis_list",
                                       "pelvis_rotation", "pelvis_tilt"]
    assert len(info["muscle_names"]) == 54
    assert all(n.endswith(("_r", "_l")) for n in info["muscle_names"])


def test_left_axes_are_mirrored_so_positive_means_the_same_motion(model: JumpModel) -> None:
    """Flexing both hips by the same positive angle moves both knees forward alike."""
    d = mujoco.MjData(model.mj)
    idx = model.coordinates.index
    d.qpos[idx("hip_flexion_r")] = d.qpos[idx("hip_flexion_l")] = 0.5
    d.qpos[idx("hip_adduction_r")] = d.qpos[idx("hip_adduction_l")] = 0.2
    mujoco.mj_kinematics(model.mj, d)
    kr = d.xpos[mujoco.mj_name2id(model.mj, mujoco.mjtObj.mjOBJ_BODY, "shank_r")]
    kl = d.xpos[mujoco.mj_name2id(model.mj, mujoco.mjtObj.mjOBJ_BODY, "shank_l")]
    np.testing.assert_allclose(kr * [1, 1, -1], kl, atol=1e-12)
    assert kr[0] > 0.1  # flexion swings the thigh forward
    assert abs(kr[2]) < 0.0935  # adduction brings the knee toward the midline


@pytest.mark.slow
def test_equilibrium_squat_stays_at_rest(model: JumpModel) -> None:
    """Excitations equal to the equilibrium activations hold the squat: the pelvis
    moves less than 1 mm in 0.2 s."""
    eq = equilibrium(model)
    assert eq.residual < 1e-6
    assert np.all((eq.activations >= 0.01 - 1e-12) & (eq.activations <= 1.0))
    tr = simulate(model, Excitations.constant(eq.activations), eq.state, t_end=0.2,
                  record_every=10, liftoff_min_t=1.0)
    assert tr.result.status is SimStatus.T_END
    pelvis_mm = 1000 * np.abs(tr.q[:, :3] - eq.qpos[:3]).max()
    assert pelvis_mm < 1.0
    assert np.degrees(np.abs(tr.q[:, 3:] - eq.qpos[3:]).max()) < 0.5


def test_equilibrium_keeps_table_iv_where_the_paper_fixed_it(model: JumpModel) -> None:
    eq = equilibrium(model)
    fixed = [c for c in model.coordinates if not c.startswith(SOLVED)]
    q4 = table_iv_qpos(model)
    for c in fixed:
        i = model.coordinates.index(c)
        assert eq.qpos[i] == pytest.approx(q4[i], abs=1e-12), c
    # the solved pelvis height is close to the paper's 0.7805 m
    assert eq.qpos[1] == pytest.approx(0.7805, abs=0.02)


def _extensor_burst(model: JumpModel) -> Excitations:
    eq = equilibrium(model)
    hi = eq.activations.copy()
    for j, n in enumerate(model.muscle_names):
        if n[:-2] in ("VAS", "SOL", "GMAXL", "GMAXM", "ERCSPN", "HAMS", "GAS", "ADM"):
            hi[j] = 0.8
    return Excitations(np.array([0.0, 0.05, 0.4]), np.vstack([eq.activations, hi, hi]))


def test_symmetric_excitations_give_symmetric_motion(model: JumpModel) -> None:
    eq = equilibrium(model)
    tr = simulate(model, _extensor_burst(model), eq.state, t_end=0.2, record_every=20,
                  liftoff_min_t=1.0)
    assert tr.result.status is not SimStatus.DIVERGED
    idx = model.coordinates.index
    for c in ("pelvis_tz", "pelvis_list", "pelvis_rotation", "lumbar_bending",
              "lumbar_rotation"):
        assert np.abs(tr.q[:, idx(c)]).max() < 1e-9, c
    np.testing.assert_allclose(tr.q[:, 9:16], tr.q[:, 16:23], atol=1e-9)
    assert np.ptp(tr.q[:, 1]) > 0.005  # and it did move


def test_mirrored_excitations_give_mirrored_motion(model: JumpModel) -> None:
    """Swapping left and right excitations mirrors the motion through the sagittal plane."""
    eq = equilibrium(model)
    exc = _extensor_burst(model)
    asym = exc.values.copy()
    asym[1:, :27] = np.clip(asym[1:, :27] * 1.2, 0, 1)  # right side stronger
    mirrored = np.concatenate([asym[:, 27:], asym[:, :27]], axis=1)
    a = simulate(model, Excitations(exc.times, asym), eq.state, t_end=0.15, record_every=15,
                 liftoff_min_t=1.0)
    b = simulate(model, Excitations(exc.times, mirrored), eq.state, t_end=0.15,
                 record_every=15, liftoff_min_t=1.0)
    # coordinates that change sign under the mirror: tz, list, rotation, bending, rotation
    sign = np.ones(23)
    sign[[2, 3, 4, 7, 8]] = -1
    qa = a.q * sign
    swapped = b.q.copy()
    swapped[:, 9:16], swapped[:, 16:23] = b.q[:, 16:23], b.q[:, 9:16]
    np.testing.assert_allclose(qa, swapped, atol=1e-7)
    assert np.abs(a.q[:, 3]).max() > 1e-5  # the asymmetric push did list the pelvis


def test_free_fall_loses_energy_only_in_the_ground_dampers() -> None:
    """With muscles, ligaments and joint damping off, a drop onto the springs
    conserves energy until the feet touch, then only loses it."""
    m = load_model(ModelOptions(muscles=False, ligaments=False, damping=0.0, timestep=1e-4))
    d = mujoco.MjData(m.mj)
    q = np.zeros(23)
    q[1] = 1.05  # feet about 5 cm above the ground
    d.qpos[:] = q
    mujoco.mj_kinematics(m.mj, d)
    adr = m.ground_act_adr
    for s, sid in enumerate(m.spring_sites):
        d.act[adr + 2 * s], d.act[adr + 2 * s + 1] = d.site_xpos[sid][0], d.site_xpos[sid][2]
    state = m.state_from(q, np.zeros(23), np.array(d.act))
    tr = simulate(m, Excitations.constant(np.full(54, 0.01)), state, t_end=0.25,
                  record_every=10, liftoff_min_t=1.0)
    assert tr.result.status is SimStatus.T_END

    def energy(k: int) -> float:
        d.qpos[:] = tr.q[k]
        d.qvel[:] = tr.qdot[k]
        mujoco.mj_forward(m.mj, d)
        mujoco.mj_energyPos(m.mj, d)
        mujoco.mj_energyVel(m.mj, d)
        # spring potential of eq. 1's elastic part: integral of a exp(-b (y - y0))
        g = m.options.ground
        ys = np.array([d.site_xpos[s][1] for s in m.spring_sites])
        spring = float(np.sum(g.a / g.b * np.exp(-g.b * (ys - g.y0))))
        return float(d.energy[0] + d.energy[1] + spring)

    e = np.array([energy(k) for k in range(len(tr.time))])
    fy = tr.grf_total[:, 1]
    before = fy < 1.0
    k_touch = int(np.argmax(~before))
    assert k_touch > 0
    assert np.ptp(e[:k_touch]) < 1e-3 * abs(e[0])  # free flight: conserved
    assert np.all(np.diff(e[k_touch:]) < 1e-2)  # contact: never gains energy
    assert e[-1] < e[0] - 1.0  # the dampers took some


class TestBadInput:
    def test_excitations_out_of_range(self) -> None:
        with pytest.raises(ModelError, match=r"\[0, 1\]"):
            Excitations(np.array([0.0, 0.1]), np.full((2, 54), 1.5))

    def test_excitations_nan(self) -> None:
        v = np.full((2, 54), 0.2)
        v[1, 3] = np.nan
        with pytest.raises(ModelError, match="NaN"):
            Excitations(np.array([0.0, 0.1]), v)

    def test_excitations_wrong_shape(self, model: JumpModel) -> None:
        with pytest.raises(ModelError, match="shape"):
            Excitations(np.array([0.0, 0.1]), np.full((3, 54), 0.2))
        with pytest.raises(ModelError, match="54 columns"):
            simulate(model, Excitations(np.array([0.0]), np.full((1, 27), 0.2)),
                     equilibrium(model).state, t_end=0.01)

    def test_bad_state(self, model: JumpModel) -> None:
        s = equilibrium(model).state.copy()
        s[5] = np.inf
        with pytest.raises(ModelError, match="NaN or infinity"):
            simulate(model, Excitations.constant(np.full(54, 0.1)), s, t_end=0.01)


@pytest.mark.parametrize(("index", "value"), [(23 + 1, -50.0), (1, 0.5)],
                         ids=["slammed-into-the-ground", "started-deep-in-the-ground"])
def test_divergence_is_detected_and_reported(model: JumpModel, index: int, value: float) -> None:
    """A body driven 50 m/s into the ground, or started half a metre below it,
    diverges; the run says so (MuJoCo alone would reset silently)."""
    s = equilibrium(model).state.copy()
    s[index] = value
    tr = simulate(model, Excitations.constant(np.full(54, 0.1)), s, t_end=0.1)
    assert tr.result.status is SimStatus.DIVERGED
    assert "diverged" in tr.result.message


def test_batch_equals_single_runs_bit_for_bit(model: JumpModel) -> None:
    eq = equilibrium(model)
    exc = _extensor_burst(model)
    rng = np.random.default_rng(0)
    u = np.clip(exc.values[None] + 0.05 * rng.standard_normal((4, *exc.values.shape)), 0, 1)
    batch = BatchSimulator(model, 2).run(exc.times, u, eq.state, t_end=0.1, liftoff_min_t=1.0)
    for i in range(4):
        one = simulate(model, Excitations(exc.times, u[i]), eq.state, t_end=0.1,
                       record_every=0, liftoff_min_t=1.0)
        assert batch[i].com_y == one.result.com_y
        assert batch[i].penalty_integral == one.result.penalty_integral
        assert batch[i].steps == one.result.steps


def test_slack_lengths_are_table_iii_unless_incompatible_with_the_path(
        model: JumpModel) -> None:
    """Only muscles whose Table III l0 + lsT cannot fit their path are changed, and those
    sit at optimal fibre length in the anatomical posture."""
    import ctypes

    from msk_model import muscles, native

    lib, mp = native.library(), native.address(model.mj)
    d = mujoco.MjData(model.mj)
    mujoco.mj_forward(model.mj, d)
    assert set(model.slack_adjusted) == {f"{n}_{s}" for n in ("DFIN", "DFEV", "PFIN", "PIRI",
                                                               "INTOBL") for s in "rl"}
    for i, name in enumerate(model.muscle_names):
        lst = model.mj.actuator_dynprm[i, 2]
        if name in model.slack_adjusted:
            lm, ca = ctypes.c_double(), ctypes.c_double()
            lib.msk_fiber_state(mp, i, 0.0, d.actuator_length[i], ctypes.byref(lm),
                                ctypes.byref(ca))
            assert lm.value / muscles.params(name).l0 == pytest.approx(1.0, abs=1e-6)
        else:
            assert lst == pytest.approx(muscles.params(name).lst, abs=1e-12), name


@pytest.mark.slow
def test_bounded_step_to_step_oscillation_is_reported_as_divergence() -> None:
    """With the ground dampers explicit, past the toes' stability limit the motion
    chatters without going non-finite; the run must still say it diverged, and name
    the cure. (The default implicit dampers hold the same squat at rest at 4e-4 s.)"""
    m = load_model(ModelOptions(timestep=4e-4, implicit_ground_damping=False))
    eq = equilibrium(m)
    tr = simulate(m, Excitations.constant(eq.activations), eq.state, t_end=0.3,
                  record_every=0, liftoff_min_t=1.0)
    assert tr.result.status is SimStatus.DIVERGED
    assert "oscillation" in tr.result.message and "timestep" in tr.result.message
