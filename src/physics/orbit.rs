//! Keplerian orbits with the secular J2 drift of the node, perigee and mean anomaly.
//!
//! Elements are osculating-as-mean Keplerian elements in the celestial frame of
//! [`crate::physics::frames`] (mean equator and equinox of date). SI units throughout.

use nalgebra::{Matrix3, Vector3};
use std::f64::consts::TAU;
use thiserror::Error;

/// Earth's gravitational parameter μ (m³/s²), WGS-84 / EGM96.
pub const MU_EARTH_M3_S2: f64 = 3.986_004_418e14;
/// Earth's equatorial radius R_T (m), WGS-84.
pub const R_EARTH_M: f64 = 6_378_137.0;
/// Second zonal harmonic J2 (dimensionless), EGM96 (Vallado 4th ed., Table D-1).
pub const J2_EARTH: f64 = 1.082_626_68e-3;

/// Errors from orbit computations.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OrbitError {
    /// The elements do not describe a bound, non-degenerate ellipse.
    #[error("invalid orbital elements: {reason}")]
    InvalidElements {
        /// What is wrong, with the offending value.
        reason: String,
    },
}

/// Classical Keplerian elements at an epoch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeplerElements {
    /// Semi-major axis a (m).
    pub a_m: f64,
    /// Eccentricity e (dimensionless, 0 ≤ e < 1).
    pub e: f64,
    /// Inclination I (rad).
    pub i_rad: f64,
    /// Right ascension of the ascending node Ω (rad).
    pub raan_rad: f64,
    /// Argument of perigee ω (rad).
    pub argp_rad: f64,
    /// Mean anomaly M (rad).
    pub mean_anomaly_rad: f64,
}

/// Secular rates of the node, perigee and mean anomaly under J2 (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct J2Rates {
    /// dΩ/dt (rad/s).
    pub raan_rad_s: f64,
    /// dω/dt (rad/s).
    pub argp_rad_s: f64,
    /// dM/dt including the Keplerian mean motion n (rad/s).
    pub mean_anomaly_rad_s: f64,
}

impl KeplerElements {
    /// Checks that the orbit is a bound ellipse above the Earth's surface.
    pub fn validate(&self) -> Result<(), OrbitError> {
        let bad = |reason: String| Err(OrbitError::InvalidElements { reason });
        if !(self.a_m.is_finite() && self.e.is_finite() && self.i_rad.is_finite()) {
            return bad("non-finite element".into());
        }
        if !(0.0..1.0).contains(&self.e) {
            return bad(format!("eccentricity {} outside [0, 1)", self.e));
        }
        if self.a_m * (1.0 - self.e) <= R_EARTH_M {
            return bad(format!(
                "perigee radius {} m inside the Earth",
                self.a_m * (1.0 - self.e)
            ));
        }
        if !(0.0..=std::f64::consts::PI).contains(&self.i_rad) {
            return bad(format!("inclination {} rad outside [0, π]", self.i_rad));
        }
        Ok(())
    }

    /// Keplerian mean motion n = √(μ/a³) (rad/s).
    pub fn mean_motion_rad_s(&self) -> f64 {
        (MU_EARTH_M3_S2 / self.a_m.powi(3)).sqrt()
    }

    /// Orbital period T = 2π √(a³/μ) (s) — seed 001, below eq. (38).
    pub fn period_s(&self) -> f64 {
        TAU / self.mean_motion_rad_s()
    }

    /// Semi-latus rectum p = a(1 − e²) (m).
    pub fn semi_latus_rectum_m(&self) -> f64 {
        self.a_m * (1.0 - self.e * self.e)
    }

    /// True anomaly ν (rad, in [0, 2π)) at the element epoch.
    pub fn true_anomaly_rad(&self) -> f64 {
        true_from_eccentric(solve_kepler(self.mean_anomaly_rad, self.e), self.e)
    }

