// Shared helpers for the spinaxis dashboard: API access, capability discovery, the
// operator token (sessionStorage only), formatting and small DOM helpers.
//
// Plain ES module, no build step. Every request goes to the page's own origin under
// /api/v1; nothing is fetched from anywhere else.

export const API = "/api/v1";

/** Result of an API call: never throws, so callers decide how to show failures.
 * `{ok, status, data, error, headers}`; `status` 0 and `headers` null when the server
 * could not be reached. `options.auth`: `true` sends the stored token; `"optional"` sends
 * it and, when the server refuses it (401), asks again without it (an open read). A 401
 * to a request that sent the token marks the token refused in the header. */
export async function api(path, options = {}) {
  const r = await request(path, options);
  if (r.status === 401 && r.sentToken) {
    setTokenRefused(r.sentToken, r.error ? r.error.message : "");
    if (options.auth === "optional") return request(path, { ...options, auth: false });
  }
  return r;
}

async function request(path, options) {
  const init = { method: options.method || "GET", headers: { Accept: "application/json" } };
  if (options.body !== undefined) {
    if (typeof options.body === "string") {
      init.body = options.body;
      init.headers["Content-Type"] = options.contentType || "text/csv";
    } else {
      init.body = JSON.stringify(options.body);
      init.headers["Content-Type"] = "application/json";
    }
  }
  const token = options.auth ? getToken() : "";
  if (token) init.headers.Authorization = `Bearer ${token}`;
  let response;
  try {
    response = await fetch(API + path, init);
  } catch (err) {
    return { ok: false, status: 0, data: null, error: { code: "network", message: "The server cannot be reached.", field: null, row: null, details: [] }, headers: null };
  }
  let data = null;
  const text = await response.text().catch(() => "");
  if (text) {
    try {
      data = JSON.parse(text);
    } catch (_) {
      data = text;
    }
  }
  const error = response.ok ? null : normaliseError(data, response.status);
  return { ok: response.ok, status: response.status, data, error, headers: response.headers, sentToken: token };
}

/** The next page a list's answer names in its `Link` header (RFC 8288 `rel="next"`), as a
 * path for `api()` (under API, on this origin); null on the last page or when the answer
 * has no usable link. */
export function nextPage(r) {
  const link = r && r.headers ? r.headers.get("Link") : null;
  if (!link) return null;
  for (const part of link.split(",")) {
    const m = /^\s*<([^>]*)>(.*)$/.exec(part);
    if (!m || !/;\s*rel="?next"?\s*(;|$)/i.test(m[2])) continue;
    const url = new URL(m[1], location.href);
    if (url.origin !== location.origin || !url.pathname.startsWith(`${API}/`)) return null;
    return url.pathname.slice(API.length) + url.search;
  }
  return null;
}

/** Every page of a list from `path` on, following `Link: rel="next"`: the first answer with
 * `data` the items of all pages (a failed later page ends the list where it failed). */
export async function apiAll(path) {
  const first = await api(path);
  if (!first.ok || !Array.isArray(first.data)) return first;
  const items = [...first.data];
  for (let next = nextPage(first); next; ) {
    const r = await api(next);
    if (!r.ok || !Array.isArray(r.data)) break;
    items.push(...r.data);
    next = nextPage(r);
  }
  return { ...first, data: items };
}

/** Turns the API's `{"error": {code, message, field, row}}` (and tolerated variants) into
 * `{code, message, field, row, details: [{row, field, message, code}]}`. */
export function normaliseError(data, status) {
  const e = (data && typeof data === "object" && (data.error || data)) || {};
  const out = {
    code: e.code || `http_${status}`,
    message: e.message || (typeof data === "string" && data) || `Request failed (HTTP ${status}).`,
    field: e.field ?? null,
    row: e.row ?? null,
    details: [],
  };
  const list = e.details || e.errors || e.rows || (data && data.errors) || null;
  if (Array.isArray(list)) {
    for (const d of list) {
      if (d && typeof d === "object") out.details.push(d.error && typeof d.error === "object" ? d.error : d);
    }
  }
  if (out.details.length === 0 && (out.row !== null || out.field !== null)) {
    out.details.push({ code: out.code, message: out.message, field: out.field, row: out.row });
  }
  return out;
}

