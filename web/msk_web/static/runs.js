// Loading finished jobs for plots: a run is {job, result, traj} (docs/api.md: JobDetail,
// Result, Trajectory).

import { api, errorText } from "./api.js";

/** GET /jobs/{id}/trajectory at the 100 frames per second the plots and replay use. */
export function loadTrajectory(id, signal) {
  return api(`/jobs/${encodeURIComponent(id)}/trajectory?fps=100`, { signal });
}

/** One finished job as a run: {job, result, traj}; rejects if any of the three fails. */
export async function loadRun(id, signal) {
  const path = `/jobs/${encodeURIComponent(id)}`;
  const [job, result, traj] = await Promise.all([api(path, { signal }),
    api(`${path}/result`, { signal }), loadTrajectory(id, signal)]);
  return { job, result, traj };
}

/** Runs of `ids` in their order: {runs: [run], errors: [{id, message}]} (never rejects). */
export async function loadRuns(ids, signal) {
  const settled = await Promise.allSettled(ids.map((id) => loadRun(id, signal)));
  const runs = [];
  const errors = [];
  settled.forEach((s, k) => {
    if (s.status === "fulfilled") runs.push(s.value);
    else errors.push({ id: ids[k], message: errorText(s.reason) });
  });
  return { runs, errors };
}