    /// Secular J2 rates (Vallado, *Fundamentals of Astrodynamics* 4th ed., eqs. 9-41):
    ///
    /// ```text
    /// dΩ/dt = −(3/2) n J2 (R/p)² cos I
    /// dω/dt =  (3/4) n J2 (R/p)² (5 cos² I − 1)
    /// dM/dt =  n + (3/4) n J2 (R/p)² √(1 − e²) (3 cos² I − 1)
    /// ```
    /// For SCD1/SCD2 (a ≈ 7140 km, I ≈ 25°): dΩ/dt ≈ −6.1 °/day, dω/dt ≈ +10.4 °/day.
    pub fn j2_rates(&self) -> J2Rates {
        let n = self.mean_motion_rad_s();
        let p = self.semi_latus_rectum_m();
        let k = n * J2_EARTH * (R_EARTH_M / p).powi(2);
        let c = self.i_rad.cos();
        J2Rates {
            raan_rad_s: -1.5 * k * c,
            argp_rad_s: 0.75 * k * (5.0 * c * c - 1.0),
            mean_anomaly_rad_s: n + 0.75 * k * (1.0 - self.e * self.e).sqrt() * (3.0 * c * c - 1.0),
        }
    }

    /// The elements `dt_s` seconds later under the secular J2 drift (a, e, I constant;
    /// Ω, ω, M advance linearly at [`Self::j2_rates`], wrapped into [0, 2π)).
    pub fn propagated_j2(&self, dt_s: f64) -> KeplerElements {
        let r = self.j2_rates();
        KeplerElements {
            raan_rad: (self.raan_rad + r.raan_rad_s * dt_s).rem_euclid(TAU),
            argp_rad: (self.argp_rad + r.argp_rad_s * dt_s).rem_euclid(TAU),
            mean_anomaly_rad: (self.mean_anomaly_rad + r.mean_anomaly_rad_s * dt_s).rem_euclid(TAU),
            ..*self
        }
    }

    /// Rotation from the perifocal frame (P̂ to perigee, Q̂ 90° ahead in the orbit plane,
    /// Ŵ along the orbit normal) to the equatorial frame: R₃(−Ω) R₁(−I) R₃(−ω)
    /// (Vallado 4th ed., eq. 2-100). Columns are P̂, Q̂, Ŵ in equatorial components.
    pub fn dcm_equatorial_from_perifocal(&self) -> Matrix3<f64> {
        let (so, co) = self.raan_rad.sin_cos();
        let (si, ci) = self.i_rad.sin_cos();
        let (sw, cw) = self.argp_rad.sin_cos();
        Matrix3::new(
            co * cw - so * sw * ci,
            -co * sw - so * cw * ci,
            so * si,
            so * cw + co * sw * ci,
            -so * sw + co * cw * ci,
            -co * si,
            sw * si,
            cw * si,
            ci,
        )
    }

    /// Position (m) and velocity (m/s) in the equatorial frame at true anomaly `nu_rad`
    /// (Vallado 4th ed., Alg. 10 COE2RV): r = p/(1 + e cos ν)·(cos ν, sin ν, 0),
    /// v = √(μ/p)·(−sin ν, e + cos ν, 0) in the perifocal frame, then rotated.
    pub fn position_velocity_at(&self, nu_rad: f64) -> (Vector3<f64>, Vector3<f64>) {
        let p = self.semi_latus_rectum_m();
        let (sn, cn) = nu_rad.sin_cos();
        let r = p / (1.0 + self.e * cn);
        let vs = (MU_EARTH_M3_S2 / p).sqrt();
        let m = self.dcm_equatorial_from_perifocal();
        (
            m * Vector3::new(r * cn, r * sn, 0.0),
            m * Vector3::new(-vs * sn, vs * (self.e + cn), 0.0),
        )
    }
}

