//! Nightly jobs, alerts, forecast accuracy and products:
//!
//! - `POST /api/v1/jobs/nightly` (operator) — run the nightly job now, optional body
//!   `{"date": "YYYY-MM-DD", "force": false}` (default: today UTC). 201 with the job when
//!   it ran, 200 with the existing job when that date already succeeded (send
//!   `"force": true` to run it again in place), 409 `job_running` when a process (this
//!   one or another within its lease) is running it or this server has one queued for
//!   the date, or when the date's job was cancelled (`job_cancelled`; `force` runs it
//!   again). Those answers come at once, before a job waits for a slot of long
//!   computations (the claim's own rule, [`NightlyRunner::refusal`]);
//! - `GET /api/v1/jobs?limit=&before=` (newest first, a page at a time: [`paging`]),
//!   `GET /api/v1/jobs/{id}`, `DELETE /api/v1/jobs/{id}` (operator; a runner job's id,
//!   or the integer id of a nightly row this server runs: [`crate::store::Store::cancel_running_job`]).
//!   A nightly row's `request` is what its latest attempt was asked to run (its one
//!   satellite or every active one, model, horizon, stale limit, history, products
//!   folder, originator: [`crate::store::jobs::NightlyJobRequest`]), the night a recovery of
//!   that attempt runs again; `null` on a row claimed before it was stored;
//! - `GET /api/v1/alerts?active=true&satellite=&limit=&before=` — active = open and not
//!   acknowledged, a page at a time;
//!   `POST /api/v1/alerts/{id}/ack` (operator; it covers the alert's first date and
//!   measure as acknowledged: a job finding it worse makes it active again);
//! - `GET /api/v1/satellites/{name}/accuracy` — scores of earlier forecasts by the model
//!   that made them, mode and lead time (the latest night's model's at the top level);
//! - `GET /api/v1/satellites/{name}/products/latest.aem` and `latest.csv`.

use axum::Json;
use axum::body::Bytes;
use axum::extract::{OriginalUri, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use chrono::{NaiveDate, Utc};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::auth::OperatorAuth;
use super::error::{ApiError, ApiResult, ErrorBody, NIGHT_FAILED};
use super::extract::{ApiPath, ApiQuery, parse_json};
use super::paging;
use super::work_jobs::{ClientGone, JobOutput, WorkJob, cancelled_error};
use crate::jobs::runner::{JobError, NIGHTLY, NightlyRunner, RunOutcome, Trigger};
use crate::rules::scoring::{LeadAccuracy, accuracy_by_lead};
use crate::store::StoreError;
use crate::store::jobs::{Alert, Job, JobStatus};

/// The routes of this module, merged into the service's router.
pub fn routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(post_nightly))
        .routes(routes!(list_jobs))
        .routes(routes!(get_job, delete_job))
        .routes(routes!(get_job_result))
        .routes(routes!(list_alerts))
        .routes(routes!(ack_alert))
        .routes(routes!(accuracy))
        .routes(routes!(latest_aem))
        .routes(routes!(latest_csv))
}

/// Body of `POST /jobs/nightly` (optional).
#[derive(Debug, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NightlyRequest {
    /// The job's date (default: today, UTC). Records up to this date are used.
    #[schema(value_type = Option<String>, format = Date, pattern = "^(19[0-9]{2}|20[0-9]{2}|2100)-(0[1-9]|1[0-2])-(0[1-9]|[12][0-9]|3[01])$")]
    #[serde(default, deserialize_with = "crate::domain::strict_serde::opt_date")]
    pub date: Option<NaiveDate>,
    /// Run again even if the job for this date already succeeded (in place: nothing is
    /// duplicated).
    #[serde(default)]
    pub force: bool,
}

