//! External torques on a spinning satellite, as orbit-mean torques in the satellite frame.
//!
//! The analytic propagator ([`crate::physics::spin_analytic`]) needs, once per orbit, the
//! torque averaged over that orbit as a function of the spin state, with the orbit and the
//! environment frozen at the orbit's start (seed 001 §3.1–3.2: the coefficients are
//! recomputed every orbital period). That is split in two stages so that the expensive,
//! attitude-independent part (density along the orbit, field model…) is done once per
//! orbit and the cheap attitude-dependent part can be evaluated several times:
//!
//! 1. [`TorqueModel::for_orbit`] (elements, epoch) → a boxed [`OrbitTorque`];
//! 2. [`OrbitTorque::mean_torque_sat_n_m`] (spin state) → N̄ (N·m) in the satellite frame
//!    (î, ĵ, k̂) of seed 001 eq. (3) ([`crate::physics::frames::dcm_sat_from_equatorial`]).
//!
//! Models are summed with [`TorqueSum`]. To add a model (residual magnetic dipole, eddy
//! currents, gravity gradient…): put it in `src/physics/torques/<name>.rs`, implement
//! [`TorqueModel`] (and an [`OrbitTorque`] for its per-orbit state), add `pub mod <name>;`
//! here, and push it into a [`TorqueSum`]; the propagator needs no change.
//!
//! Implemented here: [`aerodynamic`] (seed 001 §2.2–2.5, with ERRATA 9, 11, 12).
//! Instantaneous torques for the numerical propagator: [`eddy`] (the eddy-current
//! (Foucault) magnetic torque of seed 000 eq. (09)).
//! Instantaneous torques with their spin averages ([`spin_averaged`]: the
//! [`spin_averaged::SpinAveragedTorque`] models the spin-averaged propagator
//! [`crate::physics::spin_averaged`] integrates): [`residual_magnetic`] (m × B, seed 000 eq. 08) and
//! [`gravity_gradient`] ((3μ/r³) r̂ × (I·r̂)), [`solar_radiation`] (κ ŝ × k̂ in sunlight).
//! [`orbit_averaged::OrbitAveragedTorques`] turns those spin-averaged torques into a
//! [`TorqueModel`] (orbit means by sampling), so they drive the analytic propagator too.

pub mod aerodynamic;
pub mod eddy;
pub mod gravity_gradient;
pub mod orbit_averaged;
pub mod residual_magnetic;
pub mod solar_radiation;
pub mod spin_averaged;

use crate::physics::atmosphere::AtmosphereError;
use crate::physics::frames::{dcm_sat_from_equatorial, unit_vector_from_ra_dec};
use crate::physics::orbit::{KeplerElements, OrbitError};
use crate::physics::time::Epoch;
use nalgebra::{Matrix3, Vector3};
use std::fmt::Debug;
use thiserror::Error;

/// The spin state of a spin-stabilised satellite: spin-axis direction and spin rate — the
/// one spin-state type of the analytic and the spin-averaged propagators and the models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinState {
    /// Right ascension α of the spin axis (rad), celestial frame of
    /// [`crate::physics::frames`].
    pub alpha_rad: f64,
    /// Declination δ of the spin axis (rad).
    pub delta_rad: f64,
    /// Spin rate W (rad/s), positive.
    pub spin_rate_rad_s: f64,
}

impl SpinState {
    /// Spin-axis unit vector k̂ in the equatorial frame (seed 001 eq. 66).
    pub fn spin_axis_equatorial(&self) -> Vector3<f64> {
        unit_vector_from_ra_dec(self.alpha_rad, self.delta_rad)
    }

    /// Equatorial → satellite rotation R₁ (seed 001 eq. 3) for this axis.
    pub fn dcm_sat_from_equatorial(&self) -> Matrix3<f64> {
        dcm_sat_from_equatorial(self.alpha_rad, self.delta_rad)
    }

    /// Checks the state is usable by the spin-axis equations (53)–(54): finite, W > 0 and
    /// the axis not at a celestial pole (dα/dt divides by cos δ; margin 1e-9 rad).
    pub fn validate(&self) -> Result<(), TorqueError> {
        self.validate_with_pole_margin(1e-9)
    }

