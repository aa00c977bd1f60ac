//! `spinaxis db check`: the database's own integrity checks, run by the SQLite that
//! spinaxis bundles (not the host's `sqlite3`: Debian's 3.40 reports a false
//! "NULL value in job_runs.run_id" on WITHOUT ROWID tables), the foreign-key check and
//! the row count of every table. The file is opened read-only and not migrated.

use std::path::Path;

use serde::Serialize;
use sqlx::Row;
use sqlx::sqlite::{SqliteConnectOptions, SqlitePoolOptions};

use super::{Store, StoreResult};

/// What `PRAGMA integrity_check`, `PRAGMA foreign_key_check` and the row counts found.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct IntegrityReport {
    /// The SQLite version that ran the checks.
    pub sqlite_version: String,
    /// Migrations applied (the schema version).
    pub migrations_applied: i64,
    /// `PRAGMA integrity_check` lines; `["ok"]` when the file is sound.
    pub integrity: Vec<String>,
    /// Each row of `PRAGMA foreign_key_check`: a row whose parent is missing.
    pub foreign_key_violations: Vec<String>,
    /// Each NORAD id that several satellites share, with their names: a database
    /// written before the store refused that (migrations/0011_satellite_norad_ids.sql).
    pub shared_norad_ids: Vec<String>,
    /// Every table (without SQLite's own) and its row count, by name.
    pub row_counts: Vec<(String, i64)>,
}

impl IntegrityReport {
    /// No integrity problem and no foreign-key violation.
    pub fn is_ok(&self) -> bool {
        self.integrity == ["ok"]
            && self.foreign_key_violations.is_empty()
            && self.shared_norad_ids.is_empty()
    }

    /// How many problems were found (an integrity failure counts each of its lines).
    pub fn problems(&self) -> usize {
        usize::from(self.integrity != ["ok"]) * self.integrity.len()
            + self.foreign_key_violations.len()
            + self.shared_norad_ids.len()
    }
}

impl Store {
    /// Opens an existing database read-only for [`Store::check`] (no migration, nothing
    /// created).
    pub async fn open_read_only(path: &Path) -> StoreResult<Store> {
        Self::open_read_only_with_busy_timeout(path, super::sqlite_error::BUSY_TIMEOUT).await
    }

    /// [`Store::open_read_only`] with another busy timeout. The connection sets no journal
    /// mode: nothing of the file changes.
    pub(super) async fn open_read_only_with_busy_timeout(
        path: &Path,
        busy_timeout: std::time::Duration,
    ) -> StoreResult<Store> {
        if path.is_dir() {
            return Err(super::StoreError::NotAFile {
                path: path.to_owned(),
            });
        }
        let options = SqliteConnectOptions::new()
            .filename(path)
            .read_only(true)
            .create_if_missing(false)
            .busy_timeout(busy_timeout);
        let pool = SqlitePoolOptions::new()
            .max_connections(1)
            .connect_with(options)
            .await?;
        Ok(Store::over(pool, busy_timeout))
    }

