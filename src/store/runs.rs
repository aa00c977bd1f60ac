//! The `prediction_runs` and `prediction_rows` tables: stored runs of the engine.

use chrono::NaiveDate;
use serde::Serialize;

use crate::predict::{Mode, PredictionRow};

use super::{
    DATE_FMT, NO_LIMIT, Page, PageRequest, Store, StoreError, StoreResult, parse_date, parse_json,
    parse_opt_date, satellite_id,
};

/// A run to be stored.
#[derive(Debug, Clone)]
pub struct NewRun {
    /// The satellite's name.
    pub satellite: String,
    /// The satellite's row as the run's inputs were read ([`Store::satellite_row_id`]):
    /// the run is refused ([`StoreError::NotFound`]) when the name now names another row
    /// (the satellite was deleted and created again while the run was computed), so that
    /// no run computed from a deleted satellite's records lands in a new one. `None`
    /// stores into whatever satellite holds the name.
    pub satellite_row: Option<i64>,
    /// The prediction mode.
    pub mode: Mode,
    /// The model variant, e.g. "seed001".
    pub model: String,
    /// The request and the engine's options (JSON).
    pub parameters: serde_json::Value,
    /// First date of the requested range, if any.
    pub from_date: Option<NaiveDate>,
    /// Last date of the requested range, if any.
    pub to_date: Option<NaiveDate>,
    /// Forecast days past the last record.
    pub horizon_days: u32,
    /// The engine's summary (JSON).
    pub summary: serde_json::Value,
    /// The engine's metadata (JSON), e.g. how orbital elements were derived.
    pub metadata: serde_json::Value,
    /// The rows, in order.
    pub rows: Vec<PredictionRow>,
    /// The prediction job of the runner of long computations that computed the run
    /// (`crate::api::work_jobs`; `None` for a nightly job's runs, which its own row keeps,
    /// and the command line's): a start's recovery ends that job succeeded with this run
    /// when its process was killed after storing the run and before storing its end
    /// ([`Store::run_of_work_job`]). At most one run per job.
    pub work_job_id: Option<String>,
}

/// A stored run without its rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunHeader {
    /// The run's id.
    pub id: i64,
    /// The satellite's name.
    pub satellite: String,
    /// The prediction mode (serialised in the database/API spelling).
    #[serde(with = "crate::predict::mode::stored")]
    pub mode: Mode,
    /// The model variant.
    pub model: String,
    /// The request and the engine's options.
    pub parameters: serde_json::Value,
    /// First date of the requested range, if any.
    pub from_date: Option<NaiveDate>,
    /// Last date of the requested range, if any.
    pub to_date: Option<NaiveDate>,
    /// Forecast days past the last record.
    pub horizon_days: u32,
    /// "running", "succeeded" or "failed".
    pub status: String,
    /// The engine's summary, once the run succeeded.
    pub summary: Option<serde_json::Value>,
    /// The engine's metadata.
    pub metadata: Option<serde_json::Value>,
    /// When the run was stored (UTC).
    pub created_at: String,
    /// Number of rows.
    pub row_count: i64,
}

/// A stored run with its rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StoredRun {
    /// The run's header.
    #[serde(flatten)]
    pub header: RunHeader,
    /// Its rows, in order.
    pub rows: Vec<PredictionRow>,
}

#[derive(sqlx::FromRow)]
struct RunRow {
    id: i64,
    satellite: String,
    mode: String,
    model: String,
    parameters: String,
    from_date: Option<String>,
    to_date: Option<String>,
    horizon_days: i64,
    status: String,
    summary: Option<String>,
    metadata: Option<String>,
    created_at: String,
    row_count: i64,
}

