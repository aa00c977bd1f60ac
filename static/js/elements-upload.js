// Orbital element-set upload (TLE or CCSDS OMM): the format is recognised from the text
// unless chosen; the server checks every set and stores all or none, naming the line
// (TLE) or keyword (OMM) at fault.

import { api, clear, el, ensureToken, lockForm, plural, refocus, uploadRefusal } from "./common.js";
import { NO_SATELLITE, satellites } from "./upload.js";

const $ = (id) => document.getElementById(id);
const form = $("el-form");
const out = $("el-result");
let uploading = false;

/** The Content-Type of a text: JSON, XML, OMM KVN, else TLE. */
export function elementsContentType(text) {
  const t = text.replace(/^\uFEFF/, "").trimStart();
  if (t.startsWith("{") || t.startsWith("[")) return "application/json";
  if (t.startsWith("<")) return "application/xml";
  if (/^\s*CCSDS_OMM_VERS/m.test(t)) return "text/x-ccsds-omm-kvn";
  return "text/plain";
}

// No satellite on the server: nothing to upload element sets for.
satellites.then((r) => {
  if (r.ok && r.list.length === 0) {
    lockForm(form, true);
    clear(out).append(el("p", { class: "error-box", role: "alert", "data-result": "no-satellite" }, NO_SATELLITE));
  }
});

$("el-file").addEventListener("change", async (ev) => {
  const file = ev.target.files && ev.target.files[0];
  if (file) $("el-text").value = await file.text();
});

form.addEventListener("submit", async (ev) => {
  ev.preventDefault();
  // One upload at a time: a double click sends the sets once.
  if (uploading) return;
  const text = $("el-text").value;
  const satellite = $("up-sat").value;
  const chosen = $("el-format").value;
  const focused = document.activeElement;
  uploading = true;
  lockForm(form, true);
  try {
    if (!satellite) {
      const r = await satellites;
      clear(out).append(el("p", { class: "error-box", role: "alert" }, r.ok && r.list.length === 0 ? NO_SATELLITE : "Choose the satellite above first."));
      return;
    }
    if (!text.trim()) {
      clear(out).append(el("p", { class: "error-box", role: "alert" }, "Paste or choose element sets first."));
      return;
    }
    const token = await ensureToken();
    if (!token) {
      clear(out).append(el("p", { class: "error-box", role: "alert" }, "An operator token is needed to upload element sets."));
      return;
    }
    const contentType = chosen === "auto" ? elementsContentType(text) : chosen;
    clear(out).append(el("p", { class: "muted" }, "Uploading…"));
    const r = await api(`/satellites/${encodeURIComponent(satellite)}/elements`, { method: "POST", body: text, contentType, auth: true });
    clear(out);
    if (r.ok) {
      const d = r.data;
      out.append(
        el(
          "p",
          { class: "ok-box", role: "status", "data-result": "ok" },
          `Stored ${plural(d.inserted, "new element set")} for ${satellite} (${d.replaced} replaced${d.repeated ? `, ${d.repeated} repeated in the file and taken once` : ""}); ${satellite} now has ${plural(d.element_set_count, "element set")}.`,
        ),
      );
      return;
    }
    // The server's element-set messages name their line (TLE) or message and keyword
    // (OMM) themselves: "line 2: checksum is '8', …", "OMM 1, EPOCH: missing".
    out.append(uploadRefusal(r, { stored: "element sets", where: null }));
  } finally {
    uploading = false;
    // still locked when the server has no satellite
    const r = await satellites;
    if (!(r.ok && r.list.length === 0)) lockForm(form, false);
    refocus(focused, out);
  }
});
