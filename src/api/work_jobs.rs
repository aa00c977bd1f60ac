//! Long computations as jobs: one bounded runner for the simulations, prediction runs,
//! evaluations and nightly runs started over HTTP.
//!
//! [`WorkJobs::run`] is the one entry point. It registers a job (state `queued`), waits
//! for one of the slots of long computations when the work is heavy (the same
//! [`MAX_CONCURRENT_SIMULATIONS`] slots for every path), runs it with a [`Work`] handle
//! (state `running`, progress read from the handle) and keeps its outcome. The request
//! that started it waits up to `--sync-wait-ms`: a job done by then is answered exactly
//! as a plain request would be (and is not kept); otherwise the answer is
//! `202 Accepted` with `Location: /api/v1/jobs/{id}` and the job, which the client polls
//! (`GET /api/v1/jobs/{id}`), reads (`GET /api/v1/jobs/{id}/result`) or cancels
//! (`DELETE /api/v1/jobs/{id}`).
//!
//! A handler puts its long work behind the runner in a few lines (an evaluation, say):
//!
//! ```ignore
//! state.work_jobs.run("evaluation", Some(name), true, move |work| async move {
//!     let report = blocking(work, move |w| evaluate(&sat, &predictors, &records, mode, h, from, to, w))
//!         .await?
//!         .map_err(evaluation_error)?;
//!     JobOutput::json(StatusCode::OK, &report)
//! })
//! .await
//! ```
//!
//! **Cancellation.** While the request waits, a guard owns the job: when the request is
//! dropped (the request timeout answered 408, the client went away) the guard cancels the
//! handle, and the computation stops at its next check (every integrator step, every fit
//! evaluation). A shutdown cancels every job ([`WorkJobs::cancel_all`]). A cancelled job
//! ends in state `cancelled`.
//!
//! **Bounds.** At most [`MAX_ACTIVE_JOBS`] jobs are queued or running at once (beyond:
//! 503 `jobs_busy` with `Retry-After`); the last [`FINISHED_JOBS_KEPT`] finished jobs
//! are kept, in memory only (a restart forgets them; nightly jobs also have their stored
//! row, `GET /api/v1/jobs/{id}` with the row's integer id).

use std::collections::{HashMap, VecDeque};
use std::future::Future;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::body::Bytes;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use chrono::{DateTime, SecondsFormat, Utc};
use serde::Serialize;
use utoipa::ToSchema;

use super::error::{ApiError, ErrorDetail};
use super::simulations::MAX_CONCURRENT_SIMULATIONS;
use crate::work::Work;

/// Jobs queued or running at once; one more is refused with 503 `jobs_busy`.
pub const MAX_ACTIVE_JOBS: usize = 32;
/// Finished jobs kept for polling (the oldest is forgotten first).
pub const FINISHED_JOBS_KEPT: usize = 200;
/// Default of `--sync-wait-ms`: how long a request waits for its job before answering 202.
pub const DEFAULT_SYNC_WAIT_MS: u64 = 2000;
/// How often a queued job looks whether it was cancelled while it waits for a slot.
const QUEUED_CANCEL_POLL: Duration = Duration::from_millis(50);
/// Seconds a client is asked to wait (`Retry-After`) after a 503 `jobs_busy`.
pub const JOBS_BUSY_RETRY_AFTER_S: u64 = 5;

/// Where a job is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobState {
    /// Waiting for a slot.
    Queued,
    /// Computing.
    Running,
    /// Done; the result is at `result`.
    Succeeded,
    /// Ended with an error (`error`).
    Failed,
    /// Cancelled (by `DELETE`, a request timeout or a shutdown) before it ended.
    Cancelled,
}

impl JobState {
    fn is_finished(self) -> bool {
        matches!(
            self,
            JobState::Succeeded | JobState::Failed | JobState::Cancelled
        )
    }
}

/// A job's progress, as its computation last reported it.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct JobProgress {
    /// Fraction done, 0 ≤ f ≤ 1.
    pub fraction: f64,
    /// What it is doing ("eddy-current run", "predicting from 1993-08-02", …).
    pub stage: String,
}

