//! Command-line interface (clap derive). Each subcommand lives in its own module.

pub mod simulate;
