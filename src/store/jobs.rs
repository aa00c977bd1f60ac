//! The nightly jobs' tables (`migrations/0002_jobs.sql`): jobs, the runs a job stored,
//! forecast points and their scores, alerts and products. Every SQL statement of the jobs
//! lives here.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, PoisonError};

use chrono::NaiveDate;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::runs::{NewRun, insert_run_rows, satellite_row_as_read};
use super::{
    DATE_FMT, NO_LIMIT, Page, PageRequest, Store, StoreError, StoreResult, parse_date, satellite_id,
};
use crate::model::ModelKind;
use crate::rules::alerts::{AlertCandidate, AlertKind, AlertStanding, alert_measure, value_unit};
use crate::rules::scoring::{ForecastPoint, ForecastScore};
use crate::work::Work;

/// SQL for "now" in the tables' timestamp format (UTC).
macro_rules! now_ts {
    () => {
        "strftime('%Y-%m-%dT%H:%M:%SZ', 'now')"
    };
}

/// The columns of `jobs` read into a [`Job`].
macro_rules! job_columns {
    () => {
        "id, kind, for_date, status, trigger, attempts, created_at, started_at, finished_at, heartbeat_at, error, summary, owner, lease_until, request"
    };
}

/// The `SELECT … FROM alerts` read into an [`Alert`].
macro_rules! alert_select {
    () => {
        "SELECT a.id, s.name AS satellite, a.kind, a.category, a.key, a.first_date, a.last_date, \
         a.constraint_text, a.margin, a.margin_unit, a.margin_rpm, a.value, a.message, a.raised_by_job_id, a.last_job_id, a.created_at, \
         a.updated_at, a.resolved_at, a.acknowledged_at, a.acknowledged_by, a.acknowledged_first_date, a.acknowledged_last_date, \
         a.acknowledged_measure, a.acknowledged_margin_rpm, a.reopened_at, a.reopened_by_job_id, a.reopened_acknowledged_at, \
         a.reopened_acknowledged_by FROM alerts a JOIN satellites s ON s.id = a.satellite_id"
    };
}

/// The first jobs, newest first (by date, then id).
pub(super) const JOBS_FIRST_PAGE_SQL: &str = concat!(
    "SELECT ",
    job_columns!(),
    " FROM jobs ORDER BY for_date DESC, id DESC LIMIT ?"
);

/// The jobs listed after the job of (date, id), newest first.
pub(super) const JOBS_AFTER_SQL: &str = concat!(
    "SELECT ",
    job_columns!(),
    " FROM jobs WHERE (for_date, id) < (?, ?) ORDER BY for_date DESC, id DESC LIMIT ?"
);

/// The alerts of a filter (active only: open and not acknowledged; of one satellite: its
/// name bound first) with an id below the cursor, newest first, at most the limit.
pub(super) fn alerts_page_sql(active_only: bool, one_satellite: bool) -> &'static str {
    macro_rules! alerts_where {
        ($filter:literal) => {
            concat!(
                "",
                alert_select!(),
                " WHERE ",
                $filter,
                "a.id < ? ORDER BY a.id DESC LIMIT ?"
            )
        };
    }
    match (active_only, one_satellite) {
        (false, false) => alerts_where!(""),
        (true, false) => alerts_where!("a.resolved_at IS NULL AND a.acknowledged_at IS NULL AND "),
        (false, true) => alerts_where!("s.name = ? AND "),
        (true, true) => {
            alerts_where!("s.name = ? AND a.resolved_at IS NULL AND a.acknowledged_at IS NULL AND ")
        }
    }
}

/// Status of a job.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    /// Accepted, not started.
    Queued,
    /// Running (or interrupted by a crash, until recovered).
    Running,
    /// Finished; at least one satellite succeeded (failures are in the summary).
    Succeeded,
    /// Finished with every satellite failed, or interrupted.
    Failed,
    /// Stopped through its `Work` handle (a client's `DELETE`, a request time limit, a
    /// shutdown) before it ended: final, never re-run by recovery, and a later run for
    /// the date without `force` leaves it as it is.
    Cancelled,
}

impl JobStatus {
    /// The stored spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            JobStatus::Queued => "queued",
            JobStatus::Running => "running",
            JobStatus::Succeeded => "succeeded",
            JobStatus::Failed => "failed",
            JobStatus::Cancelled => "cancelled",
        }
    }

    fn parse(s: &str) -> StoreResult<JobStatus> {
        match s {
            "queued" => Ok(JobStatus::Queued),
            "running" => Ok(JobStatus::Running),
            "succeeded" => Ok(JobStatus::Succeeded),
            "failed" => Ok(JobStatus::Failed),
            "cancelled" => Ok(JobStatus::Cancelled),
            other => Err(StoreError::Corrupt(format!("job status '{other}'"))),
        }
    }
}

/// A stored job.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Job {
    /// Id.
    pub id: i64,
    /// Kind (`nightly`).
    pub kind: String,
    /// The date the job is for (records up to this date are used).
    #[schema(value_type = String, format = Date)]
    pub for_date: NaiveDate,
    /// queued | running | succeeded | failed | cancelled.
    pub status: JobStatus,
    /// What started the latest attempt: schedule, api, cli, recovery.
    pub trigger: String,
    /// How many times the job has been started.
    pub attempts: i64,
    /// When the row was made (UTC).
    pub created_at: String,
    /// When the latest attempt started (UTC).
    pub started_at: Option<String>,
    /// When the latest attempt finished (UTC).
    pub finished_at: Option<String>,
    /// Last sign of life of a running attempt (UTC).
    pub heartbeat_at: Option<String>,
    /// Why it failed, or which satellites failed.
    pub error: Option<String>,
    /// Per-satellite outcome (JSON).
    #[schema(value_type = Object)]
    pub summary: Option<serde_json::Value>,
    /// The process that runs (or last ran) the attempt: `<host>:<pid>:<start ticks>:<instance>`.
    pub owner: Option<String>,
    /// Until when the running attempt holds the job (UTC; extended by its heartbeat,
    /// cleared when it ends).
    pub lease_until: Option<String>,
    /// What the latest attempt was asked to run (its satellites and settings), which the
    /// recovery of an interrupted attempt runs again; `null` for a row claimed before
    /// these were stored (its settings are unknown).
    pub request: Option<NightlyJobRequest>,
}

/// What a nightly attempt was asked to run: its satellites and the settings of its night,
/// stored with its claim (`jobs.request`, migrations/0014_job_requests.sql) so that the
/// recovery of an interrupted attempt runs that night again, not the recovering process's.
/// The lease is not part of it: it is the running process's own.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct NightlyJobRequest {
    /// The one satellite of a run of one satellite (always run again); `null`: every
    /// active satellite.
    pub satellite: Option<String>,
    /// The model given, or with `model_by_track_record` the default of the satellites
    /// without a track record.
    pub model: ModelKind,
    /// Whether each satellite's model is chosen by the track record of its forecasts.
    pub model_by_track_record: bool,
    /// The models whose forecasts the night keeps and scores beside its own model's
    /// (none in a request stored before they were kept).
    #[serde(default)]
    pub candidate_models: Vec<ModelKind>,
    /// Forecast days past the day before the job's date.
    pub horizon_days: u32,
    /// Days from the latest record to the job's date beyond which a satellite is stale.
    pub stale_after_days: u32,
    /// Days of recent history the runs and data checks cover.
    pub history_days: u32,
    /// Where the products are written (absolute); `null`: kept in the database only.
    #[schema(value_type = Option<String>)]
    pub products_dir: Option<PathBuf>,
    /// AEM `ORIGINATOR`.
    pub originator: String,
}

/// Who claims a job and for how long: the owner written on the row and the lease length
/// (s; the heartbeat extends it by as much). A negative lease is expired at once (tests).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Lease {
    /// The claiming process (see `crate::jobs::instance`).
    pub owner: String,
    /// Lease length (s).
    pub lease_s: i64,
}

/// The jobs that attempts of this process are running through a store handle and its
/// clones (or are about to claim): the one registry of this process's running jobs.
#[derive(Debug, Default)]
pub(super) struct RunningHere {
    /// By (kind, date), how many attempts hold it: what tells this process's own row that
    /// it still runs from one whose attempt ended without its end stored (a store busy past
    /// every retry of the final write).
    held: HashMap<(String, NaiveDate), usize>,
    /// By the claimed row's id, the handle that cancels that attempt alone.
    claimed: HashMap<i64, Work>,
    /// By row id, the ends attempts reached and could not store.
    unstored: HashMap<i64, UnstoredEnd>,
}

/// The end an attempt of this process reached and could not store (a store busy past
/// every retry of the final write), kept for this process's recovery to store in its
/// place ([`Store::unstored_end`]) rather than run the job again.
#[derive(Debug, Clone, PartialEq)]
pub struct UnstoredEnd {
    /// The attempt's end: succeeded, failed or cancelled.
    pub status: JobStatus,
    /// Its error (the failed satellites, the failure, the cancellation's reason).
    pub error: Option<String>,
    /// Its summary.
    pub summary: serde_json::Value,
}

/// [`RunningHere`] shared by a store handle and its clones.
pub(super) type SharedRunningHere = Arc<Mutex<RunningHere>>;

