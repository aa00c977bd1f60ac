//! `spinaxis space-weather import FILE [--db PATH]`: the daily space-weather file in the
//! CelesTrak layout (`SW-All.csv`) into the store, as `POST /api/v1/space-weather` with
//! `text/csv` takes it ([`crate::space_weather`] says which columns and why).

use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::Access;
use crate::space_weather::SpaceWeatherCsvError;
use crate::store::{SpaceWeatherDay, StoreError};

/// `spinaxis space-weather …`.
#[derive(Debug, Clone, Args)]
pub struct SpaceWeatherArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: SpaceWeatherAction,
    /// The database, which must exist.
    #[command(flatten)]
    pub database: super::ExistingDatabase,
}

/// Space-weather actions.
#[derive(Debug, Clone, Subcommand)]
pub enum SpaceWeatherAction {
    /// Upsert every observed day of FILE (all or nothing); predicted rows without values
    /// are skipped.
    Import {
        /// The CSV file (header `DATE,BSRT,ND,KP1,…,F10.7_OBS,…,F10.7_OBS_CENTER81,…`).
        file: PathBuf,
    },
}

/// Errors of `spinaxis space-weather`.
#[derive(Debug, thiserror::Error)]
pub enum SpaceWeatherCliError {
    /// The database file does not exist.
    #[error(transparent)]
    Missing(#[from] super::MissingDatabase),
    /// An input file could not be read.
    #[error(transparent)]
    Read(#[from] super::UnreadableFile),
    /// The file was refused (nothing written).
    #[error("{path}: {source}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The row and column at fault.
        source: SpaceWeatherCsvError,
    },
    /// The store refused.
    #[error("{0}")]
    Store(#[from] StoreError),
    /// The runtime could not start.
    #[error("starting the runtime: {0}")]
    Runtime(std::io::Error),
}

/// Runs a space-weather action.
pub fn run(args: &SpaceWeatherArgs) -> Result<(), SpaceWeatherCliError> {
    let SpaceWeatherAction::Import { file } = &args.action;
    let db = super::existing_db(&args.database.db)?;
    let text = super::read_text(file)?;
    let parsed = crate::space_weather::parse_celestrak_csv(&text).map_err(|source| {
        SpaceWeatherCliError::Parse {
            path: file.clone(),
            source,
        }
    })?;
    let days = SpaceWeatherDay::each_day_of(&parsed.days);
    let runtime = super::runtime().map_err(SpaceWeatherCliError::Runtime)?;
    runtime.block_on(super::with_store(db, Access::Migrated, async |store| {
        store
            .put_space_weather(&days, &super::file_source(file))
            .await
    }))?;
    let span = match (days.first(), days.last()) {
        (Some(a), Some(b)) => format!("{} – {}", a.date, b.date),
        _ => String::new(),
    };
    let missing = missing_days(days.iter().map(|d| d.date));
    let gaps = match missing.as_slice() {
        [] => String::new(),
        some => format!(
            "; the file lacks {} day(s) of its span (unless stored already, predict and evaluate refuse them and a night takes a stand-in): {}{}",
            some.len(),
            some.iter()
                .take(MISSING_DAYS_LISTED)
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", "),
            if some.len() > MISSING_DAYS_LISTED {
                ", …"
            } else {
                ""
            }
        ),
    };
    outln!(
        "space weather: {} day(s) written ({span}) from {}; {} predicted row(s) skipped{gaps}",
        days.len(),
        file.display(),
        parsed.skipped_predicted
    );
    Ok(())
}

/// At most this many missing days are listed in the import's report.
const MISSING_DAYS_LISTED: usize = 10;

/// The dates missing between the earliest and the latest of `dates`.
fn missing_days(dates: impl Iterator<Item = chrono::NaiveDate>) -> Vec<chrono::NaiveDate> {
    let mut sorted: Vec<chrono::NaiveDate> = dates.collect();
    sorted.sort_unstable();
    sorted.dedup();
    let mut missing = Vec::new();
    let mut previous: Option<chrono::NaiveDate> = None;
    for d in sorted {
        if let Some(mut p) = previous {
            while let Some(next) = p.succ_opt().filter(|n| *n < d) {
                missing.push(next);
                p = next;
            }
        }
        previous = Some(d);
    }
    missing
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_days_missing_between_the_first_and_last_are_listed() {
        let d = |s: &str| chrono::NaiveDate::parse_from_str(s, "%Y-%m-%d").unwrap();
        let dates = ["2026-11-29", "2026-11-30", "2026-12-02", "2026-12-05"].map(d);
        assert_eq!(
            missing_days(dates.into_iter()),
            ["2026-12-01", "2026-12-03", "2026-12-04"].map(d)
        );
        assert!(missing_days([d("2026-12-01")].into_iter()).is_empty());
    }
}
