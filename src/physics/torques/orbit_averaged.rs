//! Orbit averages of the spin-averaged torques, for the per-orbit analytic propagator.
//!
//! [`super::spin_averaged`] defines torques evaluated at an instant along the
//! orbit (already averaged over one spin period): residual dipole, eddy currents, gravity
//! gradient, a satellite-frame bias. [`OrbitAveragedTorques`] turns any set of them into a
//! [`TorqueModel`] for [`crate::physics::spin_analytic`]: for each orbit it samples the
//! orbit at `samples_per_orbit` instants equally spaced in time over one period T from the
//! orbit's start (positions from the J2-propagated elements, the field from the IGRF
//! coefficients with the Earth rotated by GMST at each instant), and for a spin state
//! returns the time average
//!
//! ```text
//! N̄_sat = R₁(α, δ) · (1/K) Σ_k Σ_models N_eci(t_k; α, δ, W)
//! ```
//! (midpoint rule in time, spectrally accurate for these smooth periodic integrands). The
//! environment (positions, field) is computed once per orbit in
//! [`TorqueModel::for_orbit`]; the attitude-dependent sum is evaluated per spin state.

use super::spin_averaged::{SpinAveragedTorque, TorqueContext};
use super::{OrbitTorque, SpinState, TorqueError, TorqueModel};
use crate::physics::igrf::IgrfCoefficients;
use crate::physics::orbit::{KeplerElements, true_from_mean};
use crate::physics::time::{Epoch, gmst_rad};
use nalgebra::Vector3;

/// Default number of instants per orbit (5° of orbit; the IGRF field to degree 13 and the
/// Earth's rotation are well resolved).
pub const DEFAULT_ORBIT_SAMPLES: usize = 72;

/// A set of spin-averaged torques averaged over each orbit (see the module docs).
#[derive(Debug)]
pub struct OrbitAveragedTorques {
    /// Geomagnetic field (IGRF to its degree); `None` = no field (B = 0).
    pub field: Option<IgrfCoefficients>,
    /// The spin-averaged torques, summed.
    pub torques: Vec<Box<dyn SpinAveragedTorque>>,
    /// Instants per orbit (≥ 4).
    pub samples_per_orbit: usize,
}

/// Environment at one instant of the orbit.
#[derive(Debug, Clone, Copy)]
struct Sample {
    epoch: Epoch,
    position_m: Vector3<f64>,
    orbit_normal: Vector3<f64>,
    field_t: Vector3<f64>,
}

/// The per-orbit stage of [`OrbitAveragedTorques`].
#[derive(Debug)]
struct OrbitAveragedStage<'a> {
    samples: Vec<Sample>,
    torques: &'a [Box<dyn SpinAveragedTorque>],
}

impl OrbitTorque for OrbitAveragedStage<'_> {
    fn mean_torque_sat_n_m(&self, spin: &SpinState) -> Vector3<f64> {
        let axis = spin.spin_axis_equatorial();
        let dcm = spin.dcm_sat_from_equatorial();
        let mut sum = Vector3::zeros();
        for s in &self.samples {
            let ctx = TorqueContext {
                epoch: s.epoch,
                position_m: s.position_m,
                orbit_normal: s.orbit_normal,
                field_t: s.field_t,
                spin_axis: axis,
                w_rad_s: spin.spin_rate_rad_s,
                dcm_sat_from_eci: dcm,
            };
            for t in self.torques {
                sum += t.torque_eci_n_m(&ctx);
            }
        }
        dcm * (sum / self.samples.len() as f64)
    }
}

impl TorqueModel for OrbitAveragedTorques {
    fn name(&self) -> &str {
        "orbit_averaged"
    }

