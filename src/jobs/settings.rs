//! Settings of the nightly jobs: flags shared by `spinaxis serve` (flattened into its
//! flags) and `spinaxis nightly`, each with a `SPINAXIS_*` environment variable,
//! validated once at start-up.
//!
//! | flag | variable | default | meaning |
//! |---|---|---|---|
//! | `--nightly-schedule` | `SPINAXIS_NIGHTLY_SCHEDULE` | `02:00` | UTC time `HH:MM` or a cron expression (UTC) |
//! | `--no-scheduler` | `SPINAXIS_NO_SCHEDULER` | false | `serve` does not run the nightly job itself (e.g. an external cron runs `spinaxis nightly`) |
//! | `--products-dir` | `SPINAXIS_PRODUCTS_DIR` | `products` | where the AEM/CSV products are written (created and probed at start, [`JobSettings::check_products_dir`]) |
//! | `--nightly-horizon-days` | `SPINAXIS_NIGHTLY_HORIZON_DAYS` | 7 | forecast days from the job's date (past the latest record when it is of the day before) |
//! | `--nightly-stale-after-days` | `SPINAXIS_NIGHTLY_STALE_AFTER_DAYS` | 30 | a satellite whose latest record is more days than this before the job's date is stale |
//! | `--nightly-history-days` | `SPINAXIS_NIGHTLY_HISTORY_DAYS` | 30 | recent history the runs and data checks cover |
//! | `--nightly-candidate-models` | `SPINAXIS_NIGHTLY_CANDIDATE_MODELS` | every model but `seed001-as-published` | models whose forecasts each night keeps and scores beside its own model's (`none`: no other) |
//! | `--compute-threads` | `SPINAXIS_COMPUTE_THREADS` | cores ÷ slots (`serve`), cores (`nightly`) | threads one long computation uses (`filter` candidates, `combined` fit pairs) |

use std::path::PathBuf;

use clap::Args;

use super::runner::NightlyConfig;
use super::schedule::{DEFAULT_SCHEDULE, Schedule, ScheduleError};

/// The nightly-job flags.
#[derive(Debug, Clone, Args)]
pub struct JobArgs {
    /// When `serve` runs the nightly job: a UTC time HH:MM or a cron expression (UTC).
    #[arg(long, env = "SPINAXIS_NIGHTLY_SCHEDULE", default_value = DEFAULT_SCHEDULE)]
    pub nightly_schedule: String,
    /// Do not run the nightly job inside `serve`.
    #[arg(long, env = "SPINAXIS_NO_SCHEDULER")]
    pub no_scheduler: bool,
    /// Directory for the nightly products (`<dir>/<SAT>/<SAT>_<date>.aem|csv`, `latest.aem|csv`;
    /// `.acm` too when the forecast carries a covariance).
    #[arg(long, env = "SPINAXIS_PRODUCTS_DIR", default_value = "products")]
    pub products_dir: PathBuf,
    /// Forecast days from the job's date (past the latest record when it is of the day
    /// before; each day without a record before the job's date adds one).
    #[arg(long, env = "SPINAXIS_NIGHTLY_HORIZON_DAYS", default_value_t = crate::predict::DEFAULT_HORIZON_DAYS)]
    pub nightly_horizon_days: u32,
    /// A satellite whose latest record is more days than this before the job's date is
    /// stale: no runs or products are computed for it and its outcome is `stale`, not a
    /// success. At most 367 − the horizon (the forecast stays within 366 days).
    #[arg(long, env = "SPINAXIS_NIGHTLY_STALE_AFTER_DAYS", default_value_t = super::runner::DEFAULT_STALE_AFTER_DAYS)]
    pub nightly_stale_after_days: u32,
    /// Days of recent history before the latest record that the runs and data checks cover.
    #[arg(long, env = "SPINAXIS_NIGHTLY_HISTORY_DAYS", default_value_t = 30)]
    pub nightly_history_days: u32,
    /// Model of the nightly runs: combined (torques estimated from the records; ≈ 0.4 s
    /// per daily fit in release), filter, seed001, persistence, trend or
    /// seed001-as-published. Without it, each satellite uses the model whose stored
    /// forecasts scored best (combined until a model has 10 scored forecast days).
    #[arg(long, env = "SPINAXIS_NIGHTLY_MODEL")]
    pub nightly_model: Option<crate::model::ModelKind>,
    /// Models whose daily-update forecast from each satellite's latest record the night
    /// also computes, keeps and scores beside its own model's, so that the model by track
    /// record is chosen by comparing models on the same forecast days: a comma-separated
    /// list, or `none`. Default: seed001, persistence, trend, combined, filter. No run,
    /// product or alert comes from them; a `combined` candidate costs one fit a night.
    #[arg(long, env = "SPINAXIS_NIGHTLY_CANDIDATE_MODELS", value_parser = parse_candidate_models)]
    pub nightly_candidate_models: Option<CandidateModels>,
    /// Threads one long computation (a nightly job, a run, an evaluation) may use for the
    /// filter's candidates and past forecasts and the record pairs of a `combined` fit
    /// (1–256). Default: in `serve`, the cores
    /// divided by the slots of long computations that run side by side (at least 1); in
    /// `nightly`, every core. The results do not depend on it.
    #[arg(long, env = "SPINAXIS_COMPUTE_THREADS")]
    pub compute_threads: Option<u32>,
}

