// Browser test of the satellite page's evaluation table (GET /satellites/{name}/evaluation),
// against the real `spinaxis serve` with a temporary database and Debian's Chromium.
//
// Run with tests/browser/run.sh (builds the binary, installs what is missing).

"use strict";

const { describe, before, after, test } = require("node:test");
const assert = require("node:assert/strict");
const { startServer, apiCall, launchBrowser, screenshot } = require("../lib/harness");

/** Displayed figures are rounded to 4 decimals. */
const SHOWN_TOL = 5e-5;

describe("evaluation table in Chromium against spinaxis serve", () => {
  let server;
  let browser;
  let page;

  before(async () => {
    server = await startServer();
    browser = await launchBrowser();
    page = await browser.context.newPage();
  });

  after(async () => {
    if (browser) await browser.close();
    if (server) await server.stop();
  });

  test("SCD1 evaluation of seed001 (no update) shows θ̄ and |ΔW| per model as the API reports them", async () => {
    const api = await apiCall(server.base, "GET", "/satellites/SCD1/evaluation?model=seed001&mode=no_update");
    assert.ok(api.ok, `GET evaluation → ${api.status} ${JSON.stringify(api.data)}`);

    await page.goto(`${server.base}/satellite.html?name=SCD1`);
    await page.waitForSelector("#eval-controls:not([hidden])");
    await page.selectOption("#eval-model", "seed001");
    await page.selectOption("#eval-mode", "no_update");
    await page.click("#eval-form button[type=submit]");
    await page.waitForSelector("#evaluation-table tbody tr", { timeout: 120000 });

    const names = await page.locator("#evaluation-table tbody tr").evaluateAll((rows) => rows.map((r) => r.dataset.model));
    assert.equal(names[0], "seed001", "the model asked for comes first");
    assert.deepEqual([...names].sort(), Object.keys(api.data.models).sort(), "one row per model compared");
    for (const m of ["persistence", "trend"]) assert.ok(names.includes(m), `${m} beside it`);
    for (const m of names) {
      const row = page.locator(`#evaluation-table tbody tr[data-model="${m}"]`);
      const theta = Number(await row.locator("[data-field=theta]").innerText());
      const dw = Number(await row.locator("[data-field=dw]").innerText());
      assert.ok(Math.abs(theta - api.data.models[m].mean_pointing_error_deg) <= SHOWN_TOL, `${m} θ̄ ${theta}`);
      assert.ok(Math.abs(dw - api.data.models[m].mean_abs_d_w_rpm) <= SHOWN_TOL, `${m} |ΔW| ${dw}`);
    }
    await screenshot(page, "evaluation");
  });

  test("SCD1 forecast evaluation over a chosen span and horizon shows every model by lead day as the API reports them", async () => {
    const FROM = "1993-08-01";
    const TO = "1993-08-20";
    const HORIZON = 3;
    const api = await apiCall(server.base, "GET", `/satellites/SCD1/evaluation?model=seed001&mode=forecast&from=${FROM}&to=${TO}&horizon_days=${HORIZON}`);
    assert.ok(api.ok, `GET evaluation → ${api.status} ${JSON.stringify(api.data)}`);

    await page.goto(`${server.base}/satellite.html?name=SCD1`);
    await page.waitForSelector("#eval-controls:not([hidden])");
    // The horizon is the forecast mode's only, with the API's bounds.
    await page.selectOption("#eval-mode", "no_update");
    assert.equal(await page.locator("#eval-horizon").isDisabled(), true, "no horizon outside forecast mode");
    await page.selectOption("#eval-mode", "forecast");
    assert.equal(await page.locator("#eval-horizon").isDisabled(), false);
    assert.equal(await page.locator("#eval-horizon").getAttribute("max"), "366", "the document's maximum");
    await page.selectOption("#eval-model", "seed001");
    await page.fill("#eval-from", FROM);
    await page.fill("#eval-to", TO);
    await page.fill("#eval-horizon", String(HORIZON));
    await page.click("#eval-form button[type=submit]");
    await page.waitForSelector("#evaluation-leads-table tbody tr", { timeout: 120000 });

    assert.match(await page.innerText("#eval-msg"), new RegExp(`${api.data.from} … ${api.data.to}`));
    const leads = await page.locator("#evaluation-leads-table tbody tr").evaluateAll((rows) => rows.map((r) => Number(r.dataset.lead)));
    assert.deepEqual(leads, [1, 2, 3], "one row per lead up to the horizon");
    for (const m of Object.keys(api.data.models)) {
      for (const l of api.data.models[m].by_lead_day) {
        const cell = page.locator(`#evaluation-leads-table tr[data-lead="${l.lead_days}"] td[data-model="${m}"][data-field=theta]`);
        const shown = Number(await cell.innerText());
        assert.ok(Math.abs(shown - l.pointing_error_deg) <= SHOWN_TOL, `${m} lead ${l.lead_days} θ̄ ${shown} vs ${l.pointing_error_deg}`);
      }
    }
    // the lowest θ̄ of each lead is marked
    for (const lead of leads) {
      const values = Object.values(api.data.models).map((e) => e.by_lead_day.find((l) => l.lead_days === lead).pointing_error_deg);
      const best = await page.locator(`#evaluation-leads-table tr[data-lead="${lead}"] td.best`).innerText();
      assert.ok(Math.abs(Number(best) - Math.min(...values)) <= SHOWN_TOL, `lead ${lead}: ${best}`);
    }
    await screenshot(page, "evaluation-by-lead");
  });

  test("a forecast one model cannot make is listed as left out of every model's scores, as the API reports it", async () => {
    // SCD2's 9 Feb spin rate 20 rpm low: trend's forecast from it runs W down through zero.
    const rec = await apiCall(server.base, "GET", "/satellites/SCD2/records?from=2002-02-09&to=2002-02-09");
    assert.ok(rec.ok && rec.data.length === 1, `GET records → ${rec.status} ${JSON.stringify(rec.data)}`);
    const low = { ...rec.data[0], w_rpm: rec.data[0].w_rpm - 20 };
    const put = await apiCall(server.base, "POST", "/satellites/SCD2/records?on_conflict=replace", { token: server.token, body: [low] });
    assert.ok(put.ok, `POST records → ${put.status} ${JSON.stringify(put.data)}`);
    const q = "model=seed001&mode=forecast&from=2002-02-01&to=2002-02-11&horizon_days=7";
    const api = await apiCall(server.base, "GET", `/satellites/SCD2/evaluation?${q}`);
    assert.ok(api.ok, `GET evaluation → ${api.status} ${JSON.stringify(api.data)}`);
    assert.equal(api.data.left_out.length, 1, JSON.stringify(api.data.left_out));
    const l = api.data.left_out[0];
    assert.deepEqual([l.model, l.start, l.first_day, l.days], ["trend", "2002-02-09", "2002-02-10", 2]);

    await page.goto(`${server.base}/satellite.html?name=SCD2`);
    await page.waitForSelector("#eval-controls:not([hidden])");
    await page.selectOption("#eval-model", "seed001");
    await page.selectOption("#eval-mode", "forecast");
    await page.fill("#eval-from", "2002-02-01");
    await page.fill("#eval-to", "2002-02-11");
    await page.fill("#eval-horizon", "7");
    await page.click("#eval-form button[type=submit]");
    await page.waitForSelector("#evaluation-left-out li", { timeout: 120000 });
    const items = await page.locator("#evaluation-left-out li").allInnerTexts();
    assert.deepEqual(items, [`trend from 2002-02-09: 2 days from 2002-02-10: ${l.reason}`]);
    assert.match(l.reason, /stopped spinning/);
    await screenshot(page, "evaluation-left-out");
  });

  test("a token the server refuses is shown as refused, and the evaluation (an open read) still runs", async () => {
    await page.goto(`${server.base}/satellite.html?name=SCD1`);
    await page.evaluate(() => sessionStorage.setItem("spinaxis.token", "revoked-or-mistyped-token-0123456789"));
    await page.reload();
    await page.waitForSelector("#eval-controls:not([hidden])");
    assert.equal(await page.innerText("#token-status"), "token set");
    await page.selectOption("#eval-model", "seed001");
    await page.selectOption("#eval-mode", "no_update");
    await page.click("#eval-form button[type=submit]");
    await page.waitForSelector("#evaluation-table tbody tr", { timeout: 120000 });
    assert.equal(await page.innerText("#token-status"), "token refused");
    assert.match(await page.getAttribute("#token-status", "title"), /token/);
    // A new token clears the refusal.
    await page.evaluate(() => document.getElementById("token-button").click());
    await page.fill("#token-input", server.token);
    await page.press("#token-input", "Enter");
    assert.equal(await page.innerText("#token-status"), "token set");
    await page.evaluate(() => sessionStorage.removeItem("spinaxis.token"));
  });
});