impl RunRow {
    fn into_header(self) -> StoreResult<RunHeader> {
        Ok(RunHeader {
            id: self.id,
            satellite: self.satellite,
            mode: Mode::from_stored(&self.mode).map_err(StoreError::Corrupt)?,
            model: self.model,
            parameters: parse_json(&self.parameters)?,
            from_date: parse_opt_date(self.from_date)?,
            to_date: parse_opt_date(self.to_date)?,
            horizon_days: u32::try_from(self.horizon_days)
                .map_err(|_| StoreError::Corrupt(format!("horizon_days {}", self.horizon_days)))?,
            status: self.status,
            summary: self.summary.as_deref().map(parse_json).transpose()?,
            metadata: self.metadata.as_deref().map(parse_json).transpose()?,
            created_at: self.created_at,
            row_count: self.row_count,
        })
    }
}

/// `SELECT <run header columns> FROM prediction_runs r JOIN satellites s <tail>`.
macro_rules! run_select {
    ($tail:literal $(,)?) => {
        concat!(
            "SELECT r.id, s.name AS satellite, r.mode, r.model, r.parameters, r.from_date, ",
            "r.to_date, r.horizon_days, r.status, r.summary, r.metadata, r.created_at, ",
            "(SELECT COUNT(*) FROM prediction_rows p WHERE p.run_id = r.id) AS row_count ",
            "FROM prediction_runs r JOIN satellites s ON s.id = r.satellite_id ",
            $tail
        )
    };
}

/// A satellite's runs with an id below the cursor, newest first, at most the limit.
pub(super) const RUNS_PAGE_SQL: &str =
    run_select!("WHERE r.satellite_id = ? AND r.id < ? ORDER BY r.id DESC LIMIT ?");

/// [`RUNS_PAGE_SQL`] of one mode (bound after the satellite).
pub(super) const RUNS_OF_MODE_PAGE_SQL: &str =
    run_select!("WHERE r.satellite_id = ? AND r.mode = ? AND r.id < ? ORDER BY r.id DESC LIMIT ?");

/// A `prediction_rows` row: the engine's [`PredictionRow`] as stored, its date as text.
#[derive(sqlx::FromRow)]
struct PredictionRowRow {
    date: String,
    alpha_deg: f64,
    delta_deg: f64,
    w_rpm: f64,
    sun_aspect_deg: f64,
    rec_alpha_deg: Option<f64>,
    rec_delta_deg: Option<f64>,
    rec_w_rpm: Option<f64>,
    rec_sun_aspect_deg: Option<f64>,
    rec_axis_sun_aspect_deg: Option<f64>,
    d_alpha_deg: Option<f64>,
    d_delta_deg: Option<f64>,
    d_w_rpm: Option<f64>,
    d_sun_aspect_deg: Option<f64>,
    pointing_error_deg: Option<f64>,
    manoeuvre: bool,
    sun_aspect_out_of_band: bool,
    pointing_error_exceeded: bool,
    spin_rate_error_exceeded: bool,
    record_sun_aspect_inconsistent: bool,
    axis_cone_90_deg: Option<f64>,
    w_sigma_rpm: Option<f64>,
    sun_aspect_sigma_deg: Option<f64>,
    sun_aspect_out_of_band_probability: Option<f64>,
    axis_cov_east_rad2: Option<f64>,
    axis_cov_east_north_rad2: Option<f64>,
    axis_cov_north_rad2: Option<f64>,
}

