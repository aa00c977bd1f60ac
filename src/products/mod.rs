//! Nightly forecast products: the CCSDS Attitude Ephemeris Message ([`aem`]), the CSV
//! mirror for operators ([`csv`]) and, for models that give an uncertainty, the CCSDS
//! Attitude Comprehensive Message with the axis covariance ([`acm`]).
//!
//! Both are pure text writers: they take a satellite's forecast samples as values and
//! return the file content; the job runner decides where the text goes (output directory,
//! database). Angles in the samples are in the spinaxis celestial frame (mean equator and
//! equinox of date, see [`crate::physics::frames`]); the AEM converts them to EME2000 (see
//! [`aem`] for why), the CSV carries both.

pub mod acm;
pub mod aem;
pub mod csv;
pub mod files;

use chrono::{NaiveDate, NaiveDateTime};
use serde::{Deserialize, Serialize};

use crate::physics::frames::{ra_dec_from_vector, unit_vector_from_ra_dec};
use crate::physics::precession::dcm_j2000_from_mean_of_date;

/// Who and what a product describes (the AEM header and metadata, the CSV's first
/// columns).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProductMeta {
    /// Spacecraft name (AEM `OBJECT_NAME`), e.g. "SCD1".
    pub object_name: String,
    /// The satellite's NORAD catalogue number as text, or its name when the number is not
    /// known: the ACM's `OBJECT_DESIGNATOR` (with `CATALOG_NAME = SATCAT`) when numeric,
    /// and the AEM's `OBJECT_ID` when [`Self::international_designator`] is not known.
    pub object_id: String,
    /// The satellite's international designator (COSPAR id, `YYYY-NNNP{PP}`, e.g.
    /// "1993-009B"), when known: the AEM's `OBJECT_ID` (CCSDS 504.0-B-2 recommends it
    /// there) and the ACM's `INTERNATIONAL_DESIGNATOR`.
    #[serde(default)]
    pub international_designator: Option<String>,
    /// Producer (AEM `ORIGINATOR`).
    pub originator: String,
    /// When the product was made (UTC; AEM `CREATION_DATE`).
    pub creation_date: NaiveDateTime,
    /// Identifier of the night's messages, e.g. "SCD1-1993-09-02-nightly-19930902T031500123Z"
    /// (name, date, kind of job, creation time): each message writes it as `MESSAGE_ID`
    /// with its own type after it (`…-AEM`, `…-ACM`), so that no two messages, nor a
    /// night's forced re-run, share one.
    pub message_id: Option<String>,
    /// Free-text provenance lines written as `COMMENT`s (mode, model, base record …).
    pub comments: Vec<String>,
}

/// One predicted day of a forecast, at 00:00 UTC of `date`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ForecastSample {
    /// Day of the prediction; the epoch is 00:00 UTC.
    pub date: NaiveDate,
    /// Lead time (days) from the last record the forecast starts from.
    pub lead_days: i64,
    /// Predicted spin-axis right ascension α (deg, mean equator and equinox of date).
    pub alpha_deg: f64,
    /// Predicted spin-axis declination δ (deg, mean equator and equinox of date).
    pub delta_deg: f64,
    /// Predicted spin rate W (rpm).
    pub w_rpm: f64,
    /// Predicted solar aspect angle θ' (deg).
    pub sun_aspect_deg: f64,
    /// θ' outside the satellite's allowed band.
    pub sun_aspect_out_of_band: bool,
    /// The forecast's uncertainty that day, for a model that gives one (`filter`).
    #[serde(default)]
    pub uncertainty: Option<SampleUncertainty>,
}

/// A forecast day's uncertainty as the prediction row carries it (`predict::RowUncertainty`
/// without the covariance, which the ACM writes).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SampleUncertainty {
    /// Half-angle of the cone about the predicted axis holding 90 % of its error (deg).
    pub axis_cone_90_deg: f64,
    /// σ of W (rpm).
    pub w_sigma_rpm: f64,
    /// σ of θ' (deg).
    pub sun_aspect_sigma_deg: f64,
    /// Probability (0…1) that θ' lies outside the satellite's band that day.
    pub sun_aspect_out_of_band_probability: f64,
}

