// Time-series charts on uPlot (vendored, global `uPlot`): recorded vs predicted with the
// forecast horizon dashed and shaded, the θ' band shaded, a tolerance line, manoeuvre
// days as dashed verticals and flagged days as red markers.

import { el, fmt, isNum, unixToDay } from "./common.js";
import { wrap360 } from "./geometry.js";

const css = getComputedStyle(document.documentElement);
const C = (name, fallback) => (css.getPropertyValue(name) || "").trim() || fallback;
export const COLORS = {
  rec: C("--rec", "#4fc3f7"),
  pred: C("--pred", "#ffb74d"),
  fc: C("--fc", "#ffe0a3"),
  band: C("--band", "rgba(102,187,106,0.16)"),
  bandEdge: C("--band-edge", "#66bb6a"),
  tol: C("--tol", "#ef5350"),
  man: C("--man", "#ce93d8"),
  flag: C("--flag", "#ff6e6e"),
  axis: C("--muted", "#94a0b2"),
  grid: "rgba(148,160,178,0.13)",
  text: C("--text", "#d5dbe3"),
  extra: "#80cbc4",
  unc: C("--unc", "rgba(255,183,77,0.22)"),
};

const utc = (ts) => uPlot.tzDate(new Date(ts * 1e3), "Etc/UTC");

/**
 * Creates one chart.
 * spec: {key, title, unit, digits, series: [{label, kind: rec|pred|fc|tol|extra, values}],
 *        band: [lo, hi] | null, horizonStartTs, manoeuvreTs: [], flaggedTs: [],
 *        uncertainty: {lo: [], hi: [], whole: [], days} | null (the predicted 90 % region,
 *        shaded; a `whole` day over the chart's height, outside the value range),
 *        wrap360: values are angles unwrapped across 0°/360° (read out in [0°, 360°))}
 * xs: unix seconds (UTC midnights).
 */
