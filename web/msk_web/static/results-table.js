// The paper's table: this result against the paper's model and the subjects, with one
// column per compared job.

import { cell, subjectsCell, withinBadge } from "./job-format.js";
import { h } from "./util.js";

/**
 * rows: Result.comparison of this job ([{metric, unit, result, paper, subjects, within,
 * source}]); compared: [{label, rows}] of the other jobs (may be empty).
 * Returns a table-wrap element holding #comparison-table.
 */
export function comparisonTable(rows, compared = []) {
  const others = compared.map((c) => ({ label: c.label,
    byMetric: new Map((c.rows || []).map((r) => [r.metric, r])) }));
  const head = h("tr", {}, h("th", {}, "Metric"), h("th", {}, "Unit"),
    h("th", { class: "num" }, "This result"),
    others.map((o) => h("th", { class: "num" }, `Compared · ${o.label}`)),
    h("th", { class: "num" }, "Paper model"), h("th", {}, "Subjects"), h("th", {}, "Within"),
    h("th", { class: "hide-sm" }, "Source"));
  const body = rows.map((r) => h("tr", {},
    h("td", {}, r.metric), h("td", { class: "muted" }, r.unit ?? ""),
    h("td", { class: "num" }, h("strong", {}, cell(r.result))),
    others.map((o) => h("td", { class: "num" }, cell(o.byMetric.get(r.metric)?.result))),
    h("td", { class: "num" }, cell(r.paper)), h("td", {}, subjectsCell(r.subjects)),
    h("td", {}, withinBadge(r.within)), h("td", { class: "muted hide-sm source" }, r.source ?? "")));
  return h("div", { class: "table-wrap" }, h("table", { id: "comparison-table" },
    h("thead", {}, head), h("tbody", {}, body)));
}
