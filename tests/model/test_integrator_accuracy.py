"""The fixed-step integrator against a stiff Radau reference of the same equations.

The case (benchmarks/integrator_accuracy.py): the static squat, extensors and PECT (1 mm
tendon) ramped up over 0.1 s, 0.3 s simulated: the body rises ~12 cm, forces reach ~2.5 kN,
the feet stay planted. The reference here runs at rtol 1e-6 (a few seconds); its own error
is below 1e-5 mm and 1e-3 N (against rtol 1e-9), 1000 times below the errors tested. Run
``PYTHONPATH=model .venv/bin/python benchmarks/integrator_accuracy.py`` for the full table
(rtol 1e-8, more timesteps, stability). See docs/decisions/0006-integrator.md.

Measured at dt = 1e-4 s (half the default), max over t = 0.1, 0.2, 0.3 s: pelvis 0.073 mm,
joint angles 0.067 deg, forces 1.09 N = 1.2e-3 F0 (PIRI, whose lumped path stretches it to
1.6 l0 in the squat), PECT 0.13 N; at the default 2e-4 s about twice that (first order). The
bounds below allow ~2x.
"""

from __future__ import annotations

import importlib.util
import sys
from dataclasses import replace
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

from msk_model import JumpModel, ModelOptions, load_model

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "integrator_accuracy.py"
T_EVAL = np.array([0.1, 0.2, 0.3])


def _bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("integrator_accuracy", BENCH)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


ia = _bench()


@pytest.fixture(scope="module")
def case(model: JumpModel) -> dict[str, Any]:
    state0 = ia.squat_state(model)
    exc = ia.push_excitations(model, state0)
    ref = ia.reference(model, state0, exc, T_EVAL, rtol=1e-6, atol=1e-7)
    runs = {f: ia.fixed_step(replace(model.options, timestep=f * model.options.timestep),
                             state0, exc, T_EVAL) for f in (0.5, 1.0)}
    errs = {f: ia.errors(model, ref.x, r.x) for f, r in runs.items()}
    return {"state0": state0, "exc": exc, "ref": ref, "runs": runs, "errs": errs}


@pytest.mark.slow
def test_the_feet_stay_planted_so_fixed_anchors_are_exact(case: dict[str, Any]) -> None:
    """The reference holds the spring anchors fixed; that is the model's own ground as
    long as no loaded spring reaches the friction limit, and none does."""
    assert case["ref"].max_fy_at_limit < ia.MAX_FY_AT_LIMIT
    for r in case["runs"].values():
        assert r.anchor_drift_mm < 1e-6


@pytest.mark.slow
def test_the_case_is_a_real_push(case: dict[str, Any], model: JumpModel) -> None:
    ref = case["ref"]
    nm = model.nmuscle
    assert ref.x[-1, 1] - case["state0"][1] > 0.08  # the pelvis rises more than 8 cm
    assert ref.x[:, -nm:].max() > 2000.0  # forces beyond 2 kN
    pect = model.muscle_names.index("PECT_r")
    assert ref.x[-1, -nm + pect] > 50.0  # the 1 mm tendon carries load


@pytest.mark.slow
def test_default_timestep_matches_the_reference(case: dict[str, Any], model: JumpModel
                                                ) -> None:
    run = case["runs"][1.0]
    assert "time limit" in run.status
    e = case["errs"][1.0]
    print({k: float(np.max(v)) for k, v in e.items()})
    # measured at dt = 2e-4 s: 0.146 mm, 0.133 deg, 0.087 deg, 2.17 N, 2.4e-3 F0 (PIRI),
    # 0.27 N, 1.2e-3 (docs/decisions/0019-squat-rotators.md)
    assert np.max(e["pelvis_mm"]) < 0.3
    assert np.max(e["joint_deg"]) < 0.27
    assert np.max(e["pelvis_rot_deg"]) < 0.18
    assert np.max(e["force_N"]) < 4.5
    assert np.max(e["force_rel_f0"]) < 5e-3
    assert np.max(e["pect_force_N"]) < 0.4
    assert np.max(e["activation"]) < 2e-3


@pytest.mark.slow
def test_errors_halve_with_the_timestep(case: dict[str, Any]) -> None:
    """First order, as semi-implicit Euler with linearly implicit force and implicit
    activation updates should be: no error that does not shrink with dt."""
    e1, e05 = case["errs"][1.0], case["errs"][0.5]
    for key in ("pelvis_mm", "joint_deg", "force_N"):
        ratio = e05[key][-1] / e1[key][-1]
        assert 0.4 < ratio < 0.6, (key, ratio)