export function createChart(container, xs, spec, onHover) {
  const figure = el("figure", { class: "chart", "data-chart": spec.key });
  const caption = el("figcaption", {}, spec.title, " ", el("span", { class: "muted" }, `(${spec.unitLabel || spec.unit})`));
  const body = el("div", { class: "chart-body", role: "img", "aria-label": spec.ariaLabel || spec.title });
  figure.append(caption, body);
  container.append(figure);

  // An unwrapped angle is read out as the angle it is, in [0°, 360°).
  const shown = (v) => (spec.wrap360 ? wrap360(v) : v);
  const valueFmt = (u, v) => (isNum(v) ? `${shown(v).toFixed(spec.digits)}${spec.unitSuffix ?? ` ${spec.unit}`}` : "—");
  const series = [
    {
      label: "date (UTC)",
      value: (u, ts) => (ts == null ? "—" : unixToDay(ts)),
    },
  ];
  for (const s of spec.series) {
    const base = { label: s.label, value: valueFmt, spanGaps: false, width: 1.5 };
    if (s.kind === "rec") {
      Object.assign(base, { stroke: COLORS.rec, width: 1, points: { show: true, size: 6, fill: COLORS.rec, stroke: COLORS.rec } });
    } else if (s.kind === "pred") {
      Object.assign(base, { stroke: COLORS.pred, width: 2, points: { show: false } });
    } else if (s.kind === "fc") {
      Object.assign(base, { stroke: COLORS.fc, width: 2, dash: [7, 5], points: { show: true, size: 4, fill: COLORS.fc, stroke: COLORS.fc } });
    } else if (s.kind === "tol") {
      Object.assign(base, { stroke: COLORS.tol, width: 1.5, dash: [4, 4], points: { show: false } });
    } else {
      Object.assign(base, { stroke: COLORS.extra, width: 1, dash: [2, 3], points: { show: false } });
    }
    series.push(base);
  }

  const hooks = {
    drawClear: [(u) => drawBackground(u, spec)],
    draw: [(u) => drawMarks(u, spec)],
    setCursor: [
      (u) => {
        const i = u.cursor.idx;
        if (onHover) onHover(i == null ? null : xs[i]);
      },
    ],
  };

  const yRange = (u, min, max) => {
    let lo = min;
    let hi = max;
    if (spec.band) {
      lo = Math.min(lo, spec.band[0]);
      hi = Math.max(hi, spec.band[1]);
    }
    if (spec.rangeMin !== undefined) lo = Math.min(lo, spec.rangeMin);
    if (spec.uncertainty) {
      for (const v of spec.uncertainty.lo) if (isNum(v)) lo = Math.min(lo, v);
      for (const v of spec.uncertainty.hi) if (isNum(v)) hi = Math.max(hi, v);
    }
    if (!isNum(lo) || !isNum(hi)) return [0, 1];
    const pad = Math.max((hi - lo) * 0.08, 1e-3);
    return [lo - pad, hi + pad];
  };

  const opts = {
    width: Math.max(body.clientWidth, 280),
    height: spec.height || 250,
    tzDate: utc,
    cursor: { sync: { key: "spinaxis" }, points: { size: 8 }, focus: { prox: 24 } },
    focus: { alpha: 0.5 },
    legend: { live: true },
    scales: { x: { time: true }, y: { range: yRange } },
    axes: [
      {
        stroke: COLORS.axis,
        grid: { stroke: COLORS.grid, width: 1 },
        ticks: { stroke: COLORS.grid, width: 1 },
        values: (u, splits) => splits.map((ts) => unixToDay(ts).slice(5)),
        font: "12px system-ui, sans-serif",
      },
      {
        stroke: COLORS.axis,
        grid: { stroke: COLORS.grid, width: 1 },
        ticks: { stroke: COLORS.grid, width: 1 },
        size: 60,
        values: (u, splits) => splits.map((v) => fmtTick(v, splits)),
        font: "12px system-ui, sans-serif",
      },
    ],
    series,
    hooks,
  };
  const data = [xs, ...spec.series.map((s) => s.values)];
  const u = new uPlot(opts, data, body);
  // Until the cursor moves, the legend shows the latest record day (else the last day
  // with a value).
  const lastWith = (pred) => xs.reduce((acc, _, i) => (spec.series.some((s) => pred(s) && isNum(s.values[i])) ? i : acc), -1);
  const recIdx0 = lastWith((s) => s.kind === "rec");
  const lastIdx = recIdx0 >= 0 ? recIdx0 : lastWith((s) => s.kind === "pred");
  if (lastIdx >= 0) requestAnimationFrame(() => u.setLegend({ idx: lastIdx }));
  const ro = new ResizeObserver(() => {
    const w = Math.max(body.clientWidth, 280);
    if (Math.abs(w - u.width) > 1) u.setSize({ width: w, height: opts.height });
  });
  ro.observe(body);
  u.spinaxisKey = spec.key;
  u.spinaxisKinds = spec.series.map((s) => s.kind);
  u.spinaxisDestroy = () => {
    ro.disconnect();
    u.destroy();
    figure.remove();
  };

  // Facts for tests and assistive tech: point counts and ranges per series kind.
  const recIdx = spec.series.findIndex((s) => s.kind === "rec");
  if (recIdx >= 0) {
    const days = xs.filter((_, i) => isNum(spec.series[recIdx].values[i])).map(unixToDay);
    figure.dataset.recPoints = String(days.length);
    figure.dataset.recFirst = days[0] || "";
    figure.dataset.recLast = days[days.length - 1] || "";
  }
  const predVals = spec.series.filter((s) => s.kind === "pred" || s.kind === "fc").flatMap((s) => s.values.filter(isNum));
  figure.dataset.predPoints = String(spec.series.filter((s) => s.kind === "pred").reduce((n, s) => n + s.values.filter(isNum).length, 0));
  figure.dataset.predDigest = digest(predVals);
  figure.dataset.uncertaintyDays = String(spec.uncertainty ? spec.uncertainty.days : 0);
  // The chart's days (gap days included) and the span of the values it plots (deg, rpm).
  figure.dataset.days = String(xs.length);
  const plotted = spec.series.filter((s) => s.kind !== "tol").flatMap((s) => s.values.filter(isNum));
  figure.dataset.valueSpan = plotted.length ? String(Math.max(...plotted) - Math.min(...plotted)) : "0";
  return u;
}

function fmtTick(v, splits) {
  const step = splits.length > 1 ? Math.abs(splits[1] - splits[0]) : 1;
  const d = step >= 1 ? 0 : step >= 0.1 ? 1 : step >= 0.01 ? 2 : 3;
  return fmt(v, d);
}

/** A short, order-sensitive digest of a series' values (to tell two runs apart). */
function digest(values) {
  let h = 0;
  for (const v of values) {
    const s = v.toFixed(6);
    for (let i = 0; i < s.length; i++) h = (Math.imul(h, 31) + s.charCodeAt(i)) | 0;
  }
  return `${values.length}:${(h >>> 0).toString(16)}`;
}

