// msk-opt dashboard: hash router, health and token, page lifetimes.
// Routes: #/ (jobs), #/new[?from=ID], #/jobs/ID[/progress|/results|/replay][?vs=ID2,ID3...],
// #/studies[/ID]

import { api, getToken, setToken } from "./api.js";
import { loadStatuses } from "./statuses.js";
import { clear, h } from "./util.js";

/** One page's lifetime: timers, streams and plots registered here end on navigation. */
class Scope {
  constructor() {
    this.disposers = [];
    this.controller = new AbortController();
    this.alive = true;
  }
  get signal() { return this.controller.signal; }
  onDispose(fn) { if (this.alive) this.disposers.push(fn); else fn(); }
  interval(fn, ms) { const id = setInterval(fn, ms); this.onDispose(() => clearInterval(id)); }
  dispose() {
    this.alive = false;
    this.controller.abort();
    for (const fn of this.disposers.splice(0).reverse()) {
      try { fn(); } catch (err) { console.warn("dispose", err); }
    }
  }
}

export const state = { health: null };

let current = null;
let currentKey = "";

function parseHash() {
  const raw = location.hash.replace(/^#/, "") || "/";
  const [path, query = ""] = raw.split("?");
  const parts = path.split("/").filter(Boolean);
  return { parts, query: new URLSearchParams(query), raw };
}

async function route() {
  const { parts, query, raw } = parseHash();
  const view = document.getElementById("view");
  // Same job page, other tab or comparison: the job page handles it itself.
  if (current && current.page && current.page.update && parts[0] === "jobs"
      && current.jobId === parts[1]) {
    current.page.update(parts[2] || "", query);
    setNav(parts);
    currentKey = raw;
    return;
  }
  if (current) current.scope.dispose();
  const scope = new Scope();
  current = { scope, page: null, jobId: null };
  currentKey = raw;
  clear(view);
  setNav(parts);
  try {
    if (parts.length === 0 || parts[0] === "jobs" && parts.length === 1) {
      const m = await import("./jobs.js");
      await m.renderJobs(view, scope);
    } else if (parts[0] === "new") {
      const m = await import("./form.js");
      await m.renderForm(view, scope, query);
    } else if (parts[0] === "jobs") {
      const m = await import("./job.js");
      current.jobId = parts[1];
      current.page = await m.renderJob(view, scope, parts[1], parts[2] || "", query);
    } else if (parts[0] === "studies") {
      await (await import("./study.js")).renderStudies(view, scope, parts[1]);
    } else {
      view.append(h("div", { class: "panel empty" }, "No such page. ", h("a", { href: "#/" }, "Jobs")));
    }
  } catch (err) {
    if (scope.alive) {
      console.warn(err);
      view.append(h("div", { class: "panel form-error" }, String(err.message || err)));
    }
  }
  if (scope.alive) view.focus({ preventScroll: true });
}

function setNav(parts) {
  const key = parts[0] === "new" ? "new" : parts[0] === "studies" ? "studies" : "jobs";
  for (const a of document.querySelectorAll(".topnav a")) {
    a.classList.toggle("active", a.dataset.nav === key);
  }
}

async function pollHealth() {
  const el = document.getElementById("health");
  try {
    const hh = await api("/health");
    state.health = hh;
    clear(el).append(
      h("span", { class: "dot" }),
      `${hh.mode}, ${hh.database}, v${hh.version} · `,
      h("span", { class: "num" }, `${hh.jobs?.running ?? 0} running, ${hh.jobs?.queued ?? 0} queued`),
    );
    document.getElementById("token-box").hidden = !hh.auth_required;
  } catch {
    clear(el).append(h("span", { class: "dot down" }), "server unreachable");
  }
}

function initToken() {
  const input = document.getElementById("token-input");
  input.value = getToken();
  input.addEventListener("input", () => setToken(input.value.trim()));
  document.getElementById("token-box").addEventListener("submit", (e) => {
    e.preventDefault();
    setToken(input.value.trim());
  });
}

initToken();
pollHealth();
setInterval(pollHealth, 10000);
window.addEventListener("hashchange", () => {
  if (parseHash().raw !== currentKey) route();
});
loadStatuses().then(route);
