//! `spinaxis nightly [--date YYYY-MM-DD] [--db PATH] [--force] …`: runs the nightly job
//! once (for an external cron), after recovering any job a crash left running, and
//! prints the job as JSON. Exit status 0 when every active satellite succeeded, 1
//! otherwise (a failed satellite is named in the job's `error`), so cron reports it;
//! 2 for a bad argument, 75 when the database stayed busy.
//!
//! Two more ways in:
//! - `--satellite NAME` (with `--db`): only that satellite of the store, in the date's
//!   job (see [`NightlyRunner::run_one`]): it always runs again, the other satellites'
//!   runs, alerts and products stay as they are; an unknown name is an error and
//!   touches nothing.
//! - `--records FILE.csv [--satellite-file FILE.json] [--satellite NAME]`: the job on a
//!   records CSV (the layout `POST …/records` imports) and the satellite's JSON (default:
//!   the bundled satellite `NAME`), with the bundled space weather (or
//!   `--space-weather FILE.csv`, the CelesTrak layout), in a throw-away
//!   database (a temporary file deleted at the end: nothing of any `--db` is read or
//!   written). The products go to `--products-dir`; it prints `{"job", "alerts"}` (the
//!   job and the satellite's open alerts, which are gone with the database). The date
//!   defaults to the day after the file's latest record, at most tomorrow.
//!
//! Example crontab line (02:00 UTC every night; `serve --no-scheduler` on the same db):
//!
//! ```text
//! 0 2 * * * cd /srv/spinaxis && ./spinaxis nightly --db spinaxis.db --products-dir products >> nightly.log 2>&1
//! ```

use std::path::PathBuf;

use chrono::{NaiveDate, Utc};
use clap::Args;

use crate::jobs::runner::{JobError, NightlyRunner, RunOutcome, Trigger};
use crate::jobs::settings::{JobArgs, JobSettings, JobSettingsError};
use crate::store::jobs::JobStatus;

/// Flags of `spinaxis nightly`.
#[derive(Debug, Clone, Args)]
#[command(group = clap::ArgGroup::new("records_satellite").args(["satellite", "satellite_file"]).multiple(true))]
pub struct NightlyArgs {
    /// The job's date, YYYY-MM-DD within the accepted years (records up to this date are
    /// used); default today (UTC).
    #[arg(long, value_name = "DATE", value_parser = parse_job_date)]
    pub date: Option<NaiveDate>,
    /// SQLite database file (created and migrated if missing); default spinaxis.db.
    /// Not with --records (that job runs in a throw-away database).
    #[arg(long, env = "SPINAXIS_DB", conflicts_with = "records")]
    pub db: Option<PathBuf>,
    /// Run only this satellite of the database (active or not), in the date's job: it
    /// runs again, the other satellites' runs, alerts and products stay as they are.
    /// With --records: the satellite's name (the bundled one's parameters unless
    /// --satellite-file).
    #[arg(long, value_name = "NAME")]
    pub satellite: Option<String>,
    /// Run the job on this records CSV (the layout the API imports: a header row,
    /// date,alpha_deg,delta_deg,w_rpm required; `#` starts a comment line), in a
    /// throw-away database deleted at the end; prints the job and its alerts. Default
    /// date: the day after the latest record, at most tomorrow.
    #[arg(long, value_name = "FILE.csv", requires = "records_satellite")]
    pub records: Option<PathBuf>,
    /// With --records: the satellite's parameters in the API's satellite JSON (default:
    /// the bundled satellite --satellite).
    #[arg(long, value_name = "FILE.json", requires = "records")]
    pub satellite_file: Option<PathBuf>,
    /// With --records: the space weather from this CSV (the CelesTrak `SW-All.csv` layout
    /// that `spinaxis space-weather import` takes) instead of the bundled table, which
    /// covers only the bundled records' years.
    #[arg(long, value_name = "FILE.csv", requires = "records")]
    pub space_weather: Option<PathBuf>,
    /// Run again even if the job for this date already succeeded (in place). Not with
    /// --satellite (that satellite's run is always made again) nor --records (a
    /// throw-away database has no earlier job).
    #[arg(long, conflicts_with_all = ["satellite", "records"])]
    pub force: bool,
    /// Do not load the bundled SCD1/SCD2 data into a new database (a database first
    /// opened so never gets it).
    #[arg(long, env = "SPINAXIS_NO_BUNDLED")]
    pub no_bundled: bool,
    /// The nightly settings shared with `serve`.
    #[command(flatten)]
    pub jobs: JobArgs,
    /// The progress bar on stderr.
    #[command(flatten)]
    pub progress: super::progress::ProgressArgs,
}