/** Unwraps a list that the API may return bare or wrapped ({items|data|...: [...]}). */
export function asList(data, ...keys) {
  if (Array.isArray(data)) return data;
  if (data && typeof data === "object") {
    for (const k of [...keys, "items", "data", "results"]) {
      if (Array.isArray(data[k])) return data[k];
    }
  }
  return [];
}

// ---- capability discovery -------------------------------------------------------------
// The jobs, alerts and accuracy endpoints are optional (a server may run without the
// nightly jobs). To avoid 404s (which the browser reports as console errors) the dashboard
// reads the OpenAPI document once and only calls endpoints it lists.

let capsPromise = null;
let docPromise = null;

/** The server's OpenAPI document (read once), or null when it cannot be read. */
export function openapi() {
  if (!docPromise) docPromise = api("/openapi.json").then((r) => (r.ok && r.data && typeof r.data === "object" ? r.data : null));
  return docPromise;
}

/** The bound `key` ("minimum", "maximum") of property `prop` of the request schema
 * `schema` in the OpenAPI document (so that a form's limits are the API's), or null. */
export async function schemaBound(schema, prop, key) {
  const doc = await openapi();
  const p = doc && doc.components && doc.components.schemas && doc.components.schemas[schema] && doc.components.schemas[schema].properties;
  const v = p && p[prop] ? p[prop][key] : undefined;
  return typeof v === "number" && Number.isFinite(v) ? v : null;
}

/** `key` (`minimum`, `maximum`) of query parameter `param` of `GET path` in the OpenAPI
 * document, or null: a form's bounds are the API's, not a copy of them. */
export async function queryParamBound(path, param, key) {
  const doc = await openapi();
  const op = doc && doc.paths && doc.paths[path] && doc.paths[path].get;
  const p = op && Array.isArray(op.parameters) ? op.parameters.find((x) => x && x.name === param && x.in === "query") : null;
  const v = p && p.schema ? p.schema[key] : undefined;
  return typeof v === "number" && Number.isFinite(v) ? v : null;
}

function normPath(p) {
  return p.replace(/^\/api\/v1/, "").replace(/\{[^}]*\}/g, "{}").replace(/\/+$/, "");
}

export function capabilities() {
  if (!capsPromise) {
    capsPromise = openapi().then((doc) => {
      const paths = doc && doc.paths ? Object.keys(doc.paths) : null;
      const set = paths ? new Set(paths.map(normPath)) : null;
      return {
        known: set !== null,
        /** `has("/satellites/{}/accuracy")`; core endpoints are assumed when no document. */
        has(path) {
          if (set) return set.has(normPath(path));
          return CORE.has(normPath(path));
        },
      };
    });
  }
  return capsPromise;
}

const CORE = new Set(
  ["/satellites", "/satellites/{}", "/satellites/{}/records", "/satellites/{}/predictions", "/satellites/{}/runs", "/runs/{}"].map(normPath),
);

// ---- token ----------------------------------------------------------------------------

const TOKEN_KEY = "spinaxis.token";

export function getToken() {
  try {
    return sessionStorage.getItem(TOKEN_KEY) || "";
  } catch (_) {
    return "";
  }
}

// The stored token the server last refused (401) and why, until another is set.
let refused = { token: "", message: "" };

/** Marks `token` refused by the server (an unknown, revoked or expired token). */
function setTokenRefused(token, message) {
  if (!token || token !== getToken()) return;
  refused = { token, message };
  document.dispatchEvent(new CustomEvent("spinaxis:token"));
}

