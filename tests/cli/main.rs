//! The `spinaxis` command line end to end: the real binary on the bundled data, a
//! database and files, the README's walk-through, and the commands README and docs/
//! show checked against the binary's help.

#[path = "../support/mod.rs"]
mod support;

mod data;
mod dates;
mod elements;
mod evaluate;
mod nightly;
mod predict;
mod progress;
mod readme;
mod records;
mod satellites;
mod walkthrough;
