//! Environmental torques on the satellite.
//!
//! - [`eddy`]: the eddy-current (Foucault) magnetic torque of seed 000 eq. (09).

pub mod eddy;
