"""Kinematic queries of the model: positions from coordinates, no dynamics.

Every function takes coordinates ``q`` (23,) or (nframe, 23) in m and rad (MuJoCo's
qpos) and makes its own MjData, so the model stays shared and read-only. World frame:
x fore-aft (anterior positive), y up, z to the right; metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from msk_model.model import JumpModel

COP_MIN_FORCE_N = 5.0
"""Below this vertical force on a foot its centre of pressure and moment are 0."""

_RIGHT_LEG = ("thigh_r", "shank_r", "hindfoot_r", "toes_r")
_LEFT_LEG = ("thigh_l", "shank_l", "hindfoot_l", "toes_l")
_GEOM_TYPES = {int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
               int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
               int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid",
               int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
               int(mujoco.mjtGeom.mjGEOM_BOX): "box"}


def com_height(model: JumpModel, qpos: np.ndarray) -> float:
    """Height (m) of the whole-body centre of mass at coordinates ``qpos`` (23,)."""
    d = mujoco.MjData(model.mj)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(model.mj, d)
    mujoco.mj_comPos(model.mj, d)
    return float(d.subtree_com[1][1])


def spring_positions(model: JumpModel, q: np.ndarray) -> np.ndarray:
    """World positions (nframe, 10, 3) of the ground springs (right foot first) at
    coordinates ``q`` (nframe, 23)."""
    qq = np.atleast_2d(np.asarray(q, dtype=np.float64))
    d = mujoco.MjData(model.mj)
    sites = np.asarray(model.spring_sites)
    out = np.empty((qq.shape[0], sites.size, 3))
    for k, qk in enumerate(qq):
        d.qpos[:] = qk
        mujoco.mj_kinematics(model.mj, d)
        out[k] = d.site_xpos[sites]
    return out


def center_of_pressure(model: JumpModel, q: np.ndarray, spring_force: np.ndarray, *,
                       min_force: float = COP_MIN_FORCE_N) -> tuple[np.ndarray, np.ndarray]:
    """Per foot (index 0 right, 1 left), for coordinates ``q`` (nframe, 23) and spring
    forces ``spring_force`` (nframe, 10, 3): the centre of pressure (nframe, 2, 3) on the
    ground plane y = 0, where the vertical spring forces balance, and the moment
    (nframe, 2, 3) of that foot's spring forces about it. Where a foot's vertical force
    is below ``min_force`` both are 0 (OpenSim's convention for an unloaded foot)."""
    pos = spring_positions(model, q)
    f = spring_force
    cop = np.zeros((f.shape[0], 2, 3))
    moment = np.zeros((f.shape[0], 2, 3))
    for k, sl in enumerate((slice(0, 5), slice(5, 10))):
        fs, ps = f[:, sl], pos[:, sl]
        fy = fs[:, :, 1].sum(axis=1)
        ok = fy > min_force
        safe = np.where(ok, fy, 1.0)
        p = np.zeros((f.shape[0], 3))
        p[:, 0] = (fs[:, :, 1] * ps[:, :, 0]).sum(axis=1) / safe
        p[:, 2] = (fs[:, :, 1] * ps[:, :, 2]).sum(axis=1) / safe
        m = np.cross(ps - p[:, None, :], fs).sum(axis=1)
        cop[:, k] = np.where(ok[:, None], p, 0.0)
        moment[:, k] = np.where(ok[:, None], m, 0.0)
    return cop, moment


def stick_points(model: JumpModel, q: np.ndarray) -> dict[str, np.ndarray]:
    """Polylines (k, 3) of a stick figure at coordinates ``q`` (23,): ``trunk`` (head
    estimate, HAT centre of mass, back joint, pelvis origin), ``leg_r`` / ``leg_l`` (pelvis,
    hip, knee, ankle, metatarsal joint centres, toe spring) and ``foot_r`` / ``foot_l``
    (ankle, heel, metatarsal springs, ankle). Joint centres are the anchors of each body's
    first joint; the head point is the back joint mirrored through the HAT's centre of
    mass."""
    mj = model.mj
    d = mujoco.MjData(mj)
    d.qpos[:] = np.asarray(q, dtype=np.float64)
    mujoco.mj_kinematics(mj, d)

    def bid(name: str) -> int:
        return int(mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, name))

    def joint_centre(body: str) -> np.ndarray:
        return np.array(d.xanchor[mj.body_jntadr[bid(body)]])

    back = joint_centre("hat")
    hat_com = np.array(d.xipos[bid("hat")])
    springs = np.array(d.site_xpos[np.asarray(model.spring_sites)])
    out = {"trunk": np.array([2.0 * hat_com - back, hat_com, back,
                              np.array(d.xpos[bid("pelvis")])])}
    for side, leg, sl in (("r", _RIGHT_LEG, slice(0, 5)), ("l", _LEFT_LEG, slice(5, 10))):
        sp = springs[sl]
        centres = [joint_centre(b) for b in leg]
        out[f"leg_{side}"] = np.array([np.array(d.xpos[bid("pelvis")]), *centres, sp[4]])
        ankle = centres[2]
        heel, met = sp[:2].mean(axis=0), sp[2:4].mean(axis=0)
        out[f"foot_{side}"] = np.array([ankle, heel, met, ankle])
    return out