/// Runs the nightly job now for every active satellite. It runs in the nightly slot,
/// apart from the slots the simulations, prediction runs and evaluations share: however
/// many of those run or wait, it starts at once (behind another nightly run only).
#[utoipa::path(post, path = "/api/v1/jobs/nightly", tag = "jobs", request_body(content = Option<NightlyRequest>),
    security(("bearer" = [])),
    responses((status = 201, description = "the job ran (`Location: /api/v1/jobs/{id}`)", body = Job,
            headers(("Location" = String, description = "The job"))),
        (status = 200, description = "the job for this date had already succeeded (not re-run)", body = Job),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 202, description = "Still running after `--sync-wait-ms`: the job (`Location: /api/v1/jobs/{id}`); the job row is its result at `/api/v1/jobs/{id}/result`", body = WorkJob,
            headers(("Location" = String, description = "The job resource"))),
        (status = 409, description = "(`job_running`, answered at once) a job for this date is running, in this server or another process within its lease (the message says which), or is queued in this server (the message names it), or (`job_cancelled`) the job for this date was cancelled and `force` was not given", body = ErrorBody), (status = 422, body = ErrorBody),
        (status = 503, description = "Cancelled (request time limit, shutdown), too many jobs queued (`jobs_busy`, with `Retry-After`) or the store busy (`store_busy`, with `Retry-After`)", body = ErrorBody)))]
pub async fn post_nightly(
    State(state): State<AppState>,
    _op: OperatorAuth,
    headers: axum::http::HeaderMap,
    body: Bytes,
) -> ApiResult<Response> {
    let req: NightlyRequest = if body.iter().all(|b| b.is_ascii_whitespace()) {
        NightlyRequest::default()
    } else if super::extract::body_kind(&headers) != Some(super::extract::BodyKind::Json) {
        return Err(ApiError::unsupported_media_type(
            "expected Content-Type: application/json (or no body)",
        ));
    } else {
        // `null` is the same as no body.
        super::extract::refuse_array_body(&body)?;
        parse_json::<Option<NightlyRequest>>(&body)?.unwrap_or_default()
    };
    let date = req.date.unwrap_or_else(|| Utc::now().date_naive());
    crate::jobs::runner::check_job_date(date, Utc::now().date_naive()).map_err(nightly_error)?;
    let runner = NightlyRunner::new(state.store.clone(), state.settings.jobs.config.clone());
    // What the run's claim would answer without running (the date's job running here or
    // in another live process within its lease, already succeeded, cancelled) is answered
    // at once, not after waiting for a slot of long computations.
    if let Some(outcome) = runner
        .refusal(date, req.force)
        .await
        .map_err(nightly_error)?
    {
        return nightly_answer(outcome).map(JobOutput::into_response);
    }
    // A job for the date already queued (or started, not yet claimed) in this server is
    // not queued behind: 409 naming it.
    state
        .work_jobs
        .run_exclusive(
            NIGHTLY,
            date.to_string(),
            // A client that stops waiting (a proxy's time limit, `curl -m`) must not stop
            // the night's runs and products: only `DELETE /api/v1/jobs/{id}` does.
            ClientGone::RunToEnd,
            true,
            move |work| async move {
                match runner.run(date, Trigger::Api, req.force, &work).await {
                    Ok(outcome) => nightly_answer(outcome),
                    Err(e) => Err(nightly_error(e)),
                }
            },
            move |other| {
                ApiError::new(
                    StatusCode::CONFLICT,
                    "job_running",
                    format!(
                        "the nightly job for {date} is {} in this server as job {}; poll /api/v1/jobs/{}",
                        other.state.as_str(),
                        other.id,
                        other.id
                    ),
                )
            },
        )
        .await
}

/// A nightly run's outcome as `POST /jobs/nightly` answers it: 201 with the job that ran,
/// 200 with the job that had already succeeded, 409 `job_cancelled` or `job_running`.
fn nightly_answer(outcome: RunOutcome) -> Result<JobOutput, ApiError> {
    match outcome {
        RunOutcome::Ran(job) => {
            let answer = JobOutput::json(StatusCode::CREATED, &job)?
                .with_location(super::work_jobs::job_path(job.id));
            Ok(match job.status {
                JobStatus::Failed => answer.failed_with(night_failed(&job)),
                _ => answer,
            })
        }
        RunOutcome::AlreadySucceeded(job) => JobOutput::json(StatusCode::OK, &job),
        RunOutcome::Cancelled(job) => Err(ApiError::new(
            StatusCode::CONFLICT,
            "job_cancelled",
            format!(
                "the nightly job {} for {} was cancelled; send \"force\": true to run it again",
                job.id, job.for_date
            ),
        )),
        RunOutcome::Busy(job) => Err(ApiError::new(
            StatusCode::CONFLICT,
            "job_running",
            format!(
                "the nightly job {} for {} is running {}; poll /api/v1/jobs/{}",
                job.id,
                job.for_date,
                running_where(job.owner.as_deref()),
                job.id
            ),
        )),
    }
}

