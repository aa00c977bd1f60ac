//! CCSDS Attitude Comprehensive Message, ADM version 2 (CCSDS 504.0-B-2 §5), in KVN,
//! carrying the covariance of the predicted spin axis beside the AEM of [`super::aem`].
//!
//! Layout written (one covariance time history, CCSDS 504.0-B-2 Table 5-6):
//!
//! ```text
//! CCSDS_ACM_VERS    = 2.0
//! COMMENT …                      provenance (mode, model, base record)
//! CREATION_DATE     = …
//! ORIGINATOR        = SPINAXIS
//! MESSAGE_ID        = …-ACM      (when given)
//!
//! META_START
//! OBJECT_NAME       = SCD1
//! INTERNATIONAL_DESIGNATOR = 1993-009B  (when known)
//! CATALOG_NAME      = SATCAT     (OBJECT_DESIGNATOR = the NORAD number, when numeric)
//! OBJECT_DESIGNATOR = 22490
//! CENTER_NAME       = EARTH
//! TIME_SYSTEM       = UTC
//! EPOCH_TZERO       = first epoch
//! ACM_DATA_ELEMENTS = COV
//! START_TIME        = first epoch
//! STOP_TIME         = last epoch
//! META_STOP
//!
//! COV_START
//! COMMENT …                      what the three terms are
//! COV_BASIS         = PREDICTED
//! COV_REF_FRAME     = SC_BODY_1
//! COV_TYPE          = ANGLE
//! t [s from EPOCH_TZERO]  var_x [deg²]  var_y [deg²]  var_z [deg²]
//! COV_STOP
//! ```
//!
//! An ACM covariance line holds the diagonal of the covariance only (CCSDS 504.0-B-2 Table
//! 5-6; `ANGLE` = three attitude-error angles, deg², annex B §B6), so the predicted axis
//! covariance Σ (tangent plane east/north at the axis, rad²) is written in the body frame
//! `SC_BODY_1` (z = spin axis) as the spin-averaged transverse variance: a body x or y
//! axis turning at W sees an axis error of variance (Σ_ee + Σ_nn)/2 about it, the same for
//! both. The third term, the error of the spin phase about z, is not observed by the daily
//! records (the AEM's `SPIN_ANGLE` has an arbitrary origin): it is written as the variance
//! of a phase uniform over 360°, 360²/12 = 10 800 deg². The full 2×2 Σ (with its east–north
//! correlation) stays in the engine's rows (`axis_cov_*_rad2`).

use std::fmt::Write as _;

use chrono::NaiveDate;

use super::aem::{REF_FRAME_B, ccsds_epoch};
use super::{
    ProductError, ProductMeta, check_increasing, kvn_header, object_id_is_norad_number,
    validate_meta_texts,
};

/// Variance written for the unobserved spin phase: a phase uniform over 360° (deg²).
pub const SPIN_PHASE_VARIANCE_DEG2: f64 = 360.0 * 360.0 / 12.0;

/// The axis covariance of one predicted day, at 00:00 UTC of `date`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CovarianceSample {
    /// Day of the prediction; the epoch is 00:00 UTC.
    pub date: NaiveDate,
    /// Axis error covariance in the tangent plane (east, north), rad².
    pub axis_cov_rad2: [[f64; 2]; 2],
}

/// The spin-averaged transverse variance (Σ_ee + Σ_nn)/2 of a sample, deg².
pub fn transverse_variance_deg2(sample: &CovarianceSample) -> f64 {
    let c = &sample.axis_cov_rad2;
    0.5 * (c[0][0] + c[1][1]) * 1.0_f64.to_degrees().powi(2)
}

