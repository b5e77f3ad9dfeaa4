// The Progress tab: headline numbers, the optimizer's history (live over the event
// stream), the iterations table and the workers.

import { finite } from "./job-format.js";
import { pollWorkers, refreshTotals } from "./job-workers.js";
import { COLORS, linePlot } from "./plots.js";
import { TERMINAL } from "./statuses.js";
import { clear, duration, h, num, progressBar, sig, stat } from "./util.js";

const STATS = [["iter", "Iteration", ""], ["best", "Best jump height", "m"],
  ["obj", "Objective", "m"], ["step", "Step size", ""], ["spi", "Time / iteration", "s"],
  ["split", "Simulation / optimizer", "s"], ["eta", "Estimated time left", ""]];

function statsPanel(state) {
  const el = h("div", { class: "stats", id: "job-stats" });
  for (const [key, label, unit] of STATS) {
    const s = stat(label, "–", unit, { "data-stat": key });
    state.dom.stats[key] = s.querySelector(".val");
    el.append(s);
  }
  return el;
}

function iterationsPanel(state) {
  const th = (label, cls = "num") => h("th", { class: cls }, label);
  return h("div", { class: "panel" }, h("h2", {}, "Iterations"),
    h("div", { class: "table-wrap", style: { maxHeight: "340px", overflowY: "auto" } },
      h("table", { id: "iterations-table" },
        h("thead", {}, h("tr", {}, th("#"), th("Objective"), th("Jump (m)"), th("Step"),
          th("Trust r.", "num hide-sm"), th("Sim (s)"), th("Opt (s)"), th("Sims", "num hide-sm"))),
        state.dom.iterRows)));
}

// the live plots: id, title, y label, series, columns of state.live, log scale
const LIVE = [
  ["objective", "Objective", "objective (m)", [{ label: "objective", color: COLORS.main, points: true }],
    ["obj"]],
  ["jump-height", "Jump height", "height (m)",
    [{ label: "jump height (m)", color: COLORS.blue, points: true }], ["jh"]],
  ["step", "Step size and trust radius", "inf-norm", [{ label: "step", color: COLORS.green, points: true },
    { label: "trust radius", color: COLORS.grey, dash: [4, 3] }], ["step", "tr"], true],
  ["time", "Seconds per iteration", "s", [{ label: "total", color: COLORS.main, points: true },
    { label: "simulation", color: COLORS.blue }, { label: "optimizer", color: COLORS.second }],
  ["tot", "sim", "opt"]],
];

const liveData = (live, cols) => [live.it, ...cols.map((c) => live[c])];

async function buildLivePlots(state) {
  const { live, scope } = state;
  for (const [id, title, yLabel, series, cols, log] of LIVE) {
    const p = await linePlot(live.grid, { id, title, yLabel, series, log: !!log, height: 200,
      legend: true, xLabel: "iteration", xName: "iteration", xInteger: true,
      data: liveData(live, cols) });
    live.plots[id] = { p, cols };
    scope.onDispose(() => p.destroy());
  }
}

/** Builds the Progress tab into `pane`; resolves when its plots exist. */
export async function buildProgress(state, pane) {
  const { live } = state;
  live.grid = h("div", { class: "grid2", id: "live-plots" });
  live.hint = h("strong", { id: "live-hint" });
  pane.append(statsPanel(state),
    h("div", { class: "panel" }, h("h2", {}, "Optimizer history"),
      h("p", { class: "muted", style: { margin: "0 0 8px", fontSize: ".85rem" } },
        "Updated live from the job's event stream (one point per SQP iteration). ", live.hint),
      live.grid),
    h("div", { class: "grid2" }, iterationsPanel(state),
      h("div", { class: "panel" }, h("h2", {}, "Workers"), state.dom.workers)));
  await buildLivePlots(state);
  pollWorkers(state);
  state.scope.interval(() => { if (state.tab === "progress") pollWorkers(state); }, 3000);
}