/// The error of a runner job whose night ran and failed (409 `night_failed`): the night is
/// stored, with every satellite's outcome, at `/api/v1/jobs/{its id}`.
fn night_failed(job: &Job) -> ApiError {
    ApiError::new(
        StatusCode::CONFLICT,
        NIGHT_FAILED,
        format!(
            "the nightly job {} for {} ran and failed: {}; every satellite's outcome is at {}",
            job.id,
            job.for_date,
            job.error.as_deref().unwrap_or("no reason was stored"),
            super::work_jobs::job_path(job.id)
        ),
    )
}

/// A nightly run's failure in the API's words: a cancel is the runner's `cancelled`; a
/// store error is the store's answer (a busy store a 503 with `Retry-After`, never a
/// 500); anything else a generic 500 with the detail logged.
fn nightly_error(e: JobError) -> ApiError {
    match e {
        JobError::Cancelled(_) => cancelled_error(),
        JobError::Store(e) => e.into(),
        e @ JobError::FutureDate { .. } => ApiError::invalid_field("date", e.to_string()),
        other => ApiError::internal(&other),
    }
}

/// Where a running nightly job runs, in a 409 `job_running`'s message: this server, or
/// the owner written on its row.
fn running_where(owner: Option<&str>) -> String {
    match owner {
        Some(o) if o == crate::jobs::instance::current() => "in this server".into(),
        Some(o) => format!("in another process ({o})"),
        None => "in another process".into(),
    }
}

/// Query of `GET /jobs`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobsQuery {
    /// At most this many jobs ([`paging::JOBS_DEFAULT_LIMIT`] when not given).
    pub limit: Option<i64>,
    /// Only the jobs listed after the job of this id (the last id of the page before).
    pub before: Option<i64>,
}

/// Jobs, newest first (by date, then id), a page at a time: a `Link` header names the
/// next page when more jobs follow.
// The bounds and descriptions of `limit` and `before`: `openapi_truth::document_paging`.
#[utoipa::path(get, path = "/api/v1/jobs", tag = "jobs",
    params(("limit" = Option<i64>, Query, minimum = 1),
        ("before" = Option<i64>, Query, minimum = 1)),
    responses((status = 200, body = Vec<Job>,
            headers(("Link" = String, description = "The next page (`rel=\"next\"`, RFC 8288), when more jobs follow"))),
        (status = 400, body = ErrorBody),
        (status = 404, description = "`before` names no job", body = ErrorBody),
        (status = 422, body = ErrorBody)))]
pub async fn list_jobs(
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<JobsQuery>,
    OriginalUri(uri): OriginalUri,
) -> ApiResult<Response> {
    let request = paging::page_request(q.limit, q.before, paging::JOBS_DEFAULT_LIMIT)?;
    let page = state
        .store
        .jobs_page(request)
        .await
        .map_err(|e| match (e, request.before) {
            (StoreError::NotFound { .. }, Some(before)) => ApiError::not_found(format!(
                "before: no job {before} (a page's `before` is the id of the last job of the page before)"
            ))
            .with_field("before"),
            (e, _) => e.into(),
        })?;
    Ok(paging::page_response(&uri, request, page))
}

/// A job: a stored nightly job (integer id, with its per-satellite summary) or a job of
/// the runner of long computations (string id from a 202's `Location`: kind, state,
/// progress, times, result link, error).
#[derive(Debug, Serialize, ToSchema)]
#[serde(untagged)]
pub enum JobResource {
    /// A stored nightly job.
    Stored(Job),
    /// A job of the runner.
    Work(WorkJob),
}

