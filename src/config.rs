//! Typed settings of `spinaxis serve`: command-line flags, each with a `SPINAXIS_*`
//! environment variable (a flag wins over its variable, which wins over the default),
//! validated once at start-up so a bad setting stops the server with a clear message.
//!
//! | flag | variable | default | meaning |
//! |---|---|---|---|
//! | `--db` | `SPINAXIS_DB` | `spinaxis.db` | SQLite database file (created if missing) |
//! | `--bind` | `SPINAXIS_BIND` | `127.0.0.1:8080` | listen address |
//! | `--static-dir` | `SPINAXIS_STATIC_DIR` | `./static` | dashboard files served at `/` |
//! | `--body-limit-bytes` | `SPINAXIS_BODY_LIMIT_BYTES` | 1048576 | request body limit (413 beyond) |
//! | `--max-simulation-s` | `SPINAXIS_MAX_SIMULATION_S` | 86400 | longest simulated duration (422 beyond) |
//! | `--max-range-days` | `SPINAXIS_MAX_RANGE_DAYS` | 3660 | longest date range of a query or run |
//! | `--request-timeout-s` | `SPINAXIS_REQUEST_TIMEOUT_S` | 60 | per-request time limit (408 beyond) |
//! | `--job-time-limit-s` | `SPINAXIS_JOB_TIME_LIMIT_S` | 1800 | longest a simulation, prediction run or evaluation job computes before it is cancelled (`time_limit_reached`) |
//! | `--no-bundled` | `SPINAXIS_NO_BUNDLED` | false | do not load the bundled SCD1/SCD2 data on first start; a database first opened so never gets it |
//! | `--log-format` | `SPINAXIS_LOG_FORMAT` | `text` | `text` or `json` logs (level via `RUST_LOG`) |

use std::net::SocketAddr;
use std::path::PathBuf;

use clap::{Args, ValueEnum};

/// Log output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum LogFormat {
    /// Human-readable lines.
    #[default]
    Text,
    /// One JSON object per line.
    Json,
}

/// Flags of `spinaxis serve` (each also read from its `SPINAXIS_*` variable).
#[derive(Debug, Clone, Args)]
pub struct ServeArgs {
    /// SQLite database file (created and migrated if missing).
    #[arg(long, env = "SPINAXIS_DB", default_value = "spinaxis.db")]
    pub db: PathBuf,
    /// Address to listen on (use 0.0.0.0:8080 inside a container).
    #[arg(long, env = "SPINAXIS_BIND", default_value = "127.0.0.1:8080")]
    pub bind: SocketAddr,
    /// Directory of the dashboard's static files, served at `/`.
    #[arg(long, env = "SPINAXIS_STATIC_DIR")]
    pub static_dir: Option<PathBuf>,
    /// Largest accepted request body (bytes); larger bodies get 413.
    #[arg(long, env = "SPINAXIS_BODY_LIMIT_BYTES", default_value_t = 1_048_576)]
    pub body_limit_bytes: usize,
    /// Longest simulated duration a simulation request may ask for (s); beyond → 422.
    #[arg(long, env = "SPINAXIS_MAX_SIMULATION_S", default_value_t = 86_400.0)]
    pub max_simulation_s: f64,
    /// Longest date range (days) of a records query or a prediction run.
    #[arg(long, env = "SPINAXIS_MAX_RANGE_DAYS", default_value_t = 3660)]
    pub max_range_days: u32,
    /// Time limit of one request (s).
    #[arg(long, env = "SPINAXIS_REQUEST_TIMEOUT_S", default_value_t = 60)]
    pub request_timeout_s: u64,
    /// How long a request for a long computation (simulation, prediction run, evaluation,
    /// nightly run) waits for it before answering 202 with the job to poll (ms).
    #[arg(long, env = "SPINAXIS_SYNC_WAIT_MS", default_value_t = crate::api::work_jobs::DEFAULT_SYNC_WAIT_MS)]
    pub sync_wait_ms: u64,
    /// Longest a long computation run as a job (simulation, prediction run, evaluation;
    /// not a nightly run) computes, from its start in a slot, before it is cancelled
    /// with the error `time_limit_reached` (s, 1–86400).
    #[arg(long, env = "SPINAXIS_JOB_TIME_LIMIT_S", default_value_t = crate::api::work_jobs::DEFAULT_JOB_TIME_LIMIT_S)]
    pub job_time_limit_s: u64,
    /// Do not load the bundled SCD1/SCD2 satellites and records on first start (a
    /// database first opened so never gets them).
    #[arg(long, env = "SPINAXIS_NO_BUNDLED")]
    pub no_bundled: bool,
    /// Log format.
    #[arg(long, env = "SPINAXIS_LOG_FORMAT", value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,
    /// Nightly-job flags (`crate::jobs::settings`).
    #[command(flatten)]
    pub jobs: crate::jobs::settings::JobArgs,
}