fn lock_running(running: &SharedRunningHere) -> std::sync::MutexGuard<'_, RunningHere> {
    // The registry's maps stay consistent under a panic (one insert or remove each).
    running.lock().unwrap_or_else(PoisonError::into_inner)
}

/// An attempt of this process at the `kind` job of a date, from before its claim until
/// dropped (the attempt's end, stored or not): while it is held, this process's row of the
/// date is its running job ([`Store::is_running_here`]); once claimed
/// ([`RunningHold::claimed`]), the job can be cancelled by its row's id
/// ([`Store::cancel_running_job`]).
#[derive(Debug)]
pub struct RunningHold {
    running_here: SharedRunningHere,
    key: (String, NaiveDate),
    claimed_id: Option<i64>,
}

impl RunningHold {
    /// Records that the attempt claimed row `id` and runs under `work`, which
    /// [`Store::cancel_running_job`] cancels, until the hold is dropped.
    pub fn claimed(&mut self, id: i64, work: Work) {
        let mut running = lock_running(&self.running_here);
        if let Some(previous) = self.claimed_id.replace(id) {
            running.claimed.remove(&previous);
        }
        running.claimed.insert(id, work);
    }

    /// Keeps the end the claimed attempt reached and could not store, for this process's
    /// recovery ([`Store::unstored_end`]); nothing before a claim.
    pub fn end_not_stored(&self, end: UnstoredEnd) {
        if let Some(id) = self.claimed_id {
            lock_running(&self.running_here).unstored.insert(id, end);
        }
    }
}

impl Drop for RunningHold {
    fn drop(&mut self) {
        let mut running = lock_running(&self.running_here);
        if let Some(id) = self.claimed_id {
            running.claimed.remove(&id);
        }
        if let Some(n) = running.held.get_mut(&self.key) {
            *n -= 1;
            if *n == 0 {
                running.held.remove(&self.key);
            }
        }
    }
}

/// A job left `queued` or `running`, with whether its lease has expired.
#[derive(Debug, Clone, PartialEq)]
pub struct UnfinishedJob {
    /// The row.
    pub job: Job,
    /// Its lease has passed (or it has none: a row written before leases existed).
    pub lease_expired: bool,
}

/// Outcome of [`Store::claim_job`].
#[derive(Debug, Clone, PartialEq)]
pub enum Claim {
    /// The caller now runs the job (status `running`).
    Claimed(Job),
    /// The job for this date already succeeded and `force` was not given.
    AlreadySucceeded(Job),
    /// The job for this date was cancelled and `force` was not given.
    Cancelled(Job),
    /// Another process is running it (its lease has not expired and its owner is not
    /// known to be gone), or its lease expired and `force` was not given.
    Busy(Job),
}

/// A stored alert.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Alert {
    /// Id.
    pub id: i64,
    /// Satellite name.
    pub satellite: String,
    /// Rule: sun_aspect_out_of_band, sun_aspect_may_leave_band, prediction_error_exceeded,
    /// missing_record, record_sun_aspect_inconsistent, unmarked_jump, missing_space_weather.
    pub kind: String,
    /// `constraint` (a broken constraint: θ' outside the band, predicted or recorded, or
    /// a prediction that missed its record beyond the required precision) or `data` (a
    /// problem with the records).
    pub category: String,
    /// De-duplication key within (satellite, kind).
    pub key: String,
    /// First date concerned.
    #[schema(value_type = String, format = Date)]
    pub first_date: NaiveDate,
    /// Last date concerned.
    #[schema(value_type = String, format = Date)]
    pub last_date: NaiveDate,
    /// The constraint or rule.
    pub constraint: String,
    /// How far beyond an angle limit (deg), when it broke one.
    pub margin_deg: Option<f64>,
    /// How far beyond a spin-rate limit (rpm), when it broke one. An `unmarked_jump` or
    /// a `prediction_error_exceeded` that broke both tolerances has both margins.
    pub margin_rpm: Option<f64>,
    /// The offending value (θ' on the first date in deg, the jump, the days missing, the
    /// worst pointing error θ in deg — else the worst |ΔW| in rpm — of
    /// `prediction_error_exceeded`, or for `sun_aspect_may_leave_band` the probability
    /// 0–1 of θ' outside the band).
    pub value: Option<f64>,
    /// The unit of `value`: `deg`, `rpm`, `deg/day`, `rpm/day`, `days` or `probability`
    /// (`rules::alerts::value_unit`); absent when there is no value.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<String>)]
    pub value_unit: Option<&'static str>,
    /// One line for people.
    pub message: String,
    /// Job that raised it.
    pub raised_by_job_id: Option<i64>,
    /// Latest job that found it.
    pub last_job_id: Option<i64>,
    /// When it was raised (UTC).
    pub raised_at: String,
    /// When it was last updated (UTC).
    pub updated_at: String,
    /// When a later job no longer found it, or the satellite was deactivated (UTC).
    pub resolved_at: Option<String>,
    /// When an operator acknowledged it (UTC).
    pub acknowledged_at: Option<String>,
    /// Who acknowledged it (token name).
    pub acknowledged_by: Option<String>,
    /// The first date the latest acknowledgement covered (kept when a worse finding took
    /// the acknowledgement back).
    #[schema(value_type = Option<String>, format = Date)]
    pub acknowledged_first_date: Option<NaiveDate>,
    /// The last date the latest acknowledgement covered (kept when a worse finding took
    /// the acknowledgement back; absent for an acknowledgement given before it was kept).
    #[schema(value_type = Option<String>, format = Date)]
    pub acknowledged_last_date: Option<NaiveDate>,
    /// The measure the latest acknowledgement covered: the margin beyond the limit, else
    /// the value (kept when a worse finding took the acknowledgement back).
    pub acknowledged_measure: Option<f64>,
    /// The spin-rate margin (rpm) the latest acknowledgement covered, compared apart
    /// from the measure (kept when a worse finding took the acknowledgement back).
    pub acknowledged_margin_rpm: Option<f64>,
    /// The latest time a job found the alert worse than acknowledged and made it active
    /// again, if ever.
    pub reopened: Option<AlertReopening>,
    /// Open and not acknowledged.
    pub active: bool,
}

/// A job found an acknowledged alert worse than acknowledged (an earlier first date or
/// a larger measure) and took the acknowledgement back.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct AlertReopening {
    /// When (UTC).
    pub at: String,
    /// The job that found it worse.
    pub by_job_id: Option<i64>,
    /// When the acknowledgement it took back was given (UTC).
    pub acknowledged_at: Option<String>,
    /// Who gave it (token name).
    pub acknowledged_by: Option<String>,
}

/// What the sync of a satellite's open alerts with a job's findings did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct AlertSync {
    /// New alerts.
    pub raised: u64,
    /// Open alerts found again (updated).
    pub updated: u64,
    /// Open alerts no longer found (resolved).
    pub resolved: u64,
    /// Acknowledged open alerts found worse than acknowledged: active again.
    pub reopened: u64,
    /// The job's night is earlier than the night of a job that already stored its
    /// outputs for the satellite: its alerts are left as that later night found them (an
    /// earlier night run again, or caught up late, neither raises, updates nor resolves
    /// any).
    pub superseded: bool,
}

/// A stored product.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Product {
    /// Satellite name.
    pub satellite: String,
    /// Job date.
    pub for_date: NaiveDate,
    /// `aem` or `csv`.
    pub format: String,
    /// File name, e.g. `SCD1_2026-09-01.aem`.
    pub file_name: String,
    /// Where it was written, if anywhere.
    pub path: Option<String>,
    /// The text.
    pub content: String,
    /// SHA-256 of the text (hex).
    pub sha256: String,
    /// When it was stored (UTC).
    pub created_at: String,
}

/// A forecast product to store with a nightly job's outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct NewProduct {
    /// The job's date.
    pub for_date: NaiveDate,
    /// `aem`, `csv` or `acm`.
    pub format: String,
    /// File name, e.g. `SCD1_2026-09-01.aem`.
    pub file_name: String,
    /// Where it was written, if anywhere.
    pub path: Option<String>,
    /// The text.
    pub content: String,
}

/// One satellite's outputs of a nightly job's attempt ([`Store::store_nightly_outputs`]).
#[derive(Debug, Clone, Copy)]
pub struct NightlyOutputs<'a> {
    /// The job.
    pub job_id: i64,
    /// The job's date (the night the outputs are for).
    pub for_date: NaiveDate,
    /// The satellite's name.
    pub satellite: &'a str,
    /// The satellite's row as the job read its inputs ([`Store::satellite_row_id`]).
    pub satellite_row: i64,
    /// The runs (one per mode), replacing what an earlier attempt of the job stored.
    pub runs: &'a [NewRun],
    /// The forecast points (with their predicted θ') kept for later scoring: the night's
    /// model's and every candidate model's, each naming its model.
    pub forecast_points: &'a [(ForecastPoint, f64)],
    /// Scores of earlier forecasts whose targets now have records.
    pub scores: &'a [ForecastScore],
    /// The target dates (first, last) over which `scores` holds every forecast day that is
    /// scored now: a stored score of a target in that span that is not among them is
    /// withdrawn (its record was deleted, or now follows a manoeuvre, or the forecast now
    /// crosses one). `None`: no score is withdrawn.
    pub scored_targets: Option<(NaiveDate, NaiveDate)>,
    /// The alerts the job found.
    pub alerts: &'a [AlertCandidate],
    /// The kinds of alert the job evaluated (open ones of these it no longer finds are
    /// resolved).
    pub evaluated_alerts: &'a [AlertKind],
    /// The first date the job's data alerts looked at.
    pub data_window_start: NaiveDate,
    /// The forecast products.
    pub products: &'a [NewProduct],
    /// The satellite is stale for this night (no runs): its alerts defer to any later
    /// night that wrote one of its open alerts, stale or not, as well as to a later night
    /// that stored runs (a current night defers only to the latter).
    pub stale: bool,
}

