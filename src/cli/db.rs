//! `spinaxis db backup PATH [--force] [--db PATH]`: an online, consistent copy (see
//! [`crate::store::backup`]).
//!
//! `spinaxis db check [--db PATH]`: the integrity check of the database by the SQLite
//! spinaxis bundles, its foreign-key check and the row count of every table; exit status
//! non-zero when a problem is found. Use it rather than the host's `sqlite3`: Debian's
//! 3.40 reports a false "NULL value in job_runs.run_id" on WITHOUT ROWID tables.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::Access;
use crate::store::StoreError;
use crate::store::check::IntegrityReport;

/// `spinaxis db …`.
#[derive(Debug, Clone, Args)]
pub struct DbArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: DbAction,
    /// SQLite database file (must exist; opened read-only).
    #[arg(
        long,
        global = true,
        env = "SPINAXIS_DB",
        default_value = "spinaxis.db"
    )]
    pub db: PathBuf,
}

/// Database actions.
#[derive(Debug, Clone, Subcommand)]
pub enum DbAction {
    /// Integrity check, foreign-key check and row counts; non-zero exit on problems.
    Check,
    /// A consistent copy of the database while the server runs (`VACUUM INTO`): every
    /// transaction is in it wholly or not at all. Restore: stop the server, replace the
    /// database file by the copy (and delete its `-wal` and `-shm` files), start it.
    Backup {
        /// The copy to write; it must not exist unless `--force`, and it is never the
        /// database itself.
        path: PathBuf,
        /// Replace an existing file at PATH, once the copy is complete (it is written
        /// beside PATH under a temporary name, then renamed over it).
        #[arg(long)]
        force: bool,
    },
}

/// Errors of `spinaxis db`.
#[derive(Debug, thiserror::Error)]
pub enum DbError {
    /// The database file does not exist.
    #[error(transparent)]
    Missing(#[from] super::MissingDatabase),
    /// The database could not be opened or queried.
    #[error("{0}")]
    Store(#[from] StoreError),
    /// The checks found problems (the report is printed first).
    #[error("database check found {0} problem(s)")]
    Problems(usize),
    /// The runtime could not start.
    #[error("starting the runtime: {0}")]
    Runtime(std::io::Error),
    /// The backup target exists and `--force` was not given.
    #[error("{0} exists; pass --force to replace it")]
    TargetExists(PathBuf),
}

/// The report as printed.
pub fn render(path: &std::path::Path, r: &IntegrityReport) -> String {
    let mut out = format!(
        "database {} (checked by the bundled SQLite {}; {} migration(s) applied)\n",
        path.display(),
        r.sqlite_version,
        r.migrations_applied
    );
    out.push_str(&format!("integrity_check: {}\n", r.integrity.join("; ")));
    if r.foreign_key_violations.is_empty() {
        out.push_str("foreign_key_check: ok\n");
    } else {
        for v in &r.foreign_key_violations {
            out.push_str(&format!("foreign_key_check: {v}\n"));
        }
    }
    if r.shared_norad_ids.is_empty() {
        out.push_str("norad_ids: ok\n");
    } else {
        for v in &r.shared_norad_ids {
            out.push_str(&format!("norad_ids: {v} (give each satellite its own)\n"));
        }
    }
    for (table, n) in &r.row_counts {
        out.push_str(&format!("rows\t{table}\t{n}\n"));
    }
    out.push_str(if r.is_ok() {
        "result: ok"
    } else {
        "result: PROBLEMS"
    });
    out
}

/// Runs a database action, printing its report.
pub fn run(args: &DbArgs) -> Result<(), DbError> {
    let runtime = super::runtime().map_err(DbError::Runtime)?;
    let db = super::existing_db(&args.db)?;
    match &args.action {
        DbAction::Backup { path, force } => {
            // The store refuses the database's own files first, then an existing target
            // without --force.
            runtime
                .block_on(super::with_store(db, Access::ReadOnly, async |store| {
                    store.backup_to(path, *force).await
                }))
                .map_err(|e| match e {
                    StoreError::Conflict { .. } => DbError::TargetExists(path.clone()),
                    other => DbError::Store(other),
                })?;
            outln!("backup of {} written to {}", db.display(), path.display());
            Ok(())
        }
        DbAction::Check => {
            let report =
                runtime.block_on(super::with_store(db, Access::ReadOnly, async |store| {
                    store.check().await
                }))?;
            outln!("{}", render(db, &report));
            if report.is_ok() {
                Ok(())
            } else {
                Err(DbError::Problems(report.problems()))
            }
        }
    }
}
