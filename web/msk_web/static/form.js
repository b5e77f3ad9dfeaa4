// The submit form: prefilled with the paper's problem (GET /examples), main options
// editable, the API's 422 messages shown next to their fields.

import { ApiError, api, errorText } from "./api.js";
import { displayName, h, toast } from "./util.js";

/** The editable fields: spec path, label, unit, input type, hint. */
const FIELDS = [
  { path: "name", label: "Name", type: "text", hint: "a label for the jobs list" },
  { path: "nodes", label: "Control nodes", type: "int", unit: "per muscle",
    hint: "paper: 16" },
  { path: "node_spacing_s", label: "Node spacing", type: "float", unit: "s", hint: "paper: 0.02 s" },
  { path: "symmetric", label: "Symmetric (left = right)", type: "bool",
    hint: "27 instead of 54 excitations per node" },
  { path: "time_limit_s", label: "Simulation time limit", type: "float", unit: "s",
    hint: "paper: 0.6 s" },
  { path: "model.tau_rise_s", label: "Activation rise time τ_rise", type: "float", unit: "s",
    hint: "eq. 7; paper: 0.022 s" },
  { path: "model.tau_fall_s", label: "Activation fall time τ_fall", type: "float", unit: "s",
    hint: "eq. 7; paper: 0.200 s" },
  { path: "optimizer.max_iterations", label: "Iteration budget", type: "int", unit: "SQP iterations",
    hint: "paper problem: 300" },
];

const getPath = (obj, path) => path.split(".").reduce((o, k) => (o == null ? undefined : o[k]), obj);
function setPath(obj, path, value) {
  const keys = path.split(".");
  let o = obj;
  for (const k of keys.slice(0, -1)) {
    if (typeof o[k] !== "object" || o[k] === null) o[k] = {};
    o = o[k];
  }
  o[keys[keys.length - 1]] = value;
}

function parseNumber(raw) {
  const s = raw.trim();
  if (s === "") return null;
  const v = Number(s);
  if (!Number.isFinite(v)) return s; // let the API say what is wrong with it
  return v;
}

