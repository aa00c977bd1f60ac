//! cargo-fuzz target: the properties of `fuzz/checks/aem_writer.rs`.
#![no_main]

#[path = "../checks/aem_writer.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    checks::check(data);
});
