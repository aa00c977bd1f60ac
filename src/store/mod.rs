//! The SQLite store: every SQL statement of spinaxis lives in this module.
//!
//! Typed rows go in and domain types ([`Satellite`], [`DailyRecord`]) come out. The
//! database runs in WAL mode with foreign keys on; every multi-row write is one
//! `BEGIN IMMEDIATE` transaction, so a bulk import with any bad row writes nothing and
//! two concurrent writers serialize instead of failing half-way.
//!
//! Storage conventions (see `migrations/0001_init.sql`): a record's `date` is the
//! calendar day `YYYY-MM-DD` whose 00:00 UTC is its epoch; timestamps are
//! `YYYY-MM-DDTHH:MM:SSZ` (UTC); booleans are 0/1; JSON documents are TEXT.

mod bulk;
pub mod check;
pub mod jobs;
mod migrations;
pub mod sqlite_error;

use std::path::Path;
use std::str::FromStr;

use chrono::{NaiveDate, NaiveDateTime};
use serde::{Deserialize, Serialize};
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use sqlx::{Row, SqlitePool};

use crate::domain::{DailyRecord, OrbitalElementsDeg, Satellite};

/// Date format of `records.date`, `space_weather.date` and run ranges.
const DATE_FMT: &str = "%Y-%m-%d";
/// Date-time format of `satellites.reference_epoch_utc`.
const EPOCH_FMT: &str = "%Y-%m-%dT%H:%M:%S";

/// Errors of the store. The HTTP layer maps them to status codes; the `Database`
/// variant's text is logged, never sent to a client.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The named entity does not exist.
    #[error("{entity} '{key}' not found")]
    NotFound {
        /// What was looked up ("satellite", "record", "run", "token").
        entity: &'static str,
        /// The key that was not found.
        key: String,
    },
    /// A unique key is already taken.
    #[error("{entity} '{key}' already exists")]
    Conflict {
        /// What collided ("satellite", "record", "token").
        entity: &'static str,
        /// The colliding key (for records, every colliding date, comma-separated).
        key: String,
    },
    /// The satellite still has records and `cascade` was not requested.
    #[error("satellite '{name}' still has {records} records")]
    HasRecords {
        /// The satellite's name.
        name: String,
        /// How many records it has.
        records: i64,
    },
    /// A stored value could not be decoded (the database was edited by hand?).
    #[error("corrupt stored value: {0}")]
    Corrupt(String),
    /// Applying the migrations failed.
    #[error("migration failed: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    /// The database stayed busy (another writer held the lock, or no pooled connection
    /// was free) past the timeouts of [`sqlite_error`]; nothing was written. The text is
    /// logged, never sent.
    #[error("database busy: {0}")]
    Busy(String),
    /// The database's CHECK constraints refused a value.
    #[error("{0}")]
    Invalid(String),
    /// Any other database error (see [`sqlite_error`] for how errors are classified).
    #[error("database error: {0}")]
    Database(#[source] sqlx::Error),
}

/// Result alias of the store.
pub type StoreResult<T> = Result<T, StoreError>;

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

/// A writer's role. `operator` may write records and start runs; `admin` may also
/// manage satellites and tokens.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Records and runs.
    Operator,
    /// Everything an operator may do, plus satellites and tokens.
    Admin,
}

impl Role {
    /// The stored spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Operator => "operator",
            Role::Admin => "admin",
        }
    }
}

impl FromStr for Role {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "operator" => Ok(Role::Operator),
            "admin" => Ok(Role::Admin),
            other => Err(format!(
                "unknown role '{other}' (expected operator or admin)"
            )),
        }
    }
}

/// An API token as listed (never with its secret or hash).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct TokenInfo {
    /// The token's unique name.
    pub name: String,
    /// Its role.
    pub role: Role,
    /// When it was created (UTC).
    pub created_at: String,
}

/// One day of space-weather inputs for the TD88 thermosphere model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpaceWeatherDay {
    /// The day (UTC).
    pub date: NaiveDate,
    /// Daily 10.7 cm solar flux F10.7 (solar flux units, 10⁻²² W m⁻² Hz⁻¹).
    pub f107_sfu: f64,
    /// 81-day centred mean of F10.7 (sfu).
    pub f107_81d_sfu: f64,
    /// Planetary geomagnetic index Kp (0–9).
    pub kp: f64,
}

/// Prediction mode of a run, spelled as in the API and the database.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RunMode {
    /// Each day starts from the previous day's record.
    DailyUpdate,
    /// Each arc starts from its first record and propagates on.
    NoUpdate,
}

impl RunMode {
    /// The stored spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            RunMode::DailyUpdate => "daily_update",
            RunMode::NoUpdate => "no_update",
        }
    }
}

impl FromStr for RunMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "daily_update" => Ok(RunMode::DailyUpdate),
            "no_update" => Ok(RunMode::NoUpdate),
            other => Err(format!(
                "unknown mode '{other}' (expected daily_update or no_update)"
            )),
        }
    }
}

