//! Where `predict`, `evaluate` and `simulate` take their data from: the bundled SCD1/SCD2
//! data (the default), a spinaxis database (`--db PATH`: the store's satellite, records
//! and space weather, opened read-only), or files (`--records FILE.csv`, the records CSV
//! that `POST /api/v1/satellites/{name}/records` imports, and `--satellite-file
//! FILE.json`, the satellite in the JSON of `POST /api/v1/satellites`, and
//! `--space-weather FILE.csv`, the CelesTrak file `spinaxis space-weather import` reads;
//! without it, the bundled table).
//!
//! The files are read by the one parser of each format ([`crate::input::records_from_csv`],
//! [`crate::input::satellite_from_json`]), the same the API imports with, so a file the
//! command line accepts is one the API imports, and its errors name the file, the row and
//! the field.

use std::path::{Path, PathBuf};

use clap::Args;
use thiserror::Error;

use crate::domain::{DailyRecord, Satellite, SpaceWeatherPeriod};
use crate::store::{Store, StoreError};

/// The data flags shared by `predict`, `evaluate` and `simulate`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Args)]
pub struct DataArgs {
    /// Read the satellite, its records and the space weather from this spinaxis database
    /// (opened read-only; the server may be running on it).
    #[arg(long, value_name = "PATH", conflicts_with_all = ["records", "satellite_file"])]
    pub db: Option<PathBuf>,
    /// Read the records from this CSV (the layout the API imports: a header row,
    /// date,alpha_deg,delta_deg,w_rpm required; `#` starts a comment line).
    #[arg(long, value_name = "FILE.csv")]
    pub records: Option<PathBuf>,
    /// Read the satellite's parameters from this JSON file (the API's satellite JSON);
    /// default: the bundled satellite of that name.
    #[arg(long, value_name = "FILE.json")]
    pub satellite_file: Option<PathBuf>,
    /// Read the space weather from this CSV (the CelesTrak `SW-All.csv` layout that
    /// `spinaxis space-weather import` takes) instead of the bundled table, which covers
    /// only the bundled records' years.
    #[arg(long, value_name = "FILE.csv", conflicts_with = "db")]
    pub space_weather: Option<PathBuf>,
}

/// A satellite with its records and the space weather a run uses.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The satellite's parameters.
    pub satellite: Satellite,
    /// Its records, by date (empty when the command needs none and none were given).
    pub records: Vec<DailyRecord>,
    /// Space weather by date.
    pub space_weather: Vec<SpaceWeatherPeriod>,
    /// The days whose orbital elements came from one of the store's element sets (the
    /// same filling as the API's and the nightly job's runs); empty for files and the
    /// bundled data.
    pub element_sets: Vec<crate::elements::ElementSetUse>,
}

/// Why the data could not be loaded.
#[derive(Debug, Error)]
pub enum SourceError {
    /// An input file could not be read.
    #[error(transparent)]
    Read(#[from] super::UnreadableFile),
    /// A file's content was refused; `problems` names each row and field.
    #[error("{path}: {problems}")]
    Invalid {
        /// The file.
        path: String,
        /// The offending values, `row R, field F: message`, `; `-separated.
        problems: String,
    },
    /// `--satellite` and the name in `--satellite-file` differ.
    #[error("--satellite {given} differs from the name {in_file:?} in {path}")]
    NameMismatch {
        /// `--satellite`.
        given: String,
        /// The name in the file.
        in_file: String,
        /// The file.
        path: String,
    },
    /// Not a bundled satellite and no satellite file.
    #[error(
        "unknown satellite {0:?} (bundled: SCD1, SCD2): give its parameters with --satellite-file FILE.json, or the database that holds it with --db PATH"
    )]
    UnknownSatellite(String),
    /// Bundled records asked for a satellite that has none.
    #[error("no bundled records for {0:?} (give --records FILE.csv or --db PATH)")]
    NoBundledRecords(String),
    /// The bundled data could not be read.
    #[error("bundled data: {0}")]
    Bundled(String),
    /// The database could not be opened or read.
    #[error("database {path}: {message}")]
    Store {
        /// The file.
        path: String,
        /// What failed.
        message: String,
    },
    /// Starting the runtime that reads the database failed.
    #[error("starting the runtime: {0}")]
    Runtime(std::io::Error),
}

fn invalid(path: &Path, e: &crate::input::InputError) -> SourceError {
    SourceError::Invalid {
        path: path.display().to_string(),
        problems: e.to_string(),
    }
}

fn read(path: &Path) -> Result<Vec<u8>, SourceError> {
    Ok(super::read_file(path)?)
}

