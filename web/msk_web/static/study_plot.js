// Study plots on uPlot, self-contained (the lead may swap in the shared N-job compare module):
// a measure against a parameter, and N variants overlaid on one of the paper's figures.

import { loadScript, loadStyle } from "./api.js";
import { h } from "./util.js";

// one colour per variant, in variant order (dark first, then distinct hues)
export const VARIANT_COLORS = ["#1d2330", "#e07b00", "#2f6fb3", "#2e7d4f", "#c0392b", "#7d3c98",
  "#16a085", "#b7950b", "#5d6d7e", "#d35400"];

export const variantColor = (i) => VARIANT_COLORS[i % VARIANT_COLORS.length];

// past the ten colours a variant's line is dashed, then dotted, so none looks like another
const VARIANT_DASHES = [undefined, [7, 4], [2, 3]];
export const variantDash = (i) =>
  VARIANT_DASHES[Math.floor(i / VARIANT_COLORS.length) % VARIANT_DASHES.length];

let ready = null;
function uplot() {
  if (!ready) {
    loadStyle("/static/vendor/uplot/uPlot.min.css");
    ready = loadScript("/static/vendor/uplot/uPlot.iife.min.js").then(() => window.uPlot);
  }
  return ready;
}

/** A dashed horizontal reference line at each {y, color, label}. */
function hlines(lines) {
  return { hooks: { draw: [(u) => {
    const { ctx } = u;
    const { left, width } = u.bbox;
    for (const l of lines) {
      const y = Math.round(u.valToPos(l.y, "y", true));
      ctx.save();
      ctx.strokeStyle = l.color || "#8a94a3";
      ctx.setLineDash([5 * devicePixelRatio, 4 * devicePixelRatio]);
      ctx.beginPath();
      ctx.moveTo(left, y);
      ctx.lineTo(left + width, y);
      ctx.stroke();
      if (l.label) {
        ctx.fillStyle = l.color || "#5f6b7a";
        ctx.font = `${11 * devicePixelRatio}px system-ui, sans-serif`;
        ctx.textAlign = "left";  // uPlot leaves the y axis's "right" set
        ctx.textBaseline = "alphabetic";
        ctx.fillText(l.label, left + 4 * devicePixelRatio, y - 4 * devicePixelRatio);
      }
      ctx.restore();
    }
  }] } };
}

/**
 * A uPlot chart in `parent`: opts {id, title, xLabel, yLabel, series: [{label, color, points,
 * dash}], data (uPlot table), hlines, height}. Returns {el, destroy()}.
 */
export async function chart(parent, opts) {
  const uPlot = await uplot();
  const el = h("div", { class: "plot", "data-plot": opts.id });
  if (opts.title) el.append(h("div", { class: "plot-title" }, opts.title));
  const holder = h("div");
  el.append(holder);
  parent.append(el);
  const width = () => Math.max(200, Math.floor(holder.clientWidth || parent.clientWidth || 320));
  const height = opts.height || 220;
  const axis = (label) => ({ label, labelSize: label ? 18 : 0, size: 48, stroke: "#5f6b7a",
    font: "11px system-ui, sans-serif", labelFont: "11px system-ui, sans-serif",
    grid: { stroke: "#eceff3", width: 1 } });
  const u = new uPlot({
    width: width(), height,
    scales: { x: { time: false }, ...(opts.hlines ? { y: { range: (u, lo, hi) => {
      // the reference lines stay in view, with a margin
      const ys = [lo, hi, ...opts.hlines.map((l) => l.y)].filter(Number.isFinite);
      const a = Math.min(...ys), b = Math.max(...ys), pad = 0.08 * (b - a || Math.abs(b) || 1);
      return [a - pad, b + pad];
    } } } : {}) },
    axes: [axis(opts.xLabel), axis(opts.yLabel)],
    series: [{ label: opts.xLabel || "x" }, ...opts.series.map((s) => ({
      label: s.label, stroke: s.color, width: s.width || 1.8, dash: s.dash, spanGaps: true,
      points: { show: !!s.points, size: 7, fill: s.color },
    }))],
    plugins: opts.hlines ? [hlines(opts.hlines)] : [],
    legend: { show: true, live: true },
  }, opts.data, holder);
  const ro = new ResizeObserver(() => {
    const w = width();
    if (Math.abs(w - u.width) > 2) u.setSize({ width: w, height });
  });
  ro.observe(holder);
  return { el, destroy() { ro.disconnect(); u.destroy(); el.remove(); } };
}

/** Joins [[x, y], [x2, y2], ...] tables on their x values (nulls where a table has none). */
export async function join(tables) {
  const uPlot = await uplot();
  return tables.length === 1 ? tables[0] : uPlot.join(tables);
}

/** A measure against a parameter: one point per variant that has it, in x order. */
export async function measurePlot(parent, { id, title, param, measure, xs, ys, unit, hline }) {
  const pts = xs.map((x, i) => [x, ys[i]]).filter(([x, y]) => Number.isFinite(x)
    && Number.isFinite(y)).sort((a, b) => a[0] - b[0]);
  return chart(parent, { id, title, xLabel: param, yLabel: unit, height: 220,
    series: [{ label: measure, color: VARIANT_COLORS[0], points: true }],
    data: [pts.map((p) => p[0]), pts.map((p) => p[1])],
    hlines: hline ? [hline] : undefined });
}

/** Every variant's trace of one figure panel overlaid: traces [{label, time, values}]. */
export async function overlayPlot(parent, { id, title, yLabel, traces }) {
  const data = await join(traces.map((t) => [t.time, t.values]));
  return chart(parent, { id, title, yLabel, xLabel: "time (s)", height: 200,
    series: traces.map((t, i) => ({ label: t.label, color: variantColor(t.index ?? i),
      dash: variantDash(t.index ?? i), width: i === 0 ? 2 : 1.6 })),
    data });
}
