//! Spin-averaged propagator of the spin axis (α, δ) and spin rate W under instantaneous,
//! spin-averaged torques along the orbit.
//!
//! **Equations** (seed 001 eqs. (48)–(50), corrected by ERRATA 10 — the printed (49)–(50)
//! swap N_x and N_y for the frame of eq. (3); (53)–(54) have them right):
//!
//! ```text
//! dW/dt = N_z / I_z
//! dα/dt = N_x / (I_z W cos δ)
//! dδ/dt = N_y / (I_z W)
//! ```
//! with N = (N_x, N_y, N_z) the total external torque in the satellite frame (î, ĵ, k̂) of
//! seed 001 eq. (3) (î = (−sin α, cos α, 0) east along the equator, ĵ = k̂ × î towards
//! increasing δ, k̂ the spin axis), I_z the axial moment of inertia (kg·m²), W (rad/s).
//! These are dH/dt = N for H = I_z W k̂: a fast spinner whose angular momentum lies along
//! its spin axis (the nutation that the full rigid-body propagator resolves is averaged
//! away; its amplitude is the accuracy limit of this model over short arcs).
//!
//! **Torques** ([`crate::physics::torques::spin_averaged`]) are evaluated at each instant along the orbit and averaged over one spin
//! period only (the spin period, 0.7–1.8 s, is far shorter than any environmental time
//! scale); everything slower — the orbit (≈ 6000 s), the Earth's rotation under the field,
//! the J2 drift of the node and perigee — is integrated, not averaged:
//! - residual dipole m_z k̂ × B ([`crate::physics::torques::residual_magnetic`]);
//! - eddy currents, spin-averaged
//!   ([`crate::physics::torques::spin_averaged::eddy_torque_spin_averaged_n_m`]);
//! - gravity gradient with the spin-averaged inertia
//!   ([`crate::physics::torques::gravity_gradient`]);
//! - optionally a constant torque bias in the satellite frame (an empirical term that
//!   absorbs what the models miss, e.g. solar radiation pressure or the active coil).
//!
//! The aerodynamic torque is not included: with physical inputs it moves the axis by
//! ~10⁻⁴ °/day (ERRATA 16), three orders below the other torques.
//!
//! **Orbit**: Keplerian with the secular J2 drift of Ω, ω and M
//! ([`KeplerElements::propagated_j2`]). **Field**: IGRF to a chosen degree at a fixed
//! epoch ([`crate::physics::igrf`]; the secular change over 40 days is ~5 nT of ~30 000,
//! neglected), rotated with GMST. **Integrator**: the adaptive embedded Dormand–Prince
//! 8(5,3) method (DOP853) of the `differential-equations` crate with output exactly at the
//! requested times.

use crate::physics::frames::{dcm_sat_from_equatorial, wrap_two_pi};
use crate::physics::igrf::IgrfCoefficients;
use crate::physics::orbit::{KeplerElements, OrbitError, true_from_mean};
use crate::physics::time::{Epoch, gmst_rad};
use crate::physics::torques::SpinState;
use crate::physics::torques::spin_averaged::{SpinAveragedTorque, TorqueContext};
use differential_equations::prelude::*;
use nalgebra::{SVector, Vector3};
use thiserror::Error;

