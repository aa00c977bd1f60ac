//! Dates and instants written as text in the tests.

use chrono::{DateTime, NaiveDate, Utc};

/// A calendar date, `YYYY-MM-DD`.
pub fn date(s: &str) -> NaiveDate {
    NaiveDate::parse_from_str(s, "%Y-%m-%d").unwrap_or_else(|e| panic!("date {s:?}: {e}"))
}

/// An instant, RFC 3339 (`1993-08-20T02:00:00Z`).
pub fn utc(s: &str) -> DateTime<Utc> {
    DateTime::parse_from_rfc3339(s)
        .unwrap_or_else(|e| panic!("instant {s:?}: {e}"))
        .with_timezone(&Utc)
}
