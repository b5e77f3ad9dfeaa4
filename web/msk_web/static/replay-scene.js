// The replay's scene: lights, ground, the segments' shapes, the muscles as fat lines and
// the ground-force arrows. MuJoCo's conventions (docs/api.md, Trajectory): capsule and
// cylinder size = [radius, half-length] along the geom's z axis, box half-extents,
// ellipsoid semi-axes, quaternions [w, x, y, z]; y up.

import {
  AmbientLight, BoxGeometry, CapsuleGeometry, CylinderGeometry, DirectionalLight, GridHelper,
  Group, HemisphereLight, LineMaterial, LineSegments2, LineSegmentsGeometry, Mesh,
  MeshLambertMaterial, MeshStandardMaterial, PlaneGeometry, SphereGeometry, Vector3,
} from "./vendor/three/three-replay.min.js";

/** Sets a three.js quaternion from MuJoCo's [w, x, y, z]. */
export const setQuat = (q, wxyz) => q.set(wxyz[1], wxyz[2], wxyz[3], wxyz[0]);

function bodyColor(name) {
  if (/_r$|_r_|right/.test(name)) return "#8fa3b8";
  if (/_l$|_l_|left/.test(name)) return "#c3cfdb";
  return "#aab7c5";
}

function geometry(g) {
  const s = g.size || [0.05, 0.05, 0.05];
  switch (g.type) {
    case "sphere": return new SphereGeometry(s[0], 20, 14);
    case "capsule": {
      const geo = new CapsuleGeometry(s[0], 2 * (s[1] || 0), 6, 14);
      geo.rotateX(Math.PI / 2);
      return geo;
    }
    case "cylinder": {
      const geo = new CylinderGeometry(s[0], s[0], 2 * (s[1] || 0), 16);
      geo.rotateX(Math.PI / 2);
      return geo;
    }
    case "box": return new BoxGeometry(2 * s[0], 2 * s[1], 2 * s[2]);
    case "ellipsoid": {
      const geo = new SphereGeometry(1, 24, 16);
      geo.scale(s[0], s[1], s[2]);
      return geo;
    }
    default: return new SphereGeometry(s[0] || 0.03, 12, 8);
  }
}

/** The radius of a sphere about the geom's centre that holds all of it (m). */
export function boundingRadius(g) {
  const s = g.size || [0.05, 0.05, 0.05];
  switch (g.type) {
    case "sphere": return s[0];
    case "capsule": return s[0] + (s[1] || 0);
    case "cylinder": return Math.hypot(s[0], s[1] || 0);
    case "box": return Math.hypot(s[0], s[1], s[2]);
    case "ellipsoid": return Math.max(s[0], s[1], s[2]);
    default: return s[0] || 0.03;
  }
}

function addEnvironment(scene) {
  scene.add(new HemisphereLight(0xffffff, 0x9aa6b4, 1.6));
  scene.add(new AmbientLight(0xffffff, 0.35));
  const sun = new DirectionalLight(0xffffff, 1.6);
  sun.position.set(2, 4, 3);
  scene.add(sun);
  const ground = new Mesh(new PlaneGeometry(6, 6), new MeshLambertMaterial({ color: 0xdde3ea }));
  ground.rotation.x = -Math.PI / 2;
  scene.add(ground);
  const grid = new GridHelper(6, 30, 0xa9b4c1, 0xc8d0da);
  grid.position.y = 0.001;
  scene.add(grid);
}

/** The head: the sphere of the HAT segment (the trunk, arms and head), or null. */
function isHead(body, g) { return body.name === "hat" && g.type === "sphere"; }

/** One group per segment; returns {bodies: [Group], head: Mesh|null}. */
function addBodies(scene, traj) {
  let head = null;
  const bodies = (traj.bodies || []).map((b) => {
    const group = new Group();
    group.name = b.name;
    const mat = new MeshStandardMaterial({ color: bodyColor(b.name), roughness: 0.75, metalness: 0,
      transparent: true, opacity: 0.5, depthWrite: false });
    for (const g of b.geoms || []) {
      const mesh = new Mesh(geometry(g), mat);
      if (g.pos) mesh.position.set(g.pos[0], g.pos[1], g.pos[2]);
      if (g.quat) setQuat(mesh.quaternion, g.quat);
      if (!head && isHead(b, g)) head = mesh;
      group.add(mesh);
    }
    scene.add(group);
    return group;
  });
  return { bodies, head };
}

/** The muscles: one LineSegments2 whose n-point paths give n-1 segments each. */
function addMuscles(scene, traj) {
  const paths = traj.muscles?.paths || [];
  const counts = (paths[0] || []).map((p) => p.length);
  const nseg = counts.reduce((a, n) => a + Math.max(0, n - 1), 0);
  const pos = new Float32Array(nseg * 6);
  const col = new Float32Array(nseg * 6);
  const geo = new LineSegmentsGeometry();
  geo.setPositions(pos);
  geo.setColors(col);
  const mat = new LineMaterial({ vertexColors: true, linewidth: 2.5, worldUnits: false });
  const lines = new LineSegments2(geo, mat);
  lines.frustumCulled = false;
  scene.add(lines);
  return { paths, acts: traj.muscles?.activation || [], counts, pos, col, mat,
    posBuf: geo.attributes.instanceStart.data, colBuf: geo.attributes.instanceColorStart.data };
}

/** Two arrows (right foot green, left blue): a shaft and a head along the group's y. */
function addArrows(scene) {
  const UP = new Vector3(0, 1, 0);
  const shaftGeo = new CylinderGeometry(0.011, 0.011, 1, 12);
  shaftGeo.translate(0, 0.5, 0);
  const headGeo = new CylinderGeometry(0, 0.032, 1, 16);
  headGeo.translate(0, -0.5, 0);
  return [0x2e7d4f, 0x2f6fb3].map((c) => {
    const mat = new MeshStandardMaterial({ color: c, roughness: 0.5 });
    const g = new Group();
    g.shaft = new Mesh(shaftGeo, mat);
    g.head = new Mesh(headGeo, mat);
    g.add(g.shaft, g.head);
    g.setArrow = (dir, len) => {
      const head = Math.min(0.08, 0.35 * len);
      g.quaternion.setFromUnitVectors(UP, dir);
      g.shaft.scale.set(1, len - head, 1);
      g.head.scale.set(1, head, 1);
      g.head.position.set(0, len, 0);
    };
    scene.add(g);
    return g;
  });
}

/** Fills the scene of replay state `st` (st.scene): st.bodies, st.head, st.muscles, st.arrows. */
export function buildScene(st) {
  addEnvironment(st.scene);
  Object.assign(st, addBodies(st.scene, st.traj));
  st.muscles = addMuscles(st.scene, st.traj);
  st.arrows = addArrows(st.scene);
}
