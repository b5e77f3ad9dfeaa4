// One job: live progress over server-sent events, results as the paper's figures, 3D replay.

import { ApiError, TERMINAL, api, errorText } from "./api.js";
import { COLORS, joinSeries, linePlot } from "./plots.js";
import { badge, clear, displayName, duration, h, num, progressBar, sig, stat, toast, when } from "./util.js";

const TABS = [["progress", "Progress"], ["results", "Results"], ["replay", "3D replay"]];

const finite = (v) => (typeof v === "number" && Number.isFinite(v) ? v : null);

export async function renderJob(view, scope, id, tab, query) {
  let job = await api(`/jobs/${encodeURIComponent(id)}`, { signal: scope.signal });
  if (!scope.alive) return null;

  const page = {
    tab: "", vs: query.get("vs") || "",
    panes: {}, built: {}, iterations: [], lastIteration: -1, es: null,
    traj: null, result: null, exportsList: null,
  };

  // ------------------------------------------------------------------ header
  const title = h("h1", { id: "job-title" });
  const badgeSlot = h("span", { id: "job-status" });
  const actions = h("div", { class: "row", style: { gap: "8px", alignItems: "center" } });
  const meta = h("dl", { class: "kv", id: "job-meta" });
  const notice = h("div", { id: "job-notice" });
  const tabs = h("nav", { class: "tabs", id: "job-tabs" });
  const body = h("div", { id: "job-body" });
  view.append(
    h("div", { class: "page-head" }, h("a", { href: "#/", class: "muted" }, "← Jobs"), title,
      badgeSlot, h("span", { class: "spacer" }), actions),
    h("div", { class: "panel" }, meta, notice),
    tabs, body);

  function renderHeader() {
    title.textContent = displayName(job.name);
    clear(badgeSlot).append(badge(job.status,
      job.cancel_requested && !TERMINAL.has(job.status) ? "cancel requested" : null));
    clear(actions);
    if (!TERMINAL.has(job.status)) {
      actions.append(h("button", { class: "danger", id: "cancel-job", disabled: job.cancel_requested,
        onclick: () => act("cancel") }, job.cancel_requested ? "Cancelling…" : "Cancel"));
    }
    if (["cancelled", "failed", "iteration_limit"].includes(job.status)) {
      const more = h("input", { id: "resume-iterations", type: "text", inputmode: "numeric",
        size: 10, "aria-label": "new iteration budget",
        placeholder: job.status === "iteration_limit" ? `budget > ${job.max_iterations}` : "budget",
        title: "new max_iterations (optional; needed after the iteration limit)" });
      actions.append(more, h("button", { id: "resume-job", onclick: () => {
        const v = more.value.trim();
        act("resume", v ? { max_iterations: Number(v) } : undefined);
      } }, "Resume"));
    }
    if (job.spec) actions.append(h("a", { class: "button", href: `#/new?from=${job.id}` }, "Duplicate"));
    if (TERMINAL.has(job.status)) {
      actions.append(h("button", { class: "danger", id: "delete-job", onclick: remove }, "Delete"));
    }
    clear(meta).append(...[
      h("dt", {}, "Job id"), h("dd", { class: "mono" }, job.id),
      h("dt", {}, "Created"), h("dd", {}, when(job.created_at),
        job.started_at ? ` · started ${when(job.started_at)}` : "",
        job.finished_at ? ` · finished ${when(job.finished_at)}` : ""),
      h("dt", {}, "Problem"), h("dd", {}, specLine(job)),
      job.message ? [h("dt", {}, "Message"), h("dd", {}, job.message)] : null,
      job.error ? [h("dt", {}, "Error"), h("dd", { class: "form-error" }, job.error)] : null,
    ].flat().filter(Boolean));
  }

  async function remove() {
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

  async function act(what, payload) {
    try {
      job = { ...job, ...(await api(`/jobs/${job.id}/${what}`, { method: "POST", body: payload })) };
      toast(what === "cancel" ? "cancel requested" : "job queued again");
      renderHeader();
      renderStats();
      if (what === "resume") {
        finishedOnce = false;
        wasTerminalAtOpen = false;
        openStream();
      }
    } catch (e) { toast(errorText(e), 6000); }
  }

  function renderTabs() {
    clear(tabs);
    const q = page.vs ? `?vs=${page.vs}` : "";
    for (const [key, label] of TABS) {
      tabs.append(h("a", { href: `#/jobs/${job.id}/${key}${q}`, class: page.tab === key ? "active" : "",
        "data-tab": key }, label));
    }
  }

  // ------------------------------------------------------------------ progress
  const stats = {};
  const iterRows = h("tbody");
  const workersEl = h("div", { class: "workers", id: "workers" });
  const live = {
    it: [], obj: [], jh: [], step: [], tr: [], sim: [], opt: [], tot: [],
    plots: [], pending: false,
  };

  function buildProgress(pane) {
    const statsEl = h("div", { class: "stats", id: "job-stats" });
    const add = (key, label, unit) => {
      const el = stat(label, "–", unit, { "data-stat": key });
      stats[key] = el.querySelector(".val");
      statsEl.append(el);
    };
    add("iter", "Iteration", "");
    add("best", "Best jump height", "m");
    add("obj", "Objective", "m");
    add("step", "Step size", "");
    add("spi", "Time / iteration", "s");
    add("split", "Simulation / optimizer", "s");
    add("eta", "Estimated time left", "");
    const plotGrid = h("div", { class: "grid2", id: "live-plots" });
    live.grid = plotGrid;
    pane.append(statsEl,
      h("div", { class: "panel" }, h("h2", {}, "Optimizer history"),
        h("p", { class: "muted", style: { margin: "0 0 8px", fontSize: ".85rem" } },
          "Updated live from the job's event stream (one point per SQP iteration). ",
          live.hint = h("strong", { id: "live-hint" })),
        plotGrid),
      h("div", { class: "grid2" },
        h("div", { class: "panel" }, h("h2", {}, "Iterations"),
          h("div", { class: "table-wrap", style: { maxHeight: "340px", overflowY: "auto" } },
            h("table", { id: "iterations-table" },
              h("thead", {}, h("tr", {}, h("th", { class: "num" }, "#"),
                h("th", { class: "num" }, "Objective"), h("th", { class: "num" }, "Jump (m)"),
                h("th", { class: "num" }, "Step"), h("th", { class: "num hide-sm" }, "Trust r."),
                h("th", { class: "num" }, "Sim (s)"), h("th", { class: "num" }, "Opt (s)"),
                h("th", { class: "num hide-sm" }, "Sims"))),
              iterRows))),
        h("div", { class: "panel" }, h("h2", {}, "Workers"), workersEl)));
    const mk = async (opts) => {
      const p = await linePlot(plotGrid, { height: 200, legend: true, xLabel: "iteration",
        xName: "iteration", ...opts });
      live.plots.push(p);
      scope.onDispose(() => p.destroy());
      return p;
    };
    return (async () => {
      live.pObj = await mk({ id: "objective", title: "Objective", yLabel: "objective (m)",
        series: [{ label: "objective", color: COLORS.main, points: true }],
        data: [live.it, live.obj] });
      live.pJh = await mk({ id: "jump-height", title: "Jump height", yLabel: "height (m)",
        series: [{ label: "jump height (m)", color: COLORS.blue, points: true }],
        data: [live.it, live.jh] });
      live.pStep = await mk({ id: "step", title: "Step size and trust radius", yLabel: "inf-norm",
        log: true, series: [{ label: "step", color: COLORS.green, points: true },
          { label: "trust radius", color: COLORS.grey, dash: [4, 3] }],
        data: [live.it, live.step, live.tr] });
      live.pTime = await mk({ id: "time", title: "Seconds per iteration", yLabel: "s",
        series: [{ label: "total", color: COLORS.main, points: true },
          { label: "simulation", color: COLORS.blue }, { label: "optimizer", color: COLORS.second }],
        data: [live.it, live.tot, live.sim, live.opt] });
      pollWorkers();
      scope.interval(() => { if (page.tab === "progress") pollWorkers(); }, 3000);
    })();
  }

  function redrawLive() {
    if (live.pending) return;
    live.pending = true;
    requestAnimationFrame(() => {
      live.pending = false;
      if (!live.pObj) return;
      live.pObj.setData([live.it, live.obj]);
      live.pJh.setData([live.it, live.jh]);
      live.pStep.setData([live.it, live.step, live.tr]);
      live.pTime.setData([live.it, live.tot, live.sim, live.opt]);
      live.grid.dataset.points = String(live.it.length);
      live.hint.textContent = live.it.length ? ""
        : TERMINAL.has(job.status) ? "No iterations were recorded."
          : "Waiting for the first iteration…";
    });
  }

  function addIteration(it) {
    if (typeof it.iteration !== "number" || it.iteration <= page.lastIteration) return;
    page.lastIteration = it.iteration;
    page.iterations.push(it);
    live.it.push(it.iteration);
    live.obj.push(finite(it.objective));
    live.jh.push(finite(it.jump_height_m));
    const pos = (v) => (finite(v) !== null && v > 0 ? v : null);
    live.step.push(pos(it.step_norm));
    live.tr.push(pos(it.trust_radius));
    live.sim.push(finite(it.sim_s));
    live.opt.push(finite(it.optimizer_s));
    live.tot.push(finite(it.iteration_s));
    iterRows.prepend(h("tr", { "data-iteration": it.iteration },
      h("td", { class: "num" }, it.iteration),
      h("td", { class: "num" }, sig(it.objective, 5)),
      h("td", { class: "num" }, num(it.jump_height_m, 4)),
      h("td", { class: "num" }, sig(it.step_norm, 3)),
      h("td", { class: "num hide-sm" }, sig(it.trust_radius, 3)),
      h("td", { class: "num" }, num(it.sim_s, 2)),
      h("td", { class: "num" }, num(it.optimizer_s, 3)),
      h("td", { class: "num hide-sm" }, it.sims ?? "–")));
    while (iterRows.children.length > 300) iterRows.lastChild.remove();
    job.iterations_done = Math.max(job.iterations_done || 0, it.iteration);
    if (finite(it.max_iterations) !== null) job.max_iterations = it.max_iterations;
    const jh = finite(it.jump_height_m);
    if (jh !== null && (job.best_jump_height_m === null || jh > job.best_jump_height_m)) {
      job.best_jump_height_m = jh;
    }
    job.last_objective = finite(it.objective);
    redrawLive();
    renderStats(it);
  }

  function renderStats(it = page.iterations[page.iterations.length - 1]) {
    if (!stats.iter) return;
    clear(stats.iter).append(`${job.iterations_done} / ${job.max_iterations} `,
      progressBar(job.iterations_done, job.max_iterations));
    stats.best.textContent = num(job.best_jump_height_m, 3);
    stats.obj.textContent = sig(job.last_objective, 5);
    stats.step.textContent = it ? sig(it.step_norm, 3) : "–";
    stats.spi.textContent = it ? num(it.iteration_s, 2) : num(job.seconds_per_iteration, 2);
    stats.split.textContent = it ? `${num(it.sim_s, 2)} / ${num(it.optimizer_s, 3)}` : "–";
    let eta = finite(job.eta_s);
    if (eta === null && page.iterations.length && job.status === "running") {
      // the server's estimate comes with the status; between two, extrapolate the mean
      const times = page.iterations.map((x) => finite(x.iteration_s)).filter((x) => x !== null);
      const mean = times.reduce((a, b) => a + b, 0) / Math.max(1, times.length);
      eta = Math.max(0, job.max_iterations - job.iterations_done) * mean;
    }
    stats.eta.textContent = TERMINAL.has(job.status) ? "done"
      : job.status === "queued" ? "queued" : duration(eta);
  }

  async function pollWorkers() {
    try {
      const w = await api("/workers", { signal: scope.signal });
      if (!scope.alive) return;
      clear(workersEl);
      if (!w.workers.length) workersEl.append(h("p", { class: "muted" }, "No workers connected."));
      workersEl.append(h("div", { class: "muted", style: { fontSize: ".8rem" } }, `mode: ${w.mode}`));
      for (const wk of w.workers) {
        const busy = Math.max(0, Math.min(1, wk.busy || 0));
        workersEl.append(h("div", { class: "worker", "data-worker": wk.name },
          h("div", {}, h("span", { class: "mono" }, wk.name), " ",
            h("span", { class: "muted" }, `${wk.kind}, ${wk.concurrency} × ${wk.threads} threads, `
              + `${wk.active_tasks} active${wk.processed === null ? "" : `, ${wk.processed} done`}`)),
          h("div", { title: `${(100 * busy).toFixed(0)} % busy` },
            h("div", { class: "busy" }, h("span", { style: { width: `${(100 * busy).toFixed(0)}%` } })),
            h("div", { class: "muted num", style: { fontSize: ".75rem" } },
              `${(100 * busy).toFixed(0)} % busy`))));
      }
    } catch (e) {
      if (scope.alive && e.name !== "AbortError") clear(workersEl).append(errorText(e));
    }
  }

  // ------------------------------------------------------------------ event stream
  function openStream() {
    if (page.es) page.es.close();
    const es = new EventSource(`/jobs/${encodeURIComponent(job.id)}/events`);
    page.es = es;
    const onStatus = (e) => {
      const s = JSON.parse(e.data);
      const was = job.status;
      job = { ...job, ...s };
      renderHeader();
      renderStats();
      if (!TERMINAL.has(was) && TERMINAL.has(job.status)) finished();
    };
    es.addEventListener("status", onStatus);
    es.addEventListener("iteration", (e) => addIteration(JSON.parse(e.data)));
    es.addEventListener("end", (e) => {
      es.close();
      if (page.es === es) page.es = null;
      onStatus(e);
      finished();
    });
  }
  scope.onDispose(() => { if (page.es) page.es.close(); });

  let finishedOnce = false;
  async function finished() {
    if (finishedOnce) return;
    finishedOnce = true;
    try {
      job = await api(`/jobs/${job.id}`, { signal: scope.signal });
    } catch { /* keep the summary */ }
    if (!scope.alive) return;
    renderHeader();
    renderStats();
    redrawLive();
    clear(notice);
    if (page.tab === "progress" && live.it.length && !wasTerminalAtOpen) {
      notice.append(h("p", { class: "muted", style: { margin: "8px 0 0" } },
        `Finished: ${job.status.replace("_", " ")}. `,
        h("a", { href: `#/jobs/${job.id}/results`, id: "see-results" }, "See the results"), " · ",
        h("a", { href: `#/jobs/${job.id}/replay` }, "3D replay")));
    }
    // panes built while the job ran say "appears when the job finishes": build them again
    if (page.built.results === "live") { page.built.results = false; clear(page.panes.results); }
    if (page.built.replay === "live") { page.built.replay = false; disposeReplay(); clear(page.panes.replay); }
    if (page.tab !== "progress" && !page.built[page.tab]) show(page.tab);
  }

  // ------------------------------------------------------------------ results
  async function loadTrajectory(jobId) {
    return api(`/jobs/${encodeURIComponent(jobId)}/trajectory?fps=100`, { signal: scope.signal });
  }

  async function buildResults(pane) {
    if (!TERMINAL.has(job.status)) {
      pane.append(h("div", { class: "panel empty", id: "results-pending" },
        "Results appear when the job finishes."));
      return;
    }
    if (!job.result) {
      pane.append(h("div", { class: "panel empty", id: "results-missing" },
        `No result: the job ended ${job.status.replace("_", " ")} without one`
        + (job.error ? ` (${job.error})` : "") + "."));
      return;
    }
    const loading = h("p", { class: "muted" }, "Loading the result…");
    pane.append(loading);
    let result, traj, exportsList, jobsPage;
    try {
      [result, traj, exportsList, jobsPage] = await Promise.all([
        api(`/jobs/${job.id}/result`, { signal: scope.signal }),
        page.traj ? page.traj : loadTrajectory(job.id),
        api(`/jobs/${job.id}/exports`, { signal: scope.signal }).catch(() => ({ items: [] })),
        api("/jobs?limit=100", { signal: scope.signal }).catch(() => ({ items: [] })),
      ]);
    } catch (e) {
      loading.remove();
      pane.append(h("div", { class: "panel empty", id: "results-missing" },
        e instanceof ApiError && e.status === 409 ? `No result: ${errorText(e)}` : errorText(e)));
      return;
    }
    if (!scope.alive) return;
    page.traj = traj;
    page.result = result;
    loading.remove();

    let other = null;
    if (page.vs && page.vs !== job.id) {
      try {
        const [oj, ores, otraj] = await Promise.all([
          api(`/jobs/${encodeURIComponent(page.vs)}`, { signal: scope.signal }),
          api(`/jobs/${encodeURIComponent(page.vs)}/result`, { signal: scope.signal }),
          loadTrajectory(page.vs),
        ]);
        other = { job: oj, result: ores, traj: otraj };
      } catch (e) { toast(`cannot compare with ${page.vs}: ${errorText(e)}`, 6000); }
    }
    if (!scope.alive) return;

    // compare picker
    const candidates = (jobsPage.items || []).filter((j) => j.id !== job.id
      && ["converged", "stalled", "iteration_limit"].includes(j.status)
      && j.best_jump_height_m !== null);
    const picker = h("select", { id: "compare-select", "aria-label": "compare with job" },
      h("option", { value: "" }, "— none —"),
      candidates.map((j) => h("option", { value: j.id, selected: j.id === page.vs },
        `${displayName(j.name)} · ${num(j.best_jump_height_m, 3)} m · ${j.id}`)));
    picker.addEventListener("change", () => {
      location.hash = `#/jobs/${job.id}/results${picker.value ? `?vs=${picker.value}` : ""}`;
    });

    const s = result.summary || {};
    const legend = h("div", { class: "legend-row" },
      h("span", {}, h("span", { class: "swatch", style: { borderColor: COLORS.main } }), `this job (${displayName(job.name)})`),
      other ? h("span", {}, h("span", { class: "swatch dash", style: { borderColor: COLORS.second } }),
        `compared: ${displayName(other.job.name)} (${other.job.id})`) : null,
      h("span", {}, h("span", { class: "swatch dash", style: { borderColor: "#7a8594" } }), "lift-off"));

    const summary = h("div", { class: "stats", id: "result-summary" },
      stat("Jump height", num(s.jump_height_m, 3), "m"),
      stat("Lift-off time", num(s.liftoff_time_s, 3), "s"),
      stat("Peak vertical GRF", num(s.peak_vgrf_n, 0), "N"),
      stat("Lift-off velocity", num(s.liftoff_vcom_mps, 3), "m/s"),
      stat("Iterations", s.iterations ?? "–", ""),
      stat("Objective", sig(s.objective, 5), "m"),
      stat("Renewed contact", s.relanded ? `${num(s.reland_time_s, 3)} s` : "none",
        s.relanded ? `${num(s.reland_peak_vgrf_n, 0)} N, not counted` : "",
        { "data-stat": "relanded" }),
      other ? stat(`Compared: jump height`, num((other.result.summary || {}).jump_height_m, 3), "m")
        : null);

    const exportsEl = h("div", { class: "exports", id: "exports" },
      (exportsList.items || []).map((x) => h("a", { class: "button", href: x.url, download: x.name,
        title: x.media_type }, `⤓ ${x.name}`)));

    pane.append(
      summary,
      h("div", { class: "panel" },
        h("div", { class: "row", style: { alignItems: "center" } },
          h("h2", { style: { margin: 0 } }, "Compare with"), picker,
          h("span", { class: "muted", style: { fontSize: ".85rem" } },
            "overlays a second finished job on every plot and table")),
        legend),
      h("div", { class: "panel" }, h("h2", {}, "This result, the paper's model and the subjects"),
        comparisonTable(result.comparison || [], other && (other.result.comparison || []))),
      h("div", { class: "panel" }, h("h2", {}, "Exports"),
        h("p", { class: "muted", style: { fontSize: ".85rem", marginTop: 0 } },
          "OpenSim storage files (.mot, .sto) and CSV tables of the optimal jump."),
        exportsEl));

    const fig9 = h("div", { class: "small-multiples", id: "fig9" });
    pane.append(h("div", { class: "panel" },
      h("h2", {}, "Figure 9 · Muscle excitations (right side)"),
      h("div", { class: "legend-row" },
        h("span", {}, h("span", { class: "swatch", style: { borderColor: COLORS.main } }), "excitation"),
        h("span", {}, h("span", { class: "swatch", style: { borderColor: COLORS.act } }), "activation"),
        other ? [h("span", {}, h("span", { class: "swatch dash", style: { borderColor: COLORS.second } }),
          "compared excitation"),
        h("span", {}, h("span", { class: "swatch", style: { borderColor: "#f2b56b" } }),
          "compared activation")] : null,
        h("span", {}, h("span", { class: "swatch dash", style: { borderColor: "#7a8594" } }), "lift-off"),
        h("span", {}, "time in s; excitation and activation 0–1")),
      fig9));

    const traces = [traj, ...(other ? [other.traj] : [])];
    const markers = [{ t: finite(traj.liftoff_time_s), color: "#5f6b7a", label: "lift-off" },
      ...(other ? [{ t: finite(other.traj.liftoff_time_s), color: COLORS.second }] : [])];
    const plots = [];
    scope.onDispose(() => plots.forEach((p) => p.destroy()));
    const keep = (p) => { plots.push(p); return p; };

    // Figure 9: one panel per Table III muscle
    const muscles = Object.keys(traj.series.excitation);
    for (const m of muscles) {
      const tabs = [[traj.time, traj.series.excitation[m], traj.series.activation[m]]];
      const series = [{ label: "excitation", color: COLORS.main, width: 1.6 },
        { label: "activation", color: COLORS.act, width: 1 }];
      if (other && other.traj.series.excitation[m]) {
        tabs.push([other.traj.time, other.traj.series.excitation[m], other.traj.series.activation[m]]);
        series.push({ label: "compared excitation", color: COLORS.second, dash: [5, 3], width: 1.4 },
          { label: "compared activation", color: "#f2b56b", width: 1 });
      }
      keep(await linePlot(fig9, { id: `fig9-${m}`, title: m, height: 120, legend: false,
        series, data: await joinSeries(tabs), yRange: [-0.02, 1.02], sync: "fig9",
        markers: markers.map((k) => ({ ...k, label: "" })),
        ySize: 34 }));
    }

    // Figure 10: ground forces; Figure 11: centre of mass
    const fig10 = h("div", { class: "grid2", id: "fig10" });
    const fig11 = h("div", { class: "grid3", id: "fig11" });
    pane.append(
      h("div", { class: "panel" }, h("h2", {}, "Figure 10 · Ground-reaction force (both feet)"), fig10),
      h("div", { class: "panel" }, h("h2", {}, "Figure 11 · Vertical motion of the centre of mass"), fig11));
    const overlay = async (parent, id, title, yLabel, pick, extra = {}) => {
      const tabs = traces.map((t) => [t.time, pick(t)]);
      const series = [{ label: displayName(job.name), color: COLORS.main, width: 2 }];
      if (other) series.push({ label: displayName(other.job.name), color: COLORS.second, dash: [6, 3], width: 1.6 });
      return keep(await linePlot(parent, { id, title, yLabel, xLabel: "time (s)", xName: "time (s)",
        series, data: await joinSeries(tabs), markers, sync: "traj", height: 200, ...extra }));
    };
    await overlay(fig10, "grf-vertical", "Vertical force", "force (N)", (t) => t.series.grf.vertical_n);
    await overlay(fig10, "grf-fore-aft", "Fore-aft force (anterior +)", "force (N)",
      (t) => t.series.grf.fore_aft_n, { hlines: [{ y: 0 }] });
    await overlay(fig11, "com-acc", "Acceleration", "m/s²", (t) => t.series.com.acceleration_m_s2,
      { hlines: [{ y: 0 }] });
    await overlay(fig11, "com-vel", "Velocity", "m/s", (t) => t.series.com.velocity_m_s,
      { hlines: [{ y: 0 }] });
    await overlay(fig11, "com-height", "Height above the ground", "m", (t) => t.series.com.height_m,
      { hlines: finite(traj.standing_com_height_m) !== null
        ? [{ y: traj.standing_com_height_m, color: "#2e7d4f" }] : [] });
    fig11.after(h("p", { class: "muted", style: { fontSize: ".8rem", margin: "6px 0 0" } },
      `Green dotted line: standing centre-of-mass height (${num(traj.standing_com_height_m, 3)} m).`));

    // Figures 12-15: joint angles, panels as the API lists them
    const angles = traj.series.angles_deg || {};
    for (const [key, fig] of Object.entries(traj.figures || {})) {
      const grid = h("div", { class: "grid3", id: key });
      pane.append(h("div", { class: "panel" },
        h("h2", {}, `Figure ${key.replace(/^fig/, "")} · ${fig.title.replace(/^Figure \d+:\s*/, "")}`),
        grid));
      for (const [coord, label] of fig.panels) {
        if (!angles[coord]) continue;
        const left = coord.endsWith("_r") ? `${coord.slice(0, -2)}_l` : null;
        const unit = /^pelvis_t[xyz]$/.test(coord) ? "m" : "deg";
        const tabs = [];
        const series = [];
        for (const [k, t] of traces.entries()) {
          const a = t.series.angles_deg || {};
          const cols = [t.time, a[coord] || t.time.map(() => null)];
          const color = k === 0 ? COLORS.main : COLORS.second;
          const who = k === 0 ? "" : " (compared)";
          series.push({ label: `${left ? "right" : coord}${who}`, color, width: k ? 1.6 : 2,
            dash: k ? [6, 3] : undefined });
          if (left && a[left]) {
            cols.push(a[left]);
            series.push({ label: `left${who}`, color: k === 0 ? "#7f8fa6" : "#f2b56b", width: 1,
              dash: [2, 2] });
          }
          tabs.push(cols);
        }
        const flat = nearlyFlat(angles[coord]);
        keep(await linePlot(grid, { id: `angle-${coord}`, title: label, yLabel: unit,
          xLabel: "time (s)", xName: "time (s)", series, data: await joinSeries(tabs), markers,
          sync: "traj", height: 180, ...(flat !== null ? { yRange: [flat - 1, flat + 1] } : {}) }));
      }
    }
  }

  // ------------------------------------------------------------------ replay
  let replay = null;
  function disposeReplay() { if (replay) { replay.dispose(); replay = null; } }
  scope.onDispose(disposeReplay);

  async function buildReplay(pane) {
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
        page.traj ? page.traj : loadTrajectory(job.id),
      ]);
      if (!scope.alive) return;
      page.traj = traj;
      loading.remove();
      replay = mod.createReplay(pane, traj);
    } catch (e) {
      loading.remove();
      pane.append(h("div", { class: "panel empty", id: "replay-missing" }, errorText(e)));
    }
  }

  // ------------------------------------------------------------------ tabs
  async function show(tab) {
    page.tab = tab;
    renderTabs();
    for (const [key] of TABS) {
      if (!page.panes[key]) {
        page.panes[key] = h("section", { id: `pane-${key}`, hidden: true });
        body.append(page.panes[key]);
      }
      page.panes[key].hidden = key !== tab;
    }
    if (replay) replay.setActive(tab === "replay");
    if (!page.built[tab]) {
      page.built[tab] = TERMINAL.has(job.status) ? "final" : "live";
      const builder = { progress: buildProgress, results: buildResults, replay: buildReplay }[tab];
      try { await builder(page.panes[tab]); } catch (e) {
        if (scope.alive) { console.warn(e); page.panes[tab].append(h("div", { class: "form-error" }, errorText(e))); }
      }
      if (tab === "progress") { renderStats(); redrawLive(); }
    }
  }

  let wasTerminalAtOpen = TERMINAL.has(job.status);
  renderHeader();
  const initial = TABS.some(([k]) => k === tab) ? tab : TERMINAL.has(job.status) ? "results" : "progress";
  openStream();
  await show(initial);

  return {
    update(newTab, newQuery) {
      const vs = newQuery.get("vs") || "";
      if (vs !== page.vs) {
        page.vs = vs;
        if (page.built.results) { page.built.results = false; clear(page.panes.results); }
      }
      show(TABS.some(([k]) => k === newTab) ? newTab : page.tab || "progress");
    },
  };
}

