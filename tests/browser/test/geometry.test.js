// Browser tests of the satellite page's sky geometry (static/js/geometry.js): the right
// ascensions a cone of the axis covers, α drawn unwrapped across 0°/360°, and chart lines
// broken over days without records. Against the real `spinaxis serve`
// (tests/browser/run.sh).

"use strict";

const { describe, before, after, test } = require("node:test");
const assert = require("node:assert/strict");
const { startServer, apiCall, launchBrowser, screenshot, ownSatellite } = require("../lib/harness");

/** Agreement of the page's closed form with the sampled cap boundary (deg). */
const CONE_RA_TOL_DEG = 1e-3;

/**
 * Independent value: the largest |Δα| (deg) over points of the circle at angular distance
 * `r` from an axis at declination `delta` (and α 0), sampled every 0.01° of position angle.
 */
function sampledHalfWidthDeg(r, delta) {
  const rad = Math.PI / 180;
  const [sd, cd, sr, cr] = [Math.sin(delta * rad), Math.cos(delta * rad), Math.sin(r * rad), Math.cos(r * rad)];
  let best = 0;
  for (let k = 0; k < 36000; k++) {
    const p = (k / 100) * rad;
    // The point at distance r and position angle p from (α 0, δ): spherical trigonometry.
    const sinDec = sd * cr + cd * sr * Math.cos(p);
    const dAlpha = Math.atan2(Math.sin(p) * sr * cd, cr - sd * sinDec);
    best = Math.max(best, Math.abs(dAlpha / rad));
  }
  return best;
}

describe("sky geometry of the satellite page in Chromium against spinaxis serve", () => {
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

  // Independent value: the sampled boundary of the spherical cap (sampledHalfWidthDeg).
  test("val_cone_right_ascension_half_width_matches_the_sampled_cap_boundary", async () => {
    await page.goto(`${server.base}/satellite.html?name=SCD1`);
    const cases = [
      [0.5, 0],
      [10, 0],
      [10, 60],
      [5, 77.7],
      [12, -77.7],
      [30, 45],
    ];
    const got = await page.evaluate(async (cs) => {
      const g = await import("/js/geometry.js");
      return cs.map(([r, d]) => g.coneAlphaHalfWidthDeg(r, d));
    }, cases);
    cases.forEach(([r, d], i) => {
      const want = sampledHalfWidthDeg(r, d);
      assert.ok(Math.abs(got[i] - want) <= CONE_RA_TOL_DEG, `r ${r}°, δ ${d}°: ${got[i]} vs sampled ${want}`);
    });
    // A cap holding a pole covers every right ascension.
    const pole = await page.evaluate(async () => {
      const g = await import("/js/geometry.js");
      return [g.coneAlphaHalfWidthDeg(12.5, 77.7), g.coneAlphaHalfWidthDeg(40, -60)];
    });
    assert.deepEqual(pole, [null, null]);
  });

  test("an axis crossing 0°/360° is drawn as its small motion, and a gap in the records breaks the lines", async () => {
    const admin = server.adminToken();
    const created = await apiCall(server.base, "POST", "/satellites", { token: admin, body: ownSatellite("WRAP1") });
    assert.ok(created.ok, `create WRAP1 → ${created.status} ${JSON.stringify(created.data)}`);
    // Seven records over nine days (none on 03-05 and 03-06), α from 358.0° through 0° to 2.8°.
    const alphas = { "2002-03-01": 358.0, "2002-03-02": 358.6, "2002-03-03": 359.2, "2002-03-04": 359.8, "2002-03-07": 1.6, "2002-03-08": 2.2, "2002-03-09": 2.8 };
    const csv = ["date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg,attitude_manoeuvre", ...Object.entries(alphas).map(([d, a]) => `${d},${a},-5.0,34.5,90.0,false`)].join("\n");
    const imported = await apiCall(server.base, "POST", "/satellites/WRAP1/records", { token: server.token, body: csv });
    assert.ok(imported.ok, `import → ${imported.status} ${JSON.stringify(imported.data)}`);
    const body = { mode: "daily_update", model: "persistence", horizon_days: 2 };
    const run = await apiCall(server.base, "POST", "/satellites/WRAP1/predictions", { token: server.token, body });
    assert.ok(run.ok, `run → ${run.status} ${JSON.stringify(run.data)}`);

    await page.goto(`${server.base}/satellite.html?name=WRAP1&mode=daily_update`);
    await page.waitForSelector('#charts[data-mode=daily_update] figure[data-chart="alpha"] canvas');
    const alpha = page.locator('figure[data-chart="alpha"]');
    // 4.8° of motion (the predicted days repeat the recorded α), not 357° of a jump.
    const span = Number(await alpha.getAttribute("data-value-span"));
    assert.ok(Math.abs(span - 4.8) < 1e-9, `α spans ${span}°`);
    assert.match(await alpha.locator("figcaption").innerText(), /unwrapped across 0°\/360°/);
    // Nine record days (the two missing ones empty) and two forecast days.
    assert.equal(await alpha.getAttribute("data-days"), "11");
    assert.equal(await alpha.getAttribute("data-rec-points"), "7");
    // The table keeps the α the records and the run give.
    const shownAlpha = await page.locator("#daily-table tbody tr td:nth-child(2)").allInnerTexts();
    assert.deepEqual(shownAlpha.slice(0, 7), ["358.000", "358.600", "359.200", "359.800", "1.600", "2.200", "2.800"]);
    await screenshot(page, "satellite-WRAP1-alpha-unwrapped");
    assert.equal((await apiCall(server.base, "DELETE", "/satellites/WRAP1?cascade=true", { token: admin })).status, 204);
  });
});
