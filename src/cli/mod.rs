//! The `spinaxis` command line (clap derive).
//!
//! Each subcommand lives in its own `src/cli/<name>.rs` with an `Args` struct and a `run`
//! function returning its own typed error. To add one: a variant in [`Command`], the
//! module line below, and one match arm in `src/main.rs` (anyhow is for the command line
//! only: `main.rs` and the flag checks of `simulate`).

/// `println!` that ends the command quietly when the reader of standard output went away
/// ([`print_line`]).
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cli::print_line(format_args!($($arg)*))
    };
}

pub mod db;
pub mod elements;
pub mod evaluate;
pub mod nightly;
pub mod predict;
pub mod progress;
pub mod records;
pub mod satellites;
pub mod serve;
pub mod simulate;
pub mod source;
pub mod space_weather;
pub mod token;

use std::path::Path;

use crate::model::ModelKind;
use crate::predict::Mode;
use crate::store::{Store, StoreError};
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::{Parser, Subcommand, ValueEnum};

/// A current-thread tokio runtime, on which a command blocks for its store and jobs.
pub fn runtime() -> std::io::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
}

/// The source a command writes on what it imports from `file`: `cli:` and the file's
/// name (its whole path when it has none).
pub fn file_source(file: &Path) -> String {
    let name = file.file_name().map_or_else(
        || file.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    format!("cli:{name}")
}

/// The `--db` of the commands that work on a database that must already exist (records,
/// element sets, space weather, satellites): a mistyped path is an error, not a new
/// database.
#[derive(Debug, Clone, clap::Args)]
pub struct ExistingDatabase {
    /// SQLite database file; it must exist (`spinaxis serve` or `spinaxis nightly`
    /// creates one), so that a mistyped path is an error rather than a new database.
    #[arg(
        long,
        global = true,
        env = "SPINAXIS_DB",
        default_value = "spinaxis.db"
    )]
    pub db: std::path::PathBuf,
}

/// How a command opens its database.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// Read-only, nothing created or migrated ([`Store::open_read_only`]).
    ReadOnly,
    /// Created when missing and migrated ([`Store::open`]).
    Migrated,
}

/// Writes one line to standard output. A reader that went away (`spinaxis token list |
/// head -1`) ends the command at once with success, as Unix tools do, where `println!`
/// panics on the closed pipe; any other failure to write is said on standard error with
/// exit status 1.
pub fn print_line(line: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let written = out
        .write_fmt(line)
        .and_then(|()| out.write_all(b"\n"))
        .and_then(|()| out.flush());
    if let Err(e) = written {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing to standard output: {e}");
        std::process::exit(1);
    }
}

