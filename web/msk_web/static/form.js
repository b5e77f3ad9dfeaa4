// The submit form: prefilled with the paper's problem (GET /examples), main options
// editable, the API's 422 messages shown next to their fields. One form state object
// `fs` = {base, baseLabel, items, inputs: Map(path -> {input, field, error}),
// strength: {field, error, inputs, details}, constraints: (form-constraints.js),
// dom: {form, formError, derived, submit}} is shared with form-fields.js (the fields),
// form-constraints.js (the constraint rows) and form-errors.js (the 422s).

import { ApiError, api, errorText } from "./api.js";
import { collectConstraints, constraintsField, fillConstraints } from "./form-constraints.js";
import { clearErrors, showErrors } from "./form-errors.js";
import { FIELDS, collect, fieldEl, fill, strengthField } from "./form-fields.js";
import { displayName, h, toast } from "./util.js";

async function loadBase(scope, query) {
  const [examples, model] = await Promise.all([
    api("/examples", { signal: scope.signal }),
    api("/model", { signal: scope.signal }),
  ]);
  const items = examples.items || [];
  const fs = { items, model, baseLabel: "paper-squat-jump",
    base: (items.find((e) => e.name === "paper-squat-jump") || items[0] || {}).spec || model.defaults };
  const from = query.get("from");
  if (from) {
    try {
      const job = await api(`/jobs/${encodeURIComponent(from)}`, { signal: scope.signal });
      if (!job.spec) throw new Error("its stored spec no longer parses");
      fs.base = job.spec;
      fs.baseLabel = `job ${displayName(job.name)} (${job.id})`;
    } catch (e) { toast(`could not load job ${from}: ${errorText(e)}`); }
  }
  fs.from = from;
  return fs;
}

function exampleSelect(fs) {
  const select = h("select", { id: "example-select", "aria-label": "start from example" },
    fs.items.map((e) => h("option", { value: e.name, selected: e.name === "paper-squat-jump" }, e.name)));
  select.addEventListener("change", () => {
    const ex = fs.items.find((e) => e.name === select.value);
    if (ex) { fs.base = ex.spec; fs.baseLabel = ex.name; refill(fs); }
  });
  return select;
}

function buildForm(fs, view) {
  const grid = h("div", { class: "form-grid" });
  fs.inputs = new Map();
  for (const f of FIELDS) {
    const el = fieldEl(f);
    fs.inputs.set(f.path, el);
    grid.append(el.field);
  }
  fs.strength = strengthField(fs.model.muscles);
  fs.inputs.set("model.strength_scale", { input: null, field: fs.strength.field, error: fs.strength.error });
  fs.constraints = constraintsField(fs.model.constraints || []);
  fs.inputs.set("constraints", { input: null, field: fs.constraints.field, error: fs.constraints.error });
  const d = { formError: h("div", { class: "form-error", id: "form-error", role: "alert" }),
    derived: h("span", { class: "muted num", id: "derived" }),
    submit: h("button", { class: "primary", type: "submit", id: "submit-job" }, "Submit job") };
  d.form = h("form", { id: "job-form", novalidate: true, autocomplete: "off" },
    h("div", { class: "panel" },
      h("div", { class: "row", style: { alignItems: "center", marginBottom: "12px" } },
        h("h2", { style: { margin: 0 } }, "Problem"),
        h("label", { class: "muted", for: "example-select" }, "start from"), exampleSelect(fs),
        fs.from ? h("span", { class: "muted" }, `(prefilled from ${fs.baseLabel})`) : null),
      grid, h("div", { style: { marginTop: "14px" } }, fs.strength.field),
      h("div", { style: { marginTop: "14px" } }, fs.constraints.field), d.formError,
      h("div", { class: "form-actions" }, d.submit, d.derived),
      h("p", { class: "muted", style: { fontSize: ".85rem", margin: "10px 0 0" } },
        "Other options (penalty weight, optimizer tolerances, initial guess, excitation "
        + "bounds) are kept from the example.")));
  fs.dom = d;
  view.append(h("div", { class: "page-head" }, h("h1", {}, "New job")), d.form);
}

/** Below this time limit a jump like the paper's (lift-off at 0.26 s) may not have left the
 * ground yet: the result would be no jump (results.no_liftoff_text). */
const SHORT_LIMIT_S = 0.3;

/** "108 unknowns, nodes from 0 to 0.24 s" from the nodes, spacing and symmetry typed, and a
 * caution for a time limit that may end before lift-off. */
function updateDerived(fs) {
  const n = Number(fs.inputs.get("nodes").input.value);
  const dt = Number(fs.inputs.get("node_spacing_s").input.value);
  const sym = fs.inputs.get("symmetric").input.checked;
  const limit = Number(fs.inputs.get("time_limit_s").input.value);
  if (Number.isFinite(n) && n > 0) {
    const span = Number.isFinite(dt) ? `, nodes from 0 to ${((n - 1) * dt).toFixed(2)} s` : "";
    const short = Number.isFinite(limit) && limit > 0 && limit < SHORT_LIMIT_S
      ? `; a ${limit} s limit may end before lift-off (the paper's model: 0.26 s)` : "";
    fs.dom.derived.textContent = `${n * (sym ? 27 : 54)} unknowns${span}${short}`;
  } else fs.dom.derived.textContent = "";
}

function refill(fs) {
  fill(fs, fs.base);
  fillConstraints(fs.constraints, fs.base.constraints);
  clearErrors(fs);
  updateDerived(fs);
}

async function submit(fs, ev) {
  ev.preventDefault();
  clearErrors(fs);
  fs.dom.submit.disabled = true;
  try {
    const spec = { ...collect(fs), constraints: collectConstraints(fs.constraints) };
    const job = await api("/jobs", { method: "POST", body: spec });
    toast(`submitted ${displayName(job.name)} (${job.id})`);
    location.hash = `#/jobs/${job.id}`;
  } catch (e) {
    if (e instanceof ApiError && e.status === 422 && Array.isArray(e.detail)) showErrors(fs, e.detail);
    else fs.dom.formError.textContent = errorText(e);
  } finally {
    fs.dom.submit.disabled = false;
  }
}

export async function renderForm(view, scope, query) {
  const fs = await loadBase(scope, query);
  if (!scope.alive) return;
  buildForm(fs, view);
  fs.dom.form.addEventListener("input", () => updateDerived(fs));
  fs.dom.form.addEventListener("submit", (ev) => submit(fs, ev));
  refill(fs);
}
