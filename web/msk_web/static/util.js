// Small DOM and formatting helpers (no framework).

/** h("div", {class: "x", onclick: f}, child, "text", [more]) -> Element */
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k.startsWith("on") && typeof v === "function") el.addEventListener(k.slice(2), v);
    else if (k === "class") el.className = v;
    else if (k === "dataset") Object.assign(el.dataset, v);
    else if (k === "style" && typeof v === "object") Object.assign(el.style, v);
    else if (v === true) el.setAttribute(k, "");
    else el.setAttribute(k, String(v));
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const c of children) {
    if (c === undefined || c === null || c === false) continue;
    if (Array.isArray(c)) append(el, c);
    else el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
}

export function clear(el) {
  while (el.firstChild) el.removeChild(el.firstChild);
  return el;
}

const isNum = (x) => typeof x === "number" && Number.isFinite(x);

/** A number with a fixed number of decimals, or "–". */
export function num(x, dec = 3) {
  return isNum(x) ? x.toFixed(dec) : "–";
}

/** A number with its unit, e.g. "0.412 m", or "–". */
export function withUnit(x, unit, dec = 3) {
  return isNum(x) ? `${x.toFixed(dec)} ${unit}` : "–";
}

/** Three significant figures, scientific for very small/large magnitudes. */
export function sig(x, n = 4) {
  if (!isNum(x)) return "–";
  const a = Math.abs(x);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return x.toExponential(n - 1);
  return Number(x.toPrecision(n)).toString();
}

/** Seconds as "12.3 s", "4 min 05 s", "1 h 02 min". */
export function duration(s) {
  if (!isNum(s)) return "–";
  if (s < 60) return `${s.toFixed(s < 10 ? 2 : 1)} s`;
  const m = Math.floor(s / 60);
  if (m < 60) return `${m} min ${String(Math.round(s - 60 * m)).padStart(2, "0")} s`;
  const hr = Math.floor(m / 60);
  return `${hr} h ${String(m - 60 * hr).padStart(2, "0")} min`;
}

export function when(epoch) {
  if (!isNum(epoch)) return "–";
  const d = new Date(epoch * 1000);
  const now = new Date();
  const sameDay = d.toDateString() === now.toDateString();
  return sameDay ? d.toLocaleTimeString([], { hour: "2-digit", minute: "2-digit", second: "2-digit" })
    : d.toLocaleString([], { dateStyle: "medium", timeStyle: "short" });
}

const STATUS_LABEL = {
  queued: "queued", running: "running", converged: "converged", stalled: "stalled",
  iteration_limit: "iteration limit", cancelled: "cancelled", failed: "failed", invalid: "invalid",
};

// Bidirectional controls (U+202E and kin) make a name display other than it reads; the API
// refuses them in new names, and names stored before are shown without them.
const BIDI_CONTROLS = /[\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]/g;

/** A job name as it may be shown: without bidirectional control characters. */
export function displayName(name) {
  return String(name ?? "").replace(BIDI_CONTROLS, "");
}

export function badge(status, extra) {
  return h("span", { class: `badge ${status}`, "data-status": status },
    STATUS_LABEL[status] || status, extra ? ` · ${extra}` : null);
}

export function progressBar(done, max) {
  const f = max > 0 ? Math.max(0, Math.min(1, done / max)) : 0;
  return h("span", { class: "progress", title: `${done} / ${max}` },
    h("span", { style: { width: `${(100 * f).toFixed(1)}%` } }));
}

let toastTimer = 0;
export function toast(msg, ms = 4000) {
  const el = document.getElementById("toast");
  if (!el) return;
  el.textContent = msg;
  el.hidden = false;
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => { el.hidden = true; }, ms);
}

export function stat(label, value, unit, attrs = {}) {
  return h("div", { class: "stat", ...attrs },
    h("div", { class: "k" }, label),
    h("div", { class: "v" }, h("span", { class: "val" }, value),
      unit ? h("span", { class: "u" }, ` ${unit}`) : null));
}
