//! spinaxis: spin-axis attitude prediction for spin-stabilized satellites.
//!
//! Layout (see README "Architecture"):
//! - [`physics`]: the pure physics core (frames, time, orbit, Sun, atmosphere, torques,
//!   analytic and numerical attitude propagators);
//! - [`domain`]: the satellite and daily-record types shared by every layer;
//! - [`bundled`]: the SCD1/SCD2 data shipped in `data/`, embedded at compile time;
//! - [`predict`]: the daily prediction engine over records (seed 001 §3.7.1);
//! - [`cli`]: the command line (clap).

pub mod bundled;
pub mod cli;
pub mod domain;
pub mod physics;
pub mod predict;