/// A setting that failed validation.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ConfigError {
    /// A number outside its allowed range.
    #[error("{name} = {value} is outside {allowed}")]
    OutOfRange {
        /// Flag name.
        name: &'static str,
        /// The given value.
        value: String,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A long computation's request would wait as long as the request's time limit: the
    /// client would get a 408 without the job's id while the job runs on.
    #[error(
        "sync-wait-ms = {sync_wait_ms} must be below request-timeout-s = {request_timeout_s} ({} ms): the request would time out before it answers with the job to poll",
        request_timeout_s * 1000
    )]
    SyncWaitNotBelowTimeout {
        /// The wait given (ms).
        sync_wait_ms: u64,
        /// The time limit given (s).
        request_timeout_s: u64,
    },
    /// The static directory was set explicitly but is not a directory.
    #[error("static dir {0} is not a directory")]
    StaticDirMissing(PathBuf),
    /// The database lies inside the static directory, whose files are served to anyone.
    #[error(
        "the database {db} lies inside the static dir {static_dir}, whose files are served to anyone without a token (and serving them would drop the server's SQLite locks): keep the database outside it"
    )]
    DatabaseInStaticDir {
        /// The database.
        db: PathBuf,
        /// The static directory.
        static_dir: PathBuf,
    },
    /// The database path is empty or names a directory.
    #[error("database path {0} is not a file path")]
    BadDbPath(PathBuf),
    /// A nightly-job setting is invalid.
    #[error(transparent)]
    Jobs(#[from] crate::jobs::settings::JobSettingsError),
}

/// Validated settings of the server.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// SQLite database file.
    pub db: PathBuf,
    /// Listen address.
    pub bind: SocketAddr,
    /// Static files directory (may not exist: then `/` serves only the API).
    pub static_dir: PathBuf,
    /// Request body limit (bytes).
    pub body_limit_bytes: usize,
    /// Longest simulated duration (s).
    pub max_simulation_s: f64,
    /// Longest date range (days).
    pub max_range_days: u32,
    /// Per-request time limit (s).
    pub request_timeout_s: u64,
    /// Wait of a long computation's request before it answers 202 (ms).
    pub sync_wait_ms: u64,
    /// Time limit of a job other than a nightly run (s).
    pub job_time_limit_s: u64,
    /// Load the bundled data on first start.
    pub load_bundled: bool,
    /// Log format.
    pub log_format: LogFormat,
    /// Nightly-job settings.
    pub jobs: crate::jobs::settings::JobSettings,
}

impl Settings {
    /// Validates the flags.
    pub fn from_args(args: ServeArgs) -> Result<Settings, ConfigError> {
        if !(1024..=64 * 1024 * 1024).contains(&args.body_limit_bytes) {
            return Err(ConfigError::OutOfRange {
                name: "body-limit-bytes",
                value: args.body_limit_bytes.to_string(),
                allowed: "[1024, 67108864]",
            });
        }
        if !(args.max_simulation_s.is_finite()
            && args.max_simulation_s > 0.0
            && args.max_simulation_s <= 864_000.0)
        {
            return Err(ConfigError::OutOfRange {
                name: "max-simulation-s",
                value: args.max_simulation_s.to_string(),
                allowed: "(0, 864000] s",
            });
        }
        if !(1..=36_600).contains(&args.max_range_days) {
            return Err(ConfigError::OutOfRange {
                name: "max-range-days",
                value: args.max_range_days.to_string(),
                allowed: "[1, 36600] days",
            });
        }
        if !(1..=3600).contains(&args.request_timeout_s) {
            return Err(ConfigError::OutOfRange {
                name: "request-timeout-s",
                value: args.request_timeout_s.to_string(),
                allowed: "[1, 3600] s",
            });
        }
        if args.sync_wait_ms > 3_600_000 {
            return Err(ConfigError::OutOfRange {
                name: "sync-wait-ms",
                value: args.sync_wait_ms.to_string(),
                allowed: "[0, 3600000] ms",
            });
        }
        if !(1..=86_400).contains(&args.job_time_limit_s) {
            return Err(ConfigError::OutOfRange {
                name: "job-time-limit-s",
                value: args.job_time_limit_s.to_string(),
                allowed: "[1, 86400] s",
            });
        }
        if args.sync_wait_ms >= args.request_timeout_s * 1000 {
            return Err(ConfigError::SyncWaitNotBelowTimeout {
                sync_wait_ms: args.sync_wait_ms,
                request_timeout_s: args.request_timeout_s,
            });
        }
        if args.db.as_os_str().is_empty() || args.db.is_dir() {
            return Err(ConfigError::BadDbPath(args.db));
        }
        let static_dir = match args.static_dir {
            Some(dir) if !dir.is_dir() => return Err(ConfigError::StaticDirMissing(dir)),
            Some(dir) => dir,
            None => PathBuf::from("static"),
        };
        if is_inside(&args.db, &static_dir) {
            return Err(ConfigError::DatabaseInStaticDir {
                db: args.db,
                static_dir,
            });
        }
        Ok(Settings {
            db: args.db,
            bind: args.bind,
            static_dir,
            body_limit_bytes: args.body_limit_bytes,
            max_simulation_s: args.max_simulation_s,
            max_range_days: args.max_range_days,
            request_timeout_s: args.request_timeout_s,
            sync_wait_ms: args.sync_wait_ms,
            job_time_limit_s: args.job_time_limit_s,
            load_bundled: !args.no_bundled,
            log_format: args.log_format,
            jobs: crate::jobs::settings::JobSettings::from_args(args.jobs)?,
        })
    }

