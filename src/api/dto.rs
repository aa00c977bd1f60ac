//! Request and response bodies of the API (units in every field name).
//!
//! Field names follow the domain types ([`crate::domain::Satellite`], [`DailyRecord`]):
//! angles in degrees, spin rates in rpm, lengths in metres, dates `YYYY-MM-DD` (00:00 UTC)
//! and epochs `YYYY-MM-DDTHH:MM:SS` (UTC). Unknown JSON fields are rejected. The
//! satellite's JSON, the records CSV and every value check are those of
//! [`crate::input`], shared with the command line and the bundled data.

use chrono::NaiveDate;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::error::FieldError;
use crate::domain::DailyRecord;
pub use crate::input::{
    CSV_COLUMNS, ElementsDto, SatelliteDto, records_from_csv, valid_name, validate_numbered,
    validate_record, validate_records, validate_satellite,
};

/// A daily record (request and response body).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RecordDto {
    /// Day of the determination (`YYYY-MM-DD`, years 1900–2100); its epoch is 00:00 UTC.
    #[schema(value_type = String, format = Date, example = "1993-07-24", pattern = "^(19[0-9]{2}|20[0-9]{2}|2100)-(0[1-9]|1[0-2])-(0[1-9]|[12][0-9]|3[01])$")]
    #[serde(deserialize_with = "crate::domain::strict_serde::date")]
    pub date: NaiveDate,
    /// Spin-axis right ascension α (deg), in [0, 360).
    #[schema(minimum = 0.0, exclusive_maximum = 360.0)]
    pub alpha_deg: f64,
    /// Spin-axis declination δ (deg), in [−90, 90].
    #[schema(minimum = -90.0, maximum = 90.0)]
    pub delta_deg: f64,
    /// Spin rate W (rpm), in (0, 1000].
    #[schema(exclusive_minimum = 0.0, maximum = 1000.0)]
    pub w_rpm: f64,
    /// Solar aspect angle θ' from the control centre (deg), in [0, 180].
    #[serde(default)]
    #[schema(minimum = 0.0, maximum = 180.0)]
    pub sun_aspect_deg: Option<f64>,
    /// The day's orbital elements, when given.
    #[serde(default)]
    pub elements: Option<ElementsDto>,
    /// The record follows an attitude manoeuvre (a new arc starts here).
    #[serde(default)]
    pub attitude_manoeuvre: bool,
}

impl From<RecordDto> for DailyRecord {
    fn from(r: RecordDto) -> Self {
        DailyRecord {
            date: r.date,
            alpha_deg: r.alpha_deg,
            delta_deg: r.delta_deg,
            w_rpm: r.w_rpm,
            sun_aspect_deg: r.sun_aspect_deg,
            elements: r.elements.map(Into::into),
            attitude_manoeuvre: r.attitude_manoeuvre,
        }
    }
}

impl From<DailyRecord> for RecordDto {
    fn from(r: DailyRecord) -> Self {
        RecordDto {
            date: r.date,
            alpha_deg: r.alpha_deg,
            delta_deg: r.delta_deg,
            w_rpm: r.w_rpm,
            sun_aspect_deg: r.sun_aspect_deg,
            elements: r.elements.map(Into::into),
            attitude_manoeuvre: r.attitude_manoeuvre,
        }
    }
}

/// Parses a JSON array of records; every row's decoding error (the first per row; a row
/// that is not an object is one) and every bad value is reported with its 1-based row.
pub fn records_from_json(bytes: &[u8]) -> Result<Vec<DailyRecord>, super::error::ApiError> {
    let values: Vec<serde_json::Value> = super::extract::parse_json(bytes)?;
    let mut numbered: Vec<(u64, DailyRecord)> = Vec::with_capacity(values.len());
    let mut errors = Vec::new();
    for (i, v) in values.into_iter().enumerate() {
        let row = i as u64 + 1;
        match super::extract::row_from_value::<RecordDto>(v) {
            Ok(r) => numbered.push((row, r.into())),
            Err((field, message)) => errors.push(FieldError {
                row: Some(row),
                field,
                message,
            }),
        }
    }
    let refs: Vec<(u64, &DailyRecord)> = numbered.iter().map(|(n, r)| (*n, r)).collect();
    errors.extend(validate_numbered(&refs));
    if !errors.is_empty() {
        errors.sort_by_key(|e| e.row);
        return Err(super::error::ApiError::validation(errors));
    }
    Ok(numbered.into_iter().map(|(_, r)| r).collect())
}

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
}

/// A request to run the prediction engine on the stored records.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PredictionRequest {
    /// `daily_update` or `no_update`.
    #[schema(schema_with = super::openapi_truth::mode_schema)]
    #[serde(with = "crate::predict::mode::stored")]
    pub mode: crate::predict::Mode,
    /// Model (default `seed001`): one of `crate::model::ModelKind::ALL` (the document's
    /// description lists them, [`super::openapi_truth::document_models`]).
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
    /// Forecast days past the last record (default 7, at most
    /// [`crate::predict::MAX_HORIZON_DAYS`] = 366; the document's `maximum` is that
    /// constant, set by [`super::openapi_truth::document_request_bounds`]).
    #[serde(default)]
    #[schema(minimum = 0)]
    pub horizon_days: Option<u32>,
    /// Space weather for every day of the run, instead of the stored table.
    #[serde(default)]
    pub space_weather_override: Option<crate::predict::SpaceWeatherOverride>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_records_name_the_row_and_field() {
        let body = br#"[{"date":"1993-07-24","alpha_deg":1,"delta_deg":2,"w_rpm":3},
                        {"date":"1993-07-25","alpha_deg":"x","delta_deg":2,"w_rpm":3},
                        {"date":"1993-07-26","alpha_deg":1,"delta_deg":2,"w_rpm":3,"colour":1}]"#;
        let err = records_from_json(body).unwrap_err();
        let rows: Vec<(Option<u64>, Option<&str>)> = err
            .detail
            .details
            .iter()
            .map(|e| (e.row, e.field.as_deref()))
            .collect();
        assert_eq!(rows[0], (Some(2), Some("alpha_deg")));
        assert_eq!(rows[1].0, Some(3));
        assert!(
            err.detail.details[1].message.contains("colour"),
            "{:?}",
            err.detail.details[1]
        );
    }
}
