// The replay's camera: each preset view frames the whole jump, every segment at every
// frame (and the ground under it), so the body never leaves the canvas, from the squat
// through lift-off to the top of the flight.

import { Quaternion, Vector3 } from "./vendor/three/three-replay.min.js";
import { boundingRadius, setQuat } from "./replay-scene.js";

/** Directions from the target to the camera of the preset views (y up, x forward). */
export const VIEWS = { side: [0.15, 0.12, 1], front: [1, 0.12, 0.02], iso: [0.7, 0.35, 0.8] };
const FILL = 0.9; // the extent takes at most 90 % of the canvas's height or width
const UP = new Vector3(0, 1, 0);

/**
 * The axis-aligned box {min, max} ([3] each, m) that holds every geom of every segment at
 * every frame (a sphere about each geom's centre that holds the geom) and the ground
 * under the feet.
 */
export function jumpExtent(traj) {
  const min = [Infinity, 0, Infinity];
  const max = [-Infinity, 0, -Infinity];
  const bp = traj.frames?.body_pos || [];
  const bq = traj.frames?.body_quat || [];
  const q = new Quaternion();
  const c = new Vector3();
  const grow = (v, r) => {
    for (let k = 0; k < 3; k += 1) {
      min[k] = Math.min(min[k], v[k] - r);
      max[k] = Math.max(max[k], v[k] + r);
    }
  };
  for (let i = 0; i < bp.length; i += 1) {
    (traj.bodies || []).forEach((body, b) => {
      setQuat(q, bq[i][b]);
      for (const g of body.geoms || []) {
        c.fromArray(g.pos || [0, 0, 0]).applyQuaternion(q).add(new Vector3().fromArray(bp[i][b]));
        grow(c.toArray(), boundingRadius(g));
      }
    });
  }
  if (!Number.isFinite(min[0])) return { min: [-0.5, 0, -0.5], max: [0.5, 2, 0.5] };
  return { min, max };
}

/** The camera distance from the box's centre along unit `dir` at which all eight corners
 * fit a view of vertical half-angle tangent `tanV` and aspect `aspect`. */
export function fitDistance(box, dir, tanV, aspect) {
  const centre = new Vector3().fromArray(box.min).add(new Vector3().fromArray(box.max)).multiplyScalar(0.5);
  const right = dir.clone().negate().cross(UP).normalize();
  const up = right.clone().cross(dir.clone().negate());
  const tanH = tanV * aspect;
  let d = 0;
  for (let n = 0; n < 8; n += 1) {
    const p = new Vector3(n & 1 ? box.max[0] : box.min[0], n & 2 ? box.max[1] : box.min[1],
      n & 4 ? box.max[2] : box.min[2]).sub(centre);
    const z = p.dot(dir);
    d = Math.max(d, z + Math.abs(p.dot(right)) / tanH, z + Math.abs(p.dot(up)) / tanV);
  }
  return { centre, distance: d };
}

/** Puts replay state `st`'s camera on preset view `kind`, framing st.extent. */
export function frameView(st, kind) {
  const { camera, controls } = st;
  const dir = new Vector3(...VIEWS[kind]).normalize();
  const tanV = Math.tan((camera.fov * Math.PI) / 360) * FILL;
  const { centre, distance } = fitDistance(st.extent, dir, tanV, camera.aspect);
  controls.maxDistance = Math.max(controls.maxDistance, 2 * distance);
  camera.position.copy(centre).addScaledVector(dir, distance);
  controls.target.copy(centre);
  controls.update();
  st.view = kind;
}
