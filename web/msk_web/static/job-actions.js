// The header's actions: cancel, resume and delete.

import { api, errorText } from "./api.js";
import { renderHeader } from "./job-header.js";
import { renderStats } from "./job-progress.js";
import { openStream } from "./job-stream.js";
import { displayName, toast } from "./util.js";

/** POST /jobs/{id}/{what} ("cancel" or "resume", with an optional body). */
export async function act(state, what, payload) {
  try {
    const job = await api(`/jobs/${state.job.id}/${what}`, { method: "POST", body: payload });
    state.job = { ...state.job, ...job };
    toast(what === "cancel" ? "cancel requested" : "job queued again");
    renderHeader(state);
    renderStats(state);
    if (what === "resume") {
      state.finishedOnce = false;
      state.wasTerminalAtOpen = false;
      openStream(state);
    }
  } catch (e) { toast(errorText(e), 6000); }
}

/** Deletes the job after asking, then goes back to the list. */
export async function remove(state) {
  const { job } = state;
  const n = job.iterations_done;
  const ask = `Delete job “${displayName(job.name)}” (${job.id}) with its ${n} iteration`
    + `${n === 1 ? "" : "s"} and results? This cannot be undone.`;
  if (!window.confirm(ask)) return;
  try {
    await api(`/jobs/${job.id}`, { method: "DELETE" });
    toast(`deleted job ${job.id}`);
    location.hash = "#/";
  } catch (e) { toast(errorText(e), 6000); }
}
