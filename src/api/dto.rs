//! Request and response bodies of the API (units in every field name), their
//! validation, and the CSV form of daily records.
//!
//! Field names follow the domain types ([`Satellite`], [`DailyRecord`]): angles in
//! degrees, spin rates in rpm, lengths in metres, dates `YYYY-MM-DD` (00:00 UTC) and
//! epochs `YYYY-MM-DDTHH:MM:SS` (UTC). Unknown JSON fields are rejected.

use chrono::{NaiveDate, NaiveDateTime};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::error::FieldError;
use crate::domain::{DailyRecord, OrbitalElementsDeg, Satellite};

/// Orbital elements (Keplerian, osculating or mean as the control centre gives them).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ElementsDto {
    /// Semi-major axis a (m).
    pub a_m: f64,
    /// Eccentricity e, in [0, 1).
    pub e: f64,
    /// Inclination I (deg), in [0, 180].
    pub i_deg: f64,
    /// Right ascension of the ascending node Ω (deg), in [0, 360).
    pub raan_deg: f64,
    /// Argument of perigee ω (deg), in [0, 360).
    pub argp_deg: f64,
    /// Mean anomaly M (deg), in [0, 360).
    pub mean_anomaly_deg: f64,
}

impl From<ElementsDto> for OrbitalElementsDeg {
    fn from(e: ElementsDto) -> Self {
        OrbitalElementsDeg {
            a_m: e.a_m,
            e: e.e,
            i_deg: e.i_deg,
            raan_deg: e.raan_deg,
            argp_deg: e.argp_deg,
            mean_anomaly_deg: e.mean_anomaly_deg,
        }
    }
}

impl From<OrbitalElementsDeg> for ElementsDto {
    fn from(e: OrbitalElementsDeg) -> Self {
        ElementsDto {
            a_m: e.a_m,
            e: e.e,
            i_deg: e.i_deg,
            raan_deg: e.raan_deg,
            argp_deg: e.argp_deg,
            mean_anomaly_deg: e.mean_anomaly_deg,
        }
    }
}

fn default_tolerance_deg() -> f64 {
    0.5
}
fn default_tolerance_rpm() -> f64 {
    0.5
}
fn default_true() -> bool {
    true
}

/// A satellite (request and response body).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SatelliteDto {
    /// Unique name: 1–64 letters, digits, '-', '_' or '.'.
    #[schema(example = "SCD1")]
    pub name: String,
    /// NORAD catalogue number.
    #[serde(default)]
    pub norad_id: Option<u32>,
    /// Principal moments of inertia I_x, I_y, I_z (kg·m²), z the spin axis.
    pub inertia_kg_m2: [f64; 3],
    /// Mass (kg).
    #[serde(default)]
    pub mass_kg: Option<f64>,
    /// Static margin vector me (m), satellite frame.
    pub static_margin_m: [f64; 3],
    /// Drag reference cross-section S (m²).
    pub cross_section_m2: f64,
    /// Drag coefficient C_D.
    pub drag_coefficient: f64,
    /// Eddy-current coefficient P (m⁴/Ω), ≥ 0.
    pub eddy_coefficient_m4_ohm: f64,
    /// Lower edge of the solar-aspect band θ' (deg).
    pub sun_aspect_min_deg: f64,
    /// Upper edge of the solar-aspect band θ' (deg).
    pub sun_aspect_max_deg: f64,
    /// Pointing-error tolerance (deg); default 0.5.
    #[serde(default = "default_tolerance_deg")]
    pub pointing_tolerance_deg: f64,
    /// Spin-rate tolerance (rpm); default 0.5.
    #[serde(default = "default_tolerance_rpm")]
    pub spin_rate_tolerance_rpm: f64,
    /// Reference orbital elements.
    pub reference_elements: ElementsDto,
    /// Epoch of the reference elements (UTC).
    #[schema(value_type = String, example = "1993-08-31T00:00:00")]
    pub reference_epoch: NaiveDateTime,
    /// Whether nightly jobs predict for it; default true.
    #[serde(default = "default_true")]
    pub active: bool,
}

