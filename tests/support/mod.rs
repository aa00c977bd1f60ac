//! Helpers shared by the test binaries (`tests/api`, `tests/jobs`, `tests/cli`,
//! `tests/validation`), each of which includes this module with
//! `#[path = "../support/mod.rs"] mod support;`. A binary uses only part of it.
#![allow(dead_code)]

pub mod bin;
pub mod dates;
pub mod lock;
pub mod runs;
pub mod server;