/// One stored row of a prediction run (the engine's row, as kept in `prediction_rows`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct StoredPredictionRow {
    /// Day of the prediction (00:00 UTC).
    #[schema(value_type = String, format = Date)]
    pub date: NaiveDate,
    /// Predicted spin-axis right ascension α (deg).
    pub alpha_deg: f64,
    /// Predicted spin-axis declination δ (deg).
    pub delta_deg: f64,
    /// Predicted spin rate W (rpm).
    pub w_rpm: f64,
    /// Predicted solar aspect angle θ' (deg).
    pub sun_aspect_deg: Option<f64>,
    /// Recorded α (deg); empty on forecast rows.
    pub rec_alpha_deg: Option<f64>,
    /// Recorded δ (deg).
    pub rec_delta_deg: Option<f64>,
    /// Recorded W (rpm).
    pub rec_w_rpm: Option<f64>,
    /// Recorded θ' as given by the control centre (deg).
    pub rec_sun_aspect_deg: Option<f64>,
    /// θ' of the recorded axis computed with our Sun (deg).
    pub rec_axis_sun_aspect_deg: Option<f64>,
    /// Predicted − recorded α (deg).
    pub d_alpha_deg: Option<f64>,
    /// Predicted − recorded δ (deg).
    pub d_delta_deg: Option<f64>,
    /// Predicted − recorded W (rpm).
    pub d_w_rpm: Option<f64>,
    /// Predicted − recorded θ' (deg).
    pub d_sun_aspect_deg: Option<f64>,
    /// Pointing error θ between predicted and recorded axes (deg).
    pub pointing_error_deg: Option<f64>,
    /// The record follows an attitude manoeuvre (left out of the statistics).
    pub manoeuvre: bool,
    /// Predicted θ' outside the satellite's band.
    pub sun_aspect_out_of_band: bool,
    /// θ above the satellite's angular tolerance.
    pub pointing_error_exceeded: bool,
    /// |ΔW| above the satellite's rate tolerance.
    pub spin_rate_error_exceeded: bool,
    /// Recorded θ' more than 0.5° from `rec_axis_sun_aspect_deg`.
    pub record_sun_aspect_inconsistent: bool,
}

/// The engine's row as stored (same fields, same units).
impl From<&crate::predict::PredictionRow> for StoredPredictionRow {
    fn from(r: &crate::predict::PredictionRow) -> Self {
        StoredPredictionRow {
            date: r.date,
            alpha_deg: r.alpha_deg,
            delta_deg: r.delta_deg,
            w_rpm: r.w_rpm,
            sun_aspect_deg: Some(r.sun_aspect_deg),
            rec_alpha_deg: r.rec_alpha_deg,
            rec_delta_deg: r.rec_delta_deg,
            rec_w_rpm: r.rec_w_rpm,
            rec_sun_aspect_deg: r.rec_sun_aspect_deg,
            rec_axis_sun_aspect_deg: r.rec_axis_sun_aspect_deg,
            d_alpha_deg: r.d_alpha_deg,
            d_delta_deg: r.d_delta_deg,
            d_w_rpm: r.d_w_rpm,
            d_sun_aspect_deg: r.d_sun_aspect_deg,
            pointing_error_deg: r.pointing_error_deg,
            manoeuvre: r.manoeuvre,
            sun_aspect_out_of_band: r.sun_aspect_out_of_band,
            pointing_error_exceeded: r.pointing_error_exceeded,
            spin_rate_error_exceeded: r.spin_rate_error_exceeded,
            record_sun_aspect_inconsistent: r.record_sun_aspect_inconsistent,
        }
    }
}

/// A run to be stored.
#[derive(Debug, Clone)]
pub struct NewRun {
    /// The satellite's name.
    pub satellite: String,
    /// The prediction mode.
    pub mode: RunMode,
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
    pub rows: Vec<StoredPredictionRow>,
}

/// A stored run without its rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunHeader {
    /// The run's id.
    pub id: i64,
    /// The satellite's name.
    pub satellite: String,
    /// The prediction mode.
    pub mode: RunMode,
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
    pub rows: Vec<StoredPredictionRow>,
}

/// Counts of what [`Store::load_bundled_once`] wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BundledLoad {
    /// Whether this call loaded the data (false: it had been loaded before).
    pub loaded: bool,
    /// Satellites inserted.
    pub satellites: u64,
    /// Records inserted.
    pub records: u64,
    /// Space-weather days inserted.
    pub space_weather_days: u64,
}

/// The database handle (a connection pool; cheap to clone).
#[derive(Debug, Clone)]
pub struct Store {
    pool: SqlitePool,
}

fn parse_date(s: &str) -> StoreResult<NaiveDate> {
    NaiveDate::parse_from_str(s, DATE_FMT)
        .map_err(|e| StoreError::Corrupt(format!("date '{s}': {e}")))
}

fn parse_opt_date(s: Option<String>) -> StoreResult<Option<NaiveDate>> {
    s.as_deref().map(parse_date).transpose()
}

fn parse_json(s: &str) -> StoreResult<serde_json::Value> {
    serde_json::from_str(s).map_err(|e| StoreError::Corrupt(format!("JSON: {e}")))
}

fn is_unique_violation(e: &sqlx::Error) -> bool {
    e.as_database_error()
        .is_some_and(|d| d.is_unique_violation())
}