impl From<SatelliteDto> for Satellite {
    fn from(s: SatelliteDto) -> Self {
        Satellite {
            name: s.name,
            norad_id: s.norad_id,
            inertia_kg_m2: s.inertia_kg_m2,
            mass_kg: s.mass_kg,
            static_margin_m: s.static_margin_m,
            cross_section_m2: s.cross_section_m2,
            drag_coefficient: s.drag_coefficient,
            eddy_coefficient_m4_ohm: s.eddy_coefficient_m4_ohm,
            sun_aspect_min_deg: s.sun_aspect_min_deg,
            sun_aspect_max_deg: s.sun_aspect_max_deg,
            pointing_tolerance_deg: s.pointing_tolerance_deg,
            spin_rate_tolerance_rpm: s.spin_rate_tolerance_rpm,
            reference_elements: s.reference_elements.into(),
            reference_epoch: s.reference_epoch,
            active: s.active,
        }
    }
}

impl From<Satellite> for SatelliteDto {
    fn from(s: Satellite) -> Self {
        SatelliteDto {
            name: s.name,
            norad_id: s.norad_id,
            inertia_kg_m2: s.inertia_kg_m2,
            mass_kg: s.mass_kg,
            static_margin_m: s.static_margin_m,
            cross_section_m2: s.cross_section_m2,
            drag_coefficient: s.drag_coefficient,
            eddy_coefficient_m4_ohm: s.eddy_coefficient_m4_ohm,
            sun_aspect_min_deg: s.sun_aspect_min_deg,
            sun_aspect_max_deg: s.sun_aspect_max_deg,
            pointing_tolerance_deg: s.pointing_tolerance_deg,
            spin_rate_tolerance_rpm: s.spin_rate_tolerance_rpm,
            reference_elements: s.reference_elements.into(),
            reference_epoch: s.reference_epoch,
            active: s.active,
        }
    }
}

/// Whether `name` is an acceptable satellite name (it appears in URLs).
pub fn valid_name(name: &str) -> bool {
    (1..=64).contains(&name.len())
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

struct Check<'a> {
    row: Option<u64>,
    errors: &'a mut Vec<FieldError>,
}

impl Check<'_> {
    fn fail(&mut self, field: &str, message: impl Into<String>) {
        self.errors.push(FieldError {
            row: self.row,
            field: Some(field.to_owned()),
            message: message.into(),
        });
    }
    /// `value` finite and inside [lo, hi] (`hi_open`: [lo, hi)).
    fn range(&mut self, field: &str, value: f64, lo: f64, hi: f64, hi_open: bool, unit: &str) {
        let ok = value.is_finite() && value >= lo && if hi_open { value < hi } else { value <= hi };
        if !ok {
            let close = if hi_open { ")" } else { "]" };
            self.fail(
                field,
                format!("{value} is outside [{lo}, {hi}{close} {unit}"),
            );
        }
    }
    fn positive(&mut self, field: &str, value: f64, unit: &str) {
        if !(value.is_finite() && value > 0.0) {
            self.fail(field, format!("{value} must be a finite number > 0 {unit}"));
        }
    }
    fn finite(&mut self, field: &str, value: f64) {
        if !value.is_finite() {
            self.fail(field, format!("{value} must be a finite number"));
        }
    }
    fn elements(&mut self, prefix: &str, e: &OrbitalElementsDeg) {
        /// Earth's equatorial radius (m), WGS-84: a perigee below it is impossible.
        const EARTH_RADIUS_M: f64 = 6_378_137.0;
        self.positive(&format!("{prefix}a_m"), e.a_m, "m");
        self.range(&format!("{prefix}e"), e.e, 0.0, 1.0, true, "");
        if e.a_m.is_finite() && e.e.is_finite() && e.a_m * (1.0 - e.e) <= EARTH_RADIUS_M {
            self.fail(
                &format!("{prefix}a_m"),
                format!(
                    "perigee radius a(1−e) = {:.0} m is inside the Earth",
                    e.a_m * (1.0 - e.e)
                ),
            );
        }
        self.range(&format!("{prefix}i_deg"), e.i_deg, 0.0, 180.0, false, "deg");
        self.range(
            &format!("{prefix}raan_deg"),
            e.raan_deg,
            0.0,
            360.0,
            true,
            "deg",
        );
        self.range(
            &format!("{prefix}argp_deg"),
            e.argp_deg,
            0.0,
            360.0,
            true,
            "deg",
        );
        self.range(
            &format!("{prefix}mean_anomaly_deg"),
            e.mean_anomaly_deg,
            0.0,
            360.0,
            true,
            "deg",
        );
    }
}

