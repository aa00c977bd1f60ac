//! The HTTP API on the real server (the same router and `serve` function as the binary),
//! started on a free 127.0.0.1 port with a temporary SQLite database.

#[path = "../support/mod.rs"]
mod support;

mod backup;
mod cli_inputs;
mod connections;
mod contention;
mod elements;
mod evaluation;
mod jobs;
mod metrics;
mod operations;
mod paging;
mod records_warnings;
mod service;
mod space_weather_csv;
mod strict;
mod work_jobs;
