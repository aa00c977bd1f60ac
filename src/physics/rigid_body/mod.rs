//! Numerical rigid-body attitude propagation (seed 000 §2.2 and §4): the quaternion
//! kinematics (eq. 07, ERRATA 1) and Euler's equations (eq. 06) integrated together with
//! an adaptive embedded 8th-order Runge–Kutta method, torque-free or with the eddy-current
//! torque in the tilted-dipole field.
//!
//! State vector (7 components, the order of seed 000's tables):
//! `y = [q1, q2, q3, q4, p, q, r]` — the attitude quaternion (scalar last, body relative
//! to equatorial, see [`crate::physics::quaternion`]) and the body rates ω = (p, q, r)
//! (rad/s) about the principal axes x, y, z (z = spin axis).
//!
//! Integrator: DOP853 (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.10: 8th order with
//! 5th- and 3rd-order error estimators and a 7th-order dense output) from the
//! `differential-equations` crate. Output is produced exactly at the requested times by the
//! dense output. Tolerances `rtol`/`atol` are settable; the number of right-hand-side
//! evaluations is reported.
//!
//! **Quaternion normalisation**: the quaternion is *not* renormalised (no projection,
//! neither during the integration nor at output). The corrected kinematics (ERRATA 1)
//! conserve |q| exactly, but DOP853's truncation error makes |q| drift (measured: 1.8e-10
//! over 6000 s of SCD1 spin at rtol 1e-12). The integrated equations therefore carry the
//! constraint-stabilising term k(1 − |q|²)q, k = [`IntegratorSettings::quaternion_norm_gain_per_s`]
//! (1/s by default), which vanishes on |q| = 1 and so leaves the exact solution unchanged;
//! with it |q| stays within 1e-12 of 1 (measured 3e-13 over the same run). The raw norm is
//! reported ([`AttitudeSample::quaternion_norm`]). The attitude matrix inside the
//! right-hand side divides by |q|² ([`AttitudeQuaternion::dcm_body_from_equatorial`]), so
//! the field is always rotated by a proper rotation.

//!
//! Files by concern: [`state`] (inertia, state, output samples), [`dynamics`] (Euler's
//! equations, the torques on the body, the equations of motion), [`environment`] (the
//! estimated model's torques on the body in a tabulated orbit environment) and [`driver`]
//! (integrator settings, the propagation to exact output times and the simulation of
//! seed 000 §4).

pub mod driver;
pub mod dynamics;
pub mod environment;
pub mod state;

pub use driver::{
    IntegrationStats, IntegratorSettings, SimulationConfig, SimulationResult, SimulationRow,
    TorqueSelection, Trajectory, output_grid_s, propagate, simulate,
};
pub use dynamics::{
    AttitudeDynamics, BodyTorque, EddyCurrentInDipoleField, TorqueFree, euler_derivative,
};
pub use environment::{EnvironmentSample, SpinnerTorques, TabulatedEnvironment};
pub use state::{
    AttitudeSample, PrincipalInertia, RigidBodyState, SampleColumns, SampleDifference,
};

use crate::physics::quaternion::QuaternionError;
use nalgebra::SVector;
use thiserror::Error;

/// The integrator's state vector `[q1, q2, q3, q4, p, q, r]`.
pub type StateVector = SVector<f64, 7>;

/// Errors from the rigid-body propagator.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RigidBodyError {
    /// Principal moments of inertia that no rigid body has.
    #[error(
        "invalid principal inertia (Ix, Iy, Iz) = ({ix_kg_m2}, {iy_kg_m2}, {iz_kg_m2}) kg·m²: {reason}"
    )]
    InvalidInertia {
        /// I_x (kg·m²).
        ix_kg_m2: f64,
        /// I_y (kg·m²).
        iy_kg_m2: f64,
        /// I_z (kg·m²).
        iz_kg_m2: f64,
        /// What is wrong.
        reason: String,
    },
    /// Invalid initial state.
    #[error("invalid initial state: {0}")]
    InvalidState(String),
    /// The quaternion could not be built.
    #[error(transparent)]
    Quaternion(#[from] QuaternionError),
    /// Invalid integrator settings.
    #[error("invalid integrator settings: {0}")]
    InvalidSettings(String),
    /// Invalid output times.
    #[error("invalid output times: {0}")]
    InvalidOutputTimes(String),
    /// The integrator stopped.
    #[error("integration failed: {0}")]
    Integration(String),
    /// DOP853 found no first step from the initial state: the derivatives are so large
    /// against the tolerances that the initial step size rounds to zero. `torque` names
    /// the run ([`TorqueSelection::None`] torque-free, [`TorqueSelection::Eddy`] with the
    /// eddy-current torque).
    #[error("the {} run cannot start: no first step from the initial state ({message})", if *torque == TorqueSelection::None { "torque-free" } else { "eddy-current" })]
    NoFirstStep {
        /// The run that could not start.
        torque: TorqueSelection,
        /// The solver's reason.
        message: String,
    },
    /// The integration was cancelled through its [`crate::work::Work`] handle.
    #[error(transparent)]
    Cancelled(#[from] crate::work::Cancelled),
}

#[cfg(test)]
mod tests;
