// Long computations the server answers with 202: a job to poll (progress fraction and
// stage) and to cancel. One panel per job: a progress bar, the stage, a Cancel button.

import { api, el } from "./common.js";

/** How often a running job is polled (ms). */
const POLL_MS = 400;

/**
 * Shows the job `job` (the body of a 202) inside `container` and polls it until it ends.
 * Resolves with `{ job, result }`: the final job and, when it succeeded, its result body
 * (`GET /jobs/{id}/result`). The panel's Cancel button sends `DELETE /jobs/{id}`.
 */
export async function watchJob(job, container) {
  const bar = el("progress", { max: "1", value: "0", class: "job-progress", "aria-label": "progress" });
  const stage = el("span", { class: "job-stage muted" });
  const cancel = el("button", { type: "button", class: "btn job-cancel", text: "Cancel" });
  const panel = el("div", { class: "job-panel", dataset: { jobId: job.id, state: job.state } }, bar, " ", stage, " ", cancel);
  container.replaceChildren(panel);
  container.hidden = false;
  cancel.addEventListener("click", async () => {
    cancel.disabled = true;
    cancel.textContent = "Cancelling…";
    await api(`/jobs/${encodeURIComponent(job.id)}`, { method: "DELETE", auth: true });
  });
  const show = (j) => {
    const f = Number(j.progress && j.progress.fraction) || 0;
    bar.value = f;
    stage.textContent = `${Math.round(f * 100)} % · ${j.state}${j.progress && j.progress.stage ? ` · ${j.progress.stage}` : ""}`;
    panel.dataset.state = j.state;
  };
  show(job);
  let current = job;
  while (!["succeeded", "failed", "cancelled"].includes(current.state)) {
    await new Promise((resolve) => setTimeout(resolve, POLL_MS));
    const r = await api(`/jobs/${encodeURIComponent(job.id)}`);
    if (!r.ok) {
      // Unknown (its job was dropped from the kept ones) or unreadable: the last answer.
      current = { ...current, state: "failed", error: r.error };
      break;
    }
    current = r.data;
    show(current);
  }
  cancel.hidden = true;
  let result = null;
  if (current.state === "succeeded") {
    const r = await api(`/jobs/${encodeURIComponent(job.id)}/result`);
    if (r.ok) result = r.data;
  }
  return { job: current, result };
}