/// Whether `error` is standard output's reader having gone away: the command's output
/// was cut by its reader (`| head`), which is no failure of the command.
pub fn is_broken_pipe(error: &(dyn std::error::Error + 'static)) -> bool {
    let mut cause = Some(error);
    while let Some(e) = cause {
        let broken = |io: &std::io::Error| io.kind() == std::io::ErrorKind::BrokenPipe;
        // csv's and serde_json's errors keep their IO cause inside, not as their `source`
        let csv_io = e.downcast_ref::<csv::Error>().and_then(|c| match c.kind() {
            csv::ErrorKind::Io(io) => Some(io),
            _ => None,
        });
        let json_broken = e
            .downcast_ref::<serde_json::Error>()
            .and_then(serde_json::Error::io_error_kind)
            == Some(std::io::ErrorKind::BrokenPipe);
        if e.downcast_ref::<std::io::Error>().is_some_and(broken)
            || csv_io.is_some_and(broken)
            || json_broken
        {
            return true;
        }
        cause = e.source();
    }
    false
}

/// Arguments that cannot go together, found after parsing (clap's own refusals are
/// found before): the command exits with [`EXIT_USAGE`], as for any bad argument.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// The exit status of a command refused for its arguments: 2, as clap's own refusals,
/// so that a scheduled script tells a mistyped flag from a failure.
pub const EXIT_USAGE: u8 = 2;

/// Whether `error`, or any error in its chain of sources, is a refusal of the command's
/// arguments or settings rather than a failure of its work: a [`UsageError`], a nightly
/// setting out of range ([`crate::jobs::settings::JobSettingsError`], all but an
/// unwritable products folder), a date range whose start is after its end
/// ([`crate::predict::PredictError::InvalidRange`]), `predict --horizon-days` out of
/// range, an evaluation's setting out of range or dates that do not fit the records
/// ([`crate::evaluate::report::EvaluationError::Invalid`]), `records list`'s range. A
/// refusal of the satellite's or the records' own data is not one (exit 1).
pub fn is_usage_error(error: &(dyn std::error::Error + 'static)) -> bool {
    use crate::jobs::settings::JobSettingsError;
    use crate::predict::PredictError;
    let mut cause = Some(error);
    while let Some(e) = cause {
        let usage = e.is::<UsageError>()
            || e.downcast_ref::<JobSettingsError>()
                .is_some_and(|s| !matches!(s, JobSettingsError::ProductsDir { .. }))
            || matches!(
                e.downcast_ref::<PredictError>(),
                Some(PredictError::InvalidRange { .. })
            )
            || matches!(
                e.downcast_ref::<records::RecordsCliError>(),
                Some(records::RecordsCliError::Range { .. })
            )
            || matches!(
                e.downcast_ref::<crate::evaluate::report::EvaluationError>(),
                Some(crate::evaluate::report::EvaluationError::Invalid { .. })
            )
            || matches!(
                e.downcast_ref::<predict::PredictCliError>(),
                Some(predict::PredictCliError::Predict(
                    PredictError::InvalidRange { .. }
                ))
            )
            || matches!(
                e.downcast_ref::<predict::PredictCliError>(),
                Some(predict::PredictCliError::Flag { flag, .. }) if flag == "horizon-days"
            );
        if usage {
            return true;
        }
        cause = e.source();
    }
    false
}

/// The exit status of a command that gave up because another process held the
/// database's write lock past the waits of `store::sqlite_error`: sysexits' `EX_TEMPFAIL`
/// ("try again later"), so that a scheduled script tells it from a failure.
pub const EXIT_STORE_BUSY: u8 = 75;

/// What a command that found the database busy adds to its error line.
pub const STORE_BUSY_HINT: &str = "another process (the server, an import, a backup or sqlite3) \
     holds its write lock: run the command again once it is done";

/// Whether `error`, or any error in its chain of sources, is the store staying busy
/// ([`StoreError::Busy`]): every error that wraps a store error keeps it as its source.
pub fn is_store_busy(error: &(dyn std::error::Error + 'static)) -> bool {
    let mut cause = Some(error);
    while let Some(e) = cause {
        if matches!(e.downcast_ref::<StoreError>(), Some(StoreError::Busy(_))) {
            return true;
        }
        cause = e.source();
    }
    false
}

/// Opens the database at `path` as `access` says, runs `work` on it and closes it
/// whether `work` succeeded or not; `work`'s result is returned.
pub async fn with_store<T, E: From<StoreError>>(
    path: &Path,
    access: Access,
    work: impl AsyncFnOnce(&Store) -> Result<T, E>,
) -> Result<T, E> {
    let store = match access {
        Access::ReadOnly => Store::open_read_only(path).await?,
        Access::Migrated => Store::open(path).await?,
    };
    let result = work(&store).await;
    store.close().await;
    result
}

/// The one line an error prints on stderr: its message and its causes' (outermost
/// first) joined by ": ", each said once — a cause whose text the message before it
/// already ends with (an error that names its cause, `missing.csv: No such file or
/// directory`) is not repeated.
pub fn error_line(causes: impl IntoIterator<Item = String>) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in causes {
        if parts.last().is_some_and(|p| p.ends_with(&cause)) {
            continue;
        }
        parts.push(cause);
    }
    parts.join(": ")
}

/// `--mode` takes the modes' one CLI spelling ([`Mode::as_str`]).
impl ValueEnum for Mode {
    fn value_variants<'a>() -> &'a [Self] {
        &Mode::ALL
    }
    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.as_str()).help(self.description()))
    }
}

/// `predict --mode`: the modes the engine runs, in the one CLI spelling — the one mode
/// type, without [`Mode::Forecast`], which is an evaluation mode (`spinaxis evaluate
/// --mode forecast`): listed by neither the help nor the error of a wrong value.
pub fn run_mode_parser() -> impl TypedValueParser<Value = Mode> {
    PossibleValuesParser::new(
        Mode::ALL
            .into_iter()
            .filter(|m| *m != Mode::Forecast)
            .filter_map(|m| m.to_possible_value()),
    )
    .try_map(|s| s.parse::<Mode>())
}