    /// [`SpinState::validate`] with the axis at least `pole_margin_rad` from a pole.
    pub fn validate_with_pole_margin(&self, pole_margin_rad: f64) -> Result<(), TorqueError> {
        let ok = self.alpha_rad.is_finite()
            && self.delta_rad.is_finite()
            && self.spin_rate_rad_s.is_finite()
            && self.spin_rate_rad_s > 0.0
            && self.delta_rad.abs() < std::f64::consts::FRAC_PI_2 - pole_margin_rad;
        if ok {
            Ok(())
        } else {
            Err(TorqueError::InvalidSpinState {
                alpha_rad: self.alpha_rad,
                delta_rad: self.delta_rad,
                spin_rate_rad_s: self.spin_rate_rad_s,
            })
        }
    }
}

/// Errors from torque models.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum TorqueError {
    /// The density model failed (e.g. altitude outside its range).
    #[error("atmosphere: {0}")]
    Atmosphere(#[from] AtmosphereError),
    /// The orbital elements are unusable.
    #[error("orbit: {0}")]
    Orbit(#[from] OrbitError),
    /// A model parameter is not finite or outside its physical range.
    #[error("invalid torque-model parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name with its unit suffix.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// The spin state cannot be used (non-finite, W ≤ 0 or axis at a pole).
    #[error(
        "invalid spin state α = {alpha_rad} rad, δ = {delta_rad} rad, W = {spin_rate_rad_s} rad/s"
    )]
    InvalidSpinState {
        /// α (rad).
        alpha_rad: f64,
        /// δ (rad).
        delta_rad: f64,
        /// W (rad/s).
        spin_rate_rad_s: f64,
    },
    /// Any other failure of a model, named.
    #[error("torque model {model}: {message}")]
    Model {
        /// The model's [`TorqueModel::name`].
        model: String,
        /// What went wrong.
        message: String,
    },
}

/// The per-orbit, attitude-dependent stage of a torque model: the environment and orbit
/// are frozen; only the spin state varies.
pub trait OrbitTorque {
    /// Orbit-mean torque N̄ (N·m) in the satellite frame (î, ĵ, k̂) for the spin state.
    fn mean_torque_sat_n_m(&self, spin: &SpinState) -> Vector3<f64>;
}

/// A torque model that yields orbit-mean torques in the satellite frame.
pub trait TorqueModel: Debug + Send + Sync {
    /// A short stable name ("aerodynamic", "residual_magnetic", …) for logs and metadata.
    fn name(&self) -> &str;

    /// Freezes the orbit (`elements` at the orbit's start, `epoch` of that start) and the
    /// environment for one orbital period and returns the attitude-dependent stage.
    fn for_orbit<'a>(
        &'a self,
        elements: &KeplerElements,
        epoch: Epoch,
    ) -> Result<Box<dyn OrbitTorque + 'a>, TorqueError>;

    /// Convenience: the orbit-mean torque (N·m, satellite frame) for one spin state,
    /// `for_orbit(elements, epoch)?.mean_torque_sat_n_m(spin)`.
    fn orbit_mean_torque_sat_n_m(
        &self,
        spin: &SpinState,
        elements: &KeplerElements,
        epoch: Epoch,
    ) -> Result<Vector3<f64>, TorqueError> {
        Ok(self.for_orbit(elements, epoch)?.mean_torque_sat_n_m(spin))
    }
}

/// The sum of several torque models (the total external torque). An empty sum is the
/// torque-free case.
#[derive(Debug, Default)]
pub struct TorqueSum {
    models: Vec<Box<dyn TorqueModel>>,
}

impl TorqueSum {
    /// An empty sum (zero torque).
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a model (builder style).
    pub fn with(mut self, model: impl TorqueModel + 'static) -> Self {
        self.models.push(Box::new(model));
        self
    }

    /// Adds a boxed model.
    pub fn push(&mut self, model: Box<dyn TorqueModel>) {
        self.models.push(model);
    }

