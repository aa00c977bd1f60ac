//! Validation against the two source reports' published tables and independent
//! computations, and the evaluation targets of the models on the bundled records.

#[path = "../support/mod.rs"]
mod support;

mod engine;
mod evaluate_engine;
mod evaluate_evidence;
mod evaluate_targets;
mod physics001;
mod seed000;
