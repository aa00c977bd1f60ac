//! The `spinaxis` command line end to end: the real binary on the bundled data.

#[path = "../support/mod.rs"]
mod support;

mod dates;
mod evaluate;
mod predict;
