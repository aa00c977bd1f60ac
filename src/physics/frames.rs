//! Directions and reference frames.
//!
//! **Celestial frame.** Every right ascension and declination in spinaxis — the spin axis
//! α, δ of the control-centre records, the Sun, the orbital node Ω — is referred to the
//! mean equator and equinox of date (the frame the CCS/INPE records and the Astronomical
//! Almanac tables of seed 001 Appendix B use). The difference between the Sun's apparent
//! and mean-of-date coordinates (nutation, aberration: < 0.006°) is neglected. No
//! precession is applied anywhere, so all directions are mutually consistent.
//!
//! Frames (all right-handed, orthonormal):
//! - equatorial `(Î, Ĵ, K̂)`: Î to the equinox, K̂ to the celestial pole;
//! - satellite `(î, ĵ, k̂)` of seed 001 eq. (2)–(3): k̂ along the spin axis (α, δ),
//!   î = (−sin α, cos α, 0) in the equator, ĵ = k̂ × î;
//! - orbital `(î_o, ĵ_o, k̂_o)` of seed 001 eqs. (4)–(6): î_o along the radius vector,
//!   ĵ_o along-track in the orbit plane, k̂_o along the orbit normal.
//!
//! Rotation matrices are named by direction: `dcm_b_from_a` maps components in frame `a`
//! to components in frame `b` (v_b = M·v_a).

use nalgebra::{Matrix3, Vector3};

/// Unit vector of the direction with right ascension `alpha_rad` and declination
/// `delta_rad`: (cos δ cos α, cos δ sin α, sin δ) — seed 001 eqs. (65)/(71).
pub fn unit_vector_from_ra_dec(alpha_rad: f64, delta_rad: f64) -> Vector3<f64> {
    let (sa, ca) = alpha_rad.sin_cos();
    let (sd, cd) = delta_rad.sin_cos();
    Vector3::new(cd * ca, cd * sa, sd)
}

/// Right ascension in [0, 2π) and declination in [−π/2, π/2] (rad) of a non-zero vector.
///
/// α = atan2(y, x), δ = atan2(z, √(x² + y²)); at the poles α is 0 by convention.
pub fn ra_dec_from_vector(v: &Vector3<f64>) -> (f64, f64) {
    let rho = v.x.hypot(v.y);
    let delta = v.z.atan2(rho);
    let alpha = if rho == 0.0 {
        0.0
    } else {
        v.y.atan2(v.x).rem_euclid(std::f64::consts::TAU)
    };
    (alpha, delta)
}

