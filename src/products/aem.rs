//! CCSDS Attitude Ephemeris Message, ADM version 2 (CCSDS 504.0-B-2, January 2024), in
//! KVN, with `ATTITUDE_TYPE = SPIN`.
//!
//! Layout written (one segment):
//!
//! ```text
//! CCSDS_AEM_VERS = 2.0
//! COMMENT …                      provenance (mode, model, base record)
//! CREATION_DATE  = 2026-12-13T02:00:00.000
//! ORIGINATOR     = SPINAXIS
//! MESSAGE_ID     = SCD1-…-AEM    (when given)
//!
//! META_START
//! COMMENT …                      frames, the spin phase convention, what OBJECT_ID is
//! OBJECT_NAME    = SCD1
//! OBJECT_ID      = 1993-009B     (the international designator; see below)
//! CENTER_NAME    = EARTH
//! REF_FRAME_A    = EME2000
//! REF_FRAME_B    = SC_BODY_1
//! TIME_SYSTEM    = UTC
//! START_TIME     = first epoch
//! STOP_TIME      = last epoch
//! ATTITUDE_TYPE  = SPIN
//! META_STOP
//!
//! DATA_START
//! epoch  SPIN_ALPHA [deg]  SPIN_DELTA [deg]  SPIN_ANGLE [deg]  SPIN_ANGLE_VEL [deg/s]
//! DATA_STOP
//! ```
//!
//! The metadata keys appear in the order of the ADM v2 AEM metadata table (ADM v2 dropped
//! v1's `ATTITUDE_DIR`; the rotation is always from frame A to frame B).
//!
//! **Frame A.** spinaxis's α, δ are referred to the mean equator and equinox of date (the
//! CCS/INPE convention; [`crate::physics::frames`]). CCSDS has no standard frame name that
//! a receiving tool (Orekit, GMAT, STK) reliably maps to "mean of date", while `EME2000`
//! is universal, so the writer precesses each sample's axis from its own date to J2000.0
//! (IAU 1976, [`crate::physics::precession`]) and writes `REF_FRAME_A = EME2000`. The CSV
//! product keeps the mean-of-date values the rest of spinaxis shows, plus the EME2000 pair,
//! so the two files can be compared.
//!
//! **OBJECT_ID** is the satellite's international designator (COSPAR id, `1993-009B`), as
//! CCSDS 504.0-B-2 recommends, with its NORAD catalogue number in a metadata `COMMENT`.
//! A satellite whose designator is not known gets its NORAD number there (its name when
//! that is not known either), and a `COMMENT` says which it is.
//!
//! **Frame B** is `SC_BODY_1`, the satellite body frame whose z axis is the spin axis.
//!
//! **SPIN_ANGLE.** The control centre's daily records determine α, δ and W but not the
//! spin phase. The writer therefore integrates the predicted spin rate (trapezoidal rule
//! between samples) from SPIN_ANGLE = 0° at `START_TIME`: it is a propagated phase with an
//! arbitrary origin, stated in a `COMMENT`. `SPIN_ANGLE_VEL` is W converted once:
//! 1 rpm = 6 deg/s. A second `COMMENT` warns that the daily samples are tens of
//! thousands of turns apart (SCD2 at 33 rpm: 48 000 turns a day), so a reader that
//! interpolates SPIN_ANGLE between them (Orekit, STK) gets a meaningless phase.
//!
//! Numbers: angles with 6 decimals (1e-6° ≪ the 0.01° the forecasts mean), rates with 6.

use std::fmt::Write as _;

use super::{
    ANGLE_DECIMALS, ForecastSample, ProductError, ProductMeta, kvn_header,
    object_id_is_norad_number, printed_angle_0_360_deg, spin_axis_eme2000_deg, validate_meta_texts,
    validate_samples,
};

pub use crate::units::DEG_S_PER_RPM;

/// The `REF_FRAME_A` written.
pub const REF_FRAME_A: &str = "EME2000";
/// The `REF_FRAME_B` written.
pub const REF_FRAME_B: &str = "SC_BODY_1";

/// Formats an epoch (00:00 UTC of `date`) as CCSDS ASCII time code A, `YYYY-MM-DDThh:mm:ss.sss`.
pub fn ccsds_epoch(date: chrono::NaiveDate) -> String {
    format!("{}T00:00:00.000", date.format("%Y-%m-%d"))
}