/// The models of `--nightly-candidate-models`, in the order given, each once.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CandidateModels(pub Vec<crate::model::ModelKind>);

/// `none`, or model names separated by commas (spaces around them allowed).
fn parse_candidate_models(s: &str) -> Result<CandidateModels, String> {
    if s.trim() == "none" {
        return Ok(CandidateModels(Vec::new()));
    }
    let mut models = Vec::new();
    for name in s.split(',') {
        let model: crate::model::ModelKind = name.trim().parse()?;
        if !models.contains(&model) {
            models.push(model);
        }
    }
    Ok(CandidateModels(models))
}

/// A nightly setting that failed validation.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum JobSettingsError {
    /// The schedule does not parse.
    #[error(transparent)]
    Schedule(#[from] ScheduleError),
    /// The stale limit lets a forecast run past the engine's longest horizon.
    #[error(
        "nightly-stale-after-days = {value} with nightly-horizon-days = {horizon_days} is outside [1, {max}]: the forecast across the days without a record would exceed {max_horizon} days"
    )]
    StaleAfterBeyondHorizon {
        /// The stale limit given.
        value: u32,
        /// The horizon given.
        horizon_days: u32,
        /// The largest stale limit with that horizon.
        max: u32,
        /// The engine's longest horizon.
        max_horizon: u32,
    },
    /// The products directory cannot be created or written.
    #[error("products-dir = {path} is not a directory this process can write: {reason}")]
    ProductsDir {
        /// The directory given.
        path: String,
        /// Why.
        reason: String,
    },
    /// A number outside its range.
    #[error("{name} = {value} is outside {allowed}")]
    OutOfRange {
        /// Flag name.
        name: &'static str,
        /// The value.
        value: u32,
        /// The allowed range.
        allowed: &'static str,
    },
}

/// Validated nightly settings.
#[derive(Debug, Clone, PartialEq)]
pub struct JobSettings {
    /// When the scheduler fires.
    pub schedule: Schedule,
    /// Whether `serve` runs the scheduler.
    pub scheduler_enabled: bool,
    /// The job's configuration.
    pub config: NightlyConfig,
    /// Threads one long computation may use (`None`: the command's default,
    /// [`JobSettings::compute_threads_or`]).
    pub compute_threads: Option<usize>,
}

impl JobSettings {
    /// Validates the flags.
    pub fn from_args(args: JobArgs) -> Result<JobSettings, JobSettingsError> {
        let schedule = Schedule::parse(&args.nightly_schedule)?;
        if !(1..=crate::predict::MAX_HORIZON_DAYS).contains(&args.nightly_horizon_days) {
            return Err(JobSettingsError::OutOfRange {
                name: "nightly-horizon-days",
                value: args.nightly_horizon_days,
                allowed: "[1, 366]",
            });
        }
        // horizon + (stale limit − 1) forecast days at most (runner::record_currency)
        let max_stale = crate::predict::MAX_HORIZON_DAYS + 1 - args.nightly_horizon_days;
        if !(1..=max_stale).contains(&args.nightly_stale_after_days) {
            return Err(JobSettingsError::StaleAfterBeyondHorizon {
                value: args.nightly_stale_after_days,
                horizon_days: args.nightly_horizon_days,
                max: max_stale,
                max_horizon: crate::predict::MAX_HORIZON_DAYS,
            });
        }
        if !(1..=3660).contains(&args.nightly_history_days) {
            return Err(JobSettingsError::OutOfRange {
                name: "nightly-history-days",
                value: args.nightly_history_days,
                allowed: "[1, 3660]",
            });
        }
        if let Some(t) = args.compute_threads
            && !(1..=256).contains(&t)
        {
            return Err(JobSettingsError::OutOfRange {
                name: "compute-threads",
                value: t,
                allowed: "[1, 256]",
            });
        }
        Ok(JobSettings {
            compute_threads: args.compute_threads.map(|t| t as usize),
            schedule,
            scheduler_enabled: !args.no_scheduler,
            config: NightlyConfig {
                horizon_days: args.nightly_horizon_days,
                stale_after_days: args.nightly_stale_after_days,
                history_days: args.nightly_history_days,
                model: args
                    .nightly_model
                    .unwrap_or(crate::model::ModelKind::Combined),
                model_by_track_record: args.nightly_model.is_none(),
                candidate_models: args.nightly_candidate_models.map_or_else(
                    || crate::model::ModelKind::NIGHTLY_CANDIDATES.to_vec(),
                    |c| c.0,
                ),
                products_dir: Some(args.products_dir),
                ..NightlyConfig::default()
            },
        })
    }
}

