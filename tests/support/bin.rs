//! The real `spinaxis` binary, as Cargo built it for the integration tests.

use std::process::{Command, Output};

/// A command running the `spinaxis` binary.
pub fn spinaxis_command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spinaxis"))
}

/// Runs `spinaxis` with `args` and returns what it printed and its exit status.
pub fn spinaxis(args: &[&str]) -> Output {
    spinaxis_command()
        .args(args)
        .output()
        .expect("spinaxis runs")
}

/// The standard output of a run, as UTF-8.
pub fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("UTF-8 output")
}

/// Runs `spinaxis` with `args`, asserts success and parses its standard output as JSON.
pub fn json(args: &[&str]) -> serde_json::Value {
    let out = spinaxis(args);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}
