//! Solar-radiation-pressure torque on a spinner whose centre of pressure lies on its spin
//! axis, spin-averaged, with the Earth's cylindrical shadow.
//!
//! **Force.** Montenbruck & Gill 2000 §3.4 (eq. 3.75, the "cannonball" form): at 1 AU
//! the radiation pressure is P☉ = Φ/c = 4.56 × 10⁻⁶ N/m², and a body of area A and
//! radiation-pressure coefficient C_R feels F = −P☉ C_R A ŝ (N), ŝ the unit vector from
//! the satellite to the Sun (the Earth–Sun distance variation, ±1.7 %, is neglected).
//!
//! **Torque.** Wertz 1978 §17.2 (torque = r_cp × F): for an axisymmetric spinner,
//! averaging over one spin period leaves the force with components along ŝ and k̂ only,
//! and the centre of pressure on the spin axis, r_cp = d k̂ (d the offset from the centre
//! of mass, m). The k̂ component gives no torque, so
//!
//! ```text
//! ⟨N⟩ = d k̂ × F = κ (ŝ × k̂),   κ = P☉ C_R A d   (N·m)
//! ```
//!
//! in sunlight and 0 in the shadow. κ absorbs the unknown surface optics and the offset
//! (its sign is the sign of d); it depends weakly on the solar aspect angle through A and
//! C_R, which is neglected over the narrow aspect bands of the SCDs. The torque is
//! perpendicular to k̂ (W unchanged) and precesses the axis about the Sun line.
//!
//! **Shadow.** Cylindrical model (Montenbruck & Gill 2000 §3.4.2): the satellite at r is
//! in shadow when r·ŝ < 0 and |r − (r·ŝ)ŝ| < R⊕. For the spin-averaged propagator the
//! shadow enters as its orbit mean, the sunlit fraction of a circular orbit
//! ([`sunlit_fraction_circular`]): over one orbit ŝ and k̂ barely move (0.07° and
//! < 0.01°), so the orbit mean of the on/off torque is f_sun κ (ŝ × k̂), and a smooth
//! factor spares the adaptive integrator a discontinuity at every shadow crossing. What is
//! lost is a within-orbit wobble of the axis of at most κ T_shadow/(I_z W) ≈ 1e-6 N·m ×
//! 2100 s/(14.5 kg·m² × 3.6 rad/s) ≈ 4e-5 rad (0.002°), below the records' 0.01°.

use nalgebra::Vector3;

/// Solar radiation pressure at 1 AU, P☉ = Φ/c (N/m²), Montenbruck & Gill 2000 §3.4.
pub const SOLAR_PRESSURE_1AU_N_M2: f64 = 4.56e-6;

// The Earth's equatorial radius (m, WGS-84) bounds the cylindrical shadow.
use crate::physics::orbit::R_EARTH_M as EARTH_RADIUS_M;

/// Whether geocentric position `position_m` (m) is in the Earth's cylindrical shadow, the
/// Sun being along the unit vector `sun_unit` (Montenbruck & Gill 2000 §3.4.2).
pub fn in_cylindrical_shadow(position_m: &Vector3<f64>, sun_unit: &Vector3<f64>) -> bool {
    let along = position_m.dot(sun_unit);
    along < 0.0 && (position_m - along * sun_unit).norm() < EARTH_RADIUS_M
}

/// Fraction of a circular orbit of radius `radius_m` spent in sunlight when the Sun is at
/// `beta_rad` from the orbit plane, for the cylindrical shadow:
///
/// ```text
/// f_sun = 1 − (1/π) acos( √(r² − R⊕²) / (r cos β) )   if |β| < asin(R⊕/r), else 1
/// ```
///
/// (the satellite at orbit angle u from the anti-Sun direction is at distance
/// r √(1 − cos²β cos²u) from the shadow axis; the standard circular-orbit eclipse fraction,
/// e.g. Wertz & Larson 1999, Space Mission Analysis and Design, eclipse geometry).
pub fn sunlit_fraction_circular(radius_m: f64, beta_rad: f64) -> f64 {
    let r = radius_m.max(EARTH_RADIUS_M);
    let beta_star = (EARTH_RADIUS_M / r).asin();
    if beta_rad.abs() >= beta_star {
        return 1.0;
    }
    let x = ((r * r - EARTH_RADIUS_M * EARTH_RADIUS_M).sqrt() / (r * beta_rad.cos())).min(1.0);
    1.0 - x.acos() / std::f64::consts::PI
}

/// Spin-averaged solar-radiation torque ⟨N⟩ = κ (ŝ × k̂) (N·m) in sunlight, 0 in shadow.
///
/// `coefficient_n_m`: κ = P☉ C_R A d (N·m); `spin_axis`: unit k̂; `sun_unit`: unit ŝ
/// towards the Sun (same frame); `in_shadow`: from [`in_cylindrical_shadow`].
pub fn spin_averaged_solar_radiation_torque_n_m(
    coefficient_n_m: f64,
    spin_axis: &Vector3<f64>,
    sun_unit: &Vector3<f64>,
    in_shadow: bool,
) -> Vector3<f64> {
    if in_shadow {
        Vector3::zeros()
    } else {
        coefficient_n_m * sun_unit.cross(spin_axis)
    }
}