function nearlyFlat(arr) {
  let lo = Infinity, hi = -Infinity, sum = 0, n = 0;
  for (const v of arr) {
    if (typeof v !== "number" || !Number.isFinite(v)) continue;
    lo = Math.min(lo, v); hi = Math.max(hi, v); sum += v; n += 1;
  }
  if (!n) return null;
  return hi - lo < 0.05 ? Math.round((10 * sum) / n) / 10 : null;
}

function specLine(job) {
  if (!job.spec) return "its stored spec no longer parses (see the error); it can only be deleted";
  const s = job.spec;
  const m = s.model || {};
  const o = s.optimizer || {};
  const scale = Object.entries(m.strength_scale || {}).map(([k, v]) => `${k}×${v}`).join(", ");
  return `${s.nodes} nodes × ${s.node_spacing_s} s, ${s.symmetric ? "symmetric" : "asymmetric"}, `
    + `${job.n_unknowns} unknowns, τ rise ${m.tau_rise_s} s, τ fall ${m.tau_fall_s} s, `
    + `budget ${o.max_iterations} iterations${scale ? `, strength ${scale}` : ""}`;
}

function cell(v) {
  if (v === null || v === undefined) return "–";
  if (typeof v === "number") return sig(v, 4);
  return String(v);
}

function withinBadge(w) {
  if (w === true || w === "yes") return h("span", { class: "badge yes" }, "yes");
  if (w === false || w === "no") return h("span", { class: "badge no" }, "no");
  return "–";
}