def _name(mj: mujoco.MjModel, kind: mujoco.mjtObj, i: int) -> str:
    return mujoco.mj_id2name(mj, kind, i) or ""


def body_geometry(model: JumpModel) -> list[dict[str, Any]]:
    """The segments (every body but the world, in body order) with their visual geoms in
    the body frame: ``{"name", "geoms": [{"type", "size", "pos", "quat", "rgba"}]}``;
    the muscles' wrapping cylinders are left out."""
    mj = model.mj
    bodies: list[dict[str, Any]] = []
    for b in range(1, mj.nbody):
        geoms = []
        for g in range(mj.ngeom):
            if int(mj.geom_bodyid[g]) != b or int(mj.geom_type[g]) not in _GEOM_TYPES:
                continue
            if _name(mj, mujoco.mjtObj.mjOBJ_GEOM, g).startswith("wrap_"):
                continue
            geoms.append({"type": _GEOM_TYPES[int(mj.geom_type[g])],
                          "size": [float(v) for v in mj.geom_size[g]],
                          "pos": [float(v) for v in mj.geom_pos[g]],
                          "quat": [float(v) for v in mj.geom_quat[g]],
                          "rgba": [round(float(v), 3) for v in mj.geom_rgba[g]]})
        bodies.append({"name": _name(mj, mujoco.mjtObj.mjOBJ_BODY, b), "geoms": geoms})
    return bodies


@dataclass(frozen=True)
class Poses:
    """Body poses and muscle paths over frames."""

    body_pos: np.ndarray  # (nframe, nbody - 1, 3) world position of each body frame
    body_quat: np.ndarray  # (nframe, nbody - 1, 4) its orientation (w, x, y, z)
    muscle_paths: np.ndarray  # (nframe, 54, npoint, 3), each path padded with its last point


def _tendon_paths(mj: mujoco.MjModel, d: mujoco.MjData) -> list[np.ndarray]:
    """Each tendon's path points (k, 3) in ``d`` after mj_fwdPosition."""
    xpos = np.asarray(d.wrap_xpos).reshape(-1, 3)
    obj = np.asarray(d.wrap_obj).reshape(-1)
    paths = []
    for t in range(mj.ntendon):
        adr, num = int(d.ten_wrapadr[t]), int(d.ten_wrapnum[t])
        keep = obj[adr:adr + num] != -2  # drop pulley markers
        paths.append(xpos[adr:adr + num][keep])
    return paths


def poses(model: JumpModel, q: np.ndarray) -> Poses:
    """Body poses and the muscles' wrapped paths (MuJoCo's wrap points) at coordinates
    ``q`` (nframe, 23)."""
    mj = model.mj
    qq = np.atleast_2d(np.asarray(q, dtype=np.float64))
    d = mujoco.MjData(mj)
    nb = mj.nbody - 1
    body_pos = np.empty((qq.shape[0], nb, 3))
    body_quat = np.empty((qq.shape[0], nb, 4))
    frames: list[list[np.ndarray]] = []
    for k, qk in enumerate(qq):
        d.qpos[:] = qk
        mujoco.mj_fwdPosition(mj, d)
        body_pos[k] = d.xpos[1:]
        body_quat[k] = d.xquat[1:]
        frames.append(_tendon_paths(mj, d))
    npoint = max(len(p) for fp in frames for p in fp)
    paths = np.empty((qq.shape[0], mj.ntendon, npoint, 3))
    for k, fp in enumerate(frames):
        for m, p in enumerate(fp):
            paths[k, m, :len(p)] = p
            paths[k, m, len(p):] = p[-1]
    return Poses(body_pos, body_quat, paths)
