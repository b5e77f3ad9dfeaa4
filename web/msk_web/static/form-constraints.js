// The submit form's constraints (spec.constraints): one row per bounded quantity, added and
// removed by hand, the quantities, units and ranges from GET /model. The group is the form
// field "constraints", so a 422 whose loc is constraints.N[.side] lands under it and marks
// row N (form-errors.js).

import { parseNumber } from "./form-fields.js";
import { clear, h } from "./util.js";

const SIDES = ["lower", "upper"];

/** {field, error, details, body, count, quantities}: the group, empty. */
export function constraintsField(quantities) {
  const error = h("div", { class: "field-error", "data-error-for": "constraints", "aria-live": "polite" });
  const body = h("tbody", { id: "constraint-rows" });
  const count = h("span", { class: "muted", id: "constraints-count", style: { fontWeight: 400 } });
  const c = { error, body, count, quantities };
  const add = h("button", { type: "button", id: "add-constraint" }, "Add constraint");
  add.addEventListener("click", () => {
    addRow(c, { quantity: (quantities[0] || {}).quantity });
    recount(c);
    c.body.lastElementChild.querySelector("select").focus();
  });
  c.details = h("details", { class: "strength", id: "constraints-details" },
    h("summary", {}, "Constraints ", count),
    h("div", { class: "constraint-scroll" }, h("table", { class: "constraint-table" },
      h("thead", {}, h("tr", {}, h("th", {}, "quantity"), h("th", {}, "at least"),
        h("th", {}, "at most"), h("th", {}, ""))),
      body)),
    h("div", { class: "row", style: { alignItems: "center", marginTop: "8px" } }, add,
      h("span", { class: "hint" }, "lower ≤ quantity ≤ upper at the optimum; leave a side empty "
        + "for no bound (a squat jump: countermovement at most 0.005 m)")));
  c.field = h("div", { class: "field", "data-field": "constraints" }, c.details, error);
  return c;
}

function quantityOf(c, name) {
  return c.quantities.find((q) => q.quantity === name);
}

function unitText(q) {
  return q ? `${q.unit}, ${q.min}–${q.max}` : "";
}

function addRow(c, con) {
  const select = h("select", { "aria-label": "constrained quantity", "data-side": "quantity" },
    c.quantities.map((q) => h("option", { value: q.quantity, selected: q.quantity === con.quantity,
      title: q.description }, q.quantity)));
  if (con.quantity && !quantityOf(c, con.quantity)) {  // a quantity this release does not know
    select.append(h("option", { value: con.quantity, selected: true }, con.quantity));
  }
  const unit = h("span", { class: "muted hint" });
  const showUnit = () => { unit.textContent = unitText(quantityOf(c, select.value)); };
  select.addEventListener("change", showUnit);
  showUnit();
  const bound = (side) => h("input", { type: "text", inputmode: "decimal", size: 8, "data-side": side,
    "aria-label": `${side} bound`, value: con[side] === undefined || con[side] === null ? "" : String(con[side]) });
  const remove = h("button", { type: "button", class: "remove-constraint", "aria-label": "remove constraint" }, "×");
  const row = h("tr", { class: "constraint-row" }, h("td", {}, select, " ", unit),
    ...SIDES.map((side) => h("td", {}, bound(side))), h("td", {}, remove));
  remove.addEventListener("click", () => { row.remove(); recount(c); });
  c.body.append(row);
}

function recount(c) {
  const n = c.body.children.length;
  c.count.textContent = n ? `(${n})` : "(none: the height alone)";
}

/** Shows `list` (a spec's constraints) as the group's rows; open when there are any. */
export function fillConstraints(c, list) {
  clear(c.body);
  for (const con of list || []) addRow(c, con);
  recount(c);
  if ((list || []).length) c.details.open = true;
}

/** The rows as spec constraints, in order: empty boxes are null (no bound on that side). */
export function collectConstraints(c) {
  return [...c.body.children].map((row) => {
    const con = { quantity: row.querySelector("select").value };
    for (const side of SIDES) con[side] = parseNumber(row.querySelector(`[data-side=${side}]`).value);
    return con;
  });
}

export function clearConstraintMarks(c) {
  for (const el of c.body.querySelectorAll(".invalid")) el.classList.remove("invalid");
}

/** Marks row N (and its side, if the loc names one) of a 422 at constraints.N[.side]. */
export function markConstraint(c, loc) {
  if (loc[0] !== "constraints") return;
  c.details.open = true;
  const row = c.body.children[Number(loc[1])];
  if (!row) return;
  row.classList.add("invalid");
  const input = loc[2] ? row.querySelector(`[data-side=${loc[2]}]`) : null;
  if (input) input.classList.add("invalid");
}