impl PredictionRowRow {
    fn into_row(self) -> StoreResult<PredictionRow> {
        Ok(PredictionRow {
            date: parse_date(&self.date)?,
            alpha_deg: self.alpha_deg,
            delta_deg: self.delta_deg,
            w_rpm: self.w_rpm,
            sun_aspect_deg: self.sun_aspect_deg,
            rec_alpha_deg: self.rec_alpha_deg,
            rec_delta_deg: self.rec_delta_deg,
            rec_w_rpm: self.rec_w_rpm,
            rec_sun_aspect_deg: self.rec_sun_aspect_deg,
            rec_axis_sun_aspect_deg: self.rec_axis_sun_aspect_deg,
            d_alpha_deg: self.d_alpha_deg,
            d_delta_deg: self.d_delta_deg,
            d_w_rpm: self.d_w_rpm,
            d_sun_aspect_deg: self.d_sun_aspect_deg,
            pointing_error_deg: self.pointing_error_deg,
            manoeuvre: self.manoeuvre,
            sun_aspect_out_of_band: self.sun_aspect_out_of_band,
            pointing_error_exceeded: self.pointing_error_exceeded,
            spin_rate_error_exceeded: self.spin_rate_error_exceeded,
            record_sun_aspect_inconsistent: self.record_sun_aspect_inconsistent,
            axis_cone_90_deg: self.axis_cone_90_deg,
            w_sigma_rpm: self.w_sigma_rpm,
            sun_aspect_sigma_deg: self.sun_aspect_sigma_deg,
            sun_aspect_out_of_band_probability: self.sun_aspect_out_of_band_probability,
            axis_cov_east_rad2: self.axis_cov_east_rad2,
            axis_cov_east_north_rad2: self.axis_cov_east_north_rad2,
            axis_cov_north_rad2: self.axis_cov_north_rad2,
        })
    }
}

impl Store {
    /// Stores a succeeded run and its rows in one transaction; returns its id.
    pub async fn insert_run(&self, run: &NewRun) -> StoreResult<i64> {
        let (_write, mut tx) = self.begin_write().await?;
        let sat = satellite_row_as_read(&mut tx, &run.satellite, run.satellite_row).await?;
        let id = insert_run_rows(&mut tx, sat, run).await?;
        tx.commit().await?;
        self.runs_changed();
        Ok(id)
    }

    /// The id of the run the job of the runner `work_job_id` stored, if it stored one
    /// ([`NewRun::work_job_id`]).
    pub async fn run_of_work_job(&self, work_job_id: &str) -> StoreResult<Option<i64>> {
        Ok(
            sqlx::query_scalar("SELECT id FROM prediction_runs WHERE work_job_id = ?")
                .bind(work_job_id.to_owned())
                .fetch_optional(&self.pool)
                .await?,
        )
    }

    async fn run_rows(&self, run_id: i64) -> StoreResult<Vec<PredictionRow>> {
        let rows: Vec<PredictionRowRow> = sqlx::query_as(
            "SELECT date, alpha_deg, delta_deg, w_rpm, sun_aspect_deg, rec_alpha_deg, rec_delta_deg, \
             rec_w_rpm, rec_sun_aspect_deg, rec_axis_sun_aspect_deg, d_alpha_deg, d_delta_deg, d_w_rpm, \
             d_sun_aspect_deg, pointing_error_deg, manoeuvre, sun_aspect_out_of_band, \
             pointing_error_exceeded, spin_rate_error_exceeded, record_sun_aspect_inconsistent, \
             axis_cone_90_deg, w_sigma_rpm, sun_aspect_sigma_deg, sun_aspect_out_of_band_probability, \
             axis_cov_east_rad2, axis_cov_east_north_rad2, axis_cov_north_rad2 \
             FROM prediction_rows WHERE run_id = ? ORDER BY seq",
        )
        .bind(run_id)
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(PredictionRowRow::into_row).collect()
    }

    /// One run with its rows.
    pub async fn get_run(&self, id: i64) -> StoreResult<StoredRun> {
        let sql: &'static str = run_select!("WHERE r.id = ?");
        let row: Option<RunRow> = sqlx::query_as(sql)
            .bind(id)
            .fetch_optional(&self.pool)
            .await?;
        let header = row
            .ok_or_else(|| StoreError::NotFound {
                entity: "run",
                key: id.to_string(),
            })?
            .into_header()?;
        let rows = self.run_rows(id).await?;
        Ok(StoredRun { header, rows })
    }

    /// A satellite's runs, newest first, without rows.
    pub async fn list_runs(&self, satellite: &str) -> StoreResult<Vec<RunHeader>> {
        self.run_headers(satellite, None, i64::MAX, NO_LIMIT).await
    }

