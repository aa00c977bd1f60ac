// Satellite page: charts of α, δ, W, θ' and θ (recorded vs predicted, daily-update or
// no-update), a sortable daily table with flags and CSV download, run history and
// accuracy by lead time.

import { api, asList, capabilities, clear, dayToUnix, el, ensureToken, errorBox, flagLabel, fmt, fmtDateTime, initHeader, isNum, notAvailable, queryParamBound, schemaBound } from "./common.js";
import { createChart } from "./charts.js";
import { coneAlphaHalfWidthDeg, unwrapAlpha, withGapDays } from "./geometry.js";
import { watchJob } from "./jobs.js";
import { MODE_LABELS, band, lastRecordedDay, normMode, loadPrediction, loadRecords, loadRun, loadRuns, loadRunsPage, loadSatellites, recordChangedSinceRun } from "./data.js";

initHeader();

const params = new URLSearchParams(location.search);
const name = params.get("name") || "";
const state = {
  sat: null,
  records: [],
  runs: null, // the run history read so far: {ok, runs, next} (refreshRuns)
  mode: params.get("mode") === "no_update" ? "no_update" : "daily_update",
  cache: {},
  current: null, // {run, rows}
  charts: [],
  merged: [],
  sort: { key: "date", dir: 1 },
};
window.spinaxis = { state };

const $ = (id) => document.getElementById(id);

main();

async function main() {
  $("sat-title").textContent = name || "Satellite";
  document.title = `${name || "Satellite"} · spinaxis`;
  const satsR = await loadSatellites();
  if (!satsR.ok) {
    $("charts").append(errorBox(satsR.error));
    return;
  }
  state.sat = satsR.list.find((s) => s.name === name) || null;
  if (!state.sat) {
    clear($("charts")).append(
      el("p", { class: "error-box", role: "alert" }, `Unknown satellite “${name}”. `, el("a", { href: "/" }, "Back to the overview")),
    );
    $("mode-switch").disabled = true;
    return;
  }
  // The upload page opens with this satellite chosen.
  $("nav-upload").href = `/upload.html?name=${encodeURIComponent(name)}`;
  renderMeta();
  for (const input of document.querySelectorAll("input[name=mode]")) {
    input.checked = input.value === state.mode;
    input.addEventListener("change", () => {
      if (input.checked) selectMode(input.value);
    });
  }
  $("csv-download").addEventListener("click", downloadCsv);
  $("run-form").addEventListener("submit", runPrediction);

  const [recR] = await Promise.all([loadRecords(name), refreshRuns(), loadModels()]);
  state.records = recR.records;
  if (!recR.ok) $("charts").append(errorBox(recR.error));
  await prefillRunForm();
  // A page opened on a run (?run=ID, as "show" leaves it) shows that run again.
  const runParam = params.get("run");
  if (runParam && /^\d+$/.test(runParam)) await showRun(runParam, { scroll: false });
  else await selectMode(state.mode);
  renderAccuracy();
  initEvaluation();
}

function renderMeta() {
  const s = state.sat;
  const b = band(s);
  const parts = [];
  if (s.norad_id) parts.push(`NORAD ${s.norad_id}`);
  if (s.international_designator) parts.push(s.international_designator);
  if (b) parts.push(`θ' band ${fmt(b[0], 1)}°–${fmt(b[1], 1)}°`);
  if (isNum(s.pointing_tolerance_deg)) parts.push(`θ tolerance ${fmt(s.pointing_tolerance_deg, 2)}°`);
  if (isNum(s.spin_rate_tolerance_rpm)) parts.push(`|ΔW| tolerance ${fmt(s.spin_rate_tolerance_rpm, 2)} rpm`);
  parts.push(s.active === false ? "inactive" : "active");
  $("sat-meta").textContent = parts.join(" · ");
}

/** The first page of the run history; `state.runs` is what has been read of it so far
 * (`{ok, runs, next}`, `next` the page the "Older runs" button reads). */
async function refreshRuns() {
  const r = await loadRuns(name);
  state.runs = r;
  renderRuns(r);
}

async function selectMode(mode, opts = {}) {
  state.mode = mode;
  for (const input of document.querySelectorAll("input[name=mode]")) input.checked = input.value === mode;
  const url = new URL(location.href);
  url.searchParams.set("mode", mode);
  url.searchParams.delete("run");
  history.replaceState(null, "", url);
  if (!state.cache[mode] || opts.reload) state.cache[mode] = await loadPrediction(name, mode, state.runs);
  const p = state.cache[mode];
  state.current = p.ok ? { run: p.run, rows: p.rows } : { run: null, rows: [] };
  const info = $("run-info");
  if (!p.ok) {
    info.textContent = `Could not load the ${MODE_LABELS[mode]} prediction: ${p.error.message}`;
  } else if (!p.run) {
    info.textContent = `No ${MODE_LABELS[mode]} run stored yet — showing records only. Use “Run a new prediction”.`;
  } else {
    info.textContent = describeRun(p.run, p.rows);
  }
  render();
}

/** Shows run `id` (its mode selected); the page's address names it, so that a reload
 * or a shared link shows it again. */
async function showRun(id, opts = { scroll: true }) {
  const p = await loadRun(id);
  if (!p.ok) {
    const why = `Could not load run ${id}: ${p.error.message}`;
    // A page opened on a run that is gone shows the mode's latest run instead.
    if (!state.current) {
      await selectMode(state.mode);
      $("run-info").textContent = `${why}. ${$("run-info").textContent}`;
    } else {
      $("run-info").textContent = why;
    }
    return false;
  }
  if (p.run.mode) {
    state.mode = p.run.mode;
    for (const input of document.querySelectorAll("input[name=mode]")) input.checked = input.value === p.run.mode;
  }
  const url = new URL(location.href);
  url.searchParams.set("mode", state.mode);
  url.searchParams.set("run", String(id));
  history.replaceState(null, "", url);
  state.current = { run: p.run, rows: p.rows };
  $("run-info").textContent = `Showing run ${id}: ${describeRun(p.run, p.rows)}`;
  render();
  if (opts.scroll) $("charts").scrollIntoView({ block: "start" });
  return true;
}

function describeRun(run, rows) {
  const parts = [`run ${run.id ?? "?"}`, MODE_LABELS[run.mode] || run.mode];
  if (run.model) parts.push(`model ${run.model}`);
  if (rows.length) parts.push(`${rows[0].date} → ${rows[rows.length - 1].date} (${rows.length} days)`);
  if (run.horizon_days !== undefined && run.horizon_days !== null) parts.push(`horizon ${run.horizon_days} d`);
  if (run.created_at) parts.push(`computed ${fmtDateTime(run.created_at)}`);
  const stale = newerRecordThan(rows, state.records);
  if (stale) parts.push(`computed from the records up to ${stale.runLast}; later records are stored (the latest ${stale.latest})`);
  return parts.join(" · ");
}

