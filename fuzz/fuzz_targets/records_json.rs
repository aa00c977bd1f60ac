//! cargo-fuzz target: the properties of `fuzz/checks/records_json.rs`.
#![no_main]

#[path = "../checks/records_json.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    checks::check(data);
});
