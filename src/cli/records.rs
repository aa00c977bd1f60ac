//! `spinaxis records import|list`: a satellite's daily attitude determinations in the
//! store, from and to files, as `POST /api/v1/satellites/{name}/records` and
//! `GET /api/v1/satellites/{name}/records` take and give them: the same readers, value
//! checks and import rules ([`crate::store::Store::import_checked_records`]).

use std::path::{Path, PathBuf};

use chrono::{NaiveDate, Utc};
use clap::{Args, Subcommand, ValueEnum};

use super::Access;
use crate::input::{FieldError, InputError, MAX_ERROR_DETAILS, RecordDto, RecordsFormat};
use crate::store::{OnConflict, RecordClash, RecordsImportError, Store, StoreError};

/// `spinaxis records …`.
#[derive(Debug, Clone, Args)]
pub struct RecordsArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: RecordsAction,
    /// The database, which must exist.
    #[command(flatten)]
    pub database: super::ExistingDatabase,
}

/// What `--on-conflict` does with a date already stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum OnConflictArg {
    /// The import fails and writes nothing.
    #[default]
    Error,
    /// The stored record is replaced by the file's.
    Replace,
}

impl From<OnConflictArg> for OnConflict {
    fn from(c: OnConflictArg) -> Self {
        match c {
            OnConflictArg::Error => OnConflict::Error,
            OnConflictArg::Replace => OnConflict::Replace,
        }
    }
}

/// The encodings `records list` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum ListFormat {
    /// The records CSV (every column), as `records import` reads it.
    #[default]
    Csv,
    /// A JSON array of records, as `records import` and `POST …/records` read it.
    Json,
}

/// Record actions.
#[derive(Debug, Clone, Subcommand)]
pub enum RecordsAction {
    /// Import the records of FILE for a satellite, all or nothing, as `POST
    /// /api/v1/satellites/{name}/records` does: every bad row and field is named and
    /// nothing is written; a date already stored fails the import unless
    /// `--on-conflict replace`; a date after tomorrow (UTC) is refused. The records'
    /// source is `cli:<file name>`. A record whose spin axis or spin rate jumps from a
    /// neighbour beyond the satellite's tolerances without a manoeuvre mark is stored and
    /// named on a `warning:` line (α/δ in radians? W in rad/s? δ's sign?).
    Import {
        /// The file, told by its content (its extension is not looked at): a JSON array of
        /// records (as `POST …/records` takes) when its first character that is not white
        /// space is `[` (or `{`), else a records CSV: a header row,
        /// `date,alpha_deg,delta_deg,w_rpm` required, `sun_aspect_deg`,
        /// `attitude_manoeuvre` and the six orbital elements optional, `#` starting a
        /// comment line.
        file: PathBuf,
        /// The satellite (as stored).
        #[arg(long)]
        satellite: String,
        /// What a date already stored does: `error` (the import fails) or `replace`.
        #[arg(long, value_enum, default_value_t = OnConflictArg::Error)]
        on_conflict: OnConflictArg,
    },
    /// Print a satellite's stored records, by date, in a form `records import` reads back
    /// unchanged.
    List {
        /// The satellite (as stored).
        #[arg(long)]
        satellite: String,
        /// First date (inclusive), YYYY-MM-DD.
        #[arg(long, value_parser = parse_date)]
        from: Option<NaiveDate>,
        /// Last date (inclusive), YYYY-MM-DD.
        #[arg(long, value_parser = parse_date)]
        to: Option<NaiveDate>,
        /// `csv` (the records CSV with every column) or `json` (an array of records).
        #[arg(long, value_enum, default_value_t = ListFormat::Csv)]
        format: ListFormat,
    },
}

fn parse_date(s: &str) -> Result<NaiveDate, String> {
    crate::domain::parse_date(s).map_err(|e| e.to_string())
}

