// Loading and normalising satellites, records and prediction runs from the API.
// The API's JSON is read defensively (bare lists or wrapped lists, dates with or without
// a time part) so the pages keep working while the service's shapes settle.

import { FLAG_LABELS, api, asList, isoDay, isNum, flagList, nextPage } from "./common.js";

const FLAG_NAMES = Object.keys(FLAG_LABELS);

export const MODES = ["daily_update", "no_update"];
export const MODE_LABELS = { daily_update: "daily update", no_update: "no update" };

export async function loadSatellites() {
  const r = await api("/satellites");
  return { ...r, list: r.ok ? asList(r.data, "satellites") : [] };
}

export async function loadSatellite(name) {
  const r = await api(`/satellites/${encodeURIComponent(name)}`);
  const sat = r.ok && r.data && typeof r.data === "object" ? r.data.satellite || r.data : null;
  return { ...r, sat };
}

/** Records sorted by date, each with `date` as "YYYY-MM-DD". */
export async function loadRecords(name) {
  const r = await api(`/satellites/${encodeURIComponent(name)}/records`);
  const list = r.ok ? asList(r.data, "records") : [];
  const records = list
    .map((x) => ({
      ...x,
      date: isoDay(x.date ?? x.epoch ?? x.epoch_utc),
      attitude_manoeuvre: Boolean(x.attitude_manoeuvre ?? x.manoeuvre),
    }))
    .filter((x) => x.date)
    .sort((a, b) => (a.date < b.date ? -1 : a.date > b.date ? 1 : 0));
  return { ...r, records };
}

/** Runs the dashboard asks for in one page of a satellite's runs. */
export const RUNS_PAGE = 50;

/** The first page of a satellite's runs, newest first (of one `mode` when given, at most
 * `limit`): `{ok, status, error, runs, next}`, `next` the path of the next page (`loadRunsPage`)
 * or null on the last. */
export async function loadRuns(name, { mode = null, limit = RUNS_PAGE } = {}) {
  const query = new URLSearchParams({ limit: String(limit) });
  if (mode) query.set("mode", mode);
  return loadRunsPage(`/satellites/${encodeURIComponent(name)}/runs?${query}`);
}

/** A page of runs at `path` (a `next` of `loadRuns`). */
export async function loadRunsPage(path) {
  const r = await api(path);
  const runs = r.ok ? asList(r.data, "runs").map(normaliseRun) : [];
  runs.sort((a, b) => String(b.created_at || "").localeCompare(String(a.created_at || "")) || Number(b.id) - Number(a.id));
  return { ...r, runs, next: r.ok ? nextPage(r) : null };
}

/** The engine says `daily-update`, the API `daily_update`; the dashboard uses the latter. */
export function normMode(m) {
  return m === null || m === undefined ? m : String(m).replace(/-/g, "_");
}

export function normaliseRun(run) {
  if (!run || typeof run !== "object") return {};
  const params = run.parameters && typeof run.parameters === "object" ? run.parameters : {};
  return {
    ...run,
    mode: normMode(run.mode ?? params.mode),
    model: run.model ?? params.model,
    from: isoDay(run.from ?? run.range_from ?? run.from_date ?? (run.range && run.range.from) ?? params.from),
    to: isoDay(run.to ?? run.range_to ?? run.to_date ?? (run.range && run.range.to) ?? params.to),
    horizon_days: run.horizon_days ?? params.horizon_days,
  };
}

/** Latest run of a mode with its rows. `page` (optional) is what `loadRuns` read of the
 * satellite's runs: when it is the whole list (no next page) and holds no run of the mode,
 * the run is `null` without a request, so no 404 is requested; a page with more after it
 * proves nothing (the mode's latest run may be older), so the prediction is asked for. A
 * 404 then means no run of the mode yet. */
export async function loadPrediction(name, mode, page) {
  if (page && page.ok !== false && !page.next && !page.runs.some((r) => r.mode === mode)) return { ok: true, status: 200, run: null, rows: [] };
  const r = await api(`/satellites/${encodeURIComponent(name)}/predictions?mode=${encodeURIComponent(mode)}`);
  if (r.status === 404 && page && page.ok !== false) return { ...r, ok: true, error: null, run: null, rows: [] };
  if (!r.ok) return { ...r, run: null, rows: [] };
  return { ...r, ...splitRun(r.data) };
}

export async function loadRun(id) {
  const r = await api(`/runs/${encodeURIComponent(id)}`);
  if (!r.ok) return { ...r, run: null, rows: [] };
  return { ...r, ...splitRun(r.data) };
}

function splitRun(data) {
  if (Array.isArray(data)) return { run: {}, rows: normaliseRows(data) };
  const d = data && typeof data === "object" ? data : {};
  const inner = d.run && typeof d.run === "object" ? d.run : d;
  const rows = asList(d.rows ? d : inner, "rows", "predictions");
  const { rows: _omit, ...runOnly } = inner;
  return { run: normaliseRun(runOnly), rows: normaliseRows(rows) };
}

function normaliseRows(rows) {
  return rows
    .map((x) => ({ ...x, date: isoDay(x.date ?? x.epoch), flagNames: [...new Set([...flagList(x.flags), ...FLAG_NAMES.filter((f) => x[f] === true)])] }))
    .filter((x) => x.date)
    .sort((a, b) => (a.date < b.date ? -1 : a.date > b.date ? 1 : 0));
}

/** The last day of a run's rows that has a record (the record the run was computed up
 * to), or null when no row has one. */
export function lastRecordedDay(rows) {
  return rows.filter((r) => isNum(r.rec_alpha_deg)).reduce((last, r) => (last === null || r.date > last ? r.date : last), null);
}

/** Whether stored record `rec` (null: deleted since) differs from the record the run's
 * `row` was compared with: its axis, W, θ' or manoeuvre mark. False for a row of a day
 * the run had no record of. */
export function recordChangedSinceRun(rec, row) {
  if (!row || !isNum(row.rec_alpha_deg)) return false;
  if (!rec) return true;
  if (Boolean(rec.attitude_manoeuvre) !== Boolean(row.manoeuvre)) return true;
  return ["alpha_deg", "delta_deg", "w_rpm", "sun_aspect_deg"].some(
    (k) => isNum(rec[k]) !== isNum(row[`rec_${k}`]) || (isNum(rec[k]) && Math.abs(rec[k] - row[`rec_${k}`]) > 1e-9),
  );
}

export function band(sat) {
  if (!sat) return null;
  const lo = sat.sun_aspect_min_deg ?? (sat.sun_aspect_band_deg && sat.sun_aspect_band_deg[0]);
  const hi = sat.sun_aspect_max_deg ?? (sat.sun_aspect_band_deg && sat.sun_aspect_band_deg[1]);
  return isNum(lo) && isNum(hi) ? [lo, hi] : null;
}

export function inBand(value, b) {
  return b && isNum(value) ? value >= b[0] && value <= b[1] : null;
}

/** Latest nightly job, or null: the newest night, as `GET /jobs` and the metrics order
 * them (its date, then the latest attempt of that date). */
export function latestJob(jobs) {
  const list = jobs.filter((j) => !j.kind || String(j.kind).includes("nightly"));
  list.sort((a, b) => String(b.for_date || "").localeCompare(String(a.for_date || "")) || Number(b.id) - Number(a.id));
  return list[0] || null;
}
