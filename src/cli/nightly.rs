//! `spinaxis nightly [--date YYYY-MM-DD] [--db PATH] [--force] …`: runs the nightly job
//! once (for an external cron), after recovering any job a crash left running, and
//! prints the job as JSON. Exit status 0 when every active satellite succeeded, 1
//! otherwise (a failed satellite is named in the job's `error`), so cron reports it.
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
pub struct NightlyArgs {
    /// The job's date, YYYY-MM-DD within the accepted years (records up to this date are
    /// used); default today (UTC).
    #[arg(long, value_name = "DATE", value_parser = crate::domain::parse_date)]
    pub date: Option<NaiveDate>,
    /// SQLite database file (created and migrated if missing).
    #[arg(long, env = "SPINAXIS_DB", default_value = "spinaxis.db")]
    pub db: PathBuf,
    /// Run again even if the job for this date already succeeded (in place).
    #[arg(long)]
    pub force: bool,
    /// Do not load the bundled SCD1/SCD2 data into a new database.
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
    #[error("database {path}: {message}")]
    Open {
        /// The file.
        path: String,
        /// What failed.
        message: String,
    },
    /// The job could not run.
    #[error(transparent)]
    Job(#[from] JobError),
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
}

/// Runs the command (blocking; builds its own tokio runtime).
pub fn run(args: &NightlyArgs) -> Result<(), NightlyCliError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(NightlyCliError::Runtime)?;
    let label = "nightly job";
    let job = super::progress::run_with_progress(args.progress, label, |work| {
        runtime.block_on(run_async(args.clone(), work))
    })?;
    println!("{}", serde_json::to_string_pretty(&job).unwrap_or_default());
    match (job.status, &job.error) {
        (JobStatus::Succeeded, None) => Ok(()),
        (status, error) => Err(NightlyCliError::Failed {
            id: job.id,
            date: job.for_date,
            status: status.as_str(),
            error: error.clone().unwrap_or_else(|| "failed".into()),
        }),
    }
}

/// Opens the store, recovers interrupted jobs, runs the job under `work`; returns its row.
pub async fn run_async(
    args: NightlyArgs,
    work: &crate::work::Work,
) -> Result<crate::store::jobs::Job, NightlyCliError> {
    let settings = JobSettings::from_args(args.jobs)?;
    let open_err = |message: String| NightlyCliError::Open {
        path: args.db.display().to_string(),
        message,
    };
    let store = crate::store::Store::open_loading_bundled(&args.db, !args.no_bundled)
        .await
        .map_err(|e| open_err(e.to_string()))?;
    let runner = NightlyRunner::new(store.clone(), settings.config);
    runner.recover_interrupted(work).await?;
    let date = args.date.unwrap_or_else(|| Utc::now().date_naive());
    let outcome = runner.run(date, Trigger::Cli, args.force, work).await;
    store.close().await;
    match outcome? {
        RunOutcome::Ran(job) | RunOutcome::AlreadySucceeded(job) => Ok(job),
        RunOutcome::Busy(job) => Err(NightlyCliError::Busy {
            id: job.id,
            date: job.for_date,
        }),
    }
}