/// One job: a stored nightly job by its integer id, or a job of the runner of long
/// computations (simulations, prediction runs, evaluations, nightly runs started over
/// HTTP) by the id of its `Location`. A simulation, prediction run or evaluation that
/// computed longer than `--job-time-limit-s` (default 1800 s, counted from its start) is
/// `cancelled` with the error `time_limit_reached`, whose message names the limit and
/// the flag; a nightly run has no such limit.
#[utoipa::path(get, path = "/api/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id: a stored job's integer id or a runner job's id", pattern = "^([0-9]{1,18}|[0-9a-f]{1,16}-[0-9]{1,18})$")),
    responses((status = 200, body = JobResource), (status = 404, body = ErrorBody)))]
pub async fn get_job(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> ApiResult<Json<JobResource>> {
    if let Ok(n) = id.parse::<i64>() {
        return Ok(Json(JobResource::Stored(state.store.get_job(n).await?)));
    }
    state
        .work_jobs
        .get(&id)
        .await?
        .map(|j| Json(JobResource::Work(j)))
        .ok_or_else(|| no_such_job(&id))
}

fn no_such_job(id: &str) -> ApiError {
    ApiError::not_found(format!(
        "no job '{id}' (the last {} finished jobs of the runner are kept)",
        super::work_jobs::FINISHED_JOBS_KEPT
    ))
}

/// The result of a runner job: the body its request would have answered had it ended in
/// time (a simulation's time series, a stored prediction run, a nightly job row), or its
/// error with the error's status.
#[utoipa::path(get, path = "/api/v1/jobs/{id}/result", tag = "jobs",
    params(("id" = String, Path, description = "A runner job's id", pattern = "^[0-9a-f]{1,16}-[0-9]{1,18}$")),
    responses((status = 200, description = "The job's result; a prediction's stored run or a nightly job's row names itself in `Content-Location` (`/api/v1/runs/{id}`, `/api/v1/jobs/{id}`), also after a restart", content_type = "application/json", body = Object,
            headers(("Content-Location" = String, description = "The resource the result shows: the stored run or the nightly job (absent for a simulation or an evaluation)"))),
        (status = 404, description = "No such job, or (`result_not_kept`) a result larger than the bodies kept across a restart, after one", body = ErrorBody),
        (status = 409, description = "The job is queued, running (`job_not_finished`) or was cancelled (`job_cancelled`; the message says why when it was not a client's cancel: its satellite deleted, or `--job-time-limit-s` reached), or a nightly run's night ran and failed (`night_failed`, naming the stored night)", body = ErrorBody),
        (status = 422, description = "The job failed on its inputs (its error)", body = ErrorBody),
        (status = 500, description = "The job failed (its error)", body = ErrorBody),
        (status = 503, description = "The job failed on a busy store (`store_busy`, its error) or was interrupted by a stop of the service (`interrupted`: submit it again; a nightly run's night is run again by the recovery); `Retry-After` is what is left of the wait counted from the job's end, at least 1 s", body = ErrorBody)))]
pub async fn get_job_result(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> ApiResult<Response> {
    // A stored night's integer id: the night is its own resource, with no result apart.
    if let Ok(row) = id.parse::<i64>()
        && state.store.get_job(row).await.is_ok()
    {
        return Err(ApiError::not_found(format!(
            "'{id}' is a stored nightly job, which has no result of its own: GET /api/v1/jobs/{id} shows it with every satellite's outcome"
        )));
    }
    state
        .work_jobs
        .result(&id)
        .await?
        .ok_or_else(|| no_such_job(&id))?
}

/// Cancels a queued or running job: a runner job by the id of its `Location`, or a
/// nightly job this server is running (scheduled, recovered or requested) by its row's
/// integer id. Its computation stops at its next check (within a second; a nightly job
/// between satellites or inside the engine's loops); answers the job, `cancelled` once it
/// has stopped.
#[utoipa::path(delete, path = "/api/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "A runner job's id, or the integer id of a nightly job's row", pattern = "^([0-9]{1,18}|[0-9a-f]{1,16}-[0-9]{1,18})$")),
    security(("bearer" = [])),
    responses((status = 200, description = "Cancelled (the job's state, or a nightly row's status, is `cancelled` once it stopped)", body = JobResource),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, description = "No such job: neither a runner job's id (kept: the last finished ones) nor a nightly job's row id", body = ErrorBody),
        (status = 409, description = "The job has already ended (`job_finished`), or another process runs it (`job_elsewhere`, the message names it)", body = ErrorBody)))]