impl KeplerElements {
    /// The osculating elements of a position `r_m` (m) and velocity `v_m_s` (m/s) in the
    /// equatorial frame, for the gravitational parameter [`MU_EARTH_M3_S2`] (Vallado 4th
    /// ed., Alg. 9 RV2COE):
    /// ```text
    /// h = r × v,  n = ẑ × h,  e⃗ = ((v² − μ/r) r − (r·v) v)/μ,  a = 1/(2/r − v²/μ)
    /// cos I = h_z/|h|,  Ω = atan2(n_y, n_x),  ω = ∠(n, e⃗),  ν = ∠(e⃗, r)
    /// ```
    /// with the angles measured about ĥ and M from ν. Degenerate geometry is resolved by
    /// convention: for an equatorial orbit Ω = 0 and the node line is x̂; for a circular
    /// orbit ω = 0 and ν is the argument of latitude. `None` for an unbound or degenerate
    /// state (r = 0, h = 0, or e ≥ 1).
    pub fn from_position_velocity(r_m: &Vector3<f64>, v_m_s: &Vector3<f64>) -> Option<Self> {
        const MU: f64 = MU_EARTH_M3_S2;
        /// Below this |n|/|h| the orbit is taken as equatorial, below this e as circular.
        const DEGENERATE: f64 = 1e-12;
        let r = r_m.norm();
        let v2 = v_m_s.norm_squared();
        let h = r_m.cross(v_m_s);
        let h_norm = h.norm();
        if !(r > 0.0 && h_norm > 0.0 && r.is_finite() && v2.is_finite()) {
            return None;
        }
        let h_hat = h / h_norm;
        let e_vec = ((v2 - MU / r) * r_m - r_m.dot(v_m_s) * v_m_s) / MU;
        let e = e_vec.norm();
        let inv_a = 2.0 / r - v2 / MU;
        if !(e < 1.0 && inv_a > 0.0) {
            return None;
        }
        let i_rad = h_hat.z.clamp(-1.0, 1.0).acos();
        let node = Vector3::z().cross(&h);
        let node_hat = if node.norm() > DEGENERATE * h_norm {
            node / node.norm()
        } else {
            Vector3::x()
        };
        let raan_rad = node_hat.y.atan2(node_hat.x).rem_euclid(TAU);
        let angle_about_h = |from: &Vector3<f64>, to: &Vector3<f64>| -> f64 {
            from.cross(to)
                .dot(&h_hat)
                .atan2(from.dot(to))
                .rem_euclid(TAU)
        };
        let (argp_rad, nu_rad) = if e > DEGENERATE {
            (angle_about_h(&node_hat, &e_vec), angle_about_h(&e_vec, r_m))
        } else {
            (0.0, angle_about_h(&node_hat, r_m))
        };
        Some(KeplerElements {
            a_m: 1.0 / inv_a,
            e,
            i_rad,
            raan_rad,
            argp_rad,
            mean_anomaly_rad: mean_from_true(nu_rad, e),
        })
    }
}

/// Solves Kepler's equation M = E − e sin E for the eccentric anomaly E (rad).
///
/// Newton–Raphson from E₀ = M + e sin M (Vallado 4th ed., Alg. 2), iterated to
/// |ΔE| < 1e-15 rad; converges for all 0 ≤ e < 1 (at most 50 iterations; for the
/// near-circular orbits here 3–4 suffice). Returns E in the same revolution as M.
pub fn solve_kepler(mean_anomaly_rad: f64, e: f64) -> f64 {
    let m = mean_anomaly_rad.rem_euclid(TAU);
    let revolutions = mean_anomaly_rad - m;
    let mut ecc = if e < 0.8 {
        m + e * m.sin()
    } else {
        std::f64::consts::PI
    };
    for _ in 0..50 {
        let f = ecc - e * ecc.sin() - m;
        let d = f / (1.0 - e * ecc.cos());
        ecc -= d;
        if d.abs() < 1e-15 {
            break;
        }
    }
    ecc + revolutions
}

/// True anomaly ν (rad, in [0, 2π)) from the eccentric anomaly E:
/// tan(ν/2) = √((1 + e)/(1 − e)) tan(E/2) (Vallado 4th ed., eq. 2-9, half-angle form).
pub fn true_from_eccentric(ecc_rad: f64, e: f64) -> f64 {
    let (s, c) = (ecc_rad / 2.0).sin_cos();
    (2.0 * ((1.0 + e).sqrt() * s).atan2((1.0 - e).sqrt() * c)).rem_euclid(TAU)
}

