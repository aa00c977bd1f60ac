//! spinaxis: spin-axis attitude prediction for spin-stabilized satellites.
//!
//! Layout (see README "Architecture"):
//! - [`physics`]: the pure physics core (frames, time, orbit, Sun, atmosphere, torques,
//!   analytic and numerical attitude propagators);
//! - [`domain`]: the satellite and daily-record types shared by every layer;
//! - [`elements`]: TLE and CCSDS OMM element sets and their SGP4 propagation;
//! - [`space_weather`]: the daily space-weather file (CelesTrak layout) read into the TD88 inputs;
//! - [`bundled`]: the SCD1/SCD2 data shipped in `data/`, embedded at compile time;
//! - [`input`]: the operator's input files (records CSV, satellite JSON) read strictly and
//!   checked once, for the bundled data, the API and the command line;
//! - [`model`]: the one prediction interface and every model (persistence, trend, seed001,
//!   seed001-as-published, combined, filter);
//! - [`predict`]: the daily prediction engine over records (seed 001 §3.7.1);
//! - [`evaluate`]: honest scoring of any set of models against the records;
//! - [`simulation`]: runs of the numerical propagator of seed 000 from a plain spec;
//! - [`cli`]: the command line (clap);
//! - [`store`]: the SQLite store (every SQL statement); [`api`]: the HTTP API (axum);
//!   [`config`]: the server's typed settings;
//! - [`rules`]: the pure alert and scoring rules of the nightly job, below [`store`] and
//!   [`jobs`], which both use them;
//! - [`units`]: the one conversion per unit pair (rpm ↔ rad/s, dates → epochs, degrees →
//!   Kepler elements);
//! - [`work`]: progress and cancellation of long computations.

pub mod api;
pub mod bundled;
pub mod cli;
pub mod config;
pub mod domain;
pub mod elements;
pub mod estimate;
pub mod evaluate;
pub mod input;
pub mod jobs;
pub mod model;
pub mod physics;
pub mod predict;
pub mod products;
pub mod rules;
pub mod simulation;
pub mod space_weather;
pub mod store;
pub mod units;
pub mod work;
