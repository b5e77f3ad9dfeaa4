// The 3D replay tab: loads replay.js (and three.js) only when it opens.

import { errorText } from "./api.js";
import { loadTrajectory } from "./runs.js";
import { TERMINAL } from "./statuses.js";
import { h } from "./util.js";

export function disposeReplay(state) {
  if (state.replay) { state.replay.dispose(); state.replay = null; }
}

/** Builds the replay into `pane` once the job has a result. */
export async function buildReplay(state, pane) {
  const { job, scope } = state;
  if (!TERMINAL.has(job.status)) {
    pane.append(h("div", { class: "panel empty" }, "The replay appears when the job finishes."));
    return;
  }
  if (!job.result) {
    pane.append(h("div", { class: "panel empty", id: "replay-missing" },
      "No optimal jump to replay: the job ended without a result."));
    return;
  }
  const loading = h("p", { class: "muted", id: "replay-loading" }, "Loading the 3D viewer…");
  pane.append(loading);
  try {
    const [mod, traj] = await Promise.all([
      import("./replay.js"),
      state.traj ? state.traj : loadTrajectory(job.id, scope.signal),
    ]);
    if (!scope.alive) return;
    state.traj = traj;
    loading.remove();
    state.replay = mod.createReplay(pane, traj);
  } catch (e) {
    loading.remove();
    pane.append(h("div", { class: "panel empty", id: "replay-missing" }, errorText(e)));
  }
}