/// What [`Store::store_nightly_outputs`] stored.
#[derive(Debug, Clone, PartialEq)]
pub struct NightlyStored {
    /// The stored runs' ids, in the order of [`NightlyOutputs::runs`].
    pub run_ids: Vec<i64>,
    /// How many of the scores were new (not a forecast day scored before).
    pub new_scores: u64,
    /// How many stored scores were withdrawn ([`NightlyOutputs::scored_targets`]).
    pub withdrawn_scores: u64,
    /// What the alerts' sync did.
    pub alerts: AlertSync,
}

/// A `jobs` row as stored (the columns of `job_columns!`).
#[derive(sqlx::FromRow)]
struct JobRow {
    id: i64,
    kind: String,
    for_date: String,
    status: String,
    trigger: String,
    attempts: i64,
    created_at: String,
    started_at: Option<String>,
    finished_at: Option<String>,
    heartbeat_at: Option<String>,
    error: Option<String>,
    summary: Option<String>,
    owner: Option<String>,
    lease_until: Option<String>,
    request: Option<String>,
}

impl JobRow {
    fn into_job(self) -> StoreResult<Job> {
        Ok(Job {
            id: self.id,
            kind: self.kind,
            for_date: parse_date(&self.for_date)?,
            status: JobStatus::parse(&self.status)?,
            trigger: self.trigger,
            attempts: self.attempts,
            created_at: self.created_at,
            started_at: self.started_at,
            finished_at: self.finished_at,
            heartbeat_at: self.heartbeat_at,
            error: self.error,
            summary: self
                .summary
                .map(|s| {
                    serde_json::from_str(&s)
                        .map_err(|e| StoreError::Corrupt(format!("job summary: {e}")))
                })
                .transpose()?,
            owner: self.owner,
            lease_until: self.lease_until,
            request: self
                .request
                .map(|s| {
                    serde_json::from_str(&s)
                        .map_err(|e| StoreError::Corrupt(format!("job request: {e}")))
                })
                .transpose()?,
        })
    }
}

/// A `jobs` row with whether its lease has expired.
#[derive(sqlx::FromRow)]
struct JobRowWithStaleness {
    #[sqlx(flatten)]
    job: JobRow,
    expired: bool,
}

/// An `alerts` row as read by `alert_select!`.
#[derive(sqlx::FromRow)]
struct AlertRow {
    id: i64,
    satellite: String,
    kind: String,
    category: String,
    key: String,
    first_date: String,
    last_date: String,
    constraint_text: String,
    margin: Option<f64>,
    margin_unit: Option<String>,
    margin_rpm: Option<f64>,
    value: Option<f64>,
    message: String,
    raised_by_job_id: Option<i64>,
    last_job_id: Option<i64>,
    created_at: String,
    updated_at: String,
    resolved_at: Option<String>,
    acknowledged_at: Option<String>,
    acknowledged_by: Option<String>,
    acknowledged_first_date: Option<String>,
    acknowledged_last_date: Option<String>,
    acknowledged_measure: Option<f64>,
    acknowledged_margin_rpm: Option<f64>,
    reopened_at: Option<String>,
    reopened_by_job_id: Option<i64>,
    reopened_acknowledged_at: Option<String>,
    reopened_acknowledged_by: Option<String>,
}

impl AlertRow {
    fn into_alert(self) -> StoreResult<Alert> {
        let margin_deg = self
            .margin
            .filter(|_| self.margin_unit.as_deref() == Some("deg"));
        let value_unit = match (AlertKind::parse(&self.kind), self.value) {
            (Some(kind), Some(_)) => value_unit(kind, margin_deg.is_some()),
            _ => None,
        };
        Ok(Alert {
            id: self.id,
            satellite: self.satellite,
            kind: self.kind,
            category: self.category,
            key: self.key,
            first_date: parse_date(&self.first_date)?,
            last_date: parse_date(&self.last_date)?,
            constraint: self.constraint_text,
            margin_deg,
            margin_rpm: self.margin_rpm,
            value: self.value,
            value_unit,
            message: self.message,
            raised_by_job_id: self.raised_by_job_id,
            last_job_id: self.last_job_id,
            raised_at: self.created_at,
            updated_at: self.updated_at,
            active: self.resolved_at.is_none() && self.acknowledged_at.is_none(),
            resolved_at: self.resolved_at,
            acknowledged_at: self.acknowledged_at,
            acknowledged_by: self.acknowledged_by,
            acknowledged_first_date: self
                .acknowledged_first_date
                .as_deref()
                .map(parse_date)
                .transpose()?,
            acknowledged_last_date: self
                .acknowledged_last_date
                .as_deref()
                .map(parse_date)
                .transpose()?,
            acknowledged_measure: self.acknowledged_measure,
            acknowledged_margin_rpm: self.acknowledged_margin_rpm,
            reopened: self.reopened_at.map(|at| AlertReopening {
                at,
                by_job_id: self.reopened_by_job_id,
                acknowledged_at: self.reopened_acknowledged_at,
                acknowledged_by: self.reopened_acknowledged_by,
            }),
        })
    }
}

/// An open alert's acknowledgement, as read when a job finds the alert again.
#[derive(sqlx::FromRow)]
struct OpenAlertAckRow {
    id: i64,
    acknowledged_at: Option<String>,
    acknowledged_by: Option<String>,
    acknowledged_first_date: Option<String>,
    acknowledged_measure: Option<f64>,
    acknowledged_margin_rpm: Option<f64>,
}

/// An open alert's identity, as read when resolving alerts a job no longer finds.
#[derive(sqlx::FromRow)]
struct OpenAlertRow {
    id: i64,
    key: String,
    first_date: String,
    last_date: String,
}

/// A `forecast_points` row.
#[derive(sqlx::FromRow)]
struct ForecastPointRow {
    model: String,
    mode: String,
    base_date: String,
    target_date: String,
    alpha_deg: f64,
    delta_deg: f64,
    w_rpm: f64,
}

impl ForecastPointRow {
    fn into_point(self) -> StoreResult<ForecastPoint> {
        Ok(ForecastPoint {
            model: self.model,
            mode: self.mode,
            base_date: parse_date(&self.base_date)?,
            target_date: parse_date(&self.target_date)?,
            alpha_deg: self.alpha_deg,
            delta_deg: self.delta_deg,
            w_rpm: self.w_rpm,
        })
    }
}

/// A `forecast_scores` row.
#[derive(sqlx::FromRow)]
struct ForecastScoreRow {
    model: String,
    mode: String,
    base_date: String,
    target_date: String,
    lead_days: i64,
    pointing_error_deg: f64,
    d_alpha_deg: f64,
    d_delta_deg: f64,
    d_w_rpm: f64,
}

impl ForecastScoreRow {
    fn into_score(self) -> StoreResult<ForecastScore> {
        Ok(ForecastScore {
            model: self.model,
            mode: self.mode,
            base_date: parse_date(&self.base_date)?,
            target_date: parse_date(&self.target_date)?,
            lead_days: self.lead_days,
            pointing_error_deg: self.pointing_error_deg,
            d_alpha_deg: self.d_alpha_deg,
            d_delta_deg: self.d_delta_deg,
            d_w_rpm: self.d_w_rpm,
        })
    }
}

/// The scores of the forecasts one model made ([`Store::scores_by_model`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelScores {
    /// The model's wire name.
    pub model: String,
    /// Its scores, by mode, lead and base date.
    pub scores: Vec<ForecastScore>,
}

/// A `products` row (its satellite is the one asked for).
#[derive(sqlx::FromRow)]
struct ProductRow {
    for_date: String,
    format: String,
    file_name: String,
    path: Option<String>,
    content: String,
    sha256: String,
    created_at: String,
}

impl ProductRow {
    fn into_product(self, satellite: &str) -> StoreResult<Product> {
        Ok(Product {
            satellite: satellite.to_owned(),
            for_date: parse_date(&self.for_date)?,
            format: self.format,
            file_name: self.file_name,
            path: self.path,
            content: self.content,
            sha256: self.sha256,
            created_at: self.created_at,
        })
    }
}

/// An alert's angle margin and its unit as stored in `margin`, `margin_unit` (its
/// spin-rate margin has a column of its own, `margin_rpm`: an `unmarked_jump` may have
/// both).
fn margin_and_unit(c: &AlertCandidate) -> (Option<f64>, Option<&'static str>) {
    (c.margin_deg, c.margin_deg.map(|_| "deg"))
}

