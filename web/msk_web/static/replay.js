// 3D replay of the optimal jump (three.js, loaded only when the replay tab opens).
// Data: world frame, metres, y up, x forward, z to the right (docs/api.md, Trajectory).

import {
  AmbientLight, BoxGeometry, CapsuleGeometry, Color,
  CylinderGeometry,
  DirectionalLight, GridHelper, Group, HemisphereLight, LineMaterial, LineSegments2,
  LineSegmentsGeometry, Mesh, MeshLambertMaterial, MeshStandardMaterial, OrbitControls, PerspectiveCamera, PlaneGeometry,
  Quaternion, Scene, SphereGeometry, Vector3, WebGLRenderer,
} from "./vendor/three/three-replay.min.js";
import { h } from "./util.js";

const SPEEDS = [1, 0.5, 0.25, 0.1, 0.05];
const N_PER_M = 1 / 1000; // arrow length: 1 m per 1000 N
const LOW = new Color("#3b5b92");
const MID = new Color("#f2b134");
const HIGH = new Color("#d7301f");

function activationColor(a, out) {
  const x = Math.max(0, Math.min(1, a || 0));
  if (x < 0.5) return out.copy(LOW).lerp(MID, x / 0.5);
  return out.copy(MID).lerp(HIGH, (x - 0.5) / 0.5);
}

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
      // MuJoCo convention: radius, half-length of the cylinder, along the geom's z axis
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

const setQuat = (q, wxyz) => q.set(wxyz[1], wxyz[2], wxyz[3], wxyz[0]);

