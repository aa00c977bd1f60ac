// Browser tests for the dashboard, against the real `spinaxis serve` with a
// temporary database and Debian's Chromium driven by playwright-core.
//
// Run with tests/browser/run.sh (builds the binary, installs what is missing).

"use strict";

const { describe, before, after, test } = require("node:test");
const assert = require("node:assert/strict");
const { startServer, apiCall, launchBrowser, screenshot, ownSatellite } = require("../lib/harness");

const SCD1_FIRST = "1993-07-24";
const SCD1_LAST = "1993-09-01";
const CHART_KEYS = ["alpha", "delta", "w", "sun_aspect", "pointing_error"];

/** Every calendar day from `a` to `b` inclusive, as YYYY-MM-DD. */
function daysBetween(a, b) {
  const out = [];
  for (let t = Date.parse(`${a}T00:00:00Z`); t <= Date.parse(`${b}T00:00:00Z`); t += 86400e3) out.push(new Date(t).toISOString().slice(0, 10));
  return out;
}

function list(data, key) {
  if (Array.isArray(data)) return data;
  if (data && Array.isArray(data[key])) return data[key];
  if (data && Array.isArray(data.items)) return data.items;
  return [];
}

function predictionRows(data) {
  const run = data && data.run ? data.run : data;
  return list(data && data.rows ? data : run, "rows")
    .map((r) => ({ ...r, date: String(r.date).slice(0, 10) }))
    .sort((a, b) => (a.date < b.date ? -1 : 1));
}