/// Spin phase (deg, [0, 360)) at each sample: 0 at the first, then the trapezoidal
/// integral of W: φₖ₊₁ = φₖ + 360°·(Wₖ + Wₖ₊₁)/2·Δtₖ (W in rpm, Δt in minutes), mod 360°.
pub fn integrated_spin_angles_deg(samples: &[ForecastSample]) -> Vec<f64> {
    let mut out = Vec::with_capacity(samples.len());
    let mut phase_rev = 0.0_f64; // fraction of a revolution, [0, 1)
    for (k, s) in samples.iter().enumerate() {
        if k > 0 {
            let prev = &samples[k - 1];
            let dt_min = (s.date - prev.date).num_seconds() as f64 / 60.0;
            let revs = 0.5 * (prev.w_rpm + s.w_rpm) * dt_min;
            phase_rev = (phase_rev + revs.fract()).rem_euclid(1.0);
        }
        let deg = phase_rev * 360.0;
        out.push(if deg >= 360.0 { 0.0 } else { deg });
    }
    out
}

/// Writes the AEM (KVN text, lines ending in `\n`).
///
/// Errors: [`ProductError::Empty`], [`ProductError::NotIncreasing`],
/// [`ProductError::InvalidValue`] for bad samples, [`ProductError::InvalidText`] for a
/// name, identifier or comment that cannot go on a KVN line.
pub fn write_aem(meta: &ProductMeta, samples: &[ForecastSample]) -> Result<String, ProductError> {
    validate_samples(samples)?;
    validate_meta_texts(meta, "OBJECT_ID")?;
    let (first, last) = match (samples.first(), samples.last()) {
        (Some(f), Some(l)) => (f, l),
        _ => return Err(ProductError::Empty),
    };

    let mut out = kvn_header("CCSDS_AEM_VERS", "AEM", meta);
    // `write!` into a String cannot fail; the results are ignored with `let _`.
    out.push_str("COMMENT SPIN_ALPHA/SPIN_DELTA: spin axis precessed (IAU 1976) from the mean equator and equinox of date to EME2000\n");
    out.push_str(
        "COMMENT REF_FRAME_B SC_BODY_1: satellite body frame, z axis along the spin axis\n",
    );
    out.push_str("COMMENT SPIN_ANGLE: spin phase integrated from the predicted rate, origin 0 deg at START_TIME (not observed)\n");
    out.push_str("COMMENT SPIN_ANGLE: samples a day apart hold about 10^4-10^5 turns between them; do not interpolate SPIN_ANGLE between samples (propagate it with SPIN_ANGLE_VEL)\n");
    let norad = object_id_is_norad_number(meta);
    let object_id = match &meta.international_designator {
        Some(designator) => {
            if norad {
                let _ = writeln!(
                    out,
                    "COMMENT OBJECT_ID: international designator; NORAD catalogue number {}",
                    meta.object_id
                );
            }
            designator
        }
        None => {
            out.push_str(if norad {
                "COMMENT OBJECT_ID: NORAD catalogue number, the international designator is not known\n"
            } else {
                "COMMENT OBJECT_ID: the satellite's name, neither its international designator nor its NORAD catalogue number is known\n"
            });
            &meta.object_id
        }
    };
    let _ = writeln!(out, "OBJECT_NAME = {}", meta.object_name);
    let _ = writeln!(out, "OBJECT_ID = {object_id}");
    out.push_str("CENTER_NAME = EARTH\n");
    let _ = writeln!(out, "REF_FRAME_A = {REF_FRAME_A}");
    let _ = writeln!(out, "REF_FRAME_B = {REF_FRAME_B}");
    out.push_str("TIME_SYSTEM = UTC\n");
    let _ = writeln!(out, "START_TIME = {}", ccsds_epoch(first.date));
    let _ = writeln!(out, "STOP_TIME = {}", ccsds_epoch(last.date));
    out.push_str("ATTITUDE_TYPE = SPIN\n");
    out.push_str("META_STOP\n\n");
    out.push_str("DATA_START\n");
    out.push_str(
        "COMMENT epoch SPIN_ALPHA[deg] SPIN_DELTA[deg] SPIN_ANGLE[deg] SPIN_ANGLE_VEL[deg/s]\n",
    );
    let angles = integrated_spin_angles_deg(samples);
    for (s, angle_deg) in samples.iter().zip(angles) {
        let (alpha_deg, delta_deg) = spin_axis_eme2000_deg(s);
        let _ = writeln!(
            out,
            "{} {} {delta_deg:.ANGLE_DECIMALS$} {} {:.6}",
            ccsds_epoch(s.date),
            printed_angle_0_360_deg(alpha_deg),
            printed_angle_0_360_deg(angle_deg),
            s.w_rpm * DEG_S_PER_RPM
        );
    }
    out.push_str("DATA_STOP\n");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{meta, scd1_like_samples};
    use super::*;

    #[test]
    fn spin_angle_integrates_rate() {
        let mut s = scd1_like_samples();
        // constant 90.0005 rpm over one day: 129600.72 rev → phase 0.72 rev = 259.2°
        for x in &mut s {
            x.w_rpm = 90.0005;
        }
        let a = integrated_spin_angles_deg(&s);
        assert_eq!(a[0], 0.0);
        assert!((a[1] - 259.2).abs() < 1e-6, "{}", a[1]);
        assert!((a[2] - (2.0 * 259.2 - 360.0)).abs() < 1e-6, "{}", a[2]);
    }

    /// A phase a hair below a whole turn is written 0.000000, never 360.000000: a
    /// constant rate of (48 255 − 1e-9) rev/day leaves 359.99999964° after one day.
    #[test]
    fn a_phase_just_below_a_whole_turn_is_written_as_zero() {
        let mut s = scd1_like_samples();
        for x in &mut s {
            x.w_rpm = (48_255.0 - 1e-9) / 1440.0;
        }
        let a = integrated_spin_angles_deg(&s);
        assert!(a[1] < 360.0 && a[1] > 359.9999, "{}", a[1]);
        let text = write_aem(&meta(), &s).unwrap();
        let day2 = text.lines().find(|l| l.starts_with("1993-09-03T")).unwrap();
        let spin_angle = day2.split_whitespace().nth(3).unwrap();
        assert_eq!(spin_angle, "0.000000", "{day2}");
        assert_eq!(printed_angle_0_360_deg(359.999_999_7), "0.000000");
        assert_eq!(printed_angle_0_360_deg(359.999_999_4), "359.999999");
        assert_eq!(printed_angle_0_360_deg(-1e-9), "0.000000");
    }

    #[test]
    fn writes_header_metadata_and_one_line_per_sample() {
        let text = write_aem(&meta(), &scd1_like_samples()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "CCSDS_AEM_VERS = 2.0");
        assert!(text.contains("\nATTITUDE_TYPE = SPIN\n"));
        assert!(text.contains("\nSTART_TIME = 1993-09-02T00:00:00.000\n"));
        assert!(text.contains("\nSTOP_TIME = 1993-09-04T00:00:00.000\n"));
        let data: Vec<&str> = lines
            .iter()
            .copied()
            .filter(|l| l.starts_with("1993-"))
            .collect();
        assert_eq!(data.len(), 3);
        let fields: Vec<&str> = data[0].split_whitespace().collect();
        assert_eq!(fields.len(), 5);
        // W = 85.25 rpm → 511.5 deg/s
        assert_eq!(fields[4], "511.500000");
    }

    /// CCSDS 504.0-B-2 recommends the international designator for OBJECT_ID: SCD1 is
    /// 1993-009B, its NORAD number 22490 goes into a comment.
    #[test]
    fn object_id_is_the_international_designator_when_known() {
        let text = write_aem(&meta(), &scd1_like_samples()).unwrap();
        assert!(text.contains("\nOBJECT_ID = 1993-009B\n"), "{text}");
        assert!(!text.contains("OBJECT_ID = 22490"), "{text}");
        let meta_block = text.split("META_START\n").nth(1).unwrap();
        let comment = "COMMENT OBJECT_ID: international designator; NORAD catalogue number 22490\n";
        assert!(
            meta_block.find(comment) < meta_block.find("OBJECT_NAME"),
            "{text}"
        );
    }

    /// Without a designator the AEM names the NORAD number, or the name without one, and
    /// says so.
    #[test]
    fn object_id_falls_back_to_the_norad_number_then_the_name() {
        let mut m = meta();
        m.international_designator = None;
        let text = write_aem(&m, &scd1_like_samples()).unwrap();
        assert!(text.contains("\nOBJECT_ID = 22490\n"), "{text}");
        assert!(text.contains(
            "\nCOMMENT OBJECT_ID: NORAD catalogue number, the international designator is not known\n"
        ));
        m.object_id = m.object_name.clone();
        let text = write_aem(&m, &scd1_like_samples()).unwrap();
        assert!(text.contains("\nOBJECT_ID = SCD1\n"), "{text}");
        assert!(
            text.contains("COMMENT OBJECT_ID: the satellite's name"),
            "{text}"
        );
        m.international_designator = Some("1993-009B\nMETA_STOP".into());
        assert!(matches!(
            write_aem(&m, &scd1_like_samples()),
            Err(ProductError::InvalidText {
                field: "INTERNATIONAL_DESIGNATOR",
                ..
            })
        ));
    }

    #[test]
    fn rejects_text_that_breaks_kvn() {
        let mut m = meta();
        m.object_name = "SCD1\nMETA_STOP".into();
        assert!(matches!(
            write_aem(&m, &scd1_like_samples()),
            Err(ProductError::InvalidText { .. })
        ));
    }
}
