// Browser test: a prediction run the server answers with a job (202) shows its progress
// (fraction and stage) on the satellite page and can be cancelled there.
//
// The server waits 0 ms for a run before answering 202 (SPINAXIS_SYNC_WAIT_MS=0), so
// every run started from the page is a job. Failed polls and a refused cancel are
// answered by playwright (`page.route`) in front of the server.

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
    await page.waitForFunction(() => /^Run \d+ stored; shown below\.$/.test(document.getElementById("run-form-msg").textContent));
    assert.equal(await page.locator("#run-job .job-panel").getAttribute("data-state"), "succeeded");
    assert.equal(await page.locator("#run-job progress").evaluate((p) => p.value), 1);
    assert.match(await page.innerText("#run-job .job-stage"), /100 % · succeeded · done/);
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

  /** Answers the page's polls of a job (`GET /api/v1/jobs/{id}`, not its `/result`)
   * with `answer(n)` (n: 0, 1, … over the polls), or lets them through when it returns
   * null. */
  async function interceptPolls(answer) {
    let n = 0;
    const seen = [];
    const handler = (route) => {
      if (route.request().method() !== "GET") return route.fallback();
      const a = answer(n++);
      seen.push(a ? a.status : 200);
      return a ? route.fulfill(a) : route.fallback();
    };
    await page.route(/\/api\/v1\/jobs\/[^/?]+$/, handler);
    return { seen, stop: () => page.unroute(/\/api\/v1\/jobs\/[^/?]+$/, handler) };
  }

  const errorAnswer = (status, code, message, headers = {}) => ({
    status,
    headers: { "Content-Type": "application/json", ...headers },
    body: JSON.stringify({ error: { code, message } }),
  });

  test("a poll answered 503 store_busy is asked again after its Retry-After and the run is followed to its end", async () => {
    const before = runsOf((await apiCall(server.base, "GET", "/satellites/SCD1/runs")).data).length;
    const polls = await interceptPolls((n) => (n === 0 ? errorAnswer(503, "store_busy", "the store is busy; try again", { "Retry-After": "1" }) : null));
    try {
      await startRun("seed001", "daily_update");
      await page.waitForSelector("#run-job .job-panel[data-retrying=true]");
      assert.match(await page.innerText("#run-job .job-note"), /HTTP 503 store_busy: the store is busy; try again — asking again in 1 s\./);
      await page.waitForFunction(() => /^Run (\d+ stored|failed)/.test(document.getElementById("run-form-msg").textContent));
      assert.match(await page.innerText("#run-form-msg"), /^Run \d+ stored; shown below\.$/);
      assert.equal(await page.locator("#run-job .job-panel").getAttribute("data-state"), "succeeded");
      assert.equal(await page.locator("#run-job .job-note").innerText(), "", "the retry note is gone");
      assert.equal(polls.seen[0], 503);
      assert.ok(polls.seen.length >= 2, `polled again after the 503 (${polls.seen.join(", ")})`);
    } finally {
      await polls.stop();
    }
    const after = runsOf((await apiCall(server.base, "GET", "/satellites/SCD1/runs")).data).length;
    assert.equal(after, before + 1, "the run was stored");
  });

  test("a poll refused with a 4xx stops the panel without calling the run failed", async () => {
    const polls = await interceptPolls(() => errorAnswer(400, "invalid_path", "bad job id"));
    try {
      await startRun("seed001", "daily_update");
      await page.waitForFunction(() => document.querySelector("#run-job .job-panel")?.dataset.state === "unfollowed");
      const text = await page.innerText("#run-form-msg");
      assert.match(text, /^Polling job \S+ was refused \(HTTP 400 invalid_path: bad job id\); the job may still be running\.$/);
      assert.equal(polls.seen.length, 1, "a 4xx is not asked again");
      assert.ok(await page.locator("#run-job .job-cancel").isHidden());
    } finally {
      await polls.stop();
    }
  });

  test("a refused cancel is shown and the Cancel button can be pressed again", async () => {
    const before = runsOf((await apiCall(server.base, "GET", "/satellites/SCD1/runs")).data).length;
    let refused = 0;
    const refuseOnce = (route) => {
      if (route.request().method() !== "DELETE" || refused++ > 0) return route.fallback();
      return route.fulfill(errorAnswer(409, "job_elsewhere", "another process runs this job"));
    };
    await page.route(/\/api\/v1\/jobs\/[^/?]+$/, refuseOnce);
    try {
      await startRun("combined", "daily_update");
      await page.waitForFunction(() => document.querySelector("#run-job .job-panel")?.dataset.state === "running");
      await page.click("#run-job .job-cancel");
      await page.waitForFunction(() => document.querySelector("#run-job .job-cancel-error")?.textContent !== "");
      assert.equal(await page.innerText("#run-job .job-cancel-error"), "Not cancelled (HTTP 409 job_elsewhere): another process runs this job");
      assert.ok(await page.locator("#run-job .job-cancel").isEnabled(), "Cancel can be pressed again");
      assert.equal(await page.innerText("#run-job .job-cancel"), "Cancel");
      assert.equal(await page.locator("#run-job .job-panel").getAttribute("data-state"), "running", "the job goes on");
      await page.click("#run-job .job-cancel");
      await page.waitForFunction(() => document.getElementById("run-form-msg").textContent === "Run cancelled; nothing stored.");
      assert.equal(await page.innerText("#run-job .job-cancel-error"), "");
    } finally {
      await page.unroute(/\/api\/v1\/jobs\/[^/?]+$/, refuseOnce);
    }
    const after = runsOf((await apiCall(server.base, "GET", "/satellites/SCD1/runs")).data).length;
    assert.equal(after, before, "nothing stored");
  });
});