/// The a-priori κ = P☉ C_R A d (N·m) from the satellite's geometry.
pub fn coefficient_n_m(cr: f64, area_m2: f64, offset_m: f64) -> f64 {
    SOLAR_PRESSURE_1AU_N_M2 * cr * area_m2 * offset_m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torque_is_r_cp_cross_the_cannonball_force_averaged_over_a_spin() {
        // Independent computation: the force on a flat plate spinning about k̂ at an offset
        // d k̂, averaged over the spin, equals the cannonball force applied at d k̂ when the
        // plate is absorbing (F = −P A cos(incidence) ŝ on the lit face); here the
        // averaged torque is computed by brute force over 3600 spin phases of a plate
        // whose normal sweeps the plane ⟂ k̂, and compared with κ (ŝ × k̂).
        let k = Vector3::new(0.2, -0.3, 0.9).normalize();
        let s = Vector3::new(0.8, 0.5, 0.1).normalize();
        let (p, area, d) = (SOLAR_PRESSURE_1AU_N_M2, 2.0, 0.15);
        let e1 = k.cross(&Vector3::x()).normalize();
        let e2 = k.cross(&e1);
        let n_phase = 3600;
        let mut torque = Vector3::zeros();
        let mut projected = 0.0;
        for j in 0..n_phase {
            let phi = std::f64::consts::TAU * j as f64 / n_phase as f64;
            let normal = phi.cos() * e1 + phi.sin() * e2;
            let c = normal.dot(&s).abs(); // a two-sided plate, absorbing
            projected += area * c / n_phase as f64;
            torque += (d * k).cross(&(-p * area * c * s)) / n_phase as f64;
        }
        // κ for this body: P · C_R (=1, absorbing) · ⟨projected area⟩ · d.
        let kappa = coefficient_n_m(1.0, projected, d);
        let expect = spin_averaged_solar_radiation_torque_n_m(kappa, &k, &s, false);
        assert!(
            (torque - expect).norm() < 1e-12 * expect.norm(),
            "{torque} vs {expect}"
        );
        assert!(expect.dot(&k).abs() < 1e-20, "no axial component");
    }

    #[test]
    fn shadow_is_a_cylinder_behind_the_earth() {
        let s = Vector3::x();
        let r = 7.0e6;
        assert!(in_cylindrical_shadow(&Vector3::new(-r, 0.0, 0.0), &s));
        assert!(!in_cylindrical_shadow(&Vector3::new(r, 0.0, 0.0), &s));
        // Beside the Earth, behind it but outside the cylinder: lit.
        assert!(!in_cylindrical_shadow(&Vector3::new(-r, 6.5e6, 0.0), &s));
        assert!(in_cylindrical_shadow(&Vector3::new(-r, 6.3e6, 0.0), &s));
        let n = spin_averaged_solar_radiation_torque_n_m(1e-6, &Vector3::z(), &s, true);
        assert_eq!(n, Vector3::zeros());
    }

    #[test]
    fn sunlit_fraction_matches_the_cylinder_sampled_along_the_orbit() {
        // Independent computation: sample a circular orbit of radius 7133 km (SCD2) at
        // 100 000 points and count the cylindrical-shadow test.
        let r = 7_133_368.57;
        for beta_deg in [0.0_f64, 10.0, 30.0, 60.0, 62.0, 80.0] {
            let b = beta_deg.to_radians();
            // Orbit in the x–y plane; the Sun at β above it.
            let s = Vector3::new(b.cos(), 0.0, b.sin());
            let n = 100_000;
            let lit = (0..n)
                .filter(|k| {
                    let u = std::f64::consts::TAU * *k as f64 / n as f64;
                    !in_cylindrical_shadow(&Vector3::new(r * u.cos(), r * u.sin(), 0.0), &s)
                })
                .count();
            let sampled = lit as f64 / n as f64;
            let f = sunlit_fraction_circular(r, b);
            assert!(
                (f - sampled).abs() < 2e-5,
                "β {beta_deg}°: {f} vs {sampled}"
            );
        }
        // β = 0 at 755 km: the classic ≈ 35 % of the orbit in shadow.
        let f0 = sunlit_fraction_circular(r, 0.0);
        assert!((f0 - 0.6487).abs() < 1e-3, "{f0}");
    }

    #[test]
    fn a_priori_coefficient_of_the_scds() {
        // C_R = 1.3, A = 1.5 m², d = 0.1 m (seed 001's me_z): κ ≈ 8.9e-7 N·m.
        let k = coefficient_n_m(1.3, 1.5, 0.1);
        assert!((k - 8.892e-7).abs() < 1e-10, "{k}");
    }
}