impl JobSettings {
    /// Creates the products directory if missing and writes and removes a probe file in
    /// it, so that a `--products-dir` naming a file or a folder this process cannot write
    /// stops the start, not the first night.
    pub fn check_products_dir(&self) -> Result<(), JobSettingsError> {
        let Some(dir) = &self.config.products_dir else {
            return Ok(());
        };
        let refuse = |reason: String| JobSettingsError::ProductsDir {
            path: dir.display().to_string(),
            reason,
        };
        std::fs::create_dir_all(dir).map_err(|e| refuse(e.to_string()))?;
        if !dir.is_dir() {
            return Err(refuse("not a directory".into()));
        }
        let probe = tempfile::Builder::new()
            .prefix(".spinaxis-probe.")
            .tempfile_in(dir)
            .map_err(|e| refuse(e.to_string()))?;
        probe.close().map_err(|e| refuse(e.to_string()))
    }

    /// The threads one long computation may use: the setting, or with none, the machine's
    /// cores divided among `slots` computations running side by side (at least 1).
    pub fn compute_threads_or(&self, slots: usize) -> usize {
        self.compute_threads
            .unwrap_or_else(|| (crate::work::available_threads() / slots.max(1)).max(1))
    }
}

/// For tests and embedding: 02:00 UTC, scheduler enabled, products kept in the database
/// only (no output directory).
impl Default for JobSettings {
    fn default() -> Self {
        JobSettings {
            schedule: Schedule::DailyAt(
                chrono::NaiveTime::from_hms_opt(2, 0, 0).unwrap_or_default(),
            ),
            scheduler_enabled: true,
            config: NightlyConfig::default(),
            compute_threads: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(compute_threads: Option<u32>) -> JobArgs {
        JobArgs {
            nightly_schedule: DEFAULT_SCHEDULE.into(),
            no_scheduler: false,
            products_dir: PathBuf::from("products"),
            nightly_horizon_days: 7,
            nightly_stale_after_days: 30,
            nightly_history_days: 30,
            nightly_model: None,
            nightly_candidate_models: None,
            compute_threads,
        }
    }

    #[test]
    fn the_candidate_models_are_every_operational_model_unless_given() {
        use crate::model::ModelKind;
        let default = JobSettings::from_args(args(None)).unwrap();
        assert_eq!(
            default.config.candidate_models,
            ModelKind::NIGHTLY_CANDIDATES.to_vec()
        );
        assert!(
            !default
                .config
                .candidate_models
                .contains(&ModelKind::Seed001AsPublished)
        );
        assert_eq!(parse_candidate_models("none"), Ok(CandidateModels(vec![])));
        assert_eq!(
            parse_candidate_models("trend, filter,trend"),
            Ok(CandidateModels(vec![ModelKind::Trend, ModelKind::Filter]))
        );
        let bad = parse_candidate_models("trend,kalman").unwrap_err();
        assert!(bad.contains("kalman") && bad.contains("filter"), "{bad}");
        let given = JobSettings::from_args(JobArgs {
            nightly_candidate_models: Some(CandidateModels(vec![ModelKind::Trend])),
            ..args(None)
        })
        .unwrap();
        assert_eq!(given.config.candidate_models, [ModelKind::Trend]);
    }

    #[test]
    fn the_thread_budget_is_the_setting_or_the_cores_shared_by_the_slots() {
        let set = JobSettings::from_args(args(Some(3))).unwrap();
        assert_eq!(set.compute_threads_or(2), 3);
        let default = JobSettings::from_args(args(None)).unwrap();
        let cores = crate::work::available_threads();
        assert_eq!(default.compute_threads_or(1), cores);
        assert_eq!(default.compute_threads_or(2), (cores / 2).max(1));
        assert!(default.compute_threads_or(usize::MAX) >= 1);
        for bad in [0, 257] {
            assert!(matches!(
                JobSettings::from_args(args(Some(bad))),
                Err(JobSettingsError::OutOfRange {
                    name: "compute-threads",
                    ..
                })
            ));
        }
    }

    #[test]
    fn the_stale_limit_keeps_the_forecast_within_the_longest_horizon() {
        let with = |horizon, stale| {
            JobSettings::from_args(JobArgs {
                nightly_horizon_days: horizon,
                nightly_stale_after_days: stale,
                ..args(None)
            })
        };
        assert_eq!(with(7, 30).unwrap().config.stale_after_days, 30);
        // 7 + (360 − 1) = 366 forecast days: the longest
        assert!(with(7, 360).is_ok());
        for (horizon, stale) in [(7, 361), (7, 0), (366, 2)] {
            assert!(
                matches!(
                    with(horizon, stale),
                    Err(JobSettingsError::StaleAfterBeyondHorizon { .. })
                ),
                "{horizon} {stale}"
            );
        }
        assert!(with(366, 1).is_ok());
    }
}
