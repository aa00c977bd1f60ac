// Test harness: starts the real `spinaxis serve` on a free loopback port with a temporary
// database, creates an operator token with `spinaxis token create`, and launches Debian's
// Chromium (/usr/bin/chromium) through playwright-core with a fresh profile, every
// request routed through a guard that lets only loopback through.

"use strict";

const { spawn, execFileSync } = require("node:child_process");
const fs = require("node:fs");
const net = require("node:net");
const os = require("node:os");
const path = require("node:path");
const { chromium } = require("playwright-core");

const REPO = path.resolve(__dirname, "..", "..", "..");
const TARGET_DIR = process.env.CARGO_TARGET_DIR ? path.resolve(REPO, process.env.CARGO_TARGET_DIR) : path.join(REPO, "target");
const BIN = process.env.SPINAXIS_BIN || path.join(TARGET_DIR, "debug", "spinaxis");
const CHROMIUM = process.env.CHROMIUM_PATH || "/usr/bin/chromium";
/** Screenshots go to the repository's target/screenshots/ directory. */
const SCREENSHOT_DIR = process.env.SCREENSHOT_DIR || path.join(REPO, "target", "screenshots");

function freePort() {
  return new Promise((resolve, reject) => {
    const srv = net.createServer();
    srv.unref();
    srv.on("error", reject);
    srv.listen(0, "127.0.0.1", () => {
      const { port } = srv.address();
      srv.close(() => resolve(port));
    });
  });
}

async function waitForHealth(base, child, logs, timeoutMs = 60000) {
  const deadline = Date.now() + timeoutMs;
  let lastErr = null;
  while (Date.now() < deadline) {
    if (child.exitCode !== null) {
      throw new Error(`spinaxis serve exited with ${child.exitCode}:\n${logs.join("")}`);
    }
    try {
      const r = await fetch(`${base}/health`);
      if (r.ok) return;
      lastErr = new Error(`/health answered ${r.status}`);
    } catch (e) {
      lastErr = e;
    }
    await new Promise((r) => setTimeout(r, 150));
  }
  throw new Error(`server not healthy after ${timeoutMs} ms: ${lastErr}\n${logs.join("")}`);
}

/** Finds the token in `spinaxis token create` output: the last whitespace-free word of
 * 20+ URL-safe characters (the command prints it once). */
function parseToken(out) {
  const words = out.split(/\s+/).filter((w) => /^[A-Za-z0-9_\-.~+/=:]{20,}$/.test(w));
  if (!words.length) throw new Error(`no token in \`spinaxis token create\` output:\n${out}`);
  return words[words.length - 1];
}

/** `options.env`: extra environment of the server (e.g. `SPINAXIS_SYNC_WAIT_MS`). */
async function startServer(options = {}) {
  if (!fs.existsSync(BIN)) throw new Error(`${BIN} is missing: build it first (cargo build --bin spinaxis)`);
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), "spinaxis-browser-"));
  const db = path.join(dir, "spinaxis.db");
  const port = await freePort();
  const base = `http://127.0.0.1:${port}`;
  const env = { ...process.env, RUST_LOG: process.env.RUST_LOG || "warn", NO_COLOR: "1", SPINAXIS_STATIC_DIR: path.join(REPO, "static"), SPINAXIS_PRODUCTS_DIR: path.join(dir, "products"),
    // Requests wait for their long computations (the dashboard tests read the results);
    // test/jobs.test.js sets 0 to get jobs (202) instead. The request time limit stays
    // above that wait (a start refuses a wait as long as the limit).
    SPINAXIS_SYNC_WAIT_MS: "600000", SPINAXIS_REQUEST_TIMEOUT_S: "3600", ...(options.env || {}) };
  const logs = [];
  const child = spawn(BIN, ["serve", "--db", db, "--bind", `127.0.0.1:${port}`], { cwd: REPO, env, stdio: ["ignore", "pipe", "pipe"] });
  child.stdout.on("data", (d) => logs.push(d.toString()));
  child.stderr.on("data", (d) => logs.push(d.toString()));
  await waitForHealth(base, child, logs);
  const out = execFileSync(BIN, ["token", "create", "--name", "browser-test", "--role", "operator", "--db", db], { cwd: REPO, env, encoding: "utf8" });
  const token = parseToken(out);
  return {
    base,
    token,
    db,
    logs,
    /** A token of role admin (created on the first call): for what an operator's token
     * may not do, such as creating a satellite. */
    adminToken() {
      if (!this.admin) this.admin = parseToken(execFileSync(BIN, ["token", "create", "--name", "browser-test-admin", "--role", "admin", "--db", db], { cwd: REPO, env, encoding: "utf8" }));
      return this.admin;
    },
    async stop() {
      if (child.exitCode === null) {
        child.kill("SIGTERM");
        await new Promise((resolve) => {
          const t = setTimeout(() => {
            child.kill("SIGKILL");
            resolve();
          }, 10000);
          child.once("exit", () => {
            clearTimeout(t);
            resolve();
          });
        });
      }
      fs.rmSync(dir, { recursive: true, force: true });
    },
  };
}

