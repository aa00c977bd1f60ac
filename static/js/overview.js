// Overview: every satellite with its latest record, latest recorded and predicted θ'
// against its band, active alerts and the last nightly job.

import { api, apiAll, asList, capabilities, clear, el, errorBox, fmt, fmtDateTime, initHeader, isNum, isoDay, notAvailable } from "./common.js";
import { band, inBand, lastRecordedDay, latestJob, loadPrediction, loadRecords, loadRuns, loadSatellites, recordChangedSinceRun } from "./data.js";

initHeader();

const satsBox = document.getElementById("satellites");
const alertsBox = document.getElementById("alerts-body");
const nightlyBox = document.getElementById("nightly-body");

main();

async function main() {
  const caps = await capabilities();
  const [satsR, alerts, jobs] = await Promise.all([
    loadSatellites(),
    // Every active alert (a page holds 100; the cards count each satellite's).
    caps.has("/alerts") ? apiAll("/alerts?active=true") : Promise.resolve(null),
    caps.has("/jobs") ? api("/jobs") : Promise.resolve(null),
  ]);

  const job = jobs && jobs.ok ? latestJob(asList(jobs.data, "jobs")) : null;
  renderNightly(jobs, job);
  const alertList = alerts && alerts.ok ? asList(alerts.data, "alerts").filter((a) => a.active !== false && !a.acknowledged_at) : null;
  renderAlerts(alerts, alertList);

  clear(satsBox);
  if (!satsR.ok) {
    satsBox.append(errorBox(satsR.error));
    return;
  }
  if (satsR.list.length === 0) {
    satsBox.append(el("p", { class: "muted" }, "No satellites are configured."));
    return;
  }
  const cards = satsR.list.map((sat) => {
    const card = el("article", { class: "card", "data-satellite": sat.name, "aria-labelledby": `card-${sat.name}` });
    satsBox.append(card);
    return fillCard(card, sat, alertList, jobs === null ? undefined : job);
  });
  await Promise.all(cards);
  document.body.dataset.ready = "true";
}