/// A job of the runner (`GET /api/v1/jobs/{id}`).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct WorkJob {
    /// Job id (a string; stored nightly jobs have integer ids).
    pub id: String,
    /// `simulation`, `prediction`, `evaluation` or `nightly`.
    pub kind: String,
    /// The satellite it is for (none for a nightly run over every satellite).
    pub satellite: Option<String>,
    /// Where it is.
    pub state: JobState,
    /// Progress.
    pub progress: JobProgress,
    /// When it was accepted (UTC, RFC 3339).
    pub created_at: String,
    /// When it got its slot and started.
    pub started_at: Option<String>,
    /// When it ended.
    pub finished_at: Option<String>,
    /// Where the result is (`/api/v1/jobs/{id}/result`), once it succeeded or failed.
    pub result: Option<String>,
    /// Why it failed or was cancelled.
    pub error: Option<ErrorDetail>,
}

/// What a successful job answers: the status and JSON body a plain request would get.
#[derive(Debug, Clone)]
pub struct JobOutput {
    /// HTTP status of the answer (201 for a stored run, 200 …).
    pub status: StatusCode,
    /// JSON body.
    pub body: Bytes,
}

impl JobOutput {
    /// `value` serialized as the JSON body.
    pub fn json<T: Serialize>(status: StatusCode, value: &T) -> Result<JobOutput, ApiError> {
        let body = serde_json::to_vec(value).map_err(|e| ApiError::internal(&e))?;
        Ok(JobOutput {
            status,
            body: Bytes::from(body),
        })
    }

    fn into_response(self) -> Response {
        (
            self.status,
            [(
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/json"),
            )],
            self.body,
        )
            .into_response()
    }
}

/// The error of a cancelled computation (a job ended in state `cancelled`).
pub fn cancelled_error() -> ApiError {
    ApiError::new(
        StatusCode::SERVICE_UNAVAILABLE,
        "cancelled",
        "the computation was cancelled (by a client, the request time limit or a shutdown)",
    )
}

fn rfc3339(t: DateTime<Utc>) -> String {
    t.to_rfc3339_opts(SecondsFormat::Millis, true)
}

struct Entry {
    kind: &'static str,
    satellite: Option<String>,
    state: JobState,
    work: Work,
    created_at: DateTime<Utc>,
    started_at: Option<DateTime<Utc>>,
    finished_at: Option<DateTime<Utc>>,
    outcome: Option<Result<JobOutput, ApiError>>,
}

impl Entry {
    fn view(&self, id: &str) -> WorkJob {
        let p = self.work.progress();
        WorkJob {
            id: id.to_string(),
            kind: self.kind.to_string(),
            satellite: self.satellite.clone(),
            state: self.state,
            progress: JobProgress {
                fraction: p.fraction,
                stage: p.stage,
            },
            created_at: rfc3339(self.created_at),
            started_at: self.started_at.map(rfc3339),
            finished_at: self.finished_at.map(rfc3339),
            result: matches!(self.state, JobState::Succeeded | JobState::Failed)
                .then(|| format!("/api/v1/jobs/{id}/result")),
            error: match &self.outcome {
                Some(Err(e)) => Some(e.detail.clone()),
                _ => None,
            },
        }
    }
}

#[derive(Default)]
struct Registry {
    jobs: HashMap<String, Entry>,
    /// Ids of finished jobs, oldest first.
    finished: VecDeque<String>,
    next: u64,
}

/// Cancels a job's handle when dropped while armed (the request waiting for it went away).
struct CancelOnDrop {
    work: Option<Work>,
}

impl CancelOnDrop {
    fn disarm(&mut self) {
        self.work = None;
    }
}

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        if let Some(w) = self.work.take() {
            w.cancel();
        }
    }
}

/// The bounded job runner (cheap to clone; every clone is the same runner).
#[derive(Clone)]
pub struct WorkJobs {
    registry: Arc<Mutex<Registry>>,
    slots: Arc<tokio::sync::Semaphore>,
    sync_wait: Duration,
    /// Id prefix of this process (so that an id of an earlier process never names a job
    /// of this one).
    prefix: Arc<str>,
}

