// The job statuses and which of them are terminal or resumable: the API's definition
// (GET /statuses: {"statuses": [...], "resumable": [...], "terminal": [...]}), fetched
// once at start-up by app.js. Until a server answers it (an older one says 404), the
// built-in copy below stands in, and <html data-statuses="built-in"> says so.

import { api } from "./api.js";

const BUILT_IN = {
  statuses: ["queued", "running", "converged", "stalled", "iteration_limit", "cancelled", "failed",
    "invalid"],
  // every status but queued and running; an invalid job (its stored record no longer
  // parses) can only be deleted
  terminal: ["converged", "stalled", "iteration_limit", "cancelled", "failed", "invalid"],
  resumable: ["cancelled", "failed", "iteration_limit"],
};

/** Every status, in the API's order (filled in place by loadStatuses). */
export const STATUSES = [...BUILT_IN.statuses];
/** Statuses after which a job never runs again unless resumed. */
export const TERMINAL = new Set(BUILT_IN.terminal);
/** Statuses from which POST /jobs/{id}/resume queues a job again. */
export const RESUMABLE = new Set(BUILT_IN.resumable);

const isNames = (v) => Array.isArray(v) && v.length > 0 && v.every((s) => typeof s === "string");

function apply(def, source) {
  STATUSES.splice(0, STATUSES.length, ...def.statuses);
  TERMINAL.clear();
  for (const s of def.terminal) TERMINAL.add(s);
  RESUMABLE.clear();
  for (const s of def.resumable) RESUMABLE.add(s);
  document.documentElement.dataset.statuses = source;
}

/** Reads GET /statuses into STATUSES, TERMINAL and RESUMABLE; keeps the built-in copy
 * (and says so on <html data-statuses>) when the server has no such endpoint, answers
 * something else, or takes over 5 s. Never throws. */
export async function loadStatuses() {
  try {
    const def = await api("/statuses", { signal: AbortSignal.timeout(5000) });
    if (def && isNames(def.statuses) && Array.isArray(def.terminal)
        && Array.isArray(def.resumable)) {
      apply(def, "api");
      return;
    }
    console.warn("GET /statuses: unexpected answer; using the built-in statuses");
  } catch { /* an older server: the built-in statuses stand in */ }
  apply(BUILT_IN, "built-in");
}
