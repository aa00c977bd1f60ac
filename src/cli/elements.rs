//! `spinaxis elements import|list`: a satellite's orbital element sets (two-line
//! element sets or CCSDS OMM in KVN, XML or JSON) in the store, as the API's
//! `POST /api/v1/satellites/{name}/elements` takes them.

use std::path::PathBuf;

use clap::{Args, Subcommand, ValueEnum};

use super::Access;
use crate::elements::{ElementFormat, ElementsError};
use crate::store::{Store, StoreError};

/// `spinaxis elements …`.
#[derive(Debug, Clone, Args)]
pub struct ElementsArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: ElementsAction,
    /// The database, which must exist.
    #[command(flatten)]
    pub database: super::ExistingDatabase,
}

/// The encodings `--format` names (default: recognised from the file's first lines).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// Two-line element sets, with or without name lines.
    Tle,
    /// CCSDS OMM, keyword = value.
    OmmKvn,
    /// CCSDS OMM, XML.
    OmmXml,
    /// OMM keywords as JSON (object or array).
    OmmJson,
}

impl From<FormatArg> for ElementFormat {
    fn from(f: FormatArg) -> Self {
        match f {
            FormatArg::Tle => ElementFormat::Tle,
            FormatArg::OmmKvn => ElementFormat::OmmKvn,
            FormatArg::OmmXml => ElementFormat::OmmXml,
            FormatArg::OmmJson => ElementFormat::OmmJson,
        }
    }
}

/// Element-set actions.
#[derive(Debug, Clone, Subcommand)]
pub enum ElementsAction {
    /// Import every element set of FILE for a satellite (all or nothing).
    Import {
        /// The satellite (as stored).
        #[arg(long)]
        satellite: String,
        /// The file's encoding; by default JSON (`{`/`[`), XML (`<`), KVN (a
        /// `CCSDS_OMM_VERS` line) or else TLE.
        #[arg(long, value_enum)]
        format: Option<FormatArg>,
        /// The file of element sets.
        file: PathBuf,
    },
    /// List a satellite's element sets (epoch, NORAD id, object name, format, source,
    /// international designator).
    List {
        /// The satellite (as stored).
        #[arg(long)]
        satellite: String,
    },
    /// Delete one of a satellite's element sets, named by its epoch as `list` prints it
    /// (a set of another object, or a wrong one that no import of that epoch replaces).
    Delete {
        /// The satellite (as stored).
        #[arg(long)]
        satellite: String,
        /// The set's epoch, `YYYY-MM-DDTHH:MM:SS.ffffff` (UTC) as `list` prints it.
        #[arg(long, value_parser = parse_epoch)]
        epoch: chrono::NaiveDateTime,
    },
}

fn parse_epoch(s: &str) -> Result<chrono::NaiveDateTime, String> {
    crate::store::element_sets::parse_epoch_text(s)
        .ok_or_else(|| format!("'{s}' is not an epoch YYYY-MM-DDTHH:MM:SS.ffffff (UTC)"))
}

/// Errors of `spinaxis elements`.
#[derive(Debug, thiserror::Error)]
pub enum ElementsCliError {
    /// The database file does not exist.
    #[error(transparent)]
    Missing(#[from] super::MissingDatabase),
    /// An input file could not be read.
    #[error(transparent)]
    Read(#[from] super::UnreadableFile),
    /// The file's element sets were refused (nothing written).
    #[error("{path}: {source}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The line or field at fault.
        source: ElementsError,
    },
    /// The store refused.
    #[error("{0}")]
    Store(#[from] StoreError),
    /// The runtime could not start.
    #[error("starting the runtime: {0}")]
    Runtime(std::io::Error),
}

/// Runs an element-set action.
pub fn run(args: &ElementsArgs) -> Result<(), ElementsCliError> {
    let db = super::existing_db(&args.database.db)?;
    let runtime = super::runtime().map_err(ElementsCliError::Runtime)?;
    runtime.block_on(super::with_store::<_, ElementsCliError>(
        db,
        Access::Migrated,
        async |store| match &args.action {
            ElementsAction::Import {
                satellite,
                format,
                file,
            } => import(store, satellite, *format, file).await,
            ElementsAction::List { satellite } => {
                let sets = store.list_element_sets(satellite).await?;
                outln!("epoch\tnorad_id\tobject_name\tformat\tsource\tinternational_designator");
                for s in sets {
                    outln!(
                        "{}\t{}\t{}\t{}\t{}\t{}",
                        crate::store::element_sets::epoch_text(&s.epoch),
                        s.norad_id,
                        s.object_name.as_deref().unwrap_or(""),
                        s.format.as_str(),
                        s.source,
                        s.international_designator().unwrap_or_default()
                    );
                }
                Ok(())
            }
            ElementsAction::Delete { satellite, epoch } => {
                store.delete_element_set(satellite, epoch).await?;
                outln!(
                    "{satellite}: element set of epoch {} deleted",
                    crate::store::element_sets::epoch_text(epoch)
                );
                Ok(())
            }
        },
    ))
}

async fn import(
    store: &Store,
    satellite: &str,
    format: Option<FormatArg>,
    file: &std::path::Path,
) -> Result<(), ElementsCliError> {
    let text = super::read_text(file)?;
    store.get_satellite(satellite).await?;
    let format = format.map_or_else(|| ElementFormat::sniff(&text), ElementFormat::from);
    let sets =
        crate::elements::parse(&text, format, &super::file_source(file)).map_err(|source| {
            ElementsCliError::Parse {
                path: file.to_owned(),
                source,
            }
        })?;
    let written = store.put_element_sets(satellite, &sets).await?;
    let repeated = match written.repeated {
        0 => String::new(),
        n => format!(", {n} repeated in the file (taken once)"),
    };
    outln!(
        "{satellite}: {} element set(s) from {} ({}): {} new, {} replaced{repeated}",
        sets.len(),
        file.display(),
        format.as_str(),
        written.inserted,
        written.replaced
    );
    Ok(())
}
