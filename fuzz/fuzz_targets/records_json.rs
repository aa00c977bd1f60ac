//! The records JSON parser never panics; what it accepts passes the API's value checks
//! and survives a serialize-and-parse-again round trip unchanged.
#![no_main]

use libfuzzer_sys::fuzz_target;
use spinaxis::api::dto::{RecordDto, records_from_json, validate_records};

fuzz_target!(|data: &[u8]| {
    let Ok(records) = records_from_json(data) else {
        return;
    };
    assert!(
        validate_records(&records).is_empty(),
        "accepted rows fail validation"
    );
    let dtos: Vec<RecordDto> = records.iter().cloned().map(RecordDto::from).collect();
    let text = serde_json::to_vec(&dtos).expect("serialize");
    let again = records_from_json(&text).expect("serialized records parse again");
    assert_eq!(again, records, "JSON round trip changed the records");
});
