// Record upload: paste or choose a CSV, review it, confirm; the API validates every row
// and either stores all of them or none, naming each bad row.

import { api, clear, el, ensureToken, initHeader, lockForm, plural, refocus, uploadRefusal } from "./common.js";
import { loadSatellites } from "./data.js";

initHeader();

const $ = (id) => document.getElementById(id);
const form = $("upload-form");
const text = $("up-text");
const preview = $("up-preview");
const result = $("up-result");
const confirmBtn = $("up-confirm");
// What Check read: {satellite, header, rows, body, contentType}. An upload sends and
// reports the one it took when it started, whatever is checked meanwhile.
let checked = null;
let uploading = false;

main();

async function main() {
  const r = await loadSatellites();
  const select = $("up-sat");
  const wanted = new URLSearchParams(location.search).get("name");
  for (const s of r.list) select.append(el("option", { value: s.name, selected: s.name === wanted }, s.name));
  if (!r.ok) result.replaceChildren(el("p", { class: "error-box", role: "alert" }, r.error.message));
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

function check() {
  if (uploading) return;
  const csv = text.value;
  const satellite = $("up-sat").value;
  clear(result).append(el("p", { class: "muted" }, "Nothing uploaded yet."));
  const rows = parseCsv(csv);
  clear(preview);
  if (rows.length < 2) {
    preview.append(el("p", { class: "error-box", role: "alert" }, "Need a header row and at least one record."));
    confirmBtn.disabled = true;
    return;
  }
  const header = rows[0].map((h) => h.trim());
  const missing = ["date", "alpha_deg", "delta_deg", "w_rpm"].filter((c) => !header.includes(c));
  if (missing.length) {
    preview.append(el("p", { class: "error-box", role: "alert" }, `The header row lacks: ${missing.join(", ")}.`));
    confirmBtn.disabled = true;
    return;
  }
  checked = { satellite, header, rows: rows.slice(1), body: csv, contentType: "text/csv" };
  renderPreview(checked);
  confirmBtn.disabled = false;
}

function renderPreview(view, errors = []) {
  clear(preview);
  const { rows, header, satellite } = view;
  const byRow = new Map();
  for (const e of errors) if (e.row !== null && e.row !== undefined) byRow.set(Number(e.row), e);
  preview.append(
    el("p", {}, `${rows.length} record${rows.length === 1 ? "" : "s"} for `, el("strong", {}, satellite), ". The server checks every row; if any row is bad, nothing is stored."),
  );
  const thead = el("thead", {}, el("tr", {}, el("th", { scope: "col" }, "Row"), header.map((h) => el("th", { scope: "col" }, h))));
  const tbody = el("tbody");
  rows.slice(0, 200).forEach((r, i) => {
    const n = i + 1;
    const err = byRow.get(n);
    const tr = el("tr", { class: err ? "row-error" : null, "data-row": String(n) }, el("td", {}, String(n)));
    header.forEach((h, j) => tr.append(el("td", { class: err && err.field === h ? "cell-error" : null }, r[j] ?? "")));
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
    result.append(
      el(
        "div",
        { class: "card warning", role: "status", "data-result": "warnings" },
        el("p", {}, `${plural(jumping, "stored record")} jump${jumping === 1 ? "s" : ""} from a neighbour beyond ${satellite}'s tolerances:`),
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
