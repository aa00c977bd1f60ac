//! Nightly prediction jobs: the schedule ([`schedule`]), the runner ([`runner`]) and the
//! job service.
//!
//! The pure parts (schedule arithmetic here; scoring and alert rules in [`crate::rules`])
//! take values and return values; the runner that reads the store, runs the engine and
//! writes products glues them together.

pub mod instance;
pub mod kept_passes;
pub mod model_choice;
pub mod runner;
pub mod schedule;
pub mod service;
pub mod settings;