#[derive(sqlx::FromRow)]
struct SatelliteRow {
    name: String,
    norad_id: Option<i64>,
    inertia_x_kg_m2: f64,
    inertia_y_kg_m2: f64,
    inertia_z_kg_m2: f64,
    mass_kg: Option<f64>,
    static_margin_x_m: f64,
    static_margin_y_m: f64,
    static_margin_z_m: f64,
    cross_section_m2: f64,
    drag_coefficient: f64,
    eddy_coefficient_m4_ohm: f64,
    sun_aspect_min_deg: f64,
    sun_aspect_max_deg: f64,
    pointing_tolerance_deg: f64,
    spin_rate_tolerance_rpm: f64,
    ref_a_m: f64,
    ref_e: f64,
    ref_i_deg: f64,
    ref_raan_deg: f64,
    ref_argp_deg: f64,
    ref_mean_anomaly_deg: f64,
    reference_epoch_utc: String,
    active: bool,
}

impl SatelliteRow {
    fn into_domain(self) -> StoreResult<Satellite> {
        let reference_epoch = NaiveDateTime::parse_from_str(&self.reference_epoch_utc, EPOCH_FMT)
            .map_err(|e| {
            StoreError::Corrupt(format!("epoch '{}': {e}", self.reference_epoch_utc))
        })?;
        let norad_id = self
            .norad_id
            .map(|n| u32::try_from(n).map_err(|_| StoreError::Corrupt(format!("NORAD id {n}"))))
            .transpose()?;
        Ok(Satellite {
            name: self.name,
            norad_id,
            inertia_kg_m2: [
                self.inertia_x_kg_m2,
                self.inertia_y_kg_m2,
                self.inertia_z_kg_m2,
            ],
            mass_kg: self.mass_kg,
            static_margin_m: [
                self.static_margin_x_m,
                self.static_margin_y_m,
                self.static_margin_z_m,
            ],
            cross_section_m2: self.cross_section_m2,
            drag_coefficient: self.drag_coefficient,
            eddy_coefficient_m4_ohm: self.eddy_coefficient_m4_ohm,
            sun_aspect_min_deg: self.sun_aspect_min_deg,
            sun_aspect_max_deg: self.sun_aspect_max_deg,
            pointing_tolerance_deg: self.pointing_tolerance_deg,
            spin_rate_tolerance_rpm: self.spin_rate_tolerance_rpm,
            reference_elements: OrbitalElementsDeg {
                a_m: self.ref_a_m,
                e: self.ref_e,
                i_deg: self.ref_i_deg,
                raan_deg: self.ref_raan_deg,
                argp_deg: self.ref_argp_deg,
                mean_anomaly_deg: self.ref_mean_anomaly_deg,
            },
            reference_epoch,
            active: self.active,
        })
    }
}

/// `SELECT <every satellite column> FROM satellites <tail>` as one static string.
macro_rules! satellite_select {
    ($tail:literal $(,)?) => {
        concat!(
            "SELECT name, norad_id, inertia_x_kg_m2, inertia_y_kg_m2, inertia_z_kg_m2, mass_kg, ",
            "static_margin_x_m, static_margin_y_m, static_margin_z_m, cross_section_m2, drag_coefficient, ",
            "eddy_coefficient_m4_ohm, sun_aspect_min_deg, sun_aspect_max_deg, pointing_tolerance_deg, ",
            "spin_rate_tolerance_rpm, ref_a_m, ref_e, ref_i_deg, ref_raan_deg, ref_argp_deg, ",
            "ref_mean_anomaly_deg, reference_epoch_utc, active FROM satellites ",
            $tail
        )
    };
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
        let elements = match (
            self.a_m,
            self.e,
            self.i_deg,
            self.raan_deg,
            self.argp_deg,
            self.mean_anomaly_deg,
        ) {
            (
                Some(a_m),
                Some(e),
                Some(i_deg),
                Some(raan_deg),
                Some(argp_deg),
                Some(mean_anomaly_deg),
            ) => Some(OrbitalElementsDeg {
                a_m,
                e,
                i_deg,
                raan_deg,
                argp_deg,
                mean_anomaly_deg,
            }),
            _ => None,
        };
        Ok(DailyRecord {
            date: parse_date(&self.date)?,
            alpha_deg: self.alpha_deg,
            delta_deg: self.delta_deg,
            w_rpm: self.w_rpm,
            sun_aspect_deg: self.sun_aspect_deg,
            elements,
            attitude_manoeuvre: self.attitude_manoeuvre,
        })
    }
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
            mode: self.mode.parse().map_err(StoreError::Corrupt)?,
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

#[derive(sqlx::FromRow)]
struct PredictionRowRow {
    date: String,
    alpha_deg: f64,
    delta_deg: f64,
    w_rpm: f64,
    sun_aspect_deg: Option<f64>,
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
}

impl PredictionRowRow {
    fn into_row(self) -> StoreResult<StoredPredictionRow> {
        Ok(StoredPredictionRow {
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
        })
    }
}

/// Looks up a satellite's row id inside a connection or transaction.
async fn satellite_id<'e, E>(exec: E, name: &str) -> StoreResult<i64>
where
    E: sqlx::Executor<'e, Database = sqlx::Sqlite>,
{
    sqlx::query_scalar("SELECT id FROM satellites WHERE name = ?")
        .bind(name.to_owned())
        .fetch_optional(exec)
        .await?
        .ok_or_else(|| StoreError::NotFound {
            entity: "satellite",
            key: name.to_owned(),
        })
}

