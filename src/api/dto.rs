//! Request and response bodies of the API (units in every field name).
//!
//! Field names follow the domain types ([`crate::domain::Satellite`],
//! [`crate::domain::DailyRecord`]): angles in degrees, spin rates in rpm, lengths in
//! metres, dates `YYYY-MM-DD` (00:00 UTC) and epochs `YYYY-MM-DDTHH:MM:SS` (UTC). Unknown
//! JSON fields are rejected. The satellite's JSON, the records' CSV and JSON and every
//! value check are those of [`crate::input`], shared with the command line and the
//! bundled data.

use chrono::NaiveDate;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

pub use crate::input::{
    CSV_COLUMNS, ElementsDto, RecordDto, SatelliteDto, records_from_csv, records_from_json,
    valid_name, validate_numbered, validate_record, validate_records, validate_satellite,
};

/// What a records import wrote.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ImportResponse {
    /// The satellite.
    pub satellite: String,
    /// Records that were new.
    pub inserted: u64,
    /// Records that replaced stored ones (`?on_conflict=replace`).
    pub replaced: u64,
    /// The satellite's record count after the import.
    pub record_count: i64,
    /// Imported records whose spin axis or spin rate jumps from a neighbouring record by
    /// more than the satellite's tolerances per day and that are not marked
    /// `attitude_manoeuvre` (the nightly `unmarked_jump` rule, said at once): they were
    /// stored; each names its date, what jumped, by how much, against which neighbour,
    /// and a hint (a manoeuvre to mark, or α/δ in radians, δ's sign, W in rad/s). Empty
    /// when every record fits its neighbours; the first 100 (by date) when there are more,
    /// with `total_warnings`.
    pub warnings: Vec<crate::rules::alerts::RecordJumpWarning>,
    /// How many warnings there were in all (present when `warnings` was cut: a file in
    /// radians warns on every record).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub total_warnings: Option<u32>,
}

impl ImportResponse {
    /// The answer for `satellite` with its `warnings` cut to the first
    /// [`super::validate::MAX_ERROR_DETAILS`], as the errors of a refused import are, so
    /// that a file whose every record jumps does not answer megabytes.
    pub fn new(
        satellite: String,
        imported: crate::store::records::RecordsImported,
    ) -> ImportResponse {
        let mut warnings = imported.warnings;
        let total = super::validate::cap_details(&mut warnings);
        ImportResponse {
            satellite,
            inserted: imported.outcome.inserted,
            replaced: imported.outcome.replaced,
            record_count: imported.record_count,
            total_warnings: (total > warnings.len())
                .then(|| u32::try_from(total).unwrap_or(u32::MAX)),
            warnings,
        }
    }
}

/// A request to run the prediction engine on the stored records.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PredictionRequest {
    /// `daily_update` or `no_update` (`daily-update` and `no-update`, as the CLI and the
    /// evaluation report spell them, are read alike).
    #[schema(schema_with = super::openapi_truth::mode_schema)]
    #[serde(with = "crate::predict::mode::stored")]
    pub mode: crate::predict::Mode,
    /// Model (default `seed001`): one of the models the `ModelKind` schema lists.
    #[serde(default)]
    #[schema(value_type = Option<crate::model::ModelKind>)]
    pub model: Option<String>,
    /// First record date to use (default: the first stored).
    #[serde(default, deserialize_with = "crate::domain::strict_serde::opt_date")]
    #[schema(value_type = Option<String>, format = Date, pattern = "^(19[0-9]{2}|20[0-9]{2}|2100)-(0[1-9]|1[0-2])-(0[1-9]|[12][0-9]|3[01])$")]
    pub from: Option<NaiveDate>,
    /// Last record date to use (default: the last stored).
    #[serde(default, deserialize_with = "crate::domain::strict_serde::opt_date")]
    #[schema(value_type = Option<String>, format = Date, pattern = "^(19[0-9]{2}|20[0-9]{2}|2100)-(0[1-9]|1[0-2])-(0[1-9]|[12][0-9]|3[01])$")]
    pub to: Option<NaiveDate>,
    /// Forecast days past the last record (default 7, at most 366: the `maximum`, which
    /// the document takes from `predict::MAX_HORIZON_DAYS`).
    #[serde(default)]
    #[schema(minimum = 0)]
    pub horizon_days: Option<u32>,
    /// Space weather for every day of the run, instead of the stored table.
    #[serde(default)]
    pub space_weather_override: Option<crate::predict::SpaceWeatherOverride>,
}
