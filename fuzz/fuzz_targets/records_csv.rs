//! cargo-fuzz target: the properties of `fuzz/checks/records_csv.rs`.
#![no_main]

#[path = "../checks/records_csv.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    checks::check(data);
});
