"""The segments' display shapes (the MuJoCo viewer's, the dashboard replay's) join at
their joints: each segment's shapes touch or overlap its parent's in every posture."""

from __future__ import annotations

import mujoco
import numpy as np

from msk_model.model import load_model
from msk_model.posture import table_iv_qpos

VISUAL_GROUP = 1


def _visual(mj: mujoco.MjModel, body: int) -> list[int]:
    return [g for g in range(mj.ngeom)
            if int(mj.geom_bodyid[g]) == body and int(mj.geom_group[g]) == VISUAL_GROUP]


def _gaps(mj: mujoco.MjModel, d: mujoco.MjData) -> dict[str, float]:
    """Per segment, the signed distance (m, < 0: overlap) from its shapes to its parent's."""
    out = {}
    fromto = np.zeros(6)
    for b in range(2, mj.nbody):
        mine, parent = _visual(mj, b), _visual(mj, int(mj.body_parentid[b]))
        if mine and parent:
            name = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_BODY, b)
            out[name] = min(mujoco.mj_geomDistance(mj, d, g, p, 1.0, fromto)
                            for g in mine for p in parent)
    return out


def test_every_segment_meets_its_parent_in_the_squat_and_around_it() -> None:
    model = load_model()
    mj = model.mj
    d = mujoco.MjData(mj)
    hinges = [int(mj.jnt_qposadr[j]) for j in range(mj.njnt)
              if int(mj.jnt_type[j]) == mujoco.mjtJoint.mjJNT_HINGE]
    rng = np.random.default_rng(12)
    squat = table_iv_qpos(model)
    postures = [squat] + [squat + np.where(np.isin(np.arange(mj.nq), hinges),
                                           rng.uniform(-0.6, 0.6, mj.nq), 0.0)
                          for _ in range(20)]
    worst: dict[str, float] = {}
    for q in postures:
        d.qpos[:] = q
        mujoco.mj_kinematics(mj, d)
        for name, gap in _gaps(mj, d).items():
            worst[name] = max(worst.get(name, -np.inf), gap)
    assert set(worst) >= {"hat", "thigh_r", "shank_r", "hindfoot_r", "toes_l"}
    apart = {k: round(v, 4) for k, v in worst.items() if v >= 0.0}
    assert not apart, f"segments apart from their parent (largest gap, m): {apart}"