/// Errors of the spin-averaged propagator.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SpinAveragedError {
    /// The orbit is unusable.
    #[error("orbit: {0}")]
    Orbit(#[from] OrbitError),
    /// The initial state cannot be propagated (W ≤ 0, axis at a pole, non-finite).
    #[error("invalid spin state α = {alpha_rad} rad, δ = {delta_rad} rad, W = {w_rad_s} rad/s")]
    InvalidState {
        /// α (rad).
        alpha_rad: f64,
        /// δ (rad).
        delta_rad: f64,
        /// W (rad/s).
        w_rad_s: f64,
    },
    /// The output times are not increasing from 0, or not finite.
    #[error("output times must be finite, ≥ 0 s and increasing")]
    BadOutputTimes,
    /// A model parameter is out of range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name with unit suffix.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// The integrator's steps collapsed (too many steps, or a step too small to advance):
    /// the torques turn the axis or change W far faster than the satellite's inertia and
    /// spin let the averaged equations follow — a spin rate run down to zero, or torques
    /// out of all proportion to the moments of inertia.
    #[error(
        "the spin-averaged equations could not be followed past {t_s:.1} s into the interval \
         (W = {spin_rate_rad_s:.3e} rad/s there): the torques change the attitude faster than the \
         satellite's moments of inertia and spin allow"
    )]
    StepsCollapsed {
        /// Time into the interval where the steps collapsed (s).
        t_s: f64,
        /// The spin rate there (rad/s).
        spin_rate_rad_s: f64,
    },
    /// The propagated state left the domain of eqs. (48)–(50) at an output time: the spin
    /// rate ran down to zero (W ≤ 0), or the axis reached a celestial pole, where α is
    /// undefined and dα/dt divides by cos δ. What the integrator carries past that point
    /// (a δ beyond ±90°, a negative W) is no attitude.
    #[error(
        "the spin-averaged equations leave their domain {t_s:.0} s into the interval: {}",
        if spin_rate_rad_s.is_nan() || *spin_rate_rad_s <= 0.0 {
            format!("the spin rate runs down to W = {spin_rate_rad_s:.3e} rad/s")
        } else {
            format!("the axis reaches a celestial pole (δ = {:.3}°)", delta_rad.to_degrees())
        }
    )]
    LeftDomain {
        /// Time into the interval of the first output state outside (s).
        t_s: f64,
        /// δ there (rad).
        delta_rad: f64,
        /// W there (rad/s).
        spin_rate_rad_s: f64,
    },
    /// The integrator failed otherwise.
    #[error("integrator: {0}")]
    Integrator(String),
}

/// Checks `s` is usable by eqs. (48)–(50) ([`SpinState::validate_with_pole_margin`], the
/// axis at least 1e-6 rad from a celestial pole since dα/dt divides by cos δ).
pub fn validate_state(s: &SpinState) -> Result<(), SpinAveragedError> {
    s.validate_with_pole_margin(1e-6)
        .map_err(|_| SpinAveragedError::InvalidState {
            alpha_rad: s.alpha_rad,
            delta_rad: s.delta_rad,
            w_rad_s: s.spin_rate_rad_s,
        })
}

/// Integrator settings (DOP853).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorSettings {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance (rad for α, δ; rad/s for W).
    pub atol: f64,
    /// Largest step (s); keeps the step well inside the orbital period.
    pub max_step_s: f64,
}

impl Default for IntegratorSettings {
    /// rtol 1e-9, atol 1e-10, steps ≤ 1200 s: converged to < 1e-6° per day (see tests).
    fn default() -> Self {
        Self {
            rtol: 1e-9,
            atol: 1e-10,
            max_step_s: 1200.0,
        }
    }
}

/// The spin-averaged model of one satellite: inertia, orbit, field and torques.
#[derive(Debug)]
pub struct SpinAveragedPropagator {
    /// Axial moment of inertia I_z (kg·m²).
    pub axial_inertia_kg_m2: f64,
    /// Orbital elements at `orbit_epoch` (J2-propagated to every instant).
    pub orbit: KeplerElements,
    /// Epoch of `orbit`.
    pub orbit_epoch: Epoch,
    /// Geomagnetic field model (IGRF to its degree; degree 1 = tilted dipole). `None`: no
    /// field (B = 0).
    pub field: Option<IgrfCoefficients>,
    /// The torques, summed.
    pub torques: Vec<Box<dyn SpinAveragedTorque>>,
    /// Integrator settings.
    pub settings: IntegratorSettings,
}

/// Result of a propagation: states at the requested times and the number of
/// right-hand-side evaluations.
#[derive(Debug, Clone, PartialEq)]
pub struct Propagation {
    /// States at the requested output times, α wrapped into [0, 2π).
    pub states: Vec<SpinState>,
    /// Right-hand-side evaluations used.
    pub rhs_evaluations: usize,
}

impl SpinAveragedPropagator {
    /// Position (m, celestial) at `epoch`: elements J2-propagated from `orbit_epoch`.
    pub fn position_m(&self, epoch: Epoch) -> Vector3<f64> {
        self.position_velocity(epoch).0
    }

    /// Geocentric position (m) and velocity (m/s) at `epoch` (Kepler + secular J2).
    pub fn position_velocity(&self, epoch: Epoch) -> (Vector3<f64>, Vector3<f64>) {
        let el = self
            .orbit
            .propagated_j2(epoch.seconds_since(self.orbit_epoch));
        el.position_velocity_at(true_from_mean(el.mean_anomaly_rad, el.e))
    }

