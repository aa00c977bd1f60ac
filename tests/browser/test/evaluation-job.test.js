// Browser test: an evaluation the server answers with a job (202) is followed on the
// satellite page (progress, Cancel) and its report, read from the job's result, fills the
// same table as a report answered at once.
//
// The server waits 0 ms for a long computation before answering 202
// (SPINAXIS_SYNC_WAIT_MS=0, `serve --sync-wait-ms`), so every evaluation is a job.

"use strict";

const { describe, before, after, test } = require("node:test");
const assert = require("node:assert/strict");
const { startServer, apiCall, launchBrowser, screenshot } = require("../lib/harness");

/** Displayed figures are rounded to 4 decimals. */
const SHOWN_TOL = 5e-5;

/** The report of an evaluation answered with a job, read from node: the job polled
 * until it ends, then its result. */
async function evaluationReport(base, query) {
  const first = await apiCall(base, "GET", `/satellites/SCD1/evaluation?${query}`);
  assert.equal(first.status, 202, `GET evaluation → ${first.status} ${JSON.stringify(first.data).slice(0, 300)}`);
  const id = first.data.id;
  for (;;) {
    const j = await apiCall(base, "GET", `/jobs/${id}`);
    assert.ok(j.ok, `GET /jobs/${id} → ${j.status}`);
    if (["succeeded", "failed", "cancelled"].includes(j.data.state)) {
      assert.equal(j.data.state, "succeeded", JSON.stringify(j.data.error));
      break;
    }
    await new Promise((r) => setTimeout(r, 200));
  }
  const result = await apiCall(base, "GET", `/jobs/${id}/result`);
  assert.ok(result.ok, `GET /jobs/${id}/result → ${result.status}`);
  return result.data;
}

describe("evaluation answered with a job on the satellite page", () => {
  let server;
  let browser;
  let page;

  before(async () => {
    server = await startServer({ env: { SPINAXIS_SYNC_WAIT_MS: "0" } });
    browser = await launchBrowser();
    page = await browser.context.newPage();
  });

  after(async () => {
    if (browser) await browser.close();
    if (server) await server.stop();
  });

  async function evaluate(model, mode) {
    await page.goto(`${server.base}/satellite.html?name=SCD1`);
    await page.waitForSelector("#eval-controls:not([hidden])");
    await page.selectOption("#eval-model", model);
    await page.selectOption("#eval-mode", mode);
    await page.click("#eval-form button[type=submit]");
  }

  test("the report of a combined (daily update) evaluation job fills the table as the API reports it", async () => {
    // `combined` takes seconds: answered 202 however fast the machine (a seed001
    // evaluation may end within the first look at it).
    const report = await evaluationReport(server.base, "model=combined&mode=daily_update");

    await evaluate("combined", "daily_update");
    await page.waitForSelector("#eval-job .job-panel progress");
    await page.waitForFunction(() => !/^Evaluating/.test(document.getElementById("eval-msg").textContent), null, { timeout: 120000 });
    assert.equal(
      await page.innerText("#eval-msg"),
      `${report.from} … ${report.to}, ${report.mode.replace(/[-_]/g, " ")}; every fit sees only the records before the day it is scored on.`,
    );
    assert.equal(await page.locator("#eval-job .job-panel").getAttribute("data-state"), "succeeded");
    assert.ok(await page.locator("#eval-form button[type=submit]").isEnabled(), "Evaluate can be pressed again");

    const names = await page.locator("#evaluation-table tbody tr").evaluateAll((rows) => rows.map((r) => r.dataset.model));
    assert.equal(names[0], "combined", "the model asked for comes first");
    assert.deepEqual([...names].sort(), Object.keys(report.models).sort(), "one row per model compared");
    for (const m of names) {
      const row = page.locator(`#evaluation-table tbody tr[data-model="${m}"]`);
      const theta = Number(await row.locator("[data-field=theta]").innerText());
      const dw = Number(await row.locator("[data-field=dw]").innerText());
      assert.ok(Math.abs(theta - report.models[m].mean_pointing_error_deg) <= SHOWN_TOL, `${m} θ̄ ${theta}`);
      assert.ok(Math.abs(dw - report.models[m].mean_abs_d_w_rpm) <= SHOWN_TOL, `${m} |ΔW| ${dw}`);
    }
    await screenshot(page, "evaluation-job");
  });

  test("a combined evaluation job is cancelled with the Cancel button", async () => {
    await evaluate("combined", "daily_update");
    await page.waitForFunction(() => document.querySelector("#eval-job .job-panel")?.dataset.state === "running");
    assert.ok(await page.locator("#eval-form button[type=submit]").isDisabled(), "one evaluation at a time");
    await page.click("#eval-job .job-cancel");
    // Cancelling needs an operator token: the page asks for it.
    await page.waitForSelector("#token-dialog[open]");
    await page.fill("#token-input", server.token);
    await page.press("#token-input", "Enter");
    await page.waitForFunction(() => document.getElementById("eval-msg").textContent === "Evaluation cancelled.");
    assert.equal(await page.locator("#eval-job .job-panel").getAttribute("data-state"), "cancelled");
    assert.equal(await page.locator("#evaluation-table").count(), 0, "no table");
    assert.ok(await page.locator("#eval-form button[type=submit]").isEnabled());
  });
});
