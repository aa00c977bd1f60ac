// Browser tests of the predicted uncertainty on the dashboard: a `filter` run shades the
// predicted 90 % region on the α, δ, W and θ' charts; a run of a model without
// uncertainty shades none. Against the real `spinaxis serve` (tests/browser/run.sh).

"use strict";

const { describe, before, after, test } = require("node:test");
const assert = require("node:assert/strict");
const { startServer, apiCall, launchBrowser, screenshot } = require("../lib/harness");

const BANDED = ["alpha", "delta", "w", "sun_aspect"];
// The table's columns of the uncertainty (models that give one).
const UNCERTAINTY_COLUMNS = ["90 % cone (°)", "σW (rpm)", "σθ' (°)", "P(θ' out)"];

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
    // The table gives the figures behind the shading, as the API does.
    const heads = await page.locator("#daily-table thead th").allInnerTexts();
    for (const h of UNCERTAINTY_COLUMNS) assert.ok(heads.includes(h), `column ${h} (${heads.join(" | ")})`);
    const last = rows[rows.length - 1];
    const cell = (label) =>
      page.evaluate(
        ([date, col]) => [...document.querySelectorAll("#daily-table tbody tr")].find((t) => t.cells[0].textContent.startsWith(date)).cells[col].textContent,
        [last.date, heads.indexOf(label)],
      );
    assert.equal(await cell("90 % cone (°)"), last.axis_cone_90_deg.toFixed(3));
    assert.equal(await cell("σW (rpm)"), last.w_sigma_rpm.toFixed(3));
    const p = last.sun_aspect_out_of_band_probability;
    assert.match(await cell("P(θ' out)"), p > 0 && p < 0.001 ? /^< 0\.1 %$/ : new RegExp(`^${(100 * p).toFixed(p < 0.1 ? 1 : 0).replace(".", "\\.")} %$`));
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
    const heads = await page.locator("#daily-table thead th").allInnerTexts();
    for (const h of UNCERTAINTY_COLUMNS) assert.ok(!heads.includes(h), `no column ${h} for a model without uncertainty`);
  });
});
