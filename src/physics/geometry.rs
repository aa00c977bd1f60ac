//! Pointing error θ and solar aspect angle θ' of a spin axis (seed 001 §3.3–3.6).
//!
//! Both are angles between two directions given by right ascension and declination in
//! the celestial frame of [`crate::physics::frames`]. The report computes them as
//! arccos of a dot product (eqs. 61–62, 67 and 68, 73–74); we use
//! [`angle_between_rad`] (atan2 of |a × b| and a · b), which is the same angle but keeps
//! full precision for the tiny daily pointing errors (arccos loses all digits below
//! ~1e-8 rad and ~half of them at 1e-4 rad).

use crate::physics::frames::{angle_between_rad, unit_vector_from_ra_dec};
use crate::physics::sun::sun_position;
use crate::physics::time::Epoch;

/// Pointing error θ (rad, in [0, π]): the angle between the predicted spin axis
/// k̂ (α_TA, δ_TA) and the control centre's determined axis K̂′ (α_INPE, δ_INPE) —
/// seed 001 eqs. (61)–(67): cos θ = K̂′ · k̂ with both unit vectors from eq. (65)/(66).
pub fn pointing_error_rad(
    alpha_pred_rad: f64,
    delta_pred_rad: f64,
    alpha_rec_rad: f64,
    delta_rec_rad: f64,
) -> f64 {
    angle_between_rad(
        &unit_vector_from_ra_dec(alpha_pred_rad, delta_pred_rad),
        &unit_vector_from_ra_dec(alpha_rec_rad, delta_rec_rad),
    )
}

/// Solar aspect angle θ' (rad, in [0, π]): the angle between the spin axis k̂ (α, δ) and
/// the Earth→Sun direction û (α_sol, δ_sol) — seed 001 eqs. (68)–(74):
/// cos θ' = cos δ cos α cos δ_sol cos α_sol + cos δ sin α cos δ_sol sin α_sol + sin δ sin δ_sol.
/// The satellite's parallax (≈ 7000 km against 1 au: < 0.003°) is neglected, as in the report.
pub fn sun_aspect_angle_rad(
    alpha_rad: f64,
    delta_rad: f64,
    sun_ra_rad: f64,
    sun_dec_rad: f64,
) -> f64 {
    angle_between_rad(
        &unit_vector_from_ra_dec(alpha_rad, delta_rad),
        &unit_vector_from_ra_dec(sun_ra_rad, sun_dec_rad),
    )
}

/// Solar aspect angle θ' (rad) of the axis (α, δ) with the Sun of
/// [`crate::physics::sun::sun_position`] at `epoch` (eqs. 68–74).
///
/// Note on dates (ERRATA 17): seed 001 Appendix B lists, against each calendar date, the
/// Sun at about 24 h UT of that date; the report's θ' of day D therefore used the Sun of
/// D + 1 day 0 h UTC. Callers reproducing the report pass that epoch.
pub fn sun_aspect_angle_at_rad(alpha_rad: f64, delta_rad: f64, epoch: Epoch) -> f64 {
    let s = sun_position(epoch);
    sun_aspect_angle_rad(alpha_rad, delta_rad, s.ra_rad, s.dec_rad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pointing_error_matches_acos_form_and_keeps_tiny_angles() {
        // Seed 001 eq. (67) written out, for an ordinary angle.
        let (a1, d1) = (234.1_f64.to_radians(), 77.3_f64.to_radians());
        let (a2, d2) = (233.74_f64.to_radians(), 77.69_f64.to_radians());
        let s = d1.cos() * a1.cos() * d2.cos() * a2.cos()
            + a1.sin() * d1.cos() * a2.sin() * d2.cos()
            + d1.sin() * d2.sin();
        assert!((pointing_error_rad(a1, d1, a2, d2) - s.acos()).abs() < 1e-12);
        // A 1e-9 rad declination offset: acos returns 0 (cos 1e-9 rounds to 1); the
        // atan2 form is limited only by the unit vectors' rounding (~1e-16 rad).
        let th = pointing_error_rad(a1, d1, a1, d1 + 1e-9);
        assert!((th - 1e-9).abs() < 1e-15, "{th}");
        // Right-ascension offsets shrink by cos δ.
        let th = pointing_error_rad(a1, d1, a1 + 1e-6, d1);
        assert!((th - 1e-6 * d1.cos()).abs() < 1e-14, "{th}");
        assert_eq!(pointing_error_rad(a1, d1, a1, d1), 0.0);
    }

    #[test]
    fn sun_aspect_of_simple_geometries() {
        // Axis at the pole, Sun on the equator: 90°.
        let th = sun_aspect_angle_rad(0.3, std::f64::consts::FRAC_PI_2, 2.0, 0.0);
        assert!((th - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        // Axis pointing at the Sun: 0; away from it: 180°.
        assert!(sun_aspect_angle_rad(1.0, 0.2, 1.0, 0.2).abs() < 1e-15);
        assert!(
            (sun_aspect_angle_rad(1.0 + std::f64::consts::PI, -0.2, 1.0, 0.2)
                - std::f64::consts::PI)
                .abs()
                < 1e-15
        );
    }

    #[test]
    fn sun_aspect_at_epoch_uses_our_sun() {
        // Axis toward the ecliptic north pole (α = 270°, δ = 90° − ε): θ' = 90° always.
        let (a, d) = (270_f64.to_radians(), (90.0 - 23.439_f64).to_radians());
        for day in [1, 100, 200, 300] {
            let e = Epoch::from_gregorian_utc(2002, 1, 1, 0, 0, 0.0)
                .plus_seconds(86_400.0 * f64::from(day));
            let th = sun_aspect_angle_at_rad(a, d, e).to_degrees();
            assert!((th - 90.0).abs() < 0.01, "day {day}: {th}");
        }
    }
}
