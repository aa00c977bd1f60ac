//! Date parsing: anything accepted is exactly `YYYY-MM-DD` within the span and prints
//! back to the same text; every real day within the span written that way is accepted;
//! a refusal never passes a parser's wording through.
//!
//! Shared by the cargo-fuzz target `fuzz/fuzz_targets/dates.rs` (libFuzzer) and the
//! stable-toolchain smoke run `tests/fuzz/` (scripts/test).

use chrono::Datelike;
use spinaxis::domain::{FIRST_YEAR, LAST_YEAR, parse_date, parse_date_time};

/// Checks one input; panics when a property fails. Returns whether it was accepted as a
/// date or a date-time.
pub fn check(data: &[u8]) -> bool {
    let mut accepted = false;
    if let Ok(text) = std::str::from_utf8(data) {
        match parse_date(text) {
            Ok(d) => {
                accepted = true;
                assert_eq!(d.format("%Y-%m-%d").to_string(), text);
                assert!((FIRST_YEAR..=LAST_YEAR).contains(&d.year()));
            }
            Err(e) => assert!(!e.to_string().contains("premature"), "{e}"),
        }
        if let Ok(t) = parse_date_time(text) {
            accepted = true;
            assert!((FIRST_YEAR..=LAST_YEAR).contains(&t.year()));
            assert!(
                text.starts_with(&t.format("%Y-%m-%dT%H:%M:%S").to_string()),
                "{text}"
            );
        }
    }
    if data.len() >= 4 {
        let y = i32::from(u16::from_le_bytes([data[0], data[1]]) % 10_000);
        let (m, d) = (u32::from(data[2] % 13), u32::from(data[3] % 32));
        let text = format!("{y:04}-{m:02}-{d:02}");
        let real = chrono::NaiveDate::from_ymd_opt(y, m, d)
            .filter(|_| (FIRST_YEAR..=LAST_YEAR).contains(&y));
        assert_eq!(parse_date(&text).ok(), real, "{text}");
    }
    accepted
}