async fn insert_satellite_row<'e, E>(exec: E, s: &Satellite) -> Result<(), sqlx::Error>
where
    E: sqlx::Executor<'e, Database = sqlx::Sqlite>,
{
    let query = sqlx::query(
        "INSERT INTO satellites (name, norad_id, inertia_x_kg_m2, inertia_y_kg_m2, inertia_z_kg_m2, \
         mass_kg, static_margin_x_m, static_margin_y_m, static_margin_z_m, cross_section_m2, \
         drag_coefficient, eddy_coefficient_m4_ohm, sun_aspect_min_deg, sun_aspect_max_deg, \
         pointing_tolerance_deg, spin_rate_tolerance_rpm, ref_a_m, ref_e, ref_i_deg, ref_raan_deg, \
         ref_argp_deg, ref_mean_anomaly_deg, reference_epoch_utc, active) \
         VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
    )
    .bind(s.name.clone());
    bind_satellite_parameters(query, s).execute(exec).await?;
    Ok(())
}

/// Binds a satellite's parameters, `norad_id` through `active` in the column order of the
/// `satellites` table — shared by the insert and the update so a new column is bound once.
fn bind_satellite_parameters<'q>(
    query: sqlx::query::Query<'q, sqlx::Sqlite, sqlx::sqlite::SqliteArguments>,
    s: &Satellite,
) -> sqlx::query::Query<'q, sqlx::Sqlite, sqlx::sqlite::SqliteArguments> {
    query
        .bind(s.norad_id.map(i64::from))
        .bind(s.inertia_kg_m2[0])
        .bind(s.inertia_kg_m2[1])
        .bind(s.inertia_kg_m2[2])
        .bind(s.mass_kg)
        .bind(s.static_margin_m[0])
        .bind(s.static_margin_m[1])
        .bind(s.static_margin_m[2])
        .bind(s.cross_section_m2)
        .bind(s.drag_coefficient)
        .bind(s.eddy_coefficient_m4_ohm)
        .bind(s.sun_aspect_min_deg)
        .bind(s.sun_aspect_max_deg)
        .bind(s.pointing_tolerance_deg)
        .bind(s.spin_rate_tolerance_rpm)
        .bind(s.reference_elements.a_m)
        .bind(s.reference_elements.e)
        .bind(s.reference_elements.i_deg)
        .bind(s.reference_elements.raan_deg)
        .bind(s.reference_elements.argp_deg)
        .bind(s.reference_elements.mean_anomaly_deg)
        .bind(s.reference_epoch.format(EPOCH_FMT).to_string())
        .bind(s.active)
}

/// Inserts or (with `replace`) upserts one record; returns whether a stored record was
/// replaced. With `replace == false` a duplicate surfaces as a unique violation.
async fn write_record(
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
    let el = r.elements;
    let sql = if replace {
        "INSERT INTO records (satellite_id, date, alpha_deg, delta_deg, w_rpm, sun_aspect_deg, a_m, e, \
         i_deg, raan_deg, argp_deg, mean_anomaly_deg, attitude_manoeuvre, source) \
         VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?) \
         ON CONFLICT (satellite_id, date) DO UPDATE SET alpha_deg = excluded.alpha_deg, \
         delta_deg = excluded.delta_deg, w_rpm = excluded.w_rpm, sun_aspect_deg = excluded.sun_aspect_deg, \
         a_m = excluded.a_m, e = excluded.e, i_deg = excluded.i_deg, raan_deg = excluded.raan_deg, \
         argp_deg = excluded.argp_deg, mean_anomaly_deg = excluded.mean_anomaly_deg, \
         attitude_manoeuvre = excluded.attitude_manoeuvre, source = excluded.source, \
         created_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now')"
    } else {
        "INSERT INTO records (satellite_id, date, alpha_deg, delta_deg, w_rpm, sun_aspect_deg, a_m, e, \
         i_deg, raan_deg, argp_deg, mean_anomaly_deg, attitude_manoeuvre, source) \
         VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"
    };
    sqlx::query(sql)
        .bind(satellite_id)
        .bind(r.date.format(DATE_FMT).to_string())
        .bind(r.alpha_deg)
        .bind(r.delta_deg)
        .bind(r.w_rpm)
        .bind(r.sun_aspect_deg)
        .bind(el.map(|e| e.a_m))
        .bind(el.map(|e| e.e))
        .bind(el.map(|e| e.i_deg))
        .bind(el.map(|e| e.raan_deg))
        .bind(el.map(|e| e.argp_deg))
        .bind(el.map(|e| e.mean_anomaly_deg))
        .bind(r.attitude_manoeuvre)
        .bind(source.to_owned())
        .execute(&mut *conn)
        .await?;
    Ok(existed)
}

impl Store {
    /// Opens (creating if missing) the database file at `path`: WAL journal, foreign keys
    /// on, the busy and acquire timeouts of [`sqlite_error`], then applies the embedded
    /// migrations.
    pub async fn open(path: &Path) -> StoreResult<Store> {
        Self::open_with_busy_timeout(path, sqlite_error::BUSY_TIMEOUT).await
    }

