// One job: live progress over server-sent events, results as the paper's figures, 3D replay.
// The page is one state object (job-state.js) that the job-*.js modules work on:
// job-header (title, actions), job-progress (+ job-workers), job-results (+ compare.js),
// job-replay, job-stream (events), job-tabs (which pane shows).

import { api } from "./api.js";
import { act, remove } from "./job-actions.js";
import { buildHeader, renderHeader } from "./job-header.js";
import { disposeReplay } from "./job-replay.js";
import { TABS, createJobState, parseVs } from "./job-state.js";
import { openStream } from "./job-stream.js";
import { rebuild, show } from "./job-tabs.js";
import { TERMINAL } from "./statuses.js";

const isTab = (t) => TABS.some(([k]) => k === t);

/** Renders job `id` into `view` on `tab`; returns {update(tab, query)} for the router. */
export async function renderJob(view, scope, id, tab, query) {
  const job = await api(`/jobs/${encodeURIComponent(id)}`, { signal: scope.signal });
  if (!scope.alive) return null;
  const state = createJobState(job, scope, query);
  state.act = (what, payload) => act(state, what, payload);
  state.remove = () => remove(state);
  scope.onDispose(() => { if (state.es) state.es.close(); });
  scope.onDispose(() => disposeReplay(state));
  scope.onDispose(() => { if (state.figures) state.figures.destroy(); });

  buildHeader(state, view);
  renderHeader(state);
  openStream(state);
  await show(state, isTab(tab) ? tab : TERMINAL.has(job.status) ? "results" : "progress");

  return {
    update(newTab, newQuery) {
      const vs = parseVs(newQuery, state.job.id);
      if (vs.join(",") !== state.vs.join(",")) {
        state.vs = vs;
        if (state.built.results) rebuild(state, "results");
      }
      show(state, isTab(newTab) ? newTab : state.tab || "progress");
    },
  };
}
