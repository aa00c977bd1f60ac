//! Long computations as jobs: one bounded runner for the simulations, prediction runs,
//! evaluations and nightly runs started over HTTP.
//!
//! [`WorkJobs::run`] is the one entry point. It registers a job (state `queued`), waits
//! for one of the slots of long computations when the work is heavy (the same
//! [`MAX_CONCURRENT_SIMULATIONS`] shared slots for the simulations, prediction runs and
//! evaluations of every path; the nightly runs, over HTTP or the scheduler's, have
//! [`NIGHTLY_SLOTS`] of their own, so that no ad-hoc work delays the night's products),
//! runs it with a [`Work`] handle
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
//! evaluation). A cancelled job ends in state `cancelled`. A shutdown interrupts every job
//! ([`WorkJobs::interrupt_all`], [`Work::interrupt`]): it stops the same way and ends
//! `failed` with the error `interrupted`, as a job found unfinished at start-up does.
//! Deleting a satellite cancels its jobs ([`WorkJobs::satellite_deletion`]): once the
//! delete has committed, each ends `cancelled` with the error `satellite_deleted`
//! ([`satellite_deleted_error`]) whatever its computation returns — a job whose
//! computation ends while the delete is under way waits for it before its end is decided,
//! so that a run stored just before the delete (gone with the satellite) or refused just
//! after is not reported as succeeded or failed; and a satellite created again under the
//! name first ends the jobs still running for the deleted one
//! ([`WorkJobs::end_jobs_of_deleted_satellite`]).
//!
//! **One job per key.** [`WorkJobs::run_exclusive`] starts a job only when no job of its
//! kind for the same key (a nightly run's date) is queued or running in this process;
//! otherwise it answers the caller's error naming that job, at once.
//!
//! **Kept in the store.** Every job is written through to the `work_jobs` table
//! ([`crate::store::work_jobs`]) when it is accepted, when it starts and when it ends
//! (each change one transaction; a busy store when a job is accepted is a 503 with
//! `Retry-After`, and nothing is started). A job answered within the sync wait is then
//! deleted again. While it is queued or running its row names this process as owner
//! (the nightly rows' owner, [`crate::jobs::instance`]) and holds a lease of
//! [`WORK_JOB_LEASE_S`] seconds, extended with its progress every
//! [`WORK_JOB_HEARTBEAT`]. So `GET /api/v1/jobs/{id}` and `/result` answer after a
//! restart as before it. **A job's input is not stored**: a job left queued or running
//! by a process that is gone (a process of this host that no longer exists: at once;
//! otherwise once its lease has passed) is marked `failed` with the reason
//! "interrupted: the service stopped while it ran" at start-up
//! ([`recover_interrupted`], called when the store is opened), and its client submits
//! it again — except a prediction job killed after it stored its run and before its end:
//! the run names its job ([`crate::store::NewRun::work_job_id`]), and the recovery ends
//! the job `succeeded` with that run, so its client reads the run rather than storing it
//! twice.
//!
//! **Time limit.** A job other than a nightly run that computes longer than
//! `--job-time-limit-s` ([`DEFAULT_JOB_TIME_LIMIT_S`], counted from its start in a slot)
//! is cancelled: its handle is cancelled, the computation stops at its next check and the
//! job ends `cancelled` with the error `time_limit_reached` ([`time_limit_error`]). A
//! nightly run has none: it covers the recent history only, and only `DELETE` cancels
//! it (a cancelled night stays cancelled for its date).
//!
//! **Bounds.** At most [`MAX_ACTIVE_JOBS`] jobs are queued or running at once (beyond:
//! 503 `jobs_busy` with `Retry-After`); the last [`FINISHED_JOBS_KEPT`] finished jobs
//! are kept (in this process's memory and in the store; finishing a job deletes the
//! oldest stored ones beyond it in the same transaction). A result body of at most
//! [`MAX_STORED_RESULT_BYTES`] is stored; a larger one is kept in memory only (its size
//! is stored): after a restart its job reads as succeeded and its `/result` is a 404
//! `result_not_kept`. Nightly jobs also have their own row, `GET /api/v1/jobs/{id}` with
//! the row's integer id (which `DELETE` also takes, to cancel a night this server runs).

use std::collections::{HashMap, VecDeque};
use std::future::Future;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::body::Bytes;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use chrono::{DateTime, SecondsFormat, Utc};
use serde::Serialize;
use utoipa::ToSchema;

use super::error::{
    ApiError, CANCELLED, ErrorDetail, JOBS_BUSY, JOBS_BUSY_RETRY_AFTER_S, retry_after_s,
};
use super::simulations::MAX_CONCURRENT_SIMULATIONS;
pub use crate::store::work_jobs::JobState;
use crate::store::work_jobs::{NewWorkJob, StoredError, StoredResult, StoredWorkJob, WorkJobEnd};
use crate::store::{Store, StoreError};
use crate::work::Work;

/// Jobs queued or running at once; one more is refused with 503 `jobs_busy`.
pub const MAX_ACTIVE_JOBS: usize = 32;
/// Of those, jobs started by requests without a token (the open evaluation reads); one
/// more is refused with 503 `jobs_busy`.
pub const MAX_ACTIVE_TOKENLESS_JOBS: usize = 4;
/// Slots of long computations that jobs started without a token may hold at once, of the
/// [`MAX_CONCURRENT_SIMULATIONS`]: the others stay free for the operators' work and the
/// nightly job, however many open evaluations arrive.
pub const TOKENLESS_SLOTS: usize = 1;
/// Slots of the nightly runs (over HTTP, scheduled or recovered), apart from the
/// [`MAX_CONCURRENT_SIMULATIONS`] shared by the simulations, prediction runs and
/// evaluations: however many of those run or wait, a nightly run starts at once (behind
/// another nightly run only).
pub const NIGHTLY_SLOTS: usize = 1;
/// Default of `--job-time-limit-s`: the longest a simulation, prediction run or evaluation
/// computes (from its start in a slot, not counting its time queued) before it is
/// cancelled (s). Half an hour: a filter evaluation over years of records takes minutes.
pub const DEFAULT_JOB_TIME_LIMIT_S: u64 = 1800;
/// Code of the error of a job cancelled because it reached the time limit.
pub const TIME_LIMIT_REACHED: &str = "time_limit_reached";
/// Finished jobs kept for polling (the oldest is forgotten first).
pub const FINISHED_JOBS_KEPT: usize = 200;
/// Default of `--sync-wait-ms`: how long a request waits for its job before answering 202.
pub const DEFAULT_SYNC_WAIT_MS: u64 = 2000;
/// How often a queued job looks whether it was cancelled while it waits for a slot.
const QUEUED_CANCEL_POLL: Duration = Duration::from_millis(50);
/// How often [`WorkJobs::wait_until_ended`] looks whether every job has ended.
const ENDED_POLL: Duration = Duration::from_millis(20);
/// Largest result body stored with its job (bytes): 8 MiB, well above a day-long
/// simulation's or a run's JSON; a larger body is kept in this process's memory only.
pub const MAX_STORED_RESULT_BYTES: usize = 8 * 1024 * 1024;
/// Lease of a queued or running job's row (s), as a nightly job's default lease.
pub const WORK_JOB_LEASE_S: i64 = crate::jobs::runner::DEFAULT_LEASE_S;
/// How often a queued or running job's lease is extended (a third of the lease).
pub const WORK_JOB_HEARTBEAT: Duration = Duration::from_secs(10);
/// Content type of every job's result.
const RESULT_CONTENT_TYPE: &str = "application/json";
/// Why a job left queued or running by a process that is gone failed.
pub const INTERRUPTED_REASON: &str = "interrupted: the service stopped while it ran";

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
    #[schema(value_type = Option<ErrorDetail>)]
    pub error: Option<serde_json::Value>,
}

/// What a successful job answers: the status and JSON body a plain request would get.
#[derive(Debug, Clone)]
pub struct JobOutput {
    /// HTTP status of the answer (201 for a stored run, 200 …).
    pub status: StatusCode,
    /// JSON body.
    pub body: Bytes,
    /// The resource the body is, when it has a path of its own: the one a 201 created
    /// (`Location`), or, as a finished job's `/result` replays it, the resource that
    /// answer shows (`Content-Location`).
    pub location: Option<String>,
    /// What the job failed of, when the computation ran and stored its answer but that
    /// answer is a failure (a nightly run whose night failed): the job ends `failed` with
    /// this error, which its `/result` answers, while a request answered within the sync
    /// wait still gets the answer itself (the stored night, whose `status` says it).
    pub failure: Option<ApiError>,
}

/// The kind of a job that computes and stores a prediction run.
pub const PREDICTION: &str = "prediction";

/// The path of a stored prediction run.
pub fn run_path(id: i64) -> String {
    format!("/api/v1/runs/{id}")
}

/// The path of a job (a nightly job's integer id or a work job's string id).
pub fn job_path(id: impl std::fmt::Display) -> String {
    format!("/api/v1/jobs/{id}")
}

/// The resource a stored job's result body is, by the job's kind: the run a prediction
/// job stored, the nightly job a nightly job ran (each body carries its `id`); none for a
/// simulation or an evaluation, whose results are their own.
fn stored_result_location(kind: &str, body: &[u8]) -> Option<String> {
    let id = || {
        serde_json::from_slice::<serde_json::Value>(body)
            .ok()?
            .get("id")
            .cloned()
    };
    match kind {
        PREDICTION => id()?.as_i64().map(run_path),
        "nightly" => match id()? {
            serde_json::Value::Number(n) => Some(job_path(n)),
            serde_json::Value::String(s) => Some(job_path(s)),
            _ => None,
        },
        _ => None,
    }
}

impl JobOutput {
    /// `value` serialized as the JSON body.
    pub fn json<T: Serialize>(status: StatusCode, value: &T) -> Result<JobOutput, ApiError> {
        let body = serde_json::to_vec(value).map_err(|e| ApiError::internal(&e))?;
        Ok(JobOutput {
            status,
            body: Bytes::from(body),
            location: None,
            failure: None,
        })
    }

    /// With `Location: path`, the resource created.
    pub fn with_location(self, path: String) -> JobOutput {
        JobOutput {
            location: Some(path),
            ..self
        }
    }

    /// An answer that is a failure of the job: see [`JobOutput::failure`].
    pub fn failed_with(self, failure: ApiError) -> JobOutput {
        JobOutput {
            failure: Some(failure),
            ..self
        }
    }

    /// The answer: its status, JSON body and the resource it is — `Location` on a 201
    /// (what it created), `Content-Location` on any other status (what the body shows:
    /// a replayed result is not a creation).
    pub fn into_response(self) -> Response {
        let mut response = (
            self.status,
            [(
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/json"),
            )],
            self.body,
        )
            .into_response();
        if let Some(v) = self.location.and_then(|l| HeaderValue::from_str(&l).ok()) {
            let name = if self.status == StatusCode::CREATED {
                header::LOCATION
            } else {
                header::CONTENT_LOCATION
            };
            response.headers_mut().insert(name, v);
        }
        response
    }
}

/// Code of the error of a job cancelled because its satellite was deleted.
pub const SATELLITE_DELETED: &str = "satellite_deleted";
/// Longest a job of a satellite being deleted waits, before its end is decided, for the
/// delete to commit or fail (the delete is one transaction, bounded by the store's busy
/// timeout).
const DELETION_SETTLE_LIMIT: Duration = Duration::from_secs(30);

/// The error of a job cancelled because its satellite `name` was deleted (404
/// `satellite_deleted`; the job ends in state `cancelled`): what the request waiting for
/// it answers, and the job's `error`.
pub fn satellite_deleted_error(name: &str, kind: &str) -> ApiError {
    ApiError::new(
        StatusCode::NOT_FOUND,
        SATELLITE_DELETED,
        format!(
            "satellite '{name}' was deleted while this {kind} job was queued or running: the job was cancelled and nothing was stored for the satellite"
        ),
    )
}

/// The error of a cancelled computation (a job ended in state `cancelled`).
pub fn cancelled_error() -> ApiError {
    ApiError::new(
        StatusCode::SERVICE_UNAVAILABLE,
        CANCELLED,
        "the computation was cancelled (by a client, the request time limit or a shutdown)",
    )
}