/// `--model` and `--nightly-model` take the models' one spelling ([`ModelKind::as_str`]).
impl ValueEnum for ModelKind {
    fn value_variants<'a>() -> &'a [Self] {
        &ModelKind::ALL
    }
    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.as_str()).help(self.description()))
    }
}

/// The `--db` file of a subcommand that works on a store `spinaxis serve` created (`db`,
/// `elements`, `records`, `space-weather`), when it exists: a mistyped path is an error
/// rather than a new, empty database.
pub fn existing_db(path: &Path) -> Result<&Path, MissingDatabase> {
    if path.exists() {
        Ok(path)
    } else {
        Err(MissingDatabase(path.to_path_buf()))
    }
}

/// An input file named on the command line could not be read: "<path>: <why>".
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct UnreadableFile {
    /// The file.
    pub path: std::path::PathBuf,
    /// Why.
    pub source: std::io::Error,
}

/// The bytes of an input file named on the command line.
pub fn read_file(path: &Path) -> Result<Vec<u8>, UnreadableFile> {
    std::fs::read(path).map_err(|source| UnreadableFile {
        path: path.to_owned(),
        source,
    })
}

/// The text (UTF-8) of an input file named on the command line.
pub fn read_text(path: &Path) -> Result<String, UnreadableFile> {
    std::fs::read_to_string(path).map_err(|source| UnreadableFile {
        path: path.to_owned(),
        source,
    })
}

/// The database file given to a subcommand that needs an existing one does not exist.
#[derive(Debug, thiserror::Error)]
#[error("no database at {} (a path typed wrong? `spinaxis serve --db PATH` creates one)", .0.display())]
pub struct MissingDatabase(pub std::path::PathBuf);

/// spinaxis: spin-axis attitude prediction for spin-stabilised satellites (SCD1, SCD2).
#[derive(Debug, Parser)]
#[command(name = "spinaxis", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Predict the daily spin axis (seed 001 §3.7.1) from the bundled records, a database
    /// (`--db`, read-only) or a records CSV (`--records`).
    Predict(predict::PredictArgs),
    /// Run the nightly job once (forecasts, scores, alerts, CCSDS/CSV products) — for cron.
    Nightly(nightly::NightlyArgs),
    /// Integrate the rigid-body attitude with and without the eddy-current torque (seed 000).
    Simulate(simulate::SimulateArgs),
    /// Serve the REST API, the API docs and the dashboard over the SQLite store.
    Serve(serve::ServeArgs),
    /// Create, revoke or list API tokens.
    Token(token::TokenArgs),
    /// Check the database (integrity by the bundled SQLite, foreign keys, row counts) or
    /// back it up while the server runs.
    Db(db::DbArgs),
    /// Import or list a satellite's orbital element sets (TLE, CCSDS OMM) in the store.
    Elements(elements::ElementsArgs),
    /// Import a satellite's daily records (CSV or JSON, as `POST …/records` takes them)
    /// into the store, or list them in a form the import reads back.
    Records(records::RecordsArgs),
    /// Create, update or list the satellites in the store (the satellite's JSON, as
    /// `POST /api/v1/satellites` takes it).
    Satellites(satellites::SatellitesArgs),
    /// Import the daily space-weather file (CelesTrak `SW-All.csv` layout) into the store.
    SpaceWeather(space_weather::SpaceWeatherArgs),
    /// Evaluate a model against the records (bundled, `--db` or `--records`), beside
    /// seed001, persistence and trend; every fit sees only records before the days it is
    /// scored on.
    Evaluate(evaluate::EvaluateArgs),
}

#[cfg(test)]
mod tests {
    #[test]
    fn an_error_line_says_each_cause_once() {
        let line = |c: &[&str]| super::error_line(c.iter().map(|s| (*s).to_owned()));
        assert_eq!(
            line(&[
                "missing.csv: No such file (os error 2)",
                "No such file (os error 2)"
            ]),
            "missing.csv: No such file (os error 2)"
        );
        assert_eq!(
            line(&["reading the store", "database is locked"]),
            "reading the store: database is locked"
        );
        assert_eq!(line(&["a: b: c", "b: c", "c"]), "a: b: c");
        assert_eq!(line(&["one"]), "one");
    }
}
