//! The nightly job runner: for every active satellite, run both engine modes over the
//! recent history and the forecast horizon, store the runs, keep the forecast for later
//! scoring, score earlier forecasts, raise alerts and write the products.
//!
//! **Dates.** A job is for a UTC date D (the scheduler passes the date of its firing; the
//! CLI and API take `--date`/`"date"`, default today). It uses the records dated up to and
//! including D, so re-running an old date replays what was known then.
//!
//! **Late records.** The forecast covers D and the `horizon_days` − 1 days after it
//! however late the records are: a satellite whose latest record is k days before D
//! gets `horizon_days` + k − 1 forecast days (the days without a record are predicted
//! too, and a `missing_record` alert names them). A latest record more than
//! `stale_after_days` (default 30) before D makes the satellite *stale*: no runs or
//! products are computed or stored for it (its runs, products, `latest.*` and alerts
//! other than `missing_record` stay as the last current night left them, and a stale night
//! never makes an earlier night a replay); its `missing_record` alert is brought up to D,
//! its outcome is `stale` with the reason, and it does not count as a success
//! ([`record_currency`]).
//!
//! **Idempotent per date.** The job's row is unique per (kind, date). Running it again
//! for a date that succeeded does nothing unless forced; a forced or recovery re-run
//! reuses the row, deletes the prediction runs the earlier attempt stored, and upserts
//! forecast points, scores, alerts and products, so nothing is duplicated.
//!
//! **One satellite.** [`NightlyRunner::run_one`] runs one satellite's part of the date's
//! job (the row is still the date's, unique per kind and date): that satellite runs again,
//! the others' runs, scores, alerts and products are untouched and their outcomes stay in
//! the summary; the job is `failed` while an active satellite has not run for the date,
//! so that a later job without a satellite runs them all.
//!
//! **Owner and lease.** A running attempt's row names its owner (this process, see
//! [`crate::jobs::instance`]) and holds a lease of `lease_s` seconds (default 30), which
//! a heartbeat task extends every third of the lease while the attempt runs.
//!
//! **Crash recovery.** [`NightlyRunner::recover_interrupted`] (called at start-up by
//! `spinaxis serve` and `spinaxis nightly`) takes every job left `queued`/`running`
//! whose owner is a process of this host that no longer exists (at once: no waiting) or
//! whose lease has expired, marks it failed with the reason, and runs it again (trigger
//! `recovery`); after [`MAX_ATTEMPTS`] attempts it only marks it failed. A job's
//! `attempts` count those since the night last ended succeeded or cancelled: a forced
//! re-run of a finished night starts again at 1, so re-runs after corrected records never
//! use up the recovery of a later crash. A job of a live
//! process, or of another host within its lease, is left alone (the rule of
//! [`instance::abandoned`], the work jobs' recovery's too). A request with
//! `force` takes over a running job whose lease has expired (or whose owner is gone);
//! without `force`, or within the lease of a live owner, it is [`RunOutcome::Busy`].
//!
//! **The night asked, run again.** Each claim stores with the row what its attempt runs
//! ([`NightlyJobRequest`], `jobs.request`): its one satellite (a run of one) or every active
//! one, the model and whether it is chosen by track record, the horizon, stale limit and
//! history, the products folder (absolute) and the originator. The recovery re-runs that
//! night, not its own settings' (`NightlyRunner::for_request`): the same satellite
//! alone (`Scope::One`, which forces) or every active one, with the night's settings
//! and this process's lease; its `recovered_from` note names them. A row claimed before
//! requests were stored is re-run with this runner's settings for every active
//! satellite, its note saying that its settings were not stored.
//!
//! **An end always stored.** Once claimed, an attempt does not leave without an end:
//! a heartbeat that meets a busy store is a warning, a store error is a satellite's or
//! the job's failure, and the end (`succeeded`, `failed` with the reason, `cancelled`) is
//! one final write tried again on a busy store with a backoff. An attempt holds its date
//! in the store handle from before its claim to its end ([`Store::hold_running`]); the
//! recovery never takes up a row of this process's that an attempt holds, and takes up
//! one that none holds (an end the store refused past every retry) once its lease has
//! passed, so the server's periodic recovery ends it without a restart: with the end the
//! attempt reached, kept in the hold ([`crate::store::jobs::RunningHold::end_not_stored`]),
//! so that a cancelled night stays cancelled and a computed one is not computed again.
//!
//! **Products after the store.** A satellite's product files are written only once its
//! night's outputs are stored, under the lock of its products folder, where the store
//! decides whether the night is still the newest (`latest.*`): the folder never shows a
//! night the store does not hold (`NightlyRunner::write_products`).
//!
//! **Progress and cancellation.** A job takes a [`Work`] handle: each satellite is an
//! equal part of its progress (stages "<SAT>: computing runs", "<SAT>: storing", …). A
//! cancelled job stops at the next check (inside the engine's loops while it computes),
//! is stored `cancelled` with the reason ("cancelled during …") and returns
//! [`JobError::Cancelled`]. A cancelled job is final: recovery never re-runs it, and a
//! later run for its date without `force` (the scheduler's) answers
//! [`RunOutcome::Cancelled`] and leaves it as it is. A shutdown *interrupts* the handle
//! ([`Work::interrupt`]): the job stops the same way but its row is left unfinished, so
//! the next start's recovery runs the date again at once, as after a crash. Each attempt
//! runs under a handle of its own ([`Work::cancellable_alone`]) kept by its row's id in
//! its hold in the store handle ([`crate::store::jobs::RunningHold::claimed`]), so one night (a scheduled or
//! recovered one among the scheduler's runs) can be cancelled alone by that id
//! ([`Store::cancel_running_job`]).
//!
//! **Isolation.** Each satellite runs on its own: an error (no records, missing space
//! weather, an engine error, a file that cannot be written) is caught, logged and put in
//! the job's summary, and the next satellite runs. The job is `failed` only when no
//! satellite succeeded (every one failed or is stale); otherwise `succeeded`, with
//! `error` naming the satellites that failed or are stale. The night's status is that of
//! the satellites it runs: a date run again after a satellite was set inactive keeps that
//! satellite's earlier outcome in the summary, marked [`INACTIVE`], uncounted.
//!
//! **A satellite deleted while the job runs** (by `DELETE /api/v1/satellites/{name}`, in
//! this process or another) is not a failure: its outcome has the status `deleted` and
//! the reason [`DELETED_REASON`], nothing computed from its old records is stored (what
//! was stored before the deletion went with it), and the job goes on with the others. It
//! is found before its runs are stored (its row is gone, or is another satellite's of the
//! same name) or by the store call that no longer finds it; the deleted satellites count
//! neither as succeeded nor as failed (`"deleted"` in the summary).

use std::path::PathBuf;

use chrono::{Days, NaiveDate, Utc};
use serde::Serialize;

use super::model_choice::{self, ModelChoice};
use crate::domain::{DailyRecord, Satellite, SpaceWeatherPeriod};
use crate::jobs::instance;
use crate::model::{ModelContext, ModelError, ModelKind};
use crate::predict::{self, Mode, PredictError, PredictOptions, PredictionRow, PredictionRun};
use crate::products::acm::{CovarianceSample, write_acm};
use crate::products::files::{
    PRODUCT_FORMATS, ProductFileError, dated_file_name, lock_satellite_folder, product_path,
};
use crate::products::{ForecastSample, ProductError, ProductMeta, aem::write_aem, csv::write_csv};
use crate::rules::alerts::{
    AlertCandidate, AlertKind, DayView, constraint_alerts, data_alerts, prediction_error_alerts,
};
use crate::rules::scoring::{ForecastPoint, ForecastScore, score_forecasts};
use crate::store::jobs::{
    AlertSync, Claim, Job, JobStatus, Lease, NewProduct, NightlyJobRequest, NightlyOutputs,
    UnstoredEnd,
};
use crate::store::{NewRun, Store, StoreError};
use crate::work::{Cancelled, Work};

/// The job kind stored in `jobs.kind`.
pub const NIGHTLY: &str = "nightly";
/// Attempts after which an interrupted job is only marked failed, not re-run.
pub const MAX_ATTEMPTS: i64 = 3;
/// Default lease of a running attempt (s).
pub const DEFAULT_LEASE_S: i64 = 30;
/// Default of [`NightlyConfig::stale_after_days`]: a month without a record calls for an
/// operator, not for a forecast propagated across it.
pub const DEFAULT_STALE_AFTER_DAYS: u32 = 30;
/// A satellite's outcome status when its latest record is older than
/// [`NightlyConfig::stale_after_days`]: no runs or products were computed for it, only
/// its `missing_record` alert brought up to date (not a success).
pub const STALE: &str = "stale";

/// The mark on a satellite's outcome that an earlier attempt of the night stored and a
/// later attempt kept, the satellite being no longer active: listed (its runs are still
/// the job's), not counted toward the night's status.
pub const INACTIVE: &str = "inactive";

/// Refuses a job date after the day after `today` (UTC): such a job would be the newest
/// night of every satellite, so that each real night until then counted as a replay of
/// an earlier one (its alerts and `latest.*` left alone). Tomorrow is allowed, for a job
/// run just before midnight for the coming night.
pub fn check_job_date(date: NaiveDate, today: NaiveDate) -> Result<(), JobError> {
    let latest = crate::domain::latest_operational_date(today);
    if date > latest {
        return Err(JobError::FutureDate { date, latest });
    }
    Ok(())
}

/// How current a satellite's records are for a job.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordCurrency {
    /// Days from the latest record to the job's date (1: the record of the day before).
    pub record_age_days: i64,
    /// Forecast days past the latest record that the runs compute (not run when stale).
    pub forecast_days: u32,
    /// Whether the latest record is older than the stale limit: no runs.
    pub stale: bool,
}

/// The forecast days of a job for `for_date` whose latest record is `latest`: the
/// `horizon_days` after the day before the job's date, so that the forecast covers the
/// job's date and the days after it however late the records are — `horizon_days` plus
/// the days without a record between `latest` and the day before the job's date. Beyond
/// `stale_after_days` from `latest` to the job's date the satellite is stale: a forecast
/// across more than that is not one an operator should receive as current, and none is
/// run (`forecast_days` is then the plain horizon, for the record).
pub fn record_currency(
    latest: NaiveDate,
    for_date: NaiveDate,
    horizon_days: u32,
    stale_after_days: u32,
) -> RecordCurrency {
    let record_age_days = (for_date - latest).num_days();
    let stale = record_age_days > i64::from(stale_after_days);
    let missing_days = u32::try_from(record_age_days - 1).unwrap_or(0);
    RecordCurrency {
        record_age_days,
        forecast_days: if stale {
            horizon_days
        } else {
            horizon_days.saturating_add(missing_days)
        },
        stale,
    }
}