export function createReplay(pane, traj) {
  const time = traj.time;
  const nframe = time.length;
  const t0 = time[0];
  const t1 = time[nframe - 1];

  // ---------------------------------------------------------------- DOM
  const stage = h("div", { class: "replay-stage", id: "replay-stage" });
  const play = h("button", { class: "primary", id: "replay-play" }, "Play");
  const slider = h("input", { type: "range", id: "replay-scrub", min: String(t0), max: String(t1),
    step: "any", value: String(t0), "aria-label": "time" });
  const speed = h("select", { id: "replay-speed", "aria-label": "playback speed" },
    SPEEDS.map((s) => h("option", { value: String(s), selected: s === 0.25 }, `${s}×`)));
  const loop = h("input", { type: "checkbox", id: "replay-loop", checked: true });
  const clock = h("span", { class: "num", id: "replay-time", style: { minWidth: "170px" } });
  const viewSide = h("button", { id: "view-side" }, "Side");
  const viewFront = h("button", { id: "view-front" }, "Front");
  const viewIso = h("button", { id: "view-iso" }, "3/4");
  const lo = traj.liftoff_time_s;
  pane.append(h("div", { class: "panel" },
    h("h2", {}, "3D replay of the optimal jump"),
    stage,
    h("div", { class: "replay-controls" }, play, slider, clock,
      h("label", { class: "muted", for: "replay-speed" }, "speed"), speed,
      h("label", { class: "muted" }, loop, " loop"),
      h("span", { class: "muted" }, "view"), viewSide, viewFront, viewIso),
    h("div", { class: "replay-legend" },
      h("span", {}, "muscle activation 0", h("span", { class: "colorbar" }), "1"),
      h("span", {}, h("span", { class: "swatch", style: { borderColor: "#2e7d4f" } }),
        "ground force, right foot"),
      h("span", {}, h("span", { class: "swatch", style: { borderColor: "#2f6fb3" } }),
        "left foot (1 m per 1000 N, from the centre of pressure)"),
      h("span", {}, "drag to orbit, wheel or pinch to zoom"),
      typeof lo === "number" ? h("span", {}, `lift-off at ${lo.toFixed(3)} s`) : null)));

  let renderer;
  try {
    renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (err) {
    stage.append(h("div", { class: "empty" }, `WebGL is not available in this browser: ${err.message}`));
    return { dispose() {}, setActive() {} };
  }
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.setClearColor(0xeef2f6, 1);
  stage.append(renderer.domElement);

  // ---------------------------------------------------------------- scene
  const scene = new Scene();
  const camera = new PerspectiveCamera(35, 1, 0.05, 60);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.enableDamping = false;
  controls.minDistance = 0.6;
  controls.maxDistance = 12;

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

  const bodies = (traj.bodies || []).map((b) => {
    const group = new Group();
    group.name = b.name;
    const mat = new MeshStandardMaterial({ color: bodyColor(b.name), roughness: 0.75, metalness: 0,
      transparent: true, opacity: 0.5, depthWrite: false });
    for (const g of b.geoms || []) {
      const mesh = new Mesh(geometry(g), mat);
      if (g.pos) mesh.position.set(g.pos[0], g.pos[1], g.pos[2]);
      if (g.quat) setQuat(mesh.quaternion, g.quat);
      group.add(mesh);
    }
    scene.add(group);
    return group;
  });

  // muscles: one LineSegments; each path of n points gives n-1 segments
  const paths = traj.muscles?.paths || [];
  const acts = traj.muscles?.activation || [];
  const counts = (paths[0] || []).map((p) => p.length);
  const nseg = counts.reduce((a, n) => a + Math.max(0, n - 1), 0);
  const mPos = new Float32Array(nseg * 6);
  const mCol = new Float32Array(nseg * 6);
  // fat lines (screen-space width), updated in place every frame
  const mGeo = new LineSegmentsGeometry();
  mGeo.setPositions(mPos);
  mGeo.setColors(mCol);
  const mMat = new LineMaterial({ vertexColors: true, linewidth: 2.5, worldUnits: false });
  const muscles = new LineSegments2(mGeo, mMat);
  muscles.frustumCulled = false;
  scene.add(muscles);
  const posBuf = mGeo.attributes.instanceStart.data;
  const colBuf = mGeo.attributes.instanceColorStart.data;

  // ground-force arrows: a shaft and a head along the group's y axis, scaled to |F|
  const UP = new Vector3(0, 1, 0);
  const shaftGeo = new CylinderGeometry(0.011, 0.011, 1, 12);
  shaftGeo.translate(0, 0.5, 0);
  const headGeo = new CylinderGeometry(0, 0.032, 1, 16);
  headGeo.translate(0, -0.5, 0);
  const arrows = [0x2e7d4f, 0x2f6fb3].map((c) => {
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

  // ---------------------------------------------------------------- pose at time t
  const qa = new Quaternion();
  const qb = new Quaternion();
  const col = new Color();
  const va = new Vector3();
  const vb = new Vector3();
  let current = t0;

  function frameAt(t) {
    if (t <= t0) return [0, 0];
    if (t >= t1) return [nframe - 1, 0];
    let lo2 = 0, hi2 = nframe - 1;
    while (hi2 - lo2 > 1) {
      const mid = (lo2 + hi2) >> 1;
      if (time[mid] <= t) lo2 = mid; else hi2 = mid;
    }
    const span = time[hi2] - time[lo2];
    return [lo2, span > 0 ? (t - time[lo2]) / span : 0];
  }

  function pose(t) {
    current = Math.max(t0, Math.min(t1, t));
    const [i, a] = frameAt(current);
    const j = Math.min(i + 1, nframe - 1);
    const bp = traj.frames?.body_pos || [];
    const bq = traj.frames?.body_quat || [];
    for (let b = 0; b < bodies.length; b += 1) {
      if (!bp[i]) break;
      const p0 = bp[i][b], p1 = bp[j][b];
      bodies[b].position.set(p0[0] + a * (p1[0] - p0[0]), p0[1] + a * (p1[1] - p0[1]),
        p0[2] + a * (p1[2] - p0[2]));
      setQuat(qa, bq[i][b]);
      setQuat(qb, bq[j][b]);
      bodies[b].quaternion.slerpQuaternions(qa, qb, a);
    }
    if (paths[i]) {
      let k = 0;
      for (let m = 0; m < counts.length; m += 1) {
        const P = paths[i][m], Q = paths[j][m];
        const act = (acts[i]?.[m] ?? 0) * (1 - a) + (acts[j]?.[m] ?? 0) * a;
        activationColor(act, col);
        for (let s = 0; s + 1 < counts[m]; s += 1) {
          for (const e of [s, s + 1]) {
            mPos[k] = P[e][0] + a * (Q[e][0] - P[e][0]);
            mPos[k + 1] = P[e][1] + a * (Q[e][1] - P[e][1]);
            mPos[k + 2] = P[e][2] + a * (Q[e][2] - P[e][2]);
            mCol[k] = col.r; mCol[k + 1] = col.g; mCol[k + 2] = col.b;
            k += 3;
          }
        }
      }
      posBuf.array.set(mPos);
      posBuf.needsUpdate = true;
      colBuf.array.set(mCol);
      colBuf.needsUpdate = true;
    }
    const cop = traj.feet?.cop || [];
    const force = traj.feet?.force || [];
    for (let f = 0; f < arrows.length; f += 1) {
      const ok = (v) => Array.isArray(v) && v.every(Number.isFinite);
      if (!ok(cop[i]?.[f]) || !ok(cop[j]?.[f]) || !ok(force[i]?.[f]) || !ok(force[j]?.[f])) {
        arrows[f].visible = false;
        continue;
      }
      va.fromArray(cop[i][f]).lerp(vb.fromArray(cop[j][f]), a);
      const fx = force[i][f][0] * (1 - a) + force[j][f][0] * a;
      const fy = force[i][f][1] * (1 - a) + force[j][f][1] * a;
      const fz = force[i][f][2] * (1 - a) + force[j][f][2] * a;
      const mag = Math.hypot(fx, fy, fz);
      if (!(mag > 5)) { arrows[f].visible = false; continue; }
      arrows[f].visible = true;
      arrows[f].position.copy(va);
      arrows[f].setArrow(vb.set(fx / mag, fy / mag, fz / mag), Math.max(0.06, mag * N_PER_M));
    }
    slider.value = String(current);
    const after = typeof lo === "number" && current >= lo - 1e-9 ? " · airborne" : "";
    clock.textContent = `t = ${current.toFixed(3)} s / ${t1.toFixed(3)} s${after}`;
    stage.dataset.time = current.toFixed(4);
  }

  // ---------------------------------------------------------------- camera
  const centre = new Vector3(0.1, 0.8, 0);
  function initialCentre() {
    // halfway up the body at the start, over the mean of the segment origins
    const bp = traj.frames?.body_pos?.[0];
    if (bp && bp.length) {
      const c = new Vector3();
      let top = 0;
      for (const p of bp) { c.add(va.fromArray(p)); top = Math.max(top, p[1]); }
      c.divideScalar(bp.length);
      centre.set(c.x, Math.max(0.5, 0.5 * (top + 0.35)), c.z);
    }
  }
  function view(kind) {
    const d = 3.3;
    const dirs = { side: [0.15, 0.12, 1], front: [1, 0.12, 0.02], iso: [0.7, 0.35, 0.8] };
    const v = new Vector3(...dirs[kind]).normalize().multiplyScalar(d);
    camera.position.copy(centre).add(v);
    controls.target.copy(centre);
    controls.update();
    render();
  }

  // ---------------------------------------------------------------- loop
  let active = true;
  let playing = false;
  let last = 0;
  let raf = 0;
  let dirty = true;

  function render() { dirty = true; if (!raf && active) raf = requestAnimationFrame(tick); }
  function tick(now) {
    raf = 0;
    if (!active) return;
    if (playing) {
      const dt = last ? Math.min(0.1, (now - last) / 1000) : 0;
      last = now;
      let t = current + dt * Number(speed.value);
      if (t > t1) {
        if (loop.checked) t = t0 + (t - t1);
        else { t = t1; setPlaying(false); }
      }
      pose(t);
      dirty = true;
    }
    if (dirty) { renderer.render(scene, camera); dirty = false; }
    if (playing) raf = requestAnimationFrame(tick);
  }
  function setPlaying(on) {
    playing = on;
    last = 0;
    play.textContent = on ? "Pause" : "Play";
    stage.dataset.playing = on ? "1" : "0";
    if (on && current >= t1) pose(t0);
    render();
  }

  play.addEventListener("click", () => setPlaying(!playing));
  slider.addEventListener("input", () => { setPlaying(false); pose(Number(slider.value)); render(); });
  viewSide.addEventListener("click", () => view("side"));
  viewFront.addEventListener("click", () => view("front"));
  viewIso.addEventListener("click", () => view("iso"));
  controls.addEventListener("change", render);

  function resize() {
    const w = Math.max(200, stage.clientWidth);
    const hh = Math.max(200, stage.clientHeight);
    renderer.setSize(w, hh, false);
    mMat.resolution.set(w, hh);
    camera.aspect = w / hh;
    camera.updateProjectionMatrix();
    render();
  }
  const ro = new ResizeObserver(resize);
  ro.observe(stage);

  initialCentre();
  pose(t0);
  resize();
  view("iso");

  return {
    setActive(on) {
      active = on;
      if (!on) { playing && setPlaying(false); cancelAnimationFrame(raf); raf = 0; } else render();
    },
    dispose() {
      active = false;
      cancelAnimationFrame(raf);
      ro.disconnect();
      controls.dispose();
      scene.traverse((o) => {
        if (o.geometry) o.geometry.dispose();
        if (o.material) o.material.dispose();
      });
      renderer.dispose();
    },
  };
}