describe("dashboard in Chromium against spinaxis serve", () => {
  let server;
  let browser;
  let page;

  before(async () => {
    server = await startServer();
    // Store one run of each mode for SCD1 (and a daily-update run for SCD2) through the
    // API, as an operator would; the dashboard only reads them.
    for (const [sat, mode, from, to] of [
      ["SCD1", "daily_update", SCD1_FIRST, SCD1_LAST],
      ["SCD1", "no_update", SCD1_FIRST, SCD1_LAST],
      ["SCD2", "daily_update", "2002-02-01", "2002-03-12"],
    ]) {
      const r = await apiCall(server.base, "POST", `/satellites/${sat}/predictions`, { token: server.token, body: { mode, from, to, horizon_days: 7 } });
      assert.ok(r.ok, `POST ${sat} ${mode} prediction → ${r.status} ${JSON.stringify(r.data)}`);
    }
    browser = await launchBrowser();
    page = await browser.context.newPage();
  });

  after(async () => {
    if (browser) await browser.close();
    if (server) await server.stop();
  });

  test("overview lists SCD1 and SCD2 with their latest record", async () => {
    await page.goto(`${server.base}/`);
    await page.waitForSelector("body[data-ready=true]");
    for (const name of ["SCD1", "SCD2"]) {
      const card = page.locator(`article.card[data-satellite="${name}"]`);
      await card.waitFor();
      assert.match(await card.locator("h2").innerText(), new RegExp(`^${name}$`));
    }
    assert.equal(await page.locator('article.card[data-satellite="SCD1"] [data-field=latest-record]').innerText(), SCD1_LAST);
    await screenshot(page, "overview");
  });

  test("SCD1 page draws every chart with one point per record day 1993-07-24 … 1993-09-01", async () => {
    const records = list((await apiCall(server.base, "GET", "/satellites/SCD1/records")).data, "records").map((r) => String(r.date).slice(0, 10));
    const expected = daysBetween(SCD1_FIRST, SCD1_LAST);
    assert.deepEqual([...records].sort(), expected, "bundled SCD1 records are one per day");

    await page.goto(`${server.base}/satellite.html?name=SCD1&mode=daily_update`);
    await page.waitForSelector("#charts[data-mode=daily_update] figure.chart canvas");
    const charts = await page.evaluate(() =>
      window.spinaxis.state.charts.map((u) => ({
        key: u.spinaxisKey,
        kinds: u.spinaxisKinds,
        xs: u.data[0].map((ts) => new Date(ts * 1000).toISOString().slice(0, 10)),
        series: u.data.slice(1).map((s) => Array.from(s, (v) => (v === null || v === undefined ? null : v))),
        canvas: [u.ctx.canvas.width, u.ctx.canvas.height],
      })),
    );
    assert.deepEqual(
      charts.map((c) => c.key),
      CHART_KEYS,
    );
    for (const c of charts) {
      assert.ok(c.canvas[0] > 200 && c.canvas[1] > 100, `${c.key} canvas is drawn (${c.canvas})`);
      // x is strictly increasing daily dates; every record day appears exactly once.
      for (const day of expected) assert.equal(c.xs.filter((x) => x === day).length, 1, `${c.key}: ${day} once on x`);
      if (c.key === "pointing_error") {
        // θ compares a prediction with that day's record; the first record is the
        // starting point of the run and has no prediction row (engine convention).
        const theta = c.series[c.kinds.indexOf("pred")];
        const days = c.xs.filter((_, i) => theta[i] !== null);
        for (const day of expected.slice(1)) assert.ok(days.includes(day), `θ plotted on ${day}`);
      } else {
        const rec = c.series[c.kinds.indexOf("rec")];
        const recDays = c.xs.filter((_, i) => rec[i] !== null);
        assert.deepEqual(recDays, expected, `${c.key}: recorded points are exactly the record days`);
        assert.ok(c.kinds.includes("pred"), `${c.key} has a predicted series`);
      }
    }
    // The figure's own summary agrees (what a screen reader / later check sees).
    assert.equal(await page.getAttribute('figure[data-chart="alpha"]', "data-rec-points"), "40");
    // Table: one row per day of the run, sortable, CSV download with the same rows.
    const rows = await page.locator("#daily-table tbody tr").count();
    assert.ok(rows >= expected.length, `table has ≥ ${expected.length} rows (${rows})`);
    await page.click('#daily-table button[data-sort="pointing_error_deg"]');
    assert.equal(await page.getAttribute('#daily-table th:has(button[data-sort="pointing_error_deg"])', "aria-sort"), "ascending");
    const [download] = await Promise.all([page.waitForEvent("download"), page.click("#csv-download")]);
    const csv = await new Promise((resolve, reject) => {
      download.createReadStream().then((s) => {
        let acc = "";
        s.on("data", (d) => (acc += d));
        s.on("end", () => resolve(acc));
        s.on("error", reject);
      }, reject);
    });
    const lines = csv.trim().split("\n");
    assert.match(lines[0], /^date,rec_alpha_deg,alpha_deg,/);
    assert.equal(lines.length - 1, rows, "CSV has one line per table row");
    await page.$eval("#table-wrap", (e) => (e.scrollLeft = 0)); // the click scrolled it
    await screenshot(page, "satellite-SCD1-daily_update");
  });

  test("switching the mode (keyboard) plots the other run's series", async () => {
    const api = {};
    for (const mode of ["daily_update", "no_update"]) {
      api[mode] = predictionRows((await apiCall(server.base, "GET", `/satellites/SCD1/predictions?mode=${mode}`)).data);
      assert.ok(api[mode].length >= 40, `${mode} run has rows`);
    }
    const plotted = () =>
      page.evaluate(() => {
        const u = window.spinaxis.state.charts.find((c) => c.spinaxisKey === "alpha");
        const xs = u.data[0].map((ts) => new Date(ts * 1000).toISOString().slice(0, 10));
        const pred = u.data[1 + u.spinaxisKinds.indexOf("pred")];
        const fc = u.data[1 + u.spinaxisKinds.indexOf("fc")];
        return xs.map((d, i) => [d, pred[i] ?? fc[i] ?? null]).filter(([, v]) => v !== null);
      });
    const before = await plotted();
    const asMap = (rows) => new Map(rows.map((r) => [r.date, r.alpha_deg]));
    const want = (mode) => asMap(api[mode]);
    for (const [d, v] of before) assert.ok(Math.abs(v - want("daily_update").get(d)) < 1e-9, `daily_update α on ${d}`);

    // Keyboard: focus the selected radio and press → to choose "No update".
    await page.focus('input[name=mode][value="daily_update"]');
    await page.keyboard.press("ArrowRight");
    await page.waitForSelector("#charts[data-mode=no_update]");
    const afterSwitch = await plotted();
    assert.equal(afterSwitch.length, api.no_update.length, "every no-update row is plotted");
    for (const [d, v] of afterSwitch) assert.ok(Math.abs(v - want("no_update").get(d)) < 1e-9, `no_update α on ${d}`);
    const differs = afterSwitch.some(([d, v]) => Math.abs(v - (new Map(before).get(d) ?? v)) > 1e-9);
    assert.ok(differs, "the plotted predicted α changed with the mode");
    assert.notEqual(
      await page.getAttribute('figure[data-chart="alpha"]', "data-pred-digest"),
      null,
    );
    await page.hover('figure[data-chart="pointing_error"] .u-over');
    assert.match(await page.innerText("#hover-info"), /°/);
    await screenshot(page, "satellite-SCD1-no_update");
  });

  test("SCD2 page renders with manoeuvre days marked", async () => {
    await page.goto(`${server.base}/satellite.html?name=SCD2`);
    await page.waitForSelector("#charts[data-mode=daily_update] figure.chart canvas");
    const n = await page.evaluate(() => window.spinaxis.state.merged.filter((d) => d.manoeuvre).length);
    assert.ok(n >= 1, `SCD2 has manoeuvre days (${n})`);
    await screenshot(page, "satellite-SCD2-daily_update");
  });

  test("a record corrected or deleted after a run: the table keeps the run's record beside its differences and flags the day", async () => {
    const day = "2002-02-20";
    const deletedDay = "2002-02-22";
    const got = await apiCall(server.base, "GET", `/satellites/SCD2/records?from=${day}&to=${deletedDay}`);
    assert.ok(got.ok && got.data.length === 3, `GET records → ${got.status} ${JSON.stringify(got.data)}`);
    const original = got.data[0];
    const deleted = got.data[2];
    const corrected = { ...original, alpha_deg: (original.alpha_deg + 1.0) % 360 };
    const put = (r) => apiCall(server.base, "POST", "/satellites/SCD2/records?on_conflict=replace", { token: server.token, body: [r] });
    const replaced = await put(corrected);
    assert.ok(replaced.ok, `POST records → ${replaced.status} ${JSON.stringify(replaced.data)}`);
    const removed = await apiCall(server.base, "DELETE", `/satellites/SCD2/records/${deletedDay}`, { token: server.token });
    assert.ok(removed.ok, `DELETE record → ${removed.status} ${JSON.stringify(removed.data)}`);
    try {
      await page.goto(`${server.base}/satellite.html?name=SCD2&mode=daily_update`);
      await page.waitForSelector("#charts[data-mode=daily_update] figure.chart canvas");
      const d = await page.evaluate((date) => window.spinaxis.state.merged.find((m) => m.date === date), day);
      assert.ok(d, `${day} in the table`);
      assert.ok(Math.abs(d.rec_alpha_deg - original.alpha_deg) < 1e-9, `the run's record shown: ${d.rec_alpha_deg} vs ${original.alpha_deg}`);
      const wrapped = (x) => ((((x + 180) % 360) + 360) % 360) - 180;
      assert.ok(Math.abs(wrapped(d.alpha_deg - d.rec_alpha_deg) - d.d_alpha_deg) < 1e-6, `Δα = α pred − α rec on the row: ${JSON.stringify(d)}`);
      assert.ok(d.flags.includes("record_changed_since_run"), JSON.stringify(d.flags));
      const others = await page.evaluate(() => window.spinaxis.state.merged.filter((m) => m.flags.includes("record_changed_since_run")).map((m) => m.date));
      assert.deepEqual(others, [day, deletedDay], "only the changed days are flagged");
    } finally {
      const back = await put(original);
      assert.ok(back.ok, `POST records → ${back.status} ${JSON.stringify(back.data)}`);
      const restored = await apiCall(server.base, "POST", "/satellites/SCD2/records", { token: server.token, body: [deleted] });
      assert.ok(restored.ok, `POST records → ${restored.status} ${JSON.stringify(restored.data)}`);
    }
  });

  test("uploading a CSV with a bad row shows that row's error and stores nothing", async () => {
    const count = async () => list((await apiCall(server.base, "GET", "/satellites/SCD1/records")).data, "records").length;
    const before = await count();
    const csv = [
      "date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg,attitude_manoeuvre",
      "1993-09-02,276.40,77.58,85.25,83.19,false",
      "1993-09-03,400.00,77.50,85.19,83.04,false",
      "1993-09-04,274.30,77.43,85.13,82.88,false",
    ].join("\n");

    await page.goto(`${server.base}/upload.html?name=SCD1`);
    await page.waitForSelector("body[data-ready=true]");
    await page.fill("#up-text", csv);
    await page.click("#up-check");
    await page.waitForSelector("#preview-table");
    assert.equal(await page.locator("#preview-table tbody tr").count(), 3);
    await page.click("#up-confirm");
    // No token yet: the dialog asks for it once; it is kept in sessionStorage only.
    await page.waitForSelector("#token-dialog[open]");
    await page.fill("#token-input", server.token);
    await page.press("#token-input", "Enter");
    const err = page.locator("[data-result=error]");
    await err.waitFor();
    const text = await err.innerText();
    assert.match(text, /alpha_deg/, `error names the field: ${text}`);
    // The row the API names is shown and highlighted in the preview.
    const badRow = await page.locator("ul.row-errors li").first().getAttribute("data-row");
    assert.ok(["2", "3"].includes(badRow), `the bad row is named (data row 2 / line 3): ${badRow}`);
    assert.match(text, new RegExp(`Row ${badRow}\\b`));
    assert.equal(await page.locator("#preview-table tr.row-error").count(), 1, "one row highlighted");
    assert.equal(await count(), before, "record count unchanged");
    const stored = await page.evaluate(() => ({ session: sessionStorage.getItem("spinaxis.token"), local: Object.keys(localStorage) }));
    assert.equal(stored.session, server.token);
    assert.deepEqual(stored.local, [], "nothing in localStorage");
    await screenshot(page, "upload-bad-row");
  });

  test("a good CSV chosen as a file is stored after confirmation", async () => {
    const count = async () => list((await apiCall(server.base, "GET", "/satellites/SCD1/records")).data, "records").length;
    const before = await count();
    const csv = "date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg,attitude_manoeuvre\n1993-09-02,276.40,77.58,85.25,83.19,false\n";
    await page.goto(`${server.base}/upload.html?name=SCD1`);
    await page.waitForSelector("body[data-ready=true]");
    await page.setInputFiles("#up-file", { name: "scd1-1993-09-02.csv", mimeType: "text/csv", buffer: Buffer.from(csv) });
    await page.waitForFunction(() => document.getElementById("up-text").value.includes("1993-09-02"));
    await page.click("#up-check");
    assert.equal(await page.locator("#preview-table tbody tr").count(), 1);
    assert.equal(await count(), before, "Check alone stores nothing");
    await page.click("#up-confirm"); // the token is already in sessionStorage: no dialog
    await page.locator("[data-result=ok]").waitFor();
    assert.equal(await count(), before + 1, "one record stored");
  });

  test("an operator starts a no-update run for SCD2 from its page", async () => {
    const runsBefore = list((await apiCall(server.base, "GET", "/satellites/SCD2/runs")).data, "runs");
    assert.ok(!runsBefore.some((r) => String(r.mode).replace("-", "_") === "no_update"), "no SCD2 no_update run yet");
    await page.goto(`${server.base}/satellite.html?name=SCD2&mode=no_update`);
    await page.waitForSelector("#charts[data-mode=no_update] figure.chart canvas");
    assert.match(await page.innerText("#run-info"), /No no update run stored yet/);
    assert.equal(await page.locator('figure[data-chart="alpha"]').getAttribute("data-pred-points"), "0");
    await page.click("#run-new summary");
    await page.fill('#run-form input[name="horizon_days"]', "5");
    const models = await page.locator('#run-form select[name="model"] option').evaluateAll((os) => os.map((o) => o.value));
    for (const m of ["combined", "seed001", "persistence"]) assert.ok(models.includes(m), `model ${m} is selectable`);
    await page.selectOption('#run-form select[name="model"]', "persistence");
    await submitRunForm();
    await page.waitForFunction(() => Number(document.querySelector('figure[data-chart="alpha"]').dataset.predPoints) > 0);
    const runsAfter = list((await apiCall(server.base, "GET", "/satellites/SCD2/runs")).data, "runs");
    const mine = runsAfter.filter((r) => String(r.mode).replace("-", "_") === "no_update");
    assert.equal(mine.length, 1, "one no_update run stored");
    assert.equal(mine[0].horizon_days, 5);
    assert.equal(mine[0].model, "persistence");
    assert.match(await page.innerText("#run-info"), new RegExp(`run ${mine[0].id}\\b.*no update`));
    await screenshot(page, "satellite-SCD2-no_update");
  });

  /** Submits the run form (answering the token dialog when it asks) and waits until the
   * page says the run is stored and shown. */
  async function submitRunForm() {
    await page.click('#run-form button[type="submit"]');
    if (await page.locator("#token-dialog[open]").count()) {
      await page.fill("#token-input", server.token);
      await page.press("#token-input", "Enter");
    }
    await page.waitForFunction(() => /^Run \d+ stored; shown below\.$/.test(document.getElementById("run-form-msg").textContent));
  }

  test("a run over an earlier range is shown once stored, though it is not the mode's latest run", async () => {
    await page.goto(`${server.base}/satellite.html?name=SCD2&mode=no_update`);
    await page.waitForSelector("#charts[data-mode=no_update] figure.chart canvas");
    const latestBefore = await page.getAttribute("#charts", "data-run-id");
    assert.ok(latestBefore, "a no-update run is shown");
    await page.click("#run-new summary");
    await page.fill('#run-form input[name="to"]', "2002-02-20");
    await page.fill('#run-form input[name="horizon_days"]', "2");
    await page.selectOption('#run-form select[name="model"]', "persistence");
    await submitRunForm();
    const id = (await page.innerText("#run-form-msg")).match(/^Run (\d+)/)[1];
    assert.notEqual(id, latestBefore);
    await page.waitForFunction((want) => document.getElementById("charts").dataset.runId === want, id);
    // The mode's latest run is still the one from the latest record: the page shows the
    // new run all the same, and says it predates the latest record.
    const latest = (await apiCall(server.base, "GET", "/satellites/SCD2/predictions?mode=no_update")).data;
    assert.equal(String(latest.id), latestBefore);
    const info = await page.innerText("#run-info");
    assert.match(info, new RegExp(`^Showing run ${id}: `));
    assert.match(info, /computed from the records up to 2002-02-20; later records are stored \(the latest 2002-03-12\)/);
    // Its two forecast days are forecast days, though records of them are stored since.
    const fcDays = await page.locator("#daily-table tbody tr.forecast td:first-child").allInnerTexts();
    assert.deepEqual(fcDays.map((t) => t.slice(0, 10)), ["2002-02-21", "2002-02-22"]);
    // The page's address names the run: a reload shows it again.
    assert.match(page.url(), new RegExp(`[?&]run=${id}(&|$)`));
    await page.reload();
    await page.waitForFunction((want) => document.getElementById("charts").dataset.runId === want, id);
    assert.match(await page.innerText("#run-info"), new RegExp(`^Showing run ${id}: `));
  });

  test("the run form's horizon accepts what the API accepts (the OpenAPI bounds), no more", async () => {
    const doc = (await apiCall(server.base, "GET", "/openapi.json")).data;
    const schema = doc.components.schemas.PredictionRequest.properties.horizon_days;
    assert.equal(schema.maximum, 366, "the API's longest horizon");
    await page.goto(`${server.base}/satellite.html?name=SCD1`);
    await page.waitForSelector("#charts figure.chart canvas");
    const input = page.locator('#run-form input[name="horizon_days"]');
    assert.equal(await input.getAttribute("max"), String(schema.maximum));
    assert.equal(await input.getAttribute("min"), String(schema.minimum));
    const valid = (v) => input.evaluate((i, x) => ((i.value = x), i.checkValidity()), v);
    assert.equal(await valid(String(schema.maximum)), true, "the longest horizon can be asked for");
    assert.equal(await valid(String(schema.maximum + 1)), false);
    assert.equal(await valid(String(schema.minimum)), true);
    assert.equal(await valid(String(schema.minimum - 1)), false);
  });

  test("after nightly jobs: overview shows the job and alerts, SCD1 shows accuracy by lead time", async () => {
    // The dashboard calls the jobs endpoints only when the OpenAPI document lists them.
    const doc = (await apiCall(server.base, "GET", "/openapi.json")).data;
    for (const p of ["/api/v1/jobs", "/api/v1/alerts", "/api/v1/satellites/{name}/accuracy"]) assert.ok(doc.paths[p], `openapi lists ${p}`);
    let job;
    for (const date of ["1993-08-25", "1993-09-01"]) {
      const r = await apiCall(server.base, "POST", "/jobs/nightly", { token: server.token, body: { date } });
      assert.ok(r.ok, `nightly ${date} → ${r.status} ${JSON.stringify(r.data)}`);
      job = r.data;
    }
    const alerts = list((await apiCall(server.base, "GET", "/alerts?active=true")).data, "alerts").filter((a) => a.satellite === "SCD1");
    // The overview's last nightly job is the newest night, as GET /jobs orders them (the
    // scheduler's catch-up of last night, when it ran, is newer than the nights replayed).
    const jobsNow = list((await apiCall(server.base, "GET", "/jobs")).data, "jobs");
    const newest = jobsNow[0];
    assert.ok(newest.for_date >= job.for_date, `GET /jobs lists the newest night first (${newest.for_date})`);
    await page.goto(`${server.base}/`);
    await page.waitForSelector("body[data-ready=true]");
    assert.equal(await page.innerText("#nightly-body [data-field=job-status]"), newest.status);
    assert.match(await page.innerText("#nightly-body"), new RegExp(newest.for_date));
    const shown = await page.locator('article.card[data-satellite="SCD1"] .alert-list li').count();
    assert.equal(shown, Math.min(alerts.length, 4), "SCD1's active alerts are listed on its card");
    assert.equal(await page.locator("#alerts-body tbody tr").count(), list((await apiCall(server.base, "GET", "/alerts?active=true")).data, "alerts").length);
    await screenshot(page, "overview-after-nightly");

    const acc = (await apiCall(server.base, "GET", "/satellites/SCD1/accuracy")).data;
    const leads = list(acc, "by_lead_time");
    assert.ok(leads.length > 0, "the second job scored the first one's forecasts");
    await page.goto(`${server.base}/satellite.html?name=SCD1`);
    await page.waitForSelector("#accuracy-table");
    assert.equal(await page.locator("#accuracy-table tbody tr").count(), leads.length);
    // The nightly default model is combined: its daily-update run lists every fit, each
    // made on the records strictly before the day it predicts.
    assert.equal(job.summary.model, "combined");
    await page.waitForSelector("#est-table");
    const latestRun = list((await apiCall(server.base, "GET", "/satellites/SCD1/runs")).data, "runs")
      .filter((r) => String(r.mode).replace("-", "_") === "daily_update")
      .reduce((a, b) => (Number(b.id) > Number(a.id) ? b : a));
    const estimates = latestRun.metadata.parameter_estimates;
    assert.ok(estimates.length >= 20, `${estimates.length} fits`);
    assert.equal(await page.locator("#est-table tbody tr").count(), Math.min(estimates.length, 40));
    assert.match(await page.innerText("#est-latest"), /m_z = -0\.\d+ ± /);
    assert.match(await page.innerText("#est-latest"), new RegExp(`for ${estimates[estimates.length - 1].cutoff}`));
    await screenshot(page, "satellite-SCD1-after-nightly");

    // A night replayed for an earlier date is not the latest night.
    const replay = await apiCall(server.base, "POST", "/jobs/nightly", { token: server.token, body: { date: "1993-08-25", force: true } });
    assert.ok(replay.ok, `replay → ${replay.status} ${JSON.stringify(replay.data)}`);
    // A satellite the latest night did not run (created after it) is not shown as run.
    const created = await apiCall(server.base, "POST", "/satellites", { token: server.adminToken(), body: ownSatellite("LATE1") });
    assert.ok(created.ok, `create LATE1 → ${created.status} ${JSON.stringify(created.data)}`);
    try {
      await page.goto(`${server.base}/`);
      await page.waitForSelector("body[data-ready=true]");
      await page.waitForSelector('article.card[data-satellite="LATE1"] dl');
      assert.match(await page.innerText("#nightly-body"), new RegExp(newest.for_date), "the newest night, not the replay of an earlier one");
      const lateCard = await page.innerText('article.card[data-satellite="LATE1"]');
      assert.match(lateCard, new RegExp(`Last nightly\\s+not run by the latest nightly job \\(${newest.for_date}`), lateCard);
    } finally {
      assert.equal((await apiCall(server.base, "DELETE", "/satellites/LATE1", { token: server.adminToken() })).status, 204);
    }
  });

  test("the run history shows the newest page of runs and \"Older runs\" reads the rest, each run once", async () => {
    // More runs than one page of the dashboard's history (50): short persistence runs.
    const PAGE = 50;
    const have = list((await apiCall(server.base, "GET", "/satellites/SCD2/runs?limit=1000")).data, "runs").length;
    for (let k = have; k < PAGE + 3; k++) {
      const r = await apiCall(server.base, "POST", "/satellites/SCD2/predictions", { token: server.token, body: { mode: "daily_update", model: "persistence", from: "2002-03-10", to: "2002-03-12", horizon_days: 1 } });
      assert.ok(r.ok, `POST run ${k} → ${r.status} ${JSON.stringify(r.data)}`);
    }
    const all = list((await apiCall(server.base, "GET", "/satellites/SCD2/runs?limit=1000")).data, "runs").map((r) => String(r.id));
    assert.ok(all.length > PAGE, `${all.length} runs`);
    await page.goto(`${server.base}/satellite.html?name=SCD2`);
    await page.waitForSelector("#runs tbody tr");
    const shown = () => page.locator("#runs tbody tr").evaluateAll((rows) => rows.map((r) => r.dataset.run));
    assert.deepEqual(await shown(), all.slice(0, PAGE), "the newest page, newest first");
    await page.click("#older-runs");
    await page.waitForFunction((n) => document.querySelectorAll("#runs tbody tr").length === n, all.length);
    assert.deepEqual(await shown(), all, "every run once, newest first");
    assert.equal(await page.locator("#older-runs").count(), 0, "no button after the last page");
    await screenshot(page, "satellite-SCD2-older-runs");
  });

  test("no console errors and no request left loopback", async () => {
    const log = browser.browserLog;
    if (process.env.DEBUG_BROWSER_LOG) console.log(JSON.stringify({ console: log.console, external: log.external, n: log.requests.length }, null, 1));
    assert.deepEqual(log.external, [], "requests to anything but 127.0.0.1");
    assert.ok(log.requests.length > 10, "requests were observed");
    assert.deepEqual(log.pageErrors, [], "uncaught page errors");
    // The one expected browser message: Chromium logs "Failed to load resource" for the
    // deliberate 4xx answer to the bad upload. Anything else is a failure.
    const expected4xx = log.responses.filter((r) => r.method === "POST" && /\/api\/v1\/satellites\/SCD1\/records/.test(r.url) && r.status >= 400 && r.status < 500);
    const unexpected = log.console.filter(
      (m) => !(m.type === "error" && /^Failed to load resource: the server responded with a status of 4\d\d/.test(m.text) && expected4xx.some((r) => r.url === m.url)),
    );
    assert.deepEqual(unexpected, [], "console errors/warnings");
  });
});