fn rfc3339(t: DateTime<Utc>) -> String {
    t.to_rfc3339_opts(SecondsFormat::Millis, true)
}

/// How a job is admitted: at most one of its key ([`WorkJobs::run_exclusive`]), whether
/// the request going away cancels it, and its lane.
struct Admission {
    exclusive: Option<Exclusive>,
    on_client_gone: ClientGone,
    lane: Lane,
}

impl Admission {
    /// A job of `lane` with no other of its kind to wait for (within the lane's bounds),
    /// cancelled when its request goes away during the synchronous wait.
    fn in_lane(lane: Lane) -> Admission {
        Admission {
            exclusive: None,
            on_client_gone: ClientGone::Cancel,
            lane,
        }
    }
}

/// Who asked for a job: a request with a token, or one without (an open read), whose
/// jobs are bounded apart ([`WorkJobs::run_in`]); or a nightly run, which has slots of
/// its own ([`NIGHTLY_SLOTS`]) and no time limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lane {
    /// A request with a valid token: the operators' share.
    Token,
    /// A request without a token.
    Tokenless,
    /// A nightly run: the nightly slots, never the shared ones; not bounded by the job
    /// time limit (its runs cover the recent history only, and only `DELETE` cancels it).
    Nightly,
}

/// The error of a `kind` job cancelled because it computed longer than `limit` (503
/// `time_limit_reached`; the job ends in state `cancelled`), saying how to change it.
pub fn time_limit_error(kind: &str, limit: Duration) -> ApiError {
    ApiError::new(
        StatusCode::SERVICE_UNAVAILABLE,
        TIME_LIMIT_REACHED,
        format!(
            "the {kind} job reached its time limit of {} s and was cancelled; ask for less (a shorter range, a shorter history before it) or raise the limit with --job-time-limit-s (SPINAXIS_JOB_TIME_LIMIT_S)",
            limit.as_secs_f64()
        ),
    )
}

struct Entry {
    kind: &'static str,
    satellite: Option<String>,
    /// What the job is for, when at most one such job may be queued or running at once
    /// ([`WorkJobs::run_exclusive`]).
    key: Option<String>,
    /// Why it was cancelled, when not by a client (its satellite was deleted): the job
    /// ends `cancelled` with this error whatever its computation returns.
    cancel_reason: Option<ApiError>,
    state: JobState,
    work: Work,
    /// Started by a request without a token ([`Lane::Tokenless`]).
    tokenless: bool,
    /// Another request was refused as its duplicate and told to poll it
    /// ([`WorkJobs::run_exclusive`]): kept when its own request is answered, so that the
    /// poll finds it.
    polled_by_others: bool,
    /// Set when the job reached the time limit and was cancelled for it: a computation
    /// that then stops with an error ends `cancelled` with this error.
    time_limit_reason: Option<ApiError>,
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
                Some(Err(e))
                | Some(Ok(JobOutput {
                    failure: Some(e), ..
                })) => serde_json::to_value(&e.detail).ok(),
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
    /// Satellites being deleted now (how many deletes of each are under way).
    deleting: HashMap<String, usize>,
}

impl Registry {
    /// Cancels every unfinished job of satellite `name` with [`satellite_deleted_error`];
    /// their ids.
    fn cancel_satellite(&mut self, name: &str) -> Vec<String> {
        let mut ids = Vec::new();
        for (id, e) in &mut self.jobs {
            if e.satellite.as_deref() == Some(name) && !e.state.is_finished() {
                e.cancel_reason = Some(satellite_deleted_error(name, e.kind));
                e.work.cancel();
                ids.push(id.clone());
            }
        }
        ids.sort();
        ids
    }
}

/// A delete of a satellite under way ([`WorkJobs::satellite_deletion`]): while it lives,
/// a job of the satellite that ends waits for it before its end is decided.
pub struct SatelliteDeletion {
    jobs: WorkJobs,
    name: String,
}

impl SatelliteDeletion {
    /// The delete has committed: cancels every unfinished job of the satellite in this
    /// process (each ends `cancelled` with [`satellite_deleted_error`], whatever its
    /// computation returns, even one already storing); returns their ids.
    pub fn committed(self) -> Vec<String> {
        self.jobs.lock().cancel_satellite(&self.name)
    }
}

impl Drop for SatelliteDeletion {
    fn drop(&mut self) {
        {
            let mut reg = self.jobs.lock();
            if let Some(n) = reg.deleting.get_mut(&self.name) {
                *n = n.saturating_sub(1);
                if *n == 0 {
                    reg.deleting.remove(&self.name);
                }
            }
        }
        self.jobs.deletions.notify_waiters();
    }
}

/// What a job does when the request that started it goes away (the client disconnects, or
/// the request's time limit passes) before the synchronous wait has answered it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClientGone {
    /// The job is cancelled: its result was for that request only (nobody else knows its
    /// id yet), so the computation is stopped rather than wasted.
    Cancel,
    /// The job runs to its end: what it stores matters whoever waits (a nightly job's
    /// runs and products, whose cancel would be final for its date); its id stays
    /// readable at `GET /api/v1/jobs` like any other.
    RunToEnd,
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

/// A job's end as stored: state, time, error (status, JSON) and result (status, size,
/// the body when it is kept).
type EndRecord = (
    JobState,
    DateTime<Utc>,
    Option<(u16, String)>,
    Option<(u16, usize, Option<Bytes>)>,
);

/// Where deciding a job's end got ([`WorkJobs::end_entry`]).
enum EndStep {
    /// The job is no longer kept (nothing to end).
    Gone,
    /// A delete of its satellite is under way: decided once it has ended.
    Wait,
    /// Decided: the end to store.
    Ended(EndRecord),
}

/// The key of a job of [`WorkJobs::run_exclusive`] and the answer to a duplicate of it.
type Exclusive = (String, Box<dyn FnOnce(&WorkJob) -> ApiError + Send>);

/// The bounded job runner (cheap to clone; every clone is the same runner).
#[derive(Clone)]
pub struct WorkJobs {
    registry: Arc<Mutex<Registry>>,
    slots: Arc<tokio::sync::Semaphore>,
    /// Taken before [`Self::slots`] by the heavy work of a job started without a token.
    tokenless_slots: Arc<tokio::sync::Semaphore>,
    /// Taken, instead of [`Self::slots`], by the nightly runs ([`Lane::Nightly`], the
    /// scheduler's).
    nightly_slots: Arc<tokio::sync::Semaphore>,
    /// Longest a job other than a nightly run computes before it is cancelled.
    time_limit: Duration,
    sync_wait: Duration,
    /// Id prefix of this process (so that an id of an earlier process never names a job
    /// of this one).
    prefix: Arc<str>,
    /// Where every job is written through.
    store: Store,
    /// Largest result body stored (bytes).
    result_cap: usize,
    /// Jobs whose task has not yet stored its end.
    unended: Arc<AtomicUsize>,
    /// Told when a delete of a satellite ends (committed or not).
    deletions: Arc<tokio::sync::Notify>,
}

impl WorkJobs {
    /// A runner over `store` with [`MAX_CONCURRENT_SIMULATIONS`] shared slots and
    /// [`NIGHTLY_SLOTS`] nightly ones, whose requests wait up to `sync_wait` for their
    /// job and whose jobs compute at most [`DEFAULT_JOB_TIME_LIMIT_S`]; job ids start
    /// with `prefix`.
    pub fn new(store: Store, sync_wait: Duration, prefix: &str) -> WorkJobs {
        WorkJobs {
            registry: Arc::default(),
            slots: Arc::new(tokio::sync::Semaphore::new(MAX_CONCURRENT_SIMULATIONS)),
            tokenless_slots: Arc::new(tokio::sync::Semaphore::new(TOKENLESS_SLOTS)),
            nightly_slots: Arc::new(tokio::sync::Semaphore::new(NIGHTLY_SLOTS)),
            time_limit: Duration::from_secs(DEFAULT_JOB_TIME_LIMIT_S),
            sync_wait,
            prefix: Arc::from(prefix),
            store,
            result_cap: MAX_STORED_RESULT_BYTES,
            unended: Arc::default(),
            deletions: Arc::default(),
        }
    }

    /// The same runner cancelling a job (other than a nightly run) that computes longer
    /// than `limit` (`--job-time-limit-s`).
    pub fn with_time_limit(mut self, limit: Duration) -> WorkJobs {
        self.time_limit = limit;
        self
    }

