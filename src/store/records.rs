//! The `records` table: the daily attitude determinations, one per satellite and day.

use chrono::NaiveDate;
use serde::{Deserialize, Serialize};

use super::{
    DATE_FMT, Store, StoreError, StoreResult, is_unique_violation, parse_date, satellite_id,
};
use crate::domain::{DailyRecord, OrbitalElementsDeg};
use crate::rules::alerts::RecordJumpWarning;

/// What a bulk write does with a record whose (satellite, date) is already stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum OnConflict {
    /// Reject the whole import (HTTP 409), writing nothing.
    #[default]
    Error,
    /// Replace the stored record by the new one.
    Replace,
}

/// What a bulk import wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ImportOutcome {
    /// Records that were new.
    pub inserted: u64,
    /// Records that replaced a stored one (only with [`OnConflict::Replace`]).
    pub replaced: u64,
}

/// What [`Store::import_checked_records`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordsImported {
    /// Records new and replaced.
    pub outcome: ImportOutcome,
    /// The satellite's record count after the import.
    pub record_count: i64,
    /// The imported records whose axis or spin rate jumps from a neighbour by more than
    /// the satellite's tolerances without a manoeuvre mark (kept, but said at once), by
    /// date.
    pub warnings: Vec<RecordJumpWarning>,
}

