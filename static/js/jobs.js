// Long computations the server answers with 202: a job to poll (progress fraction and
// stage) and to cancel. One panel per job: a progress bar, the stage, a Cancel button.

import { api, el, ensureToken, normaliseError } from "./common.js";

/** How often a running job is polled (ms). */
const POLL_MS = 400;
/** Longest wait between two attempts after failed ones when the server names no
 * `Retry-After` (ms): the wait doubles from `POLL_MS` up to this. */
const MAX_BACKOFF_MS = 5000;
/** How long the answers about a job may keep failing before the panel stops following
 * it (ms). The job itself goes on in the server; only this page loses sight of it. */
const GIVE_UP_MS = 60000;

const ENDED = ["succeeded", "failed", "cancelled"];

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

/** Whether asking again may get another answer: no answer at all (the network, the
 * server restarting), a 5xx (a busy store, a proxy in front of a server that is
 * starting), 408 or 429. */
function transient(r) {
  return r.status === 0 || r.status >= 500 || r.status === 408 || r.status === 429;
}

/** The wait a failed answer asks for (`Retry-After`: seconds or an HTTP date) in ms, or
 * null when it names none. */
function retryAfterMs(r) {
  const v = r.headers && r.headers.get("Retry-After");
  if (!v) return null;
  if (/^\s*\d+\s*$/.test(v)) return Number(v) * 1000;
  const t = Date.parse(v);
  return Number.isNaN(t) ? null : Math.max(0, t - Date.now());
}

/**
 * `GET path`, asked again after each transient failure: after the `Retry-After` the
 * server names, else after a wait doubling from `POLL_MS` to `MAX_BACKOFF_MS`. Resolves
 * with the first answer that is not transient, or with the last failed one (`gaveUp`
 * set) once failures have lasted `GIVE_UP_MS`. `onRetry(r, waitMs)` hears of each retry.
 */
async function getPatiently(path, onRetry) {
  let since = null;
  let backoff = POLL_MS;
  for (;;) {
    const r = await api(path);
    if (!transient(r)) return r;
    if (since === null) since = Date.now();
    const left = since + GIVE_UP_MS - Date.now();
    if (left <= 0) return { ...r, gaveUp: true };
    const wait = Math.min(retryAfterMs(r) ?? backoff, left);
    backoff = Math.min(backoff * 2, MAX_BACKOFF_MS);
    onRetry(r, wait);
    await sleep(wait);
  }
}

const answerName = (r) => (r.status ? `HTTP ${r.status} ${r.error.code}` : "no answer");

/** Why the panel stopped following job `id` on the failed poll `r` (not an end of the
 * job: it may still be running). */
function unfollowedError(r, id) {
  if (r.gaveUp) {
    return { code: "job_unfollowed", message: `No answer about job ${id} for ${GIVE_UP_MS / 1000} s (${answerName(r)}: ${r.error.message}); it may still be running — GET /api/v1/jobs/${id} tells later.`, field: null, row: null, details: [] };
  }
  if (r.status === 404) {
    // The server forgets only finished jobs (it keeps the last ones): this one has ended,
    // but how is no longer known.
    return { code: "job_forgotten", message: `The server no longer knows job ${id} (${r.error.message}): it has ended, its outcome is unknown.`, field: null, row: null, details: [] };
  }
  // Another 4xx (400 for an id the server does not accept, 401/403 from a proxy in front
  // of it) answers the poll, not the job: asking again gets the same answer, so the panel
  // stops polling, but it says nothing of the job, which the operator is told may still
  // be running rather than that it failed.
  return { code: "job_unfollowed", message: `Polling job ${id} was refused (${answerName(r)}: ${r.error.message}); the job may still be running.`, field: null, row: null, details: [] };
}

/**
 * Shows the job `job` (the body of a 202) inside `container` and polls it until it ends.
 * Resolves with `{ job, result, error }`: the last state of the job seen; when it
 * succeeded, its result body (`GET /jobs/{id}/result`: what the request would have
 * answered had it ended in time); otherwise (and when that result cannot be read) why
 * there is none, as a normalised API error: the job's own error when it failed or was
 * cancelled, or why the panel stopped following it (then `job.state` is not an end and
 * the job may still be running). A failed poll is asked again (see `getPatiently`). The
 * panel's Cancel button sends `DELETE /jobs/{id}` and shows a refusal.
 */
export async function watchJob(job, container) {
  const path = `/jobs/${encodeURIComponent(job.id)}`;
  const bar = el("progress", { max: "1", value: "0", class: "job-progress", "aria-label": "progress" });
  const stage = el("span", { class: "job-stage muted" });
  const cancel = el("button", { type: "button", class: "btn job-cancel", text: "Cancel" });
  const note = el("span", { class: "job-note muted", role: "status" });
  const cancelError = el("span", { class: "job-cancel-error error", role: "alert" });
  const panel = el("div", { class: "job-panel", dataset: { jobId: job.id, state: job.state } }, bar, " ", stage, " ", cancel, " ", cancelError, " ", note);
  container.replaceChildren(panel);
  container.hidden = false;
  cancel.addEventListener("click", async () => {
    cancel.disabled = true;
    cancel.textContent = "Cancelling…";
    cancelError.textContent = "";
    await ensureToken();
    const r = await api(path, { method: "DELETE", auth: true });
    if (r.ok) return;
    // Not cancelled (no operator token, the job already ended or runs in another
    // process, no answer): the job goes on as the polls show; say why and let the
    // operator try again.
    cancelError.textContent = `Not cancelled (${answerName(r)}): ${r.error.message}`;
    cancel.disabled = false;
    cancel.textContent = "Cancel";
  });
  const show = (j) => {
    const f = Number(j.progress && j.progress.fraction) || 0;
    bar.value = f;
    stage.textContent = `${Math.round(f * 100)} % · ${j.state}${j.progress && j.progress.stage ? ` · ${j.progress.stage}` : ""}`;
    panel.dataset.state = j.state;
  };
  const retrying = (r, waitMs) => {
    panel.dataset.retrying = "true";
    note.textContent = `${answerName(r)}: ${r.error.message} — asking again in ${Math.max(1, Math.round(waitMs / 1000))} s.`;
  };
  const answered = () => {
    delete panel.dataset.retrying;
    note.textContent = "";
  };
  show(job);
  let current = job;
  let error = null;
  while (!ENDED.includes(current.state)) {
    await sleep(POLL_MS);
    const r = await getPatiently(path, retrying);
    answered();
    if (!r.ok) {
      error = unfollowedError(r, job.id);
      panel.dataset.state = "unfollowed";
      note.textContent = error.message;
      break;
    }
    current = r.data;
    show(current);
  }
  cancel.hidden = true;
  cancelError.textContent = "";
  let result = null;
  if (current.state === "succeeded") {
    const r = await getPatiently(`${path}/result`, retrying);
    answered();
    if (r.ok) result = r.data;
    else error = r.error;
  } else if (current.state === "failed" || current.state === "cancelled") {
    // The job's own error; its `/result` answers the same error (with its status, a 503
    // `store_busy` included, which must not be taken for a busy poll and asked again).
    error = current.error ? normaliseError({ error: current.error }, 0) : { code: current.state, message: `The job ${current.state}.`, field: null, row: null, details: [] };
  }
  return { job: current, result, error };
}
