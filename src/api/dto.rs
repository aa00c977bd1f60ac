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
    /// Semi-major axis a (m), in (0, 1e9]; the perigee a(1−e) must be above the Earth's
    /// equatorial radius 6 378 137 m.
    #[schema(exclusive_minimum = 0.0, maximum = 1e9)]
    pub a_m: f64,
    /// Eccentricity e, in [0, 1).
    #[schema(minimum = 0.0, exclusive_maximum = 1.0)]
    pub e: f64,
    /// Inclination I (deg), in [0, 180].
    #[schema(minimum = 0.0, maximum = 180.0)]
    pub i_deg: f64,
    /// Right ascension of the ascending node Ω (deg), in [0, 360).
    #[schema(minimum = 0.0, exclusive_maximum = 360.0)]
    pub raan_deg: f64,
    /// Argument of perigee ω (deg), in [0, 360).
    #[schema(minimum = 0.0, exclusive_maximum = 360.0)]
    pub argp_deg: f64,
    /// Mean anomaly M (deg), in [0, 360).
    #[schema(minimum = 0.0, exclusive_maximum = 360.0)]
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
    /// Unique name: 1–32 ASCII letters, digits, '_' or '-', starting with a letter or
    /// digit, not a reserved device name (CON, PRN, AUX, NUL, COM1–9, LPT1–9).
    #[schema(
        example = "SCD1",
        pattern = "^[A-Za-z0-9][A-Za-z0-9_-]{0,31}$",
        min_length = 1,
        max_length = 32
    )]
    pub name: String,
    /// NORAD catalogue number, 1–999 999 999.
    #[serde(default)]
    #[schema(minimum = 1, maximum = 999_999_999)]
    pub norad_id: Option<u32>,
    /// Principal moments of inertia I_x, I_y, I_z (kg·m²), z the spin axis; each in
    /// (0, 1e8].
    #[schema(schema_with = super::openapi_truth::inertia_schema)]
    pub inertia_kg_m2: [f64; 3],
    /// Mass (kg), in (0, 1e6].
    #[serde(default)]
    #[schema(exclusive_minimum = 0.0, maximum = 1e6)]
    pub mass_kg: Option<f64>,
    /// Static margin vector me (m), satellite frame; each component in [−100, 100].
    #[schema(schema_with = super::openapi_truth::static_margin_schema)]
    pub static_margin_m: [f64; 3],
    /// Drag reference cross-section S (m²), in (0, 1e4].
    #[schema(exclusive_minimum = 0.0, maximum = 1e4)]
    pub cross_section_m2: f64,
    /// Drag coefficient C_D, in (0, 10].
    #[schema(exclusive_minimum = 0.0, maximum = 10.0)]
    pub drag_coefficient: f64,
    /// Eddy-current coefficient P (m⁴/Ω), in [0, 1e5].
    #[schema(minimum = 0.0, maximum = 1e5)]
    pub eddy_coefficient_m4_ohm: f64,
    /// Lower edge of the solar-aspect band θ' (deg), in [0, 180], below the upper edge.
    #[schema(minimum = 0.0, maximum = 180.0)]
    pub sun_aspect_min_deg: f64,
    /// Upper edge of the solar-aspect band θ' (deg), in [0, 180].
    #[schema(minimum = 0.0, maximum = 180.0)]
    pub sun_aspect_max_deg: f64,
    /// Pointing-error tolerance (deg), in (0, 180]; default 0.5.
    #[serde(default = "default_tolerance_deg")]
    #[schema(exclusive_minimum = 0.0, maximum = 180.0)]
    pub pointing_tolerance_deg: f64,
    /// Spin-rate tolerance (rpm), in (0, 1000]; default 0.5.
    #[serde(default = "default_tolerance_rpm")]
    #[schema(exclusive_minimum = 0.0, maximum = 1000.0)]
    pub spin_rate_tolerance_rpm: f64,
    /// Reference orbital elements.
    pub reference_elements: ElementsDto,
    /// Epoch of the reference elements: `YYYY-MM-DDTHH:MM:SS[.f]` in UTC, or RFC 3339 with
    /// `Z` or an offset `±HH:MM` (converted to UTC; responses are UTC without suffix).
    #[schema(value_type = String, example = "1993-08-31T00:00:00", pattern = "^(19[0-9]{2}|20[0-9]{2}|2100)-(0[1-9]|1[0-2])-(0[1-9]|[12][0-9]|3[01])[Tt]([01][0-9]|2[0-3]):[0-5][0-9]:[0-5][0-9](\\.[0-9]+)?([Zz]|[+-]([01][0-9]|2[0-3]):[0-5][0-9])?$")]
    #[serde(deserialize_with = "crate::domain::strict_serde::date_time")]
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