/// Why a records import wrote nothing.
#[derive(Debug, thiserror::Error)]
pub enum RecordsImportError {
    /// The import's rules refused records ([`crate::input::check_records_import`]: none
    /// given, a date after tomorrow), each named by its 1-based row and field.
    #[error("{0}")]
    Refused(#[from] crate::input::InputError),
    /// The store refused (an unknown satellite, dates already stored, …).
    #[error("{0}")]
    Store(#[from] StoreError),
}

/// Which side of a date a neighbouring record lies on.
#[derive(Debug, Clone, Copy)]
enum Side {
    Before,
    After,
}

#[derive(sqlx::FromRow)]
struct RecordRow {
    date: String,
    alpha_deg: f64,
    delta_deg: f64,
    w_rpm: f64,
    sun_aspect_deg: Option<f64>,
    a_m: Option<f64>,
    e: Option<f64>,
    i_deg: Option<f64>,
    raan_deg: Option<f64>,
    argp_deg: Option<f64>,
    mean_anomaly_deg: Option<f64>,
    attitude_manoeuvre: bool,
}

impl RecordRow {
    fn into_domain(self) -> StoreResult<DailyRecord> {
        let date = parse_date(&self.date)?;
        let elements = OrbitalElementsDeg::from_parts([
            self.a_m,
            self.e,
            self.i_deg,
            self.raan_deg,
            self.argp_deg,
            self.mean_anomaly_deg,
        ])
        .map_err(|e| StoreError::Corrupt(format!("record of {date}: {e}")))?;
        Ok(DailyRecord {
            date,
            alpha_deg: self.alpha_deg,
            delta_deg: self.delta_deg,
            w_rpm: self.w_rpm,
            sun_aspect_deg: self.sun_aspect_deg,
            elements,
            attitude_manoeuvre: self.attitude_manoeuvre,
        })
    }
}

/// Inserts or (with `replace`) upserts one record; returns whether a stored record was
/// replaced. With `replace == false` a duplicate surfaces as a unique violation.
pub(super) async fn write_record(
    conn: &mut sqlx::SqliteConnection,
    satellite_id: i64,
    r: &DailyRecord,
    source: &str,
    replace: bool,
) -> Result<bool, sqlx::Error> {
    let existed = if replace {
        sqlx::query_scalar::<_, i64>(
            "SELECT COUNT(*) FROM records WHERE satellite_id = ? AND date = ?",
        )
        .bind(satellite_id)
        .bind(r.date.format(DATE_FMT).to_string())
        .fetch_one(&mut *conn)
        .await?
            > 0
    } else {
        false
    };
    super::bulk::insert_statement(satellite_id, std::slice::from_ref(r), source, replace)
        .build()
        .execute(&mut *conn)
        .await?;
    Ok(existed)
}

impl Store {
    /// A satellite's records with `from <= date <= to` (bounds optional), by date.
    pub async fn list_records(
        &self,
        satellite: &str,
        from: Option<NaiveDate>,
        to: Option<NaiveDate>,
    ) -> StoreResult<Vec<DailyRecord>> {
        let id = satellite_id(&self.pool, satellite).await?;
        let rows: Vec<RecordRow> = sqlx::query_as(
            "SELECT date, alpha_deg, delta_deg, w_rpm, sun_aspect_deg, a_m, e, i_deg, raan_deg, \
             argp_deg, mean_anomaly_deg, attitude_manoeuvre FROM records \
             WHERE satellite_id = ? AND (? IS NULL OR date >= ?) AND (? IS NULL OR date <= ?) \
             ORDER BY date",
        )
        .bind(id)
        .bind(from.map(|d| d.format(DATE_FMT).to_string()))
        .bind(from.map(|d| d.format(DATE_FMT).to_string()))
        .bind(to.map(|d| d.format(DATE_FMT).to_string()))
        .bind(to.map(|d| d.format(DATE_FMT).to_string()))
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(RecordRow::into_domain).collect()
    }

    /// One record of a satellite.
    pub async fn get_record(&self, satellite: &str, date: NaiveDate) -> StoreResult<DailyRecord> {
        let id = satellite_id(&self.pool, satellite).await?;
        let row: Option<RecordRow> = sqlx::query_as(
            "SELECT date, alpha_deg, delta_deg, w_rpm, sun_aspect_deg, a_m, e, i_deg, raan_deg, \
             argp_deg, mean_anomaly_deg, attitude_manoeuvre FROM records \
             WHERE satellite_id = ? AND date = ?",
        )
        .bind(id)
        .bind(date.format(DATE_FMT).to_string())
        .fetch_optional(&self.pool)
        .await?;
        row.ok_or_else(|| StoreError::NotFound {
            entity: "record",
            key: format!("{satellite}/{date}"),
        })?
        .into_domain()
    }

    /// Number of records of a satellite.
    pub async fn count_records(&self, satellite: &str) -> StoreResult<i64> {
        let id = satellite_id(&self.pool, satellite).await?;
        Ok(
            sqlx::query_scalar("SELECT COUNT(*) FROM records WHERE satellite_id = ?")
                .bind(id)
                .fetch_one(&self.pool)
                .await?,
        )
    }

    /// Writes `records` for `satellite` in one transaction: all or nothing. With
    /// [`OnConflict::Error`] any already-stored date fails the whole import with
    /// [`StoreError::RecordsStored`] naming every colliding record.
    pub async fn import_records(
        &self,
        satellite: &str,
        records: &[DailyRecord],
        source: &str,
        on_conflict: OnConflict,
    ) -> StoreResult<ImportOutcome> {
        let (_write, mut tx) = self.begin_write().await?;
        let id = satellite_id(&mut *tx, satellite).await?;
        let stored: Vec<String> =
            sqlx::query_scalar("SELECT date FROM records WHERE satellite_id = ?")
                .bind(id)
                .fetch_all(&mut *tx)
                .await?;
        let stored: std::collections::HashSet<String> = stored.into_iter().collect();
        if on_conflict == OnConflict::Error {
            let clashes: Vec<super::RecordClash> = records
                .iter()
                .enumerate()
                .filter(|(_, r)| stored.contains(&r.date.format(DATE_FMT).to_string()))
                .map(|(index, r)| super::RecordClash {
                    index,
                    date: r.date,
                })
                .collect();
            if !clashes.is_empty() {
                return Err(StoreError::RecordsStored { clashes });
            }
        }
        let replace = on_conflict == OnConflict::Replace;
        let outcome = super::bulk::write_records(&mut tx, id, records, source, replace, &stored)
            .await
            .map_err(|e| {
                if is_unique_violation(&e) {
                    StoreError::Conflict {
                        entity: "record",
                        key: "a date given twice".into(),
                    }
                } else {
                    e.into()
                }
            })?;
        tx.commit().await?;
        Ok(outcome)
    }

    /// A bulk import of records as every way in takes it (`POST …/records`, `spinaxis
    /// records import`), on `records` as [`crate::input::RecordsFormat::read`] gives them
    /// (every value checked): the import's own rules
    /// ([`crate::input::check_records_import`], `today` being the UTC date), then
    /// [`Store::import_records`] all or nothing with `on_conflict`, with the count (the
    /// records stored before, read just before the write, and the new ones) and the
    /// warnings of [`crate::rules::alerts::import_jump_warnings`] (the nightly
    /// `unmarked_jump` rule between each imported record and its neighbours: the stored
    /// record just before and just after it, or another imported one), both read before
    /// the write so that an import that is stored is always answered as stored; `source`
    /// says where they came from (`api:<token name>`, `cli:<file name>`).
    pub async fn import_checked_records(
        &self,
        satellite: &str,
        records: &[DailyRecord],
        source: &str,
        on_conflict: OnConflict,
        today: NaiveDate,
    ) -> Result<RecordsImported, RecordsImportError> {
        crate::input::check_records_import(records, today)?;
        // Everything the answer needs is read before the write, so that nothing can
        // fail once the records are stored (a retry would then meet them as stored).
        let sat = self.get_satellite(satellite).await?;
        let count_before = self.count_records(satellite).await?;
        let window = self.records_after_import(satellite, records).await?;
        let outcome = self
            .import_records(satellite, records, source, on_conflict)
            .await?;
        let imported: std::collections::BTreeSet<NaiveDate> =
            records.iter().map(|r| r.date).collect();
        Ok(RecordsImported {
            record_count: count_before + i64::try_from(outcome.inserted).unwrap_or(i64::MAX),
            warnings: crate::rules::alerts::import_jump_warnings(&sat, &window, &imported),
            outcome,
        })
    }

    /// The records of `satellite` as they will be once `records` are stored (each
    /// replacing a stored one of its date), by date, from the stored record just before
    /// the first imported date to the one just after the last: the window of
    /// [`crate::rules::alerts::import_jump_warnings`].
    async fn records_after_import(
        &self,
        satellite: &str,
        records: &[DailyRecord],
    ) -> StoreResult<Vec<DailyRecord>> {
        let imported: std::collections::BTreeSet<NaiveDate> =
            records.iter().map(|r| r.date).collect();
        let (Some(&first), Some(&last)) = (imported.first(), imported.last()) else {
            return Ok(Vec::new());
        };
        let mut window: Vec<DailyRecord> = self
            .list_records(satellite, Some(first), Some(last))
            .await?
            .into_iter()
            .filter(|r| !imported.contains(&r.date))
            .collect();
        window.extend(records.iter().cloned());
        window.extend(
            self.neighbour_record(satellite, first, Side::Before)
                .await?,
        );
        window.extend(self.neighbour_record(satellite, last, Side::After).await?);
        window.sort_by_key(|r| r.date);
        Ok(window)
    }

    /// The stored record of `satellite` nearest to `date` on `side` of it (not on it).
    async fn neighbour_record(
        &self,
        satellite: &str,
        date: NaiveDate,
        side: Side,
    ) -> StoreResult<Option<DailyRecord>> {
        let id = satellite_id(&self.pool, satellite).await?;
        let sql = match side {
            Side::Before => {
                "SELECT date, alpha_deg, delta_deg, w_rpm, sun_aspect_deg, a_m, e, i_deg, \
                 raan_deg, argp_deg, mean_anomaly_deg, attitude_manoeuvre FROM records \
                 WHERE satellite_id = ? AND date < ? ORDER BY date DESC LIMIT 1"
            }
            Side::After => {
                "SELECT date, alpha_deg, delta_deg, w_rpm, sun_aspect_deg, a_m, e, i_deg, \
                 raan_deg, argp_deg, mean_anomaly_deg, attitude_manoeuvre FROM records \
                 WHERE satellite_id = ? AND date > ? ORDER BY date LIMIT 1"
            }
        };
        let row: Option<RecordRow> = sqlx::query_as(sql)
            .bind(id)
            .bind(date.format(DATE_FMT).to_string())
            .fetch_optional(&self.pool)
            .await?;
        row.map(RecordRow::into_domain).transpose()
    }

    /// Creates or replaces the record of `satellite` on `record.date`; returns true when
    /// it was created.
    pub async fn put_record(
        &self,
        satellite: &str,
        record: &DailyRecord,
        source: &str,
    ) -> StoreResult<bool> {
        let (_write, mut tx) = self.begin_write().await?;
        let id = satellite_id(&mut *tx, satellite).await?;
        let replaced = write_record(&mut tx, id, record, source, true).await?;
        tx.commit().await?;
        Ok(!replaced)
    }

    /// Deletes one record.
    pub async fn delete_record(&self, satellite: &str, date: NaiveDate) -> StoreResult<()> {
        let id = satellite_id(&self.pool, satellite).await?;
        let _write = self.write_permit().await?;
        let result = sqlx::query("DELETE FROM records WHERE satellite_id = ? AND date = ?")
            .bind(id)
            .bind(date.format(DATE_FMT).to_string())
            .execute(&self.pool)
            .await?;
        if result.rows_affected() == 0 {
            return Err(StoreError::NotFound {
                entity: "record",
                key: format!("{satellite}/{date}"),
            });
        }
        Ok(())
    }
}