pub async fn delete_job(
    State(state): State<AppState>,
    _op: OperatorAuth,
    ApiPath(id): ApiPath<String>,
) -> ApiResult<Json<JobResource>> {
    if let Ok(row) = id.parse::<i64>() {
        return cancel_nightly_row(&state, row).await.map(Json);
    }
    match state
        .work_jobs
        .cancel(&id, CANCEL_WAIT)
        .await?
        .ok_or_else(|| no_job_to_cancel(&id))?
    {
        Ok(job) => Ok(Json(JobResource::Work(job))),
        Err(e) => Err(e),
    }
}

/// `DELETE /jobs/{row}` of a nightly job's row: cancels the run this server has of it
/// and waits up to [`CANCEL_WAIT`] for it to stop; the row as it is then.
async fn cancel_nightly_row(state: &AppState, row: i64) -> ApiResult<JobResource> {
    let job = state.store.get_job(row).await.map_err(|e| match e {
        StoreError::NotFound { .. } => no_job_to_cancel(&row.to_string()),
        e => e.into(),
    })?;
    if job.finished_at.is_some()
        || matches!(
            job.status,
            JobStatus::Succeeded | JobStatus::Failed | JobStatus::Cancelled
        )
    {
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            "job_finished",
            format!(
                "nightly job {row} for {} has already ended ({})",
                job.for_date,
                job.status.as_str()
            ),
        ));
    }
    if !state.store.cancel_running_job(row) {
        let owner = job.owner.as_deref().unwrap_or("unknown");
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            "job_elsewhere",
            format!(
                "nightly job {row} for {} is {} in another process ({owner}), not in this server; cancel it there",
                job.for_date,
                job.status.as_str(),
            ),
        ));
    }
    let deadline = tokio::time::Instant::now() + CANCEL_WAIT;
    while state.store.is_running_job_here(row) && tokio::time::Instant::now() < deadline {
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    }
    Ok(JobResource::Stored(state.store.get_job(row).await?))
}

/// 404 of a `DELETE /jobs/{id}` that names no job, saying which ids it takes.
fn no_job_to_cancel(id: &str) -> ApiError {
    ApiError::not_found(format!(
        "no job '{id}': DELETE takes a runner job's id (as in a 202's Location, e.g. 29cb4c443d0ec85e-2; the last {} finished jobs of the runner are kept) or the integer id of a nightly job's row",
        super::work_jobs::FINISHED_JOBS_KEPT
    ))
}

/// How long `DELETE /jobs/{id}` waits for the cancelled computation to stop.
const CANCEL_WAIT: std::time::Duration = std::time::Duration::from_secs(2);

/// Query of `GET /alerts`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AlertsQuery {
    /// Only active alerts (open and not acknowledged).
    pub active: Option<bool>,
    /// Only this satellite's.
    pub satellite: Option<String>,
    /// At most this many alerts ([`paging::ALERTS_DEFAULT_LIMIT`] when not given).
    pub limit: Option<i64>,
    /// Only the alerts older than the alert of this id (the last id of the page before).
    pub before: Option<i64>,
}