    /// Runs the integrity checks and counts the rows of every table; another
    /// application's database is [`super::StoreError::NotSpinaxis`], as a start on it.
    pub async fn check(&self) -> StoreResult<IntegrityReport> {
        self.applied_migrations().await?;
        let sqlite_version: String = sqlx::query_scalar("SELECT sqlite_version()")
            .fetch_one(&self.pool)
            .await?;
        let integrity: Vec<String> = sqlx::query_scalar("PRAGMA integrity_check")
            .fetch_all(&self.pool)
            .await?;
        let foreign_key_violations = sqlx::query("PRAGMA foreign_key_check")
            .fetch_all(&self.pool)
            .await?
            .iter()
            .map(|r| {
                let table: String = r.try_get(0).unwrap_or_default();
                let rowid: Option<i64> = r.try_get(1).unwrap_or(None);
                let parent: String = r.try_get(2).unwrap_or_default();
                format!(
                    "{table} row {} refers to a missing {parent} row",
                    rowid.map_or_else(|| "?".to_owned(), |n| n.to_string())
                )
            })
            .collect();
        let shared_norad_ids = sqlx::query_as::<_, (i64, String)>(
            "SELECT norad_id, group_concat(name, ', ') FROM \
             (SELECT norad_id, name FROM satellites WHERE norad_id IS NOT NULL ORDER BY name) \
             GROUP BY norad_id HAVING COUNT(*) > 1 ORDER BY norad_id",
        )
        .fetch_all(&self.pool)
        .await?
        .into_iter()
        .map(|(id, names)| format!("NORAD id {id} is shared by {names}"))
        .collect();
        let tables: Vec<String> = sqlx::query_scalar(
            "SELECT name FROM sqlite_schema WHERE type = 'table' AND name NOT LIKE 'sqlite_%' ORDER BY name",
        )
        .fetch_all(&self.pool)
        .await?;
        let mut row_counts = Vec::with_capacity(tables.len());
        for t in tables {
            let quoted = t.replace('"', "\"\"");
            // The table name comes from the schema itself and is quoted as an identifier.
            let sql = sqlx::AssertSqlSafe(format!("SELECT COUNT(*) FROM \"{quoted}\""));
            let n: i64 = sqlx::query_scalar(sql).fetch_one(&self.pool).await?;
            row_counts.push((t, n));
        }
        let migrations_applied = row_counts
            .iter()
            .find(|(t, _)| t == "_sqlx_migrations")
            .map_or(0, |(_, n)| *n);
        Ok(IntegrityReport {
            sqlite_version,
            migrations_applied,
            integrity,
            foreign_key_violations,
            shared_norad_ids,
            row_counts,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_fresh_database_checks_clean_and_a_dangling_row_is_found() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("db.sqlite");
        let store = Store::open(&path).await.unwrap();
        store.close().await;
        let ro = Store::open_read_only(&path).await.unwrap();
        let report = ro.check().await.unwrap();
        assert!(report.is_ok(), "{report:?}");
        assert!(
            report
                .row_counts
                .iter()
                .any(|(t, n)| t == "records" && *n == 0)
        );
        assert!(report.migrations_applied >= 2, "{report:?}");
        ro.close().await;

        // A record whose satellite is gone (written with foreign keys off).
        let mut conn = <sqlx::SqliteConnection as sqlx::Connection>::connect(&format!(
            "sqlite://{}",
            path.display()
        ))
        .await
        .unwrap();
        sqlx::query("PRAGMA foreign_keys = OFF")
            .execute(&mut conn)
            .await
            .unwrap();
        sqlx::query(
            "INSERT INTO records (satellite_id, date, alpha_deg, delta_deg, w_rpm, source) \
             VALUES (999, '1993-08-05', 1, 2, 3, 'test')",
        )
        .execute(&mut conn)
        .await
        .unwrap();
        drop(conn);
        let ro = Store::open_read_only(&path).await.unwrap();
        let report = ro.check().await.unwrap();
        assert!(!report.is_ok());
        assert_eq!(report.foreign_key_violations.len(), 1, "{report:?}");
        assert!(
            report.foreign_key_violations[0].starts_with("records row"),
            "{report:?}"
        );
    }

    #[tokio::test]
    async fn satellites_sharing_a_norad_id_from_before_the_rule_are_listed() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("db.sqlite");
        let store = Store::open(&path).await.unwrap();
        store.close().await;
        // Two satellites given one NORAD id as a database written before the triggers
        // of migration 0011 could hold them.
        let mut conn = <sqlx::SqliteConnection as sqlx::Connection>::connect(&format!(
            "sqlite://{}",
            path.display()
        ))
        .await
        .unwrap();
        for trigger in [
            "satellites_norad_id_unique_on_insert",
            "satellites_norad_id_unique_on_update",
        ] {
            sqlx::query(sqlx::AssertSqlSafe(format!("DROP TRIGGER {trigger}")))
                .execute(&mut conn)
                .await
                .unwrap();
        }
        drop(conn);
        let store = Store::open(&path).await.unwrap();
        let mut sat = crate::bundled::satellite("SCD1").unwrap();
        sat.norad_id = Some(22490);
        store.create_satellite(&sat).await.unwrap();
        sat.name = "SCD1-copy".into();
        sat.norad_id = Some(1);
        sat.international_designator = None;
        store.create_satellite(&sat).await.unwrap();
        sqlx::query("UPDATE satellites SET norad_id = 22490 WHERE name = 'SCD1-copy'")
            .execute(&store.pool)
            .await
            .unwrap();
        store.close().await;

        let ro = Store::open_read_only(&path).await.unwrap();
        let report = ro.check().await.unwrap();
        assert!(!report.is_ok());
        assert_eq!(report.problems(), 1, "{report:?}");
        assert_eq!(
            report.shared_norad_ids,
            ["NORAD id 22490 is shared by SCD1, SCD1-copy"]
        );
    }

    #[tokio::test]
    async fn a_missing_file_is_an_error_not_a_new_database() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("nope.sqlite");
        assert!(Store::open_read_only(&path).await.is_err());
        assert!(!path.exists());
    }
}