/** Redraws the live plots once, at the next animation frame. */
export function redrawLive(state) {
  const { live } = state;
  if (live.pending) return;
  live.pending = true;
  requestAnimationFrame(() => {
    live.pending = false;
    if (!live.grid) return;
    for (const { p, cols } of Object.values(live.plots)) p.setData(liveData(live, cols));
    live.grid.dataset.points = String(live.it.length);
    live.hint.textContent = live.it.length ? ""
      : TERMINAL.has(state.job.status) ? "No iterations were recorded."
        : "Waiting for the first iteration…";
  });
}

function iterationRow(it) {
  return h("tr", { "data-iteration": it.iteration },
    h("td", { class: "num" }, it.iteration),
    h("td", { class: "num" }, sig(it.objective, 5)),
    h("td", { class: "num" }, num(it.jump_height_m, 4)),
    h("td", { class: "num" }, sig(it.step_norm, 3)),
    h("td", { class: "num hide-sm" }, sig(it.trust_radius, 3)),
    h("td", { class: "num" }, num(it.sim_s, 2)),
    h("td", { class: "num" }, num(it.optimizer_s, 3)),
    h("td", { class: "num hide-sm" }, it.sims ?? "–"));
}

function pushColumns(live, it) {
  const pos = (v) => (finite(v) !== null && v > 0 ? v : null);
  live.it.push(it.iteration);
  live.obj.push(finite(it.objective));
  live.jh.push(finite(it.jump_height_m));
  live.step.push(pos(it.step_norm));
  live.tr.push(pos(it.trust_radius));
  live.sim.push(finite(it.sim_s));
  live.opt.push(finite(it.optimizer_s));
  live.tot.push(finite(it.iteration_s));
}

/** Takes one Iteration of the event stream (older or repeated ones are ignored). */
export function addIteration(state, it) {
  if (typeof it.iteration !== "number" || it.iteration <= state.lastIteration) return;
  const { job } = state;
  state.lastIteration = it.iteration;
  state.iterations.push(it);
  pushColumns(state.live, it);
  const rows = state.dom.iterRows;
  rows.prepend(iterationRow(it));
  while (rows.children.length > 300) rows.lastChild.remove();
  job.iterations_done = Math.max(job.iterations_done || 0, it.iteration);
  if (finite(it.max_iterations) !== null) job.max_iterations = it.max_iterations;
  const jh = finite(it.jump_height_m);
  if (jh !== null && (job.best_jump_height_m === null || jh > job.best_jump_height_m)) {
    job.best_jump_height_m = jh;
  }
  job.last_objective = finite(it.objective);
  redrawLive(state);
  renderStats(state, it);
  refreshTotals(state);
}

function eta(state) {
  const { job, iterations } = state;
  let t = finite(job.eta_s);
  if (t === null && iterations.length && job.status === "running") {
    // the server's estimate comes with the status; between two, extrapolate the mean
    const times = iterations.map((x) => finite(x.iteration_s)).filter((x) => x !== null);
    const mean = times.reduce((a, b) => a + b, 0) / Math.max(1, times.length);
    t = Math.max(0, job.max_iterations - job.iterations_done) * mean;
  }
  return TERMINAL.has(job.status) ? "done" : job.status === "queued" ? "queued" : duration(t);
}

/** Fills the headline numbers from state.job and the iteration `it` (the last one). */
export function renderStats(state, it = state.iterations[state.iterations.length - 1]) {
  const { job } = state;
  const s = state.dom.stats;
  if (!s.iter) return;
  clear(s.iter).append(`${job.iterations_done} / ${job.max_iterations} `,
    progressBar(job.iterations_done, job.max_iterations));
  s.best.textContent = num(job.best_jump_height_m, 3);
  s.obj.textContent = sig(job.last_objective, 5);
  s.step.textContent = it ? sig(it.step_norm, 3) : "–";
  s.spi.textContent = it ? num(it.iteration_s, 2) : num(job.seconds_per_iteration, 2);
  s.split.textContent = it ? `${num(it.sim_s, 2)} / ${num(it.optimizer_s, 3)}` : "–";
  s.eta.textContent = eta(state);
}
