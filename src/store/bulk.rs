//! Bulk record writes: the rows of one import go in multi-row `INSERT` statements of
//! [`ROWS_PER_STATEMENT`] rows inside the import's one transaction, so a large import
//! holds SQLite's write lock for a short time and other writers wait less (see
//! [`super::sqlite_error`] for the contention policy).

use std::collections::HashSet;

use sqlx::QueryBuilder;

use super::{DATE_FMT, ImportOutcome};
use crate::domain::DailyRecord;

/// Rows per `INSERT` statement (14 bound values each, far below SQLite's 32 766).
pub const ROWS_PER_STATEMENT: usize = 500;

/// Writes `records` of satellite `satellite_id` on `conn` (inside the caller's
/// transaction). `stored` holds the dates already stored; with `replace` those rows are
/// replaced, else the caller has refused the import before. The caller has checked that
/// no date appears twice in `records`.
pub(super) async fn write_records(
    conn: &mut sqlx::SqliteConnection,
    satellite_id: i64,
    records: &[DailyRecord],
    source: &str,
    replace: bool,
    stored: &HashSet<String>,
) -> Result<ImportOutcome, sqlx::Error> {
    let mut outcome = ImportOutcome {
        inserted: 0,
        replaced: 0,
    };
    for chunk in records.chunks(ROWS_PER_STATEMENT) {
        insert_statement(satellite_id, chunk, source, replace)
            .build()
            .execute(&mut *conn)
            .await?;
        let replaced = chunk
            .iter()
            .filter(|r| stored.contains(&r.date.format(DATE_FMT).to_string()))
            .count() as u64;
        outcome.replaced += replaced;
        outcome.inserted += chunk.len() as u64 - replaced;
    }
    Ok(outcome)
}

/// The `INSERT` of `rows` of satellite `satellite_id` into `records`, one `VALUES` tuple
/// a row, each with `source`; with `replace` a row whose (satellite, date) is stored
/// replaces the stored one (its `created_at` is now), else it is a unique violation.
pub(super) fn insert_statement(
    satellite_id: i64,
    rows: &[DailyRecord],
    source: &str,
    replace: bool,
) -> QueryBuilder<sqlx::Sqlite> {
    let mut q = QueryBuilder::<sqlx::Sqlite>::new(
        "INSERT INTO records (satellite_id, date, alpha_deg, delta_deg, w_rpm, sun_aspect_deg, a_m, e, \
         i_deg, raan_deg, argp_deg, mean_anomaly_deg, attitude_manoeuvre, source) ",
    );
    q.push_values(rows, |mut b, r| {
        let el = r.elements;
        b.push_bind(satellite_id)
            .push_bind(r.date.format(DATE_FMT).to_string())
            .push_bind(r.alpha_deg)
            .push_bind(r.delta_deg)
            .push_bind(r.w_rpm)
            .push_bind(r.sun_aspect_deg)
            .push_bind(el.map(|e| e.a_m))
            .push_bind(el.map(|e| e.e))
            .push_bind(el.map(|e| e.i_deg))
            .push_bind(el.map(|e| e.raan_deg))
            .push_bind(el.map(|e| e.argp_deg))
            .push_bind(el.map(|e| e.mean_anomaly_deg))
            .push_bind(i64::from(r.attitude_manoeuvre))
            .push_bind(source.to_owned());
    });
    if replace {
        q.push(
            " ON CONFLICT (satellite_id, date) DO UPDATE SET alpha_deg = excluded.alpha_deg, \
             delta_deg = excluded.delta_deg, w_rpm = excluded.w_rpm, sun_aspect_deg = excluded.sun_aspect_deg, \
             a_m = excluded.a_m, e = excluded.e, i_deg = excluded.i_deg, raan_deg = excluded.raan_deg, \
             argp_deg = excluded.argp_deg, mean_anomaly_deg = excluded.mean_anomaly_deg, \
             attitude_manoeuvre = excluded.attitude_manoeuvre, source = excluded.source, \
             created_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now')",
        );
    }
    q
}