async function fillCard(card, sat, alertList, job) {
  const name = sat.name;
  const b = band(sat);
  const satAlerts = alertList ? alertList.filter((a) => alertSatellite(a) === name) : null;
  if (satAlerts && satAlerts.length) card.classList.add(satAlerts.some((a) => severityClass(a) !== "warning") ? "alerting" : "warning");

  const status = el("span", { class: `pill ${sat.active === false ? "muted" : "ok"}` }, sat.active === false ? "inactive" : "active");
  card.append(
    el(
      "div",
      { class: "card-head" },
      el("h2", { id: `card-${name}` }, el("a", { href: `/satellite.html?name=${encodeURIComponent(name)}` }, name)),
      status,
    ),
  );
  const body = el("p", { class: "muted" }, "Loading…");
  card.append(body);

  // The latest run of each mode, one header at most (the daily update first, the
  // no-update run only without one): what tells, without a 404, whether a prediction exists.
  const latestOf = (mode) => loadRuns(name, { mode, limit: 1 });
  const [recR, dailyR] = await Promise.all([loadRecords(name), latestOf("daily_update")]);
  const runsR = dailyR.runs.length ? dailyR : await latestOf("no_update");
  const predMode = runsR.runs.length ? runsR.runs[0].mode : null;
  const pred = predMode ? await loadPrediction(name, predMode, runsR) : null;
  const last = recR.records[recR.records.length - 1] || null;
  const lastPred = pred && pred.rows.length ? pred.rows[pred.rows.length - 1] : null;
  // The band rule judges θ' of the recorded axis (the run's row of the latest record); the
  // θ' the control centre reported beside it is shown as reported.
  // (Not when the record was corrected since the run: the run judged other values.)
  const lastRow = last && pred ? pred.rows.find((r) => r.date === last.date && isNum(r.rec_axis_sun_aspect_deg) && !recordChangedSinceRun(last, r)) : null;
  const reportedTheta = last ? last.sun_aspect_deg : null;
  const recTheta = lastRow ? lastRow.rec_axis_sun_aspect_deg : reportedTheta;
  const predTheta = lastPred ? lastPred.sun_aspect_deg : null;
  const predFrom = pred ? lastRecordedDay(pred.rows) : null;

  body.remove();
  const dl = el("dl", { class: "kv" });
  const row = (k, ...v) => dl.append(el("dt", {}, k), el("dd", {}, ...v));
  row("NORAD", sat.norad_id ?? "—");
  row("Int. designator", sat.international_designator ?? "—");
  row("Records", recR.ok ? `${recR.records.length}` : "—");
  row("Latest record", last ? el("span", { "data-field": "latest-record" }, last.date) : "none");
  row("θ' band", b ? `${fmt(b[0], 1)}° – ${fmt(b[1], 1)}°` : "—");
  row("Recorded θ'", thetaCell(recTheta, b, last && `${lastRow ? "of the recorded axis" : "as reported"}, ${last.date}`));
  if (lastRow && isNum(reportedTheta)) row("Reported θ'", el("span", {}, `${fmt(reportedTheta, 3)}° `, el("span", { class: "muted" }, `as the record gives it, ${last.date}`)));
  // A run computed before the latest record says so: the day it predicts, the records it
  // was computed from, and the latest record stored since.
  const stale = last && predFrom && last.date > predFrom ? ` from the records up to ${predFrom}; the latest record is ${last.date}` : "";
  row(
    "Predicted θ'",
    lastPred ? thetaCell(predTheta, b, `predicted for ${lastPred.date} (${predMode.replace("_", " ")})${stale}`) : el("span", { class: "muted" }, "no prediction run yet"),
  );
  if (job !== undefined) row("Last nightly", nightlyCell(job, name));
  card.append(dl);
  if (b) {
    card.append(
      gauge(b, recTheta, predTheta),
      el("p", { class: "gauge-key muted", "aria-hidden": "true" }, el("span", { class: "k rec" }, "recorded"), el("span", { class: "k pred" }, "predicted"), el("span", { class: "k band" }, "band")),
    );
  }

  if (satAlerts === null) {
    card.append(el("p", { class: "muted" }, "Alerts: not available on this server."));
  } else if (satAlerts.length === 0) {
    card.append(el("p", {}, el("span", { class: "pill ok" }, "no active alerts")));
  } else {
    card.append(
      el("p", {}, el("span", { class: `pill ${satAlerts.some((a) => severityClass(a) !== "warning") ? "bad" : "warn"}` }, `${satAlerts.length} active alert${satAlerts.length > 1 ? "s" : ""}`)),
      el("ul", { class: "alert-list" }, satAlerts.slice(0, 4).map((a) => el("li", { class: severityClass(a) }, alertText(a)))),
    );
  }
  card.append(el("p", {}, el("a", { href: `/satellite.html?name=${encodeURIComponent(name)}` }, `Open ${name} charts and tables →`)));
}

/** This satellite's line of the latest nightly job's summary. */
function nightlyCell(job, name) {
  if (!job) return el("span", { class: "muted" }, "no job yet");
  const list = job.summary && Array.isArray(job.summary.satellites) ? job.summary.satellites : [];
  const mine = list.find((o) => o && o.satellite === name);
  // Per-satellite outcomes exist once the job has ended with them; a job queued, running
  // or failed as a whole has none, and its own status stands for every satellite.
  const notRun = Array.isArray(job.summary && job.summary.not_run) && job.summary.not_run.includes(name);
  if (!mine && (notRun || list.length > 0)) {
    // The job ran other satellites (this one was inactive, created after it, or left out).
    return el("span", {}, el("span", { class: "pill muted" }, "not run"), ` by the latest nightly job (${job.for_date || "?"}, ${fmtDateTime(job.finished_at || job.started_at || job.created_at)})`);
  }
  const status = String((mine && mine.status) || job.status || "unknown");
  const cls = status === "succeeded" ? "ok" : status === "failed" ? "bad" : status === "cancelled" ? "muted" : "warn";
  return el(
    "span",
    {},
    el("span", { class: `pill ${cls}` }, status),
    ` ${fmtDateTime(job.finished_at || job.started_at || job.created_at)}`,
    mine && mine.error ? el("span", { class: "error-text" }, ` — ${mine.error}`) : "",
  );
}