/// Errors of `spinaxis records`.
#[derive(Debug, thiserror::Error)]
pub enum RecordsCliError {
    /// The database file does not exist.
    #[error(transparent)]
    Missing(#[from] super::MissingDatabase),
    /// An input file could not be read.
    #[error(transparent)]
    Read(#[from] super::UnreadableFile),
    /// The file's records were refused; nothing was written. (`problems` is not the
    /// error's source: its own line would name the first rows a second time.)
    #[error("{}: {}", path.display(), refusal(problems))]
    Refused {
        /// The file.
        path: PathBuf,
        /// Every offending row and field.
        problems: InputError,
    },
    /// Dates of the file are already stored and `--on-conflict replace` was not given;
    /// nothing was written.
    #[error("{}: {}", path.display(), clashes_line(clashes))]
    Stored {
        /// The file.
        path: PathBuf,
        /// Every record of the file whose date is stored.
        clashes: Vec<RecordClash>,
    },
    /// `--from` is after `--to`.
    #[error("--to {to} is before --from {from}")]
    Range {
        /// `--from`.
        from: NaiveDate,
        /// `--to`.
        to: NaiveDate,
    },
    /// The listed records could not be written as JSON.
    #[error("writing the records as JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// The store refused.
    #[error("{0}")]
    Store(#[from] StoreError),
    /// The runtime could not start.
    #[error("starting the runtime: {0}")]
    Runtime(std::io::Error),
}

/// The offending values of a refused file, each `row R, field F: message`, after how
/// many there are: the first [`MAX_ERROR_DETAILS`] of them, as the API's 422 lists them.
fn refusal(e: &InputError) -> String {
    let problems = e.problems();
    let rows: std::collections::BTreeSet<u64> = problems.iter().filter_map(|p| p.row).collect();
    let list = capped_list(problems.iter().map(FieldError::to_string), problems.len());
    let head = if rows.is_empty() {
        format!("{} problem(s)", problems.len())
    } else {
        format!(
            "{} invalid value(s) in {} row(s)",
            problems.len(),
            rows.len()
        )
    };
    format!("{head}, nothing was written: {}", list.join("; "))
}

/// The stored dates of a refused file, each with its 1-based row: the first
/// [`MAX_ERROR_DETAILS`] of them, after how many there are.
fn clashes_line(clashes: &[RecordClash]) -> String {
    let dates = capped_list(
        clashes
            .iter()
            .map(|c| format!("{} (row {})", c.date, c.index + 1)),
        clashes.len(),
    );
    format!(
        "{} record(s) already stored: {}; nothing was written (--on-conflict replace replaces them)",
        clashes.len(),
        dates.join(", ")
    )
}

/// The first [`MAX_ERROR_DETAILS`] of `total` items, then `… and N more` when there were
/// more, so that a file refused whole does not print a line per row of it.
fn capped_list(items: impl Iterator<Item = String>, total: usize) -> Vec<String> {
    let mut list: Vec<String> = items.take(MAX_ERROR_DETAILS).collect();
    if total > MAX_ERROR_DETAILS {
        list.push(format!("… and {} more", total - MAX_ERROR_DETAILS));
    }
    list
}

/// Runs a records action.
pub fn run(args: &RecordsArgs) -> Result<(), RecordsCliError> {
    let db = super::existing_db(&args.database.db)?;
    let runtime = super::runtime().map_err(RecordsCliError::Runtime)?;
    match &args.action {
        RecordsAction::Import {
            file,
            satellite,
            on_conflict,
        } => runtime.block_on(super::with_store(db, Access::Migrated, async |store| {
            import(store, satellite, file, (*on_conflict).into()).await
        })),
        RecordsAction::List {
            satellite,
            from,
            to,
            format,
        } => {
            if let (Some(from), Some(to)) = (*from, *to)
                && from > to
            {
                return Err(RecordsCliError::Range { from, to });
            }
            let records =
                runtime.block_on(super::with_store(db, Access::ReadOnly, async |store| {
                    store.list_records(satellite, *from, *to).await
                }))?;
            match format {
                ListFormat::Csv => outln!(
                    "{}",
                    crate::input::records_to_csv(&records).trim_end_matches('\n')
                ),
                ListFormat::Json => {
                    let dtos: Vec<RecordDto> = records.into_iter().map(RecordDto::from).collect();
                    outln!("{}", serde_json::to_string_pretty(&dtos)?);
                }
            }
            Ok(())
        }
    }
}

async fn import(
    store: &Store,
    satellite: &str,
    file: &Path,
    on_conflict: OnConflict,
) -> Result<(), RecordsCliError> {
    let bytes = super::read_file(file)?;
    // An unknown satellite is named before the rows are looked at, as the API does.
    store.get_satellite(satellite).await?;
    let refused = |problems: InputError| RecordsCliError::Refused {
        path: file.to_owned(),
        problems,
    };
    let format = RecordsFormat::of_content(&bytes);
    let records = format.read(&bytes).map_err(refused)?;
    let imported = store
        .import_checked_records(
            satellite,
            &records,
            &super::file_source(file),
            on_conflict,
            Utc::now().date_naive(),
        )
        .await
        .map_err(|e| match e {
            RecordsImportError::Refused(source) => refused(source),
            RecordsImportError::Store(StoreError::RecordsStored { clashes }) => {
                RecordsCliError::Stored {
                    path: file.to_owned(),
                    clashes,
                }
            }
            RecordsImportError::Store(e) => e.into(),
        })?;
    let dates = records.iter().map(|r| r.date);
    let span = match (dates.clone().min(), dates.max()) {
        (Some(first), Some(last)) => format!(" ({first} – {last})"),
        _ => String::new(),
    };
    outln!(
        "{satellite}: {} record(s){span} from {} ({}): {} inserted, {} replaced; {} record(s) stored",
        records.len(),
        file.display(),
        format.as_str(),
        imported.outcome.inserted,
        imported.outcome.replaced,
        imported.record_count
    );
    // Stored, but the nightly `unmarked_jump` alert would name them: said now.
    for w in &imported.warnings {
        outln!("warning: {}; {}", w.message, w.hint);
    }
    Ok(())
}