/// Validates a satellite's parameters; every bad field is listed.
pub fn validate_satellite(s: &Satellite) -> Vec<FieldError> {
    let mut errors = Vec::new();
    let mut c = Check {
        row: None,
        errors: &mut errors,
    };
    if !valid_name(&s.name) {
        c.fail("name", "use 1–64 letters, digits, '-', '_' or '.'");
    }
    for (i, v) in s.inertia_kg_m2.iter().enumerate() {
        c.positive(&format!("inertia_kg_m2[{i}]"), *v, "kg·m²");
    }
    if let Some(m) = s.mass_kg {
        c.positive("mass_kg", m, "kg");
    }
    for (i, v) in s.static_margin_m.iter().enumerate() {
        c.finite(&format!("static_margin_m[{i}]"), *v);
    }
    c.positive("cross_section_m2", s.cross_section_m2, "m²");
    c.positive("drag_coefficient", s.drag_coefficient, "");
    // A negative eddy coefficient would pump energy into the spin (seed 000 ERRATA 6).
    c.range(
        "eddy_coefficient_m4_ohm",
        s.eddy_coefficient_m4_ohm,
        0.0,
        f64::MAX,
        false,
        "m⁴/Ω",
    );
    c.range(
        "sun_aspect_min_deg",
        s.sun_aspect_min_deg,
        0.0,
        180.0,
        false,
        "deg",
    );
    c.range(
        "sun_aspect_max_deg",
        s.sun_aspect_max_deg,
        0.0,
        180.0,
        false,
        "deg",
    );
    if s.sun_aspect_min_deg >= s.sun_aspect_max_deg {
        c.fail(
            "sun_aspect_max_deg",
            "must be greater than sun_aspect_min_deg",
        );
    }
    c.positive("pointing_tolerance_deg", s.pointing_tolerance_deg, "deg");
    c.positive("spin_rate_tolerance_rpm", s.spin_rate_tolerance_rpm, "rpm");
    c.elements("reference_elements.", &s.reference_elements);
    errors
}

/// A daily record (request and response body).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RecordDto {
    /// Day of the determination; its epoch is 00:00 UTC.
    #[schema(value_type = String, format = Date, example = "1993-07-24")]
    pub date: NaiveDate,
    /// Spin-axis right ascension α (deg), in [0, 360).
    pub alpha_deg: f64,
    /// Spin-axis declination δ (deg), in [−90, 90].
    pub delta_deg: f64,
    /// Spin rate W (rpm), > 0.
    pub w_rpm: f64,
    /// Solar aspect angle θ' from the control centre (deg), in [0, 180].
    #[serde(default)]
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

/// Validates one record's values; `row` is its 1-based position in a bulk request.
pub fn validate_record(r: &DailyRecord, row: Option<u64>, errors: &mut Vec<FieldError>) {
    let mut c = Check { row, errors };
    c.range("alpha_deg", r.alpha_deg, 0.0, 360.0, true, "deg");
    c.range("delta_deg", r.delta_deg, -90.0, 90.0, false, "deg");
    c.positive("w_rpm", r.w_rpm, "rpm");
    if let Some(s) = r.sun_aspect_deg {
        c.range("sun_aspect_deg", s, 0.0, 180.0, false, "deg");
    }
    if let Some(e) = &r.elements {
        c.elements("elements.", e);
    }
    use chrono::Datelike;
    if !(1957..=2200).contains(&r.date.year()) {
        c.fail("date", format!("{} is outside the years 1957–2200", r.date));
    }
}