    /// The same runner storing result bodies of at most `bytes` (tests of the cap).
    pub fn with_result_cap(mut self, bytes: usize) -> WorkJobs {
        self.result_cap = bytes;
        self
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Registry> {
        self.registry
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// The nightly slots, for the nightly runs started outside a request (the
    /// scheduler's, the recovery's), so that they share the bound of the nightly runs
    /// over HTTP and never wait behind the simulations, prediction runs and evaluations.
    pub fn nightly_slots(&self) -> Arc<tokio::sync::Semaphore> {
        Arc::clone(&self.nightly_slots)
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
        self.run_with_id(kind, satellite, heavy, |work, _| compute(work))
            .await
    }

    /// [`WorkJobs::run`] with the job's id given to `compute` beside its handle: for a
    /// job that stores what it computed under its id (a prediction's run,
    /// [`crate::store::NewRun::work_job_id`]), so that a start's recovery finds it when the
    /// process was killed before the job's end was stored ([`recover_interrupted`]).
    pub async fn run_with_id<F, Fut>(
        &self,
        kind: &'static str,
        satellite: Option<String>,
        heavy: bool,
        compute: F,
    ) -> Result<Response, ApiError>
    where
        F: FnOnce(Work, String) -> Fut + Send + 'static,
        Fut: Future<Output = Result<JobOutput, ApiError>> + Send + 'static,
    {
        let admission = Admission::in_lane(Lane::Token);
        self.start(kind, satellite, admission, heavy, compute).await
    }

    /// [`WorkJobs::run`] in `lane`: a request without a token (an open read) runs in
    /// [`Lane::Tokenless`], where at most [`MAX_ACTIVE_TOKENLESS_JOBS`] jobs are queued or
    /// running at once (beyond: 503 `jobs_busy` naming the bound) and their heavy work
    /// holds at most [`TOKENLESS_SLOTS`] of the slots, so that anonymous requests never
    /// hold every slot nor the whole queue against the operators and the nightly job.
    pub async fn run_in<F, Fut>(
        &self,
        lane: Lane,
        kind: &'static str,
        satellite: Option<String>,
        heavy: bool,
        compute: F,
    ) -> Result<Response, ApiError>
    where
        F: FnOnce(Work) -> Fut + Send + 'static,
        Fut: Future<Output = Result<JobOutput, ApiError>> + Send + 'static,
    {
        let admission = Admission::in_lane(lane);
        self.start(kind, satellite, admission, heavy, |work, _| compute(work))
            .await
    }

    /// [`WorkJobs::run`] for a job of which at most one may be queued or running at once
    /// in this process: when a job of `kind` for the same `key` is queued or running, no
    /// job is started and the answer is `duplicate(that job)` (checked and registered
    /// under one lock, so two requests cannot both start one). `on_client_gone` says
    /// whether the request going away during the synchronous wait cancels the job. Such a
    /// job is a nightly run (one per date): it runs in [`Lane::Nightly`].
    pub async fn run_exclusive<F, Fut, D>(
        &self,
        kind: &'static str,
        key: String,
        on_client_gone: ClientGone,
        heavy: bool,
        compute: F,
        duplicate: D,
    ) -> Result<Response, ApiError>
    where
        F: FnOnce(Work) -> Fut + Send + 'static,
        Fut: Future<Output = Result<JobOutput, ApiError>> + Send + 'static,
        D: FnOnce(&WorkJob) -> ApiError + Send + 'static,
    {
        self.start(
            kind,
            None,
            Admission {
                exclusive: Some((key, Box::new(duplicate))),
                on_client_gone,
                lane: Lane::Nightly,
            },
            heavy,
            |work, _| compute(work),
        )
        .await
    }

    async fn start<F, Fut>(
        &self,
        kind: &'static str,
        satellite: Option<String>,
        admission: Admission,
        heavy: bool,
        compute: F,
    ) -> Result<Response, ApiError>
    where
        F: FnOnce(Work, String) -> Fut + Send + 'static,
        Fut: Future<Output = Result<JobOutput, ApiError>> + Send + 'static,
    {
        let work = Work::new();
        let created_at = Utc::now();
        let Admission {
            exclusive,
            on_client_gone,
            lane,
        } = admission;
        let (key, duplicate) = match exclusive {
            Some((key, duplicate)) => (Some(key), Some(duplicate)),
            None => (None, None),
        };
        let id = {
            let mut reg = self.lock();
            if let (Some(key), Some(duplicate)) = (&key, duplicate) {
                let same = reg.jobs.iter_mut().find(|(_, e)| {
                    e.kind == kind && e.key.as_ref() == Some(key) && !e.state.is_finished()
                });
                if let Some((other, e)) = same {
                    e.polled_by_others = true;
                    return Err(duplicate(&e.view(other)));
                }
            }
            let active = reg.jobs.values().filter(|e| !e.state.is_finished()).count();
            if active >= MAX_ACTIVE_JOBS {
                return Ok(ApiError::new(
                    StatusCode::SERVICE_UNAVAILABLE,
                    JOBS_BUSY,
                    format!(
                        "{active} long computations are queued or running (at most {MAX_ACTIVE_JOBS}); retry in {JOBS_BUSY_RETRY_AFTER_S} s"
                    ),
                )
                .into_response());
            }
            let tokenless = lane == Lane::Tokenless;
            let active_tokenless = reg
                .jobs
                .values()
                .filter(|e| e.tokenless && !e.state.is_finished())
                .count();
            if tokenless && active_tokenless >= MAX_ACTIVE_TOKENLESS_JOBS {
                return Ok(ApiError::new(
                    StatusCode::SERVICE_UNAVAILABLE,
                    JOBS_BUSY,
                    format!(
                        "{active_tokenless} long computations requested without a token are queued or running (at most {MAX_ACTIVE_TOKENLESS_JOBS}); retry in {JOBS_BUSY_RETRY_AFTER_S} s, or send an operator's token"
                    ),
                )
                .into_response());
            }
            reg.next += 1;
            let id = format!("{}-{}", self.prefix, reg.next);
            reg.jobs.insert(
                id.clone(),
                Entry {
                    kind,
                    satellite: satellite.clone(),
                    key,
                    cancel_reason: None,
                    state: JobState::Queued,
                    work: work.clone(),
                    tokenless,
                    polled_by_others: false,
                    time_limit_reason: None,
                    created_at,
                    started_at: None,
                    finished_at: None,
                    outcome: None,
                },
            );
            id
        };
        // Stored before anything runs: a busy store refuses the job (503, Retry-After).
        let stored = self
            .store
            .insert_work_job(&NewWorkJob {
                id: &id,
                kind,
                satellite: satellite.as_deref(),
                created_at: &rfc3339(created_at),
                owner: crate::jobs::instance::current(),
                lease_s: WORK_JOB_LEASE_S,
            })
            .await;
        if let Err(e) = stored {
            self.lock().jobs.remove(&id);
            return Err(e.into());
        }
        let (done_tx, mut done_rx) = tokio::sync::watch::channel(false);
        let runner = self.clone();
        let job_id = id.clone();
        let job_work = work.clone();
        self.unended.fetch_add(1, Ordering::SeqCst);
        tokio::spawn(async move {
            let compute_id = job_id.clone();
            let outcome = runner
                .execute(&job_id, kind, lane, heavy, job_work.clone(), |work| {
                    compute(work, compute_id)
                })
                .await;
            runner.finish(&job_id, &job_work, outcome).await;
            runner.unended.fetch_sub(1, Ordering::SeqCst);
            let _ = done_tx.send(true);
        });
        self.spawn_heartbeat(&id, &work, done_rx.clone());
        // The request owns the job while it waits: dropping it (408, a client gone)
        // cancels the computation, unless the job is to run to its end anyway.
        let mut guard = CancelOnDrop {
            work: (on_client_gone == ClientGone::Cancel).then(|| work.clone()),
        };
        let ended = tokio::time::timeout(self.sync_wait, done_rx.wait_for(|d| *d))
            .await
            .is_ok();
        guard.disarm();
        if ended {
            let outcome = {
                let mut reg = self.lock();
                match reg.jobs.get(&id) {
                    // Others were told to poll it: kept as a finished job like any other.
                    Some(e) if e.polled_by_others => Some((e.outcome.clone(), true)),
                    Some(_) => {
                        let entry = reg.jobs.remove(&id);
                        reg.finished.retain(|f| f != &id);
                        entry.map(|e| (e.outcome, false))
                    }
                    None => None,
                }
            };
            if let Some((outcome, kept)) = outcome {
                // Answered here: not kept (a row left by a failed delete is a finished
                // job like any other), unless others poll it.
                if !kept && let Err(e) = self.store.delete_work_job(&id).await {
                    tracing::warn!(job_id = %id, error = %e, "could not delete an answered job's row");
                }
                return match outcome {
                    Some(Ok(out)) => Ok(out.into_response()),
                    Some(Err(e)) => Err(e),
                    None => Err(cancelled_error()),
                };
            }
        }
        let view = self.get_live(&id).ok_or_else(cancelled_error)?;
        let mut response = (StatusCode::ACCEPTED, axum::Json(&view)).into_response();
        if let Ok(v) = HeaderValue::from_str(&format!("/api/v1/jobs/{id}")) {
            response.headers_mut().insert(header::LOCATION, v);
        }
        Ok(response)
    }

    /// Extends the job's lease with its progress every [`WORK_JOB_HEARTBEAT`] until it
    /// has ended.
    fn spawn_heartbeat(&self, id: &str, work: &Work, mut done: tokio::sync::watch::Receiver<bool>) {
        let store = self.store.clone();
        let id = id.to_owned();
        let work = work.clone();
        tokio::spawn(async move {
            loop {
                tokio::select! {
                    _ = done.wait_for(|d| *d) => return,
                    () = tokio::time::sleep(WORK_JOB_HEARTBEAT) => {}
                }
                let p = work.progress();
                if let Err(e) = store
                    .heartbeat_work_job(&id, p.fraction, &p.stage, WORK_JOB_LEASE_S)
                    .await
                {
                    tracing::warn!(job_id = %id, error = %e, "could not extend a job's lease");
                }
            }
        });
    }

    async fn execute<F, Fut>(
        &self,
        id: &str,
        kind: &str,
        lane: Lane,
        heavy: bool,
        work: Work,
        compute: F,
    ) -> Result<JobOutput, ApiError>
    where
        F: FnOnce(Work) -> Fut + Send + 'static,
        Fut: Future<Output = Result<JobOutput, ApiError>> + Send + 'static,
    {
        // A job without a token first takes its lane's slot, then a shared one.
        let _lane_permit = if heavy && lane == Lane::Tokenless {
            let slots = Arc::clone(&self.tokenless_slots);
            tokio::select! {
                permit = slots.acquire_owned() => Some(permit.map_err(|e| ApiError::internal(&e))?),
                () = cancelled(&work) => return Err(cancelled_error()),
            }
        } else {
            None
        };
        // A nightly run takes a nightly slot, any other job a shared one.
        let _permit = if heavy {
            let slots = match lane {
                Lane::Nightly => Arc::clone(&self.nightly_slots),
                Lane::Token | Lane::Tokenless => Arc::clone(&self.slots),
            };
            tokio::select! {
                permit = slots.acquire_owned() => Some(permit.map_err(|e| ApiError::internal(&e))?),
                () = cancelled(&work) => return Err(cancelled_error()),
            }
        } else {
            None
        };
        work.check().map_err(|_| cancelled_error())?;
        let started_at = Utc::now();
        {
            let mut reg = self.lock();
            if let Some(e) = reg.jobs.get_mut(id) {
                e.state = JobState::Running;
                e.started_at = Some(started_at);
            }
        }
        if let Err(e) = self.store.start_work_job(id, &rfc3339(started_at)).await {
            // The row stays `queued` until the job ends; its end is still written.
            tracing::warn!(job_id = %id, error = %e, "could not store a job's start");
        }
        if lane == Lane::Nightly {
            return compute(work).await;
        }
        // The time limit counts from the start: past it the job is cancelled, and the
        // computation stops at its next check.
        let computation = compute(work.clone());
        tokio::pin!(computation);
        tokio::select! {
            outcome = &mut computation => return outcome,
            () = tokio::time::sleep(self.time_limit) => {}
        }
        {
            let mut reg = self.lock();
            if let Some(e) = reg.jobs.get_mut(id) {
                e.time_limit_reason = Some(time_limit_error(kind, self.time_limit));
            }
        }
        tracing::warn!(job_id = %id, kind, limit_s = self.time_limit.as_secs_f64(), "a job reached its time limit: cancelled");
        work.cancel();
        computation.await
    }

    async fn finish(&self, id: &str, work: &Work, outcome: Result<JobOutput, ApiError>) {
        let deadline = tokio::time::Instant::now() + DELETION_SETTLE_LIMIT;
        let mut outcome = Some(outcome);
        let (state, finished_at, stored_error, stored_result) = loop {
            let notified = self.deletions.notified();
            tokio::pin!(notified);
            notified.as_mut().enable();
            let may_wait = tokio::time::Instant::now() < deadline;
            match self.end_entry(id, work, &mut outcome, may_wait) {
                EndStep::Gone => return,
                EndStep::Wait => {
                    let _ = tokio::time::timeout_at(deadline, notified).await;
                }
                EndStep::Ended(end) => break end,
            }
        };
        if state == JobState::Succeeded {
            // Ended whole, whatever the computation last reported (a nightly job's last
            // satellite may be skipped after its stage was reported).
            work.report(1.0, "done");
        }
        let progress = work.progress();
        let end = WorkJobEnd {
            state,
            finished_at: &rfc3339(finished_at),
            progress_fraction: progress.fraction,
            progress_stage: &progress.stage,
            error: stored_error.as_ref().map(|(status, json)| StoredError {
                status: *status,
                json,
            }),
            result: stored_result
                .as_ref()
                .map(|(status, bytes, body)| StoredResult {
                    status: *status,
                    content_type: RESULT_CONTENT_TYPE,
                    bytes: *bytes,
                    body: body.as_deref(),
                }),
        };
        // A busy store is waited out a few times: a job whose end is not stored reads as
        // running from the store (once this process no longer keeps it) until the next
        // start marks it interrupted and its result is lost.
        let stored = crate::store::sqlite_error::retry_when_busy("a job's end", || {
            self.store.finish_work_job(id, &end, FINISHED_JOBS_KEPT)
        })
        .await;
        if let Err(e) = stored {
            // Its row stays queued/running under this process: the next start marks it
            // interrupted.
            tracing::error!(job_id = %id, error = %e, "could not store a job's end");
        }
    }

    /// Decides the end of job `id` from its computation's `outcome` (taken when it is
    /// decided) under one lock: [`EndStep::Wait`] while a delete of its satellite is under
    /// way and `may_wait`, else the end to store.
    fn end_entry(
        &self,
        id: &str,
        work: &Work,
        outcome: &mut Option<Result<JobOutput, ApiError>>,
        may_wait: bool,
    ) -> EndStep {
        let mut reg = self.lock();
        let Some(entry) = reg.jobs.get(id) else {
            return EndStep::Gone;
        };
        // While its satellite's delete is under way, the end waits for it: once it
        // has committed the job is cancelled, even with a run stored just before the
        // delete took it with the satellite or one refused just after.
        let deleting = entry
            .satellite
            .as_ref()
            .is_some_and(|s| reg.deleting.contains_key(s));
        if deleting && may_wait {
            return EndStep::Wait;
        }
        let Some(outcome) = outcome.take() else {
            return EndStep::Gone;
        };
        let Some(entry) = reg.jobs.get_mut(id) else {
            return EndStep::Gone;
        };
        // A computation that ended before it saw its cancel has succeeded (its result
        // may be stored); an error after a cancel is the cancel's.
        // A shutdown's interruption is not the client's cancel: the job failed, and
        // its client submits it again.
        let interrupted = outcome.is_err() && work.is_interrupted();
        // A computation that stopped after the time limit's cancel ends with its error.
        let timed_out = match &outcome {
            Err(_) if !interrupted => entry.time_limit_reason.clone(),
            _ => None,
        };
        let reason = entry.cancel_reason.clone().or(timed_out);
        entry.state = match &outcome {
            _ if entry.cancel_reason.is_some() => JobState::Cancelled,
            Ok(out) if out.failure.is_some() => JobState::Failed,
            Ok(_) => JobState::Succeeded,
            Err(_) if interrupted => JobState::Failed,
            Err(_) if reason.is_some() => JobState::Cancelled,
            Err(e) if e.detail.code == CANCELLED => JobState::Cancelled,
            Err(_) if work.is_cancelled() => JobState::Cancelled,
            Err(_) => JobState::Failed,
        };
        entry.outcome = Some(match (entry.state, outcome) {
            (JobState::Cancelled, _) => Err(reason.unwrap_or_else(cancelled_error)),
            (_, Err(_)) if interrupted => Err(interrupted_error(entry.kind)),
            (_, o) => o,
        });
        let finished_at = Utc::now();
        entry.finished_at = Some(finished_at);
        let state = entry.state;
        let (stored_error, stored_result) = match &entry.outcome {
            Some(Err(e))
            | Some(Ok(JobOutput {
                failure: Some(e), ..
            })) => (
                Some((
                    e.status.as_u16(),
                    serde_json::to_string(&e.detail).unwrap_or_default(),
                )),
                None,
            ),
            Some(Ok(out)) => (
                None,
                Some((
                    out.status.as_u16(),
                    out.body.len(),
                    (out.body.len() <= self.result_cap).then(|| out.body.clone()),
                )),
            ),
            None => (None, None),
        };
        reg.finished.push_back(id.to_string());
        while reg.finished.len() > FINISHED_JOBS_KEPT {
            if let Some(old) = reg.finished.pop_front() {
                reg.jobs.remove(&old);
            }
        }
        EndStep::Ended((state, finished_at, stored_error, stored_result))
    }

    /// The job `id` as this process's memory has it.
    fn get_live(&self, id: &str) -> Option<WorkJob> {
        self.lock().jobs.get(id).map(|e| e.view(id))
    }

    /// The job `id`: this process's (with its live progress), else the stored one (an
    /// earlier process's, or one this process no longer keeps in memory).
    pub async fn get(&self, id: &str) -> Result<Option<WorkJob>, ApiError> {
        if let Some(job) = self.get_live(id) {
            return Ok(Some(job));
        }
        Ok(self.store.get_work_job(id).await?.map(|j| stored_view(&j)))
    }

    /// The answer of a finished job: `Some(Ok)` for a success, `Some(Err)` for its error;
    /// `None` for an unknown job. An unfinished or cancelled job is a 409.
    pub async fn result(&self, id: &str) -> Result<Option<Result<Response, ApiError>>, ApiError> {
        if let Some(answer) = self.live_result(id) {
            return Ok(Some(answer));
        }
        let Some(job) = self.store.get_work_job(id).await? else {
            return Ok(None);
        };
        Ok(Some(match job.state {
            JobState::Succeeded => match job.result_body {
                Some(body) => Ok(JobOutput {
                    status: StatusCode::OK,
                    location: stored_result_location(&job.kind, &body),
                    body: Bytes::from(body),
                    failure: None,
                }
                .into_response()),
                None => {
                    // A prediction's run is stored whatever its size: the answer names it.
                    let run = match job.kind.as_str() {
                        PREDICTION => self.store.run_of_work_job(id).await?,
                        _ => None,
                    };
                    let next = match run {
                        Some(run_id) => format!("read the run it stored at {}", run_path(run_id)),
                        None => "submit it again".to_owned(),
                    };
                    Err(ApiError::new(
                        StatusCode::NOT_FOUND,
                        "result_not_kept",
                        format!(
                            "job {id} succeeded, but its result ({} bytes) was larger than the {MAX_STORED_RESULT_BYTES} bytes kept across a restart and was kept in memory only; {next}",
                            job.result_bytes.unwrap_or(0)
                        ),
                    ))
                }
            },
            JobState::Failed => Ok(stored_error(&job)),
            JobState::Cancelled => {
                let detail: Option<serde_json::Value> = job
                    .error
                    .as_deref()
                    .and_then(|e| serde_json::from_str(e).ok());
                Err(job_cancelled_as_stored(id, detail.as_ref()))
            }
            JobState::Queued | JobState::Running => Err(job_not_finished(id, job.state)),
        }))
    }

    fn live_result(&self, id: &str) -> Option<Result<Response, ApiError>> {
        let reg = self.lock();
        let entry = reg.jobs.get(id)?;
        Some(match (&entry.state, &entry.outcome) {
            (JobState::Succeeded, Some(Ok(out))) => Ok(JobOutput {
                status: StatusCode::OK,
                body: out.body.clone(),
                location: out.location.clone(),
                failure: None,
            }
            .into_response()),
            (
                JobState::Failed,
                Some(Ok(JobOutput {
                    failure: Some(e), ..
                })),
            ) => Ok(e.clone().into_response()),
            (JobState::Failed, Some(Err(e))) => Ok(with_replayed_retry_after(
                e.clone().into_response(),
                Some(e.detail.code),
                entry.finished_at,
                Utc::now(),
            )),
            (JobState::Cancelled, Some(Err(e))) => Err(job_cancelled(id, Some(&e.detail))),
            (JobState::Cancelled, _) => Err(job_cancelled(id, None)),
            _ => Err(job_not_finished(id, entry.state)),
        })
    }

    /// Cancels the job `id` and waits up to `wait` for it to stop. `None`: unknown job;
    /// `Some(Err)`: it had already ended, or it is another process's (409).
    pub async fn cancel(
        &self,
        id: &str,
        wait: Duration,
    ) -> Result<Option<Result<WorkJob, ApiError>>, ApiError> {
        let live = {
            let reg = self.lock();
            match reg.jobs.get(id) {
                Some(entry) if entry.state.is_finished() => {
                    return Ok(Some(Err(job_finished(id))));
                }
                Some(entry) => {
                    entry.work.cancel();
                    Some(entry.view(id))
                }
                None => None,
            }
        };
        if live.is_none() {
            return Ok(match self.store.get_work_job(id).await? {
                None => None,
                Some(j) if j.state.is_finished() => Some(Err(job_finished(id))),
                Some(_) => Some(Err(ApiError::new(
                    StatusCode::CONFLICT,
                    "job_elsewhere",
                    format!("job {id} is run by another process; cancel it there"),
                ))),
            });
        }
        let deadline = tokio::time::Instant::now() + wait;
        let mut last_seen = live;
        loop {
            let Some(view) = self.get_live(id) else {
                // Gone from memory: stored, or answered to the request that waited for it
                // and not kept — then the cancel still happened, and the job as last seen
                // is the answer, not an unknown job.
                return Ok(match self.get(id).await? {
                    Some(job) => Some(Ok(job)),
                    None => last_seen.map(Ok),
                });
            };
            if view.state.is_finished() || tokio::time::Instant::now() >= deadline {
                return Ok(Some(Ok(view)));
            }
            last_seen = Some(view);
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    /// Marks satellite `name` as being deleted until the returned guard is dropped: a job
    /// of it that ends meanwhile waits (at most [`DELETION_SETTLE_LIMIT`]) before its end
    /// is decided, so that once the delete has committed
    /// ([`SatelliteDeletion::committed`]) it ends `cancelled`, whatever its computation
    /// stored just before the delete (gone with the satellite) or failed to store after.
    pub fn satellite_deletion(&self, name: &str) -> SatelliteDeletion {
        *self.lock().deleting.entry(name.to_owned()).or_insert(0) += 1;
        SatelliteDeletion {
            jobs: self.clone(),
            name: name.to_owned(),
        }
    }

    /// Cancels every unfinished job of satellite `name`, which the store no longer holds
    /// (each ends `cancelled` with [`satellite_deleted_error`]), and waits up to `limit`
    /// for every job of that name to end; whether they all have. A satellite created
    /// again under the name waits for this, so that no computation of the deleted one
    /// stores into it.
    pub async fn end_jobs_of_deleted_satellite(&self, name: &str, limit: Duration) -> bool {
        self.lock().cancel_satellite(name);
        let deadline = tokio::time::Instant::now() + limit;
        loop {
            let unfinished = self
                .lock()
                .jobs
                .values()
                .any(|e| e.satellite.as_deref() == Some(name) && !e.state.is_finished());
            if !unfinished {
                return true;
            }
            if tokio::time::Instant::now() >= deadline {
                return false;
            }
            tokio::time::sleep(ENDED_POLL).await;
        }
    }

    /// Interrupts every queued and running job (at shutdown): each stops at its next
    /// check and ends `failed` with the error `interrupted`.
    pub fn interrupt_all(&self) {
        let reg = self.lock();
        for e in reg.jobs.values() {
            if !e.state.is_finished() {
                e.work.interrupt();
            }
        }
    }

    /// Waits until every job has stored its end, at most `limit`; whether they all have.
    /// A shutdown calls it after [`WorkJobs::interrupt_all`], before the store closes, so
    /// that an interrupted job's end is written (a job still running past `limit` is
    /// found unfinished at the next start and marked interrupted then).
    pub async fn wait_until_ended(&self, limit: Duration) -> bool {
        let deadline = tokio::time::Instant::now() + limit;
        while self.unended.load(Ordering::SeqCst) > 0 {
            if tokio::time::Instant::now() >= deadline {
                return false;
            }
            tokio::time::sleep(ENDED_POLL).await;
        }
        true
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

fn job_finished(id: &str) -> ApiError {
    ApiError::new(
        StatusCode::CONFLICT,
        "job_finished",
        format!("job {id} has already ended"),
    )
}

/// 409 `job_cancelled` of a cancelled job's `/result`; `why`, the job's error, is told
/// when it was cancelled for another reason than a client's cancel (its satellite was
/// deleted).
fn job_cancelled(id: &str, why: Option<&ErrorDetail>) -> ApiError {
    let reason = why
        .filter(|d| d.code != CANCELLED)
        .map(|d| d.message.as_str());
    job_cancelled_because(id, reason)
}

/// [`job_cancelled`] of a stored job, its error read back as JSON.
fn job_cancelled_as_stored(id: &str, why: Option<&serde_json::Value>) -> ApiError {
    let reason = why
        .filter(|d| d.get("code").and_then(serde_json::Value::as_str) != Some(CANCELLED))
        .and_then(|d| d.get("message"))
        .and_then(serde_json::Value::as_str);
    job_cancelled_because(id, reason)
}

fn job_cancelled_because(id: &str, reason: Option<&str>) -> ApiError {
    ApiError::new(
        StatusCode::CONFLICT,
        "job_cancelled",
        match reason {
            Some(r) => format!("job {id} was cancelled: {r}; it has no result"),
            None => format!("job {id} was cancelled; it has no result"),
        },
    )
}

fn job_not_finished(id: &str, state: JobState) -> ApiError {
    ApiError::new(
        StatusCode::CONFLICT,
        "job_not_finished",
        format!(
            "job {id} is {}; poll /api/v1/jobs/{id} until it ends",
            state.as_str()
        ),
    )
}

/// A stored job as the API shows it.
fn stored_view(j: &StoredWorkJob) -> WorkJob {
    WorkJob {
        id: j.id.clone(),
        kind: j.kind.clone(),
        satellite: j.satellite.clone(),
        state: j.state,
        progress: JobProgress {
            fraction: j.progress_fraction,
            stage: j.progress_stage.clone(),
        },
        created_at: j.created_at.clone(),
        started_at: j.started_at.clone(),
        finished_at: j.finished_at.clone(),
        result: matches!(j.state, JobState::Succeeded | JobState::Failed)
            .then(|| format!("/api/v1/jobs/{}/result", j.id)),
        error: j
            .error
            .as_deref()
            .and_then(|e| serde_json::from_str(e).ok()),
    }
}

/// `response`, a failed job's error replayed at its `/result`, with the `Retry-After` of
/// its error's `code` counted from the job's end (`finished_at`; the whole wait when it
/// is unknown) rather than from the replay: what is left of the wait, at least 1 s (the
/// header's documented minimum). A replay long after a busy store's 503 so asks for a
/// 1 s wait, not a fresh one, and a replay within the wait keeps the rest of it.
fn with_replayed_retry_after(
    mut response: Response,
    code: Option<&str>,
    finished_at: Option<DateTime<Utc>>,
    now: DateTime<Utc>,
) -> Response {
    let Some(wait_s) = code.and_then(retry_after_s) else {
        response.headers_mut().remove(header::RETRY_AFTER);
        return response;
    };
    let left_s = finished_at.map_or(wait_s, |end| remaining_wait_s(wait_s, end, now));
    response
        .headers_mut()
        .insert(header::RETRY_AFTER, HeaderValue::from(left_s));
    response
}

/// Whole seconds left of a `wait_s` wait that began at `start`, at `now`: rounded up,
/// at least 1 and at most `wait_s`.
fn remaining_wait_s(wait_s: u64, start: DateTime<Utc>, now: DateTime<Utc>) -> u64 {
    let wait_ms = i64::try_from(wait_s.saturating_mul(1000)).unwrap_or(i64::MAX);
    let left_ms = wait_ms.saturating_sub((now - start).num_milliseconds().max(0));
    let left_s = u64::try_from(left_ms.max(0)).unwrap_or(0).div_ceil(1000);
    left_s.clamp(1, wait_s.max(1))
}

/// A stored failed job's error answer: its status and `{"error": …}` body as the job's
/// request would have had them, with the `Retry-After` of its code counted from its end
/// ([`with_replayed_retry_after`]); a stored error that cannot be read is a generic 500.
fn stored_error(j: &StoredWorkJob) -> Response {
    let status = j
        .error_status
        .and_then(|s| u16::try_from(s).ok())
        .and_then(|s| StatusCode::from_u16(s).ok());
    let detail: Option<serde_json::Value> = j
        .error
        .as_deref()
        .and_then(|e| serde_json::from_str(e).ok());
    match (status, detail) {
        (Some(status), Some(detail)) => {
            let code = detail
                .get("code")
                .and_then(serde_json::Value::as_str)
                .map(str::to_owned);
            let finished_at = j
                .finished_at
                .as_deref()
                .and_then(|t| DateTime::parse_from_rfc3339(t).ok())
                .map(|t| t.with_timezone(&Utc));
            with_replayed_retry_after(
                (status, axum::Json(serde_json::json!({ "error": detail }))).into_response(),
                code.as_deref(),
                finished_at,
                Utc::now(),
            )
        }
        _ => ApiError::internal(&format!("work job {}: unreadable stored error", j.id))
            .into_response(),
    }
}

/// The error of a `kind` job interrupted by a stop of the service (503 `interrupted`,
/// with `Retry-After`: the service could not finish it). A nightly run's night is its
/// stored row's, which the nightly recovery runs again at the next start; any other job's
/// input is not kept: submitted again, it runs anew.
fn interrupted_error(kind: &str) -> ApiError {
    let next = if kind == crate::jobs::runner::NIGHTLY {
        "the night itself is run again by the recovery at the next start: follow its stored job (GET /api/v1/jobs, the integer id of its date); no new request is needed"
    } else {
        "a job's input is not kept: submit it again"
    };
    ApiError::new(
        StatusCode::SERVICE_UNAVAILABLE,
        super::error::INTERRUPTED,
        format!("{INTERRUPTED_REASON}; {next}"),
    )
}

/// The answer of prediction job `job_id` when its run was stored before the job's end
/// was: 201 with the run, as the job would have answered. A busy store is passed on (the
/// start waits it out); a run that cannot be read is logged and the job then fails as
/// interrupted, so that one bad row never stops a start.
async fn stored_run_answer(store: &Store, job_id: &str) -> Result<Option<Vec<u8>>, StoreError> {
    let Some(run_id) = store.run_of_work_job(job_id).await? else {
        return Ok(None);
    };
    let run = match store.get_run(run_id).await {
        Ok(run) => run,
        Err(e @ StoreError::Busy(_)) => return Err(e),
        Err(e) => {
            tracing::error!(job_id, run_id, error = %e, "could not read the run an interrupted job stored");
            return Ok(None);
        }
    };
    match serde_json::to_vec(&super::runs::RunDto::from(run)) {
        Ok(body) => Ok(Some(body)),
        Err(e) => {
            tracing::error!(job_id, run_id, error = %e, "could not write a recovered job's run");
            Ok(None)
        }
    }
}

/// Ends every job left queued or running by a process that is gone (a process of this
/// host that no longer exists at once, another host's once its lease has passed): a
/// prediction job whose run was stored before its end was `succeeded` with that run;
/// any other `failed` with [`INTERRUPTED_REASON`]. Returns the ids ended.
pub async fn recover_interrupted(store: &Store) -> Result<Vec<String>, StoreError> {
    let me = crate::jobs::instance::current();
    let mut marked = Vec::new();
    for job in store.unfinished_work_jobs().await? {
        // This process's own jobs are live, whatever their lease says.
        if job.owner == me
            || crate::jobs::instance::abandoned(Some(&job.owner), job.lease_expired).is_none()
        {
            continue;
        }
        if job.kind == PREDICTION
            && let Some(body) = stored_run_answer(store, &job.id).await?
        {
            let succeeded = store
                .succeed_interrupted_work_job(
                    &job.id,
                    &job.owner,
                    &rfc3339(Utc::now()),
                    &StoredResult {
                        status: StatusCode::CREATED.as_u16(),
                        content_type: RESULT_CONTENT_TYPE,
                        bytes: body.len(),
                        body: (body.len() <= MAX_STORED_RESULT_BYTES).then_some(&body[..]),
                    },
                )
                .await?;
            if succeeded {
                tracing::warn!(job_id = %job.id, owner = %job.owner, "a prediction job was interrupted after it stored its run: it ends succeeded with that run");
                marked.push(job.id);
            }
            continue;
        }
        let error = interrupted_error(&job.kind);
        let json = serde_json::to_string(&error.detail).unwrap_or_default();
        let failed = store
            .fail_interrupted_work_job(
                &job.id,
                &job.owner,
                &rfc3339(Utc::now()),
                &StoredError {
                    status: error.status.as_u16(),
                    json: &json,
                },
            )
            .await?;
        if failed {
            tracing::warn!(job_id = %job.id, kind = %job.kind, owner = %job.owner, "{INTERRUPTED_REASON}");
            marked.push(job.id);
        }
    }
    Ok(marked)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// How long a test waits for a job to end (s).
    const JOB_END_TIMEOUT_S: f64 = 30.0;
    /// How long a test job computes.
    const COMPUTE: Duration = Duration::from_millis(50);

    async fn store(dir: &tempfile::TempDir) -> Store {
        Store::open(&dir.path().join("t.db")).await.unwrap()
    }

    /// A runner that answers 202 at once (no sync wait).
    fn runner(store: &Store, prefix: &str) -> WorkJobs {
        WorkJobs::new(store.clone(), Duration::ZERO, prefix)
    }

    /// Starts a job answering `body` and returns its id once it has ended.
    async fn finished_job(jobs: &WorkJobs, body: &'static [u8]) -> String {
        let response = jobs
            .run(
                "simulation",
                Some("SCD1".into()),
                false,
                move |_work| async move {
                    // still computing when the (zero) sync wait ends
                    tokio::time::sleep(COMPUTE).await;
                    Ok(JobOutput {
                        status: StatusCode::OK,
                        body: Bytes::from_static(body),
                        location: None,
                        failure: None,
                    })
                },
            )
            .await
            .unwrap();
        assert_eq!(response.status(), StatusCode::ACCEPTED);
        let location = response.headers()[header::LOCATION].to_str().unwrap();
        let id = location.trim_start_matches("/api/v1/jobs/").to_owned();
        let t0 = std::time::Instant::now();
        loop {
            let job = jobs.get(&id).await.unwrap().unwrap();
            if job.state.is_finished() {
                // and its end is stored
                let stored = jobs.store.get_work_job(&id).await.unwrap().unwrap();
                if stored.state.is_finished() {
                    return id;
                }
            }
            assert!(t0.elapsed().as_secs_f64() < JOB_END_TIMEOUT_S, "{job:?}");
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }

    /// The id of a 202 answer's job (from its `Location`).
    fn id_of(response: &Response) -> String {
        response.headers()[header::LOCATION]
            .to_str()
            .unwrap()
            .trim_start_matches("/api/v1/jobs/")
            .to_owned()
    }

    /// Waits until `done` holds, failing as `what` after [`JOB_END_TIMEOUT_S`].
    async fn wait_for(what: &str, done: impl Fn() -> bool) {
        let t0 = std::time::Instant::now();
        while !done() {
            assert!(t0.elapsed().as_secs_f64() < JOB_END_TIMEOUT_S, "{what}");
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }

    /// Waits until the end of job `id` is stored.
    async fn stored_end(store: &Store, id: &str) {
        let t0 = std::time::Instant::now();
        while !store
            .get_work_job(id)
            .await
            .unwrap()
            .is_some_and(|j| j.state.is_finished())
        {
            assert!(t0.elapsed().as_secs_f64() < JOB_END_TIMEOUT_S);
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }

    async fn body_of(r: Response) -> Vec<u8> {
        axum::body::to_bytes(r.into_body(), usize::MAX)
            .await
            .unwrap()
            .to_vec()
    }

    #[tokio::test]
    async fn a_finished_job_reads_the_same_from_a_new_store_and_runner() {
        let dir = tempfile::tempdir().unwrap();
        let first = store(&dir).await;
        let jobs = runner(&first, "aaaa");
        let id = finished_job(&jobs, br#"{"rows":[1,2,3]}"#).await;
        let before = serde_json::to_value(jobs.get(&id).await.unwrap().unwrap()).unwrap();
        first.close().await;

        let second = store(&dir).await;
        let restarted = runner(&second, "bbbb");
        let after = serde_json::to_value(restarted.get(&id).await.unwrap().unwrap()).unwrap();
        assert_eq!(before, after);
        assert_eq!(after["state"], "succeeded");
        let result = restarted.result(&id).await.unwrap().unwrap().unwrap();
        assert_eq!(result.status(), StatusCode::OK);
        assert_eq!(
            result.headers()[header::CONTENT_TYPE],
            HeaderValue::from_static("application/json")
        );
        assert_eq!(body_of(result).await, br#"{"rows":[1,2,3]}"#);
        // a finished job of an earlier process cannot be cancelled
        let cancel = restarted
            .cancel(&id, Duration::ZERO)
            .await
            .unwrap()
            .unwrap();
        assert_eq!(cancel.unwrap_err().detail.code, "job_finished");
    }

    #[tokio::test]
    async fn a_result_above_the_cap_is_kept_in_memory_only() {
        let dir = tempfile::tempdir().unwrap();
        let first = store(&dir).await;
        let jobs = runner(&first, "aaaa").with_result_cap(8);
        let small = finished_job(&jobs, b"[1,2]").await;
        let large = finished_job(&jobs, b"[1,2,3,4,5,6,7,8,9]").await;
        // this process still answers both
        for id in [&small, &large] {
            let r = jobs.result(id).await.unwrap().unwrap().unwrap();
            assert_eq!(r.status(), StatusCode::OK);
        }
        let stored = first.get_work_job(&large).await.unwrap().unwrap();
        assert_eq!(stored.result_body, None);
        assert_eq!(stored.result_bytes, Some(19));

        let restarted = runner(&first, "bbbb");
        let r = restarted.result(&small).await.unwrap().unwrap().unwrap();
        assert_eq!(body_of(r).await, b"[1,2]");
        let job = restarted.get(&large).await.unwrap().unwrap();
        assert_eq!(job.state, JobState::Succeeded);
        let e = restarted
            .result(&large)
            .await
            .unwrap()
            .unwrap()
            .unwrap_err();
        assert_eq!(e.status, StatusCode::NOT_FOUND);
        assert_eq!(e.detail.code, "result_not_kept");
    }

    #[tokio::test]
    async fn a_job_answered_within_the_sync_wait_is_not_kept() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = WorkJobs::new(store.clone(), Duration::from_secs(30), "aaaa");
        let r = jobs
            .run("evaluation", None, false, |_work| async {
                Ok(JobOutput {
                    status: StatusCode::CREATED,
                    body: Bytes::from_static(b"{}"),
                    location: None,
                    failure: None,
                })
            })
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::CREATED);
        assert_eq!(store.count_work_jobs().await.unwrap(), 0);
    }

    #[tokio::test]
    async fn a_failed_job_answers_its_error_after_a_restart() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = runner(&store, "aaaa");
        let response = jobs
            .run("prediction", Some("SCD2".into()), false, |_work| async {
                tokio::time::sleep(COMPUTE).await;
                Err(ApiError::invalid_field(
                    "from",
                    "no records before 1993-01-01",
                ))
            })
            .await
            .unwrap();
        let id = id_of(&response);
        stored_end(&store, &id).await;
        let restarted = runner(&store, "bbbb");
        let job = restarted.get(&id).await.unwrap().unwrap();
        assert_eq!(job.state, JobState::Failed);
        assert_eq!(job.error.as_ref().unwrap()["field"], "from");
        let r = restarted.result(&id).await.unwrap().unwrap().unwrap();
        assert_eq!(r.status(), StatusCode::UNPROCESSABLE_ENTITY);
        let body: serde_json::Value = serde_json::from_slice(&body_of(r).await).unwrap();
        assert_eq!(body["error"]["code"], "validation_failed");
        assert_eq!(body["error"]["field"], "from");
    }

    /// A prediction job's result names the run it stored, from this process and after a
    /// restart, in `Content-Location` (the 201 that created it named it in `Location`; a
    /// replayed result creates nothing); a simulation's result, a resource of its own,
    /// names none.
    #[tokio::test]
    async fn a_replayed_result_names_the_run_it_shows_also_after_a_restart() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = runner(&store, "aaaa");
        let response = jobs
            .run("prediction", Some("SCD2".into()), false, |_work| async {
                tokio::time::sleep(COMPUTE).await;
                Ok(JobOutput::json(
                    StatusCode::CREATED,
                    &serde_json::json!({"id": 7, "rows": []}),
                )?
                .with_location(run_path(7)))
            })
            .await
            .unwrap();
        let id = id_of(&response);
        stored_end(&store, &id).await;
        let simulation = jobs
            .run("simulation", Some("SCD2".into()), false, |_work| async {
                tokio::time::sleep(COMPUTE).await;
                JobOutput::json(StatusCode::OK, &serde_json::json!({"id": 8, "rows": []}))
            })
            .await
            .unwrap();
        let simulation = id_of(&simulation);
        stored_end(&store, &simulation).await;
        let restarted = runner(&store, "bbbb");
        for (who, runner) in [("live", &jobs), ("stored", &restarted)] {
            let r = runner.result(&id).await.unwrap().unwrap().unwrap();
            assert_eq!(r.status(), StatusCode::OK, "{who}");
            assert_eq!(
                r.headers()[header::CONTENT_LOCATION],
                "/api/v1/runs/7",
                "{who}"
            );
            assert!(r.headers().get(header::LOCATION).is_none(), "{who}");
            let r = runner.result(&simulation).await.unwrap().unwrap().unwrap();
            assert!(r.headers().get(header::CONTENT_LOCATION).is_none(), "{who}");
        }
    }

    #[test]
    fn a_stored_result_names_its_resource_by_the_jobs_kind() {
        let run = br#"{"id": 12, "satellite": "SCD1"}"#;
        assert_eq!(
            stored_result_location("prediction", run).as_deref(),
            Some("/api/v1/runs/12")
        );
        assert_eq!(
            stored_result_location("nightly", run).as_deref(),
            Some("/api/v1/jobs/12")
        );
        assert_eq!(stored_result_location("evaluation", run), None);
        assert_eq!(stored_result_location("prediction", b"not json"), None);
        assert_eq!(
            stored_result_location("prediction", br#"{"id": "x"}"#),
            None
        );
    }

    /// A job ending with a busy store's 503 answers at its `/result`, from this process
    /// and after a restart, the 503 with a `Retry-After` within the store's wait; the same
    /// error stored long ago asks for the shortest wait, 1 s, not a fresh one.
    #[tokio::test]
    async fn a_replayed_busy_store_error_keeps_retry_after_counted_from_the_jobs_end() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = runner(&store, "aaaa");
        let response = jobs
            .run("prediction", Some("SCD2".into()), false, |_work| async {
                tokio::time::sleep(COMPUTE).await;
                Err(ApiError::store_busy())
            })
            .await
            .unwrap();
        let id = id_of(&response);
        stored_end(&store, &id).await;
        let restarted = runner(&store, "bbbb");
        for (who, r) in [
            ("live", jobs.result(&id).await.unwrap().unwrap().unwrap()),
            (
                "stored",
                restarted.result(&id).await.unwrap().unwrap().unwrap(),
            ),
        ] {
            assert_503_with_retry_after(&r, who);
            let body: serde_json::Value = serde_json::from_slice(&body_of(r).await).unwrap();
            assert_eq!(body["error"]["code"], "store_busy", "{who}");
        }

        // the same error, stored for a job that ended long ago
        store
            .insert_work_job(&NewWorkJob {
                id: "old-1",
                kind: "prediction",
                satellite: Some("SCD2"),
                created_at: "2026-01-01T00:00:00.000Z",
                owner: crate::jobs::instance::current(),
                lease_s: 60,
            })
            .await
            .unwrap();
        let json = serde_json::to_string(&ApiError::store_busy().detail).unwrap();
        store
            .finish_work_job(
                "old-1",
                &WorkJobEnd {
                    state: JobState::Failed,
                    finished_at: "2026-01-01T00:00:01.000Z",
                    progress_fraction: 0.0,
                    progress_stage: "",
                    error: Some(StoredError {
                        status: 503,
                        json: &json,
                    }),
                    result: None,
                },
                FINISHED_JOBS_KEPT,
            )
            .await
            .unwrap();
        let r = restarted.result("old-1").await.unwrap().unwrap().unwrap();
        assert_eq!(r.status(), StatusCode::SERVICE_UNAVAILABLE);
        assert_eq!(r.headers()[header::RETRY_AFTER], "1");
    }

    /// A job whose end meets a busy store (a write lock held past the busy timeout)
    /// stores it once the store is free again: before, its row stayed `running` under
    /// this live process until the next start marked it interrupted and lost its result.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_jobs_end_is_stored_after_a_busy_store_frees() {
        use sqlx::Connection;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.db");
        let store = Store::open_with_busy_timeout(&path, Duration::from_millis(100))
            .await
            .unwrap();
        let jobs = runner(&store, "aaaa");
        let (go_tx, go_rx) = tokio::sync::oneshot::channel::<()>();
        let response = jobs
            .run(
                "simulation",
                Some("SCD1".into()),
                false,
                |_work| async move {
                    let _ = go_rx.await;
                    Ok(JobOutput {
                        status: StatusCode::OK,
                        body: Bytes::from_static(b"[1]"),
                        location: None,
                        failure: None,
                    })
                },
            )
            .await
            .unwrap();
        let id = id_of(&response);
        let mut lock = sqlx::SqliteConnection::connect(&format!("sqlite://{}", path.display()))
            .await
            .unwrap();
        sqlx::query("BEGIN EXCLUSIVE")
            .execute(&mut lock)
            .await
            .unwrap();
        // the job ends while the lock is held: its first attempts meet a busy store
        go_tx.send(()).unwrap();
        tokio::time::sleep(
            crate::store::sqlite_error::END_WRITE_PAUSE + Duration::from_millis(200),
        )
        .await;
        assert_eq!(
            jobs.get(&id).await.unwrap().unwrap().state,
            JobState::Succeeded
        );
        sqlx::query("ROLLBACK").execute(&mut lock).await.unwrap();
        lock.close().await.unwrap();
        stored_end(&store, &id).await;
        let stored = store.get_work_job(&id).await.unwrap().unwrap();
        assert_eq!(stored.state, JobState::Succeeded);
        assert_eq!(stored.result_body.as_deref(), Some(&b"[1]"[..]));
    }

    /// What is left of a wait: rounded up to whole seconds, within 1 s and the wait.
    #[test]
    fn the_remaining_wait_is_rounded_up_and_bounded() {
        let start = DateTime::parse_from_rfc3339("2026-01-01T00:00:00Z")
            .unwrap()
            .with_timezone(&Utc);
        let at = |ms: i64| start + chrono::TimeDelta::milliseconds(ms);
        assert_eq!(remaining_wait_s(2, start, at(0)), 2);
        assert_eq!(remaining_wait_s(2, start, at(999)), 2);
        assert_eq!(remaining_wait_s(2, start, at(1000)), 1);
        assert_eq!(remaining_wait_s(2, start, at(1999)), 1);
        assert_eq!(remaining_wait_s(2, start, at(86_400_000)), 1);
        // a clock step back never asks for more than the wait
        assert_eq!(remaining_wait_s(2, start, at(-5000)), 2);
    }

    /// `r` is a 503 whose `Retry-After` asks for 1 s up to the full wait.
    fn assert_503_with_retry_after(r: &Response, who: &str) {
        assert_eq!(r.status(), StatusCode::SERVICE_UNAVAILABLE, "{who}");
        let wait: u64 = r
            .headers()
            .get(header::RETRY_AFTER)
            .unwrap_or_else(|| panic!("{who}: no Retry-After"))
            .to_str()
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            (1..=super::super::error::RETRY_AFTER_S).contains(&wait),
            "{who}: {wait}"
        );
    }

    /// Every 503 carries `Retry-After` (the OpenAPI document says so of every 503): also
    /// the `cancelled` answer of a request whose job a client cancelled while it waited.
    /// The cancel itself answers with the job, although the waiting request took it.
    #[tokio::test]
    async fn a_request_whose_job_is_cancelled_while_it_waits_gets_503_with_retry_after() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        // the request waits up to 10 s for its job
        let jobs = WorkJobs::new(store.clone(), Duration::from_secs(10), "cccc");
        let request = jobs.run(
            "evaluation",
            Some("SCD1".into()),
            false,
            |work| async move {
                cancelled(&work).await;
                Err(cancelled_error())
            },
        );
        let client = async {
            tokio::time::sleep(COMPUTE).await;
            jobs.cancel("cccc-1", Duration::from_secs(5)).await
        };
        let (answer, cancel) = tokio::join!(request, client);
        assert!(cancel.unwrap().is_some(), "the job was found and cancelled");
        let e = answer.unwrap_err();
        assert_eq!(e.detail.code, CANCELLED);
        assert_503_with_retry_after(&e.into_response(), "cancelled");
    }

    #[tokio::test]
    async fn a_job_interrupted_by_a_shutdown_ends_failed_interrupted_not_cancelled() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = runner(&store, "aaaa");
        let id = computing_job(&jobs, "SCD1").await;
        jobs.interrupt_all();
        // What a shutdown waits for before the store closes: the end is stored by then.
        assert!(
            jobs.wait_until_ended(Duration::from_secs_f64(JOB_END_TIMEOUT_S))
                .await
        );
        assert!(
            store
                .get_work_job(&id)
                .await
                .unwrap()
                .is_some_and(|j| j.state.is_finished())
        );
        let restarted = runner(&store, "bbbb");
        let job = restarted.get(&id).await.unwrap().unwrap();
        assert_eq!(job.state, JobState::Failed);
        assert_eq!(job.error.as_ref().unwrap()["code"], "interrupted");
    }

    /// The owner string of a process of this host that does not exist (a pid above the
    /// kernel's maximum).
    fn gone_owner() -> String {
        let me = crate::jobs::instance::current();
        let host = me.split(':').next().unwrap();
        format!("{host}:4294967294:1:0")
    }

    #[tokio::test]
    async fn jobs_of_a_gone_owner_are_failed_at_start_up_and_others_are_left() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let gone = gone_owner();
        let elsewhere = "another-host:1:1:0";
        for (id, kind, owner, lease_s, running) in [
            ("dead-1", "simulation", gone.as_str(), 3600, true),
            ("dead-2", "simulation", gone.as_str(), 3600, false),
            ("far-1", "simulation", elsewhere, 3600, true),
            ("far-2", "simulation", elsewhere, -1, true),
            (
                "dead-night",
                crate::jobs::runner::NIGHTLY,
                gone.as_str(),
                3600,
                true,
            ),
        ] {
            store
                .insert_work_job(&NewWorkJob {
                    id,
                    kind,
                    satellite: Some("SCD1"),
                    created_at: "2026-01-01T00:00:00.000Z",
                    owner,
                    lease_s,
                })
                .await
                .unwrap();
            if running {
                store
                    .start_work_job(id, "2026-01-01T00:00:01.000Z")
                    .await
                    .unwrap();
            }
        }
        let mut marked = recover_interrupted(&store).await.unwrap();
        marked.sort();
        assert_eq!(marked, ["dead-1", "dead-2", "dead-night", "far-2"]);
        let jobs = runner(&store, "cccc");
        for id in ["dead-1", "dead-2", "dead-night", "far-2"] {
            let job = jobs.get(id).await.unwrap().unwrap();
            assert_eq!(job.state, JobState::Failed, "{id}");
            let error = job.error.unwrap();
            assert_eq!(error["code"], "interrupted");
            assert!(
                error["message"]
                    .as_str()
                    .unwrap()
                    .starts_with(INTERRUPTED_REASON),
                "{error}"
            );
            // a nightly run's night is run again by the nightly recovery, from its row;
            // any other job only when submitted again
            let message = error["message"].as_str().unwrap();
            assert_eq!(
                (
                    message.contains("submit it again"),
                    message.contains("run again by the recovery")
                ),
                (id != "dead-night", id == "dead-night"),
                "{message}"
            );
            assert!(job.finished_at.is_some());
            let r = jobs.result(id).await.unwrap().unwrap().unwrap();
            assert_eq!(r.status(), StatusCode::SERVICE_UNAVAILABLE);
            assert!(r.headers().contains_key(header::RETRY_AFTER), "{id}");
        }
        // another host's job within its lease is left running
        let far = jobs.get("far-1").await.unwrap().unwrap();
        assert_eq!(far.state, JobState::Running);
        let e = jobs
            .cancel("far-1", Duration::ZERO)
            .await
            .unwrap()
            .unwrap()
            .unwrap_err();
        assert_eq!(e.detail.code, "job_elsewhere");
        // a second start finds nothing more
        assert!(recover_interrupted(&store).await.unwrap().is_empty());
    }

    /// A prediction job killed after it stored its run and before it stored its end is
    /// ended succeeded with that run by the next start (its client reads the run, and
    /// does not submit it again to store it twice); one killed before it stored its run
    /// is failed as interrupted.
    #[tokio::test]
    async fn a_prediction_job_killed_after_storing_its_run_ends_succeeded_with_it() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let sat = crate::bundled::satellite("SCD1").unwrap();
        store
            .load_bundled_once(&[(sat, Vec::new())], &[], "test")
            .await
            .unwrap();
        let gone = gone_owner();
        for id in ["stored-1", "unstored-1"] {
            store
                .insert_work_job(&NewWorkJob {
                    id,
                    kind: PREDICTION,
                    satellite: Some("SCD1"),
                    created_at: "2026-01-01T00:00:00.000Z",
                    owner: &gone,
                    lease_s: 3600,
                })
                .await
                .unwrap();
            store
                .start_work_job(id, "2026-01-01T00:00:01.000Z")
                .await
                .unwrap();
        }
        let run_id = store
            .insert_run(&crate::store::NewRun {
                work_job_id: Some("stored-1".into()),
                ..crate::store::tests::empty_run(None)
            })
            .await
            .unwrap();
        let mut ended = recover_interrupted(&store).await.unwrap();
        ended.sort();
        assert_eq!(ended, ["stored-1", "unstored-1"]);
        let jobs = runner(&store, "cccc");
        let done = jobs.get("stored-1").await.unwrap().unwrap();
        assert_eq!(done.state, JobState::Succeeded);
        assert!(done.error.is_none() && done.finished_at.is_some());
        let r = jobs.result("stored-1").await.unwrap().unwrap().unwrap();
        assert_eq!(r.status(), StatusCode::OK);
        assert_eq!(
            r.headers()[header::CONTENT_LOCATION],
            run_path(run_id).as_str()
        );
        let body = axum::body::to_bytes(r.into_body(), usize::MAX)
            .await
            .unwrap();
        let run: serde_json::Value = serde_json::from_slice(&body).unwrap();
        assert_eq!(run["id"], run_id, "{run}");
        assert_eq!(run["satellite"], "SCD1", "{run}");
        let failed = jobs.get("unstored-1").await.unwrap().unwrap();
        assert_eq!(failed.state, JobState::Failed);
        assert_eq!(failed.error.unwrap()["code"], "interrupted");
        // one run, never a second one for the job
        assert_eq!(
            store.run_of_work_job("stored-1").await.unwrap(),
            Some(run_id)
        );
        assert_eq!(store.run_of_work_job("unstored-1").await.unwrap(), None);
        assert!(recover_interrupted(&store).await.unwrap().is_empty());
    }

    /// Waits until job `id` has ended and its end is stored; the job as this runner reads it.
    async fn ended(jobs: &WorkJobs, id: &str) -> WorkJob {
        stored_end(&jobs.store, id).await;
        jobs.get(id).await.unwrap().unwrap()
    }

    /// Cancels running job `id` without waiting for it to stop.
    async fn cancel_at_once(jobs: &WorkJobs, id: &str) {
        jobs.cancel(id, Duration::ZERO)
            .await
            .unwrap()
            .unwrap()
            .unwrap();
    }

    /// A job of `satellite` that computes until it is cancelled.
    async fn computing_job(jobs: &WorkJobs, satellite: &str) -> String {
        let response = jobs
            .run(
                "simulation",
                Some(satellite.into()),
                false,
                |work| async move {
                    cancelled(&work).await;
                    Err(cancelled_error())
                },
            )
            .await
            .unwrap();
        assert_eq!(response.status(), StatusCode::ACCEPTED);
        id_of(&response)
    }

    /// Asserts that `job` ended `cancelled` because its satellite `name` was deleted, and
    /// that its `/result`, from this runner and from a restarted one, says so.
    async fn assert_cancelled_by_deletion(jobs: &WorkJobs, job: &WorkJob, name: &str) {
        assert_eq!(job.state, JobState::Cancelled, "{job:?}");
        let error = job.error.as_ref().unwrap();
        assert_eq!(error["code"], SATELLITE_DELETED, "{error}");
        let message = error["message"].as_str().unwrap();
        assert!(
            message.contains(&format!("satellite '{name}' was deleted")),
            "{message}"
        );
        let restarted = runner(&jobs.store, "ffff");
        for (who, runner) in [("live", jobs), ("stored", &restarted)] {
            let e = runner.result(&job.id).await.unwrap().unwrap().unwrap_err();
            assert_eq!(e.detail.code, "job_cancelled", "{who}");
            assert!(
                e.detail
                    .message
                    .contains(&format!("satellite '{name}' was deleted")),
                "{who}: {}",
                e.detail.message
            );
        }
        let stored = restarted.get(&job.id).await.unwrap().unwrap();
        assert_eq!(stored.state, JobState::Cancelled);
        assert_eq!(stored.error.unwrap()["code"], SATELLITE_DELETED);
    }

    /// A committed delete of a satellite cancels its queued and running jobs, which end
    /// `cancelled` saying that the satellite was deleted; another satellite's job and a
    /// delete that did not commit leave jobs alone.
    #[tokio::test]
    async fn a_committed_satellite_delete_cancels_its_jobs_saying_why() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = runner(&store, "aaaa");
        let running = computing_job(&jobs, "SCD1").await;
        let other = computing_job(&jobs, "SCD2").await;
        // a delete that fails (its satellite has records, say) cancels nothing
        drop(jobs.satellite_deletion("SCD1"));
        assert_eq!(jobs.active(), 2);

        let cancelled = jobs.satellite_deletion("SCD1").committed();
        assert_eq!(cancelled, std::slice::from_ref(&running));
        let job = ended(&jobs, &running).await;
        assert_cancelled_by_deletion(&jobs, &job, "SCD1").await;
        assert_eq!(
            jobs.get(&other).await.unwrap().unwrap().state,
            JobState::Running
        );
        cancel_at_once(&jobs, &other).await;
    }

