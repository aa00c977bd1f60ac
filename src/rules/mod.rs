//! The pure rules of the nightly job, shared by the store (which keeps their results) and
//! the jobs (which apply them): alert rules ([`alerts`]) and the scoring of earlier
//! forecasts ([`scoring`]). Values in, values out: no IO, no database.

pub mod alerts;
pub mod scoring;
