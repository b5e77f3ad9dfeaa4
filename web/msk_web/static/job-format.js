// Pure helpers of the job page: numbers, the spec line, the cells of the paper's table.

import { h, sig } from "./util.js";

/** `v` if it is a finite number, else null. */
export const finite = (v) => (typeof v === "number" && Number.isFinite(v) ? v : null);

/** A trajectory's lift-off time (GET /jobs/{id}/trajectory), null for one that never left the
 * ground (its liftoff_time_s is then its last frame, the time axis's zero in the report). */
export const liftoffOf = (traj) => (!traj || traj.lifted_off === false ? null : finite(traj.liftoff_time_s));

/** The word for a result still on the ground at its time limit (no_liftoff), and a table
 * cell's mark of it, with why on hover. */
export const NO_LIFTOFF = "no lift-off";
export const noLiftoffMark = () => h("span", { class: "warn", title: "the feet were still on the "
  + "ground at the time limit: the height is eq. 10 read there, not a jump" }, NO_LIFTOFF);

/** Whether any run ({traj}) left the ground: only then do legends name a lift-off line. */
export const anyLiftoff = (runs) => runs.some((r) => liftoffOf(r.traj) !== null);

/** The mean rounded to 0.1 if `arr` spans less than 0.05 (a flat line), else null. */
export function nearlyFlat(arr) {
  let lo = Infinity, hi = -Infinity, sum = 0, n = 0;
  for (const v of arr) {
    if (typeof v !== "number" || !Number.isFinite(v)) continue;
    lo = Math.min(lo, v); hi = Math.max(hi, v); sum += v; n += 1;
  }
  if (!n) return null;
  return hi - lo < 0.05 ? Math.round((10 * sum) / n) / 10 : null;
}

/** One line saying what problem a job solves (JobDetail). */
export function specLine(job) {
  if (!job.spec) return "its stored spec no longer parses (see the error); it can only be deleted";
  const s = job.spec;
  const m = s.model || {};
  const o = s.optimizer || {};
  const scale = Object.entries(m.strength_scale || {}).map(([k, v]) => `${k}×${v}`).join(", ");
  const bounds = (s.excitation_bounds || []).map(boundText).join(", ");
  const cons = (s.constraints || []).map(constraintText).join(", ");
  return `${s.nodes} nodes × ${s.node_spacing_s} s, ${s.symmetric ? "symmetric" : "asymmetric"}, `
    + `${job.n_unknowns} unknowns, time limit ${s.time_limit_s} s, `
    + `τ rise ${m.tau_rise_s} s, τ fall ${m.tau_fall_s} s, `
    + `budget ${o.max_iterations} iterations${scale ? `, strength ${scale}` : ""}`
    + `${bounds ? `, excitation bounds ${bounds}` : ""}${cons ? `, constraints ${cons}` : ""}`;
}

/** "≥ 0.2 and ≤ 0.3" for a constraint's bounds (`fmt` writes each number). */
export function constraintBounds(c, fmt = String) {
  const sides = [c.lower != null ? `≥ ${fmt(c.lower)}` : null, c.upper != null ? `≤ ${fmt(c.upper)}` : null];
  return sides.filter(Boolean).join(" and ");
}

/** "countermovement_m ≤ 0.005" for one of a spec's constraints. */
function constraintText(c) {
  return `${c.quantity} ${constraintBounds(c)}`;
}

/** "GAS ≤ 0 at 0–0.06 s" for one of a spec's excitation_bounds. */
function boundText(b) {
  const lo = b.lower ?? 0, hi = b.upper ?? 1;
  const range = lo > 0 && hi < 1 ? `in [${lo}, ${hi}]` : hi < 1 ? `≤ ${hi}` : lo > 0 ? `≥ ${lo}` : "free";
  return `${b.muscle} ${range} at ${b.from_s ?? 0}–${b.to_s} s`;
}

/** A table cell: four significant figures, "–" for none. */
export function cell(v) {
  if (v === null || v === undefined) return "–";
  if (typeof v === "number") return sig(v, 4);
  return String(v);
}

export function withinBadge(w) {
  if (w === true || w === "yes") return h("span", { class: "badge yes" }, "yes");
  if (w === false || w === "no") return h("span", { class: "badge no" }, "no");
  return "–";
}

/** The subjects' value: a range, a mean, a list or one number. */
export function subjectsCell(v) {
  if (v && typeof v === "object" && !Array.isArray(v)) {
    const parts = [];
    if (v.min !== undefined && v.max !== undefined && v.min !== null) parts.push(`${cell(v.min)} – ${cell(v.max)}`);
    if (v.mean !== undefined && v.mean !== null) parts.push(`mean ${cell(v.mean)}`);
    return parts.join(", ") || "–";
  }
  if (Array.isArray(v)) return v.map(cell).join(" – ");
  return cell(v);
}