fn date_str(d: NaiveDate) -> String {
    d.format(DATE_FMT).to_string()
}

/// The `kind` job row of `for_date`, with whether its lease has expired.
async fn date_row<'e, E>(
    exec: E,
    kind: &str,
    for_date: NaiveDate,
) -> StoreResult<Option<JobRowWithStaleness>>
where
    E: sqlx::Executor<'e, Database = sqlx::Sqlite>,
{
    let sql: &'static str = concat!(
        "SELECT ",
        job_columns!(),
        ", (lease_until IS NULL OR lease_until < ",
        now_ts!(),
        ") AS expired FROM jobs WHERE kind = ? AND for_date = ?"
    );
    Ok(sqlx::query_as(sql)
        .bind(kind.to_owned())
        .bind(date_str(for_date))
        .fetch_optional(exec)
        .await?)
}

/// The one rule of a claim: whether the existing row of a date is left as it is for a
/// caller asking with `force` (which found `gone_owner` gone, if any), and with which
/// outcome; `None` when the caller may take it. A row is taken when it is queued or
/// failed, when it succeeded or was cancelled and `force` is set, when it succeeded but
/// one of the `active` satellites has no outcome in its summary (a satellite created or
/// set active after the night ran: the night is not done for it), or when it is
/// `running` and either its owner is `gone_owner` or its lease has expired and `force`
/// is set.
fn claim_refused(
    row: JobRowWithStaleness,
    force: bool,
    gone_owner: Option<&str>,
    active: &[String],
) -> StoreResult<Option<Claim>> {
    let expired = row.expired;
    let job = row.job.into_job()?;
    let owner_gone = gone_owner.is_some() && job.owner.as_deref() == gone_owner;
    Ok(match job.status {
        JobStatus::Succeeded if !force && ran_every(&job, active) => {
            Some(Claim::AlreadySucceeded(job))
        }
        JobStatus::Cancelled if !force => Some(Claim::Cancelled(job)),
        JobStatus::Running if !(owner_gone || (expired && force)) => Some(Claim::Busy(job)),
        _ => None,
    })
}

/// Whether every one of `active` has an outcome in `job`'s summary.
fn ran_every(job: &Job, active: &[String]) -> bool {
    let ran: Vec<&str> = job
        .summary
        .as_ref()
        .and_then(|s| s.get("satellites"))
        .and_then(serde_json::Value::as_array)
        .map(|outcomes| {
            outcomes
                .iter()
                .filter_map(|o| o.get("satellite").and_then(serde_json::Value::as_str))
                .collect()
        })
        .unwrap_or_default();
    active.iter().all(|name| ran.contains(&name.as_str()))
}

/// The names of the active satellites.
async fn active_satellites<'e, E>(exec: E) -> StoreResult<Vec<String>>
where
    E: sqlx::Executor<'e, Database = sqlx::Sqlite>,
{
    Ok(
        sqlx::query_scalar("SELECT name FROM satellites WHERE active = 1 ORDER BY name")
            .fetch_all(exec)
            .await?,
    )
}

impl Store {
    // ---------------------------------------------------------------- jobs

    /// Marks an attempt of this process at the `kind` job of `for_date` as running, until
    /// the hold is dropped. Taken before the claim, so that there is no moment when this
    /// process's row of the date is claimed and not held.
    pub fn hold_running(&self, kind: &str, for_date: NaiveDate) -> RunningHold {
        let key = (kind.to_owned(), for_date);
        *lock_running(&self.running_here)
            .held
            .entry(key.clone())
            .or_default() += 1;
        RunningHold {
            running_here: self.running_here.clone(),
            key,
            claimed_id: None,
        }
    }

    /// Whether an attempt of this process holds the `kind` job of `for_date` through this
    /// handle or a clone ([`Store::hold_running`]): a row of this process's that none holds
    /// is an attempt that ended without its end stored.
    pub fn is_running_here(&self, kind: &str, for_date: NaiveDate) -> bool {
        lock_running(&self.running_here)
            .held
            .contains_key(&(kind.to_owned(), for_date))
    }

    /// Cancels the attempt of this process that claimed row `id` ([`RunningHold::claimed`]);
    /// whether one runs here. The attempt stops at its next check and stores its end.
    pub fn cancel_running_job(&self, id: i64) -> bool {
        lock_running(&self.running_here)
            .claimed
            .get(&id)
            .map(Work::cancel)
            .is_some()
    }

    /// Whether an attempt of this process runs the claimed row `id` now.
    pub fn is_running_job_here(&self, id: i64) -> bool {
        lock_running(&self.running_here).claimed.contains_key(&id)
    }

    /// The end an attempt of this process reached for row `id` and could not store
    /// ([`RunningHold::end_not_stored`]), until [`Store::forget_unstored_end`].
    pub fn unstored_end(&self, id: i64) -> Option<UnstoredEnd> {
        lock_running(&self.running_here).unstored.get(&id).cloned()
    }

    /// Drops the kept end of row `id` (stored at last, or its row taken over).
    pub fn forget_unstored_end(&self, id: i64) {
        lock_running(&self.running_here).unstored.remove(&id);
    }