/// Alerts, newest first, a page at a time: a `Link` header names the next page (with the
/// same filters) when more alerts follow.
// The bounds and descriptions of `limit` and `before`: `openapi_truth::document_paging`.
#[utoipa::path(get, path = "/api/v1/alerts", tag = "jobs",
    params(("active" = Option<bool>, Query, description = "Only open, unacknowledged alerts"),
        ("satellite" = Option<String>, Query, description = "Only this satellite's"),
        ("limit" = Option<i64>, Query, minimum = 1),
        ("before" = Option<i64>, Query, minimum = 1)),
    responses((status = 200, body = Vec<Alert>,
            headers(("Link" = String, description = "The next page (`rel=\"next\"`, RFC 8288, with the same filters), when more alerts follow"))),
        (status = 400, body = ErrorBody), (status = 404, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn list_alerts(
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<AlertsQuery>,
    OriginalUri(uri): OriginalUri,
) -> ApiResult<Response> {
    let request = paging::page_request(q.limit, q.before, paging::ALERTS_DEFAULT_LIMIT)?;
    if let Some(name) = &q.satellite {
        state.store.get_satellite(name).await?;
    }
    let page = state
        .store
        .alerts_page(q.active.unwrap_or(false), q.satellite.as_deref(), request)
        .await?;
    Ok(paging::page_response(&uri, request, page))
}

/// Acknowledges an alert (idempotent): the acknowledgement covers its first date and
/// measure as they are now; a later job that finds it worse makes it active again. An
/// alert resolved before it was acknowledged answers 409 `alert_resolved`.
#[utoipa::path(post, path = "/api/v1/alerts/{id}/ack", tag = "jobs", params(("id" = i64, Path, description = "Alert id")),
    security(("bearer" = [])),
    responses((status = 200, body = Alert), (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, body = ErrorBody),
        (status = 409, description = "(`alert_resolved`) the alert was resolved before anyone acknowledged it", body = ErrorBody)))]
pub async fn ack_alert(
    State(state): State<AppState>,
    op: OperatorAuth,
    ApiPath(id): ApiPath<i64>,
) -> ApiResult<Json<Alert>> {
    Ok(Json(state.store.acknowledge_alert(id, &op.0.name).await?))
}

/// Forecast accuracy of a satellite, by the model that made the forecasts: the nightly
/// job's model changes (by track record, or as configured), and a figure means nothing
/// without the model it is for.
#[derive(Debug, Serialize, ToSchema)]
pub struct AccuracyDto {
    /// Satellite name.
    pub satellite: String,
    /// The model of the satellite's latest nightly run (the model whose forecasts are
    /// shown now): `scored_days` and `by_lead_time` are its figures. `null` before any
    /// night ran the satellite.
    pub model: Option<String>,
    /// Number of scored forecast days of `model`.
    pub scored_days: usize,
    /// `model`'s scores by mode and lead time (1 day, 2 days, …).
    pub by_lead_time: Vec<LeadAccuracy>,
    /// Every model with scored forecasts of this satellite, `model` among them, side by
    /// side, by model name: the nights' models (both modes) and the candidate models each
    /// night scores beside its own (daily-update only, from the nights that ran
    /// candidates). Each model's figures are over its own scored days; the nightly choice
    /// compares models on the days both scored (the job summary's `model_choice`).
    pub models: Vec<ModelAccuracyDto>,
}

/// The forecast accuracy of one model.
#[derive(Debug, Serialize, ToSchema)]
pub struct ModelAccuracyDto {
    /// The model that made the forecasts.
    pub model: String,
    /// Whether it is the model of the satellite's latest nightly run.
    pub latest_night: bool,
    /// Number of its scored forecast days, both modes together.
    pub scored_days: usize,
    /// Its scores by mode and lead time (1 day, 2 days, …).
    pub by_lead_time: Vec<LeadAccuracy>,
}

/// Scores of earlier nightly forecasts against the records that arrived since, by the
/// model that made them (the night's model, or a candidate model scored beside it), by
/// mode and lead time: pointing error θ, Δα, Δδ (deg), ΔW (rpm)
/// — count, mean, sample standard deviation, RMS, largest magnitude. The top-level
/// figures are those of the model of the latest nightly run; `models` has every model's.
#[utoipa::path(get, path = "/api/v1/satellites/{name}/accuracy", tag = "jobs",
    params(("name" = String, Path, description = "Satellite name")),
    responses((status = 200, body = AccuracyDto), (status = 404, body = ErrorBody)))]