    fn for_orbit<'a>(
        &'a self,
        elements: &KeplerElements,
        epoch: Epoch,
    ) -> Result<Box<dyn OrbitTorque + 'a>, TorqueError> {
        if self.samples_per_orbit < 4 {
            return Err(TorqueError::InvalidParameter {
                name: "samples_per_orbit",
                value: self.samples_per_orbit as f64,
                reason: "must be at least 4",
            });
        }
        elements.validate()?;
        let period_s = elements.period_s();
        let n = self.samples_per_orbit;
        let samples = (0..n)
            .map(|k| {
                let t_s = period_s * (k as f64 + 0.5) / n as f64;
                let el = elements.propagated_j2(t_s);
                let (position_m, velocity_m_s) =
                    el.position_velocity_at(true_from_mean(el.mean_anomaly_rad, el.e));
                let at = epoch.plus_seconds(t_s);
                let field_t = match &self.field {
                    Some(c) => c.field_eci_t(&position_m, gmst_rad(at)),
                    None => Vector3::zeros(),
                };
                Sample {
                    epoch: at,
                    position_m,
                    orbit_normal: position_m.cross(&velocity_m_s).normalize(),
                    field_t,
                }
            })
            .collect();
        Ok(Box::new(OrbitAveragedStage {
            samples,
            torques: &self.torques,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::igrf::{IgrfModel, decimal_year_from_jd};
    use crate::physics::spin_analytic::propagate;
    use crate::physics::spin_averaged::{IntegratorSettings, SpinAveragedPropagator};
    use crate::physics::torques::spin_averaged::{ResidualDipoleTorque, SatelliteFrameBiasTorque};

    use crate::physics::orbit::scd1_table01_elements as scd1;

    #[test]
    fn a_satellite_frame_bias_averages_to_itself() {
        let bias = Vector3::new(1e-6, -2e-6, 3e-7);
        let m = OrbitAveragedTorques {
            field: None,
            torques: vec![Box::new(SatelliteFrameBiasTorque {
                torque_sat_n_m: bias,
            })],
            samples_per_orbit: 12,
        };
        let spin = SpinState {
            alpha_rad: 4.0,
            delta_rad: 1.2,
            spin_rate_rad_s: 9.0,
        };
        let epoch = Epoch::from_gregorian_utc(1993, 7, 24, 0, 0, 0.0);
        let n = m.orbit_mean_torque_sat_n_m(&spin, &scd1(), epoch).unwrap();
        assert!((n - bias).norm() < 1e-18);
        let bad = OrbitAveragedTorques {
            samples_per_orbit: 2,
            ..m
        };
        assert!(bad.for_orbit(&scd1(), epoch).is_err());
    }

    #[test]
    fn analytic_propagator_with_residual_dipole_agrees_with_spin_averaged_integration() {
        // Cross-check of two independent propagators over one day of SCD1 under a residual
        // dipole m_z = 0.5 A·m² in the IGRF-13 dipole field: the per-orbit analytic
        // solution (orbit-mean torque frozen per orbit, first order) against the DOP853
        // integration of the instantaneous spin-averaged equations. At 14 full orbits the
        // orbit mean is exact up to the within-orbit coupling (second order; measured
        // 4.2e-4 of the 0.21° axis motion); at 24 h the last, partial orbit uses the
        // full-orbit mean, which misses the within-orbit wobble (measured 6.7e-3).
        // Tolerances: 5e-3 of the axis motion at 14 T, 3e-2 at 24 h.
        let epoch = Epoch::from_gregorian_utc(1993, 7, 24, 0, 0, 0.0);
        let field = IgrfModel::bundled()
            .unwrap()
            .at_year(decimal_year_from_jd(epoch.jd_utc()), 1)
            .unwrap();
        let torque = ResidualDipoleTorque {
            dipole_along_axis_a_m2: 0.5,
        };
        let analytic_model = OrbitAveragedTorques {
            field: Some(field.clone()),
            torques: vec![Box::new(torque)],
            samples_per_orbit: DEFAULT_ORBIT_SAMPLES,
        };
        let numeric = SpinAveragedPropagator {
            axial_inertia_kg_m2: 13.0,
            orbit: scd1(),
            orbit_epoch: epoch,
            field: Some(field),
            torques: vec![Box::new(torque)],
            settings: IntegratorSettings {
                rtol: 1e-10,
                atol: 1e-13,
                max_step_s: 300.0,
            },
        };
        let spin0 = SpinState {
            alpha_rad: 234.1_f64.to_radians(),
            delta_rad: 77.3_f64.to_radians(),
            spin_rate_rad_s: 90.81 * std::f64::consts::TAU / 60.0,
        };
        let t14 = 14.0 * scd1().period_s();
        let num = numeric.propagate(epoch, spin0, &[t14, 86_400.0]).unwrap();
        for (k, &t) in [t14, 86_400.0].iter().enumerate() {
            let a = propagate(&analytic_model, 13.0, spin0, scd1(), epoch, t, false)
                .unwrap()
                .spin;
            let n = num.states[k];
            let moved = spin0
                .spin_axis_equatorial()
                .angle(&n.spin_axis_equatorial());
            let diff = a.spin_axis_equatorial().angle(&n.spin_axis_equatorial());
            let tol = if k == 0 { 5e-3 } else { 3e-2 };
            println!(
                "t = {t:.0} s: axis moved {:.4}°, analytic − numerical {:.5}° ({:.2e} of the motion)",
                moved.to_degrees(),
                diff.to_degrees(),
                diff / moved
            );
            assert!(moved > 1e-3, "the test needs motion: {moved}");
            assert!(
                diff < tol * moved,
                "t = {t} s: analytic vs numerical {diff} rad of {moved} rad"
            );
            // A residual dipole along the spin axis never changes W.
            assert!((a.spin_rate_rad_s - spin0.spin_rate_rad_s).abs() < 1e-12);
        }
    }
}