export async function renderForm(view, scope, query) {
  const [examples, model] = await Promise.all([
    api("/examples", { signal: scope.signal }),
    api("/model", { signal: scope.signal }),
  ]);
  if (!scope.alive) return;
  const items = examples.items || [];
  let base = (items.find((e) => e.name === "paper-squat-jump") || items[0] || {}).spec
    || model.defaults;
  let baseLabel = "paper-squat-jump";
  const from = query.get("from");
  if (from) {
    try {
      const job = await api(`/jobs/${encodeURIComponent(from)}`, { signal: scope.signal });
      if (!job.spec) throw new Error("its stored spec no longer parses");
      base = job.spec;
      baseLabel = `job ${displayName(job.name)} (${job.id})`;
    } catch (e) { toast(`could not load job ${from}: ${errorText(e)}`); }
  }

  const inputs = new Map(); // path -> {input, field, error}
  const formError = h("div", { class: "form-error", id: "form-error", role: "alert" });
  const derived = h("span", { class: "muted num", id: "derived" });
  const grid = h("div", { class: "form-grid" });
  for (const f of FIELDS) grid.append(fieldEl(f, inputs));

  // strength scaling, one factor per Table III muscle
  const sInputs = new Map();
  const sErr = h("div", { class: "field-error", "data-error-for": "model.strength_scale" });
  const sGrid = h("div", { class: "strength-grid" });
  for (const m of model.muscles) {
    const inp = h("input", { type: "text", inputmode: "decimal", name: `strength_${m}`,
      "data-muscle": m, "aria-label": `${m} strength factor`, size: 5 });
    sInputs.set(m, inp);
    sGrid.append(h("label", {}, h("span", { class: "mono" }, m), inp));
  }
  const sField = h("div", { class: "field", "data-field": "model.strength_scale" },
    h("details", { class: "strength", id: "strength-details" },
      h("summary", {}, "Strength scaling per muscle ",
        h("span", { class: "muted", style: { fontWeight: 400 } },
          "(factor on F0 of Table III; 1 = the paper's)")),
      sGrid),
    sErr);
  inputs.set("model.strength_scale", { input: null, field: sField, error: sErr });

  const exampleSelect = h("select", { id: "example-select", "aria-label": "start from example" },
    items.map((e) => h("option", { value: e.name, selected: e.name === "paper-squat-jump" }, e.name)));
  exampleSelect.addEventListener("change", () => {
    const ex = items.find((e) => e.name === exampleSelect.value);
    if (ex) { base = ex.spec; baseLabel = ex.name; fill(base); }
  });

  const submit = h("button", { class: "primary", type: "submit", id: "submit-job" }, "Submit job");
  const form = h("form", { id: "job-form", novalidate: true, autocomplete: "off" },
    h("div", { class: "panel" },
      h("div", { class: "row", style: { alignItems: "center", marginBottom: "12px" } },
        h("h2", { style: { margin: 0 } }, "Problem"),
        h("label", { class: "muted", for: "example-select" }, "start from"), exampleSelect,
        from ? h("span", { class: "muted" }, `(prefilled from ${baseLabel})`) : null),
      grid,
      h("div", { style: { marginTop: "14px" } }, sField),
      formError,
      h("div", { class: "form-actions" }, submit, derived),
      h("p", { class: "muted", style: { fontSize: ".85rem", margin: "10px 0 0" } },
        "Other options (penalty weight, optimizer tolerances, initial guess, constraints) are "
        + "kept from the example.")));
  view.append(h("div", { class: "page-head" }, h("h1", {}, "New job")), form);

  function fill(spec) {
    for (const f of FIELDS) {
      const { input } = inputs.get(f.path);
      const v = getPath(spec, f.path);
      if (f.type === "bool") input.checked = !!v;
      else input.value = v === undefined || v === null ? "" : String(v);
    }
    const ss = getPath(spec, "model.strength_scale") || {};
    for (const [m, inp] of sInputs) inp.value = m in ss ? String(ss[m]) : "1";
    if (Object.keys(ss).length) document.getElementById("strength-details").open = true;
    clearErrors();
    updateDerived();
  }

  function collect() {
    const spec = structuredClone(base);
    for (const f of FIELDS) {
      const { input } = inputs.get(f.path);
      let v;
      if (f.type === "bool") v = input.checked;
      else if (f.type === "text") v = input.value;
      else v = parseNumber(input.value);
      setPath(spec, f.path, v);
    }
    const ss = {};
    for (const [m, inp] of sInputs) {
      const v = parseNumber(inp.value);
      if (v === null || v === 1) continue;
      ss[m] = v;
    }
    setPath(spec, "model.strength_scale", ss);
    return spec;
  }

  function updateDerived() {
    const n = Number(inputs.get("nodes").input.value);
    const dt = Number(inputs.get("node_spacing_s").input.value);
    const sym = inputs.get("symmetric").input.checked;
    if (Number.isFinite(n) && n > 0) {
      const span = Number.isFinite(dt) ? `, controls span ${(n * dt).toFixed(2)} s` : "";
      derived.textContent = `${n * (sym ? 27 : 54)} unknowns${span}`;
    } else derived.textContent = "";
  }
  form.addEventListener("input", updateDerived);

  function clearErrors() {
    formError.textContent = "";
    for (const { field, error } of inputs.values()) {
      field.classList.remove("invalid");
      error.textContent = "";
    }
    for (const inp of sInputs.values()) inp.classList.remove("invalid");
  }

  function showErrors(detail) {
    const loose = [];
    let first = null;
    for (const d of detail) {
      const loc = (d.loc || []).slice(d.loc && d.loc[0] === "body" ? 1 : 0).map(String);
      let target = null;
      for (let k = loc.length; k > 0 && !target; k -= 1) target = inputs.get(loc.slice(0, k).join("."));
      const msg = d.msg || "invalid";
      if (!target) { loose.push(`${loc.join(".") || "spec"}: ${msg}`); continue; }
      target.field.classList.add("invalid");
      const prev = target.error.textContent;
      target.error.textContent = prev ? `${prev}; ${msg}` : msg;
      if (loc[1] === "strength_scale" && loc[2] && sInputs.has(loc[2])) {
        sInputs.get(loc[2]).classList.add("invalid");
      }
      if (loc[1] === "strength_scale") document.getElementById("strength-details").open = true;
      first = first || target.field;
    }
    if (loose.length) formError.textContent = loose.join("; ");
    if (first) first.scrollIntoView({ block: "center", behavior: "smooth" });
  }

  form.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    clearErrors();
    submit.disabled = true;
    try {
      const job = await api("/jobs", { method: "POST", body: collect() });
      toast(`submitted ${displayName(job.name)} (${job.id})`);
      location.hash = `#/jobs/${job.id}`;
    } catch (e) {
      if (e instanceof ApiError && e.status === 422 && Array.isArray(e.detail)) showErrors(e.detail);
      else formError.textContent = errorText(e);
    } finally {
      submit.disabled = false;
    }
  });

  fill(base);
}

function fieldEl(f, inputs) {
  const id = `f-${f.path.replace(/\./g, "-")}`;
  const error = h("div", { class: "field-error", id: `${id}-error`, "data-error-for": f.path,
    "aria-live": "polite" });
  let input;
  if (f.type === "bool") {
    input = h("input", { type: "checkbox", id, name: f.path });
    const field = h("div", { class: "field", "data-field": f.path },
      h("div", { class: "field inline" }, input, h("label", { for: id }, f.label)),
      f.hint ? h("div", { class: "hint" }, f.hint) : null, error);
    inputs.set(f.path, { input, field, error });
    return field;
  }
  input = h("input", {
    id, name: f.path, type: "text", "aria-describedby": `${id}-error`,
    inputmode: f.type === "int" ? "numeric" : f.type === "float" ? "decimal" : undefined,
  });
  const field = h("div", { class: "field", "data-field": f.path },
    h("label", { for: id }, f.label, f.unit ? h("span", { class: "muted", style: { fontWeight: 400 } },
      ` (${f.unit})`) : null),
    input,
    f.hint ? h("div", { class: "hint" }, f.hint) : null,
    error);
  inputs.set(f.path, { input, field, error });
  return field;
}