/// Reads a records CSV as `POST …/records` with `text/csv` does: every bad value is
/// named by its 1-based data row (the header not counted) and column, a record dated
/// after tomorrow (UTC) is refused, and the records are returned in date order whatever
/// the order of the rows (a missing day appended at the end is read in its place).
pub fn read_records_csv(path: &Path) -> Result<Vec<DailyRecord>, SourceError> {
    let bytes = read(path)?;
    let mut records = crate::input::records_from_csv(&bytes).map_err(|e| invalid(path, &e))?;
    if records.is_empty() {
        return Err(SourceError::Invalid {
            path: path.display().to_string(),
            problems: "the file has no records".into(),
        });
    }
    crate::input::check_records_import(&records, chrono::Utc::now().date_naive())
        .map_err(|e| invalid(path, &e))?;
    records.sort_by_key(|r| r.date);
    Ok(records)
}

/// Reads a satellite JSON file as `POST /api/v1/satellites` does (strict JSON, every
/// value checked), naming the field at fault.
pub fn read_satellite_json(path: &Path) -> Result<Satellite, SourceError> {
    let bytes = read(path)?;
    crate::input::satellite_from_json(&bytes).map_err(|e| invalid(path, &e))
}

/// Reads a space-weather CSV as `spinaxis space-weather import` does (the CelesTrak
/// layout; observed days only), naming the row and column at fault.
pub fn read_space_weather_csv(path: &Path) -> Result<Vec<SpaceWeatherPeriod>, SourceError> {
    let bytes = read(path)?;
    let text = String::from_utf8(bytes).map_err(|e| SourceError::Invalid {
        path: path.display().to_string(),
        problems: format!("not UTF-8 text: {e}"),
    })?;
    crate::space_weather::parse_celestrak_csv(&text)
        .map(|f| f.days)
        .map_err(|e| SourceError::Invalid {
            path: path.display().to_string(),
            problems: e.to_string(),
        })
}

fn bundled_satellite(name: &str) -> Result<Satellite, SourceError> {
    crate::bundled::satellite(name).map_err(|_| SourceError::UnknownSatellite(name.to_owned()))
}

fn bundled_weather() -> Result<Vec<SpaceWeatherPeriod>, SourceError> {
    crate::bundled::space_weather().map_err(|e| SourceError::Bundled(e.to_string()))
}

impl DataArgs {
    /// Loads satellite `name` with its records (`need_records`: a command that predicts
    /// needs them; `simulate` does not) and the space weather.
    pub fn load(&self, name: &str, need_records: bool) -> Result<Loaded, SourceError> {
        if let Some(db) = &self.db {
            return load_store(db, name, need_records);
        }
        let satellite = match &self.satellite_file {
            Some(path) => {
                let s = read_satellite_json(path)?;
                if s.name != name {
                    return Err(SourceError::NameMismatch {
                        given: name.to_owned(),
                        in_file: s.name,
                        path: path.display().to_string(),
                    });
                }
                s
            }
            None => bundled_satellite(name)?,
        };
        let records = match &self.records {
            Some(path) => read_records_csv(path)?,
            None if need_records => crate::bundled::records(&satellite.name)
                .map_err(|_| SourceError::NoBundledRecords(satellite.name.clone()))?,
            None => Vec::new(),
        };
        let space_weather = match &self.space_weather {
            Some(path) => read_space_weather_csv(path)?,
            None => bundled_weather()?,
        };
        Ok(Loaded {
            satellite,
            records,
            space_weather,
            element_sets: Vec::new(),
        })
    }
}

/// Reads satellite `name`, its records and the space weather from the database at
/// `path`, opened read-only (nothing is created or migrated).
fn load_store(path: &Path, name: &str, need_records: bool) -> Result<Loaded, SourceError> {
    let fail = |message: String| SourceError::Store {
        path: path.display().to_string(),
        message,
    };
    if path.is_dir() {
        return Err(fail("is a folder, not a database file".into()));
    }
    if !path.is_file() {
        return Err(fail("no such database file".into()));
    }
    let runtime = super::runtime().map_err(SourceError::Runtime)?;
    runtime.block_on(async {
        let store = Store::open_read_only(path)
            .await
            .map_err(|e| fail(e.to_string()))?;
        let result = async {
            let satellite = store.get_satellite(name).await?;
            let run_records = if need_records {
                store.run_records(name, None).await?
            } else {
                crate::store::RunRecords {
                    records: Vec::new(),
                    element_sets: Vec::new(),
                }
            };
            let weather = store.space_weather_periods().await?;
            Ok::<_, StoreError>((satellite, run_records, weather))
        }
        .await;
        store.close().await;
        let (satellite, run_records, weather) = result.map_err(|e| fail(e.to_string()))?;
        let crate::store::RunRecords {
            records,
            element_sets,
        } = run_records;
        if need_records && records.is_empty() {
            return Err(fail(format!("satellite {name:?} has no records")));
        }
        Ok(Loaded {
            satellite,
            records,
            space_weather: weather,
            element_sets,
        })
    })
}
