// Comparing N finished jobs, for the job page's Results tab and for any page that shows
// several jobs side by side (the study page):
//
//   renderComparison(container, runs, options?) -> Promise<{plots, destroy()}>
//     container  Element; the legend, the table of key measures and the paper's figures
//                (9, 10, 11, 12-15) are appended to it, in that order, as .panel divs.
//     runs       [{job, result, traj}] (JobDetail, GET /jobs/{id}/result, GET
//                /jobs/{id}/trajectory; runs.js loadRuns(ids) fetches them). runs[0] is the
//                reference: solid and dark; run k is dashed in runColor(k) (plots.js).
//     options    {legend = true, measures = runs.length > 1, figures = true,
//                 columns = [] (extra leading columns of the measures table, e.g. a study's
//                 parameter: [{label, value(run, k) -> string|number}])}
//     The plots are destroyed, and the panels removed, by destroy().
//
//   comparisonLegend(runs) -> Element       the #compare-legend row alone
//   measuresTable(runs, columns?) -> Element  the #measures-table alone
//
// Element ids (#compare-legend, #measures-table, #fig9 ...) are unique per document:
// render one comparison per page.

import { anyLiftoff, finite } from "./job-format.js";
import { angleFigures, figures10and11, figure9 } from "./figures.js";
import { runColor } from "./plots.js";
import { displayName, h, num, sig } from "./util.js";

const MEASURES = [
  ["Jump height", "m", (s) => num(s.jump_height_m, 3)],
  ["Lift-off time", "s", (s) => num(s.liftoff_time_s, 3)],
  ["Peak vertical GRF", "N", (s) => num(s.peak_vgrf_n, 0)],
  ["Peak fore-aft GRF", "N", (s) => num(s.peak_foreaft_n, 0)],
  ["Lift-off velocity", "m/s", (s) => num(s.liftoff_vcom_mps, 3)],
  ["Iterations", "", (s) => s.iterations ?? "–"],
  ["Objective", "m", (s) => sig(s.objective, 5)],
];

const summaryOf = (run) => (run.result && run.result.summary) || {};

function swatch(k) {
  return h("span", { class: k ? "swatch dash" : "swatch", style: { borderColor: runColor(k) } });
}

/** One legend item per run (colour, line style, name, id) and the lift-off line, if any run has one. */
export function comparisonLegend(runs) {
  return h("div", { class: "legend-row", id: "compare-legend" },
    runs.map((r, k) => h("span", { "data-run": r.job.id }, swatch(k),
      `${k ? "" : "this job: "}${displayName(r.job.name)} (${r.job.id})`)),
    anyLiftoff(runs)
      ? h("span", {}, h("span", { class: "swatch dash", style: { borderColor: "#7a8594" } }), "lift-off") : null);
}

function jumpDelta(run, ref) {
  const a = finite(summaryOf(run).jump_height_m);
  const b = finite(summaryOf(ref).jump_height_m);
  return a === null || b === null ? "–" : `${a - b >= 0 ? "+" : "−"}${Math.abs(100 * (a - b)).toFixed(1)}`;
}

/** The key measures of each run, one row per run, with the change of jump height. */
export function measuresTable(runs, columns = []) {
  const head = h("tr", {}, h("th", {}, "Job"), columns.map((c) => h("th", {}, c.label)),
    h("th", {}, "Status"),
    MEASURES.map(([label, unit]) => h("th", { class: "num" }, unit ? `${label} (${unit})` : label)),
    h("th", { class: "num" }, "Δ jump (cm)"));
  const rows = runs.map((r, k) => {
    const s = summaryOf(r);
    return h("tr", { "data-job": r.job.id },
      h("td", {}, swatch(k), " ", displayName(r.job.name)),
      columns.map((c) => h("td", {}, String(c.value(r, k) ?? "–"))),
      h("td", {}, String(r.job.status || s.status || "–").replace("_", " ")),
      MEASURES.map(([, , value]) => h("td", { class: "num" }, value(s))),
      h("td", { class: "num" }, k ? jumpDelta(r, runs[0]) : "–"));
  });
  return h("div", { class: "table-wrap" },
    h("table", { id: "measures-table" }, h("thead", {}, head), h("tbody", {}, rows)));
}

/** The paper's figures for `runs` into `container`; resolves to the plots. */
export async function renderFigures(container, runs) {
  return [...await figure9(container, runs), ...await figures10and11(container, runs),
    ...await angleFigures(container, runs)];
}

export async function renderComparison(container, runs, options = {}) {
  const { legend = true, measures = runs.length > 1, figures = true, columns = [] } = options;
  const panels = [];
  const add = (el) => { panels.push(el); container.append(el); };
  if (legend) add(h("div", { class: "panel" }, h("h2", {}, "Jobs compared"), comparisonLegend(runs)));
  if (measures) add(h("div", { class: "panel" }, h("h2", {}, "Key measures"), measuresTable(runs, columns)));
  let plots = [];
  if (figures) {
    const holder = h("div", { class: "comparison-figures" });
    add(holder);
    plots = await renderFigures(holder, runs);
  }
  return {
    plots,
    destroy() {
      for (const p of plots.splice(0)) p.destroy();
      for (const el of panels.splice(0)) el.remove();
    },
  };
}