    /// The models in the sum.
    pub fn models(&self) -> &[Box<dyn TorqueModel>] {
        &self.models
    }

    /// True when no model is present.
    pub fn is_empty(&self) -> bool {
        self.models.is_empty()
    }
}

struct SummedOrbitTorque<'a> {
    parts: Vec<Box<dyn OrbitTorque + 'a>>,
}

impl OrbitTorque for SummedOrbitTorque<'_> {
    fn mean_torque_sat_n_m(&self, spin: &SpinState) -> Vector3<f64> {
        self.parts
            .iter()
            .map(|p| p.mean_torque_sat_n_m(spin))
            .fold(Vector3::zeros(), |a, b| a + b)
    }
}

impl TorqueModel for TorqueSum {
    fn name(&self) -> &str {
        "sum"
    }

    fn for_orbit<'a>(
        &'a self,
        elements: &KeplerElements,
        epoch: Epoch,
    ) -> Result<Box<dyn OrbitTorque + 'a>, TorqueError> {
        let parts = self
            .models
            .iter()
            .map(|m| m.for_orbit(elements, epoch))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Box::new(SummedOrbitTorque { parts }))
    }
}

/// A constant torque in the satellite frame — for tests and for calibrating against
/// published increments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantTorque {
    /// Torque (N·m) in the satellite frame (î, ĵ, k̂).
    pub torque_sat_n_m: Vector3<f64>,
}

impl OrbitTorque for ConstantTorque {
    fn mean_torque_sat_n_m(&self, _spin: &SpinState) -> Vector3<f64> {
        self.torque_sat_n_m
    }
}

impl TorqueModel for ConstantTorque {
    fn name(&self) -> &str {
        "constant"
    }

    fn for_orbit<'a>(
        &'a self,
        _elements: &KeplerElements,
        _epoch: Epoch,
    ) -> Result<Box<dyn OrbitTorque + 'a>, TorqueError> {
        Ok(Box::new(*self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::physics::orbit::scd1_table01_elements as elements;

    #[test]
    fn sum_adds_models_and_empty_sum_is_zero() {
        let spin = SpinState {
            alpha_rad: 1.0,
            delta_rad: 0.5,
            spin_rate_rad_s: 9.0,
        };
        let epoch = Epoch::from_gregorian_utc(1993, 7, 24, 0, 0, 0.0);
        let a = ConstantTorque {
            torque_sat_n_m: Vector3::new(1e-6, 0.0, -2e-7),
        };
        let b = ConstantTorque {
            torque_sat_n_m: Vector3::new(0.0, 3e-6, 1e-7),
        };
        let sum = TorqueSum::new().with(a).with(b);
        let n = sum
            .orbit_mean_torque_sat_n_m(&spin, &elements(), epoch)
            .unwrap();
        assert!((n - Vector3::new(1e-6, 3e-6, -1e-7)).norm() < 1e-20);
        assert_eq!(sum.models().len(), 2);
        let zero = TorqueSum::new()
            .orbit_mean_torque_sat_n_m(&spin, &elements(), epoch)
            .unwrap();
        assert_eq!(zero, Vector3::zeros());
    }

    #[test]
    fn spin_state_validation() {
        assert!(
            SpinState {
                alpha_rad: 1.0,
                delta_rad: 0.5,
                spin_rate_rad_s: 9.0
            }
            .validate()
            .is_ok()
        );
        assert!(
            SpinState {
                alpha_rad: 1.0,
                delta_rad: 0.5,
                spin_rate_rad_s: 0.0
            }
            .validate()
            .is_err()
        );
        assert!(
            SpinState {
                alpha_rad: 1.0,
                delta_rad: std::f64::consts::FRAC_PI_2,
                spin_rate_rad_s: 1.0
            }
            .validate()
            .is_err()
        );
        assert!(
            SpinState {
                alpha_rad: f64::NAN,
                delta_rad: 0.5,
                spin_rate_rad_s: 1.0
            }
            .validate()
            .is_err()
        );
    }
}