/** The run's last day with a record and the latest stored record's date, when the latter
 * is later (the run's forecast days then predate a record); else null. */
function newerRecordThan(rows, records) {
  const runLast = lastRecordedDay(rows);
  if (runLast === null || !records.length) return null;
  const latest = records[records.length - 1].date;
  return latest > runLast ? { runLast, latest } : null;
}

// ---- merge records and prediction rows by day -----------------------------------------

// The uncertainty fields of a row (models that give one; null otherwise).
const UNCERTAINTY_KEYS = ["axis_cone_90_deg", "w_sigma_rpm", "sun_aspect_sigma_deg", "sun_aspect_out_of_band_probability"];
// Two-sided 90 % quantile of the normal distribution (σ multiplier of the W and θ' bands).
const Z90 = 1.6448536;

/**
 * The shaded 90 % band of a chart, or null when no row carries uncertainty: α and δ from
 * the axis's 90 % cone of half-angle r (δ ± r within ±90°; α ± asin(sin r / cos δ), and
 * every α — `whole` that day, shaded over the chart's height — when the cone holds a
 * pole), W and θ' ± 1.645 σ. `key` is the plotted value (α unwrapped across 0°/360°).
 */
function uncertaintyBand(days, key) {
  const whole = [];
  const bounds = (d) => {
    const v = d[key];
    const r = d.axis_cone_90_deg;
    if (key === "alpha_plot_deg" && isNum(r) && isNum(d.delta_deg)) {
      const h = coneAlphaHalfWidthDeg(r, d.delta_deg);
      return h === null ? "whole" : [v - h, v + h];
    }
    if (key === "delta_deg" && isNum(r)) return [Math.max(v - r, -90), Math.min(v + r, 90)];
    if (key === "w_rpm" && isNum(d.w_sigma_rpm)) return [v - Z90 * d.w_sigma_rpm, v + Z90 * d.w_sigma_rpm];
    if (key === "sun_aspect_deg" && isNum(d.sun_aspect_sigma_deg)) return [v - Z90 * d.sun_aspect_sigma_deg, v + Z90 * d.sun_aspect_sigma_deg];
    return null;
  };
  const lo = [];
  const hi = [];
  let n = 0;
  for (const d of days) {
    const lh = isNum(d[key]) ? bounds(d) : null;
    const bounded = Array.isArray(lh);
    lo.push(bounded ? lh[0] : null);
    hi.push(bounded ? lh[1] : null);
    whole.push(lh === "whole");
    if (lh !== null) n += 1;
  }
  return n > 0 ? { lo, hi, whole, days: n } : null;
}

function mergeDays() {
  const byDay = new Map();
  const get = (d) => {
    if (!byDay.has(d)) byDay.set(d, { date: d, rec: null, row: null });
    return byDay.get(d);
  };
  for (const r of state.records) get(r.date).rec = r;
  for (const r of state.current.rows) get(r.date).row = r;
  const days = [...byDay.values()].sort((a, b) => (a.date < b.date ? -1 : 1));
  // A run's forecast days are those after its own last recorded day (a run computed
  // before later records has forecast days that now have records); without a run, after
  // the latest record.
  const lastRec = lastRecordedDay(state.current.rows) ?? (state.records.length ? state.records[state.records.length - 1].date : null);
  for (const d of days) {
    const rec = d.rec;
    const row = d.row;
    // The run's own recorded values where it has them: its differences and flags were
    // computed against them. A record changed since (corrected, re-imported) is flagged
    // rather than mixed with differences it was never compared with.
    const pick = (recKey, rowKey) => (row && isNum(row[rowKey]) ? row[rowKey] : rec && isNum(rec[recKey]) ? rec[recKey] : null);
    const changed = recordChangedSinceRun(rec, row);
    d.forecast = Boolean(row) && (lastRec === null || d.date > lastRec);
    d.rec_alpha_deg = pick("alpha_deg", "rec_alpha_deg");
    d.rec_delta_deg = pick("delta_deg", "rec_delta_deg");
    d.rec_w_rpm = pick("w_rpm", "rec_w_rpm");
    d.rec_sun_aspect_deg = pick("sun_aspect_deg", "rec_sun_aspect_deg");
    d.rec_axis_sun_aspect_deg = row && isNum(row.rec_axis_sun_aspect_deg) ? row.rec_axis_sun_aspect_deg : null;
    for (const k of ["alpha_deg", "delta_deg", "w_rpm", "sun_aspect_deg", "d_alpha_deg", "d_delta_deg", "d_w_rpm", "d_sun_aspect_deg", "pointing_error_deg", ...UNCERTAINTY_KEYS]) {
      d[k] = row && isNum(row[k]) ? row[k] : null;
    }
    d.manoeuvre = Boolean((rec && rec.attitude_manoeuvre) || (row && row.manoeuvre));
    d.flags = row ? [...row.flagNames] : [];
    if (changed) d.flags.push("record_changed_since_run");
  }
  return { days, lastRec };
}

// ---- charts ---------------------------------------------------------------------------

