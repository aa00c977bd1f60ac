//! Environmental torques on the satellite.
//!
//! - [`residual_magnetic`]: residual dipole torque m × B (seed 000 eq. 08) and its spin average;
//! - [`gravity_gradient`]: gravity-gradient torque (3μ/r³) r̂ × (I·r̂) and its spin average.

pub mod gravity_gradient;
pub mod residual_magnetic;