function subjectsCell(v) {
  if (v && typeof v === "object" && !Array.isArray(v)) {
    const parts = [];
    if (v.min !== undefined && v.max !== undefined && v.min !== null) parts.push(`${cell(v.min)} – ${cell(v.max)}`);
    if (v.mean !== undefined && v.mean !== null) parts.push(`mean ${cell(v.mean)}`);
    return parts.join(", ") || "–";
  }
  if (Array.isArray(v)) return v.map(cell).join(" – ");
  return cell(v);
}

function comparisonTable(rows, otherRows) {
  const byMetric = new Map((otherRows || []).map((r) => [r.metric, r]));
  return h("div", { class: "table-wrap" }, h("table", { id: "comparison-table" },
    h("thead", {}, h("tr", {}, h("th", {}, "Metric"), h("th", {}, "Unit"),
      h("th", { class: "num" }, "This result"),
      otherRows ? h("th", { class: "num" }, "Compared") : null,
      h("th", { class: "num" }, "Paper model"), h("th", {}, "Subjects"), h("th", {}, "Within"),
      h("th", { class: "hide-sm" }, "Source"))),
    h("tbody", {}, rows.map((r) => h("tr", {},
      h("td", {}, r.metric), h("td", { class: "muted" }, r.unit ?? ""),
      h("td", { class: "num" }, h("strong", {}, cell(r.result))),
      otherRows ? h("td", { class: "num" }, cell(byMetric.get(r.metric)?.result)) : null,
      h("td", { class: "num" }, cell(r.paper)), h("td", {}, subjectsCell(r.subjects)),
      h("td", {}, withinBadge(r.within)), h("td", { class: "muted hide-sm source" }, r.source ?? ""))))));
}
