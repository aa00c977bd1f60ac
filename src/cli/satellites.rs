//! `spinaxis satellites create|update|list`: the satellites of the store from and to the
//! satellite's JSON, as `POST /api/v1/satellites`, `PUT /api/v1/satellites/{name}` and
//! `GET /api/v1/satellites` take and give it: the same reader and value checks
//! ([`crate::input::satellite_from_json`]) and the same store rules (a name, NORAD id or
//! designator held by another satellite is refused; setting `active` false resolves the
//! satellite's open alerts), so that a site running `spinaxis nightly` from cron needs no
//! server to add a satellite.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand, ValueEnum};

use super::Access;
use crate::domain::Satellite;
use crate::input::{InputError, SatelliteDto};
use crate::store::StoreError;

/// `spinaxis satellites …`.
#[derive(Debug, Clone, Args)]
pub struct SatellitesArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: SatellitesAction,
    /// The database, which must exist.
    #[command(flatten)]
    pub database: super::ExistingDatabase,
}

/// The encodings `satellites list` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum ListFormat {
    /// One line per satellite: name, NORAD id, designator, θ' band, active.
    #[default]
    Table,
    /// A JSON array of satellites, as `GET /api/v1/satellites` gives it.
    Json,
}

/// Satellite actions.
#[derive(Debug, Clone, Subcommand)]
pub enum SatellitesAction {
    /// Create the satellite of FILE (its JSON, as `POST /api/v1/satellites` takes it):
    /// every bad field is named and nothing is written; a name, NORAD id or designator
    /// already held is refused.
    Create {
        /// The satellite's JSON file.
        file: PathBuf,
    },
    /// Replace a stored satellite's parameters by FILE's, as `PUT
    /// /api/v1/satellites/{name}` does (the satellite is the one named in the file).
    /// Setting `"active": false` also resolves its open alerts.
    Update {
        /// The satellite's JSON file.
        file: PathBuf,
    },
    /// List the stored satellites, by name.
    List {
        /// `table` (one line each) or `json` (the API's satellite JSON).
        #[arg(long, value_enum, default_value_t = ListFormat::Table)]
        format: ListFormat,
    },
}

/// Errors of `spinaxis satellites`.
#[derive(Debug, thiserror::Error)]
pub enum SatellitesCliError {
    /// The database file does not exist.
    #[error(transparent)]
    Missing(#[from] super::MissingDatabase),
    /// An input file could not be read.
    #[error(transparent)]
    Read(#[from] super::UnreadableFile),
    /// The file's satellite was refused; nothing was written.
    #[error("{}: {source}", path.display())]
    Refused {
        /// The file.
        path: PathBuf,
        /// Every offending field.
        source: InputError,
    },
    /// The listed satellites could not be written as JSON.
    #[error("writing the satellites as JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// The store refused.
    #[error("{0}")]
    Store(#[from] StoreError),
    /// The runtime could not start.
    #[error("starting the runtime: {0}")]
    Runtime(std::io::Error),
}

fn read_satellite(file: &Path) -> Result<Satellite, SatellitesCliError> {
    let bytes = super::read_file(file)?;
    crate::input::satellite_from_json(&bytes).map_err(|source| SatellitesCliError::Refused {
        path: file.to_owned(),
        source,
    })
}

/// One line of `satellites list`.
fn table_line(s: &Satellite) -> String {
    format!(
        "{:<16} {:>9} {:<11} {:>6.1}–{:<6.1} {}",
        s.name,
        s.norad_id.map_or_else(|| "-".to_owned(), |n| n.to_string()),
        s.international_designator.as_deref().unwrap_or("-"),
        s.sun_aspect_min_deg,
        s.sun_aspect_max_deg,
        if s.active { "active" } else { "inactive" }
    )
}

/// Runs a satellites action.
pub fn run(args: &SatellitesArgs) -> Result<(), SatellitesCliError> {
    let db = super::existing_db(&args.database.db)?;
    let runtime = super::runtime().map_err(SatellitesCliError::Runtime)?;
    match &args.action {
        SatellitesAction::Create { file } => {
            let satellite = read_satellite(file)?;
            runtime.block_on(super::with_store(db, Access::Migrated, async |store| {
                store.create_satellite(&satellite).await
            }))?;
            outln!(
                "satellite {} created from {}",
                satellite.name,
                file.display()
            );
        }
        SatellitesAction::Update { file } => {
            let satellite = read_satellite(file)?;
            runtime.block_on(super::with_store(db, Access::Migrated, async |store| {
                store.update_satellite(&satellite.name, &satellite).await
            }))?;
            outln!(
                "satellite {} updated from {}",
                satellite.name,
                file.display()
            );
        }
        SatellitesAction::List { format } => {
            let satellites =
                runtime.block_on(super::with_store(db, Access::ReadOnly, async |store| {
                    store.list_satellites().await
                }))?;
            match format {
                ListFormat::Table => {
                    outln!(
                        "{:<16} {:>9} {:<11} {:<13} status",
                        "name",
                        "norad_id",
                        "designator",
                        "θ' band (deg)"
                    );
                    for s in &satellites {
                        outln!("{}", table_line(s));
                    }
                }
                ListFormat::Json => {
                    let dtos: Vec<SatelliteDto> =
                        satellites.into_iter().map(SatelliteDto::from).collect();
                    outln!("{}", serde_json::to_string_pretty(&dtos)?);
                }
            }
        }
    }
    Ok(())
}
