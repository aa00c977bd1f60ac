//! The README's walk-through ("Walk-through: your own satellite from a fresh database"),
//! run as it is written: the `sh` block after the `<!-- walkthrough -->` marker, with
//! this build's `spinaxis` first on the `PATH`, in a temporary directory, on a free port
//! instead of 8080. The command line and the API must give the same figures.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

const MARKER: &str = "<!-- walkthrough -->";
/// The address the README uses; the test replaces it with a free one.
const README_ADDRESS: &str = "127.0.0.1:8080";
/// JSON numbers written by two serialisations of the same f64 agree to this relative
/// tolerance (they are the same computation; the bound only absorbs formatting).
const SAME_FIGURE_REL: f64 = 1e-12;
/// The walk-through takes seconds; a server that never answers must not hang the test.
const WALKTHROUGH_TIMEOUT_S: &str = "600";

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The shell block after the marker.
fn walkthrough_block() -> String {
    let readme = std::fs::read_to_string(repo().join("README.md")).expect("README.md");
    let after = readme
        .split_once(MARKER)
        .expect("the README has the walk-through marker")
        .1;
    let body = after
        .trim_start()
        .strip_prefix("```sh\n")
        .expect("a ```sh block follows the marker");
    body.split_once("\n```")
        .expect("the block is closed")
        .0
        .to_owned()
}

fn free_address() -> String {
    let l = TcpListener::bind("127.0.0.1:0").expect("bind");
    l.local_addr().expect("addr").to_string()
}

fn read_json(dir: &Path, file: &str) -> Value {
    let text = std::fs::read_to_string(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{file}: {e}: {text}"))
}

fn same_figure(a: f64, b: f64) -> bool {
    (a - b).abs() <= SAME_FIGURE_REL * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn the_readme_walk_through_runs_and_the_command_line_agrees_with_the_api() {
    for tool in ["bash", "curl", "timeout"] {
        let found = Command::new("sh")
            .args(["-c", &format!("command -v {tool}")])
            .output()
            .is_ok_and(|o| o.status.success());
        assert!(
            found,
            "the walk-through needs {tool}, which is not installed"
        );
    }
    let script = walkthrough_block().replace(README_ADDRESS, &free_address());
    let dir = tempfile::tempdir().expect("tempdir");
    std::os::unix::fs::symlink(repo().join("data"), dir.path().join("data")).expect("symlink");
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_spinaxis"));
    let path = format!(
        "{}:{}",
        bin.parent().expect("bin dir").display(),
        std::env::var("PATH").unwrap_or_default()
    );
    // Stop the server whatever happens; fail at the first failing command.
    let wrapped =
        format!("set -euo pipefail\ntrap 'kill $(jobs -p) 2>/dev/null || true' EXIT\n{script}\n");
    let out = Command::new("timeout")
        .args([WALKTHROUGH_TIMEOUT_S, "bash", "-c", &wrapped])
        .current_dir(dir.path())
        .env("PATH", path)
        .env_remove("SPINAXIS_DB")
        // The evaluation answers with its report, not with a job, however loaded the
        // machine (the 202 path of long work is tested in tests/jobs/server.rs); the
        // request time limit stays above that wait, as a start requires.
        .env("SPINAXIS_SYNC_WAIT_MS", "600000")
        .env("SPINAXIS_REQUEST_TIMEOUT_S", "3600")
        .output()
        .expect("bash runs");
    assert!(
        out.status.success(),
        "the walk-through failed: {}\nstdout: {}",
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );

    // Evaluation: the same report, figure for figure.
    let cli = read_json(dir.path(), "evaluate-cli.json");
    let api = read_json(dir.path(), "evaluate-api.json");
    assert_eq!(cli, api, "evaluate --db and GET …/evaluation");
    assert_eq!(cli["satellite"], "MYSAT");
    for m in ["seed001", "persistence", "trend"] {
        let e = &cli["models"][m];
        assert!(e["mean_pointing_error_deg"].as_f64().is_some(), "{m}: {e}");
        assert!(e["by_lead_day"][0]["n"].as_u64().unwrap() > 30, "{m}: {e}");
    }

    // Prediction: the command line's rows are the stored run's.
    let cli = read_json(dir.path(), "predict-cli.json");
    let api = read_json(dir.path(), "predict-api.json");
    let (cli_rows, api_rows) = (
        cli["rows"].as_array().expect("CLI rows"),
        api["rows"].as_array().expect("API rows"),
    );
    // Both took every record day's elements from the imported two-line element sets.
    let uses = |run: &Value, who: &str| -> Vec<Value> {
        run["metadata"]["element_sets"]
            .as_array()
            .unwrap_or_else(|| panic!("{who}: metadata.element_sets in {}", run["metadata"]))
            .clone()
    };
    let (cli_uses, api_uses) = (uses(&cli, "CLI"), uses(&api, "API"));
    assert_eq!(
        cli_uses, api_uses,
        "the element sets used by the CLI and the API"
    );
    assert!(
        cli_uses.len() >= 39,
        "every record day from an imported set: {cli_uses:?}"
    );
    assert_eq!(cli_uses[0]["format"], "tle", "{}", cli_uses[0]);
    assert_eq!(cli_rows.len(), api_rows.len());
    assert!(cli_rows.len() > 40, "39 record rows and 7 forecast rows");
    for (c, a) in cli_rows.iter().zip(api_rows) {
        assert_eq!(c["date"], a["date"]);
        for f in ["alpha_deg", "delta_deg", "w_rpm", "sun_aspect_deg"] {
            let (x, y) = (c[f].as_f64().unwrap(), a[f].as_f64().unwrap());
            assert!(same_figure(x, y), "{} {f}: CLI {x}, API {y}", c["date"]);
        }
        match (
            c["pointing_error_deg"].as_f64(),
            a["pointing_error_deg"].as_f64(),
        ) {
            (Some(x), Some(y)) => assert!(same_figure(x, y), "{} θ: {x} vs {y}", c["date"]),
            (x, y) => assert_eq!(x, y, "{} θ", c["date"]),
        }
    }
}