    /// The environment and spin state at `epoch` for state `s` (shared by the rates and
    /// by diagnostics).
    pub fn context(&self, epoch: Epoch, s: &SpinState) -> TorqueContext {
        let (position_m, velocity_m_s) = self.position_velocity(epoch);
        let field_t = match &self.field {
            Some(c) => c.field_eci_t(&position_m, gmst_rad(epoch)),
            None => Vector3::zeros(),
        };
        TorqueContext {
            epoch,
            position_m,
            orbit_normal: position_m.cross(&velocity_m_s).normalize(),
            field_t,
            spin_axis: s.spin_axis_equatorial(),
            w_rad_s: s.spin_rate_rad_s,
            dcm_sat_from_eci: dcm_sat_from_equatorial(s.alpha_rad, s.delta_rad),
        }
    }

    /// Total spin-averaged torque N (N·m) in the satellite frame (î, ĵ, k̂).
    pub fn torque_sat_n_m(&self, epoch: Epoch, s: &SpinState) -> Vector3<f64> {
        let ctx = self.context(epoch, s);
        let n_eci = self
            .torques
            .iter()
            .map(|t| t.torque_eci_n_m(&ctx))
            .fold(Vector3::zeros(), |a, b| a + b);
        ctx.dcm_sat_from_eci * n_eci
    }

    /// (dα/dt, dδ/dt, dW/dt) (rad/s, rad/s, rad/s²): seed 001 eqs. (48)–(50) with ERRATA 10.
    pub fn rates(&self, epoch: Epoch, s: &SpinState) -> Vector3<f64> {
        let n = self.torque_sat_n_m(epoch, s);
        let iz = self.axial_inertia_kg_m2;
        Vector3::new(
            n.x / (iz * s.spin_rate_rad_s * s.delta_rad.cos()),
            n.y / (iz * s.spin_rate_rad_s),
            n.z / iz,
        )
    }

    /// Propagates `initial` (at `start`) and returns the states at `start + t` for each
    /// `t` of `output_offsets_s` (s, increasing, ≥ 0).
    pub fn propagate(
        &self,
        start: Epoch,
        initial: SpinState,
        output_offsets_s: &[f64],
    ) -> Result<Propagation, SpinAveragedError> {
        validate_state(&initial)?;
        self.orbit.validate()?;
        if !(self.axial_inertia_kg_m2.is_finite() && self.axial_inertia_kg_m2 > 0.0) {
            return Err(SpinAveragedError::InvalidParameter {
                name: "axial_inertia_kg_m2",
                value: self.axial_inertia_kg_m2,
                reason: "must be finite and > 0",
            });
        }
        if output_offsets_s.iter().any(|t| !t.is_finite() || *t < 0.0)
            || output_offsets_s.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(SpinAveragedError::BadOutputTimes);
        }
        let Some(&t_end) = output_offsets_s.last() else {
            return Ok(Propagation {
                states: Vec::new(),
                rhs_evaluations: 0,
            });
        };
        let y0 = SVector::<f64, 3>::new(
            initial.alpha_rad,
            initial.delta_rad,
            initial.spin_rate_rad_s,
        );
        if t_end == 0.0 {
            return Ok(Propagation {
                states: vec![initial],
                rhs_evaluations: 0,
            });
        }
        let ode = SpinOde { model: self, start };
        let s = self.settings;
        // Room for 100 rejected/shortened steps per maximal step over the interval.
        let max_steps = (100.0 * t_end / s.max_step_s).ceil() as usize + 10_000;
        let method = ExplicitRungeKutta::dop853()
            .rtol(s.rtol)
            .atol(s.atol)
            .h_max(s.max_step_s)
            .h0(s.max_step_s.min(t_end) / 10.0)
            .max_steps(max_steps);
        let solution = IVP::ode(&ode, 0.0, t_end, y0)
            .t_eval(output_offsets_s)
            .method(method)
            .solve()
            .map_err(|e| match e {
                differential_equations::error::Error::MaxSteps { t, y }
                | differential_equations::error::Error::StepSize { t, y }
                | differential_equations::error::Error::Stiffness { t, y } => {
                    SpinAveragedError::StepsCollapsed {
                        t_s: t,
                        spin_rate_rad_s: y[2],
                    }
                }
                other => SpinAveragedError::Integrator(other.to_string()),
            })?;
        let mut states = Vec::with_capacity(output_offsets_s.len());
        for (t, y) in solution.iter() {
            let state = SpinState {
                alpha_rad: wrap_two_pi(y[0]),
                delta_rad: y[1],
                spin_rate_rad_s: y[2],
            };
            if validate_state(&state).is_err() {
                return Err(SpinAveragedError::LeftDomain {
                    t_s: *t,
                    delta_rad: y[1],
                    spin_rate_rad_s: y[2],
                });
            }
            states.push(state);
        }
        if states.len() != output_offsets_s.len() {
            return Err(SpinAveragedError::Integrator(format!(
                "expected {} output states, got {}",
                output_offsets_s.len(),
                states.len()
            )));
        }
        Ok(Propagation {
            states,
            rhs_evaluations: solution.evals.function,
        })
    }
}

