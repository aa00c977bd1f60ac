//! The nightly jobs: the runner on a temporary database, the scheduler under a controlled
//! clock, the CCSDS AEM product, and `spinaxis nightly` as cron runs it.

#[path = "../support/mod.rs"]
mod support;

mod acm;
mod aem;
mod cli;
mod independent_parser;
mod runner;
mod scheduler;
mod server;
