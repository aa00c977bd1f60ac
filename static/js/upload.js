// Record upload: paste or choose a CSV or a JSON array of records, review it, confirm;
// the API validates every row and either stores all of them or none, naming each bad row.

import { api, clear, el, ensureToken, initHeader, lockForm, plural, refocus, rowErrorList, uploadRefusal } from "./common.js";
import { loadSatellites } from "./data.js";

initHeader();

const $ = (id) => document.getElementById(id);
const form = $("upload-form");
const select = $("up-sat");
const text = $("up-text");
const preview = $("up-preview");
const result = $("up-result");
const confirmBtn = $("up-confirm");
// What Check read: {satellite, header, rows, body, contentType}. An upload sends and
// reports the one it took when it started, whatever is checked meanwhile.
let checked = null;
let uploading = false;

/** What the page says when the server has no satellite (both forms stay locked). */
export const NO_SATELLITE = "No satellite is configured yet: create a satellite first (an admin's POST /api/v1/satellites), then upload its records and element sets here.";

/** The satellites the page offers, once read (`{ok, list}`): the element-set form, which
 * uploads for the satellite chosen here, waits for them too. */
export const satellites = main();

async function main() {
  const r = await loadSatellites();
  const wanted = new URLSearchParams(location.search).get("name");
  const known = r.list.some((s) => s.name === wanted);
  // A name the server does not know (or no satellite at all) selects none: the operator
  // chooses, rather than uploading to the first satellite unawares.
  if ((wanted !== null && !known) || r.list.length === 0) select.append(el("option", { value: "", selected: true, disabled: true }, "choose a satellite"));
  for (const s of r.list) select.append(el("option", { value: s.name, selected: s.name === wanted }, s.name));
  if (!r.ok) result.replaceChildren(el("p", { class: "error-box", role: "alert" }, r.error.message));
  else if (r.list.length === 0) {
    lock(true);
    preview.replaceChildren(el("p", { class: "error-box", role: "alert", "data-result": "no-satellite" }, NO_SATELLITE));
  } else if (wanted !== null && !known) {
    const note = el("p", { class: "error-box", role: "alert", id: "up-sat-unknown" }, `Unknown satellite “${wanted}” in the page's address: choose one of ${r.list.map((s) => s.name).join(", ")}.`);
    select.after(note);
    select.addEventListener("change", () => note.remove(), { once: true });
  }
  $("up-file").addEventListener("change", async (ev) => {
    const file = ev.target.files && ev.target.files[0];
    if (!file) return;
    text.value = await file.text();
    invalidate();
  });
  text.addEventListener("input", invalidate);
  select.addEventListener("change", invalidate);
  form.addEventListener("submit", (ev) => {
    ev.preventDefault();
    check();
  });
  confirmBtn.addEventListener("click", upload);
  document.body.dataset.ready = "true";
  return r;
}

/** Locks the records form and Confirm while an upload runs (`busy`), or unlocks them:
 * Confirm then only for records checked and not yet stored. */
function lock(busy) {
  lockForm(form, busy);
  confirmBtn.disabled = busy || !checked;
}

function invalidate() {
  if (checked) {
    checked = null;
    confirmBtn.disabled = true;
    clear(preview).append(el("p", { class: "muted" }, "Changed — press Check again."));
  }
}

/**
 * The records CSV as the server reads it (`src/input/records_csv.rs`, the `csv` crate
 * with `#` comments): the records in order, the header first, each a list of raw
 * fields, so that data record n (1-based, after the header) is the row n the server
 * names. A record ends at CRLF, LF or CR; an empty line is no record; a `#` as the first
 * character of a record starts a comment that runs to the next LF (after leading
 * whitespace or inside a field it is text); a quote opens a quoted field only as a
 * field's first character (quoted fields may hold commas, line ends and doubled
 * quotes), elsewhere it is text. A line of blanks is a record (of one field), as it is
 * to the server.
 */
export function parseCsv(src) {
  const rows = [];
  let row = [];
  let field = "";
  // record: between records (blank lines and comments are skipped there); field: at
  // a field's first character; text: in an unquoted field; quoted: in a quoted field;
  // closed: after a quote in a quoted field; comment: in a comment line.
  let at = "record";
  const endField = () => {
    row.push(field);
    field = "";
  };
  const endRecord = () => {
    endField();
    rows.push(row);
    row = [];
    at = "record";
  };
  for (let i = 0; i < src.length; i++) {
    const ch = src[i];
    if (at === "comment") {
      if (ch === "\n") at = "record";
      continue;
    }
    if (at === "record") {
      if (ch === "\n" || ch === "\r") continue;
      if (ch === "#") {
        at = "comment";
        continue;
      }
      at = "field";
    }
    if (at === "quoted") {
      if (ch === '"') at = "closed";
      else field += ch;
      continue;
    }
    if (at === "closed" && ch === '"') {
      field += '"';
      at = "quoted";
      continue;
    }
    if (at === "field" && ch === '"') {
      at = "quoted";
      continue;
    }
    if (ch === ",") {
      endField();
      at = "field";
    } else if (ch === "\n" || ch === "\r") {
      if (ch === "\r" && src[i + 1] === "\n") i++;
      endRecord();
    } else {
      field += ch;
      at = "text";
    }
  }
  if (at !== "record" && at !== "comment") endRecord();
  return rows;
}

