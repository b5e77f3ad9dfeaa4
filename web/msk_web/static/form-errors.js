// The API's 422 (detail[].loc) shown under the field it names: the longest spec path of
// the loc that is a field (model.strength_scale.VAS -> the strength group, constraints.0.upper
// -> the constraints group, its row 0 marked).

import { clearConstraintMarks, markConstraint } from "./form-constraints.js";

export function clearErrors(fs) {
  fs.dom.formError.textContent = "";
  for (const { field, error } of fs.inputs.values()) {
    field.classList.remove("invalid");
    error.textContent = "";
  }
  for (const inp of fs.strength.inputs.values()) inp.classList.remove("invalid");
  clearConstraintMarks(fs.constraints);
}

function targetOf(fs, loc) {
  for (let k = loc.length; k > 0; k -= 1) {
    const t = fs.inputs.get(loc.slice(0, k).join("."));
    if (t) return t;
  }
  return null;
}

function markStrength(fs, loc) {
  if (loc[1] !== "strength_scale") return;
  if (loc[2] && fs.strength.inputs.has(loc[2])) fs.strength.inputs.get(loc[2]).classList.add("invalid");
  fs.strength.details.open = true;
}

/** Shows FastAPI's detail list; what names no field goes to the form's own error line. */
export function showErrors(fs, detail) {
  const loose = [];
  let first = null;
  for (const d of detail) {
    const loc = (d.loc || []).slice(d.loc && d.loc[0] === "body" ? 1 : 0).map(String);
    const target = targetOf(fs, loc);
    const msg = d.msg || "invalid";
    if (!target) { loose.push(`${loc.join(".") || "spec"}: ${msg}`); continue; }
    target.field.classList.add("invalid");
    const prev = target.error.textContent;
    target.error.textContent = prev ? `${prev}; ${msg}` : msg;
    markStrength(fs, loc);
    markConstraint(fs.constraints, loc);
    first = first || target.field;
  }
  if (loose.length) fs.dom.formError.textContent = loose.join("; ");
  if (first) first.scrollIntoView({ block: "center", behavior: "smooth" });
}