function render() {
  for (const c of state.charts) c.spinaxisDestroy();
  state.charts = [];
  const box = clear($("charts"));
  const { days, lastRec } = mergeDays();
  state.merged = days;
  renderTable();
  renderEstimates();
  if (days.length === 0) {
    box.append(el("p", { class: "muted" }, "No records yet for this satellite."));
    return;
  }
  const alphaUnwrapped = unwrapAlpha(days);
  // The charts' days: the table's, with the dates missing between them as empty days.
  const chartDays = withGapDays(days);
  const xs = chartDays.map((d) => dayToUnix(d.date));
  const horizonStartTs = lastRec && days.some((d) => d.forecast) ? dayToUnix(lastRec) : null;
  const manoeuvreTs = days.filter((d) => d.manoeuvre).map((d) => dayToUnix(d.date));
  // Manoeuvre days have their own mark; like the engine's flag counts, they are not
  // marked as flagged (their flags are still listed in the table and on hover).
  const flaggedTs = (names) => days.filter((d) => !d.manoeuvre && d.flags.some((f) => names.includes(f))).map((d) => dayToUnix(d.date));
  const hasRun = state.current.rows.length > 0;
  const predSplit = (key) => {
    const hist = chartDays.map((d) => (!d.forecast ? (d[key] ?? null) : null));
    const fc = chartDays.map((d, i) => (d.forecast || (chartDays[i + 1] && chartDays[i + 1].forecast && !d.forecast) ? (d[key] ?? null) : null));
    return [hist, fc];
  };
  const sat = state.sat;
  const b = band(sat);
  const tol = isNum(sat.pointing_tolerance_deg) ? sat.pointing_tolerance_deg : 0.5;
  const mode = MODE_LABELS[state.current.run && state.current.run.mode ? state.current.run.mode : state.mode];

  const specs = [];
  const std = (key, title, unit, unitSuffix, digits, recKey, flags) => {
    const [hist, fc] = predSplit(key);
    const series = [{ label: "recorded", kind: "rec", values: chartDays.map((d) => d[recKey] ?? null) }];
    if (hasRun) series.push({ label: `predicted (${mode})`, kind: "pred", values: hist }, { label: "forecast", kind: "fc", values: fc });
    const uncertainty = hasRun ? uncertaintyBand(chartDays, key) : null;
    return { key: key.replace(/_(plot_)?(deg|rpm)$/, ""), title, unit, unitSuffix, digits, series, horizonStartTs, manoeuvreTs, flaggedTs: flaggedTs(flags), uncertainty };
  };
  const alpha = std("alpha_plot_deg", "Right ascension α", "deg", "°", 3, "rec_alpha_plot_deg", ["pointing_error_exceeded"]);
  alpha.wrap360 = true;
  if (alphaUnwrapped) alpha.unitLabel = "deg, unwrapped across 0°/360° (values beyond 360° or below 0° are the same α less or plus a turn)";
  specs.push(alpha);
  specs.push(std("delta_deg", "Declination δ", "deg", "°", 3, "rec_delta_deg", ["pointing_error_exceeded"]));
  specs.push(std("w_rpm", "Spin rate W", "rpm", " rpm", 3, "rec_w_rpm", ["spin_rate_error_exceeded"]));
  const sa = std("sun_aspect_deg", "Solar aspect θ'", "deg", "°", 3, "rec_sun_aspect_deg", ["sun_aspect_out_of_band", "record_sun_aspect_inconsistent"]);
  sa.band = b;
  if (hasRun && days.some((d) => isNum(d.rec_axis_sun_aspect_deg))) {
    sa.series.splice(1, 0, { label: "from recorded axis", kind: "extra", values: chartDays.map((d) => d.rec_axis_sun_aspect_deg ?? null) });
  }
  sa.title = "Solar aspect θ'";
  sa.unitLabel = b ? `deg, band ${fmt(b[0], 0)}°–${fmt(b[1], 0)}° shaded` : "deg";
  for (const spec of specs.concat([sa])) {
    if (spec.uncertainty) spec.unitLabel = `${spec.unitLabel || spec.unit}; predicted 90 % region shaded`;
  }
  specs.push(sa);
  specs.push({
    key: "pointing_error",
    title: "Pointing error θ",
    unit: "deg",
    unitLabel: `deg, predicted vs recorded axis; tolerance ${fmt(tol, 2)}°`,
    unitSuffix: "°",
    digits: 3,
    rangeMin: 0,
    series: [
      { label: `θ (${mode})`, kind: "pred", values: chartDays.map((d) => (d.gap ? null : d.pointing_error_deg)) },
      { label: "tolerance", kind: "tol", values: chartDays.map(() => tol) },
    ],
    horizonStartTs,
    manoeuvreTs,
    flaggedTs: flaggedTs(["pointing_error_exceeded"]),
  });
  for (const spec of specs) {
    spec.ariaLabel = `${spec.title} chart, ${days.length} days from ${days[0].date} to ${days[days.length - 1].date}. The daily values table below has the same data.`;
    state.charts.push(createChart(box, xs, spec, (ts) => hover(ts)));
  }
  box.dataset.mode = state.current.run && state.current.run.mode ? state.current.run.mode : state.mode;
  box.dataset.runId = state.current.run && state.current.run.id !== undefined ? String(state.current.run.id) : "";
  document.body.dataset.ready = "true";
}

function hover(ts) {
  const info = $("hover-info");
  if (ts === null) {
    info.textContent = "Hover a chart for values.";
    return;
  }
  const day = new Date(ts * 1000).toISOString().slice(0, 10);
  const d = state.merged.find((x) => x.date === day);
  if (!d) {
    info.textContent = `${day} · no record and no prediction`;
    return;
  }
  const parts = [
    d.date,
    `α ${fmt(d.rec_alpha_deg, 3, "°")} / ${fmt(d.alpha_deg, 3, "°")}`,
    `δ ${fmt(d.rec_delta_deg, 3, "°")} / ${fmt(d.delta_deg, 3, "°")}`,
    `W ${fmt(d.rec_w_rpm, 2, " rpm")} / ${fmt(d.w_rpm, 2, " rpm")}`,
    `θ' ${fmt(d.rec_sun_aspect_deg, 3, "°")} / ${fmt(d.sun_aspect_deg, 3, "°")}`,
    `θ ${fmt(d.pointing_error_deg, 3, "°")}`,
  ];
  if (isNum(d.axis_cone_90_deg)) {
    parts.push(
      `90 % cone ${fmt(d.axis_cone_90_deg, 3, "°")}`,
      `σW ${fmt(d.w_sigma_rpm, 3, " rpm")}`,
      `σθ' ${fmt(d.sun_aspect_sigma_deg, 3, "°")}`,
      `P(θ' outside the band) ${fmtProbability(d.sun_aspect_out_of_band_probability)}`,
    );
  }
  if (d.forecast) parts.push("forecast");
  if (d.manoeuvre) parts.push("manoeuvre");
  if (d.flags.length) parts.push(`flags: ${d.flags.map(flagLabel).join(", ")}`);
  info.textContent = `${parts.join(" · ")}   (recorded / predicted)`;
}

// ---- table ----------------------------------------------------------------------------

const COLUMNS = [
  { key: "date", label: "Date", csv: "date" },
  { key: "rec_alpha_deg", label: "α rec (°)", digits: 3 },
  { key: "alpha_deg", label: "α pred (°)", digits: 3 },
  { key: "d_alpha_deg", label: "Δα (°)", digits: 3 },
  { key: "rec_delta_deg", label: "δ rec (°)", digits: 3 },
  { key: "delta_deg", label: "δ pred (°)", digits: 3 },
  { key: "d_delta_deg", label: "Δδ (°)", digits: 3 },
  { key: "rec_w_rpm", label: "W rec (rpm)", digits: 3 },
  { key: "w_rpm", label: "W pred (rpm)", digits: 3 },
  { key: "d_w_rpm", label: "ΔW (rpm)", digits: 3 },
  { key: "rec_sun_aspect_deg", label: "θ' rec (°)", digits: 3 },
  { key: "sun_aspect_deg", label: "θ' pred (°)", digits: 3 },
  { key: "d_sun_aspect_deg", label: "Δθ' (°)", digits: 3 },
  { key: "pointing_error_deg", label: "θ (°)", digits: 3 },
  { key: "axis_cone_90_deg", label: "90 % cone (°)", digits: 3, uncertainty: true },
  { key: "w_sigma_rpm", label: "σW (rpm)", digits: 3, uncertainty: true },
  { key: "sun_aspect_sigma_deg", label: "σθ' (°)", digits: 3, uncertainty: true },
  { key: "sun_aspect_out_of_band_probability", label: "P(θ' out)", probability: true, uncertainty: true },
  { key: "manoeuvre", label: "Manoeuvre" },
  { key: "flags", label: "Flags" },
];

