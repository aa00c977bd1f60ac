// Browser test of the nightly band-exit alert ("θ' may leave its band on D with probability
// p", `sun_aspect_may_leave_band`): made to happen from real inputs through the API, and
// shown on the dashboard's overview as the API reports it. Against the real `spinaxis
// serve` (tests/browser/run.sh).
//
// The inputs: the bundled SCD1 records (seed 001 Table 1, last record 1993-09-01) and the
// nightly job for 1993-09-02 with the `filter` model, whose 7-day forecast of θ' falls
// slowly with its σ on every day. With SCD1's own band (60°–90°) the forecast stays far
// inside and no band-exit alert is raised. An operator then narrows the band through the
// API (PUT /satellites/SCD1, as for a tighter thermal limit) to start at the θ' that
// forecast predicts for its fourth day, and runs the job again: the forecast now reaches
// the band's edge mid-horizon, and the job raises the alert on the first forecast day
// whose probability of θ' outside the band exceeds 5 %. The edge comes from the job's own
// forecast, so the test holds whatever the filter's accuracy. SCD2 is set inactive so
// that the job runs SCD1 only.

"use strict";

const { execFileSync } = require("node:child_process");
const { describe, before, after, test } = require("node:test");
const assert = require("node:assert/strict");
const { REPO, BIN, startServer, apiCall, launchBrowser, screenshot, parseToken } = require("../lib/harness");

/** The job's date, and the last bundled SCD1 record before it. */
const JOB_DATE = "1993-09-02";
const LAST_RECORD = "1993-09-01";
/** The band-exit alert's threshold (src/rules/alerts.rs BAND_EXIT_PROBABILITY_LIMIT). */
const BAND_EXIT_PROBABILITY_LIMIT = 0.05;