/// Writes the ACM (KVN text, lines ending in `\n`).
///
/// Errors: [`ProductError::Empty`], [`ProductError::NotIncreasing`],
/// [`ProductError::InvalidValue`] for a covariance that is not finite and non-negative on
/// its diagonal, [`ProductError::InvalidText`] for a name, identifier or comment that
/// cannot go on a KVN line.
pub fn write_acm(meta: &ProductMeta, samples: &[CovarianceSample]) -> Result<String, ProductError> {
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return Err(ProductError::Empty);
    };
    check_increasing(samples.iter().map(|s| s.date))?;
    for s in samples {
        let c = &s.axis_cov_rad2;
        for (field, v) in [
            ("axis_cov_east_rad2", c[0][0]),
            ("axis_cov_north_rad2", c[1][1]),
            ("axis_cov_east_north_rad2", c[0][1]),
        ] {
            if !v.is_finite() || (field != "axis_cov_east_north_rad2" && v < 0.0) {
                return Err(ProductError::InvalidValue {
                    field,
                    value: v,
                    date: s.date,
                });
            }
        }
    }
    validate_meta_texts(meta, "OBJECT_DESIGNATOR")?;

    let mut out = kvn_header("CCSDS_ACM_VERS", "ACM", meta);
    // `write!` into a String cannot fail; the results are ignored with `let _`.
    out.push_str("COMMENT covariance of the predicted spin axis; the axis itself is in the AEM of the same forecast\n");
    let _ = writeln!(out, "OBJECT_NAME = {}", meta.object_name);
    if let Some(designator) = &meta.international_designator {
        let _ = writeln!(out, "INTERNATIONAL_DESIGNATOR = {designator}");
    }
    if object_id_is_norad_number(meta) {
        out.push_str("CATALOG_NAME = SATCAT\n");
        let _ = writeln!(out, "OBJECT_DESIGNATOR = {}", meta.object_id);
    }
    out.push_str("CENTER_NAME = EARTH\n");
    out.push_str("TIME_SYSTEM = UTC\n");
    let _ = writeln!(out, "EPOCH_TZERO = {}", ccsds_epoch(first.date));
    out.push_str("ACM_DATA_ELEMENTS = COV\n");
    let _ = writeln!(out, "START_TIME = {}", ccsds_epoch(first.date));
    let _ = writeln!(out, "STOP_TIME = {}", ccsds_epoch(last.date));
    out.push_str("META_STOP\n\n");
    out.push_str("COV_START\n");
    out.push_str("COMMENT time s from EPOCH_TZERO then variances deg2 of the attitude error about body x y z\n");
    out.push_str("COMMENT x and y: spin-averaged transverse axis error (var_east + var_north)/2\n");
    out.push_str("COMMENT z: spin phase not observed, variance of a phase uniform over 360 deg\n");
    out.push_str("COV_BASIS = PREDICTED\n");
    let _ = writeln!(out, "COV_REF_FRAME = {REF_FRAME_B}");
    out.push_str("COV_TYPE = ANGLE\n");
    for s in samples {
        let t_s = (s.date - first.date).num_seconds();
        let v = transverse_variance_deg2(s);
        let _ = writeln!(
            out,
            "{t_s}.000 {v:.6e} {v:.6e} {SPIN_PHASE_VARIANCE_DEG2:.6e}"
        );
    }
    out.push_str("COV_STOP\n");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::super::test_support::meta;
    use super::*;

    fn samples() -> Vec<CovarianceSample> {
        let d0 = NaiveDate::from_ymd_opt(1993, 9, 2).unwrap_or_default();
        (0..3)
            .map(|k| {
                let s = (0.05 * (k + 1) as f64).to_radians();
                CovarianceSample {
                    date: d0 + chrono::Days::new(k),
                    axis_cov_rad2: [[s * s, 0.2 * s * s], [0.2 * s * s, 0.5 * s * s]],
                }
            })
            .collect()
    }

    #[test]
    fn writes_metadata_and_one_covariance_line_per_day() {
        let text = write_acm(&meta(), &samples()).unwrap();
        assert!(text.starts_with("CCSDS_ACM_VERS = 2.0\n"));
        for line in [
            "OBJECT_NAME = SCD1",
            "INTERNATIONAL_DESIGNATOR = 1993-009B",
            "CATALOG_NAME = SATCAT",
            "OBJECT_DESIGNATOR = 22490",
            "TIME_SYSTEM = UTC",
            "EPOCH_TZERO = 1993-09-02T00:00:00.000",
            "STOP_TIME = 1993-09-04T00:00:00.000",
            "COV_TYPE = ANGLE",
            "COV_REF_FRAME = SC_BODY_1",
        ] {
            assert!(text.contains(&format!("\n{line}\n")), "{line}\n{text}");
        }
        let data: Vec<Vec<f64>> = text
            .lines()
            .skip_while(|l| *l != "COV_TYPE = ANGLE")
            .skip(1)
            .take_while(|l| *l != "COV_STOP")
            .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(data.len(), 3);
        // Day 2: σ_e = 0.15°, σ_n² = 0.5 σ_e² → (0.0225 + 0.01125)/2 deg².
        assert_eq!(data[2][0], 172_800.0);
        assert!((data[2][1] - 0.016_875).abs() < 1e-8, "{:?}", data[2]);
        assert_eq!(data[2][1], data[2][2]);
        assert_eq!(data[2][3], 10_800.0);
        for l in text.lines() {
            assert!(l.len() <= 254, "KVN line too long: {l}");
        }
    }

    /// The ACM's metadata follows CCSDS 504.0-B-2 Table 5-3: OBJECT_NAME,
    /// INTERNATIONAL_DESIGNATOR, CATALOG_NAME, OBJECT_DESIGNATOR; a designator not known is
    /// left out (the keyword is optional), the NORAD number stays.
    #[test]
    fn international_designator_follows_the_object_name_when_known() {
        let text = write_acm(&meta(), &samples()).unwrap();
        assert!(
            text.contains(
                "\nOBJECT_NAME = SCD1\nINTERNATIONAL_DESIGNATOR = 1993-009B\nCATALOG_NAME = SATCAT\nOBJECT_DESIGNATOR = 22490\n"
            ),
            "{text}"
        );
        let mut m = meta();
        m.international_designator = None;
        let text = write_acm(&m, &samples()).unwrap();
        assert!(!text.contains("INTERNATIONAL_DESIGNATOR"), "{text}");
        assert!(text.contains("\nOBJECT_DESIGNATOR = 22490\n"), "{text}");
    }

    #[test]
    fn refuses_empty_unordered_and_bad_covariances() {
        assert_eq!(write_acm(&meta(), &[]), Err(ProductError::Empty));
        let mut s = samples();
        s.swap(0, 1);
        assert!(matches!(
            write_acm(&meta(), &s),
            Err(ProductError::NotIncreasing { .. })
        ));
        let mut s = samples();
        s[1].axis_cov_rad2[1][1] = -1e-9;
        assert!(matches!(
            write_acm(&meta(), &s),
            Err(ProductError::InvalidValue { .. })
        ));
        s[1].axis_cov_rad2[1][1] = f64::NAN;
        assert!(write_acm(&meta(), &s).is_err());
    }
}
