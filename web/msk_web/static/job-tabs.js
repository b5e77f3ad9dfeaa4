// The job page's tabs: each pane is built the first time it is shown.

import { errorText } from "./api.js";
import { buildProgress, redrawLive, renderStats } from "./job-progress.js";
import { buildReplay } from "./job-replay.js";
import { buildResults } from "./job-results.js";
import { TABS, vsQuery } from "./job-state.js";
import { TERMINAL } from "./statuses.js";
import { clear, h } from "./util.js";

const BUILDERS = { progress: buildProgress, results: buildResults, replay: buildReplay };

export function renderTabs(state) {
  const { dom, job } = state;
  clear(dom.tabs);
  const q = vsQuery(state.vs);
  for (const [key, label] of TABS) {
    dom.tabs.append(h("a", { href: `#/jobs/${job.id}/${key}${q}`,
      class: state.tab === key ? "active" : "", "data-tab": key }, label));
  }
}

function ensurePanes(state, tab) {
  for (const [key] of TABS) {
    if (!state.panes[key]) {
      state.panes[key] = h("section", { id: `pane-${key}`, hidden: true });
      state.dom.body.append(state.panes[key]);
    }
    state.panes[key].hidden = key !== tab;
  }
}

/** Shows `tab`, building its pane if it was not built (or was built while running). */
export async function show(state, tab) {
  state.tab = tab;
  renderTabs(state);
  ensurePanes(state, tab);
  if (state.replay) state.replay.setActive(tab === "replay");
  if (state.built[tab]) return;
  state.built[tab] = TERMINAL.has(state.job.status) ? "final" : "live";
  const pane = state.panes[tab];
  try { await BUILDERS[tab](state, pane); } catch (e) {
    if (state.scope.alive) { console.warn(e); pane.append(h("div", { class: "form-error" }, errorText(e))); }
  }
  if (tab === "progress") { renderStats(state); redrawLive(state); }
}

/** Forgets a built pane so that the next show() builds it again. */
export function rebuild(state, tab) {
  state.built[tab] = false;
  if (tab === "results" && state.figures) { state.figures.destroy(); state.figures = null; }
  if (state.panes[tab]) clear(state.panes[tab]);
}
