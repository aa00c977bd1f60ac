//! The independent CCSDS parsers (Python packages from PyPI) that read the nightly
//! products back, run through a script of `tests/jobs/` that prints the parsed message as
//! JSON and exits 3 when its package is missing.
//!
//! `scripts/test` installs each parser and sets its `require_env` to 1: there a missing
//! Python or package FAILS the test. Only outside scripts/test (a plain `cargo test`) does a
//! check skip without its parser, and then it says so on the terminal itself (the test
//! harness captures `eprintln!` of passing tests, but not direct writes to the standard
//! error stream), with the install command.

use std::process::Command;

/// One independent parser and how the tests find it.
pub struct IndependentParser {
    /// The product the parser reads, for the messages ("AEM", "ACM").
    pub product: &'static str,
    /// The script under `tests/jobs/`.
    pub script: &'static str,
    /// The variable naming the Python to run it under (default `python3`).
    pub python_env: &'static str,
    /// The variable `scripts/test` sets to 1 so that a missing parser fails.
    pub require_env: &'static str,
    /// How to install the parser by hand.
    pub install: &'static str,
}

impl IndependentParser {
    fn python(&self) -> String {
        std::env::var(self.python_env).unwrap_or_else(|_| "python3".into())
    }

    fn skipped_loudly(&self, why: &str) {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "\n*** SKIPPED: independent CCSDS {} parser check NOT RUN: {why}.\n\
             *** Install it with {}, or run ./scripts/test, which installs it and fails \
             without it ({}=1).\n",
            self.product,
            self.install,
            self.require_env
        );
    }

    /// Runs the parser on `text` (written to a file named `product.<extension>`).
    /// `None`: the parser is absent (skip, said loudly; a failure where it is required).
    /// `Some(Err)`: the parser rejected the message, with its standard error.
    pub fn parse(&self, text: &str, extension: &str) -> Option<Result<serde_json::Value, String>> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(format!("product.{extension}"));
        std::fs::write(&path, text).unwrap();
        let script = format!("{}/tests/jobs/{}", env!("CARGO_MANIFEST_DIR"), self.script);
        let required = std::env::var(self.require_env).is_ok_and(|v| v == "1");
        let python = self.python();
        let out = match Command::new(&python).arg(&script).arg(&path).output() {
            Ok(o) => o,
            Err(e) => {
                assert!(
                    !required,
                    "{}=1 (scripts/test) but {python} cannot run: {e}",
                    self.require_env
                );
                self.skipped_loudly(&format!("cannot run {python}: {e}"));
                return None;
            }
        };
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        match out.status.code() {
            Some(0) => Some(Ok(serde_json::from_slice(&out.stdout).unwrap())),
            Some(3) => {
                assert!(
                    !required,
                    "{}=1 (scripts/test) but the parser is absent for {python}: {stderr}",
                    self.require_env
                );
                self.skipped_loudly(&format!(
                    "the parser is not installed for {python} ({})",
                    stderr.trim()
                ));
                None
            }
            _ => Some(Err(stderr)),
        }
    }
}