/// Validates a bulk import: every record's values, and no date twice.
pub fn validate_records(records: &[DailyRecord]) -> Vec<FieldError> {
    let numbered: Vec<(u64, &DailyRecord)> = records
        .iter()
        .enumerate()
        .map(|(i, r)| (i as u64 + 1, r))
        .collect();
    validate_numbered(&numbered)
}

/// Validates records that carry their 1-based row numbers (rows that failed to decode
/// are absent, so the numbers are not contiguous).
fn validate_numbered(records: &[(u64, &DailyRecord)]) -> Vec<FieldError> {
    let mut errors = Vec::new();
    let mut seen = std::collections::HashMap::new();
    for &(row, r) in records {
        validate_record(r, Some(row), &mut errors);
        if let Some(first) = seen.insert(r.date, row) {
            errors.push(FieldError {
                row: Some(row),
                field: Some("date".into()),
                message: format!("{} appears twice (also row {first})", r.date),
            });
        }
    }
    errors
}

/// Parses a JSON array of records; every row's decoding error (the first per row) and
/// every bad value is reported with its 1-based row.
pub fn records_from_json(bytes: &[u8]) -> Result<Vec<DailyRecord>, super::error::ApiError> {
    let values: Vec<serde_json::Value> = super::extract::parse_json(bytes)?;
    let mut numbered: Vec<(u64, DailyRecord)> = Vec::with_capacity(values.len());
    let mut errors = Vec::new();
    for (i, v) in values.into_iter().enumerate() {
        let row = i as u64 + 1;
        match super::extract::from_value::<RecordDto>(v) {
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

/// The columns a records CSV may have. `date`, `alpha_deg`, `delta_deg` and `w_rpm` are
/// required; the orbital-element columns come all six together or not at all.
pub const CSV_COLUMNS: &[&str] = &[
    "date",
    "alpha_deg",
    "delta_deg",
    "w_rpm",
    "sun_aspect_deg",
    "attitude_manoeuvre",
    "a_m",
    "e",
    "i_deg",
    "raan_deg",
    "argp_deg",
    "mean_anomaly_deg",
];
const CSV_REQUIRED: &[&str] = &["date", "alpha_deg", "delta_deg", "w_rpm"];
const CSV_ELEMENTS: &[&str] = &[
    "a_m",
    "e",
    "i_deg",
    "raan_deg",
    "argp_deg",
    "mean_anomaly_deg",
];

/// Parses a records CSV (a header row, then one record per row; `#` starts a comment
/// line). Unknown or missing columns fail the whole file; each bad value is reported
/// with its 1-based data row and column.
pub fn records_from_csv(bytes: &[u8]) -> Result<Vec<DailyRecord>, super::error::ApiError> {
    use super::error::ApiError;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .flexible(false)
        .from_reader(bytes);
    let headers = reader
        .headers()
        .map_err(|e| ApiError::bad_request("invalid_csv", format!("unreadable CSV header: {e}")))?
        .clone();
    let mut errors = Vec::new();
    let mut index = std::collections::HashMap::new();
    for (i, h) in headers.iter().enumerate() {
        if !CSV_COLUMNS.contains(&h) {
            errors.push(FieldError {
                row: None,
                field: Some(h.to_owned()),
                message: format!("unknown column '{h}' (known: {})", CSV_COLUMNS.join(", ")),
            });
        } else if index.insert(h.to_owned(), i).is_some() {
            errors.push(FieldError {
                row: None,
                field: Some(h.to_owned()),
                message: format!("column '{h}' appears twice"),
            });
        }
    }
    for req in CSV_REQUIRED {
        if !index.contains_key(*req) {
            errors.push(FieldError {
                row: None,
                field: Some((*req).to_owned()),
                message: format!("required column '{req}' is missing"),
            });
        }
    }
    let n_elements = CSV_ELEMENTS
        .iter()
        .filter(|c| index.contains_key(**c))
        .count();
    if n_elements != 0 && n_elements != CSV_ELEMENTS.len() {
        errors.push(FieldError {
            row: None,
            field: Some("a_m".into()),
            message: format!(
                "orbital-element columns come together: {}",
                CSV_ELEMENTS.join(", ")
            ),
        });
    }
    if !errors.is_empty() {
        return Err(ApiError::validation(errors));
    }

    let mut records = Vec::new();
    let mut rows_ok = Vec::new();
    for (i, result) in reader.records().enumerate() {
        let row = i as u64 + 1;
        let rec = match result {
            Ok(r) => r,
            Err(e) => {
                errors.push(FieldError {
                    row: Some(row),
                    field: None,
                    message: format!("unreadable CSV row: {e}"),
                });
                continue;
            }
        };
        let get = |col: &str| {
            index
                .get(col)
                .and_then(|&i| rec.get(i))
                .filter(|s| !s.is_empty())
        };
        let mut row_errors = Vec::new();
        let num = |col: &str, errs: &mut Vec<FieldError>| -> Option<f64> {
            let s = get(col)?;
            match s.parse::<f64>() {
                Ok(v) => Some(v),
                Err(_) => {
                    errs.push(FieldError {
                        row: Some(row),
                        field: Some(col.into()),
                        message: format!("'{s}' is not a number"),
                    });
                    None
                }
            }
        };
        let date = match get("date") {
            None => {
                row_errors.push(FieldError {
                    row: Some(row),
                    field: Some("date".into()),
                    message: "date is empty".into(),
                });
                None
            }
            Some(s) => match NaiveDate::parse_from_str(s, "%Y-%m-%d") {
                Ok(d) => Some(d),
                Err(_) => {
                    row_errors.push(FieldError {
                        row: Some(row),
                        field: Some("date".into()),
                        message: format!("'{s}' is not a real date YYYY-MM-DD"),
                    });
                    None
                }
            },
        };
        let required = |col: &str, errs: &mut Vec<FieldError>| -> Option<f64> {
            if get(col).is_none() {
                errs.push(FieldError {
                    row: Some(row),
                    field: Some(col.into()),
                    message: format!("{col} is empty"),
                });
                return None;
            }
            num(col, errs)
        };
        let alpha = required("alpha_deg", &mut row_errors);
        let delta = required("delta_deg", &mut row_errors);
        let w = required("w_rpm", &mut row_errors);
        let sun = num("sun_aspect_deg", &mut row_errors);
        let manoeuvre = match get("attitude_manoeuvre")
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            None | Some("false") | Some("0") | Some("no") => false,
            Some("true") | Some("1") | Some("yes") => true,
            Some(other) => {
                row_errors.push(FieldError {
                    row: Some(row),
                    field: Some("attitude_manoeuvre".into()),
                    message: format!("'{other}' is not a boolean (true/false)"),
                });
                false
            }
        };
        let present = CSV_ELEMENTS.iter().filter(|c| get(c).is_some()).count();
        let elements = if present == 0 {
            None
        } else if present != CSV_ELEMENTS.len() {
            row_errors.push(FieldError {
                row: Some(row),
                field: Some("a_m".into()),
                message: "give all six orbital elements or none".into(),
            });
            None
        } else {
            let vals: Vec<Option<f64>> = CSV_ELEMENTS
                .iter()
                .map(|c| num(c, &mut row_errors))
                .collect();
            match vals[..] {
                [
                    Some(a_m),
                    Some(e),
                    Some(i_deg),
                    Some(raan_deg),
                    Some(argp_deg),
                    Some(mean_anomaly_deg),
                ] => Some(OrbitalElementsDeg {
                    a_m,
                    e,
                    i_deg,
                    raan_deg,
                    argp_deg,
                    mean_anomaly_deg,
                }),
                _ => None,
            }
        };
        if let (Some(date), Some(alpha_deg), Some(delta_deg), Some(w_rpm), true) =
            (date, alpha, delta, w, row_errors.is_empty())
        {
            records.push(DailyRecord {
                date,
                alpha_deg,
                delta_deg,
                w_rpm,
                sun_aspect_deg: sun,
                elements,
                attitude_manoeuvre: manoeuvre,
            });
            rows_ok.push(row);
        }
        errors.extend(row_errors);
    }
    // Value checks on the rows that parsed, with their real row numbers.
    let refs: Vec<(u64, &DailyRecord)> = rows_ok.iter().copied().zip(records.iter()).collect();
    errors.extend(validate_numbered(&refs));
    if !errors.is_empty() {
        errors.sort_by_key(|e| e.row);
        return Err(ApiError::validation(errors));
    }
    Ok(records)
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
    #[schema(value_type = String, example = "daily_update")]
    #[serde(with = "crate::predict::mode::stored")]
    pub mode: crate::predict::Mode,
    /// Model: `seed001` (default), `seed001-as-published`, `persistence`, `trend` or
    /// `combined`.
    #[serde(default)]
    pub model: Option<String>,
    /// First record date to use (default: the first stored).
    #[serde(default)]
    #[schema(value_type = Option<String>, format = Date)]
    pub from: Option<NaiveDate>,
    /// Last record date to use (default: the last stored).
    #[serde(default)]
    #[schema(value_type = Option<String>, format = Date)]
    pub to: Option<NaiveDate>,
    /// Forecast days past the last record (default 7, at most 366).
    #[serde(default)]
    pub horizon_days: Option<u32>,
    /// Space weather for every day of the run, instead of the stored table.
    #[serde(default)]
    pub space_weather_override: Option<crate::predict::SpaceWeatherOverride>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_with_optional_columns_absent_parses() {
        let csv = "date,alpha_deg,delta_deg,w_rpm\n1993-07-24,289.5,-80.1,35.0\n";
        let r = records_from_csv(csv.as_bytes()).unwrap();
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].sun_aspect_deg, None);
        assert!(!r[0].attitude_manoeuvre);
    }

    #[test]
    fn csv_names_every_bad_row_and_field() {
        let csv = "date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg\n\
                   1993-07-24,289.5,-80.1,35.0,\n\
                   1993-02-30,289.5,-80.1,35.0,\n\
                   1993-07-26,360.0,-80.1,35.0,\n\
                   1993-07-27,289.5,-80.1,abc,\n";
        let err = records_from_csv(csv.as_bytes()).unwrap_err();
        assert_eq!(err.status.as_u16(), 422);
        let rows: Vec<(Option<u64>, Option<&str>)> = err
            .detail
            .details
            .iter()
            .map(|e| (e.row, e.field.as_deref()))
            .collect();
        assert_eq!(
            rows,
            vec![
                (Some(2), Some("date")),
                (Some(3), Some("alpha_deg")),
                (Some(4), Some("w_rpm"))
            ]
        );
        assert_eq!(err.detail.row, Some(2));
    }

    #[test]
    fn csv_unknown_column_is_rejected() {
        let err = records_from_csv(b"date,alpha_deg,delta_deg,w_rpm,colour\n").unwrap_err();
        assert_eq!(err.detail.field.as_deref(), Some("colour"));
    }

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

    #[test]
    fn duplicate_dates_in_one_import_are_rejected() {
        let r = DailyRecord {
            date: NaiveDate::from_ymd_opt(1993, 7, 24).unwrap(),
            alpha_deg: 1.0,
            delta_deg: 2.0,
            w_rpm: 3.0,
            sun_aspect_deg: None,
            elements: None,
            attitude_manoeuvre: false,
        };
        let errors = validate_records(&[r.clone(), r]);
        assert_eq!(errors.len(), 1);
        assert_eq!(errors[0].row, Some(2));
    }
}