/// Settings of the nightly job.
#[derive(Debug, Clone, PartialEq)]
pub struct NightlyConfig {
    /// Forecast days past the day before the job's date (default 7): with the latest
    /// record of the day before, the forecast is the `horizon_days` after it; each day
    /// without a record between them is one forecast day more (see [`forecast_days`]).
    pub horizon_days: u32,
    /// Days from a satellite's latest record to the job's date beyond which the
    /// satellite is *stale* (default [`DEFAULT_STALE_AFTER_DAYS`]): no runs or products are
    /// computed for it (its `missing_record` alert is brought up to date), and its outcome
    /// is `stale`, which is not a success (see [`record_currency`]).
    pub stale_after_days: u32,
    /// Days of recent history before the latest record that the runs cover and the data
    /// checks look at (default 30).
    pub history_days: u32,
    /// Engine model (default `combined`: it beats `seed001` and `persistence` at every
    /// forecast lead 1–7 days on the bundled records, docs/torques-estimation.md). With
    /// `model_by_track_record`, the default when no model has a track record yet.
    pub model: ModelKind,
    /// Choose each satellite's model by the track record of its stored forecasts
    /// ([`super::model_choice`]); `false`: `model` was given explicitly and is used.
    pub model_by_track_record: bool,
    /// Models whose daily-update forecast from the satellite's latest record the night
    /// also computes, keeps and scores beside its own model's, so that the track record
    /// compares models on the same forecast days. Only kept for scoring: no run, product or
    /// alert comes from them, and one that fails is noted without failing the night.
    /// Default none; the command line's default is [`ModelKind::NIGHTLY_CANDIDATES`].
    pub candidate_models: Vec<ModelKind>,
    /// Where products are written (`<dir>/<SAT>/<SAT>_<date>.aem|csv` plus
    /// `latest.aem|csv`); `None`: kept in the database only.
    pub products_dir: Option<PathBuf>,
    /// AEM `ORIGINATOR`.
    pub originator: String,
    /// Lease of a running attempt (s): extended every third of it while the attempt
    /// runs; a running job whose lease has passed is not running anywhere. Negative:
    /// expired at once (tests).
    pub lease_s: i64,
}

impl Default for NightlyConfig {
    fn default() -> Self {
        Self {
            horizon_days: predict::DEFAULT_HORIZON_DAYS,
            stale_after_days: DEFAULT_STALE_AFTER_DAYS,
            history_days: 30,
            model: ModelKind::Combined,
            model_by_track_record: false,
            candidate_models: Vec::new(),
            products_dir: None,
            originator: "SPINAXIS".into(),
            lease_s: DEFAULT_LEASE_S,
        }
    }
}

/// What started a job.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trigger {
    /// The scheduler inside `spinaxis serve`.
    Schedule,
    /// `POST /api/v1/jobs/nightly`.
    Api,
    /// `spinaxis nightly`.
    Cli,
    /// Start-up recovery of an interrupted job.
    Recovery,
}

impl Trigger {
    /// The stored spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Trigger::Schedule => "schedule",
            Trigger::Api => "api",
            Trigger::Cli => "cli",
            Trigger::Recovery => "recovery",
        }
    }
}

/// Errors that stop a whole job (per-satellite errors are [`SatelliteError`]s in the
/// summary).
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// The store failed (shown as the store's error, which stays its source).
    #[error("{0}")]
    Store(#[from] StoreError),
    /// The job was cancelled through its [`Work`] handle (its row is `cancelled`).
    #[error(transparent)]
    Cancelled(#[from] Cancelled),
    /// The job's date is after tomorrow ([`check_job_date`]).
    #[error(
        "the job's date {date} is after tomorrow ({latest}, UTC): a nightly job is for a night that has come or is about to"
    )]
    FutureDate {
        /// The date asked for.
        date: NaiveDate,
        /// The latest date a job may be for.
        latest: NaiveDate,
    },
    /// [`NightlyRunner::run_one`] named a satellite the store does not hold.
    #[error("unknown satellite {name:?} (stored: {known})")]
    UnknownSatellite {
        /// The name asked for.
        name: String,
        /// The stored satellites, comma-separated.
        known: String,
    },
}

