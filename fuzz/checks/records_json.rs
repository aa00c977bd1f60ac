//! The records JSON parser never panics; what it accepts passes the API's value checks
//! and survives a serialize-and-parse-again round trip unchanged.
//!
//! Shared by the cargo-fuzz target `fuzz/fuzz_targets/records_json.rs` (libFuzzer) and the
//! stable-toolchain smoke run `tests/fuzz/` (scripts/test).

use spinaxis::api::dto::{RecordDto, records_from_json, validate_records};

/// Checks one input; panics when a property fails. Returns whether the parser accepted
/// it (the stable smoke run mutates accepted inputs more often).
pub fn check(data: &[u8]) -> bool {
    let Ok(records) = records_from_json(data) else {
        return false;
    };
    assert!(
        validate_records(&records).is_empty(),
        "accepted rows fail validation"
    );
    let dtos: Vec<RecordDto> = records.iter().cloned().map(RecordDto::from).collect();
    let text = serde_json::to_vec(&dtos).expect("serialize");
    let again = records_from_json(&text).expect("serialized records parse again");
    assert_eq!(again, records, "JSON round trip changed the records");
    true
}
