// The jobs list: status, progress, best jump height; refreshed every few seconds.

import { api, errorText } from "./api.js";
import { STATUSES, TERMINAL } from "./statuses.js";
import { noLiftoffMark } from "./job-format.js";
import { badge, clear, displayName, duration, h, num, progressBar, when } from "./util.js";

export async function renderJobs(view, scope) {
  let filter = "";
  const tbody = h("tbody");
  const info = h("span", { class: "muted num" });
  const err = h("div", { class: "form-error" });
  const select = h("select", { id: "status-filter", "aria-label": "status filter",
    onchange: () => { filter = select.value; refresh(); } },
  ["", ...STATUSES].map((s) => h("option", { value: s }, s ? s.replace("_", " ") : "all statuses")));

  view.append(
    h("div", { class: "page-head" },
      h("h1", {}, "Jobs"), info, h("span", { class: "spacer" }), select,
      h("a", { class: "button primary", href: "#/new" }, "New job")),
    err,
    h("div", { class: "panel" },
      h("div", { class: "table-wrap" },
        h("table", { id: "jobs-table" },
          h("thead", {}, h("tr", {},
            h("th", {}, "Name"), h("th", {}, "Status"), h("th", {}, "Progress"),
            h("th", { class: "num" }, "Best jump"), h("th", { class: "num hide-sm" }, "Objective"),
            h("th", { class: "num hide-sm" }, "s / iteration"), h("th", { class: "num hide-sm" }, "ETA"),
            h("th", { class: "hide-sm" }, "Created"))),
          tbody))));

  async function refresh() {
    try {
      const q = new URLSearchParams({ limit: "50", offset: "0" });
      if (filter) q.set("status", filter);
      const page = await api(`/jobs?${q}`, { signal: scope.signal });
      if (!scope.alive) return;
      err.textContent = "";
      info.textContent = `${page.total} job${page.total === 1 ? "" : "s"}`
        + (page.total > page.items.length ? `, newest ${page.items.length} shown` : "");
      clear(tbody);
      if (!page.items.length) {
        tbody.append(h("tr", {}, h("td", { colspan: 8, class: "empty" },
          filter ? "No jobs with this status." : "No jobs yet. ",
          filter ? null : h("a", { href: "#/new" }, "Submit the paper's problem"))));
      }
      for (const j of page.items) tbody.append(row(j));
    } catch (e) {
      if (scope.alive && e.name !== "AbortError") err.textContent = errorText(e);
    }
  }

  await refresh();
  scope.interval(refresh, 3000);
}

function row(j) {
  const go = () => { location.hash = `#/jobs/${j.id}`; };
  return h("tr", { class: "link", "data-job": j.id, onclick: go },
    h("td", {}, h("a", { href: `#/jobs/${j.id}`, onclick: (e) => e.stopPropagation() }, displayName(j.name)),
      h("div", { class: "muted mono", style: { fontSize: ".75rem" } }, j.id),
      j.status === "invalid" && j.error ? h("div", { class: "form-error job-error" }, j.error) : null),
    h("td", {}, badge(j.status, j.cancel_requested && !isTerminal(j) ? "cancelling" : null)),
    h("td", { class: "nowrap num-left" }, j.status === "invalid" ? "–" : [
      progressBar(j.iterations_done, j.max_iterations), `${j.iterations_done} / ${j.max_iterations}`]),
    h("td", { class: "num", "data-col": "best" }, bestJump(j)),
    h("td", { class: "num hide-sm" }, j.last_objective === null ? "–" : num(j.last_objective, 4)),
    h("td", { class: "num hide-sm" }, duration(j.seconds_per_iteration)),
    h("td", { class: "num hide-sm" }, isTerminal(j) ? "–" : duration(j.eta_s)),
    h("td", { class: "hide-sm" }, when(j.created_at)));
}

const isTerminal = (j) => TERMINAL.has(j.status);

/** The best iteration's jump; "no lift-off" for a result still on the ground at its time
 * limit, whose height is eq. 10 read there, no jump (JobSummary.no_liftoff). */
function bestJump(j) {
  if (j.no_liftoff) return noLiftoffMark();
  return j.best_jump_height_m === null ? "–" : `${num(j.best_jump_height_m, 3)} m`;
}