/** θ' with its band verdict and `note` (what it is, of which day), when there is one. */
function thetaCell(value, b, note) {
  if (!isNum(value)) return el("span", { class: "muted" }, "—");
  const ok = inBand(value, b);
  return el(
    "span",
    {},
    `${fmt(value, 3)}° `,
    ok === null ? "" : el("span", { class: `pill ${ok ? "ok" : "bad"}` }, ok ? "in band" : "OUT OF BAND"),
    note ? el("span", { class: "muted" }, ` ${note}`) : "",
  );
}

/** A horizontal scale with the band shaded and marks for recorded and predicted θ'. */
function gauge(b, rec, pred) {
  const values = [b[0], b[1], rec, pred].filter(isNum);
  const span = Math.max(b[1] - b[0], 1);
  const lo = Math.floor((Math.min(...values) - span * 0.2) / 5) * 5;
  const hi = Math.ceil((Math.max(...values) + span * 0.2) / 5) * 5;
  const pos = (v) => `${(((v - lo) / (hi - lo)) * 100).toFixed(2)}%`;
  const g = el("div", {
    class: "gauge",
    role: "img",
    "aria-label": `θ' band ${fmt(b[0], 1)} to ${fmt(b[1], 1)} degrees; recorded ${fmt(rec, 2)}; predicted ${fmt(pred, 2)}`,
  });
  g.append(el("div", { class: "gauge-track" }));
  const bandEl = el("div", { class: "gauge-band" });
  bandEl.style.left = pos(b[0]);
  bandEl.style.width = `${(((b[1] - b[0]) / (hi - lo)) * 100).toFixed(2)}%`;
  g.append(bandEl);
  for (const [v, cls, title] of [
    [rec, "rec", "recorded"],
    [pred, "pred", "predicted"],
  ]) {
    if (!isNum(v)) continue;
    const m = el("div", { class: `gauge-mark ${cls}`, title: `${title} θ' ${fmt(v, 3)}°` });
    m.style.left = pos(v);
    g.append(m);
  }
  for (const v of [lo, b[0], b[1], hi]) {
    const s = el("span", { class: "gauge-scale" }, `${v}°`);
    s.style.left = pos(v);
    g.append(s);
  }
  return g;
}

function alertSatellite(a) {
  return a.satellite ?? a.satellite_name ?? (a.satellite && a.satellite.name) ?? null;
}

/** Data problems are warnings (amber); predicted constraint violations are alarms (red). */
function severityClass(a) {
  return /warn/i.test(String(a.severity || a.level || "")) || a.category === "data" ? "warning" : "";
}

/** An alert as a short headline (what, when, margin) and the server's message below. */
function alertText(a) {
  const parts = [];
  const kind = a.kind || a.constraint || a.code;
  if (kind) parts.push(String(kind).replace(/_/g, " "));
  if (a.first_date) parts.push(a.last_date && a.last_date !== a.first_date ? `${isoDay(a.first_date)} → ${isoDay(a.last_date)}` : isoDay(a.first_date));
  // An unmarked jump that broke both tolerances has both margins: the axis's and W's.
  const margins = [];
  if (isNum(a.margin_deg)) margins.push(`${fmt(a.margin_deg, 3)}°`);
  if (isNum(a.margin_rpm)) margins.push(`${fmt(a.margin_rpm, 3)} rpm`);
  if (!margins.length && isNum(a.margin)) margins.push(fmt(a.margin, 3));
  if (margins.length) parts.push(`margin ${margins.join(" and ")}`);
  // The band-exit alert's value is the probability of θ' outside the band on its first day.
  if (kind === "sun_aspect_may_leave_band" && isNum(a.value)) parts.push(`probability ${fmt(a.value, 2)}`);
  const head = el("strong", {}, a.category ? `[${a.category}] ` : "", parts.join(" · ") || "alert");
  // Active again after an acknowledgement: a later night found it worse than acknowledged.
  const back = a.reopened && !a.acknowledged_at ? el("span", { class: "alert-msg" }, reopenedText(a)) : "";
  return el("span", { class: "alert-text" }, head, back, a.message ? el("span", { class: "alert-msg muted" }, a.message) : "");
}