@pytest.mark.parametrize("posture", ["standing", "squat"])
def test_default_timestep_resolves_the_toe_ground_damping(model: JumpModel, posture: str
                                                          ) -> None:
    """The ground dampers (1000 N s/m) on the 0.2 kg toes have a damping rate of
    ~1.2e4 /s about the mtp joint: integrated explicitly they bound a stable step at
    2/rate (~1.7e-4 s; the default 2e-4 s would flip sign and grow every step). The
    core integrates them implicitly, so at the default step every mode decays."""
    state = ia.standing_state(model) if posture == "standing" else ia.squat_state(model)
    u = (np.full(model.nmuscle, 0.01) if posture == "standing"
         else state[model.mj.nq + model.mj.nv + model.muscle_act_adr])
    s = ia.stability(model.options, ia.settled(model.options, state, u), u)
    assert s["most_negative_eig"] > -0.5, s  # step-to-step sign flips decay fast
    if posture == "squat":  # where the toes carry load, explicit dampers would flip
        # (for a toe without the forefoot's own damping, 0018, which damps the mode too)
        explicit = replace(model.options, implicit_ground_damping=False, mtp_damping=0.0)
        load_model(explicit)
        e = ia.stability(explicit, ia.settled(explicit, state, u), u)
        assert e["most_negative_eig"] < -1.0, e  # why the dampers must be implicit


@pytest.mark.slow
def test_explicit_force_update_cannot_carry_the_stiff_tendon(case: dict[str, Any],
                                                             model: JumpModel) -> None:
    """Why the force update is linearly implicit: explicitly, PECT (dF/dF ~ -1e6 /s)
    chatters by ~1 kN at 1e-4 s, and at the default 2e-4 s the run is lost: it diverges,
    or (from this squat) chatters to the end with the pelvis 0.3 m off, which the core's
    divergence checks do not flag, so the test asks for either."""
    opts = replace(model.options, implicit_force=False, timestep=1e-4)
    load_model(opts)
    run = ia.fixed_step(opts, case["state0"], case["exc"], T_EVAL)
    e = ia.errors(model, case["ref"].x, run.x)
    assert np.nanmax(e["pect_force_N"]) > 100 * np.max(case["errs"][1.0]["pect_force_N"])
    diverging = replace(model.options, implicit_force=False)
    load_model(diverging)
    lost = ia.fixed_step(diverging, case["state0"], case["exc"], T_EVAL)
    if "diverged" not in lost.status:
        pelvis_mm = ia.errors(model, case["ref"].x, lost.x)["pelvis_mm"]
        assert np.max(pelvis_mm) > 50.0, lost.status


def test_reference_rhs_is_the_models_rhs(model: JumpModel) -> None:
    """The reference feeds the core the same state: with implicit_force=False the core's
    force act_dot is dF/dt at the activation one implicit step ahead, and its activation
    act_dot tends to eq. 7 as the step shrinks."""
    dt = 1e-6
    m = load_model(replace(model.options, implicit_force=False, early_muscle_force=False,
                           timestep=dt))
    state0 = ia.squat_state(model)
    rhs = ia.ReferenceRHS(m, state0, ia.push_excitations(model, state0))
    x = rhs.pack(state0)
    nq, nv, nm = model.mj.nq, model.mj.nv, model.nmuscle
    x[nq: nq + nv] = 0.05  # some velocity on every dof
    t = 0.05
    dx = rhs(t, x)
    assert np.all(np.isfinite(dx))
    u = rhs.exc.at(t)
    a = x[nq + nv: nq + nv + nm]
    k = u / rhs.tau_rise + 1.0 / rhs.tau_fall
    a_new = np.clip((a + dt * (u * u / rhs.tau_rise + u / rhs.tau_fall)) / (1.0 + dt * k),
                    rhs.amin, 1.0)
    core = np.array(rhs.d.act_dot)
    ours = [rhs.lib.msk_force_rate(rhs.ptr, i, a_new[i], x[nq + nv + nm + i],
                                   rhs.d.actuator_length[i], rhs.d.actuator_velocity[i])
            for i in range(nm)]
    np.testing.assert_allclose(core[model.muscle_act_adr + 1], ours, rtol=1e-6, atol=1e-3)
    np.testing.assert_allclose(core[model.muscle_act_adr], dx[nq + nv: nq + nv + nm],
                               rtol=1e-3, atol=1e-6)


def test_options_default_is_what_was_validated() -> None:
    assert ModelOptions().timestep == pytest.approx(2e-4)
    assert ModelOptions().implicit_force
    assert ModelOptions().implicit_ground_damping
