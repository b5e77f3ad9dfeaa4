// The submit form's fields: which spec paths are editable, their inputs, and reading a
// spec into them and back. A field is {input, field, error} keyed by its spec path.

import { h } from "./util.js";

/** The editable fields: spec path, label, unit, input type, hint. */
export const FIELDS = [
  { path: "name", label: "Name", type: "text", hint: "a label for the jobs list" },
  { path: "nodes", label: "Control nodes", type: "int", unit: "per muscle",
    hint: "paper: 16" },
  { path: "node_spacing_s", label: "Node spacing", type: "float", unit: "s",
    hint: "the paper gives none; 0.02 s puts 16 nodes from 0 to 0.30 s (decision 0046)" },
  { path: "symmetric", label: "Symmetric (left = right)", type: "bool",
    hint: "27 instead of 54 excitations per node" },
  { path: "time_limit_s", label: "Simulation time limit", type: "float", unit: "s",
    hint: "runs end at lift-off (the paper's model: 0.26 s); 0.6 s leaves room" },
  { path: "model.tau_rise_s", label: "Activation rise time τ_rise", type: "float", unit: "s",
    hint: "eq. 7; paper: 0.022 s" },
  { path: "model.tau_fall_s", label: "Activation fall time τ_fall", type: "float", unit: "s",
    hint: "eq. 7; paper: 0.200 s" },
  { path: "optimizer.max_iterations", label: "Iteration budget", type: "int", unit: "SQP iterations",
    hint: "paper problem: 300" },
];

export const getPath = (obj, path) => path.split(".").reduce((o, k) => (o == null ? undefined : o[k]), obj);

export function setPath(obj, path, value) {
  const keys = path.split(".");
  let o = obj;
  for (const k of keys.slice(0, -1)) {
    if (typeof o[k] !== "object" || o[k] === null) o[k] = {};
    o = o[k];
  }
  o[keys[keys.length - 1]] = value;
}

/** A typed number, null for an empty box, or the text itself for the API to refuse. */
export function parseNumber(raw) {
  const s = raw.trim();
  if (s === "") return null;
  const v = Number(s);
  if (!Number.isFinite(v)) return s; // let the API say what is wrong with it
  return v;
}

function checkboxField(f, id, error) {
  const input = h("input", { type: "checkbox", id, name: f.path });
  const field = h("div", { class: "field", "data-field": f.path },
    h("div", { class: "field inline" }, input, h("label", { for: id }, f.label)),
    f.hint ? h("div", { class: "hint" }, f.hint) : null, error);
  return { input, field, error };
}

/** The field of FIELDS entry `f`: {input, field, error}. */
export function fieldEl(f) {
  const id = `f-${f.path.replace(/\./g, "-")}`;
  const error = h("div", { class: "field-error", id: `${id}-error`, "data-error-for": f.path,
    "aria-live": "polite" });
  if (f.type === "bool") return checkboxField(f, id, error);
  const input = h("input", {
    id, name: f.path, type: "text", "aria-describedby": `${id}-error`,
    inputmode: f.type === "int" ? "numeric" : f.type === "float" ? "decimal" : undefined,
  });
  const field = h("div", { class: "field", "data-field": f.path },
    h("label", { for: id }, f.label, f.unit ? h("span", { class: "muted", style: { fontWeight: 400 } },
      ` (${f.unit})`) : null),
    input,
    f.hint ? h("div", { class: "hint" }, f.hint) : null,
    error);
  return { input, field, error };
}

/** One factor per Table III muscle: {field, error, inputs: Map(muscle -> input), details}. */
export function strengthField(muscles) {
  const inputs = new Map();
  const error = h("div", { class: "field-error", "data-error-for": "model.strength_scale" });
  const grid = h("div", { class: "strength-grid" });
  for (const m of muscles) {
    const inp = h("input", { type: "text", inputmode: "decimal", name: `strength_${m}`,
      "data-muscle": m, "aria-label": `${m} strength factor`, size: 5 });
    inputs.set(m, inp);
    grid.append(h("label", {}, h("span", { class: "mono" }, m), inp));
  }
  const details = h("details", { class: "strength", id: "strength-details" },
    h("summary", {}, "Strength scaling per muscle ",
      h("span", { class: "muted", style: { fontWeight: 400 } },
        "(factor on F0 of Table III; 1 = the paper's)")),
    grid);
  const field = h("div", { class: "field", "data-field": "model.strength_scale" }, details, error);
  return { field, error, inputs, details };
}

/** Puts `spec`'s values into the form state's inputs. */
export function fill(fs, spec) {
  for (const f of FIELDS) {
    const { input } = fs.inputs.get(f.path);
    const v = getPath(spec, f.path);
    if (f.type === "bool") input.checked = !!v;
    else input.value = v === undefined || v === null ? "" : String(v);
  }
  const ss = getPath(spec, "model.strength_scale") || {};
  for (const [m, inp] of fs.strength.inputs) inp.value = m in ss ? String(ss[m]) : "1";
  if (Object.keys(ss).length) fs.strength.details.open = true;
}

/** The spec to submit: the base spec with what was typed (empty -> null, factors of 1 left out). */
export function collect(fs) {
  const spec = structuredClone(fs.base);
  for (const f of FIELDS) {
    const { input } = fs.inputs.get(f.path);
    let v;
    if (f.type === "bool") v = input.checked;
    else if (f.type === "text") v = input.value;
    else v = parseNumber(input.value);
    setPath(spec, f.path, v);
  }
  const ss = {};
  for (const [m, inp] of fs.strength.inputs) {
    const v = parseNumber(inp.value);
    if (v === null || v === 1) continue;
    ss[m] = v;
  }
  setPath(spec, "model.strength_scale", ss);
  return spec;
}