/** A probability as a percentage ("13 %", "< 0.1 %"), or "—". */
function fmtProbability(p) {
  if (!isNum(p)) return "—";
  if (p > 0 && p < 0.001) return "< 0.1 %";
  if (p < 1 && p > 0.999) return "> 99.9 %";
  return `${fmt(100 * p, p < 0.1 ? 1 : 0)} %`;
}

function sortValue(d, key) {
  if (key === "flags") return d.flags.length;
  if (key === "manoeuvre") return d.manoeuvre ? 1 : 0;
  return d[key];
}

function renderTable() {
  const wrap = clear($("table-wrap"));
  const days = [...state.merged];
  $("csv-download").disabled = days.length === 0;
  if (days.length === 0) {
    wrap.append(el("p", { class: "muted" }, "No data."));
    return;
  }
  const { key, dir } = state.sort;
  days.sort((a, b) => {
    const va = sortValue(a, key);
    const vb = sortValue(b, key);
    if (va === null || va === undefined) return vb === null || vb === undefined ? 0 : 1;
    if (vb === null || vb === undefined) return -1;
    return (va < vb ? -1 : va > vb ? 1 : 0) * dir;
  });
  const b = band(state.sat);
  const tol = state.sat.pointing_tolerance_deg;
  const wtol = state.sat.spin_rate_tolerance_rpm;
  // The uncertainty's columns when the run's model gives one.
  const columns = COLUMNS.filter((c) => !c.uncertainty || days.some((d) => isNum(d[c.key])));
  const thead = el(
    "thead",
    {},
    el(
      "tr",
      {},
      columns.map((c) =>
        el(
          "th",
          { scope: "col", class: c.key === "flags" ? "text" : null, "aria-sort": c.key === key ? (dir > 0 ? "ascending" : "descending") : "none" },
          el(
            "button",
            {
              type: "button",
              "data-sort": c.key,
              onclick: () => {
                state.sort = { key: c.key, dir: state.sort.key === c.key ? -state.sort.dir : 1 };
                renderTable();
                const again = $("table-wrap").querySelector(`button[data-sort="${c.key}"]`);
                if (again) again.focus({ preventScroll: true });
              },
            },
            c.label,
          ),
        ),
      ),
    ),
  );
  const tbody = el("tbody");
  for (const d of days) {
    const tr = el("tr", { class: [d.flags.length ? "flagged" : "", d.forecast ? "forecast" : "", d.manoeuvre ? "manoeuvre" : ""].join(" ").trim() || null });
    for (const c of columns) {
      if (c.key === "date") {
        const fcTitle = d.rec ? "forecast day (the run had no record of it)" : "forecast day (no record yet)";
        tr.append(el("td", {}, d.date, d.forecast ? el("span", { class: "flag-tag fc-tag", title: fcTitle }, " fc") : ""));
      } else if (c.key === "manoeuvre") {
        tr.append(el("td", {}, d.manoeuvre ? el("span", { class: "flag-tag man-tag" }, "manoeuvre") : ""));
      } else if (c.key === "flags") {
        tr.append(el("td", { class: "text" }, d.flags.map((f) => el("span", { class: "flag-tag", title: f }, flagLabel(f)))));
      } else {
        const v = d[c.key];
        let bad = false;
        if (c.key === "pointing_error_deg" && isNum(tol) && isNum(v)) bad = v > tol;
        if ((c.key === "sun_aspect_deg" || c.key === "rec_sun_aspect_deg") && b && isNum(v)) bad = v < b[0] || v > b[1];
        if (c.key === "d_w_rpm" && isNum(wtol) && isNum(v)) bad = Math.abs(v) > wtol;
        tr.append(el("td", { class: bad ? "bad" : null }, c.probability ? fmtProbability(v) : fmt(v, c.digits)));
      }
    }
    tbody.append(tr);
  }
  wrap.append(el("table", { id: "daily-table" }, el("caption", { class: "visually-hidden" }, "Daily values; recorded values come from the control centre, predicted from the selected run."), thead, tbody));
}