pub async fn accuracy(
    State(state): State<AppState>,
    ApiPath(name): ApiPath<String>,
) -> ApiResult<Json<AccuracyDto>> {
    let sat = state.store.get_satellite(&name).await?;
    let latest = state.store.latest_nightly_model(&sat.name).await?;
    let models: Vec<ModelAccuracyDto> = state
        .store
        .scores_by_model(&sat.name)
        .await?
        .into_iter()
        .map(|m| ModelAccuracyDto {
            latest_night: latest.as_deref() == Some(m.model.as_str()),
            scored_days: m.scores.len(),
            by_lead_time: accuracy_by_lead(&m.scores),
            model: m.model,
        })
        .collect();
    let (scored_days, by_lead_time) = models
        .iter()
        .find(|m| m.latest_night)
        .map(|m| (m.scored_days, m.by_lead_time.clone()))
        .unwrap_or_default();
    Ok(Json(AccuracyDto {
        satellite: sat.name,
        model: latest,
        scored_days,
        by_lead_time,
        models,
    }))
}

async fn latest_product(
    state: &AppState,
    name: &str,
    format: &str,
    content_type: &'static str,
) -> ApiResult<Response> {
    let sat = state.store.get_satellite(name).await?;
    let product = state.store.latest_product(&sat.name, format).await?.ok_or_else(|| {
        ApiError::not_found(format!(
            "satellite '{}' has no {format} product yet (the nightly job writes one: POST /api/v1/jobs/nightly)",
            sat.name
        ))
    })?;
    let disposition = HeaderValue::from_str(&format!("inline; filename=\"{}\"", product.file_name))
        .unwrap_or_else(|_| HeaderValue::from_static("inline"));
    Ok((
        [
            (header::CONTENT_TYPE, HeaderValue::from_static(content_type)),
            (header::CONTENT_DISPOSITION, disposition),
        ],
        product.content,
    )
        .into_response())
}

/// The latest nightly forecast as a CCSDS ADM v2 Attitude Ephemeris Message (KVN,
/// `ATTITUDE_TYPE = SPIN`, EME2000).
#[utoipa::path(get, path = "/api/v1/satellites/{name}/products/latest.aem", tag = "jobs",
    params(("name" = String, Path, description = "Satellite name")),
    responses((status = 200, description = "KVN text", content_type = "text/plain"), (status = 404, body = ErrorBody)))]
pub async fn latest_aem(
    State(state): State<AppState>,
    ApiPath(name): ApiPath<String>,
) -> ApiResult<Response> {
    latest_product(&state, &name, "aem", "text/plain; charset=utf-8").await
}

/// The latest nightly forecast as CSV (mean-of-date and EME2000 axis, W, θ', band flag).
#[utoipa::path(get, path = "/api/v1/satellites/{name}/products/latest.csv", tag = "jobs",
    params(("name" = String, Path, description = "Satellite name")),
    responses((status = 200, description = "CSV with a header row", content_type = "text/csv"), (status = 404, body = ErrorBody)))]
pub async fn latest_csv(
    State(state): State<AppState>,
    ApiPath(name): ApiPath<String>,
) -> ApiResult<Response> {
    latest_product(&state, &name, "csv", "text/csv; charset=utf-8").await
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::StoreError;

    /// A nightly run that meets a busy store (its claim, its end) answers the store's 503
    /// with `Retry-After`, as every write does; before, it was a 500.
    #[test]
    fn a_nightly_run_on_a_busy_store_is_a_503_with_retry_after() {
        let e = nightly_error(JobError::Store(StoreError::Busy(
            "database is locked".into(),
        )));
        assert_eq!(e.status, StatusCode::SERVICE_UNAVAILABLE);
        assert_eq!(e.detail.code, super::super::error::STORE_BUSY);
        let r = e.into_response();
        assert!(r.headers().contains_key(header::RETRY_AFTER));
        let e = nightly_error(JobError::UnknownSatellite {
            name: "X".into(),
            known: "SCD1".into(),
        });
        assert_eq!(e.status, StatusCode::INTERNAL_SERVER_ERROR);
        assert_eq!(e.detail.message, "internal server error");
    }
}