    /// Claims the `kind` job for `for_date` for this process, creating its row if needed,
    /// in one `BEGIN IMMEDIATE` transaction (so two processes cannot both claim it).
    ///
    /// An existing row is taken over when it is queued or failed, when it succeeded or was
    /// cancelled and `force` is set, when it succeeded without an outcome for a satellite
    /// active now, or when it is `running` and either its owner is `gone_owner` (the
    /// caller found that process gone) or its lease has expired and `force` is set. The
    /// claimed row is `running`, owned by `lease.owner` with a lease of `lease.lease_s`
    /// seconds, with `attempts` incremented and fresh start and heartbeat times, and
    /// `request` as what the attempt runs (`None`: not known, as on the rows claimed
    /// before requests were stored).
    #[allow(clippy::too_many_arguments)]
    pub async fn claim_job(
        &self,
        kind: &str,
        for_date: NaiveDate,
        trigger: &str,
        force: bool,
        lease: &Lease,
        gone_owner: Option<&str>,
        request: Option<&NightlyJobRequest>,
    ) -> StoreResult<Claim> {
        let request = request
            .map(serde_json::to_string)
            .transpose()
            .map_err(|e| {
                StoreError::Invalid(format!("the night's request cannot be stored: {e}"))
            })?;
        let (_write, mut tx) = self.begin_write().await?;
        let active = active_satellites(&mut *tx).await?;
        if let Some(row) = date_row(&mut *tx, kind, for_date).await?
            && let Some(refused) = claim_refused(row, force, gone_owner, &active)?
        {
            return Ok(refused);
        }
        let sql: &'static str = concat!(
            "INSERT INTO jobs (kind, for_date, status, trigger, attempts, started_at, heartbeat_at, owner, lease_until, request) \
             VALUES (?, ?, 'running', ?, 1, ",
            now_ts!(),
            ", ",
            now_ts!(),
            ", ?, strftime('%Y-%m-%dT%H:%M:%SZ', 'now', ?), ?) \
             ON CONFLICT (kind, for_date) DO UPDATE SET status = 'running', trigger = excluded.trigger, \
             attempts = CASE WHEN jobs.status IN ('succeeded', 'cancelled') THEN 1 ELSE jobs.attempts + 1 END, started_at = excluded.started_at, heartbeat_at = excluded.heartbeat_at, \
             owner = excluded.owner, lease_until = excluded.lease_until, request = excluded.request, \
             finished_at = NULL, error = NULL \
             RETURNING ",
            job_columns!(),
            ""
        );
        let row: JobRow = sqlx::query_as(sql)
            .bind(kind.to_owned())
            .bind(date_str(for_date))
            .bind(trigger.to_owned())
            .bind(lease.owner.clone())
            .bind(format!("{} seconds", lease.lease_s))
            .bind(request)
            .fetch_one(&mut *tx)
            .await?;
        let job = row.into_job()?;
        tx.commit().await?;
        Ok(Claim::Claimed(job))
    }

    /// What [`Store::claim_job`] would answer now for the `kind` job of `for_date`,
    /// without claiming or writing anything: the outcome that leaves the row as it is
    /// (already succeeded, cancelled, busy), or `None` when the claim would take it. The
    /// claim's own rule ([`claim_refused`]); the claim itself still decides, in its
    /// transaction.
    pub async fn claim_refusal(
        &self,
        kind: &str,
        for_date: NaiveDate,
        force: bool,
        gone_owner: Option<&str>,
    ) -> StoreResult<Option<Claim>> {
        match date_row(&self.pool, kind, for_date).await? {
            Some(row) => {
                let active = active_satellites(&self.pool).await?;
                claim_refused(row, force, gone_owner, &active)
            }
            None => Ok(None),
        }
    }

    /// The `kind` job row of `for_date`, if there is one.
    pub async fn job_for_date(&self, kind: &str, for_date: NaiveDate) -> StoreResult<Option<Job>> {
        date_row(&self.pool, kind, for_date)
            .await?
            .map(|row| row.job.into_job())
            .transpose()
    }

    /// Refreshes a running job's heartbeat and extends its lease by `lease_s` seconds
    /// from now.
    pub async fn heartbeat_job(&self, id: i64, lease_s: i64) -> StoreResult<()> {
        let _write = self.write_permit().await?;
        sqlx::query(concat!(
            "UPDATE jobs SET heartbeat_at = ",
            now_ts!(),
            ", lease_until = strftime('%Y-%m-%dT%H:%M:%SZ', 'now', ?) WHERE id = ? AND status = 'running'"
        ))
        .bind(format!("{lease_s} seconds"))
        .bind(id)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// Records the end of a job's attempt.
    pub async fn finish_job(
        &self,
        id: i64,
        status: JobStatus,
        error: Option<&str>,
        summary: &serde_json::Value,
    ) -> StoreResult<Job> {
        let sql: &'static str = concat!(
            "UPDATE jobs SET status = ?, error = ?, summary = ?, lease_until = NULL, finished_at = ",
            now_ts!(),
            ", heartbeat_at = ",
            now_ts!(),
            " \
             WHERE id = ? RETURNING ",
            job_columns!(),
            ""
        );
        let row: JobRow = sqlx::query_as(sql)
            .bind(status.as_str())
            .bind(error.map(str::to_owned))
            .bind(summary.to_string())
            .bind(id)
            .fetch_optional(&self.pool)
            .await?
            .ok_or_else(|| StoreError::NotFound {
                entity: "job",
                key: id.to_string(),
            })?;
        row.into_job()
    }

    /// Jobs left `queued` or `running`, oldest first, each with whether its lease has
    /// expired (the caller decides which were interrupted: see `crate::jobs::runner`).
    pub async fn unfinished_jobs(&self) -> StoreResult<Vec<UnfinishedJob>> {
        let sql: &'static str = concat!(
            "SELECT ",
            job_columns!(),
            ", (lease_until IS NULL OR lease_until < ",
            now_ts!(),
            ") AS expired FROM jobs WHERE status IN ('queued', 'running') ORDER BY id"
        );
        let rows: Vec<JobRowWithStaleness> = sqlx::query_as(sql).fetch_all(&self.pool).await?;
        rows.into_iter()
            .map(|r| {
                Ok(UnfinishedJob {
                    lease_expired: r.expired,
                    job: r.job.into_job()?,
                })
            })
            .collect()
    }

    /// Marks a job failed with a reason (e.g. interrupted by a crash).
    pub async fn fail_job(&self, id: i64, reason: &str) -> StoreResult<Job> {
        let sql: &'static str = concat!(
            "UPDATE jobs SET status = 'failed', error = ?, lease_until = NULL, finished_at = ",
            now_ts!(),
            " WHERE id = ? RETURNING ",
            job_columns!(),
            ""
        );
        let row: JobRow = sqlx::query_as(sql)
            .bind(reason.to_owned())
            .bind(id)
            .fetch_optional(&self.pool)
            .await?
            .ok_or_else(|| StoreError::NotFound {
                entity: "job",
                key: id.to_string(),
            })?;
        row.into_job()
    }

    /// One job.
    pub async fn get_job(&self, id: i64) -> StoreResult<Job> {
        let row: JobRow = sqlx::query_as(concat!(
            "SELECT ",
            job_columns!(),
            " FROM jobs WHERE id = ?"
        ))
        .bind(id)
        .fetch_optional(&self.pool)
        .await?
        .ok_or_else(|| StoreError::NotFound {
            entity: "job",
            key: id.to_string(),
        })?;
        row.into_job()
    }

    /// The newest jobs first (by date, then id), at most `limit`.
    pub async fn list_jobs(&self, limit: i64) -> StoreResult<Vec<Job>> {
        let rows: Vec<JobRow> = sqlx::query_as(JOBS_FIRST_PAGE_SQL)
            .bind(limit)
            .fetch_all(&self.pool)
            .await?;
        rows.into_iter().map(JobRow::into_job).collect()
    }

    /// A page of the jobs, newest first (by date, then id): with `before`, the jobs listed
    /// after that job ([`StoreError::NotFound`] when it names no job). One range search
    /// of `jobs_by_date` (migration 0010).
    pub async fn jobs_page(&self, page: PageRequest) -> StoreResult<Page<Job>> {
        let rows: Vec<JobRow> = match page.before {
            None => {
                sqlx::query_as(JOBS_FIRST_PAGE_SQL)
                    .bind(page.fetch())
                    .fetch_all(&self.pool)
                    .await?
            }
            Some(before) => {
                let for_date: String = sqlx::query_scalar("SELECT for_date FROM jobs WHERE id = ?")
                    .bind(before)
                    .fetch_optional(&self.pool)
                    .await?
                    .ok_or_else(|| StoreError::NotFound {
                        entity: "job",
                        key: before.to_string(),
                    })?;
                sqlx::query_as(JOBS_AFTER_SQL)
                    .bind(for_date)
                    .bind(before)
                    .bind(page.fetch())
                    .fetch_all(&self.pool)
                    .await?
            }
        };
        let jobs = rows
            .into_iter()
            .map(JobRow::into_job)
            .collect::<StoreResult<Vec<Job>>>()?;
        Ok(page.page(jobs, |j| j.id))
    }

    // ---------------------------------------------------------------- forecasts, scores

    // ---------------------------------------------------------------- a job's outputs

    /// Stores one satellite's outputs of a nightly job's attempt in one transaction, all
    /// or nothing: the runs an earlier attempt of the job stored for the satellite are
    /// replaced by `runs` (each linked to the job), the forecast points and scores are
    /// upserted, the open alerts are brought in line with `alerts` (see
    /// [`NightlyOutputs::evaluated_alerts`]), and the products are upserted. Refused with
    /// [`StoreError::NotFound`] (satellite) when the name no longer names the row the job
    /// read its inputs from (deleted, or deleted and created again), so that nothing
    /// computed from a deleted satellite's records lands in another one.
    pub async fn store_nightly_outputs(
        &self,
        out: &NightlyOutputs<'_>,
    ) -> StoreResult<NightlyStored> {
        let (_write, mut tx) = self.begin_write().await?;
        let sat = satellite_row_as_read(&mut tx, out.satellite, Some(out.satellite_row)).await?;
        delete_job_runs_in(&mut tx, out.job_id, sat).await?;
        let mut run_ids = Vec::with_capacity(out.runs.len());
        for run in out.runs {
            let id = insert_run_rows(&mut tx, sat, run).await?;
            link_job_run_in(&mut tx, out.job_id, sat, run.mode, id).await?;
            run_ids.push(id);
        }
        retract_forecast_points_in(&mut tx, sat, out.job_id, out.forecast_points).await?;
        put_forecast_points_in(&mut tx, sat, out.job_id, out.forecast_points).await?;
        let withdrawn_scores = match out.scored_targets {
            Some(span) => withdraw_scores_in(&mut tx, sat, span, out.scores).await?,
            None => 0,
        };
        let new_scores = put_scores_in(&mut tx, sat, out.job_id, out.scores).await?;
        let later = later_night_stored(&mut tx, sat, out.for_date).await?
            || (out.stale && later_alert_written(&mut tx, sat, out.for_date).await?);
        let alerts = if later {
            AlertSync {
                superseded: true,
                ..AlertSync::default()
            }
        } else {
            sync_alerts_in(
                &mut tx,
                sat,
                out.job_id,
                out.alerts,
                out.evaluated_alerts,
                out.data_window_start,
            )
            .await?
        };
        for product in out.products {
            put_product_in(&mut tx, sat, out.job_id, product).await?;
        }
        tx.commit().await?;
        self.runs_changed();
        Ok(NightlyStored {
            run_ids,
            new_scores,
            withdrawn_scores,
            alerts,
        })
    }

    /// Whether a job of a night later than `for_date` has stored its outputs for
    /// `satellite` (see [`Store::store_nightly_outputs`]): such a night's alerts and
    /// latest products stand over an earlier night's.
    pub async fn later_night_stored(
        &self,
        satellite: &str,
        for_date: NaiveDate,
    ) -> StoreResult<bool> {
        let mut conn = self.pool.acquire().await?;
        let sat = satellite_id(&mut *conn, satellite).await?;
        later_night_stored(&mut conn, sat, for_date).await
    }

    /// Forecast points of `satellite` whose target is in [`from`, `to`].
    pub async fn forecast_points(
        &self,
        satellite: &str,
        from: NaiveDate,
        to: NaiveDate,
    ) -> StoreResult<Vec<ForecastPoint>> {
        let sat = satellite_id(&self.pool, satellite).await?;
        let rows: Vec<ForecastPointRow> = sqlx::query_as(
            "SELECT model, mode, base_date, target_date, alpha_deg, delta_deg, w_rpm FROM forecast_points \
             WHERE satellite_id = ? AND target_date >= ? AND target_date <= ? \
             ORDER BY model, mode, base_date, target_date",
        )
        .bind(sat)
        .bind(date_str(from))
        .bind(date_str(to))
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(ForecastPointRow::into_point).collect()
    }

    /// Every score of a satellite.
    pub async fn scores(&self, satellite: &str) -> StoreResult<Vec<ForecastScore>> {
        let sat = satellite_id(&self.pool, satellite).await?;
        let rows: Vec<ForecastScoreRow> = sqlx::query_as(
            "SELECT model, mode, base_date, target_date, lead_days, pointing_error_deg, d_alpha_deg, d_delta_deg, d_w_rpm \
             FROM forecast_scores WHERE satellite_id = ? ORDER BY model, mode, lead_days, base_date",
        )
        .bind(sat)
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(ForecastScoreRow::into_score).collect()
    }

    /// Every score of a satellite grouped by the model that made the forecast (the night's
    /// model or a candidate scored beside it), by model name.
    pub async fn scores_by_model(&self, satellite: &str) -> StoreResult<Vec<ModelScores>> {
        let mut out: Vec<ModelScores> = Vec::new();
        for score in self.scores(satellite).await? {
            match out.last_mut() {
                Some(m) if m.model == score.model => m.scores.push(score),
                _ => out.push(ModelScores {
                    model: score.model.clone(),
                    scores: vec![score],
                }),
            }
        }
        Ok(out)
    }

    /// The model of `satellite`'s daily-update run of the latest night before
    /// `for_date` (the incumbent that night `for_date` starts from, also when it is run
    /// again after later nights).
    pub async fn nightly_model_before(
        &self,
        satellite: &str,
        for_date: NaiveDate,
    ) -> StoreResult<Option<String>> {
        self.latest_nightly_model_of(satellite, Some(for_date))
            .await
    }

    /// The model of `satellite`'s daily-update run of the latest night (before `before`,
    /// when given).
    async fn latest_nightly_model_of(
        &self,
        satellite: &str,
        before: Option<NaiveDate>,
    ) -> StoreResult<Option<String>> {
        let sat = satellite_id(&self.pool, satellite).await?;
        // Job dates are within the accepted years (before 9999): no bound is that one.
        Ok(sqlx::query_scalar(
            "SELECT r.model FROM job_runs jr \
             JOIN jobs j ON j.id = jr.job_id \
             JOIN prediction_runs r ON r.id = jr.run_id \
             WHERE jr.satellite_id = ? AND jr.mode = 'daily_update' \
             AND j.for_date < COALESCE(?, '9999-12-31') \
             ORDER BY j.for_date DESC, j.id DESC LIMIT 1",
        )
        .bind(sat)
        .bind(before.map(date_str))
        .fetch_optional(&self.pool)
        .await?)
    }

    /// The model of the satellite's latest nightly run (the latest night by date that
    /// stored a daily-update run of it): the model whose forecasts an operator sees now.
    /// `None` before any night ran it.
    pub async fn latest_nightly_model(&self, satellite: &str) -> StoreResult<Option<String>> {
        self.latest_nightly_model_of(satellite, None).await
    }

    // ---------------------------------------------------------------- alerts

    /// Alerts, newest first; `active_only`: open and not acknowledged; optionally of one
    /// satellite.
    pub async fn list_alerts(
        &self,
        active_only: bool,
        satellite: Option<&str>,
    ) -> StoreResult<Vec<Alert>> {
        self.alerts_before(active_only, satellite, i64::MAX, NO_LIMIT)
            .await
    }

    /// A page of the alerts of [`Store::list_alerts`], newest first: one range search of
    /// the primary key, of `alerts_active` (active only) or of `alerts_by_satellite` (one
    /// satellite's, migration 0010).
    pub async fn alerts_page(
        &self,
        active_only: bool,
        satellite: Option<&str>,
        page: PageRequest,
    ) -> StoreResult<Page<Alert>> {
        let rows = self
            .alerts_before(active_only, satellite, page.before_id(), page.fetch())
            .await?;
        Ok(page.page(rows, |a| a.id))
    }

    /// At most `limit` alerts of the filter with an id below `before`, newest first.
    async fn alerts_before(
        &self,
        active_only: bool,
        satellite: Option<&str>,
        before: i64,
        limit: i64,
    ) -> StoreResult<Vec<Alert>> {
        let sql = alerts_page_sql(active_only, satellite.is_some());
        let mut query = sqlx::query_as::<_, AlertRow>(sql);
        if let Some(name) = satellite {
            query = query.bind(name.to_owned());
        }
        let rows = query.bind(before).bind(limit).fetch_all(&self.pool).await?;
        rows.into_iter().map(AlertRow::into_alert).collect()
    }

    /// One alert.
    pub async fn get_alert(&self, id: i64) -> StoreResult<Alert> {
        let row: AlertRow = sqlx::query_as(concat!("", alert_select!(), " WHERE a.id = ?"))
            .bind(id)
            .fetch_optional(&self.pool)
            .await?
            .ok_or_else(|| StoreError::NotFound {
                entity: "alert",
                key: id.to_string(),
            })?;
        row.into_alert()
    }

    /// Acknowledges an alert (idempotent: a second acknowledgement keeps the first's
    /// time and author). The acknowledgement covers the alert's first and last dates, its
    /// measure and its spin-rate margin as they are now (the measure by the rules' own [`alert_measure`], read in the same
    /// transaction): a later job that finds it worse makes it active again. An alert
    /// resolved before anyone acknowledged it is refused ([`StoreError::AlertResolved`]):
    /// the operator acted on a finding that no longer holds.
    pub async fn acknowledge_alert(&self, id: i64, by: &str) -> StoreResult<Alert> {
        let (_write, mut tx) = self.begin_write().await?;
        let alert = sqlx::query_as::<_, AlertRow>(concat!("", alert_select!(), " WHERE a.id = ?"))
            .bind(id)
            .fetch_optional(&mut *tx)
            .await?
            .ok_or_else(|| StoreError::NotFound {
                entity: "alert",
                key: id.to_string(),
            })?
            .into_alert()?;
        if let (Some(resolved_at), None) = (&alert.resolved_at, &alert.acknowledged_at) {
            return Err(StoreError::AlertResolved {
                id,
                resolved_at: resolved_at.clone(),
            });
        }
        let kind = AlertKind::parse(&alert.kind)
            .ok_or_else(|| StoreError::Corrupt(format!("alert {id}: kind '{}'", alert.kind)))?;
        let measure = alert_measure(kind, alert.margin_deg, alert.margin_rpm, alert.value);
        sqlx::query(concat!(
            "UPDATE alerts SET acknowledged_at = ",
            now_ts!(),
            ", acknowledged_by = ?, acknowledged_first_date = first_date, \
             acknowledged_last_date = last_date, acknowledged_measure = ?, \
             acknowledged_margin_rpm = margin_rpm, updated_at = ",
            now_ts!(),
            " \
             WHERE id = ? AND acknowledged_at IS NULL"
        ))
        .bind(by.to_owned())
        .bind(measure)
        .bind(id)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        self.get_alert(id).await
    }

    // ---------------------------------------------------------------- products

    /// A satellite's newest product of a format (by job date); `None` when there is none.
    pub async fn latest_product(
        &self,
        satellite: &str,
        format: &str,
    ) -> StoreResult<Option<Product>> {
        let sat = satellite_id(&self.pool, satellite).await?;
        let row: Option<ProductRow> = sqlx::query_as(
            "SELECT p.for_date, p.format, p.file_name, p.path, p.content, p.sha256, p.created_at FROM products p \
             WHERE p.satellite_id = ? AND p.format = ? ORDER BY p.for_date DESC, p.id DESC LIMIT 1",
        )
        .bind(sat)
        .bind(format.to_owned())
        .fetch_optional(&self.pool)
        .await?;
        row.map(|r| r.into_product(satellite)).transpose()
    }

    /// Number of rows in a jobs table (tests check that re-runs duplicate nothing).
    pub async fn count_rows(&self, table: JobsTable) -> StoreResult<i64> {
        let sql = match table {
            JobsTable::Jobs => "SELECT COUNT(*) FROM jobs",
            JobsTable::PredictionRuns => "SELECT COUNT(*) FROM prediction_runs",
            JobsTable::ForecastPoints => "SELECT COUNT(*) FROM forecast_points",
            JobsTable::ForecastScores => "SELECT COUNT(*) FROM forecast_scores",
            JobsTable::Alerts => "SELECT COUNT(*) FROM alerts",
            JobsTable::Products => "SELECT COUNT(*) FROM products",
        };
        Ok(sqlx::query_scalar(sql).fetch_one(&self.pool).await?)
    }
}