/** JSON API call from node (not the browser). */
async function apiCall(base, method, p, { token, body, contentType } = {}) {
  const headers = { Accept: "application/json" };
  if (token) headers.Authorization = `Bearer ${token}`;
  let payload;
  if (body !== undefined) {
    payload = typeof body === "string" ? body : JSON.stringify(body);
    headers["Content-Type"] = contentType || (typeof body === "string" ? "text/csv" : "application/json");
  }
  const r = await fetch(`${base}/api/v1${p}`, { method, headers, body: payload });
  const text = await r.text();
  let data = null;
  try {
    data = text ? JSON.parse(text) : null;
  } catch (_) {
    data = text;
  }
  return { status: r.status, ok: r.ok, data };
}

function isLoopback(url) {
  let u;
  try {
    u = new URL(url);
  } catch (_) {
    return false;
  }
  if (u.protocol === "data:" || u.protocol === "blob:" || u.protocol === "about:") return true;
  return ["127.0.0.1", "[::1]", "localhost"].includes(u.hostname);
}

/**
 * Launches Chromium with a fresh profile; returns {context, browserLog, close}.
 * browserLog.console: console messages of type error/warning, browserLog.pageErrors:
 * uncaught exceptions, browserLog.external: every request that was not to loopback
 * (aborted), browserLog.requests: every request URL, browserLog.failedResponses.
 */
async function launchBrowser() {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), "spinaxis-chromium-"));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    viewport: { width: 1400, height: 900 },
    acceptDownloads: true,
    args: [
      "--no-sandbox",
      "--disable-gpu",
      "--disable-quic",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
    ],
  });
  const browserLog = { console: [], pageErrors: [], external: [], requests: [], responses: [] };
  await context.route("**/*", (route) => {
    const url = route.request().url();
    browserLog.requests.push(url);
    if (isLoopback(url)) return route.continue();
    browserLog.external.push(url);
    return route.abort("blockedbyclient");
  });
  const watch = (page) => {
    page.on("console", (m) => {
      if (m.type() === "error" || m.type() === "warning") browserLog.console.push({ type: m.type(), text: m.text(), url: (m.location() || {}).url || "", page: page.url() });
    });
    page.on("pageerror", (e) => browserLog.pageErrors.push({ message: String(e && e.stack ? e.stack : e), page: page.url() }));
    page.on("response", (r) => browserLog.responses.push({ url: r.url(), status: r.status(), method: r.request().method() }));
  };
  context.on("page", watch);
  for (const p of context.pages()) watch(p);
  return {
    context,
    browserLog,
    async close() {
      await context.close();
      fs.rmSync(profile, { recursive: true, force: true });
    },
  };
}

async function screenshot(page, name) {
  fs.mkdirSync(SCREENSHOT_DIR, { recursive: true });
  const file = path.join(SCREENSHOT_DIR, `${name}.png`);
  await page.screenshot({ path: file, fullPage: true });
  return file;
}

/** An operator's own satellite named `name` (the README walk-through's MYSAT, an SCD2-like
 * spinner), as the JSON of `POST /api/v1/satellites`. */
function ownSatellite(name) {
  return {
    name,
    inertia_kg_m2: [12.33, 12.35, 14.5],
    static_margin_m: [0.0, 0.0, 0.1],
    cross_section_m2: 1.5,
    drag_coefficient: 2.2,
    eddy_coefficient_m4_ohm: 326.68,
    sun_aspect_min_deg: 80.0,
    sun_aspect_max_deg: 100.0,
    reference_elements: { a_m: 7133368.57, e: 0.00178, i_deg: 24.994, raan_deg: 209.015, argp_deg: 339.798, mean_anomaly_deg: 0.0 },
    reference_epoch: "2002-03-12T00:00:00Z",
  };
}

module.exports = { REPO, BIN, startServer, apiCall, launchBrowser, screenshot, isLoopback, parseToken, ownSatellite, SCREENSHOT_DIR };
