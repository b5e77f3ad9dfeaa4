// Every variant's jump height and lift-off time as a dot on one shared scale, beside the
// paper's model (a line) and its subjects (their range shaded, or their mean dashed): the
// comparison a one-at-a-time study needs, where each variant changes something else and no
// measure has an axis of its own. The scale spans the values and the references only (it
// does not start at zero), so a dot, not a bar, marks each value.

import { h, num } from "./util.js";
import { NO_LIFTOFF } from "./job-format.js";
import { variantColor } from "./study_plot.js";

const BARS = [
  ["jump_height_m", "Jump height per variant", 100, "cm", 1],
  ["liftoff_time_s", "Lift-off time per variant", 1, "s", 3],
];

/** "path=value, ..." of what a row sets, "base spec" for nothing. */
export function variantLabel(row, parameters) {
  const set = parameters.filter((p) => row[p] !== null && row[p] !== undefined);
  const text = set.map((p) => `${p}=${JSON.stringify(row[p])}`);
  return text.length ? text.join(", ") : "base spec";
}

/** The two bar panels of a comparison table (GET /studies/{id}/compare). */
export function variantBars(table) {
  return BARS.map(([measure, title, scale, unit, dec]) => {
    const ref = table.references[measure];
    // a variant that never left the ground has no jump to place (GET /jobs/{id}/result's no_liftoff)
    const values = table.rows.map((r) => (Number.isFinite(r[measure]) && !r.no_liftoff
      ? scale * r[measure] : null));
    const marks = [ref.model, ref.subjects_min, ref.subjects_max, ref.subjects_mean]
      .filter(Number.isFinite).map((x) => scale * x);
    const all = [...values.filter((v) => v !== null), ...marks];
    const pad = 0.08 * (Math.max(...all) - Math.min(...all) || Math.abs(all[0]) || 1);
    const lo = Math.min(...all) - pad;
    const span = Math.max(...all) + pad - lo;
    const at = (x) => `${(100 * (x - lo)) / span}%`;
    const width = (dx) => `${(100 * dx) / span}%`;
    const hasBand = Number.isFinite(ref.subjects_min) && Number.isFinite(ref.subjects_max);
    const hasMean = Number.isFinite(ref.subjects_mean) && !hasBand;
    const references = () => [  // fresh nodes for every row
      hasBand ? h("div", { class: "bar-band", title: "the subjects' range",
        style: { left: at(scale * ref.subjects_min),
          width: width(scale * (ref.subjects_max - ref.subjects_min)) } }) : null,
      hasMean ? h("div", { class: "bar-mark subjects", title: "the subjects' mean",
        style: { left: at(scale * ref.subjects_mean) } }) : null,
      h("div", { class: "bar-mark model", title: "the paper's model",
        style: { left: at(scale * ref.model) } })];
    const rows = table.rows.map((r, i) => h("div", { class: "bar-row", "data-job": r.job_id },
      h("span", { class: "bar-label", title: variantLabel(r, table.parameters) },
        `${r.position}: ${variantLabel(r, table.parameters)}`),
      h("span", { class: "bar-track" }, ...references(),
        values[i] === null ? null : h("span", { class: "bar-dot",
          style: { left: at(values[i]), background: variantColor(r.position) } })),
      h("span", { class: "bar-value num" }, r.no_liftoff ? NO_LIFTOFF
        : values[i] === null ? "–" : `${num(values[i], dec)} ${unit}`)));
    const legend = h("p", { class: "muted bar-legend" },
      `scale ${num(lo, dec)}–${num(lo + span, dec)} ${unit};`,
      h("span", { class: "bar-key model" }), `the paper's model (${num(scale * ref.model, dec)} ${unit})`,
      hasBand ? [h("span", { class: "bar-key band" }), "the subjects' range"] : null,
      hasMean ? [h("span", { class: "bar-key subjects" }), `the subjects' mean (${num(scale * ref.subjects_mean, dec)} ${unit})`] : null);
    return h("div", { class: "variant-bars", "data-measure": measure },
      h("h3", {}, title), ...rows, legend);
  });
}