/// Errors of the product writers.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ProductError {
    /// A product needs at least one sample.
    #[error("a product needs at least one forecast sample")]
    Empty,
    /// Sample epochs must increase strictly.
    #[error("sample epochs must increase strictly: {previous} is followed by {next}")]
    NotIncreasing {
        /// Earlier sample's date.
        previous: NaiveDate,
        /// The offending next date.
        next: NaiveDate,
    },
    /// A sample value is not finite or outside its range.
    #[error("{field} = {value} on {date} is not finite or out of range")]
    InvalidValue {
        /// Field name with its unit suffix.
        field: &'static str,
        /// The value.
        value: f64,
        /// The sample's date.
        date: NaiveDate,
    },
    /// A text field cannot be written into a KVN line.
    #[error("{field} cannot be written in KVN: {reason}")]
    InvalidText {
        /// Which field.
        field: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// The CSV writer failed.
    #[error("CSV writer: {0}")]
    Csv(String),
}

/// Decimal places of the angles in the AEM's and the CSV's data lines (1e-6° = 3.6 mas,
/// far below the records' 0.01°).
pub const ANGLE_DECIMALS: usize = 6;

/// A right ascension or spin phase (deg) as written with [`ANGLE_DECIMALS`] places,
/// `"{:.6}"`: rounded to them first, then wrapped into [0, 360), so that 359.9999999° is
/// written `0.000000` and never `360.000000`, outside the [0, 360) the products state (and
/// outside the [−360, 360) of CCSDS ADM's angle type).
pub fn printed_angle_0_360_deg(angle_deg: f64) -> String {
    let scale = 10_f64.powi(ANGLE_DECIMALS as i32);
    // `+ 0.0` turns a −0.0 into 0.0, which `{:.6}` would print with its sign.
    let rounded = ((angle_deg * scale).round() / scale).rem_euclid(360.0) + 0.0;
    format!("{rounded:.ANGLE_DECIMALS$}")
}

/// The spin axis of a sample precessed from the mean equator and equinox of its date to
/// EME2000: (α, δ) in degrees, α in [0, 360).
pub fn spin_axis_eme2000_deg(sample: &ForecastSample) -> (f64, f64) {
    let v_mod =
        unit_vector_from_ra_dec(sample.alpha_deg.to_radians(), sample.delta_deg.to_radians());
    let v_j2000 = dcm_j2000_from_mean_of_date(crate::units::epoch_of_date(sample.date)) * v_mod;
    let (a, d) = ra_dec_from_vector(&v_j2000);
    let a_deg = a.to_degrees();
    // rounding at 2π can give exactly 360.0
    (
        if a_deg >= 360.0 { a_deg - 360.0 } else { a_deg },
        d.to_degrees(),
    )
}

