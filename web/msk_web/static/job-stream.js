// The job's server-sent events: status changes and iterations as they happen.

import { api } from "./api.js";
import { renderHeader } from "./job-header.js";
import { addIteration, redrawLive, renderStats } from "./job-progress.js";
import { disposeReplay } from "./job-replay.js";
import { rebuild, show } from "./job-tabs.js";
import { TERMINAL } from "./statuses.js";
import { clear, h } from "./util.js";

/** (Re)opens the job's event stream (job.js closes it when the page's scope ends). */
export function openStream(state) {
  if (state.es) state.es.close();
  const es = new EventSource(`/jobs/${encodeURIComponent(state.job.id)}/events`);
  state.es = es;
  const onStatus = (e) => {
    const was = state.job.status;
    state.job = { ...state.job, ...JSON.parse(e.data) };
    renderHeader(state);
    renderStats(state);
    if (!TERMINAL.has(was) && TERMINAL.has(state.job.status)) finished(state);
  };
  es.addEventListener("status", onStatus);
  es.addEventListener("iteration", (e) => addIteration(state, JSON.parse(e.data)));
  es.addEventListener("end", (e) => {
    es.close();
    if (state.es === es) state.es = null;
    onStatus(e);
    finished(state);
  });
}

function finishedNotice(state) {
  const { job } = state;
  return h("p", { class: "muted", style: { margin: "8px 0 0" } },
    `Finished: ${job.status.replace("_", " ")}. `,
    h("a", { href: `#/jobs/${job.id}/results`, id: "see-results" }, "See the results"), " · ",
    h("a", { href: `#/jobs/${job.id}/replay` }, "3D replay"));
}

/** Once per run to the end: reloads the job and rebuilds the panes built while it ran. */
export async function finished(state) {
  if (state.finishedOnce) return;
  state.finishedOnce = true;
  try {
    state.job = await api(`/jobs/${state.job.id}`, { signal: state.scope.signal });
  } catch { /* keep the summary */ }
  if (!state.scope.alive) return;
  renderHeader(state);
  renderStats(state);
  redrawLive(state);
  clear(state.dom.notice);
  if (state.tab === "progress" && state.live.it.length && !state.wasTerminalAtOpen) {
    state.dom.notice.append(finishedNotice(state));
  }
  // panes built while the job ran say "appears when the job finishes": build them again
  if (state.built.results === "live") rebuild(state, "results");
  if (state.built.replay === "live") { disposeReplay(state); rebuild(state, "replay"); }
  if (state.tab !== "progress" && !state.built[state.tab]) show(state, state.tab);
}