    /// A page of a satellite's runs (of one mode when given), newest first, without rows:
    /// one range search of `prediction_runs_by_satellite` (migration 0010), of
    /// `prediction_runs_latest` for one mode.
    pub async fn runs_page(
        &self,
        satellite: &str,
        mode: Option<Mode>,
        page: PageRequest,
    ) -> StoreResult<Page<RunHeader>> {
        let rows = self
            .run_headers(satellite, mode, page.before_id(), page.fetch())
            .await?;
        Ok(page.page(rows, |r| r.id))
    }

    /// At most `limit` runs of `satellite` (in `mode` when given) with an id below
    /// `before`, newest first.
    async fn run_headers(
        &self,
        satellite: &str,
        mode: Option<Mode>,
        before: i64,
        limit: i64,
    ) -> StoreResult<Vec<RunHeader>> {
        let id = satellite_id(&self.pool, satellite).await?;
        let query = match mode {
            None => sqlx::query_as(RUNS_PAGE_SQL).bind(id),
            Some(mode) => sqlx::query_as(RUNS_OF_MODE_PAGE_SQL)
                .bind(id)
                .bind(mode.stored_name()),
        };
        let rows: Vec<RunRow> = query.bind(before).bind(limit).fetch_all(&self.pool).await?;
        rows.into_iter().map(RunRow::into_header).collect()
    }

    /// The latest succeeded run of a satellite in `mode`, with its rows; `None` when the
    /// satellite has no such run. The latest is the run computed from the latest record
    /// (its last day with a record), then the one whose last predicted day is the latest,
    /// then the last stored: an earlier night caught up after a later one, an analysis run
    /// over an old span, or a long-horizon run from an older record is not the latest.
    pub async fn latest_run(&self, satellite: &str, mode: Mode) -> StoreResult<Option<StoredRun>> {
        let id = satellite_id(&self.pool, satellite).await?;
        let sql: &'static str = run_select!(
            "WHERE r.satellite_id = ? AND r.mode = ? AND r.status = 'succeeded' \
             ORDER BY r.last_record_date DESC, r.last_date DESC, r.id DESC LIMIT 1",
        );
        let row: Option<RunRow> = sqlx::query_as(sql)
            .bind(id)
            .bind(mode.stored_name())
            .fetch_optional(&self.pool)
            .await?;
        match row {
            None => Ok(None),
            Some(row) => {
                let header = row.into_header()?;
                let rows = self.run_rows(header.id).await?;
                Ok(Some(StoredRun { header, rows }))
            }
        }
    }

    /// The id of the latest succeeded run of `satellite` in `mode` (as
    /// [`Store::latest_run`]; one indexed query: the API uses it to validate its cache of
    /// serialized predictions).
    pub async fn latest_run_id(&self, satellite: &str, mode: Mode) -> StoreResult<Option<i64>> {
        let row: Option<(i64, Option<i64>)> = sqlx::query_as(
            "SELECT s.id, (SELECT r.id FROM prediction_runs r WHERE r.satellite_id = s.id \
             AND r.mode = ? AND r.status = 'succeeded' \
             ORDER BY r.last_record_date DESC, r.last_date DESC, r.id DESC \
             LIMIT 1) FROM satellites s WHERE s.name = ?",
        )
        .bind(mode.stored_name())
        .bind(satellite.to_owned())
        .fetch_optional(&self.pool)
        .await?;
        match row {
            None => Err(StoreError::NotFound {
                entity: "satellite",
                key: satellite.to_owned(),
            }),
            Some((_, id)) => Ok(id),
        }
    }
}

/// The satellite's row id inside a transaction, refused as [`StoreError::NotFound`] when
/// `expected` is given and the name now names another row (the satellite was deleted, and
/// perhaps created again, after the caller read its inputs).
pub(super) async fn satellite_row_as_read(
    conn: &mut sqlx::SqliteConnection,
    name: &str,
    expected: Option<i64>,
) -> StoreResult<i64> {
    let sat = satellite_id(&mut *conn, name).await?;
    if expected.is_some_and(|row| row != sat) {
        return Err(StoreError::NotFound {
            entity: "satellite",
            key: name.to_owned(),
        });
    }
    Ok(sat)
}

