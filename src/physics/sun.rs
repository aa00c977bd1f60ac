//! The Sun's apparent direction (low-precision ephemeris).
//!
//! Source: *The Astronomical Almanac*, section C, "Low-precision formulas for the Sun"
//! (U.S. Naval Observatory / HM Nautical Almanac Office; the same formulas every edition
//! since 1984). Stated accuracy: 0.01° in right ascension and declination between 1950
//! and 2050. With n = JD − 2451545.0:
//!
//! ```text
//! L = 280.460° + 0.9856474° n          mean longitude (aberration included)
//! g = 357.528° + 0.9856003° n          mean anomaly
//! λ = L + 1.915° sin g + 0.020° sin 2g ecliptic longitude
//! ε = 23.439° − 0.0000004° n           obliquity of the ecliptic
//! α = atan2(cos ε sin λ, cos λ),  δ = asin(sin ε sin λ)
//! R = 1.00014 − 0.01671 cos g − 0.00014 cos 2g   (au)
//! ```
//! The result is the apparent direction referred to the equator and equinox of date,
//! the frame of [`crate::physics::frames`] (the < 0.006° nutation difference to the mean
//! equinox is inside the formula's error). The Almanac's n is counted in TT; we use the
//! UTC Julian date (TT − UTC ≈ 60 s moves the Sun by 0.0007°, see [`crate::physics::time`]).
//!
//! Seed 001 §3.6 takes α_sol, δ_sol from the Almanac tables (its Appendix B); the
//! validation test `tests/validation/physics001.rs` compares this module with that table.

use crate::physics::frames::{unit_vector_from_ra_dec, wrap_two_pi};
use crate::physics::time::Epoch;
use nalgebra::Vector3;

/// The Sun's apparent geocentric position at an epoch (equator and equinox of date).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunPosition {
    /// Apparent right ascension α_sol (rad, in [0, 2π)).
    pub ra_rad: f64,
    /// Apparent declination δ_sol (rad).
    pub dec_rad: f64,
    /// Apparent ecliptic longitude λ (rad, in [0, 2π)).
    pub ecliptic_longitude_rad: f64,
    /// Earth–Sun distance R (astronomical units).
    pub distance_au: f64,
}

impl SunPosition {
    /// Unit vector from the Earth to the Sun in the equatorial frame of date — the û of
    /// seed 001 eq. (72).
    pub fn unit_vector(&self) -> Vector3<f64> {
        unit_vector_from_ra_dec(self.ra_rad, self.dec_rad)
    }
}

/// Apparent right ascension, declination, ecliptic longitude and distance of the Sun at
/// `epoch` — Astronomical Almanac low-precision formulas (see the module docs; accuracy
/// 0.01° in α and δ for 1950–2050).
pub fn sun_position(epoch: Epoch) -> SunPosition {
    let n = epoch.days_since_j2000();
    let l_deg = 280.460 + 0.985_647_4 * n;
    let g = (357.528 + 0.985_600_3 * n).rem_euclid(360.0).to_radians();
    let lambda = wrap_two_pi((l_deg + 1.915 * g.sin() + 0.020 * (2.0 * g).sin()).to_radians());
    let eps = (23.439 - 0.000_000_4 * n).to_radians();
    let (sl, cl) = lambda.sin_cos();
    let ra = wrap_two_pi((eps.cos() * sl).atan2(cl));
    let dec = (eps.sin() * sl).asin();
    let distance_au = 1.000_14 - 0.016_71 * g.cos() - 0.000_14 * (2.0 * g).cos();
    SunPosition {
        ra_rad: ra,
        dec_rad: dec,
        ecliptic_longitude_rad: lambda,
        distance_au,
    }
}

/// Unit vector Earth → Sun (equatorial frame of date) at `epoch`; see [`sun_position`].
pub fn sun_unit_vector(epoch: Epoch) -> Vector3<f64> {
    sun_position(epoch).unit_vector()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn almanac_worked_example_meeus_25a() {
        // Meeus, Astronomical Algorithms 2nd ed., Example 25.a: 1992-10-13 0h TD,
        // apparent α = 198.38083°, δ = −7.78507° (full theory). The low-precision
        // formula must land within its stated 0.01°.
        let s = sun_position(Epoch::from_gregorian_utc(1992, 10, 13, 0, 0, 0.0));
        assert!(
            (s.ra_rad.to_degrees() - 198.380_83).abs() < 0.01,
            "{}",
            s.ra_rad.to_degrees()
        );
        assert!(
            (s.dec_rad.to_degrees() + 7.785_07).abs() < 0.01,
            "{}",
            s.dec_rad.to_degrees()
        );
        // Meeus gives R = 0.99766 au there.
        assert!((s.distance_au - 0.997_66).abs() < 2e-4, "{}", s.distance_au);
    }

    #[test]
    fn equinoxes_and_solstices() {
        // March equinox 2002-03-20 19:16 UTC: δ = 0, α = 0 (within the formula's error
        // plus ~1 min of timing).
        let s = sun_position(Epoch::from_gregorian_utc(2002, 3, 20, 19, 16, 0.0));
        assert!(
            s.dec_rad.to_degrees().abs() < 0.01,
            "{}",
            s.dec_rad.to_degrees()
        );
        let ra = s.ra_rad.to_degrees();
        assert!(!(0.02..=359.98).contains(&ra), "{ra}");
        // June solstice 1993-06-21 09:00 UTC: δ = ε ≈ 23.44°, α = 90°.
        let s = sun_position(Epoch::from_gregorian_utc(1993, 6, 21, 9, 0, 0.0));
        assert!(
            (s.dec_rad.to_degrees() - 23.44).abs() < 0.01,
            "{}",
            s.dec_rad.to_degrees()
        );
        assert!(
            (s.ra_rad.to_degrees() - 90.0).abs() < 0.05,
            "{}",
            s.ra_rad.to_degrees()
        );
    }

    #[test]
    fn unit_vector_is_unit_and_matches_angles() {
        let s = sun_position(Epoch::from_gregorian_utc(2002, 2, 1, 0, 0, 0.0));
        let u = s.unit_vector();
        assert!((u.norm() - 1.0).abs() < 1e-15);
        assert!((u.z.asin() - s.dec_rad).abs() < 1e-14);
    }
}