/// Deletes the prediction runs an earlier attempt of `job_id` stored for satellite row `sat`
/// (their rows go with them); returns how many.
async fn delete_job_runs_in(
    conn: &mut sqlx::SqliteConnection,
    job_id: i64,
    sat: i64,
) -> StoreResult<u64> {
    let result = sqlx::query(
        "DELETE FROM prediction_runs WHERE id IN (SELECT run_id FROM job_runs WHERE job_id = ? AND satellite_id = ?)",
    )
    .bind(job_id)
    .bind(sat)
    .execute(&mut *conn)
    .await?;
    Ok(result.rows_affected())
}

/// Notes that `job_id` stored run `run_id` for satellite row `sat` in `mode`.
async fn link_job_run_in(
    conn: &mut sqlx::SqliteConnection,
    job_id: i64,
    sat: i64,
    mode: crate::predict::Mode,
    run_id: i64,
) -> StoreResult<()> {
    sqlx::query(
        "INSERT INTO job_runs (job_id, satellite_id, run_id, mode) VALUES (?, ?, ?, ?) \
         ON CONFLICT (job_id, satellite_id, mode) DO UPDATE SET run_id = excluded.run_id",
    )
    .bind(job_id)
    .bind(sat)
    .bind(run_id)
    .bind(mode.stored_name())
    .execute(&mut *conn)
    .await?;
    Ok(())
}