/// Angle between two non-zero vectors (rad, in [0, π]).
///
/// θ = atan2(|a × b|, a · b): unlike acos(a·b) (seed 001 eqs. 61–62 and 68, 74) this keeps
/// full relative precision for tiny angles (acos loses all digits below ~1e-8 rad) and
/// near π, and does not need the inputs normalised.
pub fn angle_between_rad(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Wraps an angle (rad) into [0, 2π).
pub fn wrap_two_pi(angle_rad: f64) -> f64 {
    angle_rad.rem_euclid(std::f64::consts::TAU)
}

/// Wraps an angle (rad) into (−π, π]: the signed difference of two azimuths.
pub fn wrap_pi(angle_rad: f64) -> f64 {
    let w = angle_rad.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

/// Equatorial → satellite rotation R₁ of seed 001 eq. (3):
///
/// ```text
///     ⎡ −sin α          cos α         0     ⎤
/// R₁ = ⎢ −cos α sin δ   −sin α sin δ   cos δ ⎥
///     ⎣  cos α cos δ    sin α cos δ   sin δ ⎦
/// ```
/// Rows are î, ĵ, k̂ in equatorial components, so v_sat = R₁ · v_eq.
pub fn dcm_sat_from_equatorial(alpha_rad: f64, delta_rad: f64) -> Matrix3<f64> {
    let (sa, ca) = alpha_rad.sin_cos();
    let (sd, cd) = delta_rad.sin_cos();
    Matrix3::new(-sa, ca, 0.0, -ca * sd, -sa * sd, cd, ca * cd, sa * cd, sd)
}

/// Equatorial → orbital rotation R₂ of seed 001 eqs. (4)–(6), the 3-1-3 sequence
/// R₃(ω + ν) · R₁(I) · R₃(Ω) (Bate, Mueller & White 1971): rows are î_o (radial),
/// ĵ_o (in-plane, along-track), k̂_o (orbit normal) in equatorial components.
///
/// `raan_rad` = Ω, `inclination_rad` = I, `arg_latitude_rad` = u = ω + ν.
pub fn dcm_orbital_from_equatorial(
    raan_rad: f64,
    inclination_rad: f64,
    arg_latitude_rad: f64,
) -> Matrix3<f64> {
    let (so, co) = raan_rad.sin_cos();
    let (si, ci) = inclination_rad.sin_cos();
    let (su, cu) = arg_latitude_rad.sin_cos();
    Matrix3::new(
        co * cu - so * su * ci,
        so * cu + co * su * ci,
        su * si,
        -co * su - so * cu * ci,
        -so * su + co * cu * ci,
        cu * si,
        so * si,
        -co * si,
        ci,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn ra_dec_round_trip() {
        for &(a, d) in &[(0.1, 0.2), (4.0, -1.2), (6.2, 1.5), (3.0, 0.0)] {
            let v = unit_vector_from_ra_dec(a, d);
            assert!((v.norm() - 1.0).abs() < 1e-15);
            let (a2, d2) = ra_dec_from_vector(&(v * 3.0));
            assert!((a2 - a).abs() < 1e-13 && (d2 - d).abs() < 1e-13);
        }
    }

    #[test]
    fn satellite_frame_third_row_is_spin_axis_and_matrix_is_rotation() {
        let (a, d) = (234.1_f64.to_radians(), 77.3_f64.to_radians());
        let r1 = dcm_sat_from_equatorial(a, d);
        let k = unit_vector_from_ra_dec(a, d);
        assert!(
            (r1 * k - Vector3::z()).norm() < 1e-15,
            "the spin axis is +k̂ in the satellite frame"
        );
        assert!((r1 * r1.transpose() - Matrix3::identity()).norm() < 1e-15);
        assert!((r1.determinant() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn orbital_frame_rows_are_radial_along_track_normal() {
        let (raan, inc, u) = (0.3, 0.4, 1.1);
        let r2 = dcm_orbital_from_equatorial(raan, inc, u);
        // Radial direction built independently: rotate (cos u, sin u, 0) by I then Ω.
        let r_pf = Vector3::new(u.cos(), u.sin(), 0.0);
        let rot = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), raan)
            * nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), inc);
        let r_eq = rot * r_pf;
        assert!((r2.row(0).transpose() - r_eq).norm() < 1e-15);
        let n_eq = rot * Vector3::z();
        assert!((r2.row(2).transpose() - n_eq).norm() < 1e-15);
        assert!((r2.determinant() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn tiny_angles_keep_precision() {
        let a = unit_vector_from_ra_dec(1.0, 0.5);
        let b = unit_vector_from_ra_dec(1.0, 0.5 + 1e-10);
        // Component rounding (~1e-16) bounds the error; acos(a·b) would return 0 here
        // (a·b rounds to 1), an error of the full 1e-10.
        assert!((angle_between_rad(&a, &b) - 1e-10).abs() < 1e-15);
        assert!(
            a.dot(&b).clamp(-1.0, 1.0).acos() < 1e-12,
            "acos loses the angle"
        );
        assert!((angle_between_rad(&a, &(-a)) - PI).abs() < 1e-15);
    }

    #[test]
    fn wraps() {
        assert!((wrap_two_pi(-0.1) - (2.0 * PI - 0.1)).abs() < 1e-15);
        assert!((wrap_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
    }
}