/** The required columns of a records CSV (`CSV_REQUIRED` of `src/input/records_csv.rs`). */
const REQUIRED = ["date", "alpha_deg", "delta_deg", "w_rpm"];

/**
 * Records as the page previews them and the server will read them: a JSON array of
 * records (`application/json`) when the first character that is not white space is `[`
 * or `{` (as `spinaxis records import` tells them), else a records CSV (`text/csv`).
 * `{header, rows, body, contentType}`, each row its cells in the header's order and row n
 * (1-based) the row n the server names; with `refusal` (and `errors`, the rows at fault)
 * when the server would refuse the whole text, in the server's words where it has them.
 */
export function readRecords(src) {
  const t = src.replace(/^\uFEFF/, "").trimStart();
  return t.startsWith("[") || t.startsWith("{") ? readJson(src, t) : readCsv(src);
}

function readCsv(src) {
  const rows = parseCsv(src);
  if (rows.length < 2) return { refusal: "Need a header row and at least one record." };
  // The server trims every name and value, and matches names as they are (case included).
  const header = rows[0].map((h) => h.trim());
  if (header.length === 1 && header[0].includes(";")) {
    return {
      refusal: "The header separates its columns with ';' (a spreadsheet's export in a locale with decimal commas): export the file with ',' between columns and '.' in numbers.",
    };
  }
  const missing = REQUIRED.filter((c) => !header.includes(c));
  if (missing.length) {
    const cased = missing.map((c) => [header.find((h) => h.toLowerCase() === c), c]).filter(([h]) => h !== undefined);
    const note = cased.length ? ` Column names are case-sensitive: ${cased.map(([h, c]) => `“${h}” is not “${c}”`).join(", ")}.` : "";
    return { refusal: `The header row lacks: ${missing.join(", ")}.${note}` };
  }
  const data = rows.slice(1);
  const view = { header, rows: data, body: src, contentType: "text/csv" };
  const errors = [];
  data.forEach((r, i) => {
    if (r.length !== header.length) errors.push({ row: i + 1, field: null, message: `${plural(r.length, "field")} where the header has ${plural(header.length, "column")}` });
  });
  if (errors.length) {
    const n = errors.length;
    return { ...view, errors, refusal: `${plural(n, "row")} ${n === 1 ? "does" : "do"} not have the header's ${header.length} columns; the server would store nothing:` };
  }
  return view;
}

/** A JSON array of records (README "API": the fields of `RecordDto`); the columns of the
 * preview are the records' fields in the order they first appear. */
function readJson(src, t) {
  let data;
  try {
    data = JSON.parse(t);
  } catch (err) {
    return { refusal: `The text starts as JSON but is not JSON: ${err.message}.` };
  }
  if (!Array.isArray(data)) return { refusal: 'The records of a JSON upload are an array, [{"date": …, "alpha_deg": …}, …]: this is one object; put it between [ and ].' };
  if (data.length === 0) return { refusal: "The JSON array holds no record." };
  const isRecord = (r) => r !== null && typeof r === "object" && !Array.isArray(r);
  const header = [];
  for (const r of data) if (isRecord(r)) for (const k of Object.keys(r)) if (!header.includes(k)) header.push(k);
  const cell = (v) => (v === undefined || v === null ? "" : typeof v === "object" ? JSON.stringify(v) : String(v));
  const rows = data.map((r) => header.map((k) => cell(isRecord(r) ? r[k] : undefined)));
  return { header, rows, body: src, contentType: "application/json" };
}

function check() {
  if (uploading) return;
  const satellite = select.value;
  clear(result).append(el("p", { class: "muted" }, "Nothing uploaded yet."));
  checked = null;
  confirmBtn.disabled = true;
  clear(preview);
  if (!satellite) {
    preview.append(el("p", { class: "error-box", role: "alert" }, "Choose the satellite first."));
    return;
  }
  const read = readRecords(text.value);
  if (read.refusal) {
    if (read.rows) renderPreview({ ...read, satellite }, read.errors);
    preview.prepend(el("div", { class: "error-box", role: "alert", "data-result": "refused" }, el("p", {}, read.refusal), read.errors ? rowErrorList(read.errors) : ""));
    return;
  }
  checked = { ...read, satellite };
  renderPreview(checked);
  confirmBtn.disabled = false;
}