describe("the band-exit alert in Chromium against spinaxis serve", () => {
  let server;
  let browser;
  let page;
  let alert;
  let forecast;

  before(async () => {
    // Each job request waits for its two filter runs (~15 s of CPU in a debug build): the
    // request time limit is raised so that a loaded machine does not turn it into a 408.
    server = await startServer({ env: { SPINAXIS_NIGHTLY_MODEL: "filter", SPINAXIS_NO_SCHEDULER: "true", SPINAXIS_REQUEST_TIMEOUT_S: "3600" } });
    const out = execFileSync(BIN, ["token", "create", "--name", "band-admin", "--role", "admin", "--db", server.db], { cwd: REPO, encoding: "utf8" });
    const admin = parseToken(out);
    const edit = async (name, change) => {
      const got = await apiCall(server.base, "GET", `/satellites/${name}`);
      assert.ok(got.ok, `GET ${name} → ${got.status}`);
      const put = await apiCall(server.base, "PUT", `/satellites/${name}`, { token: admin, body: { ...got.data, ...change } });
      assert.ok(put.ok, `PUT ${name} → ${put.status} ${JSON.stringify(put.data)}`);
    };
    const nightly = async (force) => {
      const job = await apiCall(server.base, "POST", "/jobs/nightly", { token: server.token, body: { date: JOB_DATE, force } });
      assert.ok(job.ok, `POST /jobs/nightly → ${job.status} ${JSON.stringify(job.data)}`);
      assert.equal(job.data.status, "succeeded", JSON.stringify(job.data));
      const sat = job.data.summary.satellites.find((s) => s.satellite === "SCD1");
      assert.equal(sat.model, "filter", JSON.stringify(sat));
    };
    const bandExitAlerts = async () => {
      const r = await apiCall(server.base, "GET", "/alerts?active=true");
      assert.ok(r.ok, `GET /alerts → ${r.status}`);
      const list = Array.isArray(r.data) ? r.data : r.data.alerts;
      return list.filter((a) => a.kind === "sun_aspect_may_leave_band" && a.satellite === "SCD1");
    };
    await edit("SCD2", { active: false });
    await nightly(false);
    assert.deepEqual(await bandExitAlerts(), [], "none inside SCD1's own band");
    const run = await apiCall(server.base, "GET", "/satellites/SCD1/predictions?mode=daily_update");
    assert.ok(run.ok, `GET predictions → ${run.status}`);
    forecast = run.data.rows.filter((r) => r.date > LAST_RECORD).sort((x, y) => (x.date < y.date ? -1 : 1));
    assert.equal(forecast.length, 7, "a 7-day forecast");
    for (const r of forecast) assert.ok(r.sun_aspect_sigma_deg > 0, `σ of θ' on ${r.date}`);
    await edit("SCD1", { sun_aspect_min_deg: forecast[3].sun_aspect_deg });
    await nightly(true);
    const alerts = await bandExitAlerts();
    assert.equal(alerts.length, 1, JSON.stringify(alerts));
    alert = alerts[0];
    browser = await launchBrowser();
    page = await browser.context.newPage();
  });

  after(async () => {
    if (browser) await browser.close();
    if (server) await server.stop();
  });

  test("the API reports the first forecast day above 5 % and its probability", async () => {
    assert.ok(alert.value > BAND_EXIT_PROBABILITY_LIMIT && alert.value <= 1, `p = ${alert.value}`);
    // The edge is the fourth day's θ': that day's probability is about one half, so the
    // first day above 5 % is a forecast day no later than the fourth.
    assert.ok(alert.first_date > LAST_RECORD && alert.first_date <= forecast[3].date, `a forecast day: ${alert.first_date}`);
    assert.ok(alert.message.includes(`band on ${alert.first_date} with probability ${alert.value.toFixed(2)}`), alert.message);
    assert.match(alert.message, /^SCD1: θ' may leave its /);
    // The day's stored forecast row carries that probability, and no earlier day exceeds 5 %.
    const run = await apiCall(server.base, "GET", "/satellites/SCD1/predictions?mode=daily_update");
    const rows = run.data.rows.filter((r) => r.date > LAST_RECORD);
    const row = rows.find((r) => r.date === alert.first_date);
    assert.ok(row, `a row on ${alert.first_date}`);
    assert.equal(row.sun_aspect_out_of_band_probability, alert.value);
    for (const r of rows.filter((r) => r.date < alert.first_date)) {
      assert.ok(r.sun_aspect_out_of_band_probability <= BAND_EXIT_PROBABILITY_LIMIT, `${r.date}: ${r.sun_aspect_out_of_band_probability}`);
    }
  });

  test("the overview shows the alert: its text, day and probability as the API reports", async () => {
    await page.goto(`${server.base}/`);
    await page.waitForSelector("#alerts-body table tbody tr");
    const rows = page.locator("#alerts-body tbody tr", { hasText: "sun aspect may leave band" });
    assert.equal(await rows.count(), 1, "one band-exit alert row");
    const text = (await rows.first().innerText()).replace(/\s+/g, " ");
    assert.match(text, /^SCD1 /, text);
    assert.ok(text.includes(`sun aspect may leave band · ${alert.first_date}`), text);
    assert.ok(text.includes(`probability ${alert.value.toFixed(2)}`), text);
    assert.ok(text.includes(alert.message.replace(/\s+/g, " ")), `${text}\nvs ${alert.message}`);
    await screenshot(page, "overview-band-exit-alert");
  });

  test("the satellite page lists the filter's estimates of m_z and P with their standard errors", async () => {
    const run = await apiCall(server.base, "GET", "/satellites/SCD1/predictions?mode=daily_update");
    assert.equal(run.data.model, "filter");
    const fits = run.data.metadata.parameter_estimates;
    assert.ok(Array.isArray(fits) && fits.length > 0, JSON.stringify(run.data.metadata).slice(0, 400));
    await page.goto(`${server.base}/satellite.html?name=SCD1`);
    await page.waitForSelector("#est-table");
    assert.equal(await page.locator("#est-table tbody tr").count(), Math.min(fits.length, 40));
    const latest = await page.innerText("#est-latest");
    assert.ok(latest.includes(`for ${fits[fits.length - 1].cutoff}, the filter's state after`), latest);
    assert.match(latest, /m_z = -?\d[\d.e+-]* ± [\d.e+-]+ A·m²/);
    assert.match(latest, /P = -?\d[\d.e+-]* ± [\d.e+-]+ m⁴\/Ω/);
    assert.match(latest, /N_x \(unmodelled\) = /);
    await screenshot(page, "satellite-SCD1-filter-estimates");
  });
});