function csvCell(v) {
  if (v === null || v === undefined) return "";
  const s = String(v);
  return /[",\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
}

function downloadCsv() {
  const keys = ["date", "rec_alpha_deg", "alpha_deg", "d_alpha_deg", "rec_delta_deg", "delta_deg", "d_delta_deg", "rec_w_rpm", "w_rpm", "d_w_rpm", "rec_sun_aspect_deg", "rec_axis_sun_aspect_deg", "sun_aspect_deg", "d_sun_aspect_deg", "pointing_error_deg", "manoeuvre", "forecast", "flags", ...UNCERTAINTY_KEYS];
  const lines = [keys.join(",")];
  for (const d of state.merged) {
    lines.push(
      keys
        .map((k) => {
          if (k === "flags") return csvCell(d.flags.join(";"));
          if (k === "manoeuvre" || k === "forecast") return d[k] ? "true" : "false";
          return csvCell(d[k]);
        })
        .join(","),
    );
  }
  const blob = new Blob([`${lines.join("\n")}\n`], { type: "text/csv" });
  const run = state.current.run;
  const which = run && run.id !== undefined && run.id !== null ? `_run${run.id}${run.model ? `_${run.model}` : ""}` : "";
  const a = el("a", { href: URL.createObjectURL(blob), download: `${name}_${state.mode}${which}.csv` });
  document.body.append(a);
  a.click();
  setTimeout(() => {
    URL.revokeObjectURL(a.href);
    a.remove();
  }, 1000);
}

// ---- run history ----------------------------------------------------------------------

/** One line from a run summary: the engine's {record_rows, forecast_rows,
 * pointing_error_deg: {mean, std}, flags: {name: {count, first_date}}} or any flat object. */
function summaryText(s) {
  if (s === null || s === undefined) return "";
  if (typeof s !== "object") return String(s);
  const parts = [];
  if (isNum(s.record_rows)) parts.push(`${s.record_rows} record days`);
  if (isNum(s.forecast_rows)) parts.push(`${s.forecast_rows} forecast days`);
  const pe = s.pointing_error_deg;
  if (pe && typeof pe === "object" && isNum(pe.mean)) parts.push(`θ mean ${fmt(pe.mean, 3)}°${isNum(pe.std) ? ` ± ${fmt(pe.std, 3)}°` : ""}`);
  const dw = s.d_w_rpm;
  if (dw && typeof dw === "object" && isNum(dw.mean)) parts.push(`ΔW mean ${fmt(dw.mean, 3)} rpm`);
  if (s.flags && typeof s.flags === "object") {
    const flagged = Object.entries(s.flags)
      .map(([k, v]) => [k, v && typeof v === "object" ? v.count : v])
      .filter(([, n]) => isNum(n) && n > 0)
      .map(([k, n]) => `${flagLabel(k)}: ${n} d`);
    parts.push(flagged.length ? flagged.join(", ") : "no flagged days");
  }
  if (parts.length === 0) {
    for (const [k, v] of Object.entries(s)) {
      if (v === null || typeof v === "object") continue;
      parts.push(`${k.replace(/_/g, " ")} ${isNum(v) ? fmt(v, Number.isInteger(v) ? 0 : 3) : v}`);
      if (parts.length >= 6) break;
    }
  }
  return parts.join(" · ");
}

function renderRuns(r) {
  const box = clear($("runs"));
  if (!r.ok) {
    box.append(errorBox(r.error));
    return;
  }
  if (r.runs.length === 0) {
    box.append(el("p", { class: "muted" }, "No prediction runs stored yet."));
    return;
  }
  const tbody = el("tbody");
  appendRunRows(tbody, r.runs);
  const head = ["Run", "Mode", "Model", "Range", "Horizon (d)", "Status", "Created", "Summary"];
  box.append(el("table", {}, el("thead", {}, el("tr", {}, head.map((h) => el("th", { scope: "col", class: h === "Summary" ? "text" : null }, h)))), tbody));
  if (r.next) box.append(olderRunsButton(tbody));
}

function appendRunRows(tbody, runs) {
  for (const run of runs) {
    tbody.append(
      el(
        "tr",
        { "data-run": String(run.id) },
        el("td", {}, el("button", { type: "button", class: "btn link", onclick: () => showRun(run.id), "aria-label": `Show run ${run.id} in the charts` }, `#${run.id}`)),
        el("td", {}, MODE_LABELS[run.mode] || run.mode || "—"),
        el("td", {}, run.model || "—"),
        el("td", {}, run.from && run.to ? `${run.from} → ${run.to}` : "—"),
        el("td", {}, run.horizon_days ?? "—"),
        el("td", {}, run.status ? el("span", { class: `pill ${run.status === "failed" ? "bad" : "ok"}` }, run.status) : "—"),
        el("td", {}, fmtDateTime(run.created_at)),
        el("td", { class: "text wrap" }, summaryText(run.summary)),
      ),
    );
  }
}

/** "Older runs": reads the next page of the history (the `Link` of the last page read) and
 * appends it; gone once the last page is shown. */
function olderRunsButton(tbody) {
  const status = el("span", { class: "muted", role: "status" });
  const button = el("button", { type: "button", class: "btn", id: "older-runs" }, "Older runs");
  button.addEventListener("click", async () => {
    button.disabled = true;
    status.textContent = " Loading…";
    const r = await loadRunsPage(state.runs.next);
    if (!r.ok) {
      status.textContent = ` Could not load older runs: ${r.error.message}`;
      button.disabled = false;
      return;
    }
    status.textContent = "";
    appendRunRows(tbody, r.runs);
    state.runs = { ...state.runs, runs: [...state.runs.runs, ...r.runs], next: r.next };
    if (!r.next) wrap.remove();
    else button.disabled = false;
  });
  const wrap = el("p", {}, button, status);
  return wrap;
}

// ---- estimated torque parameters (models `combined` and `filter`) ----------------------

const EST_LABELS = {
  dipole_z_a_m2: ["m_z", "A·m²"],
  eddy_m4_ohm: ["P", "m⁴/Ω"],
  solar_radiation_n_m: ["κ", "N·m"],
  bias_x_n_m: ["N_x", "N·m"],
  bias_y_n_m: ["N_y", "N·m"],
  bias_z_n_m: ["N_z", "N·m"],
  unmodelled_x_n_m: ["N_x (unmodelled)", "N·m"],
  unmodelled_y_n_m: ["N_y (unmodelled)", "N·m"],
  unmodelled_z_n_m: ["N_z (unmodelled)", "N·m"],
};

function estimateText(e) {
  const [label, unit] = EST_LABELS[e.name] || [e.name, ""];
  const digits = Math.abs(e.value) >= 10 ? 1 : 4;
  const v = Math.abs(e.value) < 1e-3 && e.value !== 0 ? e.value.toExponential(2) : e.value.toFixed(digits);
  const s = Math.abs(e.standard_error) < 1e-3 && e.standard_error !== 0 ? e.standard_error.toExponential(1) : e.standard_error.toFixed(digits);
  return `${label} = ${v} ± ${s} ${unit}`.trim();
}

/** The fits of the shown run: each prediction's parameters, fitted on records strictly
 * before its cutoff, newest first (run metadata `parameter_estimates`). */
function renderEstimates() {
  const box = clear($("estimates"));
  const run = state.current.run || {};
  const list = (run.metadata && Array.isArray(run.metadata.parameter_estimates) && run.metadata.parameter_estimates) || [];
  box.dataset.count = String(list.length);
  if (list.length === 0) {
    const why = run.model ? `model ${run.model} estimates nothing` : "no run shown";
    box.append(el("p", { class: "muted" }, `Only the combined and filter models estimate torque parameters (${why}).`));
    return;
  }
  const filter = run.model === "filter";
  const latest = list[list.length - 1];
  box.append(
    el("p", { id: "est-latest" },
      filter
        ? `Latest (for ${latest.cutoff}, the filter's state after ${latest.pairs} steps between records before it): `
        : `Latest (for ${latest.cutoff}, from ${latest.pairs} record pairs before it): `,
      latest.estimates.length ? latest.estimates.map(estimateText).join(", ") : `a-priori parameters — ${latest.refused || "fit refused"}`,
      latest.spin_rate_correction_rpm_per_day ? `; spin-rate correction ${fmt(latest.spin_rate_correction_rpm_per_day, 4)} rpm/day` : "",
    ),
  );
  const tbody = el("tbody");
  for (const pe of list.slice().reverse().slice(0, 40)) {
    const mz = pe.estimates.find((e) => e.name === "dipole_z_a_m2");
    const p = pe.estimates.find((e) => e.name === "eddy_m4_ohm");
    const notes = [pe.refused ? `refused: ${pe.refused}` : null, ...(pe.warnings || [])].filter(Boolean).join("; ");
    tbody.append(
      el("tr", {},
        el("td", {}, pe.cutoff),
        el("td", {}, String(pe.pairs)),
        el("td", {}, mz ? `${fmt(mz.value, 4)} ± ${fmt(mz.standard_error, 4)}` : `${fmt(pe.dipole_z_a_m2, 4)} (a priori)`),
        el("td", {}, p ? `${fmt(p.value, 1)} ± ${fmt(p.standard_error, 1)}` : `${fmt(pe.eddy_m4_ohm, 1)} (a priori)`),
        el("td", {}, filter ? "—" : fmt(pe.spin_rate_correction_rpm_per_day, 4)),
        el("td", {}, isNum(pe.rms_angle_deg) ? fmt(pe.rms_angle_deg, 4) : "—"),
        el("td", { class: notes ? "text wrap warn" : "text" }, notes || "—"),
      ),
    );
  }
  const head = ["For day", filter ? "Steps" : "Pairs", "m_z (A·m²)", "P (m⁴/Ω)", "dW/dt corr. (rpm/day)", "Fit rms (°)", "Notes"];
  box.append(el("table", { id: "est-table" }, el("thead", {}, el("tr", {}, head.map((h) => el("th", { scope: "col", class: h === "Notes" ? "text" : null }, h)))), tbody));
}

// ---- accuracy -------------------------------------------------------------------------

async function renderAccuracy() {
  const box = clear($("accuracy"));
  const caps = await capabilities();
  if (!caps.has("/satellites/{}/accuracy")) {
    box.append(notAvailable("Accuracy by lead time"));
    return;
  }
  const r = await api(`/satellites/${encodeURIComponent(name)}/accuracy`);
  if (!r.ok) {
    box.append(errorBox(r.error));
    return;
  }
  // The nightly job's model changes (by track record or as configured): the server gives
  // each model's scores apart; the latest night's model is shown first, the others on demand.
  const models = r.data && Array.isArray(r.data.models) ? r.data.models : null;
  if (!models) {
    drawAccuracy(box, asList(r.data, "by_lead_time", "lead_times", "leads", "scores", "accuracy", "rows"));
    return;
  }
  if (models.length === 0) {
    box.append(el("p", { class: "muted" }, "No scored forecasts yet (scores appear once records arrive for forecast days)."));
    return;
  }
  const modelName = (m) => m.model;
  const initial = Math.max(0, models.findIndex((m) => m.latest_night));
  const select = el("select", { id: "accuracy-model", "aria-label": "Model whose forecasts are scored" });
  models.forEach((m, i) => {
    const note = m.latest_night ? ", the latest night's model" : "";
    select.append(el("option", { value: String(i), selected: i === initial }, `${modelName(m)} (${fmt(m.scored_days, 0)} scored forecasts${note})`));
  });
  const note = el("p", { class: "muted", id: "accuracy-model-note" });
  const body = el("div");
  const show = () => {
    const m = models[Number(select.value)] || models[initial];
    note.textContent = m.latest_night
      ? `Scores of the forecasts made by ${modelName(m)}, the model of the latest nightly run.`
      : `Scores of the forecasts made by ${modelName(m)}; the latest nightly run used ${r.data.model ?? "another model"}.`;
    drawAccuracy(clear(body), m.by_lead_time || []);
  };
  select.addEventListener("change", show);
  box.append(el("label", {}, "Model ", select), note, body);
  show();
}

/** One model's scores by mode and lead time: a chart of the pointing error and a table. */
function drawAccuracy(box, raw) {
  if (raw.length === 0) {
    box.append(el("p", { class: "muted" }, "No scored forecasts yet (scores appear once records arrive for forecast days)."));
    return;
  }
  // Flatten nested statistics ({pointing_error_deg: {mean, rms, ...}}) to dotted keys.
  const list = raw.map((x) => {
    const flat = {};
    for (const [k, v] of Object.entries(x)) {
      if (v && typeof v === "object" && !Array.isArray(v)) {
        for (const [k2, v2] of Object.entries(v)) if (v2 === null || typeof v2 !== "object") flat[`${k}.${k2}`] = v2;
      } else if (v === null || typeof v !== "object") flat[k] = v;
    }
    if (flat.mode !== undefined) flat.mode = normMode(flat.mode);
    return flat;
  });
  const keys = [...new Set(list.flatMap((x) => Object.keys(x)))].filter((k) => !/\.count$/.test(k));
  const leadKey = keys.find((k) => /lead/.test(k));
  const front = ["mode", leadKey].filter((k) => k && keys.includes(k));
  const ordered = [...front, ...keys.filter((k) => !front.includes(k))];
  const QTY = { pointing_error_deg: "θ", d_alpha_deg: "Δα", d_delta_deg: "Δδ", d_w_rpm: "ΔW", d_sun_aspect_deg: "Δθ'" };
  const label = (k) => {
    if (k === leadKey) return "lead (d)";
    const [base, stat] = k.split(".");
    const unit = /_rpm$/.test(base) ? "rpm" : /_deg$/.test(base) ? "°" : "";
    const q = QTY[base] || base.replace(/_(deg|rpm)$/, "").replace(/_/g, " ");
    return `${q}${stat ? ` ${stat.replace(/_/g, " ")}` : ""}${unit ? ` (${unit})` : ""}`;
  };
  // Chart: pointing error (rms, else mean) against lead time, one line per mode.
  const metric = ["pointing_error_deg.rms", "pointing_error_deg.mean", "pointing_error_deg"].find((k) => list.some((x) => isNum(x[k])));
  if (leadKey && metric && list.every((x) => isNum(x[leadKey]))) {
    const leads = [...new Set(list.map((x) => x[leadKey]))].sort((a, b) => a - b);
    const groups = [...new Set(list.map((x) => x.mode ?? ""))];
    const body = el("div", { class: "chart-body small", role: "img", "aria-label": `${label(metric)} by lead time; the table below has the same values.` });
    box.append(body);
    const palette = ["#ffb74d", "#4fc3f7", "#ce93d8", "#80cbc4"];
    const axis = { stroke: "#94a0b2", grid: { stroke: "rgba(148,160,178,0.13)" }, ticks: { stroke: "rgba(148,160,178,0.13)" }, font: "12px system-ui, sans-serif", labelFont: "12px system-ui, sans-serif" };
    const u = new uPlot(
      {
        width: Math.max(body.clientWidth, 280),
        height: 200,
        scales: { x: { time: false } },
        axes: [{ ...axis, label: "lead time (days)", values: (u, splits) => splits.map((v) => (Number.isInteger(v) ? `${v}` : "")) }, { ...axis, size: 55, label: label(metric) }],
        series: [
          { label: "lead", value: (u, v) => (v == null ? "—" : `${v} d`) },
          ...groups.map((g, i) => ({ label: `${label(metric)}${g ? ` ${MODE_LABELS[g] || g}` : ""}`, stroke: palette[i % palette.length], width: 2, points: { show: true, size: 6 }, value: (u, v) => (isNum(v) ? `${v.toFixed(3)}°` : "—") })),
        ],
      },
      [leads, ...groups.map((g) => leads.map((l) => { const x = list.find((y) => (y.mode ?? "") === g && y[leadKey] === l); return x && isNum(x[metric]) ? x[metric] : null; }))],
      body,
    );
    new ResizeObserver(() => {
      const w = Math.max(body.clientWidth, 280);
      if (Math.abs(w - u.width) > 1) u.setSize({ width: w, height: 200 });
    }).observe(body);
  }
  const cell = (k, v) => (k === "mode" ? MODE_LABELS[v] || v : isNum(v) ? fmt(v, k === leadKey || /count|^n$/.test(k) ? 0 : 3) : v ?? "—");
  const tbody = el("tbody");
  for (const row of list) tbody.append(el("tr", {}, ordered.map((k) => el("td", {}, cell(k, row[k])))));
  box.append(el("div", { class: "table-wrap" }, el("table", { id: "accuracy-table" }, el("thead", {}, el("tr", {}, ordered.map((k) => el("th", { scope: "col" }, label(k))))), tbody)));
}

// ---- evaluation -----------------------------------------------------------------------

const EVALUATION_PATH = "/api/v1/satellites/{name}/evaluation";

/** The evaluation form: `GET /satellites/{name}/evaluation` over the stored records,
 * from–to (default the whole record span) and, in forecast mode, the horizon. */
async function initEvaluation() {
  const caps = await capabilities();
  const form = $("eval-form");
  if (!caps.has("/satellites/{}/evaluation")) {
    $("evaluation").append(notAvailable("Evaluation"));
    return;
  }
  const r = await api("/models");
  const select = $("eval-model");
  for (const m of r.ok && Array.isArray(r.data) ? r.data : [{ name: "seed001" }]) select.append(el("option", { value: m.name }, m.name));
  select.value = "seed001";
  const horizon = $("eval-horizon");
  for (const key of ["minimum", "maximum"]) {
    const v = await queryParamBound(EVALUATION_PATH, "horizon_days", key);
    if (v !== null) horizon[key.slice(0, 3)] = String(v);
  }
  if (state.records.length) {
    // The span of the records: an evaluation scores record days only.
    const first = state.records[0].date;
    const last = state.records[state.records.length - 1].date;
    for (const id of ["eval-from", "eval-to"]) Object.assign($(id), { min: first, max: last });
    $("eval-from").value = first;
    $("eval-to").value = last;
  }
  // The horizon is the forecast mode's: the other modes score what their runs reach.
  const mode = $("eval-mode");
  const syncHorizon = () => {
    horizon.disabled = mode.value !== "forecast";
  };
  mode.addEventListener("change", syncHorizon);
  syncHorizon();
  $("eval-controls").hidden = false;
  form.addEventListener("submit", (ev) => {
    ev.preventDefault();
    if (!form.reportValidity()) return;
    const range = { from: $("eval-from").value, to: $("eval-to").value };
    if (mode.value === "forecast") range.horizon_days = horizon.value;
    runEvaluation(select.value, mode.value, range);
  });
}

async function runEvaluation(model, mode, range = {}) {
  const msg = $("eval-msg");
  const box = clear($("evaluation"));
  clear($("evaluation-by-lead"));
  const submit = $("eval-form").querySelector("button[type=submit]");
  msg.textContent = `Evaluating ${model} (${MODE_LABELS[mode] || mode})…`;
  msg.className = "muted";
  $("eval-job").hidden = true;
  // One evaluation at a time: a second would share the job panel and the table.
  submit.disabled = true;
  try {
    const q = new URLSearchParams({ model, mode });
    for (const [k, v] of Object.entries(range)) if (v !== "" && v !== undefined && v !== null) q.set(k, String(v));
    // An open read: a refused token does not stop it.
    const r = await api(`/satellites/${encodeURIComponent(name)}/evaluation?${q}`, { auth: "optional" });
    let report = r.ok ? r.data : null;
    let error = r.ok ? null : r.error;
    if (r.status === 202) {
      // Longer than the server's synchronous wait: the body is its job; the report is
      // the job's result once it succeeded.
      msg.textContent = `Evaluating ${model} (${MODE_LABELS[mode] || mode}, job ${r.data.id})…`;
      const job = await watchJob(r.data, $("eval-job"));
      report = job.result;
      error = job.error;
      if (job.job.state === "cancelled") {
        msg.textContent = "Evaluation cancelled.";
        return;
      }
    }
    if (error || !report) {
      msg.textContent = "";
      box.append(errorBox(error));
      return;
    }
    showEvaluation(report, model);
  } finally {
    submit.disabled = false;
  }
}

/** The evaluation report `rep` (`model` first): dates, mode and one row per model. */
function showEvaluation(rep, model) {
  const msg = $("eval-msg");
  const box = $("evaluation");
  const repMode = normMode(rep.mode);
  msg.textContent = `${rep.from} … ${rep.to}, ${MODE_LABELS[repMode] || (repMode === "forecast" ? "forecast" : rep.mode)}; every fit sees only the records before the day it is scored on.`;
  const tbody = el("tbody");
  const names = Object.keys(rep.models || {}).sort((a, b) => (a === model ? -1 : b === model ? 1 : a < b ? -1 : 1));
  for (const m of names) {
    const e = rep.models[m];
    const n = (e.by_lead_day || []).reduce((s, l) => s + (l.n || 0), 0);
    tbody.append(
      el("tr", { "data-model": m }, [
        el("th", { scope: "row" }, m),
        el("td", { "data-field": "n" }, fmt(n, 0)),
        el("td", { "data-field": "theta" }, isNum(e.mean_pointing_error_deg) ? fmt(e.mean_pointing_error_deg, 4) : "—"),
        el("td", { "data-field": "dw" }, isNum(e.mean_abs_d_w_rpm) ? fmt(e.mean_abs_d_w_rpm, 4) : "—"),
      ]),
    );
  }
  // With more than one lead a day is scored once per lead.
  const leads = new Set(names.flatMap((m) => (rep.models[m].by_lead_day || []).map((l) => l.lead_days)));
  const head = ["Model", leads.size > 1 ? "Scores (days × leads)" : "Days scored", "mean θ (°)", "mean |ΔW| (rpm)"];
  box.append(el("table", { id: "evaluation-table" }, el("thead", {}, el("tr", {}, head.map((h) => el("th", { scope: "col" }, h)))), tbody));
  // Predictions some model could not make: their days are scored for no model.
  const leftOut = rep.left_out || [];
  if (leftOut.length) {
    box.append(
      el("p", { class: "muted" }, "Left out of every model's scores (a model could not predict these days):"),
      el("ul", { id: "evaluation-left-out" }, leftOut.map((l) =>
        el("li", { "data-model": l.model, "data-start": l.start }, `${l.model} from ${l.start}: ${l.days} ${l.days === 1 ? "day" : "days"} from ${l.first_day}: ${l.reason}`))),
    );
  }
  for (const u of rep.unscored || []) {
    box.append(el("p", { class: "muted", "data-unscored": u.model }, `${u.model} not scored: none of its ${u.predictions} predictions could be made (first: ${u.reason})`));
  }
  showEvaluationByLead(rep, names);
}

/** The report by lead day: mean θ and |ΔW| of every model side by side (the lowest θ̄
 * of the lead marked), and the filter's uncertainty scores (the fraction of scored days
 * inside its 90 % cone and W interval, its mean 90 % cone) when the filter was
 * evaluated. Shown when the report has more than one lead or uncertainty scores. */
function showEvaluationByLead(rep, names) {
  const box = clear($("evaluation-by-lead"));
  const byLead = (m) => new Map((rep.models[m].by_lead_day || []).map((l) => [l.lead_days, l]));
  const tables = new Map(names.map((m) => [m, byLead(m)]));
  const unc = new Map((Array.isArray(rep.filter_uncertainty) ? rep.filter_uncertainty : []).map((u) => [u.lead_days, u]));
  const leads = [...new Set(names.flatMap((m) => [...tables.get(m).keys()]))].sort((a, b) => a - b);
  if (leads.length <= 1 && unc.size === 0) return;
  const head = [
    el("th", { scope: "col" }, "Lead (d)"),
    ...names.map((m) => el("th", { scope: "col" }, `${m} θ̄ (°)`)),
    ...names.map((m) => el("th", { scope: "col" }, `${m} |ΔW| (rpm)`)),
    ...(unc.size ? [el("th", { scope: "col" }, "filter: in 90 % cone"), el("th", { scope: "col" }, "filter: W in 90 %"), el("th", { scope: "col" }, "filter: mean 90 % cone (°)")] : []),
  ];
  const tbody = el("tbody");
  for (const lead of leads) {
    const thetas = names.map((m) => tables.get(m).get(lead)).map((l) => (l && isNum(l.pointing_error_deg) ? l.pointing_error_deg : null));
    const best = Math.min(...thetas.filter((v) => v !== null));
    const u = unc.get(lead);
    const pct = (v) => (isNum(v) ? `${fmt(100 * v, 0)} %` : "—");
    tbody.append(
      el("tr", { "data-lead": String(lead) }, [
        el("th", { scope: "row" }, String(lead)),
        ...names.map((m, k) => el("td", { "data-model": m, "data-field": "theta", class: thetas[k] === best ? "best" : "" }, thetas[k] === null ? "—" : fmt(thetas[k], 4))),
        ...names.map((m) => {
          const l = tables.get(m).get(lead);
          return el("td", { "data-model": m, "data-field": "dw" }, l && isNum(l.mean_abs_d_w_rpm) ? fmt(l.mean_abs_d_w_rpm, 4) : "—");
        }),
        ...(unc.size
          ? [
              el("td", { "data-field": "axis-inside-90" }, u ? pct(u.axis_inside_90) : "—"),
              el("td", { "data-field": "w-inside-90" }, u ? pct(u.w_inside_90) : "—"),
              el("td", { "data-field": "cone-90" }, u && isNum(u.mean_cone_90_deg) ? fmt(u.mean_cone_90_deg, 3) : "—"),
            ]
          : []),
      ]),
    );
  }
  box.append(
    el("h4", {}, "By lead day"),
    el("table", { id: "evaluation-leads-table" }, el("thead", {}, el("tr", {}, head)), tbody),
    el("p", { class: "muted" }, "Marked: the lowest mean θ of the lead. A 90 % region that holds far fewer or far more than 90 % of the scored days is over- or under-confident."),
  );
}

// ---- new run --------------------------------------------------------------------------

/** Fills the run form's model list from the server's one list (`GET /models`). */
async function loadModels() {
  const r = await api("/models");
  if (!r.ok || !Array.isArray(r.data)) return;
  const select = $("run-form").model;
  for (const m of r.data) select.append(el("option", { value: m.name }, `${m.name} (${m.description})`));
}

async function prefillRunForm() {
  const f = $("run-form");
  // The horizon's bounds are the API's (the request schema's), not a copy of them.
  for (const key of ["minimum", "maximum"]) {
    const v = await schemaBound("PredictionRequest", "horizon_days", key);
    if (v !== null) f.horizon_days[key.slice(0, 3)] = String(v);
  }
  if (state.records.length) {
    f.from.value = state.records[0].date;
    f.to.value = state.records[state.records.length - 1].date;
  }
}

async function runPrediction(ev) {
  ev.preventDefault();
  const f = ev.target;
  const msg = $("run-form-msg");
  const token = await ensureToken();
  if (!token) {
    msg.textContent = "An operator token is needed to start a run.";
    msg.className = "form-msg error-box";
    return;
  }
  const body = { mode: state.mode, from: f.from.value, to: f.to.value, horizon_days: Number(f.horizon_days.value) };
  if (f.model.value) body.model = f.model.value;
  msg.textContent = `Running ${MODE_LABELS[state.mode]} prediction…`;
  msg.className = "form-msg muted";
  const r = await api(`/satellites/${encodeURIComponent(name)}/predictions`, { method: "POST", body, auth: true });
  let storedId = null;
  if (!r.ok) {
    msg.textContent = `${r.error.message}${r.error.field ? ` (field ${r.error.field})` : ""}`;
    msg.className = "form-msg error-box";
    return;
  }
  if (r.status === 202) {
    // A long run: the server answers with its job; follow it until it ends.
    msg.textContent = `Running ${MODE_LABELS[state.mode]} prediction (job ${r.data.id})…`;
    // A stored run is the job's success, whether its result can be read or not.
    const { job, result, error } = await watchJob(r.data, $("run-job"));
    if (job.state !== "succeeded") {
      msg.textContent = job.state === "cancelled" ? "Run cancelled; nothing stored." : job.state === "failed" ? `Run failed: ${error.message}` : error.message;
      msg.className = `form-msg ${job.state === "cancelled" ? "muted" : "error-box"}`;
      return;
    }
    storedId = result && result.id !== undefined ? result.id : null;
  } else {
    storedId = r.data && r.data.id !== undefined ? r.data.id : null;
  }
  msg.className = "form-msg ok-box";
  await refreshRuns();
  // The run just computed is shown, not the mode's latest: a run over an earlier range or
  // with a shorter horizon is stored without becoming the latest one.
  state.cache[state.mode] = null;
  if (storedId !== null && (await showRun(storedId))) {
    msg.textContent = `Run ${storedId} stored; shown below.`;
  } else {
    await selectMode(state.mode, { reload: true });
    msg.textContent = storedId === null ? "Run stored." : `Run ${storedId} stored (it could not be read back: the mode's latest run is shown).`;
  }
}