/// Why one satellite's part of a job failed.
#[derive(Debug, thiserror::Error)]
pub enum SatelliteError {
    /// No record up to the job's date.
    #[error("no records up to {as_of}")]
    NoRecords {
        /// The job's date.
        as_of: NaiveDate,
    },
    /// The engine refused or failed.
    #[error("{mode} prediction failed: {source}")]
    Predict {
        /// Which mode.
        mode: &'static str,
        /// The engine's error.
        source: PredictError,
    },
    /// The model could not be built (e.g. no published calibration, field model).
    #[error("model: {0}")]
    Model(#[from] ModelError),
    /// The computation's worker thread panicked or was cancelled.
    #[error("prediction worker: {0}")]
    Worker(String),
    /// The run had no forecast rows (cannot happen with horizon ≥ 1).
    #[error("the daily-update run has no forecast rows")]
    NoForecast,
    /// A product could not be written.
    #[error("product: {0}")]
    Product(#[from] ProductError),
    /// A product file could not be written (or its path left the products directory).
    #[error(transparent)]
    ProductFile(#[from] ProductFileError),
    /// The store failed (shown as the store's error, which stays its source).
    #[error("{0}")]
    Store(#[from] StoreError),
    /// The job was cancelled.
    #[error(transparent)]
    Cancelled(#[from] Cancelled),
    /// The satellite was deleted while the job ran (or deleted and created again under
    /// its name): nothing computed from its old records is stored.
    #[error("{DELETED_REASON}")]
    Deleted,
}

impl SatelliteError {
    /// The model could not be built or could not predict the satellite's records (not a
    /// cancellation, a store failure or a deleted satellite).
    pub fn is_model_failure(&self) -> bool {
        match self {
            SatelliteError::Predict { source, .. } => !matches!(source, PredictError::Cancelled(_)),
            SatelliteError::Model(e) => !matches!(e, ModelError::Cancelled(_)),
            _ => false,
        }
    }
}

/// Why a satellite deleted while the job ran has no outcome but "deleted".
pub const DELETED_REASON: &str =
    "the satellite was deleted while the job ran; nothing was stored for it";
/// A satellite's outcome status when it was deleted while the job ran (not a failure).
pub const DELETED: &str = "deleted";

/// Extends a running job's lease every third of it until dropped (the attempt ended).
struct Heartbeat(tokio::task::JoinHandle<()>);

impl Heartbeat {
    fn start(store: Store, job_id: i64, lease_s: i64) -> Heartbeat {
        let every = std::time::Duration::from_secs((lease_s / 3).max(1) as u64);
        Heartbeat(tokio::spawn(async move {
            loop {
                tokio::time::sleep(every).await;
                if let Err(e) = store.heartbeat_job(job_id, lease_s).await {
                    tracing::warn!(job_id, error = %e, "nightly job: heartbeat failed");
                }
            }
        }))
    }
}

impl Drop for Heartbeat {
    fn drop(&mut self) {
        self.0.abort();
    }
}

/// One satellite's outcome, as put in the job's summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SatelliteOutcome {
    /// Satellite name.
    pub satellite: String,
    /// `succeeded`, `stale` (a latest record older than the stale limit: no runs or
    /// products, not a success), `failed` or `deleted` (the satellite was deleted while
    /// the job ran).
    pub status: &'static str,
    /// Why it failed, or why it is stale.
    pub error: Option<String>,
    /// Latest record used.
    pub latest_record: Option<NaiveDate>,
    /// Days from the latest record to the job's date (1: the record of the day before).
    pub record_age_days: Option<i64>,
    /// Forecast days past the latest record (the horizon plus the days without a record
    /// before the job's date); none when nothing ran.
    pub forecast_days: Option<u32>,
    /// First record date of the runs (recent history).
    pub from: Option<NaiveDate>,
    /// Stored run ids: daily_update, no_update.
    pub run_ids: Vec<(String, i64)>,
    /// Forecast days of the night's model kept for scoring (both modes).
    pub forecast_points: usize,
    /// The candidate models' forecasts kept for scoring beside the night's model's.
    pub candidates: Vec<CandidateForecast>,
    /// Earlier forecast days scored by this job (new scores), over every model's kept
    /// forecasts (the nights' models' and the candidates').
    pub new_scores: u64,
    /// Stored scores this job withdrew, over every model's: forecast days no longer
    /// scored, their record deleted or marked as following a manoeuvre since.
    pub withdrawn_scores: u64,
    /// Alerts raised, updated and resolved.
    pub alerts: AlertSync,
    /// Product files written.
    pub products: Vec<String>,
    /// The model of its runs.
    pub model: Option<ModelKind>,
    /// Why that model: explicit, by track record (the scores compared) or the default.
    pub model_choice: Option<ModelChoice>,
}

/// One candidate model's forecast of a night ([`NightlyConfig::candidate_models`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CandidateForecast {
    /// The model.
    pub model: ModelKind,
    /// Its forecast days kept for scoring (0 when it failed).
    pub forecast_days: usize,
    /// Why it could not forecast the satellite (the night went on without it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// What a satellite's part of a job learnt before it ended, which its outcome reports
/// when the part fails after learning it.
#[derive(Debug, Default)]
struct SatelliteKnown {
    /// Its latest record up to the job's date.
    latest_record: Option<NaiveDate>,
    /// Days from that record to the job's date.
    record_age_days: Option<i64>,
    /// The model its runs use and why.
    model_choice: Option<ModelChoice>,
}

impl SatelliteOutcome {
    /// The outcome of a satellite that got no runs (`failed`, `deleted` or `stale`), with
    /// the reason.
    fn without_runs(satellite: &str, status: &'static str, reason: String) -> Self {
        SatelliteOutcome {
            satellite: satellite.to_owned(),
            status,
            error: Some(reason),
            latest_record: None,
            record_age_days: None,
            forecast_days: None,
            from: None,
            run_ids: Vec::new(),
            forecast_points: 0,
            candidates: Vec::new(),
            new_scores: 0,
            withdrawn_scores: 0,
            alerts: AlertSync::default(),
            products: Vec::new(),
            model: None,
            model_choice: None,
        }
    }
}

/// The result of [`NightlyRunner::run`].
#[derive(Debug, Clone, PartialEq)]
pub enum RunOutcome {
    /// The job ran (its final row).
    Ran(Job),
    /// It had already succeeded for this date (and was not forced).
    AlreadySucceeded(Job),
    /// Another process is running it.
    Busy(Job),
    /// It was cancelled for this date (and was not forced): left as it is.
    Cancelled(Job),
}

impl RunOutcome {
    /// The outcome of a claim that left the row as it is (a claim that took it is a run
    /// that has yet to happen, here [`RunOutcome::Busy`] with its row: this process runs it).
    fn refused(claim: Claim) -> RunOutcome {
        match claim {
            Claim::AlreadySucceeded(job) => RunOutcome::AlreadySucceeded(job),
            Claim::Cancelled(job) => RunOutcome::Cancelled(job),
            Claim::Busy(job) | Claim::Claimed(job) => RunOutcome::Busy(job),
        }
    }

    /// The job row.
    pub fn job(&self) -> &Job {
        match self {
            RunOutcome::Ran(j)
            | RunOutcome::AlreadySucceeded(j)
            | RunOutcome::Busy(j)
            | RunOutcome::Cancelled(j) => j,
        }
    }
}

/// How an attempt ended, for its row: what [`NightlyRunner::run`] stores.
#[derive(Debug)]
struct AttemptEnd {
    status: JobStatus,
    error: Option<String>,
    summary: serde_json::Value,
}

/// The satellites a job runs.
#[derive(Debug, Clone, Copy)]
enum Scope<'a> {
    /// Every active satellite; `force`: again even if the date's job succeeded.
    Active {
        /// Run again in place.
        force: bool,
    },
    /// One satellite, always again ([`NightlyRunner::run_one`]).
    One(&'a str),
}

/// Runs nightly jobs against a store.
#[derive(Debug, Clone)]
pub struct NightlyRunner {
    store: Store,
    config: NightlyConfig,
    /// Whether the store is a throw-away one of a single night (`spinaxis nightly
    /// --records`): it knows no other night, so a later night's dated files in the
    /// products folder keep that night's `latest.*` ([`Self::throw_away`]).
    throw_away_store: bool,
}

impl NightlyRunner {
    /// A runner over `store` with `config`. Its running jobs are held in the store handle
    /// that every clone shares ([`Store::hold_running`]), where this process's recovery
    /// and `DELETE /api/v1/jobs/{id}` ([`Store::cancel_running_job`]) find them.
    pub fn new(store: Store, config: NightlyConfig) -> Self {
        Self {
            store,
            config,
            throw_away_store: false,
        }
    }

    /// A runner over a throw-away `store` holding one night's inputs only: whether its
    /// night is the newest is also told by the products folder, where a later night's
    /// dated files keep that night's `latest.*` (the store of an operational runner is
    /// the one truth of which nights exist, and decides alone).
    pub fn throw_away(store: Store, config: NightlyConfig) -> Self {
        Self {
            store,
            config,
            throw_away_store: true,
        }
    }

    /// The settings.
    pub fn config(&self) -> &NightlyConfig {
        &self.config
    }

    /// Runs the nightly job for `for_date` (see the module docs); `work` gets its progress
    /// and cancels it.
    pub async fn run(
        &self,
        for_date: NaiveDate,
        trigger: Trigger,
        force: bool,
        work: &Work,
    ) -> Result<RunOutcome, JobError> {
        self.run_with_note(for_date, trigger, Scope::Active { force }, None, None, work)
            .await
    }

    /// Runs satellite `name`'s part of the nightly job for `for_date` (active or not), in
    /// the date's job row: it always runs again (as with `force`), the other satellites'
    /// runs, scores, alerts and products are left as they are, and their outcomes stay
    /// in the job's summary. The job is `succeeded` only when every active satellite has
    /// an outcome in the summary and not all failed; while an active satellite has none
    /// yet it is `failed` with `error` naming it, so that a later job for the date
    /// without a satellite (the scheduler's, or `spinaxis nightly` by cron) runs them all.
    /// An unknown name is [`JobError::UnknownSatellite`] and touches nothing.
    pub async fn run_one(
        &self,
        for_date: NaiveDate,
        name: &str,
        trigger: Trigger,
        work: &Work,
    ) -> Result<RunOutcome, JobError> {
        let satellites = self.store.list_satellites().await?;
        if !satellites.iter().any(|s| s.name == name) {
            return Err(JobError::UnknownSatellite {
                name: name.to_owned(),
                known: satellites
                    .iter()
                    .map(|s| s.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
        self.run_with_note(for_date, trigger, Scope::One(name), None, None, work)
            .await
    }

    /// What [`NightlyRunner::run`] would answer at once for `for_date` without running
    /// (the claim's rule, [`Store::claim_refusal`], with the same look for a gone owner):
    /// the outcome when the date's job would be left as it is (already succeeded,
    /// cancelled, running elsewhere or in this process), `None` when a run would claim
    /// it. Nothing is written; a later run's claim still decides.
    pub async fn refusal(
        &self,
        for_date: NaiveDate,
        force: bool,
    ) -> Result<Option<RunOutcome>, JobError> {
        let gone_owner = self.gone_owner(for_date).await?;
        Ok(self
            .store
            .claim_refusal(NIGHTLY, for_date, force, gone_owner.as_deref())
            .await?
            .map(RunOutcome::refused))
    }

    /// The owner of an unfinished row of `for_date` that is a gone process: its lease may
    /// still run, yet the row is taken over at once.
    async fn gone_owner(&self, for_date: NaiveDate) -> Result<Option<String>, StoreError> {
        Ok(self
            .store
            .unfinished_jobs()
            .await?
            .into_iter()
            .filter(|u| u.job.kind == NIGHTLY && u.job.for_date == for_date)
            .filter_map(|u| u.job.owner)
            .find(|o| instance::is_gone(o)))
    }

    fn lease(&self) -> Lease {
        Lease {
            owner: instance::current().to_string(),
            lease_s: self.config.lease_s,
        }
    }

    /// What an attempt of this runner at `only` (one satellite) or every active satellite
    /// runs, as its claim stores it for a recovery to run again: the settings of the night
    /// with the products folder made absolute (a recovering process may run elsewhere).
    /// `None` (with a warning) when the folder's path is not UTF-8 text, which the stored
    /// JSON cannot hold: its recovery then runs with the recovering process's settings.
    fn request(&self, only: Option<&str>) -> Option<NightlyJobRequest> {
        let cfg = &self.config;
        let products_dir = match &cfg.products_dir {
            Some(dir) => {
                let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.clone());
                if dir.to_str().is_none() {
                    tracing::warn!(products_dir = %dir.display(), "nightly job: the products folder is not UTF-8 text; the night's settings are not stored with its row");
                    return None;
                }
                Some(dir)
            }
            None => None,
        };
        Some(NightlyJobRequest {
            satellite: only.map(str::to_owned),
            model: cfg.model,
            model_by_track_record: cfg.model_by_track_record,
            candidate_models: cfg.candidate_models.clone(),
            horizon_days: cfg.horizon_days,
            stale_after_days: cfg.stale_after_days,
            history_days: cfg.history_days,
            products_dir,
            originator: cfg.originator.clone(),
        })
    }

    /// A runner of the night `request` asked for, on this runner's store and with its
    /// lease (the running process's, not a setting of the night).
    fn for_request(&self, request: &NightlyJobRequest) -> NightlyRunner {
        NightlyRunner {
            throw_away_store: self.throw_away_store,
            ..NightlyRunner::new(
                self.store.clone(),
                NightlyConfig {
                    horizon_days: request.horizon_days,
                    stale_after_days: request.stale_after_days,
                    history_days: request.history_days,
                    model: request.model,
                    model_by_track_record: request.model_by_track_record,
                    candidate_models: request.candidate_models.clone(),
                    products_dir: request.products_dir.clone(),
                    originator: request.originator.clone(),
                    lease_s: self.config.lease_s,
                },
            )
        }
    }

    async fn run_with_note(
        &self,
        for_date: NaiveDate,
        trigger: Trigger,
        scope: Scope<'_>,
        recovered_from: Option<String>,
        gone_owner: Option<&str>,
        work: &Work,
    ) -> Result<RunOutcome, JobError> {
        work.check()?;
        check_job_date(for_date, Utc::now().date_naive())?;
        let (force, only) = match scope {
            Scope::Active { force } => (force, None),
            Scope::One(name) => (true, Some(name)),
        };
        let gone_owner = match gone_owner {
            Some(o) => Some(o.to_string()),
            None => self.gone_owner(for_date).await?,
        };
        // Held from before the claim to the attempt's end, stored or not: while it is,
        // this process's row of the date is its running job, never recovery's.
        let mut running = self.store.hold_running(NIGHTLY, for_date);
        let request = self.request(only);
        let job = match self
            .store
            .claim_job(
                NIGHTLY,
                for_date,
                trigger.as_str(),
                force,
                &self.lease(),
                gone_owner.as_deref(),
                request.as_ref(),
            )
            .await?
        {
            Claim::Claimed(job) => job,
            refused => return Ok(RunOutcome::refused(refused)),
        };
        tracing::info!(job_id = job.id, %for_date, trigger = trigger.as_str(), attempt = job.attempts, "nightly job started");
        // This job alone can be cancelled by its row's id; a cancel or interrupt of
        // `work` (a runner job's, the scheduler's shutdown) still stops it.
        let work = &work.cancellable_alone();
        running.claimed(job.id, work.clone());
        let _heartbeat = Heartbeat::start(self.store.clone(), job.id, self.config.lease_s);
        let Some(end) = self
            .attempt(&job, for_date, only, recovered_from, work)
            .await
        else {
            // A shutdown: the row stays this process's, unfinished, and the next start's
            // recovery runs the date again at once (as after a crash).
            return Err(JobError::Cancelled(Cancelled));
        };
        // Every other end of the attempt is stored, a busy store waited out for a bounded
        // time; an end that still cannot be stored leaves the row running with no attempt
        // holding it once this returns, which this process's own recovery ends once its
        // lease has passed (`taken_up`), without a restart.
        let job = match self
            .finish_job(job.id, end.status, end.error.as_deref(), &end.summary)
            .await
        {
            Ok(job) => job,
            Err(e) => {
                tracing::error!(job_id = job.id, status = end.status.as_str(), error = %e, "nightly job: its end could not be stored; the server's recovery stores it once its lease has passed");
                running.end_not_stored(UnstoredEnd {
                    status: end.status,
                    error: end.error,
                    summary: end.summary,
                });
                return Err(e.into());
            }
        };
        if end.status == JobStatus::Cancelled {
            return Err(JobError::Cancelled(Cancelled));
        }
        if end.status == JobStatus::Succeeded && end.error.is_none() {
            tracing::info!(
                job_id = job.id,
                status = end.status.as_str(),
                "nightly job finished"
            );
        } else {
            tracing::warn!(
                job_id = job.id,
                status = end.status.as_str(),
                error = end.error.as_deref().unwrap_or("-"),
                "nightly job finished without succeeding for every satellite"
            );
        }
        Ok(RunOutcome::Ran(job))
    }

    /// The attempt of a claimed job: every satellite in scope, then the job's end (status,
    /// error and summary) for the caller to store; `None` when a shutdown interrupted it
    /// (its row is then left unfinished). Nothing here ends the attempt early without an
    /// end: a store that fails is a satellite's failure, or the job's.
    async fn attempt(
        &self,
        job: &Job,
        for_date: NaiveDate,
        only: Option<&str>,
        recovered_from: Option<String>,
        work: &Work,
    ) -> Option<AttemptEnd> {
        let stored = self.store.list_satellites().await;
        let active: Vec<String> = match &stored {
            Ok(v) => v
                .iter()
                .filter(|s| s.active)
                .map(|s| s.name.clone())
                .collect(),
            Err(_) => Vec::new(),
        };
        // The outcomes of the date's earlier attempt: a satellite still stored that this
        // attempt does not run (a run of one satellite, a cancel before it is reached)
        // keeps its outcome, as the runs that attempt stored for it are still the job's.
        let existing: Vec<&str> = match &stored {
            Ok(v) => v.iter().map(|s| s.name.as_str()).collect(),
            Err(_) => Vec::new(),
        };
        let earlier: Vec<serde_json::Value> = job
            .summary
            .as_ref()
            .and_then(|s| s.get("satellites"))
            .and_then(|v| v.as_array())
            .map(|v| {
                v.iter()
                    .filter(|o| {
                        o.get("satellite")
                            .and_then(|n| n.as_str())
                            .is_some_and(|n| existing.contains(&n))
                    })
                    .cloned()
                    .collect()
            })
            .unwrap_or_default();
        // An earlier outcome of a satellite no longer active is kept (its runs are still
        // the job's) but marked `inactive`: it no longer counts toward the night's status,
        // which is that of the satellites the night now runs.
        let with_earlier = |outcomes: &[SatelliteOutcome]| -> Vec<serde_json::Value> {
            let mut all: Vec<serde_json::Value> = earlier
                .iter()
                .filter(|o| {
                    let name = o.get("satellite").and_then(|n| n.as_str());
                    !outcomes.iter().any(|d| Some(d.satellite.as_str()) == name)
                })
                .cloned()
                .map(|mut o| {
                    let name = o.get("satellite").and_then(|n| n.as_str());
                    let inactive = !name.is_some_and(|n| active.iter().any(|a| a == n));
                    if let Some(fields) = o.as_object_mut() {
                        if inactive {
                            fields.insert(INACTIVE.into(), serde_json::Value::Bool(true));
                        } else {
                            fields.remove(INACTIVE);
                        }
                    }
                    o
                })
                .collect();
            all.extend(
                outcomes
                    .iter()
                    .map(|o| serde_json::to_value(o).unwrap_or_default()),
            );
            all
        };
        let satellites: Vec<Satellite> = match stored.map(|v| {
            v.into_iter()
                .filter(|s| match only {
                    Some(name) => s.name == name,
                    None => s.active,
                })
                .collect()
        }) {
            Ok(s) => s,
            Err(e) => {
                let reason = format!("listing satellites: {e}");
                let summary = serde_json::json!({ "for_date": for_date, "error": reason });
                return Some(AttemptEnd {
                    status: JobStatus::Failed,
                    error: Some(reason),
                    summary,
                });
            }
        };
        let mut outcomes = Vec::with_capacity(satellites.len());
        let n_satellites = satellites.len();
        for (k, sat) in satellites.iter().enumerate() {
            let part = work.part(k as f64 / n_satellites as f64, 1.0 / n_satellites as f64);
            let mut known = SatelliteKnown::default();
            let result = match work.check() {
                Ok(()) => match self
                    .run_satellite(job.id, sat, for_date, &mut known, &part)
                    .await
                {
                    // Deleted meanwhile: its rows went with it, and it is not a failure.
                    Err(SatelliteError::Store(StoreError::NotFound {
                        entity: "satellite",
                        key,
                    })) if key == sat.name => Err(SatelliteError::Deleted),
                    other => other,
                },
                Err(c) => Err(SatelliteError::Cancelled(c)),
            };
            if work.is_interrupted() {
                // A shutdown: the row stays this process's, unfinished, and the next
                // start's recovery runs the date again at once (as after a crash).
                tracing::warn!(
                    job_id = job.id,
                    satellite = %sat.name,
                    done = k,
                    "nightly job interrupted by a shutdown; it runs again at the next start"
                );
                return None;
            }
            if work.is_cancelled() {
                let reason = format!(
                    "cancelled during {} ({} of {n_satellites} satellites done)",
                    sat.name, k
                );
                tracing::warn!(job_id = job.id, %reason, "nightly job cancelled");
                let summary = serde_json::json!({
                    "for_date": for_date,
                    "model": self.config.model.as_str(),
                    "satellites": with_earlier(&outcomes),
                    "error": reason,
                    "recovered_from": recovered_from,
                });
                return Some(AttemptEnd {
                    status: JobStatus::Cancelled,
                    error: Some(reason),
                    summary,
                });
            }
            let outcome = match result {
                Ok(o) => {
                    // A satellite that failed past its runs (its products could not be
                    // written) ends with an outcome, not an error: its cause is logged too.
                    if o.status == "failed" {
                        tracing::warn!(job_id = job.id, satellite = %sat.name, error = o.error.as_deref().unwrap_or("failed"), "nightly job: satellite failed");
                    }
                    o
                }
                Err(e) => {
                    let deleted = matches!(e, SatelliteError::Deleted);
                    if deleted {
                        tracing::info!(job_id = job.id, satellite = %sat.name, "nightly job: satellite deleted while the job ran");
                    } else {
                        tracing::warn!(job_id = job.id, satellite = %sat.name, error = %e, "nightly job: satellite failed");
                    }
                    SatelliteOutcome {
                        latest_record: known.latest_record,
                        record_age_days: known.record_age_days,
                        model: known.model_choice.as_ref().map(|c| c.model),
                        model_choice: known.model_choice,
                        ..SatelliteOutcome::without_runs(
                            &sat.name,
                            if deleted { DELETED } else { "failed" },
                            e.to_string(),
                        )
                    }
                }
            };
            outcomes.push(outcome);
            // As the background heartbeat: a store too busy to extend the lease now does
            // not stop the job (the lease is extended at the next beat, and the job's end
            // is stored however long that takes).
            if let Err(e) = self.store.heartbeat_job(job.id, self.config.lease_s).await {
                tracing::warn!(job_id = job.id, satellite = %sat.name, error = %e, "nightly job: heartbeat failed; the job goes on");
            }
        }
        let all = with_earlier(&outcomes);
        // The outcomes the night's status counts: not those kept of satellites no longer
        // active.
        let counts: Vec<&serde_json::Value> = all
            .iter()
            .filter(|o| o.get(INACTIVE).and_then(|v| v.as_bool()) != Some(true))
            .collect();
        let name_of = |o: &serde_json::Value| {
            o.get("satellite")
                .and_then(|n| n.as_str())
                .unwrap_or_default()
                .to_owned()
        };
        let with_status = |status: &str| -> Vec<String> {
            counts
                .iter()
                .filter(|o| o.get("status").and_then(|s| s.as_str()) == Some(status))
                .map(|o| {
                    format!(
                        "{}: {}",
                        name_of(o),
                        o.get("error").and_then(|e| e.as_str()).unwrap_or(status)
                    )
                })
                .collect()
        };
        let failed = with_status("failed");
        let stale = with_status(STALE);
        let not_run: Vec<&String> = active
            .iter()
            .filter(|n| !all.iter().any(|o| name_of(o) == **n))
            .collect();
        // A satellite deleted while the job ran is neither a success nor a failure.
        let deleted = counts
            .iter()
            .filter(|o| o.get("status").and_then(|s| s.as_str()) == Some(DELETED))
            .count();
        let counted = counts.len() - deleted;
        let succeeded = counted - failed.len() - stale.len();
        // A job whose every satellite failed or is stale gave the operators no current
        // forecast.
        let status = if (counted > 0 && succeeded == 0) || !not_run.is_empty() {
            JobStatus::Failed
        } else {
            JobStatus::Succeeded
        };
        let mut problems = Vec::new();
        if !failed.is_empty() {
            problems.push(format!(
                "{} of {} satellites failed: {}",
                failed.len(),
                counted,
                failed.join("; ")
            ));
        }
        if !stale.is_empty() {
            problems.push(format!(
                "{} of {} satellites stale: {}",
                stale.len(),
                counted,
                stale.join("; ")
            ));
        }
        if !not_run.is_empty() {
            problems.push(format!(
                "not run for this date yet: {} (a job without a satellite runs them)",
                not_run
                    .iter()
                    .map(|n| n.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        let error = (!problems.is_empty()).then(|| problems.join("; "));
        let summary = serde_json::json!({
            "for_date": for_date,
            "model": self.config.model.as_str(),
            "satellites": all,
            "succeeded": succeeded,
            "failed": failed.len(),
            "stale": stale.len(),
            "deleted": deleted,
            "not_run": not_run,
            "recovered_from": recovered_from,
        });
        if status == JobStatus::Succeeded && error.is_none() {
            tracing::info!(
                job_id = job.id,
                status = status.as_str(),
                "nightly job done; storing its end"
            );
        } else {
            tracing::warn!(
                job_id = job.id,
                status = status.as_str(),
                failed = failed.len(),
                stale = stale.len(),
                error = error.as_deref().unwrap_or("-"),
                "nightly job done with problems; storing its end"
            );
        }
        Some(AttemptEnd {
            status,
            error,
            summary,
        })
    }

    /// Stores a job's end, waiting out a busy store a few times
    /// ([`crate::store::sqlite_error::retry_when_busy`]): an end that is not stored
    /// leaves the row running under this live process until the next start's recovery.
    async fn finish_job(
        &self,
        id: i64,
        status: JobStatus,
        error: Option<&str>,
        summary: &serde_json::Value,
    ) -> Result<Job, StoreError> {
        crate::store::sqlite_error::retry_when_busy("a nightly job's end", || {
            self.store.finish_job(id, status, error, summary)
        })
        .await
    }

    /// Whether a job row is abandoned ([`instance::abandoned`]): what
    /// [`NightlyRunner::recover_abandoned`] would take up.
    pub async fn any_abandoned(&self) -> Result<bool, StoreError> {
        Ok(self
            .store
            .unfinished_jobs()
            .await?
            .iter()
            .any(|u| taken_up(&self.store, u).is_some()))
    }

    /// Finds jobs interrupted by a crash and re-runs them (see the module docs); what a
    /// start does. Returns the resulting job rows; `work` gets the re-runs' progress and
    /// cancels them.
    pub async fn recover_interrupted(&self, work: &Work) -> Result<Vec<Job>, JobError> {
        self.recover(work, true).await
    }

    /// [`NightlyRunner::recover_interrupted`] while this process runs jobs of its own (the
    /// server's periodic recovery): a row of this process's is left while an attempt of it
    /// runs the job (a lease of its own that passed then only means its heartbeat met a
    /// busy store), and taken up once its lease has passed when none does — an attempt
    /// whose end could not be stored, ended here without a restart.
    pub async fn recover_abandoned(&self, work: &Work) -> Result<Vec<Job>, JobError> {
        self.recover(work, false).await
    }

    async fn recover(&self, work: &Work, at_start_up: bool) -> Result<Vec<Job>, JobError> {
        let mut out = Vec::new();
        for unfinished in self.store.unfinished_jobs().await? {
            let abandoned = taken_up(&self.store, &unfinished);
            let job = unfinished.job;
            let why = match abandoned {
                None => continue,
                Some(instance::Abandoned::OwnerGone) => format!(
                    "its process {} no longer exists",
                    job.owner.as_deref().unwrap_or("?")
                ),
                Some(instance::Abandoned::LeaseExpired) => format!(
                    "its lease expired at {}",
                    job.lease_until.as_deref().unwrap_or("(none)")
                ),
            };
            let reason = if !at_start_up && job.owner.as_deref() == Some(instance::current()) {
                // This server's own attempt, over without its end stored (a store busy
                // past every retry of the final write).
                format!(
                    "interrupted: attempt {} ended in this server without its end stored ({why}; last heartbeat {}); found by the server's recovery",
                    job.attempts,
                    job.heartbeat_at.as_deref().unwrap_or("never")
                )
            } else {
                format!(
                    "interrupted: the process stopped while attempt {} was {} ({why}; last heartbeat {}); found {}",
                    job.attempts,
                    job.status.as_str(),
                    job.heartbeat_at.as_deref().unwrap_or("never"),
                    if at_start_up {
                        "at start-up"
                    } else {
                        "by the server's recovery"
                    }
                )
            };
            if job.owner.as_deref() == Some(instance::current())
                && let Some(end) = self.store.unstored_end(job.id)
            {
                // The end this process's attempt reached and the store refused: stored as
                // it was reached (a cancelled night stays cancelled, a computed one is not
                // computed again).
                let stored = self
                    .finish_job(job.id, end.status, end.error.as_deref(), &end.summary)
                    .await?;
                self.store.forget_unstored_end(job.id);
                tracing::warn!(job_id = job.id, for_date = %job.for_date, status = end.status.as_str(), "nightly job: the end its attempt could not store is stored by the recovery");
                out.push(stored);
                continue;
            }
            tracing::warn!(job_id = job.id, for_date = %job.for_date, %reason, "recovering an interrupted job");
            let failed = self.store.fail_job(job.id, &reason).await?;
            if job.attempts >= MAX_ATTEMPTS {
                let reason = format!("{reason}; not re-run after {} attempts", job.attempts);
                out.push(self.store.fail_job(failed.id, &reason).await?);
                continue;
            }
            // The night the interrupted attempt was asked for, as its claim stored it; a row
            // claimed before requests were stored runs with this process's settings.
            let (runner, scope, settings) = match &job.request {
                Some(request) => (
                    self.for_request(request),
                    match &request.satellite {
                        Some(name) => Scope::One(name.as_str()),
                        None => Scope::Active { force: true },
                    },
                    format!(
                        "re-run with the night's stored settings: {}",
                        describe_request(request)
                    ),
                ),
                None => (
                    self.clone(),
                    Scope::Active { force: true },
                    "its settings were not stored (claimed before they were): re-run with this process's settings for every active satellite".to_owned(),
                ),
            };
            tracing::warn!(job_id = job.id, for_date = %job.for_date, %settings, "re-running an interrupted job");
            let rerun = runner
                .run_with_note(
                    job.for_date,
                    Trigger::Recovery,
                    scope,
                    Some(format!("{reason}; {settings}")),
                    None,
                    work,
                )
                .await?;
            out.push(rerun.job().clone());
        }
        Ok(out)
    }

    /// One satellite's part of a job: its inputs, both runs, then what is stored and
    /// written from them. `known` gets what is learnt on the way (the latest record, the
    /// model chosen), which a failed part's outcome still reports.
    async fn run_satellite(
        &self,
        job_id: i64,
        sat: &Satellite,
        for_date: NaiveDate,
        known: &mut SatelliteKnown,
        work: &Work,
    ) -> Result<SatelliteOutcome, SatelliteError> {
        work.report(0.0, &format!("{}: reading records", sat.name));
        let mut inputs = self.inputs(sat, for_date).await?;
        work.check()?;
        let currency = inputs.currency;
        known.latest_record = Some(inputs.latest);
        known.record_age_days = Some(currency.record_age_days);
        if currency.stale {
            // Nothing new can be computed from records this old, and nothing computed
            // from them is a current product: the night computes no runs and stores no
            // runs or products (its other alerts, products and `latest.*` stay as the last
            // current night left them); only the days without a record are brought up to
            // date, as the `missing_record` alert that says why.
            let reason = format!(
                "the latest record ({}) is {} days before the job's date (stale after {} days): no runs or products were computed for it",
                inputs.latest, currency.record_age_days, self.config.stale_after_days
            );
            tracing::warn!(satellite = %sat.name, %for_date, %reason, "nightly job: satellite stale");
            let missing: Vec<AlertCandidate> = data_alerts(sat, &inputs.window, &[], for_date)
                .into_iter()
                .filter(|a| a.kind == AlertKind::MissingRecord)
                .collect();
            // A later night, stale or not, that wrote its alerts makes this one a replay
            // (the store's rule, in its transaction: `NightlyOutputs::stale`).
            let outputs = NightlyOutputs {
                job_id,
                for_date,
                satellite: &sat.name,
                satellite_row: inputs.satellite_row,
                runs: &[],
                forecast_points: &[],
                scores: &[],
                scored_targets: None,
                alerts: &missing,
                evaluated_alerts: &[AlertKind::MissingRecord],
                data_window_start: inputs.from,
                products: &[],
                stale: true,
            };
            let stored =
                crate::store::sqlite_error::retry_when_busy("a stale satellite's alerts", || {
                    self.store.store_nightly_outputs(&outputs)
                })
                .await?;
            work.set_fraction(1.0);
            return Ok(SatelliteOutcome {
                latest_record: Some(inputs.latest),
                record_age_days: Some(currency.record_age_days),
                alerts: stored.alerts,
                ..SatelliteOutcome::without_runs(&sat.name, STALE, reason)
            });
        }
        let mut choice = if self.config.model_by_track_record {
            let records = self
                .store
                .model_track_records(&sat.name, inputs.latest)
                .await?;
            let latest = self
                .store
                .nightly_model_before(&sat.name, for_date)
                .await?
                .and_then(|m| m.parse::<ModelKind>().ok());
            model_choice::by_track_record(self.config.model, latest, &records)
        } else {
            model_choice::explicit(self.config.model)
        };
        tracing::info!(satellite = %sat.name, model = %choice.model, reason = %choice.reason, "nightly model");
        known.model_choice = Some(choice.clone());
        let mut kind = choice.model;
        // The space weather the chosen model needs, from the window's start to the horizon.
        self.fill_space_weather(&mut inputs, kind);
        work.report(0.02, &format!("{}: computing runs", sat.name));
        // The night's runs, then the candidate models' forecasts.
        let (runs_part, candidates_part) = if self.config.candidate_models.is_empty() {
            (work.part(0.02, 0.9), work.part(0.92, 0.0))
        } else {
            (work.part(0.02, 0.6), work.part(0.62, 0.3))
        };
        let runs = match self.compute_runs(sat, &inputs, kind, &runs_part).await {
            Ok(runs) => runs,
            // A model chosen by track record that fails on the night is replaced by the
            // default, so that the satellite still gets its forecast; the choice says so.
            Err(e) if e.is_model_failure() && choice.falls_back_to(self.config.model) => {
                tracing::warn!(satellite = %sat.name, model = %kind, default = %self.config.model, error = %e, "nightly model failed: the default is used");
                choice = choice.fell_back(self.config.model, e.to_string());
                known.model_choice = Some(choice.clone());
                kind = choice.model;
                self.fill_space_weather(&mut inputs, kind);
                work.report(0.02, &format!("{}: computing runs with {kind}", sat.name));
                self.compute_runs(sat, &inputs, kind, &runs_part).await?
            }
            Err(e) => return Err(e),
        };
        work.check()?;
        // Deleted (or deleted and created again) while its runs were computed: the store
        // finds no satellite, or refuses a run for another row of the name
        // (`NewRun::satellite_row`), so nothing of them is stored and the outcome is
        // `deleted` (see `run_with_note`).
        let daily = &runs[0].1;
        let forecast_rows: Vec<&PredictionRow> = daily
            .rows
            .iter()
            .filter(|r| r.date > inputs.latest)
            .collect();
        if forecast_rows.is_empty() {
            return Err(SatelliteError::NoForecast);
        }
        let (new_runs, mut points) = self.new_runs(job_id, sat, for_date, &inputs, &runs, kind);
        let night_points = points.len();
        let (candidate_points, candidates) = self
            .candidate_forecasts(sat, &inputs, &choice, &candidates_part)
            .await?;
        points.extend(candidate_points);
        work.check()?;
        work.report(0.92, &format!("{}: storing runs and products", sat.name));
        let (scores, scored_targets) = self.earlier_scores(sat, &inputs).await?;
        let alerts = alert_candidates(sat, for_date, &inputs, daily);
        let products = self.products(sat, for_date, inputs.latest, &forecast_rows, kind)?;
        // Everything of the satellite's attempt in one transaction: a failure (a busy
        // store past its retries, the satellite deleted) leaves nothing half-written.
        let outputs = NightlyOutputs {
            job_id,
            for_date,
            satellite: &sat.name,
            satellite_row: inputs.satellite_row,
            runs: &new_runs,
            forecast_points: &points,
            scores: &scores,
            scored_targets: Some(scored_targets),
            alerts: &alerts,
            evaluated_alerts: &evaluated_alerts(daily),
            data_window_start: inputs.from,
            products: &products,
            stale: false,
        };
        let stored =
            crate::store::sqlite_error::retry_when_busy("a satellite's nightly outputs", || {
                self.store.store_nightly_outputs(&outputs)
            })
            .await?;
        let run_ids = new_runs
            .iter()
            .map(|r| r.mode.stored_name().to_owned())
            .zip(stored.run_ids)
            .collect();
        // Only a stored night's files are written. A write that fails leaves the night
        // stored (its runs, alerts and products are the store's) and the satellite's part
        // failed, saying so: the operators' files are not that night's.
        let (status, error, files) = match &self.config.products_dir {
            Some(dir) => match self.write_products(dir, sat, for_date, &products).await {
                Ok(paths) => ("succeeded", None, paths),
                Err(e) => {
                    let reason =
                        format!("its night is stored, but its product files were not written: {e}");
                    ("failed", Some(reason), Vec::new())
                }
            },
            None => (
                "succeeded",
                None,
                products.iter().map(|p| p.file_name.clone()).collect(),
            ),
        };
        work.set_fraction(1.0);
        Ok(SatelliteOutcome {
            satellite: sat.name.clone(),
            status,
            error,
            latest_record: Some(inputs.latest),
            record_age_days: Some(currency.record_age_days),
            forecast_days: Some(currency.forecast_days),
            from: Some(inputs.from),
            run_ids,
            forecast_points: night_points,
            candidates,
            new_scores: stored.new_scores,
            withdrawn_scores: stored.withdrawn_scores,
            alerts: stored.alerts,
            products: files,
            model: Some(kind),
            model_choice: Some(choice),
        })
    }

    /// The records up to the job's date, the recent window and the space weather.
    async fn inputs(
        &self,
        sat: &Satellite,
        for_date: NaiveDate,
    ) -> Result<SatelliteInputs, SatelliteError> {
        // The satellite's row as the job found it: a satellite deleted and created again
        // under the same name while its runs are computed is another row.
        let satellite_row = self.store.satellite_row_id(&sat.name).await?;
        let crate::store::RunRecords {
            records,
            element_sets,
        } = self.store.run_records(&sat.name, Some(for_date)).await?;
        let latest = records
            .last()
            .map(|r| r.date)
            .ok_or(SatelliteError::NoRecords { as_of: for_date })?;
        let currency = record_currency(
            latest,
            for_date,
            self.config.horizon_days,
            self.config.stale_after_days,
        );
        let history_start = latest
            .checked_sub_days(Days::new(u64::from(self.config.history_days)))
            .unwrap_or(latest);
        let window: Vec<DailyRecord> = records
            .iter()
            .filter(|r| r.date >= history_start)
            .cloned()
            .collect();
        let from = window.first().map(|r| r.date).unwrap_or(latest);
        let weather = self.store.space_weather_periods().await?;
        Ok(SatelliteInputs {
            satellite_row,
            records,
            element_sets,
            weather_alerts: Vec::new(),
            window,
            weather,
            latest,
            currency,
            history_start,
            from,
        })
    }

    /// Fills the days from the window's start to the horizon that the stored space
    /// weather lacks when `kind` uses TD88 (each filled day is a `missing_space_weather`
    /// alert); the model of the night, not the configured default, decides.
    fn fill_space_weather(&self, inputs: &mut SatelliteInputs, kind: ModelKind) {
        if !kind.uses_space_weather() {
            return;
        }
        let (weather, alerts) = filled_space_weather(inputs);
        inputs.weather = weather;
        inputs.weather_alerts = alerts;
    }

    /// Both modes, computed before anything is written, on the blocking pool: a
    /// `combined` run refits its torque parameters for every predicted day (≈ 0.4 s per
    /// fit in release), which must not hold an async worker. The model is built once and
    /// gets every record up to the job's date: the runs cover the window from `from`, and
    /// the `combined` fits may use the records before it (always strictly before each
    /// predicted day).
    async fn compute_runs(
        &self,
        sat: &Satellite,
        inputs: &SatelliteInputs,
        kind: ModelKind,
        work: &Work,
    ) -> Result<Vec<(Mode, PredictionRun)>, SatelliteError> {
        let work = work.clone();
        let sat = sat.clone();
        let records = inputs.records.clone();
        let element_sets = inputs.element_sets.clone();
        let weather = inputs.weather.clone();
        let (from, latest) = (inputs.from, inputs.latest);
        let horizon_days = inputs.currency.forecast_days;
        let mut kept = match kind {
            ModelKind::Filter => {
                super::kept_passes::load(&self.store, &ModelContext::new(&sat)).await
            }
            _ => None,
        };
        let runs = tokio::task::spawn_blocking(move || {
            let context = night_context(&sat, &weather, &records, kept.as_mut());
            let model = crate::model::build(kind, &context)?;
            [Mode::DailyUpdate, Mode::NoUpdate]
                .into_iter()
                .enumerate()
                .map(|(k, mode)| {
                    let options = PredictOptions {
                        mode,
                        model: kind,
                        from: Some(from),
                        to: Some(latest),
                        horizon_days,
                        space_weather_override: None,
                    };
                    let part = work.part(0.5 * k as f64, 0.5);
                    predict::predict_with_model(&sat, &records, &options, model.as_ref(), &part)
                        .map(|mut run| {
                            run.metadata.record_element_sets(&element_sets);
                            (mode, run)
                        })
                        .map_err(|source| match source {
                            PredictError::Cancelled(c) => SatelliteError::Cancelled(c),
                            source => SatelliteError::Predict {
                                mode: mode.stored_name(),
                                source,
                            },
                        })
                })
                .collect::<Result<Vec<_>, SatelliteError>>()
                .map(|runs| (runs, kept, sat))
        })
        .await
        .map_err(|e| SatelliteError::Worker(e.to_string()))?;
        let (runs, kept, sat) = runs?;
        if let Some(k) = kept {
            k.save(&self.store, &sat).await;
        }
        Ok(runs)
    }

    /// The daily-update forecast from the latest record of every candidate model but the
    /// night's own ([`NightlyConfig::candidate_models`]), computed on the blocking pool as
    /// the night's runs are: their forecast days (with their predicted θ') for scoring, and
    /// what each model gave. A model that cannot be built, cannot predict the satellite or
    /// panics is noted (WARN) and left out, and a model chosen by track record that already
    /// failed on the night is not computed again (its error is noted); only a cancellation
    /// or a lost worker ends the satellite's part. A candidate that uses the space weather gets the
    /// stand-in for the days the table lacks, as the night's model would (the night's own
    /// `missing_space_weather` alerts stay its model's).
    async fn candidate_forecasts(
        &self,
        sat: &Satellite,
        inputs: &SatelliteInputs,
        choice: &ModelChoice,
        work: &Work,
    ) -> Result<(Vec<(ForecastPoint, f64)>, Vec<CandidateForecast>), SatelliteError> {
        let mut models: Vec<ModelKind> = Vec::new();
        let mut failed_before = Vec::new();
        for &m in &self.config.candidate_models {
            if m == choice.model || models.contains(&m) {
                continue;
            }
            match &choice.failed {
                Some(f) if f.model == m => failed_before.push(CandidateForecast {
                    model: m,
                    forecast_days: 0,
                    error: Some(f.error.clone()),
                }),
                _ => models.push(m),
            }
        }
        if models.is_empty() {
            return Ok((Vec::new(), failed_before));
        }
        let mut kept = if models.contains(&ModelKind::Filter) {
            super::kept_passes::load(&self.store, &ModelContext::new(sat)).await
        } else {
            None
        };
        let weather = if models.iter().any(|m| m.uses_space_weather()) {
            filled_space_weather(inputs).0
        } else {
            inputs.weather.clone()
        };
        let work = work.clone();
        let sat = sat.clone();
        let records = inputs.records.clone();
        let latest = inputs.latest;
        let horizon_days = inputs.currency.forecast_days;
        let done = tokio::task::spawn_blocking(move || {
            let context = night_context(&sat, &weather, &records, kept.as_mut());
            let n = models.len() as f64;
            let mut points = Vec::new();
            let mut given = Vec::with_capacity(models.len());
            for (i, kind) in models.into_iter().enumerate() {
                let part = work.part(i as f64 / n, 1.0 / n);
                part.report(0.0, &format!("{}: candidate model {kind}", sat.name));
                let options = PredictOptions {
                    mode: Mode::DailyUpdate,
                    model: kind,
                    from: Some(latest),
                    to: Some(latest),
                    horizon_days,
                    space_weather_override: None,
                };
                // A candidate's panic is its own failure, not the night's. Inside: a
                // cancellation (Err) or the forecast or its error (Ok).
                let computed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(
                    || -> Result<Result<Vec<PredictionRow>, String>, Cancelled> {
                        let model = match crate::model::build(kind, &context) {
                            Ok(model) => model,
                            Err(ModelError::Cancelled(c)) => return Err(c),
                            Err(e) => return Ok(Err(e.to_string())),
                        };
                        match predict::predict_with_model(
                            &sat,
                            &records,
                            &options,
                            model.as_ref(),
                            &part,
                        ) {
                            Ok(run) => Ok(Ok(run.rows)),
                            Err(PredictError::Cancelled(c)) => Err(c),
                            Err(e) => Ok(Err(e.to_string())),
                        }
                    },
                ));
                let forecast = match computed {
                    Ok(Ok(forecast)) => forecast,
                    Ok(Err(c)) => return Err(SatelliteError::Cancelled(c)),
                    Err(panic) => Err(format!(
                        "the model stopped with an internal error: {}",
                        panic
                            .downcast_ref::<&str>()
                            .map(|s| (*s).to_owned())
                            .or_else(|| panic.downcast_ref::<String>().cloned())
                            .unwrap_or_default()
                    )),
                };
                match forecast {
                    Ok(rows) => {
                        let before = points.len();
                        points.extend(rows.iter().filter(|r| r.date > latest).map(|r| {
                            (
                                ForecastPoint {
                                    model: kind.as_str().to_owned(),
                                    mode: Mode::DailyUpdate.stored_name().to_owned(),
                                    base_date: latest,
                                    target_date: r.date,
                                    alpha_deg: r.alpha_deg,
                                    delta_deg: r.delta_deg,
                                    w_rpm: r.w_rpm,
                                },
                                r.sun_aspect_deg,
                            )
                        }));
                        given.push(CandidateForecast {
                            model: kind,
                            forecast_days: points.len() - before,
                            error: None,
                        });
                    }
                    Err(error) => {
                        tracing::warn!(satellite = %sat.name, model = %kind, %error, "nightly candidate model failed: its forecast is not kept");
                        given.push(CandidateForecast {
                            model: kind,
                            forecast_days: 0,
                            error: Some(error),
                        });
                    }
                }
                part.set_fraction(1.0);
            }
            Ok::<_, SatelliteError>((points, given, kept, sat))
        })
        .await
        .map_err(|e| SatelliteError::Worker(e.to_string()))?;
        let (points, mut given, kept, sat) = done?;
        if let Some(k) = kept {
            k.save(&self.store, &sat).await;
        }
        given.extend(failed_before);
        Ok((points, given))
    }

    /// The runs to store for the satellite, by mode, and their forecast days (with their
    /// predicted θ') kept for later scoring.
    fn new_runs(
        &self,
        job_id: i64,
        sat: &Satellite,
        for_date: NaiveDate,
        inputs: &SatelliteInputs,
        runs: &[(Mode, PredictionRun)],
        kind: ModelKind,
    ) -> (Vec<NewRun>, Vec<(ForecastPoint, f64)>) {
        let (from, latest) = (inputs.from, inputs.latest);
        let mut new_runs = Vec::with_capacity(runs.len());
        let mut points: Vec<(ForecastPoint, f64)> = Vec::new();
        for (mode, run) in runs {
            // What a forecast day is predicted from: the latest record (daily-update), or
            // the start of the last arc (no-update), so that a score's lead is the days
            // the prediction ran without a record.
            let base_date = match mode {
                Mode::NoUpdate => {
                    predict::no_update_arc_start(&inputs.window).map_or(latest, |r| r.date)
                }
                _ => latest,
            };
            new_runs.push(NewRun {
                satellite: sat.name.clone(),
                satellite_row: Some(inputs.satellite_row),
                mode: *mode,
                model: kind.as_str().to_owned(),
                parameters: serde_json::json!({
                    "job_id": job_id,
                    "job": NIGHTLY,
                    "for_date": for_date,
                    "mode": mode.stored_name(),
                    "model": kind.as_str(),
                    "from": from,
                    "to": latest,
                    "horizon_days": inputs.currency.forecast_days,
                    "record_age_days": inputs.currency.record_age_days,
                    "records_used": inputs.window.len(),
                }),
                from_date: Some(from),
                to_date: Some(latest),
                horizon_days: inputs.currency.forecast_days,
                summary: serde_json::to_value(&run.summary).unwrap_or_default(),
                metadata: serde_json::to_value(&run.metadata).unwrap_or_default(),
                rows: run.rows.clone(),
                work_job_id: None,
            });
            points.extend(run.rows.iter().filter(|r| r.date > latest).map(|r| {
                (
                    ForecastPoint {
                        model: kind.as_str().to_owned(),
                        mode: mode.stored_name().to_owned(),
                        base_date,
                        target_date: r.date,
                        alpha_deg: r.alpha_deg,
                        delta_deg: r.delta_deg,
                        w_rpm: r.w_rpm,
                    },
                    r.sun_aspect_deg,
                )
            }));
        }
        (new_runs, points)
    }

    /// Scores of the earlier forecasts whose targets (up to the latest record) now have
    /// records, and the span of targets they cover: every stored forecast day with a
    /// target in it was scored again against the records as they are now, so a stored
    /// score there that is not among them no longer holds (its record deleted, or marked
    /// as following a manoeuvre since).
    async fn earlier_scores(
        &self,
        sat: &Satellite,
        inputs: &SatelliteInputs,
    ) -> Result<(Vec<ForecastScore>, (NaiveDate, NaiveDate)), SatelliteError> {
        let score_from = inputs
            .history_start
            .checked_sub_days(Days::new(u64::from(self.config.horizon_days)))
            .unwrap_or(inputs.history_start);
        let earlier = self
            .store
            .forecast_points(&sat.name, score_from, inputs.latest)
            .await?;
        Ok((
            score_forecasts(&earlier, &inputs.records),
            (score_from, inputs.latest),
        ))
    }

    /// The forecast products (CCSDS AEM, CSV and, when every forecast day carries an axis
    /// covariance, the CCSDS ACM), computed only: the store keeps them with the job's other
    /// outputs, and [`NightlyRunner::write_products`] writes their files once those are
    /// stored (when a products directory is configured).
    fn products(
        &self,
        sat: &Satellite,
        for_date: NaiveDate,
        latest: NaiveDate,
        forecast_rows: &[&PredictionRow],
        kind: ModelKind,
    ) -> Result<Vec<NewProduct>, SatelliteError> {
        let cfg = &self.config;
        let samples: Vec<ForecastSample> = forecast_rows
            .iter()
            .map(|r| ForecastSample {
                date: r.date,
                lead_days: (r.date - latest).num_days(),
                alpha_deg: r.alpha_deg,
                delta_deg: r.delta_deg,
                w_rpm: r.w_rpm,
                sun_aspect_deg: r.sun_aspect_deg,
                sun_aspect_out_of_band: r.sun_aspect_out_of_band,
                uncertainty: sample_uncertainty(r),
            })
            .collect();
        let creation_date = Utc::now().naive_utc();
        let meta = ProductMeta {
            object_name: sat.name.clone(),
            object_id: sat
                .norad_id
                .map(|n| n.to_string())
                .unwrap_or_else(|| sat.name.clone()),
            international_designator: sat.international_designator.clone(),
            originator: cfg.originator.clone(),
            creation_date,
            message_id: Some(format!(
                "{}-{}-{}-{}",
                sat.name,
                for_date,
                NIGHTLY,
                creation_date.format("%Y%m%dT%H%M%S%3fZ")
            )),
            comments: vec![format!(
                "spinaxis nightly forecast for {for_date}: mode daily-update, model {}, from the record of {latest}, {} day(s)",
                kind.as_str(),
                samples.len()
            )],
        };
        let mut texts = vec![
            ("aem", write_aem(&meta, &samples)?),
            ("csv", write_csv(&meta, &samples)?),
        ];
        let covariances: Option<Vec<CovarianceSample>> = forecast_rows
            .iter()
            .map(|r| {
                Some(CovarianceSample {
                    date: r.date,
                    axis_cov_rad2: r.axis_cov_rad2()?,
                })
            })
            .collect();
        if let Some(cov) = covariances {
            texts.push(("acm", write_acm(&meta, &cov)?));
        }
        let mut products = Vec::with_capacity(texts.len());
        for (format, content) in texts {
            let file_name = dated_file_name(&sat.name, for_date, format);
            // where it will be written once the night is stored (the name checked now),
            // absolute: a satellite's deletion in another process removes it there
            let path = match &cfg.products_dir {
                Some(dir) => Some(
                    product_path(
                        &std::path::absolute(dir).unwrap_or_else(|_| dir.clone()),
                        &sat.name,
                        &file_name,
                    )?
                    .display()
                    .to_string(),
                ),
                None => None,
            };
            products.push(NewProduct {
                for_date,
                format: format.to_owned(),
                file_name,
                path,
                content,
            });
        }
        Ok(products)
    }

    /// Writes a stored night's product files into `dir` (after its outputs committed, so
    /// that the folder never shows a night the store does not hold): the dated files, and
    /// the `latest.*` set only when no later night's outputs are stored for the satellite
    /// (an earlier night run again leaves the newest in place; the rule that also leaves an
    /// earlier night's alerts alone). That is decided from the store (and, for a throw-away
    /// store, from the folder's dated files: a later night's there keep its `latest.*`) under the satellite
    /// folder's lock, just before writing, so that two nights written at once cannot leave
    /// the earlier one's `latest.*`. A night's files are one set: a night without an ACM
    /// removes the dated ACM of its date (an earlier run of that night by another model
    /// wrote it) and, when newest, `latest.acm`, before it writes the others (a failed
    /// removal fails the write like a failed write). Returns the dated paths.
    async fn write_products(
        &self,
        dir: &std::path::Path,
        sat: &Satellite,
        for_date: NaiveDate,
        products: &[NewProduct],
    ) -> Result<Vec<String>, SatelliteError> {
        let worker = |e: tokio::task::JoinError| SatelliteError::Worker(e.to_string());
        // A night run on a throw-away database (`spinaxis nightly --records`) has no
        // other night stored: a later night's dated files in the folder keep its
        // `latest.*`.
        let throw_away = self.throw_away_store;
        let (folder, later_written) = {
            let (dir, name) = (dir.to_path_buf(), sat.name.clone());
            tokio::task::spawn_blocking(move || {
                let folder = lock_satellite_folder(&dir, &name)?;
                let later = throw_away && folder.later_night_written(for_date, &PRODUCT_FORMATS)?;
                Ok::<_, ProductFileError>((folder, later))
            })
            .await
            .map_err(worker)??
        };
        if later_written {
            tracing::warn!(satellite = %sat.name, %for_date, "a later night's products are in the folder: its latest.* files are kept");
        }
        let newest = !later_written && !self.store.later_night_stored(&sat.name, for_date).await?;
        let texts: Vec<(String, String, String)> = products
            .iter()
            .map(|p| (p.format.clone(), p.file_name.clone(), p.content.clone()))
            .collect();
        let written = tokio::task::spawn_blocking(move || {
            let texts: Vec<(&str, &str, &str)> = texts
                .iter()
                .map(|(f, n, t)| (f.as_str(), n.as_str(), t.as_str()))
                .collect();
            folder.write_night(for_date, &texts, newest, &PRODUCT_FORMATS)
        })
        .await
        .map_err(worker)??;
        Ok(written
            .into_iter()
            .map(|p| p.display().to_string())
            .collect())
    }
}

/// The constraint and data alerts of the satellite's daily run, with the days its model
/// needed space weather that the table lacks.
fn alert_candidates(
    sat: &Satellite,
    for_date: NaiveDate,
    inputs: &SatelliteInputs,
    daily: &PredictionRun,
) -> Vec<AlertCandidate> {
    // The record the run starts from has no row of its own; the band and the θ'
    // consistency rules judge it too (a window of one record has nothing else).
    let start = inputs
        .window
        .first()
        .filter(|r| daily.rows.first().is_none_or(|row| row.date > r.date))
        .map(start_record_view);
    let views: Vec<DayView> = start
        .into_iter()
        .chain(daily.rows.iter().map(day_view))
        .collect();
    let mut candidates = constraint_alerts(sat, &views);
    candidates.extend(prediction_error_alerts(sat, &views, inputs.from));
    candidates.extend(data_alerts(sat, &inputs.window, &views, for_date));
    candidates.extend(inputs.weather_alerts.iter().cloned());
    candidates
}

/// The kinds of alert a night's daily-update run lets it evaluate (an open alert of these
/// it no longer finds is resolved): all of them, but `sun_aspect_may_leave_band` only when
/// the run's forecast carries the probability of θ' outside the band. A night whose model
/// gives no uncertainty cannot tell whether that risk has gone, so it leaves such an alert
/// as the last night that could evaluate it.
fn evaluated_alerts(daily: &PredictionRun) -> Vec<AlertKind> {
    let has_probability = daily
        .rows
        .iter()
        .any(|r| r.is_forecast() && r.sun_aspect_out_of_band_probability.is_some());
    AlertKind::ALL
        .into_iter()
        .filter(|k| has_probability || *k != AlertKind::SunAspectMayLeaveBand)
        .collect()
}

/// What a night's models are built with: the satellite, the space weather and every
/// record up to the job's date (their orbital elements), with the `filter` passes kept in
/// the store restored first (blocking).
fn night_context<'a>(
    sat: &'a Satellite,
    weather: &'a [SpaceWeatherPeriod],
    records: &'a [DailyRecord],
    kept: Option<&mut super::kept_passes::KeptPasses>,
) -> ModelContext<'a> {
    if let Some(k) = kept {
        k.restore(sat);
    }
    ModelContext {
        space_weather: weather,
        orbit_records: records,
        ..ModelContext::new(sat)
    }
}

/// The stored space weather with the days from the window's start to the horizon that it
/// lacks filled by the stand-in, and a `missing_space_weather` alert for each such day.
fn filled_space_weather(
    inputs: &SatelliteInputs,
) -> (Vec<SpaceWeatherPeriod>, Vec<AlertCandidate>) {
    let end = inputs
        .latest
        .checked_add_days(Days::new(u64::from(inputs.currency.forecast_days)))
        .unwrap_or(inputs.latest);
    let days: Vec<NaiveDate> = inputs.from.iter_days().take_while(|d| *d <= end).collect();
    crate::rules::alerts::fill_space_weather(&inputs.weather, &days)
}

/// A night's request for people: "SCD1 only, model filter, candidate models trend,
/// horizon 14 days, stale after 30 days, history 30 days, products in /srv/products,
/// originator INPE".
fn describe_request(r: &NightlyJobRequest) -> String {
    let satellites = match &r.satellite {
        Some(name) => format!("{name} only"),
        None => "every active satellite".to_owned(),
    };
    let model = if r.model_by_track_record {
        format!("model by track record (default {})", r.model)
    } else {
        format!("model {}", r.model)
    };
    let candidates = if r.candidate_models.is_empty() {
        "no candidate models".to_owned()
    } else {
        let names: Vec<&str> = r.candidate_models.iter().map(|m| m.as_str()).collect();
        format!("candidate models {}", names.join(", "))
    };
    let products = match &r.products_dir {
        Some(dir) => format!("products in {}", dir.display()),
        None => "products in the database only".to_owned(),
    };
    format!(
        "{satellites}, {model}, {candidates}, horizon {} days, stale after {} days, history {} days, {products}, originator {}",
        r.horizon_days, r.stale_after_days, r.history_days, r.originator
    )
}

/// Why recovery takes up a row left queued or running ([`instance::abandoned`]), `None`
/// when it leaves it. A row of this process's that an attempt of it holds
/// ([`Store::is_running_here`]) is its running job and always left, whatever its lease
/// says (a lease that passed may only mean that its heartbeat met a busy store); one that
/// none holds is an attempt that ended without its end stored, taken up once its lease
/// has passed like any other.
fn taken_up(
    store: &Store,
    unfinished: &crate::store::jobs::UnfinishedJob,
) -> Option<instance::Abandoned> {
    let job = &unfinished.job;
    let owner = job.owner.as_deref();
    if owner == Some(instance::current()) && store.is_running_here(&job.kind, job.for_date) {
        return None;
    }
    instance::abandoned(owner, unfinished.lease_expired)
}

/// What one satellite's part of a job reads before computing.
struct SatelliteInputs {
    /// The satellite's row id as the inputs were read (the runs are stored into it only).
    satellite_row: i64,
    /// Every record up to the job's date.
    records: Vec<DailyRecord>,
    /// Which element set gave the elements of each record that had none.
    element_sets: Vec<crate::elements::ElementSetUse>,
    /// Days the model needs space weather for that the table lacks (with the stand-in).
    weather_alerts: Vec<crate::rules::alerts::AlertCandidate>,
    /// The records of the recent window (from `history_start`).
    window: Vec<DailyRecord>,
    /// The stored space weather.
    weather: Vec<SpaceWeatherPeriod>,
    /// The latest record's date.
    latest: NaiveDate,
    /// How current `latest` is for the job, and the forecast days the runs compute.
    currency: RecordCurrency,
    /// `latest` − `history_days`.
    history_start: NaiveDate,
    /// The window's first record date (the runs' `from`).
    from: NaiveDate,
}

/// A forecast row's uncertainty as the products write it, when its model gave one.
fn sample_uncertainty(r: &PredictionRow) -> Option<crate::products::SampleUncertainty> {
    Some(crate::products::SampleUncertainty {
        axis_cone_90_deg: r.axis_cone_90_deg?,
        w_sigma_rpm: r.w_sigma_rpm?,
        sun_aspect_sigma_deg: r.sun_aspect_sigma_deg?,
        sun_aspect_out_of_band_probability: r.sun_aspect_out_of_band_probability?,
    })
}

/// The alert rules' view of the record a run starts from: a recorded day with the
/// recorded axis's θ' and the record's consistency, and no prediction to compare it with.
fn start_record_view(r: &DailyRecord) -> DayView {
    let recorded = crate::predict::RecordSunAspect::of(r);
    DayView {
        date: r.date,
        sun_aspect_deg: recorded.axis_sun_aspect_deg,
        is_forecast: false,
        rec_sun_aspect_deg: r.sun_aspect_deg,
        rec_axis_sun_aspect_deg: Some(recorded.axis_sun_aspect_deg),
        record_sun_aspect_inconsistent: recorded.inconsistent,
        sun_aspect_sigma_deg: None,
        sun_aspect_out_of_band_probability: None,
        pointing_error_deg: None,
        d_w_rpm: None,
        manoeuvre: r.attitude_manoeuvre,
        pointing_error_exceeded: false,
        spin_rate_error_exceeded: false,
    }
}

/// The alert rules' view of an engine row.
fn day_view(r: &PredictionRow) -> DayView {
    DayView {
        date: r.date,
        sun_aspect_deg: r.sun_aspect_deg,
        is_forecast: r.is_forecast(),
        rec_sun_aspect_deg: r.rec_sun_aspect_deg,
        rec_axis_sun_aspect_deg: r.rec_axis_sun_aspect_deg,
        record_sun_aspect_inconsistent: r.record_sun_aspect_inconsistent,
        sun_aspect_sigma_deg: r.sun_aspect_sigma_deg,
        sun_aspect_out_of_band_probability: r.sun_aspect_out_of_band_probability,
        pointing_error_deg: r.pointing_error_deg,
        d_w_rpm: r.d_w_rpm,
        manoeuvre: r.manoeuvre,
        pointing_error_exceeded: r.pointing_error_exceeded,
        spin_rate_error_exceeded: r.spin_rate_error_exceeded,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d(s: &str) -> NaiveDate {
        s.parse().unwrap()
    }

    #[test]
    fn the_forecast_covers_the_jobs_date_and_the_horizon_after_it_however_late_the_records() {
        // the record of the day before: the horizon after it
        let current = record_currency(d("2002-03-12"), d("2002-03-13"), 7, 30);
        assert_eq!((current.record_age_days, current.forecast_days), (1, 7));
        assert!(!current.stale);
        // the record of the job's date itself: the horizon after it
        let same_day = record_currency(d("2002-03-13"), d("2002-03-13"), 7, 30);
        assert_eq!((same_day.record_age_days, same_day.forecast_days), (0, 7));
        // four days without a record before the job's date: four forecast days more,
        // so the forecast still ends on 2002-03-19
        let late = record_currency(d("2002-03-08"), d("2002-03-13"), 7, 30);
        assert_eq!((late.record_age_days, late.forecast_days), (5, 11));
        assert!(!late.stale);
        // at the limit: still current; one day past it: stale, with the plain horizon
        let at = record_currency(d("2002-02-11"), d("2002-03-13"), 7, 30);
        assert_eq!(
            (at.record_age_days, at.forecast_days, at.stale),
            (30, 36, false)
        );
        let past = record_currency(d("2002-02-10"), d("2002-03-13"), 7, 30);
        assert_eq!(
            (past.record_age_days, past.forecast_days, past.stale),
            (31, 7, true)
        );
    }

    #[test]
    fn a_job_may_be_for_any_night_up_to_tomorrow_and_no_later() {
        let today = d("2026-12-24");
        for ok in ["1993-09-02", "2026-12-24", "2026-12-25"] {
            assert!(check_job_date(d(ok), today).is_ok(), "{ok}");
        }
        match check_job_date(d("2026-12-26"), today) {
            Err(JobError::FutureDate { date, latest }) => {
                assert_eq!((date, latest), (d("2026-12-26"), d("2026-12-25")))
            }
            other => panic!("{other:?}"),
        }
    }
}