    /// [`Store::open`] with another busy timeout (tests of the contention policy).
    pub async fn open_with_busy_timeout(
        path: &Path,
        busy_timeout: std::time::Duration,
    ) -> StoreResult<Store> {
        let options = SqliteConnectOptions::new()
            .filename(path)
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Normal)
            .foreign_keys(true)
            .busy_timeout(busy_timeout);
        let pool = SqlitePoolOptions::new()
            .max_connections(8)
            .min_connections(1)
            .acquire_timeout(sqlite_error::ACQUIRE_TIMEOUT)
            .connect_with(options)
            .await?;
        let store = Store { pool };
        store.migrate().await?;
        Ok(store)
    }

    /// Applies every migration in `migrations/` that is not applied yet (forward-only).
    pub async fn migrate(&self) -> StoreResult<()> {
        migrations::migrator().await?.run(&self.pool).await?;
        Ok(())
    }

    /// Closes the pool, waiting for connections to be returned.
    pub async fn close(&self) {
        self.pool.close().await;
    }

    /// Checks that the database answers a trivial query.
    pub async fn ping(&self) -> StoreResult<()> {
        sqlx::query_scalar::<_, i64>("SELECT 1")
            .fetch_one(&self.pool)
            .await?;
        Ok(())
    }

    // ---------------------------------------------------------------- satellites

    /// Every satellite, by name.
    pub async fn list_satellites(&self) -> StoreResult<Vec<Satellite>> {
        let sql: &'static str = satellite_select!("ORDER BY name");
        let rows: Vec<SatelliteRow> = sqlx::query_as(sql).fetch_all(&self.pool).await?;
        rows.into_iter().map(SatelliteRow::into_domain).collect()
    }

    /// One satellite by name.
    pub async fn get_satellite(&self, name: &str) -> StoreResult<Satellite> {
        let sql: &'static str = satellite_select!("WHERE name = ?");
        let row: Option<SatelliteRow> = sqlx::query_as(sql)
            .bind(name.to_owned())
            .fetch_optional(&self.pool)
            .await?;
        row.ok_or_else(|| StoreError::NotFound {
            entity: "satellite",
            key: name.to_owned(),
        })?
        .into_domain()
    }

    /// Adds a satellite; [`StoreError::Conflict`] when the name is taken.
    pub async fn create_satellite(&self, s: &Satellite) -> StoreResult<()> {
        insert_satellite_row(&self.pool, s).await.map_err(|e| {
            if is_unique_violation(&e) {
                StoreError::Conflict {
                    entity: "satellite",
                    key: s.name.clone(),
                }
            } else {
                e.into()
            }
        })
    }

    /// Replaces the parameters of the satellite called `name` (its name stays).
    pub async fn update_satellite(&self, name: &str, s: &Satellite) -> StoreResult<()> {
        let query = sqlx::query(
            "UPDATE satellites SET norad_id = ?, inertia_x_kg_m2 = ?, inertia_y_kg_m2 = ?, \
             inertia_z_kg_m2 = ?, mass_kg = ?, static_margin_x_m = ?, static_margin_y_m = ?, \
             static_margin_z_m = ?, cross_section_m2 = ?, drag_coefficient = ?, \
             eddy_coefficient_m4_ohm = ?, sun_aspect_min_deg = ?, sun_aspect_max_deg = ?, \
             pointing_tolerance_deg = ?, spin_rate_tolerance_rpm = ?, ref_a_m = ?, ref_e = ?, \
             ref_i_deg = ?, ref_raan_deg = ?, ref_argp_deg = ?, ref_mean_anomaly_deg = ?, \
             reference_epoch_utc = ?, active = ?, updated_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now') \
             WHERE name = ?",
        );
        let result = bind_satellite_parameters(query, s)
            .bind(name.to_owned())
            .execute(&self.pool)
            .await?;
        if result.rows_affected() == 0 {
            return Err(StoreError::NotFound {
                entity: "satellite",
                key: name.to_owned(),
            });
        }
        Ok(())
    }

    /// Deletes a satellite and its runs. With records it refuses
    /// ([`StoreError::HasRecords`]) unless `cascade`, which deletes them too.
    pub async fn delete_satellite(&self, name: &str, cascade: bool) -> StoreResult<()> {
        let mut tx = self.pool.begin_with("BEGIN IMMEDIATE").await?;
        let id = satellite_id(&mut *tx, name).await?;
        let records: i64 =
            sqlx::query_scalar("SELECT COUNT(*) FROM records WHERE satellite_id = ?")
                .bind(id)
                .fetch_one(&mut *tx)
                .await?;
        if records > 0 && !cascade {
            return Err(StoreError::HasRecords {
                name: name.to_owned(),
                records,
            });
        }
        sqlx::query("DELETE FROM records WHERE satellite_id = ?")
            .bind(id)
            .execute(&mut *tx)
            .await?;
        sqlx::query("DELETE FROM satellites WHERE id = ?")
            .bind(id)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(())
    }

    // ---------------------------------------------------------------- records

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
    /// [`StoreError::Conflict`] naming every colliding date.
    pub async fn import_records(
        &self,
        satellite: &str,
        records: &[DailyRecord],
        source: &str,
        on_conflict: OnConflict,
    ) -> StoreResult<ImportOutcome> {
        let mut tx = self.pool.begin_with("BEGIN IMMEDIATE").await?;
        let id = satellite_id(&mut *tx, satellite).await?;
        let stored: Vec<String> =
            sqlx::query_scalar("SELECT date FROM records WHERE satellite_id = ?")
                .bind(id)
                .fetch_all(&mut *tx)
                .await?;
        let stored: std::collections::HashSet<String> = stored.into_iter().collect();
        if on_conflict == OnConflict::Error {
            let clashes: Vec<String> = records
                .iter()
                .map(|r| r.date.format(DATE_FMT).to_string())
                .filter(|d| stored.contains(d))
                .collect();
            if !clashes.is_empty() {
                return Err(StoreError::Conflict {
                    entity: "record",
                    key: clashes.join(","),
                });
            }
        }
        let replace = on_conflict == OnConflict::Replace;
        let outcome = bulk::write_records(&mut tx, id, records, source, replace, &stored)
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

    /// Creates or replaces the record of `satellite` on `record.date`; returns true when
    /// it was created.
    pub async fn put_record(
        &self,
        satellite: &str,
        record: &DailyRecord,
        source: &str,
    ) -> StoreResult<bool> {
        let mut tx = self.pool.begin_with("BEGIN IMMEDIATE").await?;
        let id = satellite_id(&mut *tx, satellite).await?;
        let replaced = write_record(&mut tx, id, record, source, true).await?;
        tx.commit().await?;
        Ok(!replaced)
    }

    /// Deletes one record.
    pub async fn delete_record(&self, satellite: &str, date: NaiveDate) -> StoreResult<()> {
        let id = satellite_id(&self.pool, satellite).await?;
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

    // ---------------------------------------------------------------- space weather

    /// Every stored space-weather day, by date.
    pub async fn list_space_weather(&self) -> StoreResult<Vec<SpaceWeatherDay>> {
        let rows =
            sqlx::query("SELECT date, f107_sfu, f107_81d_sfu, kp FROM space_weather ORDER BY date")
                .fetch_all(&self.pool)
                .await?;
        rows.iter()
            .map(|row| {
                Ok(SpaceWeatherDay {
                    date: parse_date(row.try_get::<&str, _>("date")?)?,
                    f107_sfu: row.try_get("f107_sfu")?,
                    f107_81d_sfu: row.try_get("f107_81d_sfu")?,
                    kp: row.try_get("kp")?,
                })
            })
            .collect()
    }

    /// Inserts or replaces space-weather days in one transaction.
    pub async fn put_space_weather(
        &self,
        days: &[SpaceWeatherDay],
        source: &str,
    ) -> StoreResult<()> {
        let mut tx = self.pool.begin_with("BEGIN IMMEDIATE").await?;
        for d in days {
            upsert_space_weather(&mut tx, d, source).await?;
        }
        tx.commit().await?;
        Ok(())
    }

    // ---------------------------------------------------------------- runs

    /// Stores a succeeded run and its rows in one transaction; returns its id.
    pub async fn insert_run(&self, run: &NewRun) -> StoreResult<i64> {
        let mut tx = self.pool.begin_with("BEGIN IMMEDIATE").await?;
        let sat = satellite_id(&mut *tx, &run.satellite).await?;
        let id: i64 = sqlx::query_scalar(
            "INSERT INTO prediction_runs (satellite_id, mode, model, parameters, from_date, to_date, \
             horizon_days, status, summary, metadata) VALUES (?, ?, ?, ?, ?, ?, ?, 'succeeded', ?, ?) \
             RETURNING id",
        )
        .bind(sat)
        .bind(run.mode.as_str())
        .bind(run.model.clone())
        .bind(run.parameters.to_string())
        .bind(run.from_date.map(|d| d.format(DATE_FMT).to_string()))
        .bind(run.to_date.map(|d| d.format(DATE_FMT).to_string()))
        .bind(i64::from(run.horizon_days))
        .bind(run.summary.to_string())
        .bind(run.metadata.to_string())
        .fetch_one(&mut *tx)
        .await?;
        for (seq, r) in run.rows.iter().enumerate() {
            sqlx::query(
                "INSERT INTO prediction_rows (run_id, seq, date, alpha_deg, delta_deg, w_rpm, \
                 sun_aspect_deg, rec_alpha_deg, rec_delta_deg, rec_w_rpm, rec_sun_aspect_deg, \
                 rec_axis_sun_aspect_deg, d_alpha_deg, d_delta_deg, d_w_rpm, d_sun_aspect_deg, \
                 pointing_error_deg, manoeuvre, sun_aspect_out_of_band, pointing_error_exceeded, \
                 spin_rate_error_exceeded, record_sun_aspect_inconsistent) \
                 VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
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
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(id)
    }

    async fn run_rows(&self, run_id: i64) -> StoreResult<Vec<StoredPredictionRow>> {
        let rows: Vec<PredictionRowRow> = sqlx::query_as(
            "SELECT date, alpha_deg, delta_deg, w_rpm, sun_aspect_deg, rec_alpha_deg, rec_delta_deg, \
             rec_w_rpm, rec_sun_aspect_deg, rec_axis_sun_aspect_deg, d_alpha_deg, d_delta_deg, d_w_rpm, \
             d_sun_aspect_deg, pointing_error_deg, manoeuvre, sun_aspect_out_of_band, \
             pointing_error_exceeded, spin_rate_error_exceeded, record_sun_aspect_inconsistent \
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
        let id = satellite_id(&self.pool, satellite).await?;
        let sql: &'static str = run_select!("WHERE r.satellite_id = ? ORDER BY r.id DESC");
        let rows: Vec<RunRow> = sqlx::query_as(sql).bind(id).fetch_all(&self.pool).await?;
        rows.into_iter().map(RunRow::into_header).collect()
    }

    /// The latest succeeded run of a satellite in `mode`, with its rows; `None` when the
    /// satellite has no such run.
    pub async fn latest_run(
        &self,
        satellite: &str,
        mode: RunMode,
    ) -> StoreResult<Option<StoredRun>> {
        let id = satellite_id(&self.pool, satellite).await?;
        let sql: &'static str = run_select!(
            "WHERE r.satellite_id = ? AND r.mode = ? AND r.status = 'succeeded' ORDER BY r.id DESC LIMIT 1",
        );
        let row: Option<RunRow> = sqlx::query_as(sql)
            .bind(id)
            .bind(mode.as_str())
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

    /// The id of the latest succeeded run of `satellite` in `mode` (one indexed query;
    /// the API uses it to validate its cache of serialized predictions).
    pub async fn latest_run_id(&self, satellite: &str, mode: RunMode) -> StoreResult<Option<i64>> {
        let row: Option<(i64, Option<i64>)> = sqlx::query_as(
            "SELECT s.id, (SELECT MAX(r.id) FROM prediction_runs r WHERE r.satellite_id = s.id \
             AND r.mode = ? AND r.status = 'succeeded') FROM satellites s WHERE s.name = ?",
        )
        .bind(mode.as_str())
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

    // ---------------------------------------------------------------- tokens

    /// Stores a new token's SHA-256 (hex) under `name`; [`StoreError::Conflict`] when a
    /// token in force already has that name.
    pub async fn create_token(
        &self,
        name: &str,
        role: Role,
        token_sha256_hex: &str,
    ) -> StoreResult<()> {
        sqlx::query("INSERT INTO api_tokens (name, role, token_sha256) VALUES (?, ?, ?)")
            .bind(name.to_owned())
            .bind(role.as_str())
            .bind(token_sha256_hex.to_owned())
            .execute(&self.pool)
            .await
            .map_err(|e| {
                if is_unique_violation(&e) {
                    StoreError::Conflict {
                        entity: "token",
                        key: name.to_owned(),
                    }
                } else {
                    e.into()
                }
            })?;
        Ok(())
    }

    /// Revokes the token in force called `name`.
    pub async fn revoke_token(&self, name: &str) -> StoreResult<()> {
        let result = sqlx::query(
            "UPDATE api_tokens SET revoked_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now') \
             WHERE name = ? AND revoked_at IS NULL",
        )
        .bind(name.to_owned())
        .execute(&self.pool)
        .await?;
        if result.rows_affected() == 0 {
            return Err(StoreError::NotFound {
                entity: "token",
                key: name.to_owned(),
            });
        }
        Ok(())
    }

    /// The name and role of the token in force whose SHA-256 (hex) is given.
    pub async fn find_token(&self, token_sha256_hex: &str) -> StoreResult<Option<(String, Role)>> {
        let row: Option<(String, String)> = sqlx::query_as(
            "SELECT name, role FROM api_tokens WHERE token_sha256 = ? AND revoked_at IS NULL",
        )
        .bind(token_sha256_hex.to_owned())
        .fetch_optional(&self.pool)
        .await?;
        row.map(|(name, role)| Ok((name, role.parse().map_err(StoreError::Corrupt)?)))
            .transpose()
    }

    /// The tokens in force, by name.
    pub async fn list_tokens(&self) -> StoreResult<Vec<TokenInfo>> {
        let rows: Vec<(String, String, String)> = sqlx::query_as(
            "SELECT name, role, created_at FROM api_tokens WHERE revoked_at IS NULL ORDER BY name",
        )
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter()
            .map(|(name, role, created_at)| {
                Ok(TokenInfo {
                    name,
                    role: role.parse().map_err(StoreError::Corrupt)?,
                    created_at,
                })
            })
            .collect()
    }

    // ---------------------------------------------------------------- bundled data

    /// Loads the bundled satellites, records and space weather once per database: the
    /// first call writes them (skipping any that already exist) and notes it in
    /// `app_meta`; later calls write nothing, so records an operator deleted stay deleted.
    pub async fn load_bundled_once(
        &self,
        satellites: &[(Satellite, Vec<DailyRecord>)],
        space_weather: &[SpaceWeatherDay],
        source: &str,
    ) -> StoreResult<BundledLoad> {
        let mut tx = self.pool.begin_with("BEGIN IMMEDIATE").await?;
        let done: Option<String> =
            sqlx::query_scalar("SELECT value FROM app_meta WHERE key = 'bundled_data_loaded_at'")
                .fetch_optional(&mut *tx)
                .await?;
        if done.is_some() {
            return Ok(BundledLoad::default());
        }
        let mut load = BundledLoad {
            loaded: true,
            ..BundledLoad::default()
        };
        for (sat, records) in satellites {
            let exists: Option<i64> =
                sqlx::query_scalar("SELECT id FROM satellites WHERE name = ?")
                    .bind(sat.name.clone())
                    .fetch_optional(&mut *tx)
                    .await?;
            let id = match exists {
                Some(id) => id,
                None => {
                    insert_satellite_row(&mut *tx, sat).await?;
                    load.satellites += 1;
                    satellite_id(&mut *tx, &sat.name).await?
                }
            };
            for r in records {
                let written = sqlx::query_scalar::<_, i64>(
                    "SELECT COUNT(*) FROM records WHERE satellite_id = ? AND date = ?",
                )
                .bind(id)
                .bind(r.date.format(DATE_FMT).to_string())
                .fetch_one(&mut *tx)
                .await?;
                if written == 0 {
                    write_record(&mut tx, id, r, source, false).await?;
                    load.records += 1;
                }
            }
        }
        for d in space_weather {
            let result = sqlx::query(
                "INSERT INTO space_weather (date, f107_sfu, f107_81d_sfu, kp, source) VALUES (?, ?, ?, ?, ?) \
                 ON CONFLICT (date) DO NOTHING",
            )
            .bind(d.date.format(DATE_FMT).to_string())
            .bind(d.f107_sfu)
            .bind(d.f107_81d_sfu)
            .bind(d.kp)
            .bind(source.to_owned())
            .execute(&mut *tx)
            .await?;
            load.space_weather_days += result.rows_affected();
        }
        sqlx::query(
            "INSERT INTO app_meta (key, value) VALUES ('bundled_data_loaded_at', strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))",
        )
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(load)
    }
}

async fn upsert_space_weather(
    conn: &mut sqlx::SqliteConnection,
    d: &SpaceWeatherDay,
    source: &str,
) -> Result<(), sqlx::Error> {
    sqlx::query(
        "INSERT INTO space_weather (date, f107_sfu, f107_81d_sfu, kp, source) VALUES (?, ?, ?, ?, ?) \
         ON CONFLICT (date) DO UPDATE SET f107_sfu = excluded.f107_sfu, \
         f107_81d_sfu = excluded.f107_81d_sfu, kp = excluded.kp, source = excluded.source",
    )
    .bind(d.date.format(DATE_FMT).to_string())
    .bind(d.f107_sfu)
    .bind(d.f107_81d_sfu)
    .bind(d.kp)
    .bind(source.to_owned())
    .execute(conn)
    .await?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(day: u32, alpha_deg: f64) -> DailyRecord {
        DailyRecord {
            date: NaiveDate::from_ymd_opt(1993, 8, day).unwrap(),
            alpha_deg,
            delta_deg: 77.0,
            w_rpm: 85.0,
            sun_aspect_deg: None,
            elements: None,
            attitude_manoeuvre: false,
        }
    }

    async fn store_with_scd1() -> (tempfile::TempDir, Store) {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("t.db")).await.unwrap();
        let sat = crate::bundled::satellite("SCD1").unwrap();
        store
            .load_bundled_once(&[(sat, Vec::new())], &[], "test")
            .await
            .unwrap();
        (dir, store)
    }

    /// A row the database itself rejects (CHECK on α) in the middle of an import rolls
    /// the whole transaction back: the rows before it are not kept.
    #[tokio::test]
    async fn import_is_all_or_nothing_even_when_the_database_rejects_a_row() {
        let (_dir, store) = store_with_scd1().await;
        let rows = [
            record(1, 10.0),
            record(2, 20.0),
            record(3, 400.0),
            record(4, 40.0),
        ];
        let err = store
            .import_records("SCD1", &rows, "test", OnConflict::Error)
            .await
            .unwrap_err();
        assert!(matches!(err, StoreError::Invalid(_)), "{err:?}");
        assert_eq!(store.count_records("SCD1").await.unwrap(), 0);
        let ok = store
            .import_records("SCD1", &rows[..2], "test", OnConflict::Error)
            .await
            .unwrap();
        assert_eq!(
            ok,
            ImportOutcome {
                inserted: 2,
                replaced: 0
            }
        );
        let again = store
            .import_records("SCD1", &rows[1..2], "test", OnConflict::Error)
            .await
            .unwrap_err();
        assert!(matches!(
            again,
            StoreError::Conflict {
                entity: "record",
                ..
            }
        ));
        let replaced = store
            .import_records("SCD1", &[record(2, 21.0)], "test", OnConflict::Replace)
            .await
            .unwrap();
        assert_eq!(
            replaced,
            ImportOutcome {
                inserted: 0,
                replaced: 1
            }
        );
        let stored = store.list_records("SCD1", None, None).await.unwrap();
        assert_eq!(stored, vec![record(1, 10.0), record(2, 21.0)]);
        store.close().await;
    }

    /// The bundled data loads once per database: a second call writes nothing, and the
    /// migrations are idempotent across reopenings.
    #[tokio::test]
    async fn bundled_load_and_migrations_are_idempotent() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.db");
        let sat = crate::bundled::satellite("SCD2").unwrap();
        let recs = crate::bundled::records("SCD2").unwrap();
        let store = Store::open(&path).await.unwrap();
        let first = store
            .load_bundled_once(&[(sat.clone(), recs.clone())], &[], "bundled")
            .await
            .unwrap();
        assert_eq!(
            (first.loaded, first.satellites, first.records),
            (true, 1, recs.len() as u64)
        );
        store.close().await;
        let store = Store::open(&path).await.unwrap();
        let second = store
            .load_bundled_once(&[(sat.clone(), recs.clone())], &[], "bundled")
            .await
            .unwrap();
        assert_eq!(second, BundledLoad::default());
        assert_eq!(store.get_satellite("SCD2").await.unwrap(), sat);
        assert_eq!(store.list_records("SCD2", None, None).await.unwrap(), recs);
        store.close().await;
    }
}
