// Browser tests of the predicted uncertainty on the dashboard: a `filter` run shades the
// predicted 90 % region on the α, δ, W and θ' charts; a run of a model without
// uncertainty shades none. Against the real `spinaxis serve` (tests/browser/run.sh).

"use strict";

const { describe, before, after, test } = require("node:test");
const assert = require("node:assert/strict");
const { startServer, apiCall, launchBrowser, screenshot } = require("../lib/harness");

const BANDED = ["alpha", "delta", "w", "sun_aspect"];

describe("uncertainty bands in Chromium against spinaxis serve", () => {
  let server;
  let browser;
  let page;

  before(async () => {
    server = await startServer();
    // A short SCD2 span keeps the filter's hyperparameter selection small.
    for (const [mode, model] of [
      ["daily_update", "filter"],
      ["no_update", "persistence"],
    ]) {
      const body = { mode, model, from: "2002-02-01", to: "2002-02-06", horizon_days: 3 };
      const r = await apiCall(server.base, "POST", "/satellites/SCD2/predictions", { token: server.token, body });
      assert.ok(r.ok, `POST SCD2 ${mode} ${model} → ${r.status} ${JSON.stringify(r.data)}`);
    }
    browser = await launchBrowser();
    page = await browser.context.newPage();
  });

  after(async () => {
    if (browser) await browser.close();
    if (server) await server.stop();
  });

  test("a filter run carries the uncertainty fields and shades the α, δ, W, θ' charts", async () => {
    const r = await apiCall(server.base, "GET", "/satellites/SCD2/predictions?mode=daily_update");
    const rows = r.data.rows;
    assert.ok(rows.length === 8, `5 record rows + 3 forecast rows (${rows.length})`);
    for (const row of rows) {
      assert.ok(row.axis_cone_90_deg > 0, `cone on ${row.date}`);
      assert.ok(row.w_sigma_rpm > 0 && row.sun_aspect_sigma_deg > 0, `σ on ${row.date}`);
      assert.ok(row.sun_aspect_out_of_band_probability >= 0 && row.sun_aspect_out_of_band_probability <= 1);
    }
    await page.goto(`${server.base}/satellite.html?name=SCD2&mode=daily_update`);
    await page.waitForSelector("#charts[data-mode=daily_update] figure.chart canvas");
    for (const key of BANDED) {
      assert.equal(await page.getAttribute(`figure[data-chart="${key}"]`, "data-uncertainty-days"), String(rows.length), `${key} shaded on every row`);
      assert.match(await page.locator(`figure[data-chart="${key}"] figcaption`).innerText(), /90 % region shaded/);
    }
    assert.equal(await page.getAttribute('figure[data-chart="pointing_error"]', "data-uncertainty-days"), "0");
    await screenshot(page, "satellite-SCD2-filter-uncertainty");
  });

  test("a run without uncertainty shades no chart", async () => {
    const r = await apiCall(server.base, "GET", "/satellites/SCD2/predictions?mode=no_update");
    assert.ok(r.data.rows.length > 0);
    for (const row of r.data.rows) assert.equal(row.axis_cone_90_deg, null, `persistence gives no cone (${row.date})`);
    await page.goto(`${server.base}/satellite.html?name=SCD2&mode=no_update`);
    await page.waitForSelector("#charts[data-mode=no_update] figure.chart canvas");
    for (const key of [...BANDED, "pointing_error"]) {
      assert.equal(await page.getAttribute(`figure[data-chart="${key}"]`, "data-uncertainty-days"), "0", `${key} not shaded`);
      assert.doesNotMatch(await page.locator(`figure[data-chart="${key}"] figcaption`).innerText(), /90 % region/);
    }
  });
});