    /// Jobs whose computation has passed its last cancellation check while their
    /// satellite is being deleted — one stored its run just before the delete (which
    /// takes it with the satellite), one found the satellite gone — end `cancelled`
    /// once the delete has committed: neither `succeeded` with a run that no longer
    /// exists nor `failed` with a 404.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_job_storing_while_its_satellite_is_deleted_ends_cancelled() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = runner(&store, "aaaa");
        let (go_tx, go_rx) = tokio::sync::watch::channel(false);
        let mut ids = Vec::new();
        for stored in [true, false] {
            let mut go = go_rx.clone();
            let response = jobs
                .run(
                    "prediction",
                    Some("SCD1".into()),
                    false,
                    move |_work| async move {
                        // past its last check: it no longer looks at its handle
                        let _ = go.wait_for(|g| *g).await;
                        if stored {
                            JobOutput::json(StatusCode::CREATED, &serde_json::json!({"id": 7}))
                        } else {
                            Err(StoreError::NotFound {
                                entity: "satellite",
                                key: "SCD1".into(),
                            }
                            .into())
                        }
                    },
                )
                .await
                .unwrap();
            ids.push(id_of(&response));
        }
        let deletion = jobs.satellite_deletion("SCD1");
        go_tx.send(true).unwrap();
        // Both computations return while the delete is under way; their ends wait for it
        // (the runner's wait is bounded far above this).
        let t0 = std::time::Instant::now();
        while t0.elapsed() < Duration::from_secs(2) {
            assert!(
                ids.iter()
                    .all(|id| !jobs.get_live(id).unwrap().state.is_finished()),
                "a job of a satellite being deleted ended before the delete did"
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        assert_eq!(deletion.committed().len(), 2);
        for id in &ids {
            let job = ended(&jobs, id).await;
            assert_cancelled_by_deletion(&jobs, &job, "SCD1").await;
        }
    }

    /// A job of a satellite being deleted whose delete does not commit ends as its
    /// computation says.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_job_ends_as_computed_when_its_satellites_delete_fails() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = runner(&store, "aaaa");
        let (go_tx, go_rx) = tokio::sync::oneshot::channel::<()>();
        let response = jobs
            .run(
                "prediction",
                Some("SCD1".into()),
                false,
                move |_work| async move {
                    let _ = go_rx.await;
                    JobOutput::json(StatusCode::CREATED, &serde_json::json!({"id": 7}))
                },
            )
            .await
            .unwrap();
        let id = id_of(&response);
        let deletion = jobs.satellite_deletion("SCD1");
        go_tx.send(()).unwrap();
        drop(deletion);
        assert_eq!(ended(&jobs, &id).await.state, JobState::Succeeded);
    }

