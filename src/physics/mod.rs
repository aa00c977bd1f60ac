//! The physics core: pure functions and types over nalgebra.
//!
//! Nothing in this module tree performs IO, reads the environment or the clock, touches
//! the database or is async. Every model takes its data as values. SI units inside
//! (m, s, kg, rad, T); degrees and rpm appear only at the edges of the crate, and where a
//! function here takes or returns them its name says so.
//!
//! Conventions stated once:
//! - celestial frame and rotation naming: [`frames`];
//! - time scale: [`time`];
//! - attitude quaternion (scalar last, body relative to equatorial): [`quaternion`].

pub mod atmosphere;
pub mod chebyshev;
pub mod frames;
pub mod geomag;
pub mod geometry;
pub mod igrf;
pub mod orbit;
pub mod precession;
pub mod quaternion;
pub mod rigid_body;
pub mod spin_analytic;
pub mod spin_averaged;
pub mod sun;
pub mod time;
pub mod torques;