/** Why the server refused the stored token, or "" while it has not. */
export function tokenRefusal() {
  const t = getToken();
  return t && refused.token === t ? refused.message || "the server refused the token" : "";
}

export function setToken(token) {
  try {
    if (token) sessionStorage.setItem(TOKEN_KEY, token);
    else sessionStorage.removeItem(TOKEN_KEY);
  } catch (_) {
    /* storage disabled: the token lives for this page only */
  }
  document.dispatchEvent(new CustomEvent("spinaxis:token"));
}

// ---- formatting -----------------------------------------------------------------------

/** "1993-07-24" from "1993-07-24", "1993-07-24T00:00:00Z" or a Date. */
export function isoDay(value) {
  if (value === null || value === undefined) return null;
  if (value instanceof Date) return value.toISOString().slice(0, 10);
  return String(value).slice(0, 10);
}

/** Unix seconds at 00:00 UTC of an ISO day. */
export function dayToUnix(day) {
  return Date.parse(`${day}T00:00:00Z`) / 1000;
}

export function unixToDay(ts) {
  return new Date(ts * 1000).toISOString().slice(0, 10);
}

export function isNum(v) {
  return typeof v === "number" && Number.isFinite(v);
}

export function fmt(v, digits = 3, unit = "") {
  if (!isNum(v)) return "—";
  return `${v.toFixed(digits)}${unit}`;
}

/** "1 record", "2 records": `n` and `noun`, its plural an "s" at the end. */
export function plural(n, noun) {
  return `${n} ${noun}${n === 1 ? "" : "s"}`;
}

export function fmtDateTime(value) {
  if (!value) return "—";
  const s = String(value);
  const d = new Date(s.length <= 10 ? `${s}T00:00:00Z` : s);
  if (Number.isNaN(d.getTime())) return s;
  return `${d.toISOString().slice(0, 16).replace("T", " ")} UTC`;
}

// ---- DOM ------------------------------------------------------------------------------

/** Creates an element: `el("td", {class: "num"}, "1.0", child)`. */
export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === null || v === undefined || v === false) continue;
    if (k === "class") node.className = v;
    else if (k === "text") node.textContent = v;
    else if (k.startsWith("on") && typeof v === "function") node.addEventListener(k.slice(2), v);
    else if (k === "dataset") Object.assign(node.dataset, v);
    else node.setAttribute(k, v === true ? "" : v);
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined || c === false) continue;
    node.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return node;
}

export function clear(node) {
  while (node.firstChild) node.removeChild(node.firstChild);
  return node;
}

export function notAvailable(what) {
  return el("p", { class: "muted not-available" }, `${what}: not available on this server.`);
}

export function errorBox(error) {
  return el("p", { class: "error-box", role: "alert" }, error && error.message ? error.message : "Request failed.");
}

/** Flags of a prediction row as a list of names, whether the API sends an object of
 * booleans or a list of names. */
export function flagList(flags) {
  if (!flags) return [];
  if (Array.isArray(flags)) return flags.map(String);
  if (typeof flags === "object") return Object.keys(flags).filter((k) => flags[k]);
  return [];
}

export const FLAG_LABELS = {
  sun_aspect_out_of_band: "θ' out of band",
  pointing_error_exceeded: "θ > tolerance",
  spin_rate_error_exceeded: "|ΔW| > tolerance",
  record_sun_aspect_inconsistent: "recorded θ' inconsistent",
  record_changed_since_run: "record changed since the run",
};

export function flagLabel(name) {
  return FLAG_LABELS[name] || name.replace(/_/g, " ");
}

// ---- header: token dialog -------------------------------------------------------------

