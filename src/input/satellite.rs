//! The satellite's JSON (the body of `POST /api/v1/satellites`, the command line's
//! `--satellite-file`): units in every field name, angles in degrees, lengths in metres,
//! epochs `YYYY-MM-DDTHH:MM:SS` (UTC) or RFC 3339; unknown fields are refused.

use chrono::NaiveDateTime;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use utoipa::openapi::schema::{ArrayBuilder, ObjectBuilder, Type};

use super::InputError;
use super::limits::{MAX_INERTIA_KG_M2, MAX_STATIC_MARGIN_M, MIN_INERTIA_KG_M2};
use crate::domain::{OrbitalElementsDeg, Satellite};

/// Reads a satellite from its JSON (strict: a repeated key, an unknown field or a value of
/// the wrong type is refused naming the field) and checks every value
/// ([`super::validate_satellite`]); every bad field is listed.
pub fn satellite_from_json(bytes: &[u8]) -> Result<Satellite, InputError> {
    let dto: SatelliteDto = super::json::parse_json(bytes)?;
    let satellite = Satellite::from(dto);
    let errors = super::validate_satellite(&satellite);
    if errors.is_empty() {
        Ok(satellite)
    } else {
        Err(InputError::Invalid(errors))
    }
}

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
    /// International designator (COSPAR id) `YYYY-NNNP{PP}`: launch year 1957–2100, launch
    /// number of the year 001–999, piece of 1–3 capital letters, e.g. "1993-009B" (a TLE's
    /// line 1 columns 10–17 "93009B", an OMM's `OBJECT_ID`). The nightly AEM's `OBJECT_ID`
    /// and the ACM's `INTERNATIONAL_DESIGNATOR` carry it; without it the AEM names the
    /// NORAD id. Element sets carrying another designator are refused.
    #[serde(default)]
    #[schema(
        example = "1993-009B",
        pattern = "^(195[7-9]|19[6-9][0-9]|20[0-9]{2}|2100)-(00[1-9]|0[1-9][0-9]|[1-9][0-9]{2})[A-Z]{1,3}$",
        min_length = 9,
        max_length = 11
    )]
    pub international_designator: Option<String>,
    /// Principal moments of inertia I_x, I_y, I_z (kg·m²), z the spin axis; each in
    /// (0, 1e8].
    #[schema(schema_with = inertia_schema)]
    pub inertia_kg_m2: [f64; 3],
    /// Mass (kg), in (0, 1e6].
    #[serde(default)]
    #[schema(exclusive_minimum = 0.0, maximum = 1e6)]
    pub mass_kg: Option<f64>,
    /// Static margin vector me (m), satellite frame; each component in [−100, 100].
    #[schema(schema_with = static_margin_schema)]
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
    /// Epoch of the reference elements: `YYYY-MM-DDTHH:MM:SS[.f]` in UTC, RFC 3339 with
    /// `Z` or an offset `±HH:MM` (converted to UTC), or a date `YYYY-MM-DD` for its 00:00
    /// UTC; responses are UTC without suffix.
    #[schema(value_type = String, example = "1993-08-31T00:00:00", pattern = "^(19[0-9]{2}|20[0-9]{2}|2100)-(0[1-9]|1[0-2])-(0[1-9]|[12][0-9]|3[01])([Tt]([01][0-9]|2[0-3]):[0-5][0-9]:[0-5][0-9](\\.[0-9]+)?([Zz]|[+-]([01][0-9]|2[0-3]):[0-5][0-9])?)?$")]
    #[serde(deserialize_with = "crate::domain::strict_serde::epoch")]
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
            international_designator: s.international_designator,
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
            international_designator: s.international_designator,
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

/// `inertia_kg_m2`: exactly three numbers, each in [1e-3, 1e8] kg·m² (each at most the
/// sum of the other two: a rule the schema cannot state, checked on input).
pub fn inertia_schema() -> ArrayBuilder {
    ArrayBuilder::new()
        .items(
            ObjectBuilder::new()
                .schema_type(Type::Number)
                .minimum(Some(MIN_INERTIA_KG_M2))
                .maximum(Some(MAX_INERTIA_KG_M2)),
        )
        .min_items(Some(3))
        .max_items(Some(3))
        .description(Some(format!(
            "Principal moments I_x, I_y, I_z (kg·m²), each in [{MIN_INERTIA_KG_M2}, {MAX_INERTIA_KG_M2:e}] and at most the sum of the other two"
        )))
}

/// `static_margin_m`: exactly three numbers, each in [−100, 100] m.
pub fn static_margin_schema() -> ArrayBuilder {
    ArrayBuilder::new()
        .items(
            ObjectBuilder::new()
                .schema_type(Type::Number)
                .minimum(Some(-MAX_STATIC_MARGIN_M))
                .maximum(Some(MAX_STATIC_MARGIN_M)),
        )
        .min_items(Some(3))
        .max_items(Some(3))
        .description(Some("me_x, me_y, me_z (m), each in [−100, 100]"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The walk-through's satellite JSON with `reference_epoch` given as `epoch`.
    fn with_epoch(epoch: &str) -> Vec<u8> {
        format!(
            r#"{{"name": "MYSAT", "inertia_kg_m2": [12.33, 12.35, 14.5], "static_margin_m": [0.0, 0.0, 0.1],
                "cross_section_m2": 1.5, "drag_coefficient": 2.2, "eddy_coefficient_m4_ohm": 326.68,
                "sun_aspect_min_deg": 80.0, "sun_aspect_max_deg": 100.0,
                "reference_elements": {{"a_m": 7133368.57, "e": 0.00178, "i_deg": 24.994,
                                        "raan_deg": 209.015, "argp_deg": 339.798, "mean_anomaly_deg": 0.0}},
                "reference_epoch": "{epoch}"}}"#
        )
        .into_bytes()
    }

    /// A reference epoch is a date-time (UTC, or with an offset) or a date for its 00:00
    /// UTC; a malformed one is refused as a date-time.
    #[test]
    fn a_reference_epoch_is_a_date_time_or_a_date() {
        let midnight = chrono::NaiveDate::from_ymd_opt(2002, 3, 12)
            .unwrap()
            .and_time(chrono::NaiveTime::MIN);
        for text in [
            "2002-03-12",
            "2002-03-12T00:00:00",
            "2002-03-12T00:00:00Z",
            "2002-03-12T02:00:00+02:00",
        ] {
            let sat =
                satellite_from_json(&with_epoch(text)).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!(sat.reference_epoch, midnight, "{text}");
        }
        for bad in ["2002-03-12 00:00", "2002-3-12"] {
            let err = satellite_from_json(&with_epoch(bad)).unwrap_err();
            assert!(
                err.to_string()
                    .contains("is not an epoch: a date YYYY-MM-DD (00:00 UTC), or a date-time"),
                "{bad}: {err}"
            );
        }
    }
}
