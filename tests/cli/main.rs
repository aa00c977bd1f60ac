//! The `spinaxis` command line end to end: the real binary on the bundled data, a
//! database and files, and the README's walk-through.

#[path = "../support/mod.rs"]
mod support;

mod data;
mod dates;
mod evaluate;
mod nightly;
mod predict;
mod progress;
mod walkthrough;
