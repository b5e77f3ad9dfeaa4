// The one state object of a job page. Every job-*.js module takes it as its first
// argument; nothing else of the page is kept in closures.

import { TERMINAL } from "./statuses.js";
import { h } from "./util.js";

export const TABS = [["progress", "Progress"], ["results", "Results"], ["replay", "3D replay"]];

/** The compared job ids of a query (`vs=ID2,ID3`), unique, without `selfId`. */
export function parseVs(query, selfId) {
  const ids = (query.get("vs") || "").split(",").map((s) => s.trim()).filter(Boolean);
  return [...new Set(ids)].filter((id) => id !== selfId);
}

/** The query string that keeps the comparison across tabs ("" or "?vs=a,b"). */
export const vsQuery = (vs) => (vs.length ? `?vs=${vs.map(encodeURIComponent).join(",")}` : "");

/**
 * state = {
 *   job: JobDetail (replaced on every status), scope: the page's Scope,
 *   tab, vs: [compared job ids], panes: {tab: section}, built: {tab: "live"|"final"|false},
 *   iterations: [Iteration], lastIteration, es: EventSource|null,
 *   traj, result: this job's Trajectory and Result once loaded,
 *   finishedOnce, wasTerminalAtOpen, replay: the 3D replay's handle|null,
 *   figures: {destroy()} of the Results tab's plots|null,
 *   dom: {title, badgeSlot, actions, meta, notice, tabs, body, stats: {key: el},
 *         iterRows, workers},
 *   live: {it, obj, jh, step, tr, sim, opt, tot: columns of the live plots, plots, pending,
 *          grid, hint},
 *   act(what, payload), remove(): the header's actions (job-actions.js),
 * }
 */
export function createJobState(job, scope, query) {
  return {
    job, scope, tab: "", vs: parseVs(query, job.id),
    panes: {}, built: {}, iterations: [], lastIteration: -1, es: null,
    traj: null, result: null,
    finishedOnce: false, wasTerminalAtOpen: TERMINAL.has(job.status), replay: null, figures: null,
    // rows and workers exist from the start: iterations arrive before the tab is built
    dom: { stats: {}, iterRows: h("tbody"), workers: h("div", { class: "workers", id: "workers" }) },
    live: { it: [], obj: [], jh: [], step: [], tr: [], sim: [], opt: [], tot: [],
      plots: {}, pending: false, grid: null, hint: null },
    act: async () => {}, remove: async () => {},
  };
}