/// Eccentric anomaly E (rad, in [0, 2π)) from the true anomaly ν (inverse of
/// [`true_from_eccentric`]).
pub fn eccentric_from_true(nu_rad: f64, e: f64) -> f64 {
    let (s, c) = (nu_rad / 2.0).sin_cos();
    (2.0 * ((1.0 - e).sqrt() * s).atan2((1.0 + e).sqrt() * c)).rem_euclid(TAU)
}

/// Mean anomaly M = E − e sin E (rad, in [0, 2π)) from the true anomaly ν.
pub fn mean_from_true(nu_rad: f64, e: f64) -> f64 {
    let ecc = eccentric_from_true(nu_rad, e);
    (ecc - e * ecc.sin()).rem_euclid(TAU)
}

/// True anomaly ν (rad, in [0, 2π)) from the mean anomaly M.
pub fn true_from_mean(mean_anomaly_rad: f64, e: f64) -> f64 {
    true_from_eccentric(solve_kepler(mean_anomaly_rad, e), e)
}

/// Orbit radius r = p / (1 + e cos ν) (m) — the conic equation.
pub fn radius_m(a_m: f64, e: f64, nu_rad: f64) -> f64 {
    a_m * (1.0 - e * e) / (1.0 + e * nu_rad.cos())
}

/// Orbital speed from the vis-viva law, V² = μ(2/r − 1/a) = (μ/p)(1 + 2e cos ν + e²)
/// (m/s) — seed 001 eq. (28).
pub fn speed_m_s(a_m: f64, e: f64, nu_rad: f64) -> f64 {
    let p = a_m * (1.0 - e * e);
    (MU_EARTH_M3_S2 / p * (1.0 + 2.0 * e * nu_rad.cos() + e * e)).sqrt()
}

/// Flight-path angle φ (rad): the angle of the velocity above the local horizontal,
/// tan φ = e sin ν / (1 + e cos ν) (Vallado 4th ed., eq. 2-99). Seed 001's γ_s (the
/// angle between the radius and velocity vectors, eqs. 29–30) is π/2 − φ.
pub fn flight_path_angle_rad(e: f64, nu_rad: f64) -> f64 {
    (e * nu_rad.sin()).atan2(1.0 + e * nu_rad.cos())
}

