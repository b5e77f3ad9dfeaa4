"""The jump's score (docs/decisions/0021-objective.md): renewed contact cannot raise it,
and it is the same whether or not the run follows the flight."""

from __future__ import annotations

import numpy as np
import pytest

from msk_model import JumpModel, objective
from msk_model.layout import SAVE_EXTRA
from msk_model.posture import equilibrium, standing_com_height
from msk_model.simulate import BatchSimulator, Excitations, G, SimStatus, simulate

EXTENSORS = ("ERCSPN", "GMAXL", "GMAXM", "HAMS", "ADM", "VAS", "SOL", "GAS")
T_LATE = 0.283  # after this burst's lift-off (0.278 s), 7 ms before its feet clear (0.290 s)


def push_off(model: JumpModel, late: tuple[str, ...] = (), side: str = "_r") -> Excitations:
    """An extensor burst, then everything off except ``late`` (one side) at full
    excitation: a late swing of the leg that brings the foot down into the ground."""
    times = np.array([0.0, 0.05, 0.10, T_LATE, T_LATE + 0.02, 0.6])
    v = np.full((times.size, model.nmuscle), 0.05)
    for j, name in enumerate(model.muscle_names):
        if name[:-2] in EXTENSORS:
            v[1:4, j] = 0.8
        v[4:, j] = 1.0 if name[:-2] in late and name.endswith(side) else 0.01
    return Excitations(times, v)


@pytest.fixture(scope="module")
def jumps(model: JumpModel) -> dict[str, object]:
    state = equilibrium(model).state
    plain = simulate(model, push_off(model), state, t_end=0.45)
    slam = simulate(model, push_off(model, ("ILPSO", "RF", "TFL")), state, t_end=0.45)
    return {"plain": plain, "slam": slam, "state": state}


def test_a_foot_that_lands_again_is_reported(jumps: dict) -> None:
    slam = jumps["slam"].result
    assert slam.status is SimStatus.LIFTOFF
    assert slam.relanded and slam.reland_time is not None and slam.clear_time is not None
    assert slam.liftoff_time is not None
    assert slam.liftoff_time <= slam.clear_time < slam.reland_time
    assert slam.reland_peak_vgrf > 10.0  # the swung foot strikes the ground again
    assert "renewed contact" in slam.message


def test_renewed_contact_cannot_raise_the_score(model: JumpModel, jumps: dict) -> None:
    """The strike after the feet cleared adds nothing: the score stays at eq. 10 at the
    lift-off (to the sub-newton force between lift-off and the clear instant), and equals
    that of the same push-off without the swing (which began 7 ms before the feet cleared)."""
    plain, slam = jumps["plain"].result, jumps["slam"].result
    traj = jumps["slam"]
    k = int(np.searchsorted(traj.time, slam.liftoff_time))
    at_liftoff = traj.com[k, 1] + max(traj.com_vel[k, 1], 0.0) ** 2 / (2 * G)
    # S holds what ground force added after the feet began to leave, and the step's own
    # drift of H, which can be of either sign by a few um (0021): never more than that
    assert slam.score_height() <= objective.ballistic_height(slam.com_y, slam.com_vy) + 2e-5
    assert slam.score_height() == pytest.approx(at_liftoff, abs=5e-4)
    assert slam.score_height() == pytest.approx(plain.score_height(), abs=1e-5)
    # the recorded flight did take the strike's impulse: the COM rose faster after it
    j = int(np.searchsorted(traj.time, slam.reland_time))
    assert traj.com_vel[j + 40, 1] > traj.com_vel[j, 1] - 40 * G * (traj.time[1] - traj.time[0])


def test_the_score_is_eq_10_at_the_clear_instant(model: JumpModel, jumps: dict) -> None:
    r = jumps["plain"].result
    assert r.clear_time is not None and r.liftoff_time is not None
    assert r.score_height() == pytest.approx(
        r.com_y + max(r.com_vy, 0.0) ** 2 / (2 * G) - r.discounted, abs=1e-12)
    # between lift-off (total force < 1 N) and the clear instant almost nothing is pushed;
    # under gravity alone semi-implicit Euler moves H by -g dt^2 / 2 a step (0021), so
    # |S| is that drift over the interval and a few um of sub-newton push
    dt = model.options.timestep
    drift = G * dt / 2 * (r.clear_time - r.liftoff_time)
    assert abs(r.discounted) < drift + 5e-6
    assert r.score_height() - standing_com_height(model) > 0.1


def test_the_optimizer_batches_score_the_same_bits(model: JumpModel, jumps: dict) -> None:
    """Batches stop when the score freezes; a recorded run follows the flight: same score."""
    exc = [push_off(model), push_off(model, ("ILPSO", "RF", "TFL"))]
    node_u = np.stack([e.values for e in exc])
    res = BatchSimulator(model, 2).run(exc[0].times, node_u, jumps["state"], t_end=0.45)
    for r, key in zip(res, ("plain", "slam"), strict=True):
        ref = jumps[key].result
        assert r.score_height() == ref.score_height()
        assert r.penalty_integral == ref.penalty_integral
        assert r.peak_vgrf == ref.peak_vgrf
        assert r.com_y_min == ref.com_y_min
        assert not r.relanded  # the batch stopped before the strike
        assert r.t_final < jumps[key].result.t_final


def test_the_objective_is_eq_10_less_eq_11(model: JumpModel, jumps: dict) -> None:
    """Jump height above standing, less w times the ligament integral; w is the paper's."""
    r = jumps["slam"].result
    standing = standing_com_height(model)
    assert objective.PENALTY_WEIGHT == 0.001
    assert objective.jump_height(r, standing) == r.height - standing
    assert objective.ligament_penalty(r, 0.5) == 0.5 * r.penalty_integral
    assert objective.objective(r, standing) == (r.height - standing) - 0.001 * r.penalty_integral
    assert objective.ballistic_height(1.0, -2.0) == 1.0
    assert objective.ballistic_height(1.0, G) == pytest.approx(1.0 + G / 2)


def test_the_lowest_centre_of_mass_is_every_steps_before_the_score_froze(
        model: JumpModel, jumps: dict) -> None:
    """com_y_min is the minimum over every step up to the freeze (a countermovement's
    bottom); ``objective.countermovement`` measures it from the start, and a run that
    continues from a saved state carries it on to the same bits."""
    state = jumps["state"]
    relax = Excitations(np.array([0.0, 0.12, 0.16, 0.6]), np.full((4, model.nmuscle), 0.01))
    relax.values[2:, [j for j, n in enumerate(model.muscle_names) if n[:-2] in EXTENSORS]] = 0.8
    whole = simulate(model, relax, state, t_end=0.45, record_every=1,
                     save_times=np.array([0.1]))
    r = whole.result
    frozen = whole.time <= (r.clear_time if r.clear_time is not None else r.t_final)
    assert r.com_y_min == whole.com[frozen, 1].min()
    dip = objective.countermovement(float(whole.com[0, 1]), r.com_y_min)
    assert dip > 0.005
    assert objective.countermovement(float(whole.com[0, 1]), np.inf) == 0.0
    row = r.saved_states[0]  # type: ignore[index]
    rest = simulate(model, relax, row[SAVE_EXTRA:], t0=float(row[0]), t_end=0.45, penalty0=row[1],
                    peak0=row[2], com_min0=row[3])
    assert rest.result.com_y_min == r.com_y_min and rest.result.height == r.height
    plain = jumps["plain"]
    assert objective.countermovement(float(plain.com[0, 1]), plain.result.com_y_min) < 2e-3
