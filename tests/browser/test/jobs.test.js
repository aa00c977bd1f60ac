// Browser test: a prediction run the server answers with a job (202) shows its progress
// (fraction and stage) on the satellite page and can be cancelled there.
//
// The server waits 0 ms for a run before answering 202 (SPINAXIS_SYNC_WAIT_MS=0), so
// every run started from the page is a job.

"use strict";

const { describe, before, after, test } = require("node:test");
const assert = require("node:assert/strict");
const { startServer, apiCall, launchBrowser, screenshot } = require("../lib/harness");

function runsOf(data) {
  if (Array.isArray(data)) return data;
  return (data && (data.runs || data.items)) || [];
}

describe("long runs as jobs on the dashboard", () => {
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

  async function startRun(model, mode) {
    await page.goto(`${server.base}/satellite.html?name=SCD1&mode=${mode}`);
    await page.waitForSelector(`#charts[data-mode=${mode}] figure.chart canvas`);
    await page.click("#run-new summary");
    await page.selectOption('#run-form select[name="model"]', model);
    await page.click('#run-form button[type="submit"]');
    if (await page.locator("#token-dialog[open]").count()) {
      await page.fill("#token-input", server.token);
      await page.press("#token-input", "Enter");
    }
  }

  test("a run answered with a job shows its progress and ends stored", async () => {
    await startRun("seed001", "daily_update");
    await page.waitForSelector("#run-job .job-panel progress");
    await page.waitForFunction(() => document.getElementById("run-form-msg").textContent === "Run stored.");
    assert.equal(await page.locator("#run-job .job-panel").getAttribute("data-state"), "succeeded");
    assert.equal(await page.locator("#run-job progress").evaluate((p) => p.value), 1);
    assert.match(await page.innerText("#run-job .job-stage"), /100 % · succeeded · predicting from 1993-/);
    const runs = runsOf((await apiCall(server.base, "GET", "/satellites/SCD1/runs")).data);
    assert.equal(runs.length, 1, "the run was stored");
  });

  test("a long combined run shows its stage and is cancelled with the Cancel button", async () => {
    const before = runsOf((await apiCall(server.base, "GET", "/satellites/SCD1/runs")).data).length;
    await startRun("combined", "daily_update");
    await page.waitForFunction(() => {
      const p = document.querySelector("#run-job .job-panel");
      return p && p.dataset.state === "running" && /predicting from/.test(p.textContent);
    });
    await screenshot(page, "satellite-SCD1-job-running");
    await page.click("#run-job .job-cancel");
    await page.waitForFunction(() => document.getElementById("run-form-msg").textContent === "Run cancelled; nothing stored.");
    assert.equal(await page.locator("#run-job .job-panel").getAttribute("data-state"), "cancelled");
    assert.ok(await page.locator("#run-job .job-cancel").isHidden());
    const after = runsOf((await apiCall(server.base, "GET", "/satellites/SCD1/runs")).data).length;
    assert.equal(after, before, "nothing stored");
  });
});
