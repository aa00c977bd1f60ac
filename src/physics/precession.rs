//! General precession: mean equator and equinox of date ↔ mean equator and equinox of
//! J2000.0 (EME2000).
//!
//! spinaxis keeps every α, δ in the mean equator and equinox of date (see
//! [`crate::physics::frames`]). Products for other tools (the CCSDS AEM) are written in
//! EME2000, the frame CCSDS messages name `EME2000`, so the spin axis is precessed once, at
//! that edge. Between 1993 and 2002 the correction is 0.10°–0.03°, comparable to the 0.5°
//! pointing tolerance, so it is not negligible.
//!
//! Model: IAU 1976 precession (Lieske et al. 1977, A&A 58, 1), with the angles ζ, z, θ
//! for a start epoch of J2000.0 as given by Meeus, *Astronomical Algorithms* 2nd ed.,
//! eq. (21.3) and the rigorous rotation of eq. (21.4). The time argument is the UTC Julian
//! date (TT − UTC ≈ 1 min shifts the angles by 1e-7°).

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::physics::time::Epoch;

/// One arcsecond in radians.
const ARCSEC_RAD: f64 = std::f64::consts::PI / (180.0 * 3600.0);

/// Precession angles (ζ, z, θ) in radians from J2000.0 to the epoch (Meeus eq. 21.3):
///
/// ```text
/// ζ = 2306.2181″ t + 0.30188″ t² + 0.017998″ t³
/// z = 2306.2181″ t + 1.09468″ t² + 0.018203″ t³
/// θ = 2004.3109″ t − 0.42665″ t² − 0.041833″ t³
/// ```
/// t in Julian centuries from J2000.0.
pub fn precession_angles_rad(epoch: Epoch) -> (f64, f64, f64) {
    let t = epoch.centuries_since_j2000();
    let zeta = (2306.2181 + (0.30188 + 0.017998 * t) * t) * t;
    let z = (2306.2181 + (1.09468 + 0.018203 * t) * t) * t;
    let theta = (2004.3109 - (0.42665 + 0.041833 * t) * t) * t;
    (zeta * ARCSEC_RAD, z * ARCSEC_RAD, theta * ARCSEC_RAD)
}

/// Rotation P mapping components in EME2000 to components in the mean equator and equinox
/// of `epoch`: v_mod = P · v_j2000, P = R₃(−z) · R₂(θ) · R₃(−ζ) (Meeus eq. 21.4 in matrix
/// form; R_k(φ) are frame rotations by φ about axis k).
pub fn dcm_mean_of_date_from_j2000(epoch: Epoch) -> Matrix3<f64> {
    let (zeta, z, theta) = precession_angles_rad(epoch);
    // A frame rotation R_k(φ) is the active rotation by −φ about the same axis.
    let r3_minus_z = Rotation3::from_axis_angle(&Vector3::z_axis(), z);
    let r2_theta = Rotation3::from_axis_angle(&Vector3::y_axis(), -theta);
    let r3_minus_zeta = Rotation3::from_axis_angle(&Vector3::z_axis(), zeta);
    (r3_minus_z * r2_theta * r3_minus_zeta).into_inner()
}

/// Rotation mapping components in the mean equator and equinox of `epoch` to EME2000
/// (the transpose of [`dcm_mean_of_date_from_j2000`]).
pub fn dcm_j2000_from_mean_of_date(epoch: Epoch) -> Matrix3<f64> {
    dcm_mean_of_date_from_j2000(epoch).transpose()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::frames::{angle_between_rad, ra_dec_from_vector, unit_vector_from_ra_dec};

    /// Meeus, *Astronomical Algorithms* 2nd ed., Example 21.b: θ Persei, J2000.0 position
    /// (proper motion applied) α₀ = 41.054063°, δ₀ = 49.227750°, precessed to
    /// 2028 Nov 13.19 (JD 2462088.69): α = 2h46m11.331s, δ = +49°20′54.54″.
    /// Tolerance 1e-5°: the book rounds α to 0.001 s (4e-6°) and δ to 0.01″ (3e-6°).
    #[test]
    fn val_meeus_example_21b() {
        let epoch = Epoch::from_jd_utc(2_462_088.69);
        let v0 = unit_vector_from_ra_dec(41.054063_f64.to_radians(), 49.227750_f64.to_radians());
        let v = dcm_mean_of_date_from_j2000(epoch) * v0;
        let (a, d) = ra_dec_from_vector(&v);
        let alpha_expected_deg = (2.0 + 46.0 / 60.0 + 11.331 / 3600.0) * 15.0;
        let delta_expected_deg = 49.0 + 20.0 / 60.0 + 54.54 / 3600.0;
        assert!(
            (a.to_degrees() - alpha_expected_deg).abs() < 1e-5,
            "{}",
            a.to_degrees()
        );
        assert!(
            (d.to_degrees() - delta_expected_deg).abs() < 1e-5,
            "{}",
            d.to_degrees()
        );
        // and back
        let back = dcm_j2000_from_mean_of_date(epoch) * v;
        assert!(angle_between_rad(&back, &v0) < 1e-12);
    }

    /// The pole of date moves by θ from the J2000 pole; at J2000.0 P is the identity.
    #[test]
    fn pole_moves_by_theta_and_identity_at_j2000() {
        let epoch = Epoch::from_gregorian_utc(1993, 8, 1, 0, 0, 0.0);
        let (_, _, theta) = precession_angles_rad(epoch);
        let pole_of_date_in_j2000 = dcm_j2000_from_mean_of_date(epoch) * Vector3::z();
        assert!(
            (angle_between_rad(&pole_of_date_in_j2000, &Vector3::z()) - theta.abs()).abs() < 1e-15
        );
        // ~20″/yr × 6.4 yr ≈ 0.036°
        assert!(
            (theta.abs().to_degrees() - 0.0356).abs() < 0.001,
            "{}",
            theta.to_degrees()
        );
        let p0 = dcm_mean_of_date_from_j2000(Epoch::from_jd_utc(crate::physics::time::JD_J2000));
        assert!((p0 - Matrix3::identity()).norm() < 1e-15);
        let p = dcm_mean_of_date_from_j2000(epoch);
        assert!((p * p.transpose() - Matrix3::identity()).norm() < 1e-14);
    }
}
