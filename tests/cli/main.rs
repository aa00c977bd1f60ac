//! The `spinaxis` command line end to end: the real binary on the bundled data.

mod evaluate;
mod predict;