/// Inserts a run of satellite row `sat` and its rows inside the caller's transaction;
/// returns the run's id.
pub(super) async fn insert_run_rows(
    conn: &mut sqlx::SqliteConnection,
    sat: i64,
    run: &NewRun,
) -> StoreResult<i64> {
    let id: i64 = sqlx::query_scalar(
        "INSERT INTO prediction_runs (satellite_id, mode, model, parameters, from_date, to_date, \
         horizon_days, status, summary, metadata, last_date, last_record_date, work_job_id) \
         VALUES (?, ?, ?, ?, ?, ?, ?, 'succeeded', ?, ?, ?, ?, ?) RETURNING id",
    )
    .bind(sat)
    .bind(run.mode.stored_name())
    .bind(run.model.clone())
    .bind(run.parameters.to_string())
    .bind(run.from_date.map(|d| d.format(DATE_FMT).to_string()))
    .bind(run.to_date.map(|d| d.format(DATE_FMT).to_string()))
    .bind(i64::from(run.horizon_days))
    .bind(run.summary.to_string())
    .bind(run.metadata.to_string())
    .bind(
        run.rows
            .iter()
            .map(|r| r.date)
            .max()
            .map(|d| d.format(DATE_FMT).to_string()),
    )
    .bind(
        run.rows
            .iter()
            .filter(|r| r.rec_alpha_deg.is_some())
            .map(|r| r.date)
            .max()
            .map(|d| d.format(DATE_FMT).to_string()),
    )
    .bind(run.work_job_id.clone())
    .fetch_one(&mut *conn)
    .await?;
    for (seq, r) in run.rows.iter().enumerate() {
        sqlx::query(
            "INSERT INTO prediction_rows (run_id, seq, date, alpha_deg, delta_deg, w_rpm, \
             sun_aspect_deg, rec_alpha_deg, rec_delta_deg, rec_w_rpm, rec_sun_aspect_deg, \
             rec_axis_sun_aspect_deg, d_alpha_deg, d_delta_deg, d_w_rpm, d_sun_aspect_deg, \
             pointing_error_deg, manoeuvre, sun_aspect_out_of_band, pointing_error_exceeded, \
             spin_rate_error_exceeded, record_sun_aspect_inconsistent, axis_cone_90_deg, \
             w_sigma_rpm, sun_aspect_sigma_deg, sun_aspect_out_of_band_probability, \
             axis_cov_east_rad2, axis_cov_east_north_rad2, axis_cov_north_rad2) \
             VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, \
             ?, ?, ?, ?, ?, ?, ?)",
        )
        .bind(id)
        .bind(seq as i64)
        .bind(r.date.format(DATE_FMT).to_string())
        .bind(r.alpha_deg)
        .bind(r.delta_deg)
        .bind(r.w_rpm)
        .bind(r.sun_aspect_deg)
        .bind(r.rec_alpha_deg)
        .bind(r.rec_delta_deg)
        .bind(r.rec_w_rpm)
        .bind(r.rec_sun_aspect_deg)
        .bind(r.rec_axis_sun_aspect_deg)
        .bind(r.d_alpha_deg)
        .bind(r.d_delta_deg)
        .bind(r.d_w_rpm)
        .bind(r.d_sun_aspect_deg)
        .bind(r.pointing_error_deg)
        .bind(r.manoeuvre)
        .bind(r.sun_aspect_out_of_band)
        .bind(r.pointing_error_exceeded)
        .bind(r.spin_rate_error_exceeded)
        .bind(r.record_sun_aspect_inconsistent)
        .bind(r.axis_cone_90_deg)
        .bind(r.w_sigma_rpm)
        .bind(r.sun_aspect_sigma_deg)
        .bind(r.sun_aspect_out_of_band_probability)
        .bind(r.axis_cov_east_rad2)
        .bind(r.axis_cov_east_north_rad2)
        .bind(r.axis_cov_north_rad2)
        .execute(&mut *conn)
        .await?;
    }
    Ok(id)
}
