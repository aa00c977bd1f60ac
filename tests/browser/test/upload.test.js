// Browser test of the record upload page with the bundled records files, which start
// with `#` comment lines: the page's check reads them as the server does (comments
// skipped, data rows numbered from 1 after the header), so the row a 4xx names is the
// row the preview highlights. Then the page as an operator uses it: what the overview
// says after an upload, and what the page says and locks while uploads run or fail.

"use strict";

const { describe, before, after, test } = require("node:test");
const assert = require("node:assert/strict");
const fs = require("node:fs");
const path = require("node:path");
const { REPO, startServer, apiCall, launchBrowser, screenshot } = require("../lib/harness");

const SCD2_CSV = fs.readFileSync(path.join(REPO, "data", "scd2_records.csv"), "utf8");
/** The data lines of the bundled file (no comment, no header, no empty line). */
const SCD2_DATA = SCD2_CSV.split(/\r?\n/).filter((l) => l && !l.startsWith("#") && !l.startsWith("date,"));

function records(data) {
  if (Array.isArray(data)) return data;
  return (data && (data.records || data.items)) || [];
}

describe("record upload of the bundled files", () => {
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

  async function check(csv, file) {
    await page.goto(`${server.base}/upload.html?name=SCD2`);
    await page.waitForSelector("body[data-ready=true]");
    if (file) {
      await page.setInputFiles("#up-file", { name: file, mimeType: "text/csv", buffer: Buffer.from(csv) });
      await page.waitForFunction((n) => document.getElementById("up-text").value.length === n, csv.length);
    } else {
      await page.fill("#up-text", csv);
    }
    await page.click("#up-check");
    await page.waitForSelector("#preview-table, #up-preview [role=alert]");
    const refused = page.locator("#up-preview [role=alert]");
    assert.equal(await refused.count(), 0, `the page's check refused it: ${(await refused.count()) ? await refused.innerText() : ""}`);
  }

  async function confirm() {
    await page.check("#up-replace");
    await page.click("#up-confirm");
    if (await page.locator("#token-dialog[open]").count()) {
      await page.fill("#token-input", server.token);
      await page.press("#token-input", "Enter");
    }
  }

  test("data/scd2_records.csv passes the page's check and is stored", async () => {
    assert.ok(SCD2_CSV.startsWith("#"), "the bundled file starts with comment lines");
    assert.equal(SCD2_DATA.length, 40);
    await check(SCD2_CSV, "scd2_records.csv");
    assert.ok(await page.locator("#up-confirm").isEnabled());
    const rows = page.locator("#preview-table tbody tr");
    assert.equal(await rows.count(), 40, "one preview row per record, none for the comments");
    assert.equal(await rows.first().getAttribute("data-row"), "1");
    assert.equal(await rows.first().locator("td").nth(1).innerText(), "2002-02-01");
    assert.equal(await rows.last().getAttribute("data-row"), "40");
    assert.equal(await rows.last().locator("td").nth(1).innerText(), "2002-03-12");
    assert.equal(await page.locator("#preview-table thead th").nth(1).innerText(), "date");

    await confirm();
    const ok = page.locator("[data-result=ok]");
    await ok.waitFor();
    assert.match(await ok.innerText(), /SCD2 now has 40 records/);
    const stored = records((await apiCall(server.base, "GET", "/satellites/SCD2/records")).data);
    assert.equal(stored.length, 40);
  });

  test("the row the server refuses is the row the preview highlights, past comments and empty lines", async () => {
    // Data row 10 (2002-02-10) gets an α out of range; a comment line and an empty line
    // stand between the records before it (CRLF line ends). The header comes first, so
    // that only the numbering is tried here.
    const bad = SCD2_DATA.map((l, i) => (i === 9 ? l.replace(/^(2002-02-10),[^,]*/, "$1,400.0") : l));
    assert.notEqual(bad[9], SCD2_DATA[9]);
    const header = SCD2_CSV.split(/\r?\n/).find((l) => l.startsWith("date,"));
    const csv = [
      header,
      ...bad.slice(0, 4),
      "# a comment between records",
      "",
      ...bad.slice(4),
    ].join("\r\n");
    // The server's own numbering (all or nothing: a 422 stores nothing).
    const direct = await apiCall(server.base, "POST", "/satellites/SCD2/records?on_conflict=replace", { token: server.token, body: csv });
    assert.equal(direct.status, 422, JSON.stringify(direct.data));
    const rowsNamed = JSON.stringify(direct.data).match(/"row":\s*\d+/g) || [];
    assert.deepEqual([...new Set(rowsNamed.map((m) => Number(m.replace(/\D/g, ""))))], [10], `the server names data row 10: ${JSON.stringify(direct.data)}`);

    await check(csv);
    assert.equal(await page.locator("#preview-table tbody tr").count(), 40, "one preview row per record, none for the comment");
    await confirm();
    const err = page.locator("[data-result=error]");
    await err.waitFor();
    const named = await page.locator("ul.row-errors li").first().getAttribute("data-row");
    assert.equal(named, "10", `the server names data row 10: ${await err.innerText()}`);
    const highlighted = page.locator("#preview-table tr.row-error");
    assert.equal(await highlighted.count(), 1, "one row highlighted");
    assert.equal(await highlighted.getAttribute("data-row"), "10");
    assert.equal(await highlighted.locator("td").nth(1).innerText(), "2002-02-10", "the highlighted row is the refused record");
    assert.equal(await highlighted.locator("td.cell-error").innerText(), "400.0");
    await screenshot(page, "upload-bundled-bad-row");
  });

  test("a record in radians is stored and listed under the message with its date", async () => {
    // 2002-02-10's α and δ in radians: within their ranges, far from its neighbours.
    const toRad = (deg) => String((Number(deg) * Math.PI) / 180);
    const header = SCD2_CSV.split(/\r?\n/).find((l) => l.startsWith("date,"));
    const rows = SCD2_DATA.map((l, i) => {
      if (i !== 9) return l;
      const cols = l.split(",");
      cols[1] = toRad(cols[1]);
      cols[2] = toRad(cols[2]);
      return cols.join(",");
    });
    await check([header, ...rows].join("\n"));
    await confirm();
    await page.locator("[data-result=ok]").waitFor();
    const warned = page.locator("[data-result=warnings] li[data-date='2002-02-10']");
    await warned.first().waitFor();
    assert.match(await warned.first().innerText(), /spin axis changed by .*attitude_manoeuvre.*radians/s);
    const stored = records((await apiCall(server.base, "GET", "/satellites/SCD2/records?from=2002-02-10&to=2002-02-10")).data);
    assert.equal(stored.length, 1, "kept");
    await screenshot(page, "upload-record-warnings");
  });

  test("a file whose every record jumps shows the first 100 warnings and how many there were", async () => {
    // 120 days of 2003 (no other test stores them), δ alternating 10° apart: every
    // day jumps.
    const start = Date.UTC(2003, 0, 1);
    const rows = Array.from({ length: 120 }, (_, k) => {
      const date = new Date(start + k * 86400000).toISOString().slice(0, 10);
      return `${date},267.8,${k % 2 === 0 ? "56.8" : "46.8"},33.5`;
    });
    await check(["date,alpha_deg,delta_deg,w_rpm", ...rows].join("\n"));
    await confirm();
    const card = page.locator("[data-result=warnings]");
    await card.waitFor();
    assert.equal(await card.locator("li").count(), 100, "the first 100 listed");
    assert.match(await card.locator("p").first().innerText(), /^1\d\d jumps from a neighbour beyond SCD2's tolerances among the stored records; the first 100:/);
  });
});

/** A two-line element set's line with its checksum (column 69): the digits' sum, a
 * minus sign counting 1, modulo 10. */
function tleLine(first68) {
  assert.equal(first68.length, 68);
  let sum = 0;
  for (const ch of first68) sum += ch === "-" ? 1 : /\d/.test(ch) ? Number(ch) : 0;
  return `${first68}${sum % 10}`;
}

/** An element set of SCD1 (NORAD 22490, 1993-009B) at day 240 of 1993, checksums right. */
const SCD1_TLE = [
  "SCD 1",
  tleLine("1 22490U 93009B   93240.50000000  .00000000  00000-0  00000-0 0  999"),
  tleLine("2 22490  24.9700 209.0000 0017000 339.8000  20.0000 14.44000000 0001"),
].join("\n");

const HEADER = "date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg,attitude_manoeuvre";

describe("uploads through the page: what it says and locks, and what the overview shows after", () => {
  let server;
  let browser;
  let page;
  /** POST requests the page sent, by path. */
  const posts = [];

  before(async () => {
    server = await startServer();
    browser = await launchBrowser();
    page = await browser.context.newPage();
    page.on("request", (r) => {
      if (r.method() === "POST") posts.push({ path: new URL(r.url()).pathname, contentType: r.headers()["content-type"] });
    });
    await page.goto(`${server.base}/upload.html`);
    await page.evaluate((t) => sessionStorage.setItem("spinaxis.token", t), server.token);
  });

  after(async () => {
    if (browser) await browser.close();
    if (server) await server.stop();
  });

  async function open(query = "?name=SCD1") {
    await page.goto(`${server.base}/upload.html${query}`);
    await page.waitForSelector("body[data-ready=true]");
  }

  async function check(text) {
    await page.fill("#up-text", text);
    await page.click("#up-check");
    await page.waitForSelector("#preview-table, #up-preview [role=alert]");
  }

  /** Holds back the POSTs to `pattern` until `release()`: a slow link. `held` resolves
   * when the first is held. */
  async function holdPosts(pattern) {
    let release;
    const gate = new Promise((r) => (release = r));
    let heldNow;
    const held = new Promise((r) => (heldNow = r));
    const passed = [];
    const handler = async (route) => {
      if (route.request().method() !== "POST") return route.fallback();
      heldNow();
      // on to the server (loopback: what the harness's guard would let through)
      const pass = gate.then(() => route.continue());
      passed.push(pass);
      return pass;
    };
    await page.route(pattern, handler);
    return {
      held,
      async release() {
        release();
        // the held requests go on before the route goes (else they are let through twice)
        await Promise.all(passed);
        await page.unroute(pattern, handler);
      },
    };
  }

  const UPLOAD_CONTROLS = ["#up-sat", "#up-text", "#up-file", "#up-check", "#up-confirm", "#up-replace"];
  const disabled = () => page.evaluate((ids) => ids.map((id) => document.querySelector(id).disabled), UPLOAD_CONTROLS);
  const records = async (sat) => (await apiCall(server.base, "GET", `/satellites/${sat}/records`)).data;

  test("after a good upload the overview says the run predates the latest record: the day it predicts, the records it used, the latest", async () => {
    const run = await apiCall(server.base, "POST", "/satellites/SCD1/predictions", {
      token: server.token,
      body: { mode: "daily_update", model: "persistence", from: "1993-08-25", to: "1993-09-01", horizon_days: 7 },
    });
    assert.ok(run.ok, `POST run → ${run.status} ${JSON.stringify(run.data)}`);
    const rows = (await apiCall(server.base, "GET", "/satellites/SCD1/predictions?mode=daily_update")).data.rows;
    const predicted = rows[rows.length - 1].date.slice(0, 10);
    assert.equal(predicted, "1993-09-08");

    await open();
    await check(`${HEADER}\n1993-09-02,276.40,77.58,85.25,83.19,false\n`);
    await page.click("#up-confirm");
    await page.locator("[data-result=ok]").waitFor();

    await page.goto(`${server.base}/`);
    await page.waitForSelector("body[data-ready=true]");
    const card = page.locator('article.card[data-satellite="SCD1"]');
    assert.equal(await card.locator("[data-field=latest-record]").innerText(), "1993-09-02");
    const note = await card.locator("dt:text-is(\"Predicted θ'\") + dd").innerText();
    assert.match(note, /predicted for 1993-09-08 \(daily update\) from the records up to 1993-09-01; the latest record is 1993-09-02$/, note);
    await screenshot(page, "overview-run-before-latest-record");
  });

  test("while an upload runs the form is locked, and its result is of the records sent, whatever changed meanwhile", async () => {
    const had = (await records("SCD1")).length;
    await open();
    await check(`${HEADER}\n1993-09-03,276.30,77.55,85.22,83.10,false\n`);
    const slow = await holdPosts("**/api/v1/satellites/*/records*");
    await page.click("#up-confirm");
    let lockedWhileHeld;
    try {
      await slow.held;
      lockedWhileHeld = await disabled();
      // What the lock keeps the operator from doing, done by the page's own events: the
      // upload still reports SCD1's record, and nothing throws.
      await page.evaluate(() => {
        const sat = document.getElementById("up-sat");
        sat.value = "SCD2";
        sat.dispatchEvent(new Event("change"));
        const text = document.getElementById("up-text");
        text.value += "# edited\n";
        text.dispatchEvent(new Event("input"));
      });
    } finally {
      await slow.release();
    }
    assert.deepEqual(lockedWhileHeld, UPLOAD_CONTROLS.map(() => true), "satellite, text, file, Check, Confirm and the replace box are locked");
    const ok = page.locator("[data-result=ok]");
    await ok.waitFor({ timeout: 15000 });
    assert.match(await ok.innerText(), new RegExp(`^Stored 1 new record for SCD1\\. SCD1 now has ${had + 1} records\\.`));
    assert.equal(await ok.locator("a").getAttribute("href"), "/satellite.html?name=SCD1");
    assert.deepEqual(await disabled(), [false, false, false, false, true, false], "unlocked; Confirm waits for another Check");
    assert.ok((await records("SCD1")).some((r) => r.date === "1993-09-03"), "stored for SCD1");
    assert.ok(!(await records("SCD2")).some((r) => r.date === "1993-09-03"), "not for SCD2");
    assert.deepEqual(browser.browserLog.pageErrors, []);
  });

  test("an upload that gets no answer: whether anything was stored is not known; the form is unlocked to try again", async () => {
    await open();
    await check(`${HEADER}\n1993-09-04,276.20,77.52,85.20,83.00,false\n`);
    const cut = async (route) => (route.request().method() === "POST" ? route.abort("connectionrefused") : route.fallback());
    await page.route("**/api/v1/satellites/*/records*", cut);
    try {
      await page.click("#up-confirm");
      const err = page.locator("[data-result=error]");
      await err.waitFor();
      assert.equal(await err.innerText(), "The server cannot be reached; whether anything was stored is not known: check the satellite's records before uploading again.");
      assert.deepEqual(await disabled(), UPLOAD_CONTROLS.map(() => false), "unlocked, Confirm too: the same records may be sent again");
    } finally {
      await page.unroute("**/api/v1/satellites/*/records*", cut);
    }
  });

  test("a double click on the element-set upload sends the sets once; the form is locked meanwhile", async () => {
    await open();
    await page.fill("#el-text", SCD1_TLE);
    const before = posts.length;
    const slow = await holdPosts("**/api/v1/satellites/*/elements");
    let locked;
    try {
      await page.dblclick("#el-upload");
      await slow.held;
      locked = await page.evaluate(() => [...document.querySelectorAll("#el-form input, #el-form select, #el-form textarea, #el-form button")].map((c) => c.disabled));
      await page.waitForTimeout(300); // a second POST would be on its way by now
    } finally {
      await slow.release();
    }
    assert.ok(locked.length >= 4 && locked.every(Boolean), `every control of the element-set form is locked: ${locked}`);
    const ok = page.locator("#el-result [data-result=ok]");
    await ok.waitFor();
    assert.equal(await ok.innerText(), "Stored 1 new element set for SCD1 (0 replaced); SCD1 now has 1 element set.");
    assert.equal(posts.slice(before).filter((p) => p.path.endsWith("/elements")).length, 1, "one POST");
    assert.ok(await page.locator("#el-upload").isEnabled(), "unlocked after");
  });

  test("a refused element set lists the server's details: what is wrong, on which line", async () => {
    const bad = SCD1_TLE.replace(/\d$/, (d) => String((Number(d) + 1) % 10));
    const direct = await apiCall(server.base, "POST", "/satellites/SCD1/elements", { token: server.token, body: bad, contentType: "text/plain" });
    assert.equal(direct.status, 422);
    const detail = direct.data.error.details[0];
    assert.match(detail.message, /^line 3: checksum is '\d', the line's digits give \d$/);
    await open();
    await page.fill("#el-text", bad);
    await page.click("#el-upload");
    const err = page.locator("#el-result [data-result=error]");
    await err.waitFor();
    const items = err.locator("ul.row-errors li");
    assert.equal(await items.count(), 1);
    assert.equal(await items.first().innerText(), detail.message);
    assert.equal(await items.first().getAttribute("data-row"), "3");
    assert.match(await err.innerText(), /^Upload rejected — nothing stored \(HTTP 422, validation_failed\)/);
    await screenshot(page, "upload-elements-refused");
  });

  test("a ';'-separated export is refused in the server's words; header names are matched as the server matches them", async () => {
    await open();
    const semicolons = "date;alpha_deg;delta_deg;w_rpm\n1993-09-05;276,1;77,5;85,2\n";
    const direct = await apiCall(server.base, "POST", "/satellites/SCD1/records", { token: server.token, body: semicolons });
    assert.equal(direct.status, 422);
    await check(semicolons);
    const said = await page.innerText("#up-preview [role=alert]");
    const server_ = direct.data.error.message;
    assert.equal(said, `${server_[0].toUpperCase()}${server_.slice(1)}.`);
    assert.ok(await page.locator("#up-confirm").isDisabled());

    // Names are case-sensitive to the server (an unknown column 'Date', 'date' missing).
    const cased = "Date,alpha_deg,delta_deg,w_rpm\n1993-09-05,276.1,77.5,85.2\n";
    const caseDirect = await apiCall(server.base, "POST", "/satellites/SCD1/records", { token: server.token, body: cased });
    assert.equal(caseDirect.status, 422);
    assert.match(JSON.stringify(caseDirect.data), /required column 'date' is missing/);
    await check(cased);
    assert.equal(await page.innerText("#up-preview [role=alert]"), "The header row lacks: date. Column names are case-sensitive: “Date” is not “date”.");
    // Blanks around a name are no fault, to the server or the page.
    await check(" date , alpha_deg,delta_deg ,w_rpm\n1993-09-05,276.1,77.5,85.2\n");
    assert.equal(await page.locator("#up-preview [role=alert]").count(), 0);
  });

  test("a JSON array of records is previewed, sent as application/json and stored; its bad row is highlighted", async () => {
    await open();
    assert.match(await page.getAttribute("#up-file", "accept"), /\.json/);
    const good = [
      { date: "1993-09-05", alpha_deg: 276.1, delta_deg: 77.5, w_rpm: 85.2, sun_aspect_deg: 82.9 },
      { date: "1993-09-06", alpha_deg: 276.0, delta_deg: 77.45, w_rpm: 85.15, attitude_manoeuvre: false },
    ];
    const json = JSON.stringify(good, null, 1);
    await page.setInputFiles("#up-file", { name: "scd1.json", mimeType: "application/json", buffer: Buffer.from(json) });
    await page.waitForFunction((n) => document.getElementById("up-text").value.length === n, json.length);
    await page.click("#up-check");
    await page.waitForSelector("#preview-table, #up-preview [role=alert]");
    assert.equal(await page.locator("#up-preview [role=alert]").count(), 0);
    assert.deepEqual(await page.locator("#preview-table thead th").allInnerTexts(), ["Row", "date", "alpha_deg", "delta_deg", "w_rpm", "sun_aspect_deg", "attitude_manoeuvre"]);
    assert.equal(await page.locator("#preview-table tbody tr").count(), 2);
    assert.equal(await page.locator('#preview-table tr[data-row="2"] td').nth(1).innerText(), "1993-09-06");
    const before = posts.length;
    await page.click("#up-confirm");
    await page.locator("[data-result=ok]").waitFor();
    assert.match(await page.innerText("[data-result=ok]"), /^Stored 2 new records for SCD1\./);
    assert.equal(posts.slice(before).find((p) => p.path.endsWith("/records")).contentType, "application/json");
    const stored = (await records("SCD1")).filter((r) => r.date === "1993-09-05" || r.date === "1993-09-06");
    assert.equal(stored.length, 2);

    const bad = [{ ...good[0], date: "1993-09-07" }, { ...good[1], date: "1993-09-08", alpha_deg: 400 }];
    await check(JSON.stringify(bad));
    await page.click("#up-confirm");
    await page.locator("[data-result=error]").waitFor();
    const row = page.locator("#preview-table tr.row-error");
    assert.equal(await row.getAttribute("data-row"), "2");
    assert.equal(await row.locator("td.cell-error").innerText(), "400");
    assert.equal(await page.locator("ul.row-errors li").first().getAttribute("data-row"), "2");
  });

  test("records already stored: the page says to tick the replace box, and the rest of the server's message", async () => {
    await open();
    await check(`${HEADER}\n1993-09-01,276.50,77.60,85.30,83.30,false\n`);
    await page.click("#up-confirm");
    const err = page.locator("[data-result=error]");
    await err.waitFor();
    const text = await err.innerText();
    assert.match(text, /^Upload rejected — nothing stored \(HTTP 409, conflict\): 1 record\(s\) already stored: 1993-09-01 \(row 1\); nothing was written \(tick “Replace records that already exist for a date” to replace them\)/, text);
    assert.doesNotMatch(text, /on_conflict/);
    assert.equal(await page.locator("#preview-table tr.row-error").getAttribute("data-row"), "1");
  });

  test("rows of the wrong length are named before anything is sent, counted in words", async () => {
    await open();
    const before = posts.length;
    await check("date,alpha_deg,delta_deg,w_rpm\n1993-09-09\n1993-09-10,1\n1993-09-11,276.0,77.4,85.1\n");
    const refused = page.locator("#up-preview [role=alert]");
    assert.equal(await refused.locator("p").innerText(), "2 rows do not have the header's 4 columns; the server would store nothing:");
    assert.deepEqual(await refused.locator("li").allInnerTexts(), ["Row 1: 1 field where the header has 4 columns", "Row 2: 2 fields where the header has 4 columns"]);
    assert.deepEqual(await page.locator("#preview-table tr.row-error").evaluateAll((rows) => rows.map((r) => r.dataset.row)), ["1", "2"]);
    assert.ok(await page.locator("#up-confirm").isDisabled());
    assert.equal(posts.length, before, "nothing sent");
  });

  test("a satellite's page links to its upload; an unknown name selects none and posts nothing", async () => {
    await page.goto(`${server.base}/satellite.html?name=SCD2`);
    await page.waitForFunction(() => document.getElementById("nav-upload").getAttribute("href") === "/upload.html?name=SCD2");
    await page.click("#nav-upload");
    await page.waitForSelector("body[data-ready=true]");
    assert.equal(await page.inputValue("#up-sat"), "SCD2");

    await open("?name=NOPE");
    assert.equal(await page.innerText("#up-sat-unknown"), "Unknown satellite “NOPE” in the page's address: choose one of SCD1, SCD2.");
    assert.equal(await page.inputValue("#up-sat"), "");
    const before = posts.length;
    await page.fill("#up-text", `${HEADER}\n1993-09-12,276.0,77.4,85.1,83.0,false\n`);
    await page.click("#up-check");
    assert.equal(await page.locator("#preview-table").count(), 0, "no satellite chosen: no check");
    await page.fill("#el-text", SCD1_TLE);
    await page.click("#el-upload");
    await page.locator("#el-result [role=alert]").waitFor();
    assert.equal(await page.innerText("#el-result"), "Choose the satellite above first.");
    assert.equal(posts.length, before, "nothing sent");
    await page.selectOption("#up-sat", "SCD1");
    assert.equal(await page.locator("#up-sat-unknown").count(), 0, "the note goes once a satellite is chosen");
  });

  test("on a 360 px wide window the page does not scroll sideways", async () => {
    await page.setViewportSize({ width: 360, height: 800 });
    try {
      await open();
      const sideways = () => page.evaluate(() => document.documentElement.scrollWidth - document.documentElement.clientWidth);
      assert.equal(await sideways(), 0, "the page as it opens");
      await check(SCD2_CSV);
      assert.equal(await sideways(), 0, "with the preview");
      await screenshot(page, "upload-360px");
    } finally {
      await page.setViewportSize({ width: 1400, height: 900 });
    }
  });
});

describe("the upload page of a server without satellites", () => {
  let server;
  let browser;
  let page;

  before(async () => {
    server = await startServer();
    for (const name of ["SCD1", "SCD2"]) {
      const r = await apiCall(server.base, "DELETE", `/satellites/${name}?cascade=true`, { token: server.adminToken() });
      assert.equal(r.status, 204, `DELETE ${name} → ${r.status} ${JSON.stringify(r.data)}`);
    }
    browser = await launchBrowser();
    page = await browser.context.newPage();
  });

  after(async () => {
    if (browser) await browser.close();
    if (server) await server.stop();
  });

  test("both panels say to create a satellite first, and nothing is posted", async () => {
    await page.goto(`${server.base}/upload.html`);
    await page.waitForSelector("body[data-ready=true]");
    for (const panel of ["#up-preview", "#el-result"]) {
      await page.locator(`${panel} [data-result=no-satellite]`).waitFor();
      assert.match(await page.innerText(panel), /create a satellite first/);
    }
    for (const id of ["#up-check", "#up-text", "#el-upload", "#el-text"]) assert.ok(await page.locator(id).isDisabled(), `${id} is locked`);
    // A submission all the same (the form's own event): no satellite to post to.
    await page.evaluate(() => {
      document.getElementById("el-text").value = "1 22490U …";
      document.getElementById("el-form").requestSubmit();
    });
    await page.waitForTimeout(300);
    assert.match(await page.innerText("#el-result"), /create a satellite first/);
    await screenshot(page, "upload-no-satellite");
    assert.deepEqual(browser.browserLog.responses.filter((r) => r.method === "POST"), []);
    assert.ok(!browser.browserLog.requests.some((u) => u.includes("/satellites//")));
  });
});
