//! The schema migrations, embedded in the binary so `spinaxis serve` needs no files
//! beside it.
//!
//! Each file in `migrations/` is listed here once, in order (`include_str!` makes the
//! build track its contents). Migrations are forward-only: a landed file is never edited
//! (sqlx checks its checksum and refuses to start on a mismatch); add `0002_….sql` and a
//! line below instead.

use std::borrow::Cow;
use std::future::Future;
use std::pin::Pin;

use sqlx::error::BoxDynError;
use sqlx::migrate::{Migration, MigrationSource, MigrationType, Migrator};

/// (version, description, SQL) of every migration, in order.
const MIGRATIONS: &[(i64, &str, &str)] = &[
    (1, "init", include_str!("../../migrations/0001_init.sql")),
    (2, "jobs", include_str!("../../migrations/0002_jobs.sql")),
    (
        3,
        "job_leases",
        include_str!("../../migrations/0003_job_leases.sql"),
    ),
    (
        4,
        "element_sets",
        include_str!("../../migrations/0004_element_sets.sql"),
    ),
    (
        5,
        "prediction_uncertainty",
        include_str!("../../migrations/0005_prediction_uncertainty.sql"),
    ),
    (
        6,
        "filter_passes",
        include_str!("../../migrations/0006_filter_passes.sql"),
    ),
    (
        7,
        "work_jobs",
        include_str!("../../migrations/0007_work_jobs.sql"),
    ),
    (
        8,
        "satellite_ids",
        include_str!("../../migrations/0008_satellite_ids.sql"),
    ),
    (
        9,
        "alert_acknowledgement",
        include_str!("../../migrations/0009_alert_acknowledgement.sql"),
    ),
    (
        10,
        "list_paging",
        include_str!("../../migrations/0010_list_paging.sql"),
    ),
    (
        11,
        "satellite_norad_ids",
        include_str!("../../migrations/0011_satellite_norad_ids.sql"),
    ),
    (
        12,
        "satellite_international_designators",
        include_str!("../../migrations/0012_satellite_international_designators.sql"),
    ),
    (
        13,
        "latest_run_by_last_day",
        include_str!("../../migrations/0013_latest_run_by_last_day.sql"),
    ),
    (
        14,
        "job_requests",
        include_str!("../../migrations/0014_job_requests.sql"),
    ),
    (
        15,
        "acknowledged_last_date",
        include_str!("../../migrations/0015_acknowledged_last_date.sql"),
    ),
    (
        16,
        "alert_spin_rate_margins",
        include_str!("../../migrations/0016_alert_spin_rate_margins.sql"),
    ),
    (
        17,
        "forecasts_by_model",
        include_str!("../../migrations/0017_forecasts_by_model.sql"),
    ),
    (
        18,
        "latest_run_by_last_record",
        include_str!("../../migrations/0018_latest_run_by_last_record.sql"),
    ),
];

/// First line of a migration that sqlx must not wrap in a transaction (one that changes
/// `PRAGMA foreign_keys`, which is a no-op inside a transaction).
const NO_TRANSACTION: &str = "-- no-transaction";

/// The embedded migrations as an sqlx migration source.
#[derive(Debug)]
struct Embedded;

impl MigrationSource<'static> for Embedded {
    fn resolve(
        self,
    ) -> Pin<Box<dyn Future<Output = Result<Vec<Migration>, BoxDynError>> + Send + 'static>> {
        Box::pin(async {
            Ok(MIGRATIONS
                .iter()
                .map(|&(version, description, sql)| {
                    Migration::new(
                        version,
                        Cow::Borrowed(description),
                        MigrationType::Simple,
                        sqlx::SqlSafeStr::into_sql_str(sql),
                        // As sqlx's own file source: a first line `-- no-transaction`
                        // runs the file outside a transaction (it opens its own).
                        sql.starts_with(NO_TRANSACTION),
                    )
                })
                .collect())
        })
    }
}

/// A migrator over the embedded migrations.
pub async fn migrator() -> Result<Migrator, sqlx::migrate::MigrateError> {
    Migrator::new(Embedded).await
}

#[cfg(test)]
mod tests {
    use super::MIGRATIONS;

    /// Every file in `migrations/` is embedded, in version order, with nothing missing.
    #[test]
    fn every_migration_file_is_embedded_in_order() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/migrations");
        let mut files: Vec<String> = std::fs::read_dir(dir)
            .expect("migrations dir")
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".sql"))
            .collect();
        files.sort();
        assert_eq!(files.len(), MIGRATIONS.len(), "files {files:?}");
        for (file, &(version, description, _)) in files.iter().zip(MIGRATIONS) {
            assert_eq!(file, &format!("{version:04}_{description}.sql"));
        }
    }
}