function renderPreview(view, errors = []) {
  clear(preview);
  const { rows, header, satellite } = view;
  const byRow = new Map();
  for (const e of errors) if (e.row !== null && e.row !== undefined) byRow.set(Number(e.row), e);
  // A JSON record's field inside an object (`elements.a_m`) is in the object's column.
  const isField = (err, h) => Boolean(err && err.field) && (err.field === h || String(err.field).startsWith(`${h}.`));
  preview.append(
    el("p", {}, `${plural(rows.length, "record")} for `, el("strong", {}, satellite), ". The server checks every row; if any row is bad, nothing is stored."),
  );
  const thead = el("thead", {}, el("tr", {}, el("th", { scope: "col" }, "Row"), header.map((h) => el("th", { scope: "col" }, h))));
  const tbody = el("tbody");
  rows.slice(0, 200).forEach((r, i) => {
    const n = i + 1;
    const err = byRow.get(n);
    const tr = el("tr", { class: err ? "row-error" : null, "data-row": String(n) }, el("td", {}, String(n)));
    header.forEach((h, j) => tr.append(el("td", { class: isField(err, h) ? "cell-error" : null }, r[j] ?? "")));
    tbody.append(tr);
  });
  preview.append(el("div", { class: "table-wrap" }, el("table", { id: "preview-table" }, thead, tbody)));
  if (rows.length > 200) preview.append(el("p", { class: "muted" }, `… and ${rows.length - 200} more rows.`));
}

/** The server's 409 for dates already stored names the API's query parameter; on this
 * page the operator ticks the box instead (its label, as the page shows it). */
function replaceHint(message) {
  const hint = `tick “${$("up-replace").closest("label").textContent.trim()}” to replace them`;
  const said = message.replace(/use \?on_conflict=replace to replace them/, hint);
  return said === message ? `${message} (${hint})` : said;
}

async function upload() {
  if (!checked || uploading) return;
  const sent = checked;
  const replace = $("up-replace").checked;
  const focused = document.activeElement;
  uploading = true;
  lock(true);
  try {
    const token = await ensureToken();
    if (!token) {
      clear(result).append(el("p", { class: "error-box", role: "alert" }, "An operator token is needed to upload records."));
      return;
    }
    clear(result).append(el("p", { class: "muted" }, "Uploading…"));
    const q = replace ? "?on_conflict=replace" : "";
    const r = await api(`/satellites/${encodeURIComponent(sent.satellite)}/records${q}`, { method: "POST", body: sent.body, contentType: sent.contentType, auth: true });
    clear(result);
    if (r.ok) {
      showStored(r.data, sent);
      if (checked === sent) {
        renderPreview(sent);
        checked = null;
      }
      return;
    }
    result.append(uploadRefusal(r, { stored: "records", message: r.status === 409 ? replaceHint(r.error.message) : undefined }));
    if (checked === sent) renderPreview(sent, r.error.details);
  } finally {
    uploading = false;
    lock(false);
    refocus(focused, result);
  }
}

/** The 201 of an upload of `sent`'s records: how many were stored, and the records stored
 * although they jump from a neighbour. */
function showStored(data, sent) {
  const satellite = sent.satellite;
  const n = countStored(data, sent.rows.length);
  const replaced = data && typeof data.replaced === "number" && data.replaced > 0 ? ` (${data.replaced} replaced)` : "";
  const total = data && typeof data.record_count === "number" ? ` ${satellite} now has ${plural(data.record_count, "record")}.` : "";
  result.append(
    el("p", { class: "ok-box", role: "status", "data-result": "ok" }, `Stored ${plural(n, "new record")} for ${satellite}${replaced}.${total} `, el("a", { href: `/satellite.html?name=${encodeURIComponent(satellite)}` }, "Open the charts")),
  );
  // Records stored although their axis or spin rate jumps from a neighbour beyond the
  // tolerances without a manoeuvre mark (the nightly `unmarked_jump` rule, said now).
  const warnings = data && Array.isArray(data.warnings) ? data.warnings : [];
  if (warnings.length) {
    // a record in error jumps from both neighbours: two warnings, one record
    const jumping = new Set(warnings.map((w) => w.date)).size;
    // The server lists the first 100 warnings of a long file, and how many there were.
    const more = typeof data.total_warnings === "number" && data.total_warnings > warnings.length ? data.total_warnings : null;
    const head = more === null
      ? `${plural(jumping, "stored record")} jump${jumping === 1 ? "s" : ""} from a neighbour beyond ${satellite}'s tolerances:`
      : `${more} jumps from a neighbour beyond ${satellite}'s tolerances among the stored records; the first ${warnings.length}:`;
    result.append(
      el(
        "div",
        { class: "card warning", role: "status", "data-result": "warnings" },
        el("p", {}, head),
        el(
          "ul",
          { class: "row-warnings" },
          warnings.map((w) => el("li", { "data-date": w.date }, `${w.message}; ${w.hint}.`)),
        ),
      ),
    );
  }
}

function countStored(data, fallback) {
  if (data && typeof data === "object") {
    for (const k of ["inserted", "stored", "count", "created", "imported"]) if (typeof data[k] === "number") return data[k];
    if (Array.isArray(data)) return data.length;
  }
  return fallback;
}
