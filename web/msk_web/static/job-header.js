// The job page's header: title, status badge, actions (cancel, resume, duplicate,
// delete) and the facts of the job.

import { specLine } from "./job-format.js";
import { RESUMABLE, TERMINAL } from "./statuses.js";
import { badge, clear, displayName, h, when } from "./util.js";

/** Appends the header's elements to `view` and keeps them in state.dom. */
export function buildHeader(state, view) {
  const d = state.dom;
  d.title = h("h1", { id: "job-title" });
  d.badgeSlot = h("span", { id: "job-status" });
  d.actions = h("div", { class: "row", style: { gap: "8px", alignItems: "center" } });
  d.meta = h("dl", { class: "kv", id: "job-meta" });
  d.notice = h("div", { id: "job-notice" });
  d.tabs = h("nav", { class: "tabs", id: "job-tabs" });
  d.body = h("div", { id: "job-body" });
  view.append(
    h("div", { class: "page-head" }, h("a", { href: "#/", class: "muted" }, "← Jobs"), d.title,
      d.badgeSlot, h("span", { class: "spacer" }), d.actions),
    h("div", { class: "panel" }, d.meta, d.notice),
    d.tabs, d.body);
}

function resumeControls(state) {
  const { job } = state;
  const more = h("input", { id: "resume-iterations", type: "text", inputmode: "numeric",
    size: 10, "aria-label": "new iteration budget",
    placeholder: job.status === "iteration_limit" ? `budget > ${job.max_iterations}` : "budget",
    title: "new max_iterations (optional; needed after the iteration limit)" });
  const button = h("button", { id: "resume-job", onclick: () => {
    const v = more.value.trim();
    state.act("resume", v ? { max_iterations: Number(v) } : undefined);
  } }, "Resume");
  return [more, button];
}

function actionButtons(state) {
  const { job } = state;
  const out = [];
  if (!TERMINAL.has(job.status)) {
    out.push(h("button", { class: "danger", id: "cancel-job", disabled: job.cancel_requested,
      onclick: () => state.act("cancel") }, job.cancel_requested ? "Cancelling…" : "Cancel"));
  }
  if (RESUMABLE.has(job.status)) out.push(...resumeControls(state));
  if (job.spec) out.push(h("a", { class: "button", href: `#/new?from=${job.id}` }, "Duplicate"));
  if (TERMINAL.has(job.status)) {
    out.push(h("button", { class: "danger", id: "delete-job", onclick: () => state.remove() },
      "Delete"));
  }
  return out;
}

function metaRows(job) {
  return [
    h("dt", {}, "Job id"), h("dd", { class: "mono" }, job.id),
    h("dt", {}, "Created"), h("dd", {}, when(job.created_at),
      job.started_at ? ` · started ${when(job.started_at)}` : "",
      job.finished_at ? ` · finished ${when(job.finished_at)}` : ""),
    h("dt", {}, "Problem"), h("dd", { id: "job-problem" }, specLine(job)),
    job.message ? [h("dt", {}, "Message"), h("dd", {}, job.message)] : null,
    job.error ? [h("dt", {}, "Error"), h("dd", { class: "form-error" }, job.error)] : null,
  ].flat().filter(Boolean);
}

/** Fills the header from state.job. */
export function renderHeader(state) {
  const { job, dom } = state;
  dom.title.textContent = displayName(job.name);
  clear(dom.badgeSlot).append(badge(job.status,
    job.cancel_requested && !TERMINAL.has(job.status) ? "cancel requested" : null));
  clear(dom.actions).append(...actionButtons(state));
  clear(dom.meta).append(...metaRows(job));
}