function drawBackground(u, spec) {
  const { ctx } = u;
  const { left, top, width, height } = u.bbox;
  ctx.save();
  ctx.beginPath();
  ctx.rect(left, top, width, height);
  ctx.clip();
  if (spec.band) {
    const y1 = u.valToPos(spec.band[1], "y", true);
    const y0 = u.valToPos(spec.band[0], "y", true);
    ctx.fillStyle = COLORS.band;
    ctx.fillRect(left, y1, width, y0 - y1);
    ctx.strokeStyle = COLORS.bandEdge;
    ctx.lineWidth = 1;
    ctx.setLineDash([]);
    for (const y of [y0, y1]) {
      ctx.beginPath();
      ctx.moveTo(left, y);
      ctx.lineTo(left + width, y);
      ctx.stroke();
    }
  }
  if (spec.uncertainty) drawUncertainty(u, spec.uncertainty);
  if (isNum(spec.horizonStartTs)) {
    const x0 = u.valToPos(spec.horizonStartTs, "x", true);
    if (x0 < left + width) {
      ctx.fillStyle = "rgba(255, 224, 163, 0.07)";
      ctx.fillRect(Math.max(x0, left), top, left + width - Math.max(x0, left), height);
      ctx.fillStyle = COLORS.fc;
      ctx.font = `${Math.round(11 * devicePixelRatio)}px system-ui, sans-serif`;
      ctx.textBaseline = "top";
      ctx.fillText("forecast →", Math.max(x0, left) + 4 * devicePixelRatio, top + 4 * devicePixelRatio);
    }
  }
  ctx.restore();
}

function drawMarks(u, spec) {
  const { ctx } = u;
  const { left, top, width, height } = u.bbox;
  const dpr = devicePixelRatio;
  ctx.save();
  ctx.beginPath();
  ctx.rect(left, top, width, height);
  ctx.clip();
  ctx.strokeStyle = COLORS.man;
  ctx.lineWidth = 1.5 * dpr;
  ctx.setLineDash([5 * dpr, 4 * dpr]);
  for (const ts of spec.manoeuvreTs || []) {
    const x = u.valToPos(ts, "x", true);
    ctx.beginPath();
    ctx.moveTo(x, top);
    ctx.lineTo(x, top + height);
    ctx.stroke();
  }
  ctx.setLineDash([]);
  ctx.fillStyle = COLORS.flag;
  const s = 5 * dpr;
  for (const ts of spec.flaggedTs || []) {
    const x = u.valToPos(ts, "x", true);
    ctx.beginPath();
    ctx.moveTo(x - s, top + height - 1.6 * s);
    ctx.lineTo(x + s, top + height - 1.6 * s);
    ctx.lineTo(x, top + height);
    ctx.closePath();
    ctx.fill();
  }
  ctx.restore();
}

/** Shades the predicted 90 % region between `unc.lo` and `unc.hi`, one polygon per run of
 * days that carry it; a day whose region is every value (`unc.whole`) over the chart's
 * height, half a day either side. */
function drawUncertainty(u, unc) {
  const { ctx } = u;
  const xs = u.data[0];
  ctx.fillStyle = COLORS.unc;
  const { top, height } = u.bbox;
  (unc.whole || []).forEach((w, k) => {
    if (!w) return;
    const x0 = u.valToPos(xs[k] - 43200, "x", true);
    const x1 = u.valToPos(xs[k] + 43200, "x", true);
    ctx.fillRect(x0, top, x1 - x0, height);
  });
  let i = 0;
  while (i < xs.length) {
    if (!isNum(unc.lo[i]) || !isNum(unc.hi[i])) {
      i += 1;
      continue;
    }
    let j = i;
    while (j + 1 < xs.length && isNum(unc.lo[j + 1]) && isNum(unc.hi[j + 1])) j += 1;
    ctx.beginPath();
    const half = i === j ? 3 * devicePixelRatio : 0;
    for (let k = i; k <= j; k++) {
      const x = u.valToPos(xs[k], "x", true);
      const y = u.valToPos(unc.hi[k], "y", true);
      if (k === i) ctx.moveTo(x - half, y);
      else ctx.lineTo(x, y);
    }
    if (half) ctx.lineTo(u.valToPos(xs[j], "x", true) + half, u.valToPos(unc.hi[j], "y", true));
    if (half) ctx.lineTo(u.valToPos(xs[j], "x", true) + half, u.valToPos(unc.lo[j], "y", true));
    for (let k = j; k >= i; k--) {
      const x = u.valToPos(xs[k], "x", true);
      ctx.lineTo(k === i ? x - half : x, u.valToPos(unc.lo[k], "y", true));
    }
    ctx.closePath();
    ctx.fill();
    i = j + 1;
  }
}