/// SCD1's mean elements on 1993-08-31 (seed 000 Table 01: a = 7 139 606.13 m, e = 0.00453,
/// i = 24.96°, Ω = 27.85°, ω = 299.48°), mean anomaly 0 at 00:00 UTC (assumed: the table gives
/// no anomaly): the reference orbit of the physics and estimation unit tests.
#[cfg(test)]
pub(crate) fn scd1_table01_elements() -> KeplerElements {
    KeplerElements {
        a_m: 7_139_606.13,
        e: 0.00453,
        i_rad: 24.96_f64.to_radians(),
        raan_rad: 27.85_f64.to_radians(),
        argp_rad: 299.48_f64.to_radians(),
        mean_anomaly_rad: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use super::scd1_table01_elements as scd1;

    /// Position agreement of the state round trip (m).
    const STATE_ROUND_TRIP_TOL_M: f64 = 1e-4;

    #[test]
    fn elements_from_a_state_round_trip() {
        let el = KeplerElements {
            mean_anomaly_rad: 1.234,
            ..scd1()
        };
        let (r, v) = el.position_velocity_at(el.true_anomaly_rad());
        let back = KeplerElements::from_position_velocity(&r, &v).unwrap();
        assert!((back.a_m - el.a_m).abs() < 1e-3, "{back:?}");
        assert!((back.e - el.e).abs() < 1e-12, "{back:?}");
        for (x, y) in [
            (back.i_rad, el.i_rad),
            (back.raan_rad, el.raan_rad),
            (back.argp_rad, el.argp_rad),
            (back.mean_anomaly_rad, el.mean_anomaly_rad),
        ] {
            assert!((x - y).abs() < 1e-9, "{back:?}");
        }
        let (r2, _) = back.position_velocity_at(back.true_anomaly_rad());
        assert!((r2 - r).norm() < STATE_ROUND_TRIP_TOL_M);
        assert!(KeplerElements::from_position_velocity(&r, &(v * 2.0)).is_none());
    }

    #[test]
    fn period_matches_seed000_table01() {
        // Seed 000 Table 01 prints 6003.75 s for SCD1; μ differences allow ~0.05 s.
        assert!(
            (scd1().period_s() - 6003.75).abs() < 0.1,
            "{}",
            scd1().period_s()
        );
    }

    #[test]
    fn kepler_round_trips_and_residual() {
        for &e in &[0.0, 0.00453, 0.1, 0.7, 0.95] {
            for k in 0..36 {
                let m = f64::from(k) * 10.0_f64.to_radians();
                let ecc = solve_kepler(m, e);
                assert!((ecc - e * ecc.sin() - m).abs() < 1e-13, "e={e} M={m}");
                let nu = true_from_mean(m, e);
                assert!(
                    ((mean_from_true(nu, e) - m.rem_euclid(TAU) + 1.0).rem_euclid(TAU) - 1.0).abs()
                        < 1e-12
                );
            }
        }
    }

    #[test]
    fn j2_rates_match_known_values_for_scd_orbits() {
        // ERRATA "facts": dΩ/dt ≈ −6.1 °/day, dω/dt ≈ +10.4 °/day.
        let r = scd1().j2_rates();
        let per_day = |x: f64| (x * 86_400.0).to_degrees();
        assert!(
            (per_day(r.raan_rad_s) + 6.1).abs() < 0.1,
            "{}",
            per_day(r.raan_rad_s)
        );
        assert!(
            (per_day(r.argp_rad_s) - 10.4).abs() < 0.15,
            "{}",
            per_day(r.argp_rad_s)
        );
        // Critical inclination: no apsidal drift at 63.435°.
        let crit = KeplerElements {
            i_rad: (1.0_f64 / 5.0).sqrt().acos(),
            ..scd1()
        };
        assert!(crit.j2_rates().argp_rad_s.abs() < 1e-18);
    }

    #[test]
    fn propagation_is_linear_in_time() {
        let el = scd1();
        let a = el.propagated_j2(3_600.0).propagated_j2(7_200.0);
        let b = el.propagated_j2(10_800.0);
        assert!((a.raan_rad - b.raan_rad).abs() < 1e-12 && (a.argp_rad - b.argp_rad).abs() < 1e-12);
        assert!((a.mean_anomaly_rad - b.mean_anomaly_rad).abs() < 1e-9);
    }

    #[test]
    fn state_vector_is_consistent_with_scalar_formulas() {
        let el = scd1();
        for k in 0..12 {
            let nu = f64::from(k) * 30.0_f64.to_radians();
            let (r, v) = el.position_velocity_at(nu);
            assert!((r.norm() - radius_m(el.a_m, el.e, nu)).abs() < 1e-6);
            assert!((v.norm() - speed_m_s(el.a_m, el.e, nu)).abs() < 1e-9);
            // Flight-path angle: sin φ = r̂·v̂.
            let sin_fpa = r.dot(&v) / (r.norm() * v.norm());
            assert!((sin_fpa - flight_path_angle_rad(el.e, nu).sin()).abs() < 1e-12);
            // Angular momentum along the orbit normal, magnitude √(μp).
            let h = r.cross(&v);
            assert!(
                (h.norm() - (MU_EARTH_M3_S2 * el.semi_latus_rectum_m()).sqrt()).abs() / h.norm()
                    < 1e-12
            );
            assert!((h.normalize() - el.dcm_equatorial_from_perifocal().column(2)).norm() < 1e-12);
        }
    }

    #[test]
    fn rejects_bad_elements() {
        assert!(KeplerElements { e: 1.2, ..scd1() }.validate().is_err());
        assert!(
            KeplerElements {
                a_m: 6_000_000.0,
                ..scd1()
            }
            .validate()
            .is_err()
        );
        assert!(scd1().validate().is_ok());
    }
}