/** Why an acknowledged alert is back: what the acknowledgement covered and who gave it. */
function reopenedText(a) {
  const covered = [];
  if (a.acknowledged_first_date && a.acknowledged_last_date) {
    covered.push(`${isoDay(a.acknowledged_first_date)} – ${isoDay(a.acknowledged_last_date)}`);
  } else if (a.acknowledged_first_date) {
    covered.push(`from ${isoDay(a.acknowledged_first_date)}`);
  }
  if (isNum(a.acknowledged_measure)) covered.push(`measure ${fmt(a.acknowledged_measure, 3)}`);
  if (isNum(a.acknowledged_margin_rpm)) covered.push(`spin-rate margin ${fmt(a.acknowledged_margin_rpm, 3)} rpm`);
  const who = a.reopened.acknowledged_by ? ` by ${a.reopened.acknowledged_by}` : "";
  return `back: worse than acknowledged${who}${covered.length ? ` (${covered.join(", ")})` : ""}`;
}

function renderAlerts(r, list) {
  clear(alertsBox);
  if (r === null) {
    alertsBox.append(notAvailable("Alerts"));
    return;
  }
  if (!r.ok) {
    alertsBox.append(errorBox(r.error));
    return;
  }
  if (list.length === 0) {
    alertsBox.append(el("p", {}, el("span", { class: "pill ok" }, "no active alerts")));
    return;
  }
  const tbody = el("tbody");
  for (const a of list) {
    tbody.append(
      el(
        "tr",
        {},
        el("td", {}, alertSatellite(a) ?? "—"),
        el("td", { class: "text wrap" }, alertText(a)),
        el("td", {}, fmtDateTime(a.raised_at || a.created_at)),
      ),
    );
  }
  alertsBox.append(
    el(
      "div",
      { class: "table-wrap" },
      el("table", {}, el("thead", {}, el("tr", {}, el("th", { scope: "col" }, "Satellite"), el("th", { scope: "col", class: "text" }, "Alert"), el("th", { scope: "col" }, "Raised"))), tbody),
    ),
  );
}

function renderNightly(r, job) {
  clear(nightlyBox);
  if (r === null) {
    nightlyBox.append(notAvailable("Nightly jobs"));
    return;
  }
  if (!r.ok) {
    nightlyBox.append(errorBox(r.error));
    return;
  }
  if (!job) {
    nightlyBox.append(el("p", { class: "muted" }, "No nightly job has run yet."));
    return;
  }
  const failedSats = job.summary && isNum(job.summary.failed) ? job.summary.failed : 0;
  const staleSats = job.summary && isNum(job.summary.stale) ? job.summary.stale : 0;
  const s = String(job.status || "unknown");
  const cls = s === "succeeded" && failedSats === 0 && staleSats === 0 ? "ok" : s === "failed" ? "bad" : s === "cancelled" ? "muted" : "warn";
  const dl = el("dl", { class: "kv" });
  const row = (k, ...v) => dl.append(el("dt", {}, k), el("dd", {}, ...v));
  row("Status", el("span", { class: `pill ${cls}`, "data-field": "job-status" }, s));
  row("Job", `#${job.id ?? "?"}${job.trigger ? ` (${job.trigger})` : ""}`);
  row("For date", isoDay(job.for_date) || "—");
  row("Started", fmtDateTime(job.started_at));
  row("Finished", fmtDateTime(job.finished_at));
  if (job.error) row("Error", el("span", { class: "error-text" }, String(job.error)));
  if (job.summary && typeof job.summary === "string") row("Summary", job.summary);
  else if (job.summary && isNum(job.summary.succeeded)) row("Satellites", `${job.summary.succeeded} succeeded, ${job.summary.failed ?? 0} failed${staleSats ? `, ${staleSats} stale (latest record too old)` : ""}`);
  nightlyBox.append(dl);
}