/// Checks samples shared by both writers: non-empty, strictly increasing dates, finite
/// values in range (α ∈ [0, 360), δ ∈ [−90, 90], W > 0, θ' ∈ [0, 180]).
pub(crate) fn validate_samples(samples: &[ForecastSample]) -> Result<(), ProductError> {
    if samples.is_empty() {
        return Err(ProductError::Empty);
    }
    check_increasing(samples.iter().map(|s| s.date))?;
    for s in samples {
        let checks: [(&'static str, f64, bool); 4] = [
            (
                "alpha_deg",
                s.alpha_deg,
                (0.0..360.0).contains(&s.alpha_deg),
            ),
            (
                "delta_deg",
                s.delta_deg,
                (-90.0..=90.0).contains(&s.delta_deg),
            ),
            ("w_rpm", s.w_rpm, s.w_rpm > 0.0 && s.w_rpm.is_finite()),
            (
                "sun_aspect_deg",
                s.sun_aspect_deg,
                (0.0..=180.0).contains(&s.sun_aspect_deg),
            ),
        ];
        let uncertainty: Vec<(&'static str, f64, bool)> = s
            .uncertainty
            .iter()
            .flat_map(|u| {
                let sigma = |x: f64| x.is_finite() && x >= 0.0;
                [
                    (
                        "axis_cone_90_deg",
                        u.axis_cone_90_deg,
                        sigma(u.axis_cone_90_deg),
                    ),
                    ("w_sigma_rpm", u.w_sigma_rpm, sigma(u.w_sigma_rpm)),
                    (
                        "sun_aspect_sigma_deg",
                        u.sun_aspect_sigma_deg,
                        sigma(u.sun_aspect_sigma_deg),
                    ),
                    (
                        "sun_aspect_out_of_band_probability",
                        u.sun_aspect_out_of_band_probability,
                        (0.0..=1.0).contains(&u.sun_aspect_out_of_band_probability),
                    ),
                ]
            })
            .collect();
        for (field, value, ok) in checks.into_iter().chain(uncertainty) {
            if !ok {
                return Err(ProductError::InvalidValue {
                    field,
                    value,
                    date: s.date,
                });
            }
        }
    }
    Ok(())
}

/// Checks that `dates` increase strictly; the first pair that does not is
/// [`ProductError::NotIncreasing`].
pub(crate) fn check_increasing(
    dates: impl IntoIterator<Item = NaiveDate>,
) -> Result<(), ProductError> {
    let mut previous: Option<NaiveDate> = None;
    for next in dates {
        if let Some(previous) = previous
            && next <= previous
        {
            return Err(ProductError::NotIncreasing { previous, next });
        }
        previous = Some(next);
    }
    Ok(())
}

/// Checks a text that goes into a KVN value or comment: printable ASCII, no line breaks,
/// at most `max_len` characters; a value (`allow_empty == false`) must not be blank.
pub(crate) fn validate_kvn_text(
    field: &'static str,
    text: &str,
    allow_empty: bool,
) -> Result<(), ProductError> {
    if !allow_empty && text.trim().is_empty() {
        return Err(ProductError::InvalidText {
            field,
            reason: "empty",
        });
    }
    if !text.chars().all(|c| c.is_ascii() && !c.is_ascii_control()) {
        return Err(ProductError::InvalidText {
            field,
            reason: "only printable ASCII characters are allowed",
        });
    }
    if text.len() > 200 {
        return Err(ProductError::InvalidText {
            field,
            reason: "longer than 200 characters",
        });
    }
    Ok(())
}

/// Checks `meta`'s free texts for a CCSDS KVN message (CCSDS 504.0-B-2 §4 for the AEM,
/// the same header rules for the ACM): object name, object identifier (reported under
/// `object_id_keyword`, the message's own keyword), international designator, originator,
/// message id and comments.
pub(crate) fn validate_meta_texts(
    meta: &ProductMeta,
    object_id_keyword: &'static str,
) -> Result<(), ProductError> {
    validate_kvn_text("OBJECT_NAME", &meta.object_name, false)?;
    validate_kvn_text(object_id_keyword, &meta.object_id, false)?;
    if let Some(designator) = &meta.international_designator {
        validate_kvn_text("INTERNATIONAL_DESIGNATOR", designator, false)?;
    }
    validate_kvn_text("ORIGINATOR", &meta.originator, false)?;
    if let Some(id) = &meta.message_id {
        validate_kvn_text("MESSAGE_ID", id, false)?;
    }
    for c in &meta.comments {
        validate_kvn_text("COMMENT", c, true)?;
    }
    Ok(())
}

/// Whether `meta.object_id` is a NORAD catalogue number (all digits) rather than the
/// satellite's name.
pub(crate) fn object_id_is_norad_number(meta: &ProductMeta) -> bool {
    !meta.object_id.is_empty() && meta.object_id.bytes().all(|b| b.is_ascii_digit())
}

/// The KVN header of a CCSDS message, up to and including `META_START`: the version line
/// (`version_keyword = 2.0`), the comments, `CREATION_DATE` (UTC, milliseconds),
/// `ORIGINATOR`, the optional `MESSAGE_ID` (`meta.message_id` and `-message_type`), a
/// blank line. `meta`'s texts must have passed [`validate_meta_texts`].
pub(crate) fn kvn_header(version_keyword: &str, message_type: &str, meta: &ProductMeta) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    // `write!` into a String cannot fail; the results are ignored with `let _`.
    let _ = writeln!(out, "{version_keyword} = 2.0");
    for c in &meta.comments {
        let _ = writeln!(out, "COMMENT {c}");
    }
    let _ = writeln!(
        out,
        "CREATION_DATE = {}",
        meta.creation_date.format("%Y-%m-%dT%H:%M:%S%.3f")
    );
    let _ = writeln!(out, "ORIGINATOR = {}", meta.originator);
    if let Some(id) = &meta.message_id {
        let _ = writeln!(out, "MESSAGE_ID = {id}-{message_type}");
    }
    out.push('\n');
    out.push_str("META_START\n");
    out
}

#[cfg(test)]
pub(crate) mod test_support {
    use super::*;

    /// A three-day forecast shaped like SCD1's (seed 001 Table 1 values near 1 Sep 1993).
    pub fn scd1_like_samples() -> Vec<ForecastSample> {
        let d0 = NaiveDate::from_ymd_opt(1993, 9, 2).unwrap_or_default();
        (0..3)
            .map(|k| ForecastSample {
                date: d0 + chrono::Days::new(k),
                lead_days: k as i64 + 1,
                alpha_deg: 276.4 - 0.95 * k as f64,
                delta_deg: 77.56 - 0.1 * k as f64,
                w_rpm: 85.25 - 0.06 * k as f64,
                sun_aspect_deg: 83.2 - 0.13 * k as f64,
                sun_aspect_out_of_band: false,
                uncertainty: None,
            })
            .collect()
    }

    pub fn meta() -> ProductMeta {
        ProductMeta {
            object_name: "SCD1".into(),
            object_id: "22490".into(),
            international_designator: Some("1993-009B".into()),
            originator: "SPINAXIS".into(),
            creation_date: NaiveDate::from_ymd_opt(2026, 12, 13)
                .and_then(|d| d.and_hms_opt(2, 0, 0))
                .unwrap_or_default(),
            message_id: Some("SCD1-1993-09-02-nightly".into()),
            comments: vec!["mode daily-update, model seed001".into()],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::test_support::*;
    use super::*;

    #[test]
    fn eme2000_axis_differs_from_mean_of_date_by_the_precession() {
        let s = scd1_like_samples()[0];
        let (a, d) = spin_axis_eme2000_deg(&s);
        let v_mod = unit_vector_from_ra_dec(s.alpha_deg.to_radians(), s.delta_deg.to_radians());
        let v_j2000 = unit_vector_from_ra_dec(a.to_radians(), d.to_radians());
        let sep_deg = crate::physics::frames::angle_between_rad(&v_mod, &v_j2000).to_degrees();
        // 6.33 yr × 50.3″/yr of general precession ≈ 0.088°; the axis moves by at most that
        assert!(sep_deg > 0.01 && sep_deg < 0.089, "{sep_deg}");
    }

    #[test]
    fn validation_rejects_bad_samples() {
        let mut s = scd1_like_samples();
        assert_eq!(validate_samples(&[]), Err(ProductError::Empty));
        s[1].date = s[0].date;
        assert!(matches!(
            validate_samples(&s),
            Err(ProductError::NotIncreasing { .. })
        ));
        let mut s = scd1_like_samples();
        s[2].w_rpm = f64::NAN;
        assert!(matches!(
            validate_samples(&s),
            Err(ProductError::InvalidValue { field: "w_rpm", .. })
        ));
        let mut s = scd1_like_samples();
        s[0].alpha_deg = 360.0;
        assert!(matches!(
            validate_samples(&s),
            Err(ProductError::InvalidValue {
                field: "alpha_deg",
                ..
            })
        ));
        assert!(validate_kvn_text("OBJECT_NAME", "SCD1\nX", false).is_err());
        assert!(validate_kvn_text("OBJECT_NAME", " ", false).is_err());
        assert!(validate_kvn_text("COMMENT", "", true).is_ok());
    }
}