/// Whether `name` is an acceptable satellite name (it appears in URLs and is the
/// satellite's folder under the products directory): see
/// [`crate::domain::SATELLITE_NAME_PATTERN`].
pub fn valid_name(name: &str) -> bool {
    crate::domain::is_valid_satellite_name(name)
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
    /// `value` finite, > 0 and at most `max`.
    fn bounded(&mut self, field: &str, value: f64, max: f64, unit: &str) {
        if !(value.is_finite() && value > 0.0 && value <= max) {
            self.fail(field, format!("{value} is outside (0, {max}] {unit}"));
        }
    }
    fn spin_rate(&mut self, field: &str, value: f64) {
        self.bounded(field, value, super::validate::MAX_SPIN_RATE_RPM, "rpm");
    }
    fn elements(&mut self, prefix: &str, e: &OrbitalElementsDeg) {
        /// Earth's equatorial radius (m), WGS-84: a perigee below it is impossible.
        const EARTH_RADIUS_M: f64 = 6_378_137.0;
        self.bounded(
            &format!("{prefix}a_m"),
            e.a_m,
            super::validate::MAX_SEMI_MAJOR_AXIS_M,
            "m",
        );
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
        c.fail("name", crate::domain::SATELLITE_NAME_RULE);
    }
    use super::validate as v;
    if let Some(id) = s.norad_id
        && !(1..=v::MAX_NORAD_ID).contains(&id)
    {
        c.fail(
            "norad_id",
            format!("{id} is outside [1, {}]", v::MAX_NORAD_ID),
        );
    }
    for (i, x) in s.inertia_kg_m2.iter().enumerate() {
        c.bounded(
            &format!("inertia_kg_m2[{i}]"),
            *x,
            v::MAX_INERTIA_KG_M2,
            "kg·m²",
        );
    }
    if let Some(m) = s.mass_kg {
        c.bounded("mass_kg", m, v::MAX_MASS_KG, "kg");
    }
    for (i, x) in s.static_margin_m.iter().enumerate() {
        c.range(
            &format!("static_margin_m[{i}]"),
            *x,
            -v::MAX_STATIC_MARGIN_M,
            v::MAX_STATIC_MARGIN_M,
            false,
            "m",
        );
    }
    c.bounded(
        "cross_section_m2",
        s.cross_section_m2,
        v::MAX_CROSS_SECTION_M2,
        "m²",
    );
    c.bounded(
        "drag_coefficient",
        s.drag_coefficient,
        v::MAX_DRAG_COEFFICIENT,
        "",
    );
    // A negative eddy coefficient would pump energy into the spin (seed 000 ERRATA 6).
    c.range(
        "eddy_coefficient_m4_ohm",
        s.eddy_coefficient_m4_ohm,
        0.0,
        v::MAX_EDDY_COEFFICIENT_M4_OHM,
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
    c.bounded(
        "pointing_tolerance_deg",
        s.pointing_tolerance_deg,
        180.0,
        "deg",
    );
    c.bounded(
        "spin_rate_tolerance_rpm",
        s.spin_rate_tolerance_rpm,
        v::MAX_SPIN_RATE_RPM,
        "rpm",
    );
    if !crate::domain::date_in_span(s.reference_epoch.date()) {
        c.fail(
            "reference_epoch",
            format!(
                "{} is outside the years {}–{}",
                s.reference_epoch,
                crate::domain::FIRST_YEAR,
                crate::domain::LAST_YEAR
            ),
        );
    }
    c.elements("reference_elements.", &s.reference_elements);
    errors
}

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

/// Validates one record's values; `row` is its 1-based position in a bulk request.
pub fn validate_record(r: &DailyRecord, row: Option<u64>, errors: &mut Vec<FieldError>) {
    let mut c = Check { row, errors };
    c.range("alpha_deg", r.alpha_deg, 0.0, 360.0, true, "deg");
    c.range("delta_deg", r.delta_deg, -90.0, 90.0, false, "deg");
    c.spin_rate("w_rpm", r.w_rpm);
    if let Some(s) = r.sun_aspect_deg {
        c.range("sun_aspect_deg", s, 0.0, 180.0, false, "deg");
    }
    if let Some(e) = &r.elements {
        c.elements("elements.", e);
    }
    if !crate::domain::date_in_span(r.date) {
        c.fail(
            "date",
            format!(
                "{} is outside the years {}–{}",
                r.date,
                crate::domain::FIRST_YEAR,
                crate::domain::LAST_YEAR
            ),
        );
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
            Some(s) => match crate::domain::parse_date(s) {
                Ok(d) => Some(d),
                Err(e) => {
                    row_errors.push(FieldError {
                        row: Some(row),
                        field: Some("date".into()),
                        message: e.to_string(),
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
    #[schema(schema_with = super::openapi_truth::mode_schema)]
    #[serde(with = "crate::predict::mode::stored")]
    pub mode: crate::predict::Mode,
    /// Model: `seed001` (default), `seed001-as-published`, `persistence`, `trend` or
    /// `combined`.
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
    /// Forecast days past the last record (default 7, at most 366).
    #[serde(default)]
    #[schema(minimum = 0, maximum = 366)]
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