impl WorkJobs {
    /// A runner with [`MAX_CONCURRENT_SIMULATIONS`] slots whose requests wait up to
    /// `sync_wait` for their job; job ids start with `prefix`.
    pub fn new(sync_wait: Duration, prefix: &str) -> WorkJobs {
        WorkJobs {
            registry: Arc::default(),
            slots: Arc::new(tokio::sync::Semaphore::new(MAX_CONCURRENT_SIMULATIONS)),
            sync_wait,
            prefix: Arc::from(prefix),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Registry> {
        self.registry
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// The slots of long computations, for heavy work started outside a request (the
    /// nightly scheduler) so that the one bound holds for it too.
    pub fn slots(&self) -> Arc<tokio::sync::Semaphore> {
        Arc::clone(&self.slots)
    }

    /// Runs `compute` as a job of `kind` (see the module docs) and answers the request:
    /// the job's own answer when it ends within the sync wait, else 202 with `Location`.
    /// `heavy` work waits for one of the slots of long computations. `compute` gets the
    /// job's [`Work`] handle; a blocking computation goes through [`blocking`].
    pub async fn run<F, Fut>(
        &self,
        kind: &'static str,
        satellite: Option<String>,
        heavy: bool,
        compute: F,
    ) -> Result<Response, ApiError>
    where
        F: FnOnce(Work) -> Fut + Send + 'static,
        Fut: Future<Output = Result<JobOutput, ApiError>> + Send + 'static,
    {
        let work = Work::new();
        let id = {
            let mut reg = self.lock();
            let active = reg.jobs.values().filter(|e| !e.state.is_finished()).count();
            if active >= MAX_ACTIVE_JOBS {
                let mut r = ApiError::new(
                    StatusCode::SERVICE_UNAVAILABLE,
                    "jobs_busy",
                    format!(
                        "{active} long computations are queued or running (at most {MAX_ACTIVE_JOBS}); retry in {JOBS_BUSY_RETRY_AFTER_S} s"
                    ),
                )
                .into_response();
                r.headers_mut().insert(
                    header::RETRY_AFTER,
                    HeaderValue::from(JOBS_BUSY_RETRY_AFTER_S),
                );
                return Ok(r);
            }
            reg.next += 1;
            let id = format!("{}-{}", self.prefix, reg.next);
            reg.jobs.insert(
                id.clone(),
                Entry {
                    kind,
                    satellite,
                    state: JobState::Queued,
                    work: work.clone(),
                    created_at: Utc::now(),
                    started_at: None,
                    finished_at: None,
                    outcome: None,
                },
            );
            id
        };
        let (done_tx, mut done_rx) = tokio::sync::watch::channel(false);
        let runner = self.clone();
        let job_id = id.clone();
        let job_work = work.clone();
        tokio::spawn(async move {
            let outcome = runner
                .execute(&job_id, heavy, job_work.clone(), compute)
                .await;
            runner.finish(&job_id, &job_work, outcome);
            let _ = done_tx.send(true);
        });
        // The request owns the job while it waits: dropping it (408, a client gone)
        // cancels the computation.
        let mut guard = CancelOnDrop {
            work: Some(work.clone()),
        };
        let ended = tokio::time::timeout(self.sync_wait, done_rx.wait_for(|d| *d))
            .await
            .is_ok();
        guard.disarm();
        if ended {
            let mut reg = self.lock();
            if let Some(entry) = reg.jobs.remove(&id) {
                reg.finished.retain(|f| f != &id);
                return match entry.outcome {
                    Some(Ok(out)) => Ok(out.into_response()),
                    Some(Err(e)) => Err(e),
                    None => Err(cancelled_error()),
                };
            }
        }
        let view = self.get(&id).ok_or_else(cancelled_error)?;
        let mut response = (StatusCode::ACCEPTED, axum::Json(&view)).into_response();
        if let Ok(v) = HeaderValue::from_str(&format!("/api/v1/jobs/{id}")) {
            response.headers_mut().insert(header::LOCATION, v);
        }
        Ok(response)
    }

    async fn execute<F, Fut>(
        &self,
        id: &str,
        heavy: bool,
        work: Work,
        compute: F,
    ) -> Result<JobOutput, ApiError>
    where
        F: FnOnce(Work) -> Fut + Send + 'static,
        Fut: Future<Output = Result<JobOutput, ApiError>> + Send + 'static,
    {
        let _permit = if heavy {
            let slots = Arc::clone(&self.slots);
            tokio::select! {
                permit = slots.acquire_owned() => Some(permit.map_err(|e| ApiError::internal(&e))?),
                () = cancelled(&work) => return Err(cancelled_error()),
            }
        } else {
            None
        };
        work.check().map_err(|_| cancelled_error())?;
        {
            let mut reg = self.lock();
            if let Some(e) = reg.jobs.get_mut(id) {
                e.state = JobState::Running;
                e.started_at = Some(Utc::now());
            }
        }
        compute(work).await
    }

    fn finish(&self, id: &str, work: &Work, outcome: Result<JobOutput, ApiError>) {
        let mut reg = self.lock();
        let Some(entry) = reg.jobs.get_mut(id) else {
            return;
        };
        // A computation that ended before it saw its cancel has succeeded (its result may
        // be stored); an error after a cancel is the cancel's.
        entry.state = match &outcome {
            Ok(_) => JobState::Succeeded,
            Err(e) if e.detail.code == "cancelled" => JobState::Cancelled,
            Err(_) if work.is_cancelled() => JobState::Cancelled,
            Err(_) => JobState::Failed,
        };
        entry.outcome = Some(match (entry.state, outcome) {
            (JobState::Cancelled, _) => Err(cancelled_error()),
            (_, o) => o,
        });
        entry.finished_at = Some(Utc::now());
        reg.finished.push_back(id.to_string());
        while reg.finished.len() > FINISHED_JOBS_KEPT {
            if let Some(old) = reg.finished.pop_front() {
                reg.jobs.remove(&old);
            }
        }
    }

    /// The job `id`, if this runner knows it.
    pub fn get(&self, id: &str) -> Option<WorkJob> {
        self.lock().jobs.get(id).map(|e| e.view(id))
    }

    /// The answer of a finished job: `Some(Ok)` for a success, `Some(Err)` for its error;
    /// `None` for an unknown job. An unfinished or cancelled job is a 409.
    pub fn result(&self, id: &str) -> Option<Result<Response, ApiError>> {
        let reg = self.lock();
        let entry = reg.jobs.get(id)?;
        Some(match (&entry.state, &entry.outcome) {
            (JobState::Succeeded, Some(Ok(out))) => Ok(JobOutput {
                status: StatusCode::OK,
                body: out.body.clone(),
            }
            .into_response()),
            (JobState::Failed, Some(Err(e))) => Err(e.clone()),
            (JobState::Cancelled, _) => Err(ApiError::new(
                StatusCode::CONFLICT,
                "job_cancelled",
                format!("job {id} was cancelled; it has no result"),
            )),
            _ => Err(ApiError::new(
                StatusCode::CONFLICT,
                "job_not_finished",
                format!(
                    "job {id} is {}; poll /api/v1/jobs/{id} until it ends",
                    match entry.state {
                        JobState::Queued => "queued",
                        _ => "running",
                    }
                ),
            )),
        })
    }

    /// Cancels the job `id` and waits up to `wait` for it to stop. `None`: unknown job;
    /// `Some(Err)`: it had already ended (409).
    pub async fn cancel(&self, id: &str, wait: Duration) -> Option<Result<WorkJob, ApiError>> {
        {
            let reg = self.lock();
            let entry = reg.jobs.get(id)?;
            if entry.state.is_finished() {
                return Some(Err(ApiError::new(
                    StatusCode::CONFLICT,
                    "job_finished",
                    format!("job {id} has already ended"),
                )));
            }
            entry.work.cancel();
        }
        let deadline = tokio::time::Instant::now() + wait;
        loop {
            let view = self.get(id)?;
            if view.state.is_finished() || tokio::time::Instant::now() >= deadline {
                return Some(Ok(view));
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    /// Cancels every queued and running job (at shutdown).
    pub fn cancel_all(&self) {
        let reg = self.lock();
        for e in reg.jobs.values() {
            if !e.state.is_finished() {
                e.work.cancel();
            }
        }
    }

    /// Jobs queued or running now.
    pub fn active(&self) -> usize {
        self.lock()
            .jobs
            .values()
            .filter(|e| !e.state.is_finished())
            .count()
    }
}

/// Resolves once `work` is cancelled (polled every [`QUEUED_CANCEL_POLL`]).
async fn cancelled(work: &Work) {
    while !work.is_cancelled() {
        tokio::time::sleep(QUEUED_CANCEL_POLL).await;
    }
}

/// Runs a blocking computation on the blocking pool with the job's handle; a panic or a
/// lost thread is a 500.
pub async fn blocking<T, F>(work: Work, f: F) -> Result<T, ApiError>
where
    T: Send + 'static,
    F: FnOnce(&Work) -> T + Send + 'static,
{
    tokio::task::spawn_blocking(move || f(&work))
        .await
        .map_err(|e| ApiError::internal(&e))
}