/// Deletes the forecast points an earlier attempt of `job_id` kept for satellite row `sat`
/// that are not among `points` (a forced re-run with another model, other candidates, a
/// shorter horizon or another latest record), and their scores: a night's kept forecast
/// is the one its latest attempt computed.
async fn retract_forecast_points_in(
    conn: &mut sqlx::SqliteConnection,
    sat: i64,
    job_id: i64,
    points: &[(ForecastPoint, f64)],
) -> StoreResult<()> {
    let kept: std::collections::HashSet<DayKey> = points
        .iter()
        .map(|(p, _)| day_key(&p.model, &p.mode, p.base_date, p.target_date))
        .collect();
    let earlier: Vec<DayKey> = sqlx::query_as(
        "SELECT model, mode, base_date, target_date FROM forecast_points \
         WHERE satellite_id = ? AND job_id = ?",
    )
    .bind(sat)
    .bind(job_id)
    .fetch_all(&mut *conn)
    .await?;
    for key in earlier.into_iter().filter(|k| !kept.contains(k)) {
        delete_forecast_day_in(conn, DayTable::Scores, sat, &key).await?;
        delete_forecast_day_in(conn, DayTable::Points, sat, &key).await?;
    }
    Ok(())
}

/// A kept forecast day as stored: model, mode, base and target dates (`YYYY-MM-DD`), the
/// key of `forecast_points` and `forecast_scores` beside the satellite.
type DayKey = (String, String, String, String);

fn day_key(model: &str, mode: &str, base: NaiveDate, target: NaiveDate) -> DayKey {
    (
        model.to_owned(),
        mode.to_owned(),
        date_str(base),
        date_str(target),
    )
}

/// The two tables keyed by a forecast day.
#[derive(Clone, Copy)]
enum DayTable {
    Points,
    Scores,
}

/// Deletes satellite row `sat`'s row of forecast day `key` from `table`.
async fn delete_forecast_day_in(
    conn: &mut sqlx::SqliteConnection,
    table: DayTable,
    sat: i64,
    key: &DayKey,
) -> StoreResult<()> {
    let sql = match table {
        DayTable::Points => {
            "DELETE FROM forecast_points WHERE satellite_id = ? AND model = ? AND mode = ? \
             AND base_date = ? AND target_date = ?"
        }
        DayTable::Scores => {
            "DELETE FROM forecast_scores WHERE satellite_id = ? AND model = ? AND mode = ? \
             AND base_date = ? AND target_date = ?"
        }
    };
    let (model, mode, base, target) = key;
    sqlx::query(sql)
        .bind(sat)
        .bind(model.clone())
        .bind(mode.clone())
        .bind(base.clone())
        .bind(target.clone())
        .execute(&mut *conn)
        .await?;
    Ok(())
}

/// Stores forecast points (with their predicted θ'), replacing any with the same
/// satellite, model, mode, base and target dates.
async fn put_forecast_points_in(
    conn: &mut sqlx::SqliteConnection,
    sat: i64,
    job_id: i64,
    points: &[(ForecastPoint, f64)],
) -> StoreResult<()> {
    for (p, sun_aspect_deg) in points {
        sqlx::query(
            "INSERT INTO forecast_points (satellite_id, model, mode, base_date, target_date, alpha_deg, delta_deg, w_rpm, \
             sun_aspect_deg, job_id) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?) \
             ON CONFLICT (satellite_id, model, mode, base_date, target_date) DO UPDATE SET alpha_deg = excluded.alpha_deg, \
             delta_deg = excluded.delta_deg, w_rpm = excluded.w_rpm, sun_aspect_deg = excluded.sun_aspect_deg, \
             job_id = excluded.job_id",
        )
        .bind(sat)
        .bind(p.model.clone())
        .bind(p.mode.clone())
        .bind(date_str(p.base_date))
        .bind(date_str(p.target_date))
        .bind(p.alpha_deg)
        .bind(p.delta_deg)
        .bind(p.w_rpm)
        .bind(*sun_aspect_deg)
        .bind(job_id)
        .execute(&mut *conn)
        .await?;
    }
    Ok(())
}

/// Deletes satellite row `sat`'s stored scores of targets in `span` (first, last) that are
/// not among `scores` (see [`NightlyOutputs::scored_targets`]); returns how many.
async fn withdraw_scores_in(
    conn: &mut sqlx::SqliteConnection,
    sat: i64,
    (first, last): (NaiveDate, NaiveDate),
    scores: &[ForecastScore],
) -> StoreResult<u64> {
    let kept: std::collections::HashSet<DayKey> = scores
        .iter()
        .map(|s| day_key(&s.model, &s.mode, s.base_date, s.target_date))
        .collect();
    let stored: Vec<DayKey> = sqlx::query_as(
        "SELECT model, mode, base_date, target_date FROM forecast_scores \
         WHERE satellite_id = ? AND target_date >= ? AND target_date <= ?",
    )
    .bind(sat)
    .bind(date_str(first))
    .bind(date_str(last))
    .fetch_all(&mut *conn)
    .await?;
    let mut withdrawn = 0;
    for key in stored.iter().filter(|k| !kept.contains(*k)) {
        delete_forecast_day_in(conn, DayTable::Scores, sat, key).await?;
        withdrawn += 1;
    }
    Ok(withdrawn)
}

/// Stores scores, replacing earlier scores of the same forecast day (a record that was
/// corrected is scored again); returns how many were new.
async fn put_scores_in(
    conn: &mut sqlx::SqliteConnection,
    sat: i64,
    job_id: i64,
    scores: &[ForecastScore],
) -> StoreResult<u64> {
    let mut new = 0;
    for s in scores {
        let existed: i64 = sqlx::query_scalar(
            "SELECT COUNT(*) FROM forecast_scores WHERE satellite_id = ? AND model = ? AND mode = ? AND base_date = ? \
             AND target_date = ?",
        )
        .bind(sat)
        .bind(s.model.clone())
        .bind(s.mode.clone())
        .bind(date_str(s.base_date))
        .bind(date_str(s.target_date))
        .fetch_one(&mut *conn)
        .await?;
        if existed == 0 {
            new += 1;
        }
        sqlx::query(
            "INSERT INTO forecast_scores (satellite_id, model, mode, base_date, target_date, lead_days, pointing_error_deg, \
             d_alpha_deg, d_delta_deg, d_w_rpm, job_id) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?) \
             ON CONFLICT (satellite_id, model, mode, base_date, target_date) DO UPDATE SET lead_days = excluded.lead_days, \
             pointing_error_deg = excluded.pointing_error_deg, d_alpha_deg = excluded.d_alpha_deg, \
             d_delta_deg = excluded.d_delta_deg, d_w_rpm = excluded.d_w_rpm, job_id = excluded.job_id",
        )
        .bind(sat)
        .bind(s.model.clone())
        .bind(s.mode.clone())
        .bind(date_str(s.base_date))
        .bind(date_str(s.target_date))
        .bind(s.lead_days)
        .bind(s.pointing_error_deg)
        .bind(s.d_alpha_deg)
        .bind(s.d_delta_deg)
        .bind(s.d_w_rpm)
        .bind(job_id)
        .execute(&mut *conn)
        .await?;
    }
    Ok(new)
}

/// The candidates with the keys and first dates of the open alerts they continue. A
/// candidate that matches no open alert by key, of a kind whose alerts are runs of days
/// ([`AlertKind::spans_days`]), continues the open alert of its kind whose days overlap
/// or touch its own, one not continued by another candidate: the job's data window cut
/// the run, so the first day it sees moved. It takes that alert's key and the earlier of
/// the two first dates, so that one finding stays one alert (and its acknowledgement).
async fn continued_candidates(
    conn: &mut sqlx::SqliteConnection,
    sat: i64,
    candidates: &[AlertCandidate],
) -> StoreResult<Vec<AlertCandidate>> {
    let mut claimed = std::collections::HashSet::new();
    let mut by_key = Vec::with_capacity(candidates.len());
    for c in candidates {
        let open: Option<i64> = sqlx::query_scalar(
            "SELECT id FROM alerts WHERE satellite_id = ? AND kind = ? AND key = ? AND resolved_at IS NULL",
        )
        .bind(sat)
        .bind(c.kind.as_str())
        .bind(c.key.clone())
        .fetch_optional(&mut *conn)
        .await?;
        if open.is_some() {
            claimed.insert((c.kind, c.key.clone()));
        }
        by_key.push(open.is_some());
    }
    let mut out = Vec::with_capacity(candidates.len());
    for (c, by_key) in candidates.iter().zip(by_key) {
        if by_key || !c.kind.spans_days() {
            out.push(c.clone());
            continue;
        }
        let touching: Vec<(String, String)> = sqlx::query_as(
            "SELECT key, first_date FROM alerts WHERE satellite_id = ? AND kind = ? \
             AND resolved_at IS NULL AND first_date <= ? AND last_date >= ? ORDER BY first_date, id",
        )
        .bind(sat)
        .bind(c.kind.as_str())
        .bind(date_str(c.last_date.succ_opt().unwrap_or(c.last_date)))
        .bind(date_str(c.first_date.pred_opt().unwrap_or(c.first_date)))
        .fetch_all(&mut *conn)
        .await?;
        match touching
            .into_iter()
            .find(|(key, _)| !claimed.contains(&(c.kind, key.clone())))
        {
            Some((key, first)) => {
                claimed.insert((c.kind, key.clone()));
                out.push(AlertCandidate {
                    key,
                    first_date: parse_date(&first)?.min(c.first_date),
                    ..c.clone()
                });
            }
            None => out.push(c.clone()),
        }
    }
    Ok(out)
}

