// Time-series plots on uPlot (vendored, loaded when a job page first needs a plot).

import { loadScript, loadStyle } from "./api.js";
import { h } from "./util.js";

let uPlotReady = null;

/** The uPlot constructor, loading /static/vendor/uplot the first time. */
export function ensureUplot() {
  if (!uPlotReady) {
    loadStyle("/static/vendor/uplot/uPlot.min.css");
    uPlotReady = loadScript("/static/vendor/uplot/uPlot.iife.min.js").then(() => window.uPlot);
  }
  return uPlotReady;
}

export const COLORS = {
  main: "#1d2330",
  second: "#e07b00",
  act: "#c0392b",
  blue: "#2f6fb3",
  green: "#2e7d4f",
  grey: "#8a94a3",
};

/** Draws a dashed vertical line with a label at each marker time ({t, color, label}). */
function markersPlugin(markers) {
  return {
    hooks: {
      draw: [(u) => {
        const { ctx } = u;
        const { top, height, left, width } = u.bbox;
        for (const m of markers) {
          if (m.t === null || m.t === undefined || !Number.isFinite(m.t)) continue;
          const x = Math.round(u.valToPos(m.t, "x", true));
          if (x < left - 1 || x > left + width + 1) continue;
          ctx.save();
          ctx.strokeStyle = m.color || "#7a8594";
          ctx.lineWidth = 1.2 * devicePixelRatio;
          ctx.setLineDash([4 * devicePixelRatio, 3 * devicePixelRatio]);
          ctx.beginPath();
          ctx.moveTo(x, top);
          ctx.lineTo(x, top + height);
          ctx.stroke();
          if (m.label) {
            ctx.setLineDash([]);
            ctx.fillStyle = m.color || "#5f6b7a";
            ctx.font = `${11 * devicePixelRatio}px system-ui, sans-serif`;
            ctx.textAlign = "right";
            ctx.fillText(m.label, x - 3 * devicePixelRatio, top + 12 * devicePixelRatio);
          }
          ctx.restore();
        }
      }],
    },
  };
}

/** Horizontal reference lines ({y, color}). */
function hlinesPlugin(lines) {
  return {
    hooks: {
      draw: [(u) => {
        const { ctx } = u;
        const { left, width } = u.bbox;
        for (const l of lines) {
          const y = Math.round(u.valToPos(l.y, "y", true));
          ctx.save();
          ctx.strokeStyle = l.color || "#9aa4b1";
          ctx.lineWidth = devicePixelRatio;
          ctx.setLineDash([2 * devicePixelRatio, 3 * devicePixelRatio]);
          ctx.beginPath();
          ctx.moveTo(left, y);
          ctx.lineTo(left + width, y);
          ctx.stroke();
          ctx.restore();
        }
      }],
    },
  };
}

/**
 * A line plot in `parent`, resized with it.
 * opts: {title, xLabel, yLabel, series: [{label, color, dash, width, points, scale}], data,
 *        markers, hlines, height, sync, yRange, legend, scales, log}
 * Returns {u, el, setData(data), destroy()}.
 */
export async function linePlot(parent, opts) {
  const uPlot = await ensureUplot();
  const el = h("div", { class: "plot", "data-plot": opts.id || opts.title || "" });
  if (opts.title) el.append(h("div", { class: "plot-title" }, opts.title));
  const holder = h("div");
  el.append(holder);
  parent.append(el);
  const width = () => Math.max(160, Math.floor(holder.clientWidth || parent.clientWidth || 300));
  const height = opts.height || 220;
  const y = {
    auto: true,
    ...(opts.yRange ? { range: opts.yRange } : {}),
    ...(opts.log ? { distr: 3 } : {}),
  };
  const axisFont = "11px system-ui, sans-serif";
  const axes = [
    { label: opts.xLabel, labelSize: opts.xLabel ? 18 : 0, font: axisFont, labelFont: axisFont,
      size: 30, stroke: "#5f6b7a", grid: { stroke: "#eceff3", width: 1 },
      ticks: { stroke: "#dde2e8" } },
    { label: opts.yLabel, labelSize: opts.yLabel ? 18 : 0, font: axisFont, labelFont: axisFont,
      size: opts.ySize || 50, stroke: "#5f6b7a", grid: { stroke: "#eceff3", width: 1 },
      ticks: { stroke: "#dde2e8" } },
  ];
  if (opts.y2Label) {
    axes.push({ scale: "y2", side: 1, label: opts.y2Label, labelSize: 18, font: axisFont,
      labelFont: axisFont, size: 50, stroke: "#5f6b7a", grid: { show: false } });
  }
  const series = [{ label: opts.xName || "x" }, ...opts.series.map((s) => ({
    label: s.label,
    stroke: s.color || COLORS.main,
    width: s.width || 1.6,
    dash: s.dash,
    spanGaps: true,
    scale: s.scale || "y",
    points: { show: !!s.points, size: 5, fill: s.color || COLORS.main },
    value: s.value || ((u, v) => (v === null || v === undefined ? "–" : fmtVal(v))),
  }))];
  const plugins = [];
  if (opts.markers && opts.markers.length) plugins.push(markersPlugin(opts.markers));
  if (opts.hlines && opts.hlines.length) plugins.push(hlinesPlugin(opts.hlines));
  const scales = { x: { time: false }, y, ...(opts.y2Label ? { y2: { auto: true } } : {}) };
  if (opts.xRange) scales.x.range = opts.xRange;
  const u = new uPlot({
    width: width(), height, series, axes, scales, plugins,
    legend: { show: opts.legend !== false, live: true },
    cursor: opts.sync ? { sync: { key: opts.sync }, drag: { x: false, y: false } }
      : { drag: { x: true, y: false } },
  }, opts.data, holder);
  const ro = new ResizeObserver(() => {
    const w = width();
    if (Math.abs(w - u.width) > 2) u.setSize({ width: w, height });
  });
  ro.observe(holder);
  return {
    u, el,
    setData(data) { u.setData(data); },
    destroy() { ro.disconnect(); u.destroy(); el.remove(); },
  };
}

function fmtVal(v) {
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(3);
  return Number(v.toPrecision(4)).toString();
}

/**
 * Joins series on different x grids ([[x, y...], [x2, y2...]]) into one uPlot table;
 * missing points are null, lines span them.
 */
export async function joinSeries(tables) {
  const uPlot = await ensureUplot();
  if (tables.length === 1) return tables[0];
  return uPlot.join(tables);
}
