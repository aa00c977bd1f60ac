//! A JSON array of records (the body of `POST /api/v1/satellites/{name}/records` with
//! `application/json`, the command line's `spinaxis records import FILE.json`): the
//! fields of [`RecordDto`], units in every name; unknown fields are refused.

use chrono::NaiveDate;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::check::validate_numbered;
use super::{ElementsDto, FieldError, InputError};
use crate::domain::DailyRecord;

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
    /// Spin-axis declination δ (deg), in (−90, 90): an axis exactly at a celestial pole
    /// has no right ascension, and the predictions' (α, δ) equations cannot start there.
    #[schema(exclusive_minimum = -90.0, exclusive_maximum = 90.0)]
    pub delta_deg: f64,
    /// Spin rate W (rpm), in [0.1, 1000] (the document states the bounds from
    /// `input::limits`).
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
pub fn records_from_json(bytes: &[u8]) -> Result<Vec<DailyRecord>, InputError> {
    let values: Vec<serde_json::Value> = super::json::parse_json(bytes)?;
    let mut numbered: Vec<(u64, DailyRecord)> = Vec::with_capacity(values.len());
    let mut errors = Vec::new();
    for (i, v) in values.into_iter().enumerate() {
        let row = i as u64 + 1;
        match super::json::row_from_value::<RecordDto>(v) {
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
        return Err(InputError::Invalid(errors));
    }
    Ok(numbered.into_iter().map(|(_, r)| r).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_records_name_the_row_and_field() {
        let body = br#"[{"date":"1993-07-24","alpha_deg":1,"delta_deg":2,"w_rpm":3},
                        {"date":"1993-07-25","alpha_deg":"x","delta_deg":2,"w_rpm":3},
                        {"date":"1993-07-26","alpha_deg":1,"delta_deg":2,"w_rpm":3,"colour":1}]"#;
        let problems = records_from_json(body).unwrap_err().problems();
        let rows: Vec<(Option<u64>, Option<&str>)> = problems
            .iter()
            .map(|e| (e.row, e.field.as_deref()))
            .collect();
        assert_eq!(rows[0], (Some(2), Some("alpha_deg")));
        assert_eq!(rows[1].0, Some(3));
        assert!(problems[1].message.contains("colour"), "{:?}", problems[1]);
    }
}
