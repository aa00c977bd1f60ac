//! The progress bar of the long commands: drawn on stderr under a pseudo-terminal (the
//! `script` utility of util-linux gives the command one), absent in a pipe and with
//! `--quiet`.

use std::process::Command;

use crate::support::bin::spinaxis;

/// A `combined` evaluation of a few days: long enough (seconds of fitting) for the bar to
/// be drawn several times.
const EVALUATE: &[&str] = &[
    "evaluate",
    "--satellite",
    "SCD2",
    "--model",
    "combined",
    "--mode",
    "daily-update",
    "--from",
    "2002-02-12",
    "--to",
    "2002-02-15",
    "--format",
    "json",
];

/// What the bar prints: its label, then the bar in brackets.
fn has_bar(text: &str) -> bool {
    text.contains("evaluating SCD2 [")
}

/// Runs `spinaxis args` under a pseudo-terminal; returns everything the terminal showed.
fn under_a_terminal(args: &[&str]) -> String {
    let found = Command::new("sh")
        .args(["-c", "command -v script"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        found,
        "the pseudo-terminal test needs `script` (util-linux), which is not installed"
    );
    let mut line = String::from(env!("CARGO_BIN_EXE_spinaxis"));
    for a in args {
        line.push(' ');
        line.push_str(a);
    }
    let out = Command::new("script")
        .args(["-qefc", &line, "/dev/null"])
        .output()
        .expect("script runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{line}: {text}");
    text
}

#[test]
fn a_bar_on_a_terminal_none_in_a_pipe_or_with_quiet() {
    let shown = under_a_terminal(EVALUATE);
    assert!(has_bar(&shown), "no bar under a terminal: {shown:?}");

    let piped = spinaxis(EVALUATE);
    assert!(piped.status.success());
    let err = String::from_utf8_lossy(&piped.stderr);
    assert!(err.is_empty(), "stderr in a pipe: {err:?}");
    serde_json::from_slice::<serde_json::Value>(&piped.stdout).expect("stdout is the JSON only");

    let mut quiet = EVALUATE.to_vec();
    quiet.push("--quiet");
    let shown = under_a_terminal(&quiet);
    assert!(!has_bar(&shown), "a bar despite --quiet: {shown:?}");
}
