//! cargo-fuzz target: the properties of `fuzz/checks/dates.rs`.
#![no_main]

#[path = "../checks/dates.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    checks::check(data);
});