/** Wires the token control present in every page's header. */
export function initHeader() {
  const status = document.getElementById("token-status");
  const button = document.getElementById("token-button");
  const dialog = document.getElementById("token-dialog");
  if (!status || !button || !dialog) return;
  const form = dialog.querySelector("form");
  const input = dialog.querySelector("input[name=token]");
  const forget = dialog.querySelector("[data-action=forget]");
  const cancel = dialog.querySelector("[data-action=cancel]");
  const render = () => {
    const has = Boolean(getToken());
    const why = tokenRefusal();
    status.textContent = why ? "token refused" : has ? "token set" : "no token";
    status.className = why ? "pill bad" : has ? "pill ok" : "pill muted";
    status.title = why;
    button.textContent = has ? "Change token" : "Enter token";
  };
  render();
  document.addEventListener("spinaxis:token", render);
  button.addEventListener("click", () => {
    input.value = "";
    dialog.showModal();
    input.focus();
  });
  form.addEventListener("submit", (ev) => {
    ev.preventDefault();
    const v = input.value.trim();
    if (v) setToken(v);
    dialog.close();
  });
  forget.addEventListener("click", () => {
    setToken("");
    dialog.close();
  });
  cancel.addEventListener("click", () => dialog.close());
}

/** Asks for the token when none is stored or the server refused the stored one; resolves
 * to the token or "". */
export function ensureToken() {
  if (getToken() && !tokenRefusal()) return Promise.resolve(getToken());
  const dialog = document.getElementById("token-dialog");
  if (!dialog) return Promise.resolve("");
  return new Promise((resolve) => {
    const done = () => {
      dialog.removeEventListener("close", done);
      resolve(getToken());
    };
    dialog.addEventListener("close", done);
    document.getElementById("token-button").click();
  });
}

// ---- uploads --------------------------------------------------------------------------

/** Disables every control of `form` while its upload runs (`busy`), or enables them.
 * (Not through `form.elements`: a control named "elements" hides that list.) */
export function lockForm(form, busy) {
  for (const c of form.querySelectorAll("input, select, textarea, button")) c.disabled = busy;
}

/** After an upload unlocked its form: the focus back on `control` (where it was when the
 * upload started), or on `fallback` (the result) when that control stays disabled;
 * unless the operator has put it elsewhere meanwhile. */
export function refocus(control, fallback) {
  const now = document.activeElement;
  if (now && now !== document.body) return;
  (control && control.isConnected && !control.disabled ? control : fallback).focus();
}

/** Where a refused row is: "Row 3, field alpha_deg" (a whole file's fault: "File"). */
export function rowAndField(d) {
  return `${d.row !== null && d.row !== undefined ? `Row ${d.row}` : "File"}${d.field ? `, field ${d.field}` : ""}`;
}

/** The refused rows of an upload as a list, each `where(d)` (null: the message alone,
 * for messages that name their place themselves) and its message; `data-row` names the
 * row a preview highlights. */
export function rowErrorList(details, where = rowAndField) {
  return el(
    "ul",
    { class: "row-errors" },
    details.map((d) => {
      const at = where ? where(d) : null;
      const message = d.message || d.code || "invalid";
      return el("li", { "data-row": d.row ?? "", "data-field": d.field ?? null }, at ? `${at}: ${message}` : message);
    }),
  );
}

/** What the page says of an upload `r` (an `api()` answer that is not ok) of the
 * satellite's `stored` ("records", "element sets"): the server's message (or `message`,
 * the page's wording of it) and every refused row. An upload that got no answer may
 * have been stored or not: the operator checks before sending it again. */
export function uploadRefusal(r, { stored, message, where = rowAndField }) {
  if (r.status === 0) {
    return el(
      "p",
      { class: "error-box", role: "alert", "data-result": "error" },
      `The server cannot be reached; whether anything was stored is not known: check the satellite's ${stored} before uploading again.`,
    );
  }
  const e = r.error;
  return el(
    "div",
    { class: "error-box", role: "alert", "data-result": "error" },
    el("p", {}, `Upload rejected — nothing stored (HTTP ${r.status}, ${e.code}): ${message ?? e.message}`),
    e.details.length ? rowErrorList(e.details, where) : "",
  );
}
