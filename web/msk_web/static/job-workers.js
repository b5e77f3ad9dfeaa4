// The Workers panel: who simulates, how busy, and, once the job has ended, what it did.

import { api, errorText } from "./api.js";
import { finite } from "./job-format.js";
import { TERMINAL } from "./statuses.js";
import { clear, duration, h } from "./util.js";

/** What this job's recorded iterations add up to: {iterations, sims, sim_s, optimizer_s}. */
export function jobTotals(iterations) {
  const sum = (key) => iterations.reduce((a, it) => a + (finite(it[key]) ?? 0), 0);
  return { iterations: iterations.length, sims: sum("sims"), sim_s: sum("sim_s"),
    optimizer_s: sum("optimizer_s") };
}

// A local worker's `processed` counts the simulations of the job it runs now: it says
// nothing once that job has ended, so it is shown only while a task is active. A Celery
// worker's count is its lifetime total of tasks.
function workLine(wk) {
  const numerics = wk.numerics ? `, numerics ${wk.numerics}` : "";
  const head = `${wk.kind}, ${wk.concurrency} × ${wk.threads} threads${numerics}, ${wk.active_tasks} active`;
  if (wk.processed === null || wk.processed === undefined) return head;
  if (wk.kind === "local") {
    return wk.active_tasks > 0 ? `${head}, ${wk.processed} simulations of the running job` : `${head}, idle`;
  }
  return `${head}, ${wk.processed} tasks done`;
}

function workerRow(wk) {
  const busy = Math.max(0, Math.min(1, wk.busy || 0));
  const pct = `${(100 * busy).toFixed(0)}`;
  return h("div", { class: "worker", "data-worker": wk.name },
    h("div", {}, h("span", { class: "mono" }, wk.name), " ",
      h("span", { class: "muted" }, workLine(wk))),
    h("div", { title: `${pct} % busy` },
      h("div", { class: "busy" }, h("span", { style: { width: `${pct}%` } })),
      h("div", { class: "muted num", style: { fontSize: ".75rem" } }, `${pct} % busy`)));
}

function totalsLine(state) {
  const t = jobTotals(state.iterations);
  return h("p", { class: "job-totals", id: "job-totals", style: { margin: "0 0 4px" } },
    h("strong", {}, "This job: "),
    `${t.sims} simulations in ${t.iterations} iteration${t.iterations === 1 ? "" : "s"}, `
    + `${duration(t.sim_s)} simulating, ${duration(t.optimizer_s)} in the optimizer`);
}

/** Redraws a shown totals line from the iterations received so far: a finished job's
 * iterations keep arriving on the event stream after the workers panel first drew it. */
export function refreshTotals(state) {
  const old = state.dom.workers.querySelector("#job-totals");
  if (old) old.replaceWith(totalsLine(state));
}

/** Reads GET /workers into state.dom.workers (with the job's totals once it has ended). */
export async function pollWorkers(state) {
  const el = state.dom.workers;
  try {
    const w = await api("/workers", { signal: state.scope.signal });
    if (!state.scope.alive) return;
    clear(el);
    if (TERMINAL.has(state.job.status)) el.append(totalsLine(state));
    if (!w.workers.length) el.append(h("p", { class: "muted" }, "No workers connected."));
    el.append(h("div", { class: "muted", style: { fontSize: ".8rem" } }, `mode: ${w.mode}`));
    if (w.numerics_agree === false) {
      el.append(h("p", { class: "form-error", id: "numerics-warning", role: "status" },
        "These workers differ in their floating point (numerics): results stay valid, but a "
        + "job's iterates depend on which worker ran what, so they are not bit-reproducible."));
    }
    for (const wk of w.workers) el.append(workerRow(wk));
  } catch (e) {
    if (state.scope.alive && e.name !== "AbortError") clear(el).append(errorText(e));
  }
}
