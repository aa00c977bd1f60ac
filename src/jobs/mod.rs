//! Nightly prediction jobs: the schedule ([`schedule`]), scoring of earlier forecasts
//! ([`scoring`]) and the alert rules ([`alerts`]).
//!
//! The pure parts (schedule arithmetic, scoring, alert rules) take values and return
//! values; the runner that reads the store, runs the engine and writes products glues them
//! together.

pub mod alerts;
pub mod runner;
pub mod schedule;
pub mod scoring;
pub mod service;
pub mod settings;