    /// A satellite created again under a deleted one's name waits for the jobs of that
    /// name, which it cancels, to end.
    #[tokio::test]
    async fn jobs_of_a_deleted_satellites_name_are_ended_before_it_is_created_again() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = runner(&store, "aaaa");
        let id = computing_job(&jobs, "SCD1").await;
        assert!(
            jobs.end_jobs_of_deleted_satellite("SCD1", Duration::from_secs_f64(JOB_END_TIMEOUT_S))
                .await
        );
        let job = ended(&jobs, &id).await;
        assert_cancelled_by_deletion(&jobs, &job, "SCD1").await;
        // one that does not stop in time is reported
        let (keep, hold) = tokio::sync::oneshot::channel::<()>();
        let response = jobs
            .run(
                "simulation",
                Some("SCD1".into()),
                false,
                |_work| async move {
                    let _ = hold.await;
                    Err(cancelled_error())
                },
            )
            .await
            .unwrap();
        assert!(
            !jobs
                .end_jobs_of_deleted_satellite("SCD1", Duration::from_millis(100))
                .await
        );
        drop(keep);
        ended(&jobs, &id_of(&response)).await;
    }

    /// A succeeded job reads done in full, live and stored, whatever its computation last
    /// reported; a failed one keeps the progress it stopped at.
    #[tokio::test]
    async fn a_succeeded_job_reads_done_and_a_failed_one_where_it_stopped() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = runner(&store, "aaaa");
        for succeed in [true, false] {
            let response = jobs
                .run("simulation", None, false, move |work| async move {
                    tokio::time::sleep(COMPUTE).await;
                    work.report(0.4, "SCD2: reading records");
                    if succeed {
                        Ok(JobOutput {
                            status: StatusCode::OK,
                            body: Bytes::from_static(b"{}"),
                            location: None,
                            failure: None,
                        })
                    } else {
                        Err(ApiError::new(
                            StatusCode::UNPROCESSABLE_ENTITY,
                            "invalid",
                            "no",
                        ))
                    }
                })
                .await
                .unwrap();
            let id = id_of(&response);
            let live = ended(&jobs, &id).await;
            let stored = store.get_work_job(&id).await.unwrap().unwrap();
            let expected = if succeed {
                (1.0, "done")
            } else {
                (0.4, "SCD2: reading records")
            };
            assert_eq!(
                (live.progress.fraction, live.progress.stage.as_str()),
                expected
            );
            assert_eq!(
                (stored.progress_fraction, stored.progress_stage.as_str()),
                expected
            );
        }
    }

    /// A request that goes away during the synchronous wait cancels a job started with
    /// [`ClientGone::Cancel`]; one started with [`ClientGone::RunToEnd`] computes to its
    /// end and keeps its result.
    #[tokio::test]
    async fn a_client_gone_cancels_only_a_job_that_is_not_to_run_to_its_end() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = WorkJobs::new(store.clone(), Duration::from_secs(30), "aaaa");
        for (k, policy) in [ClientGone::RunToEnd, ClientGone::Cancel]
            .into_iter()
            .enumerate()
        {
            let request = jobs.run_exclusive(
                "nightly",
                format!("2002-03-1{k}"),
                policy,
                false,
                |work| async move {
                    tokio::time::sleep(COMPUTE * 4).await;
                    work.check().map_err(|_| cancelled_error())?;
                    Ok(JobOutput {
                        status: StatusCode::CREATED,
                        body: Bytes::from_static(b"{}"),
                        location: None,
                        failure: None,
                    })
                },
                |other| ApiError::new(StatusCode::CONFLICT, "job_running", other.id.clone()),
            );
            // The client stops waiting long before the job ends.
            assert!(tokio::time::timeout(COMPUTE, request).await.is_err());
            let job = ended(&jobs, &format!("aaaa-{}", k + 1)).await;
            let expected = match policy {
                ClientGone::RunToEnd => JobState::Succeeded,
                ClientGone::Cancel => JobState::Cancelled,
            };
            assert_eq!(job.state, expected, "{policy:?}: {job:?}");
        }
    }

    /// At most one job of a kind and key is queued or running: a second is answered by
    /// `duplicate` naming the first and starts nothing; another key, or the same once the
    /// first has ended, starts.
    #[tokio::test]
    async fn jobs_without_a_token_hold_one_slot_and_four_places_and_leave_the_rest() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = runner(&store, "aaaa");
        let tokenless_job = || {
            jobs.run_in(
                Lane::Tokenless,
                "evaluation",
                Some("SCD1".into()),
                true,
                until_cancelled,
            )
        };
        let mut tokenless = Vec::new();
        for _ in 0..MAX_ACTIVE_TOKENLESS_JOBS {
            let r = tokenless_job().await.unwrap();
            assert_eq!(r.status(), StatusCode::ACCEPTED);
            tokenless.push(id_of(&r));
        }
        // One more without a token: 503 naming the bound, with Retry-After.
        let refused = tokenless_job().await.unwrap();
        assert_eq!(refused.status(), StatusCode::SERVICE_UNAVAILABLE);
        assert!(refused.headers().contains_key(header::RETRY_AFTER));
        let body = String::from_utf8(body_of(refused).await).unwrap();
        assert!(body.contains("without a token"), "{body}");
        let state_of = |id: &str| jobs.lock().jobs.get(id).map(|e| e.state);
        let running_tokenless = || {
            tokenless
                .iter()
                .filter(|id| state_of(id) == Some(JobState::Running))
                .count()
        };
        // Only one of them runs; the others wait for the lane's one slot.
        wait_for("a tokenless job runs", || {
            running_tokenless() >= TOKENLESS_SLOTS
        })
        .await;
        // An operator's job is accepted and runs at once in the slot left free.
        let operator = id_of(
            &jobs
                .run("evaluation", Some("SCD1".into()), true, until_cancelled)
                .await
                .unwrap(),
        );
        wait_for("operator's job waits", || {
            state_of(&operator) == Some(JobState::Running)
        })
        .await;
        assert_eq!(
            running_tokenless(),
            TOKENLESS_SLOTS,
            "tokenless jobs running"
        );
        jobs.interrupt_all();
        assert!(
            jobs.wait_until_ended(Duration::from_secs_f64(JOB_END_TIMEOUT_S))
                .await
        );
    }

    #[tokio::test]
    async fn an_exclusive_job_refuses_a_duplicate_of_its_key_while_unfinished() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = runner(&store, "aaaa");
        let start = |key: &str| {
            jobs.run_exclusive(
                "nightly",
                key.to_owned(),
                ClientGone::Cancel,
                false,
                |work| async move {
                    cancelled(&work).await;
                    Err(cancelled_error())
                },
                |other| {
                    ApiError::new(
                        StatusCode::CONFLICT,
                        "job_running",
                        format!("{} is {}", other.id, other.state.as_str()),
                    )
                },
            )
        };
        let first = id_of(&start("2002-03-13").await.unwrap());
        let e = start("2002-03-13").await.unwrap_err();
        assert_eq!(e.detail.code, "job_running");
        assert!(e.detail.message.starts_with(&first), "{}", e.detail.message);
        assert_eq!(jobs.active(), 1);
        let other = id_of(&start("2002-03-14").await.unwrap());
        for id in [&first, &other] {
            jobs.cancel(id, Duration::ZERO)
                .await
                .unwrap()
                .unwrap()
                .unwrap();
            ended(&jobs, id).await;
        }
        assert_eq!(
            start("2002-03-13").await.unwrap().status(),
            StatusCode::ACCEPTED
        );
        jobs.interrupt_all();
        assert!(
            jobs.wait_until_ended(Duration::from_secs_f64(JOB_END_TIMEOUT_S))
                .await
        );
    }

    /// Time limit of the tests of the time limit.
    const TINY_TIME_LIMIT: Duration = Duration::from_millis(100);

    /// A nightly run of `key` (heavy, in the nightly lane) that computes until cancelled.
    /// Heavy work that runs until it is cancelled.
    async fn until_cancelled(work: Work) -> Result<JobOutput, ApiError> {
        cancelled(&work).await;
        Err(cancelled_error())
    }

    async fn nightly_until_cancelled(jobs: &WorkJobs, key: &str) -> String {
        let r = jobs
            .run_exclusive(
                crate::jobs::runner::NIGHTLY,
                key.to_owned(),
                ClientGone::RunToEnd,
                true,
                |work| async move {
                    cancelled(&work).await;
                    Err(cancelled_error())
                },
                |other| ApiError::new(StatusCode::CONFLICT, "job_running", other.id.clone()),
            )
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::ACCEPTED);
        id_of(&r)
    }

    #[tokio::test]
    async fn a_job_past_its_time_limit_ends_cancelled_saying_so_and_a_nightly_run_has_none() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = runner(&store, "aaaa").with_time_limit(TINY_TIME_LIMIT);
        let evaluation = id_of(
            &jobs
                .run_in(
                    Lane::Tokenless,
                    "evaluation",
                    Some("SCD1".into()),
                    true,
                    |work| async move {
                        cancelled(&work).await;
                        Err(cancelled_error())
                    },
                )
                .await
                .unwrap(),
        );
        let nightly = nightly_until_cancelled(&jobs, "2002-03-13").await;
        let job = ended(&jobs, &evaluation).await;
        assert_eq!(job.state, JobState::Cancelled);
        let error = job.error.unwrap();
        assert_eq!(error["code"], TIME_LIMIT_REACHED);
        let message = error["message"].as_str().unwrap();
        assert!(
            message.contains("time limit of 0.1 s")
                && message.contains("--job-time-limit-s")
                && message.contains("SPINAXIS_JOB_TIME_LIMIT_S"),
            "{message}"
        );
        // Its result says why it has none, from memory and from the store.
        let e = jobs
            .result(&evaluation)
            .await
            .unwrap()
            .unwrap()
            .unwrap_err();
        assert_eq!(e.detail.code, "job_cancelled");
        assert!(
            e.detail.message.contains("time limit"),
            "{}",
            e.detail.message
        );
        let stored = store.get_work_job(&evaluation).await.unwrap().unwrap();
        assert_eq!(stored.state, JobState::Cancelled);
        assert!(
            stored.error.unwrap().contains(TIME_LIMIT_REACHED),
            "the stored error names the limit"
        );
        // The nightly run is not bounded by it: still running well past the limit.
        tokio::time::sleep(TINY_TIME_LIMIT * 5).await;
        assert_eq!(
            jobs.get(&nightly).await.unwrap().unwrap().state,
            JobState::Running
        );
        cancel_at_once(&jobs, &nightly).await;
        assert_eq!(ended(&jobs, &nightly).await.state, JobState::Cancelled);
        // A job that ends within its limit succeeds as before.
        let quick = finished_job(&jobs, b"{}").await;
        assert_eq!(
            jobs.get(&quick).await.unwrap().unwrap().state,
            JobState::Succeeded
        );
    }

    #[tokio::test]
    async fn a_nightly_run_starts_at_once_while_the_shared_slots_are_full() {
        let dir = tempfile::tempdir().unwrap();
        let store = store(&dir).await;
        let jobs = runner(&store, "aaaa");
        let state_of = |id: &str| jobs.lock().jobs.get(id).map(|e| e.state);
        // An anonymous evaluation and an operator's fill both shared slots; one more
        // waits.
        let mut shared = vec![id_of(
            &jobs
                .run_in(
                    Lane::Tokenless,
                    "evaluation",
                    Some("SCD1".into()),
                    true,
                    until_cancelled,
                )
                .await
                .unwrap(),
        )];
        for _ in 1..=MAX_CONCURRENT_SIMULATIONS {
            shared.push(id_of(
                &jobs
                    .run("evaluation", Some("SCD2".into()), true, until_cancelled)
                    .await
                    .unwrap(),
            ));
        }
        wait_for("the shared slots are full", || {
            shared
                .iter()
                .filter(|id| state_of(id) == Some(JobState::Running))
                .count()
                == MAX_CONCURRENT_SIMULATIONS
        })
        .await;
        // The nightly run starts at once in its own slot.
        let nightly = nightly_until_cancelled(&jobs, "2002-03-13").await;
        wait_for("the nightly run starts", || {
            state_of(&nightly) == Some(JobState::Running)
        })
        .await;
        assert_eq!(
            shared
                .iter()
                .filter(|id| state_of(id) == Some(JobState::Queued))
                .count(),
            1,
            "the shared work beyond its slots still waits"
        );
        // A second night waits for the nightly slot, not for the shared ones.
        let second = nightly_until_cancelled(&jobs, "2002-03-14").await;
        tokio::time::sleep(QUEUED_CANCEL_POLL * 4).await;
        assert_eq!(state_of(&second), Some(JobState::Queued));
        cancel_at_once(&jobs, &nightly).await;
        wait_for("the second night starts", || {
            state_of(&second) == Some(JobState::Running)
        })
        .await;
        jobs.interrupt_all();
        assert!(
            jobs.wait_until_ended(Duration::from_secs_f64(JOB_END_TIMEOUT_S))
                .await
        );
    }
}