/// Why `spinaxis nightly` failed.
#[derive(Debug, thiserror::Error)]
pub enum NightlyCliError {
    /// A setting is invalid.
    #[error("invalid setting: {0}")]
    Settings(#[from] JobSettingsError),
    /// The database could not be opened or loaded.
    #[error("database {path}: {source}")]
    Open {
        /// The file.
        path: String,
        /// What failed.
        source: crate::store::OpenError,
    },
    /// The job could not run (shown as the job's error, which stays its source).
    #[error("{0}")]
    Job(#[from] JobError),
    /// The arguments cannot go together.
    #[error("{0}")]
    Usage(#[source] super::UsageError),
    /// The job ran but failed, or some satellites failed.
    #[error("nightly job {id} for {date}: {status}: {error}")]
    Failed {
        /// Job id.
        id: i64,
        /// Its date.
        date: NaiveDate,
        /// Its status.
        status: &'static str,
        /// The error text.
        error: String,
    },
    /// Another process is running the job for this date.
    #[error("nightly job {id} for {date} is running in another process")]
    Busy {
        /// Job id.
        id: i64,
        /// Its date.
        date: NaiveDate,
    },
    /// Starting the runtime failed.
    #[error("starting the runtime: {0}")]
    Runtime(std::io::Error),
    /// A `--records` or `--satellite-file` file could not be read or was refused (the
    /// error names the file, the row and the field).
    #[error(transparent)]
    Source(#[from] super::source::SourceError),
    /// The throw-away database of a `--records` job could not be made.
    #[error("temporary database: {0}")]
    Scratch(String),
}

/// The default database file.
const DEFAULT_DB: &str = "spinaxis.db";

/// What `spinaxis nightly --records` prints: the job and the satellite's open alerts.
#[derive(Debug, serde::Serialize)]
pub struct FileJob {
    /// The job's row.
    pub job: crate::store::jobs::Job,
    /// The satellite's open alerts after the job.
    pub alerts: Vec<crate::store::jobs::Alert>,
}

/// Runs the command (blocking; builds its own tokio runtime).
pub fn run(args: &NightlyArgs) -> Result<(), NightlyCliError> {
    // A satellite or space-weather file is the input of a night on a records file only:
    // with a database they would be ignored, and its night recorded as run.
    if args.records.is_none() {
        let given: Vec<&str> = [
            (args.satellite_file.is_some(), "--satellite-file"),
            (args.space_weather.is_some(), "--space-weather"),
        ]
        .iter()
        .filter_map(|(on, flag)| on.then_some(*flag))
        .collect();
        if !given.is_empty() {
            let verb = if given.len() == 1 { "goes" } else { "go" };
            return Err(NightlyCliError::Usage(super::UsageError(format!(
                "{} {verb} with --records FILE.csv only: a night of the database reads its satellites and space weather from it (spinaxis satellites update, spinaxis space-weather import)",
                given.join(" and ")
            ))));
        }
    }
    let runtime = super::runtime().map_err(NightlyCliError::Runtime)?;
    let label = "nightly job";
    let job = if args.records.is_some() {
        let out = super::progress::run_with_progress(args.progress, label, |work| {
            runtime.block_on(run_on_file(args.clone(), work))
        })?;
        outln!("{}", serde_json::to_string_pretty(&out).unwrap_or_default());
        out.job
    } else {
        let outcome = super::progress::run_with_progress(args.progress, label, |work| {
            runtime.block_on(run_async(args.clone(), work))
        })?;
        let (job, earlier) = match outcome {
            RunOutcome::Ran(job) => (job, None),
            RunOutcome::AlreadySucceeded(job) => (job, Some("succeeded")),
            RunOutcome::Cancelled(job) => (job, Some("was cancelled")),
            RunOutcome::Busy(job) => {
                return Err(NightlyCliError::Busy {
                    id: job.id,
                    date: job.for_date,
                });
            }
        };
        if let Some(what) = earlier {
            // The job printed is the date's earlier one: say so, or a re-run after a
            // corrected record would look like a new night.
            eprintln!(
                "nightly job {} for {} {what} earlier (ended {}); not run again: --force runs it again",
                job.id,
                job.for_date,
                job.finished_at.as_deref().unwrap_or("unknown")
            );
        }
        outln!("{}", serde_json::to_string_pretty(&job).unwrap_or_default());
        job
    };
    match (job.status, &job.error) {
        (JobStatus::Succeeded, None) => Ok(()),
        (status, error) => Err(NightlyCliError::Failed {
            id: job.id,
            date: job.for_date,
            // A job that succeeded with problems succeeded for some satellites only.
            status: match status {
                JobStatus::Succeeded => "succeeded in part",
                other => other.as_str(),
            },
            error: match status {
                JobStatus::Cancelled => format!(
                    "{}; it is not run again for this date without --force",
                    error.as_deref().unwrap_or("cancelled")
                ),
                _ => error.clone().unwrap_or_else(|| "failed".into()),
            },
        }),
    }
}

/// Opens the store, recovers interrupted jobs, runs the job under `work`; returns what
/// the run answered (the job ran, or the date's earlier job that it left as it was).
pub async fn run_async(
    args: NightlyArgs,
    work: &crate::work::Work,
) -> Result<RunOutcome, NightlyCliError> {
    let settings = JobSettings::from_args(args.jobs)?;
    settings.check_products_dir()?;
    // The job runs alone in this process: every core unless set.
    crate::model::set_compute_threads(settings.compute_threads_or(1));
    let db = args.db.clone().unwrap_or_else(|| PathBuf::from(DEFAULT_DB));
    let store = crate::store::Store::open_loading_bundled(&db, !args.no_bundled)
        .await
        .map_err(|source| NightlyCliError::Open {
            path: db.display().to_string(),
            source,
        })?;
    let runner = NightlyRunner::new(store.clone(), settings.config);
    let date = args.date.unwrap_or_else(|| Utc::now().date_naive());
    // Recovery writes only when a night was left running; another process's write lock
    // is waited out as at the open.
    let recovered = crate::store::sqlite_error::wait_out_busy(
        "recovering interrupted nightly jobs",
        crate::store::sqlite_error::START_BUSY_WAIT,
        || async {
            match runner.recover_interrupted(work).await {
                Err(JobError::Store(e)) => Err(e),
                other => Ok(other),
            }
        },
    )
    .await
    .unwrap_or_else(|e| Err(JobError::Store(e)));
    // The date's own night, when this start's recovery ran it again (a run stopped by a
    // crash or a kill): that is what this command did for the date.
    let recovered_date = match &recovered {
        Ok(jobs) => jobs.iter().find(|j| j.for_date == date).cloned(),
        Err(_) => None,
    };
    let outcome = match recovered {
        Err(e) => Err(e),
        Ok(_) => match &args.satellite {
            Some(name) => runner.run_one(date, name, Trigger::Cli, work).await,
            None => runner.run(date, Trigger::Cli, args.force, work).await,
        },
    };
    store.close().await;
    Ok(match (outcome?, recovered_date) {
        (RunOutcome::AlreadySucceeded(_), Some(job)) => {
            eprintln!(
                "nightly job {} for {} had been interrupted; this command's recovery ran it again (attempt {})",
                job.id, job.for_date, job.attempts
            );
            RunOutcome::Ran(job)
        }
        (outcome, _) => outcome,
    })
}

/// A directory of its own under the system's temporary directory,
/// `spinaxis-nightly-<pid>-<ns>`, removed (with the database and its journal files) when
/// dropped. While it lives, the run holds an exclusive lock on its `.lock` file
/// ([`std::fs::File::lock`]; the system drops it when the process ends, however it ends):
/// a run stopped before its drop (SIGTERM, SIGKILL, a cron timeout) leaves its directory,
/// and the next run removes every such directory whose lock it can take
/// ([`remove_unlocked_scratch`]) — never a live run's, of this host or of another
/// container sharing the directory.
struct ScratchDir {
    path: PathBuf,
    /// The locked `.lock` file (the lock lives as long as it is open).
    _lock: std::fs::File,
}

/// The name prefix of the scratch directories.
const SCRATCH_PREFIX: &str = "spinaxis-nightly-";

/// The lock file of a scratch directory.
const SCRATCH_LOCK: &str = ".lock";

impl ScratchDir {
    fn new() -> Result<Self, NightlyCliError> {
        let tmp = std::env::temp_dir();
        remove_unlocked_scratch(&tmp);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or_default();
        let path = tmp.join(format!("{SCRATCH_PREFIX}{}-{nanos}", std::process::id()));
        let scratch =
            |e: std::io::Error| NightlyCliError::Scratch(format!("{}: {e}", path.display()));
        std::fs::create_dir(&path).map_err(scratch)?;
        let lock = std::fs::File::create(path.join(SCRATCH_LOCK)).map_err(scratch)?;
        lock.lock().map_err(scratch)?;
        Ok(Self { path, _lock: lock })
    }

    fn path(&self) -> &std::path::Path {
        &self.path
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// Removes the scratch directories in `tmp` that no run holds: those whose `.lock` this
/// process can lock (their run ended without removing them). A directory without a lock
/// file (being created, or left by an earlier version) is left, and so is one that
/// cannot be removed (with a warning).
fn remove_unlocked_scratch(tmp: &std::path::Path) {
    let Ok(entries) = std::fs::read_dir(tmp) else {
        return;
    };
    for entry in entries.flatten() {
        let scratch_name = entry
            .file_name()
            .to_str()
            .is_some_and(|n| n.starts_with(SCRATCH_PREFIX));
        if !scratch_name || !entry.file_type().is_ok_and(|t| t.is_dir()) {
            continue;
        }
        let Ok(lock) = std::fs::File::open(entry.path().join(SCRATCH_LOCK)) else {
            continue;
        };
        if lock.try_lock().is_ok()
            && let Err(e) = std::fs::remove_dir_all(entry.path())
        {
            tracing::warn!(path = %entry.path().display(), error = %e, "could not remove a scratch directory left by a stopped nightly run");
        }
    }
}

/// Runs the job of `--records` (see the module docs) under `work`: loads the files, fills
/// a throw-away database with the satellite, its records and the space weather (bundled,
/// or `--space-weather`),
/// runs the satellite's job and returns it with the satellite's open alerts.
pub async fn run_on_file(
    args: NightlyArgs,
    work: &crate::work::Work,
) -> Result<FileJob, NightlyCliError> {
    use crate::store::{OnConflict, SpaceWeatherDay, Store};
    let settings = JobSettings::from_args(args.jobs)?;
    // The job runs alone in this process: every core unless set.
    crate::model::set_compute_threads(settings.compute_threads_or(1));
    let name = match (&args.satellite, &args.satellite_file) {
        (Some(name), _) => name.clone(),
        (None, Some(path)) => super::source::read_satellite_json(path)?.name,
        (None, None) => {
            return Err(super::source::SourceError::UnknownSatellite(String::new()).into());
        }
    };
    let data = super::source::DataArgs {
        db: None,
        records: args.records.clone(),
        satellite_file: args.satellite_file.clone(),
        space_weather: args.space_weather.clone(),
    }
    .load(&name, true)?;
    // After the files are read (a bad file leaves no products folder), before the night.
    settings.check_products_dir()?;
    // The day after the latest record (the records are in date order), at most
    // tomorrow: a record dated tomorrow (UTC), which the readers accept, leaves the night
    // for tomorrow.
    let date = match (args.date, data.records.last()) {
        (Some(d), _) => d,
        (None, Some(last)) => (last.date + chrono::Days::new(1)).min(
            crate::domain::latest_operational_date(Utc::now().date_naive()),
        ),
        (None, None) => Utc::now().date_naive(),
    };
    let scratch = ScratchDir::new()?;
    let scratch_err = |e: crate::store::StoreError| NightlyCliError::Scratch(e.to_string());
    let store = Store::open(&scratch.path().join("nightly.db"))
        .await
        .map_err(scratch_err)?;
    let result = async {
        let source = args
            .records
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        store
            .create_satellite(&data.satellite)
            .await
            .map_err(scratch_err)?;
        store
            .import_records(
                &data.satellite.name,
                &data.records,
                &source,
                OnConflict::Error,
            )
            .await
            .map_err(scratch_err)?;
        store
            .put_space_weather(
                &SpaceWeatherDay::each_day_of(&data.space_weather),
                "bundled",
            )
            .await
            .map_err(scratch_err)?;
        let runner = NightlyRunner::throw_away(store.clone(), settings.config);
        let job = match runner
            .run_one(date, &data.satellite.name, Trigger::Cli, work)
            .await?
        {
            RunOutcome::Ran(job)
            | RunOutcome::AlreadySucceeded(job)
            | RunOutcome::Cancelled(job) => job,
            RunOutcome::Busy(job) => {
                return Err(NightlyCliError::Busy {
                    id: job.id,
                    date: job.for_date,
                });
            }
        };
        let alerts = store
            .list_alerts(true, Some(&data.satellite.name))
            .await
            .map_err(scratch_err)?;
        Ok(FileJob { job, alerts })
    }
    .await;
    store.close().await;
    drop(scratch);
    result
}

/// `--date`: a date in the accepted years, no later than tomorrow (UTC).
fn parse_job_date(s: &str) -> Result<NaiveDate, String> {
    let date = crate::domain::parse_date(s).map_err(|e| e.to_string())?;
    crate::jobs::runner::check_job_date(date, Utc::now().date_naive())
        .map(|()| date)
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scratch directory that no run holds is removed; a live run's (its lock held), one
    /// without a lock file, one of another name and a file of the scratch name are left.
    #[test]
    fn scratch_directories_no_run_holds_are_removed() {
        let tmp = tempfile::tempdir().unwrap();
        let make = |name: &str, lock: bool| {
            let dir = tmp.path().join(name);
            std::fs::create_dir(&dir).unwrap();
            std::fs::write(dir.join("nightly.db-wal"), "w").unwrap();
            lock.then(|| std::fs::File::create(dir.join(SCRATCH_LOCK)).unwrap())
        };
        make(&format!("{SCRATCH_PREFIX}1-1"), true);
        let live = make(&format!("{SCRATCH_PREFIX}2-1"), true).unwrap();
        live.lock().unwrap();
        make(&format!("{SCRATCH_PREFIX}3-1"), false);
        make("spinaxis-other-1", true);
        std::fs::write(tmp.path().join(format!("{SCRATCH_PREFIX}4-1")), "f").unwrap();
        remove_unlocked_scratch(tmp.path());
        let mut left: Vec<String> = std::fs::read_dir(tmp.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        left.sort();
        assert_eq!(
            left,
            [
                format!("{SCRATCH_PREFIX}2-1"),
                format!("{SCRATCH_PREFIX}3-1"),
                format!("{SCRATCH_PREFIX}4-1"),
                "spinaxis-other-1".to_owned()
            ]
        );
        drop(live);
    }
}