    /// Settings for tests and embedding: defaults with the given database file.
    pub fn for_db(db: PathBuf) -> Settings {
        Settings {
            db,
            bind: SocketAddr::from(([127, 0, 0, 1], 0)),
            static_dir: PathBuf::from("static"),
            body_limit_bytes: 1_048_576,
            max_simulation_s: 86_400.0,
            max_range_days: 3660,
            request_timeout_s: 60,
            sync_wait_ms: crate::api::work_jobs::DEFAULT_SYNC_WAIT_MS,
            job_time_limit_s: crate::api::work_jobs::DEFAULT_JOB_TIME_LIMIT_S,
            load_bundled: true,
            log_format: LogFormat::Text,
            jobs: crate::jobs::settings::JobSettings::default(),
        }
    }
}

/// Whether the file at `path` (which may not exist yet) lies inside the folder `dir`,
/// both taken canonical (symbolic links and `..` resolved); `false` when `dir` does not
/// exist.
fn is_inside(path: &std::path::Path, dir: &std::path::Path) -> bool {
    let Ok(dir) = std::fs::canonicalize(dir) else {
        return false;
    };
    let folder = path
        .parent()
        .filter(|f| !f.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    match (std::fs::canonicalize(folder), path.file_name()) {
        (Ok(folder), Some(name)) => folder.join(name).starts_with(&dir),
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        serve: ServeArgs,
    }

    fn parse(args: &[&str]) -> Result<Settings, ConfigError> {
        let cli =
            Cli::try_parse_from(std::iter::once("spinaxis").chain(args.iter().copied())).unwrap();
        Settings::from_args(cli.serve)
    }

    #[test]
    fn defaults_are_valid() {
        let s = parse(&[]).unwrap();
        assert_eq!(s.bind.to_string(), "127.0.0.1:8080");
        assert_eq!(s.static_dir, PathBuf::from("static"));
        assert!(s.load_bundled);
        assert_eq!(
            s.job_time_limit_s,
            crate::api::work_jobs::DEFAULT_JOB_TIME_LIMIT_S
        );
    }

    /// A database inside the folder of the dashboard's files would be served to anyone:
    /// refused at start, by any path to it; a database beside the folder is not.
    #[test]
    fn a_database_inside_the_static_dir_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let web = dir.path().join("web");
        std::fs::create_dir(&web).unwrap();
        let arg = |p: &std::path::Path| p.to_str().unwrap().to_owned();
        for db in [
            web.join("ops.db"),
            web.join("..").join("web").join("ops.db"),
        ] {
            assert!(
                matches!(
                    parse(&["--db", &arg(&db), "--static-dir", &arg(&web)]),
                    Err(ConfigError::DatabaseInStaticDir { .. })
                ),
                "{}",
                db.display()
            );
        }
        let beside = dir.path().join("ops.db");
        assert!(parse(&["--db", &arg(&beside), "--static-dir", &arg(&web)]).is_ok());
    }

    #[test]
    fn out_of_range_settings_fail_fast() {
        assert!(matches!(
            parse(&["--body-limit-bytes", "10"]),
            Err(ConfigError::OutOfRange { .. })
        ));
        assert!(matches!(
            parse(&["--max-simulation-s", "0"]),
            Err(ConfigError::OutOfRange { .. })
        ));
        assert!(matches!(
            parse(&["--job-time-limit-s", "0"]),
            Err(ConfigError::OutOfRange {
                name: "job-time-limit-s",
                ..
            })
        ));
        assert!(matches!(
            parse(&["--static-dir", "/definitely/not/here"]),
            Err(ConfigError::StaticDirMissing(_))
        ));
    }

    #[test]
    fn a_malformed_bind_address_is_a_parse_error() {
        assert!(Cli::try_parse_from(["spinaxis", "--bind", "localhost"]).is_err());
    }
}