struct SpinOde<'a> {
    model: &'a SpinAveragedPropagator,
    start: Epoch,
}

impl ODE<f64, SVector<f64, 3>> for SpinOde<'_> {
    fn diff(&self, t: f64, y: &SVector<f64, 3>, dydt: &mut SVector<f64, 3>) {
        let s = SpinState {
            alpha_rad: y[0],
            delta_rad: y[1],
            spin_rate_rad_s: y[2],
        };
        *dydt = self.model.rates(self.start.plus_seconds(t), &s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::frames::angle_between_rad;
    use crate::physics::igrf::{IgrfModel, decimal_year_from_jd};
    use crate::physics::sun::sun_unit_vector;
    use crate::physics::torques::spin_averaged::*;
    use nalgebra::Matrix3;

    use crate::physics::orbit::scd1_table01_elements as scd1_orbit;

    fn propagator(
        torques: Vec<Box<dyn SpinAveragedTorque>>,
        degree: usize,
    ) -> (SpinAveragedPropagator, Epoch) {
        let epoch = Epoch::from_gregorian_utc(1993, 8, 31, 0, 0, 0.0);
        let field = IgrfModel::bundled()
            .unwrap()
            .at_year(decimal_year_from_jd(epoch.jd_utc()), degree)
            .unwrap();
        (
            SpinAveragedPropagator {
                axial_inertia_kg_m2: 13.0,
                orbit: scd1_orbit(),
                orbit_epoch: epoch,
                field: Some(field),
                torques,
                settings: IntegratorSettings::default(),
            },
            epoch,
        )
    }

    fn state0() -> SpinState {
        SpinState {
            alpha_rad: 278.34_f64.to_radians(),
            delta_rad: 77.78_f64.to_radians(),
            spin_rate_rad_s: 85.37 * std::f64::consts::TAU / 60.0,
        }
    }

    #[test]
    fn a_spin_rate_run_down_to_zero_is_an_error_naming_it_not_a_negative_spin() {
        // An axial torque that stops SCD1's spin (I_z = 13 kg·m², W = 8.94 rad/s) in half a
        // day: dW/dt = N_z / I_z. The axis does not move (no transverse torque), so the
        // integrator would carry W smoothly through zero to a negative spin.
        let w0 = state0().spin_rate_rad_s;
        let stop_after_s = 43_200.0;
        let (mut p, epoch) = propagator(
            vec![Box::new(SatelliteFrameBiasTorque {
                torque_sat_n_m: Vector3::new(0.0, 0.0, -13.0 * w0 / stop_after_s),
            })],
            1,
        );
        p.field = None;
        let ok = p.propagate(epoch, state0(), &[0.5 * stop_after_s]).unwrap();
        assert!((ok.states[0].spin_rate_rad_s - 0.5 * w0).abs() < 1e-6 * w0);
        match p.propagate(epoch, state0(), &[0.5 * stop_after_s, 86_400.0]) {
            Err(SpinAveragedError::LeftDomain {
                t_s,
                spin_rate_rad_s,
                ..
            }) => {
                assert_eq!(t_s, 86_400.0);
                assert!(spin_rate_rad_s < 0.0, "{spin_rate_rad_s}");
            }
            other => panic!("expected the spin rate to leave the domain: {other:?}"),
        }
    }

    #[test]
    fn solar_radiation_with_the_mean_sunlit_fraction_tracks_the_on_off_shadow() {
        // Independent computation: dk̂/dt = N⊥/(I_z W) stepped every 10 s over one day with
        // the instantaneous cylindrical shadow (torque on/off), against the propagator's
        // orbit-mean sunlit fraction. They must agree to the within-orbit wobble bound of
        // the module doc (≈ 4e-5 rad), while the axis moves ≈ 5e-4 rad in the day.
        use crate::physics::torques::solar_radiation::{
            in_cylindrical_shadow, spin_averaged_solar_radiation_torque_n_m,
        };
        let kappa = 1.0e-6;
        let (mut p, epoch) = propagator(
            vec![Box::new(SolarRadiationTorque {
                coefficient_n_m: kappa,
            })],
            1,
        );
        p.field = None;
        let s0 = state0();
        let day = 86_400.0;
        let out = p.propagate(epoch, s0, &[day]).unwrap();
        let k_model = out.states[0].spin_axis_equatorial();
        let h = 13.0 * s0.spin_rate_rad_s;
        let mut k = s0.spin_axis_equatorial();
        let dt = 10.0;
        let steps = (day / dt) as usize;
        for j in 0..steps {
            let at = epoch.plus_seconds((j as f64 + 0.5) * dt);
            let sun = sun_unit_vector(at);
            let r = p.position_m(at);
            let n = spin_averaged_solar_radiation_torque_n_m(
                kappa,
                &k,
                &sun,
                in_cylindrical_shadow(&r, &sun),
            );
            k = (k + n * dt / h).normalize();
        }
        let moved = angle_between_rad(&s0.spin_axis_equatorial(), &k);
        let gap = angle_between_rad(&k_model, &k);
        assert!(moved > 3e-4, "SRP moved the axis by only {moved} rad");
        // Measured 2.5e-6 rad.
        assert!(
            gap < 1e-5,
            "mean-shadow model vs on/off shadow: {gap} rad (moved {moved})"
        );
        assert!(gap < 0.05 * moved, "{gap} vs {moved}");
    }

    #[test]
    fn eddy_average_closed_form_and_independent_spin_quadrature() {
        // Independent computation: average P·B×(B×ω) over one spin turn of a body with a
        // small nutation (transverse rate components rotating with the body).
        let k = Vector3::new(0.1, -0.2, 0.97).normalize();
        let i0 = Vector3::z().cross(&k).normalize();
        let j0 = k.cross(&i0);
        let b = Vector3::new(1.5e-5, 2.0e-5, -1.0e-5);
        let (p, w, wt) = (217.8, 8.94, 0.02);
        let n = 64;
        let mut avg = Vector3::zeros();
        for s in 0..n {
            let phi = std::f64::consts::TAU * s as f64 / n as f64;
            let omega = w * k + wt * (phi.cos() * i0 + phi.sin() * j0);
            avg += p * b.cross(&b.cross(&omega)) / n as f64;
        }
        let closed = eddy_torque_spin_averaged_n_m(p, w, &k, &b);
        assert!((avg - closed).norm() < 1e-12 * closed.norm());
        // Axial component −P W B⊥².
        let b_perp2 = b.norm_squared() - b.dot(&k).powi(2);
        assert!((closed.dot(&k) + p * w * b_perp2).abs() < 1e-12 * p * w * b_perp2);
    }

    #[test]
    fn errata_10_torque_along_i_moves_alpha_along_j_moves_delta() {
        // A constant torque along î (east) must change α only, at N_x/(I_z W cos δ);
        // along ĵ, δ only, at N_y/(I_z W) — seed 001 eqs. (53)–(54), ERRATA 10.
        let s0 = state0();
        let nx = 1e-6;
        for (torque, expect) in [
            (
                Vector3::new(nx, 0.0, 0.0),
                Vector3::new(
                    nx / (13.0 * s0.spin_rate_rad_s * s0.delta_rad.cos()),
                    0.0,
                    0.0,
                ),
            ),
            (
                Vector3::new(0.0, nx, 0.0),
                Vector3::new(0.0, nx / (13.0 * s0.spin_rate_rad_s), 0.0),
            ),
            (
                Vector3::new(0.0, 0.0, nx),
                Vector3::new(0.0, 0.0, nx / 13.0),
            ),
        ] {
            let (p, epoch) = propagator(
                vec![Box::new(SatelliteFrameBiasTorque {
                    torque_sat_n_m: torque,
                })],
                1,
            );
            let r = p.rates(epoch, &s0);
            assert!(
                (r - expect).norm() < 1e-12 * expect.norm(),
                "{r} vs {expect}"
            );
            // And the geometry: moving along î at rate ε changes the axis by ε·î.
            let dt = 1.0;
            let s1 = SpinState {
                alpha_rad: s0.alpha_rad + r.x * dt,
                delta_rad: s0.delta_rad + r.y * dt,
                spin_rate_rad_s: s0.spin_rate_rad_s,
            };
            let dk = s1.spin_axis_equatorial() - s0.spin_axis_equatorial();
            let hdot = torque / (13.0 * s0.spin_rate_rad_s);
            let sat = dcm_sat_from_equatorial(s0.alpha_rad, s0.delta_rad);
            let dk_sat = sat * dk;
            assert!((dk_sat.x - hdot.x).abs() < 1e-14 && (dk_sat.y - hdot.y).abs() < 1e-14);
        }
    }

    /// An eddy coefficient out of all proportion to the inertia (P = 1e5 m⁴/Ω on
    /// I_z = 1e-3 kg·m²: a spin-down time of seconds) runs W down to nothing within the
    /// day, where the averaged equations' rates ∝ 1/(I_z W) blow up: the failure says
    /// where and at which spin rate, in the satellite's terms.
    #[test]
    fn collapsing_steps_say_where_and_at_which_spin_rate() {
        let (mut p, epoch) = propagator(
            vec![Box::new(EddyTorque {
                coefficient_m4_ohm: 1e5,
            })],
            1,
        );
        p.axial_inertia_kg_m2 = 1e-3;
        let e = p.propagate(epoch, state0(), &[86_400.0]).unwrap_err();
        let SpinAveragedError::StepsCollapsed {
            t_s,
            spin_rate_rad_s,
        } = e
        else {
            panic!("{e:?}");
        };
        assert!(t_s > 0.0 && t_s < 86_400.0, "{t_s}");
        assert!(
            spin_rate_rad_s < state0().spin_rate_rad_s,
            "{spin_rate_rad_s}"
        );
        let message = e.to_string();
        assert!(message.contains("moments of inertia"), "{message}");
        assert!(!message.contains("max_steps"), "{message}");
    }

    #[test]
    fn constant_bias_torque_gives_linear_alpha() {
        // Closed form: N = (N_x, 0, 0) keeps δ and W constant, so α(t) = α₀ + N_x t/(I_z W cos δ).
        let s0 = state0();
        let nx = 2e-6;
        let (p, epoch) = propagator(
            vec![Box::new(SatelliteFrameBiasTorque {
                torque_sat_n_m: Vector3::new(nx, 0.0, 0.0),
            })],
            1,
        );
        let out = p.propagate(epoch, s0, &[43_200.0, 86_400.0]).unwrap();
        let rate = nx / (13.0 * s0.spin_rate_rad_s * s0.delta_rad.cos());
        let s = out.states[1];
        assert!((s.alpha_rad - (s0.alpha_rad + rate * 86_400.0)).abs() < 1e-10);
        assert!(
            (s.delta_rad - s0.delta_rad).abs() < 1e-12
                && (s.spin_rate_rad_s - s0.spin_rate_rad_s).abs() < 1e-12
        );
    }

    #[test]
    fn eddy_spin_decay_matches_field_quadrature_over_one_orbit() {
        // The numerical propagator's eddy-decay check, in the averaged model: ΔW over one
        // orbit ≈ −(P/I_z)⟨B⊥²⟩W T with ⟨B⊥²⟩ from an independent quadrature of the IGRF
        // field along the orbit at the fixed initial axis (the axis moves < 0.01° in one
        // orbit). Tolerance 1e-3 relative (the quadrature freezes W and k̂).
        let s0 = state0();
        let pcoef = 217.8;
        let (p, epoch) = propagator(
            vec![Box::new(EddyTorque {
                coefficient_m4_ohm: pcoef,
            })],
            13,
        );
        let t = scd1_orbit().period_s();
        let out = p.propagate(epoch, s0, &[t]).unwrap();
        let dw = out.states[0].spin_rate_rad_s - s0.spin_rate_rad_s;
        let n = 2000;
        let k = s0.spin_axis_equatorial();
        let mut mean_bperp2 = 0.0;
        for j in 0..n {
            let ep = epoch.plus_seconds(t * (j as f64 + 0.5) / n as f64);
            let b = p.context(ep, &s0).field_t;
            mean_bperp2 += (b.norm_squared() - b.dot(&k).powi(2)) / n as f64;
        }
        let expect = -(pcoef / 13.0) * mean_bperp2 * s0.spin_rate_rad_s * t;
        assert!(dw < 0.0, "the eddy torque must slow the spin");
        assert!(
            (dw - expect).abs() < 1e-3 * expect.abs(),
            "{dw} vs {expect}"
        );
    }

    #[test]
    fn residual_dipole_keeps_w_and_converges_with_tolerance() {
        let s0 = state0();
        let torques = || -> Vec<Box<dyn SpinAveragedTorque>> {
            vec![
                Box::new(ResidualDipoleTorque {
                    dipole_along_axis_a_m2: -1.0,
                }),
                Box::new(GravityGradientTorque {
                    transverse_inertia_kg_m2: 10.865,
                    axial_inertia_kg_m2: 13.0,
                }),
            ]
        };
        let (p, epoch) = propagator(torques(), 13);
        let a = p.propagate(epoch, s0, &[86_400.0]).unwrap().states[0];
        let (mut tight, _) = propagator(torques(), 13);
        tight.settings = IntegratorSettings {
            rtol: 1e-12,
            atol: 1e-14,
            max_step_s: 300.0,
        };
        let b = tight.propagate(epoch, s0, &[86_400.0]).unwrap().states[0];
        assert_eq!(
            a.spin_rate_rad_s, s0.spin_rate_rad_s,
            "m × B and the gravity gradient are perpendicular to k̂"
        );
        let moved = crate::physics::frames::angle_between_rad(
            &a.spin_axis_equatorial(),
            &s0.spin_axis_equatorial(),
        )
        .to_degrees();
        assert!(
            moved > 0.1 && moved < 5.0,
            "a 1 A·m² dipole moves the axis by about a degree a day: {moved}"
        );
        let diff = crate::physics::frames::angle_between_rad(
            &a.spin_axis_equatorial(),
            &b.spin_axis_equatorial(),
        )
        .to_degrees();
        assert!(diff < 1e-6, "default tolerances converged: {diff}°");
    }

    /// The full torques of the rigid-body model, in the body frame, for the comparison with
    /// the numerical propagator of seed 000 ([`crate::physics::rigid_body`]).
    struct FullTorques<'a> {
        model: &'a SpinAveragedPropagator,
        start: Epoch,
        field: IgrfCoefficients,
        dipole_body_a_m2: Vector3<f64>,
        eddy_m4_ohm: f64,
        inertia: Matrix3<f64>,
    }

    impl crate::physics::rigid_body::BodyTorque for FullTorques<'_> {
        fn torque_body_n_m(
            &self,
            t_s: f64,
            attitude: &crate::physics::quaternion::AttitudeQuaternion,
            omega: &Vector3<f64>,
        ) -> Vector3<f64> {
            let a = attitude.dcm_body_from_equatorial();
            let epoch = self.start.plus_seconds(t_s);
            let r = self.model.position_m(epoch);
            let b = a * self.field.field_eci_t(&r, gmst_rad(epoch));
            let rb = a * r;
            crate::physics::torques::residual_magnetic::residual_magnetic_torque_n_m(
                &self.dipole_body_a_m2,
                &b,
            ) + self.eddy_m4_ohm * b.cross(&b.cross(omega))
                + crate::physics::torques::gravity_gradient::gravity_gradient_torque_n_m(
                    &rb,
                    &self.inertia,
                )
        }
    }

    #[test]
    fn agrees_with_the_full_numerical_propagator_within_the_nutation_amplitude() {
        // Two orbits of SCD1 with a body-fixed residual dipole that has transverse
        // components (they must average out), eddy currents and the full gravity-gradient
        // tensor (I_x ≠ I_y), integrated by the quaternion/Euler propagator of seed 000 at
        // rtol 1e-11, against the spin-averaged model. IGRF degree 4 keeps the test fast;
        // both use the same field and orbit functions.
        use crate::physics::rigid_body::{
            AttitudeDynamics, IntegratorSettings as FullSettings, PrincipalInertia, RigidBodyState,
            propagate,
        };
        let (ix, iy, iz) = (11.06, 10.67, 13.0);
        let (m_z, p_eddy) = (-0.95, 600.0);
        let torques: Vec<Box<dyn SpinAveragedTorque>> = vec![
            Box::new(ResidualDipoleTorque {
                dipole_along_axis_a_m2: m_z,
            }),
            Box::new(EddyTorque {
                coefficient_m4_ohm: p_eddy,
            }),
            Box::new(GravityGradientTorque {
                transverse_inertia_kg_m2: 0.5 * (ix + iy),
                axial_inertia_kg_m2: iz,
            }),
        ];
        let (avg, epoch) = propagator(torques, 4);
        let s0 = state0();
        let field = avg.field.clone().unwrap();
        let full = AttitudeDynamics {
            inertia: PrincipalInertia::new(ix, iy, iz).unwrap(),
            torque: FullTorques {
                model: &avg,
                start: epoch,
                field,
                dipole_body_a_m2: Vector3::new(0.3, -0.2, m_z),
                eddy_m4_ohm: p_eddy,
                inertia: Matrix3::from_diagonal(&Vector3::new(ix, iy, iz)),
            },
        };
        let times: Vec<f64> = (1..=6).map(|k| 2000.0 * k as f64).collect();
        let initial =
            RigidBodyState::from_spin_axis(s0.alpha_rad, s0.delta_rad, s0.spin_rate_rad_s).unwrap();
        let settings = FullSettings {
            rtol: 1e-11,
            atol: 1e-13,
            ..FullSettings::default()
        };
        let traj = propagate(
            &full,
            &initial,
            &times,
            &settings,
            &crate::work::Work::new(),
        )
        .unwrap();
        let out = avg.propagate(epoch, s0, &times).unwrap();
        let inertia = PrincipalInertia::new(ix, iy, iz).unwrap();
        let mut nutation_max: f64 = 0.0;
        for (sample, s) in traj.samples.iter().zip(&out.states) {
            let z_full = sample.state.attitude.body_z_equatorial();
            let h_full = sample.state.angular_momentum_equatorial(&inertia);
            let nutation = angle_between_rad(&z_full, &h_full);
            nutation_max = nutation_max.max(nutation);
            let moved = angle_between_rad(&s.spin_axis_equatorial(), &s0.spin_axis_equatorial());
            let off_axis = angle_between_rad(&s.spin_axis_equatorial(), &z_full);
            let off_h = angle_between_rad(&s.spin_axis_equatorial(), &h_full);
            // The averaged axis is the angular-momentum direction: it must follow the full
            // H to a small fraction of the motion, and the body axis to within the
            // nutation amplitude.
            assert!(moved > 5e-5, "the torques move the axis: {moved}");
            assert!(
                off_h < 2e-3 * moved + 1e-9,
                "t = {}: |k̂_avg − Ĥ| = {off_h:e} rad, moved {moved:e}",
                sample.t_s
            );
            assert!(
                off_axis <= nutation + off_h + 1e-12,
                "t = {}: {off_axis:e} vs nutation {nutation:e}",
                sample.t_s
            );
            let w_full = sample.state.omega_body_rad_s.z;
            assert!(
                (s.spin_rate_rad_s - w_full).abs() < 1e-6 * s.spin_rate_rad_s,
                "W {} vs r {}",
                s.spin_rate_rad_s,
                w_full
            );
        }
        // Measured: nutation 4e-8–7e-8 rad, |k̂_avg − Ĥ| ≤ 1.5e-7 rad after 0.045° of motion,
        // |ΔW| ≤ 1.1e-7 rad/s.
        assert!(
            nutation_max > 0.0 && nutation_max < 1e-5,
            "nutation amplitude {nutation_max:e} rad"
        );
    }

    #[test]
    fn rejects_bad_inputs() {
        let (p, epoch) = propagator(vec![], 1);
        let bad = SpinState {
            spin_rate_rad_s: 0.0,
            ..state0()
        };
        assert!(matches!(
            p.propagate(epoch, bad, &[1.0]),
            Err(SpinAveragedError::InvalidState { .. })
        ));
        assert!(matches!(
            p.propagate(epoch, state0(), &[2.0, 1.0]),
            Err(SpinAveragedError::BadOutputTimes)
        ));
        assert!(p.propagate(epoch, state0(), &[]).unwrap().states.is_empty());
        // Torque-free: nothing moves.
        let s = p.propagate(epoch, state0(), &[86_400.0]).unwrap().states[0];
        assert!(
            (s.alpha_rad - state0().alpha_rad).abs() < 1e-15
                && s.spin_rate_rad_s == state0().spin_rate_rad_s
        );
    }
}