/// Brings a satellite's open alerts in line with what a job found: a candidate matching
/// an open alert (same kind and key, or a run of days it continues:
/// [`continued_candidates`]) updates it (and takes back its acknowledgement when the
/// candidate is worse than acknowledged, [`AlertCandidate::is_worse_than`]), a new one is
/// inserted, and an open alert of the evaluated kinds that the job no longer finds is
/// resolved — for data kinds only when the job looked at its days: its first date is on
/// or after `data_window_start`, or all its days are before it (the data left the window
/// the runs use). A data alert that straddles the window's start and is not found is left.
async fn sync_alerts_in(
    conn: &mut sqlx::SqliteConnection,
    sat: i64,
    job_id: i64,
    candidates: &[AlertCandidate],
    evaluated: &[AlertKind],
    data_window_start: NaiveDate,
) -> StoreResult<AlertSync> {
    let mut sync = AlertSync::default();
    let candidates = &continued_candidates(&mut *conn, sat, candidates).await?;
    for c in candidates {
        let open: Option<OpenAlertAckRow> = sqlx::query_as(
            "SELECT id, acknowledged_at, acknowledged_by, acknowledged_first_date, acknowledged_measure, \
             acknowledged_margin_rpm \
             FROM alerts WHERE satellite_id = ? AND kind = ? AND key = ? AND resolved_at IS NULL",
        )
        .bind(sat)
        .bind(c.kind.as_str())
        .bind(c.key.clone())
        .fetch_optional(&mut *conn)
        .await?;
        if let Some(open) = &open
            && open.acknowledged_at.is_some()
        {
            let acknowledged = AlertStanding {
                first_date: match open.acknowledged_first_date.as_deref() {
                    Some(d) => parse_date(d)?,
                    None => c.first_date,
                },
                measure: open.acknowledged_measure,
                margin_rpm: open.acknowledged_margin_rpm,
            };
            if c.is_worse_than(&acknowledged) {
                sqlx::query(concat!(
                    "UPDATE alerts SET reopened_at = ",
                    now_ts!(),
                    ", reopened_by_job_id = ?, reopened_acknowledged_at = ?, reopened_acknowledged_by = ?, \
                     acknowledged_at = NULL, acknowledged_by = NULL WHERE id = ?"
                ))
                .bind(job_id)
                .bind(open.acknowledged_at.clone())
                .bind(open.acknowledged_by.clone())
                .bind(open.id)
                .execute(&mut *conn)
                .await?;
                sync.reopened += 1;
            }
        }
        let updated = sqlx::query(concat!(
            "UPDATE alerts SET first_date = ?, last_date = ?, constraint_text = ?, margin = ?, margin_unit = ?, margin_rpm = ?, \
             value = ?, message = ?, last_job_id = ?, updated_at = ", now_ts!(), " \
             WHERE satellite_id = ? AND kind = ? AND key = ? AND resolved_at IS NULL"
        ))
        .bind(date_str(c.first_date))
        .bind(date_str(c.last_date))
        .bind(c.constraint.clone())
        .bind(margin_and_unit(c).0)
        .bind(margin_and_unit(c).1)
        .bind(c.margin_rpm)
        .bind(c.value)
        .bind(c.message.clone())
        .bind(job_id)
        .bind(sat)
        .bind(c.kind.as_str())
        .bind(c.key.clone())
        .execute(&mut *conn)
        .await?;
        if updated.rows_affected() > 0 {
            sync.updated += 1;
            continue;
        }
        sqlx::query(
            "INSERT INTO alerts (satellite_id, kind, category, key, first_date, last_date, constraint_text, margin, \
             margin_unit, margin_rpm, value, message, raised_by_job_id, last_job_id) \
             VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
        )
        .bind(sat)
        .bind(c.kind.as_str())
        .bind(c.kind.category())
        .bind(c.key.clone())
        .bind(date_str(c.first_date))
        .bind(date_str(c.last_date))
        .bind(c.constraint.clone())
        .bind(margin_and_unit(c).0)
        .bind(margin_and_unit(c).1)
        .bind(c.margin_rpm)
        .bind(c.value)
        .bind(c.message.clone())
        .bind(job_id)
        .bind(job_id)
        .execute(&mut *conn)
        .await?;
        sync.raised += 1;
    }
    for kind in evaluated {
        let open: Vec<OpenAlertRow> = sqlx::query_as(
            "SELECT id, key, first_date, last_date FROM alerts WHERE satellite_id = ? AND kind = ? AND resolved_at IS NULL",
        )
        .bind(sat)
        .bind(kind.as_str())
        .fetch_all(&mut *conn)
        .await?;
        for row in open {
            let first = parse_date(&row.first_date)?;
            let still = candidates
                .iter()
                .any(|c| c.kind == *kind && c.key == row.key);
            let last = parse_date(&row.last_date)?;
            let in_scope = !kind.found_in_records_window()
                || first >= data_window_start
                || last < data_window_start;
            if !still && in_scope {
                sqlx::query(concat!(
                    "UPDATE alerts SET resolved_at = ",
                    now_ts!(),
                    ", updated_at = ",
                    now_ts!(),
                    ", last_job_id = ? WHERE id = ?"
                ))
                .bind(job_id)
                .bind(row.id)
                .execute(&mut *conn)
                .await?;
                sync.resolved += 1;
            }
        }
    }
    Ok(sync)
}

/// Stores (or replaces) a satellite's product of a date and format.
async fn put_product_in(
    conn: &mut sqlx::SqliteConnection,
    sat: i64,
    job_id: i64,
    product: &NewProduct,
) -> StoreResult<()> {
    let NewProduct {
        for_date,
        format,
        file_name,
        path,
        content,
    } = product;
    let sha: String = Sha256::digest(content.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    sqlx::query(concat!(
        "INSERT INTO products (satellite_id, job_id, for_date, format, file_name, path, content, sha256) \
         VALUES (?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT (satellite_id, for_date, format) DO UPDATE SET \
         job_id = excluded.job_id, file_name = excluded.file_name, path = excluded.path, content = excluded.content, \
         sha256 = excluded.sha256, created_at = ", now_ts!(), ""
    ))
    .bind(sat)
    .bind(job_id)
    .bind(date_str(*for_date))
    .bind(format.clone())
    .bind(file_name.clone())
    .bind(path.clone())
    .bind(content.clone())
    .bind(sha)
    .execute(&mut *conn)
    .await?;
    Ok(())
}

/// Whether a job of a night later than `for_date` last wrote one of satellite row `sat`'s
/// open alerts (a stale night writes alerts without runs).
async fn later_alert_written(
    conn: &mut sqlx::SqliteConnection,
    sat: i64,
    for_date: NaiveDate,
) -> StoreResult<bool> {
    let later: i64 = sqlx::query_scalar(
        "SELECT EXISTS (SELECT 1 FROM alerts a JOIN jobs j ON j.id = a.last_job_id \
         WHERE a.satellite_id = ? AND a.resolved_at IS NULL AND j.for_date > ?)",
    )
    .bind(sat)
    .bind(date_str(for_date))
    .fetch_one(&mut *conn)
    .await?;
    Ok(later != 0)
}

/// Whether a job of a night later than `for_date` has stored its outputs for satellite row
/// `sat` (its runs are linked to it): that night has brought the alerts in line since.
async fn later_night_stored(
    conn: &mut sqlx::SqliteConnection,
    sat: i64,
    for_date: NaiveDate,
) -> StoreResult<bool> {
    let later: i64 = sqlx::query_scalar(
        "SELECT EXISTS (SELECT 1 FROM job_runs r JOIN jobs j ON j.id = r.job_id \
         WHERE r.satellite_id = ? AND j.for_date > ?)",
    )
    .bind(sat)
    .bind(date_str(for_date))
    .fetch_one(&mut *conn)
    .await?;
    Ok(later != 0)
}

/// Tables [`Store::count_rows`] can count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobsTable {
    /// `jobs`
    Jobs,
    /// `prediction_runs`
    PredictionRuns,
    /// `forecast_points`
    ForecastPoints,
    /// `forecast_scores`
    ForecastScores,
    /// `alerts`
    Alerts,
    /// `products`
    Products,
}
