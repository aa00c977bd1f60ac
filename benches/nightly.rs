//! The nightly job with `filter` for both bundled satellites as cron runs it: each night a
//! new `spinaxis nightly` process (the release binary) on one database.
//!
//! 1. cold: a fresh database (bundled data) without each satellite's last record, so no
//!    filter pass is stored yet: every hyperparameter candidate runs over each history;
//! 2. warm, next night: the last records are back (one new record per satellite), a new
//!    process extends the stored passes by it;
//! 3. warm, a night without a new record (passes reused as stored).
//!
//! The three nights run twice, each time on a fresh database: with the night's own model
//! alone (`--nightly-candidate-models none`), then with the default candidate models
//! scored beside it (`seed001`, `persistence`, `trend`, `combined`: `filter` is the
//! night's). Prints the wall time of each process with the machine's load average beside
//! it (`/proc/loadavg`), the figures README's benchmark section quotes. Run with
//! `cargo bench --bench nightly`.

use spinaxis::config::Settings;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn nightly(db: &Path, date: &str, label: &str, candidates: &Candidates) {
    let t = Instant::now();
    let mut command = Command::new(env!("CARGO_BIN_EXE_spinaxis"));
    command
        .args([
            "nightly",
            "--quiet",
            "--nightly-model",
            "filter",
            "--date",
            date,
        ])
        .arg("--db")
        .arg(db)
        .env("RUST_LOG", "warn")
        .env_remove("SPINAXIS_NIGHTLY_CANDIDATE_MODELS");
    if let Some(list) = candidates.flag {
        command.args(["--nightly-candidate-models", list]);
    }
    let out = command.output().expect("run spinaxis nightly");
    let s = t.elapsed().as_secs_f64();
    assert!(
        out.status.success(),
        "spinaxis nightly {date}: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    println!(
        "nightly job with filter, {}, SCD1 + SCD2, {date} ({label}): {s:.2} s (load average {})",
        candidates.label,
        load_average()
    );
}

/// The candidate models of a series of nights.
struct Candidates {
    /// `--nightly-candidate-models`, or `None` for the default.
    flag: Option<&'static str>,
    /// For the printed figures.
    label: &'static str,
}

fn main() {
    for candidates in [
        Candidates {
            flag: Some("none"),
            label: "no candidate models",
        },
        Candidates {
            flag: None,
            label: "default candidate models",
        },
    ] {
        three_nights(&candidates);
    }
}

/// The cold night, the next night with a new record, a night without one.
fn three_nights(candidates: &Candidates) {
    // `cargo bench` passes `--bench`; nothing else is taken.
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("tokio runtime");
    let dir = tempfile::tempdir().expect("temporary directory");
    let db = dir.path().join("nightly.db");
    let last = rt.block_on(async {
        let store = spinaxis::api::open_store(&Settings::for_db(db.clone()))
            .await
            .expect("store");
        let mut last = Vec::new();
        for name in ["SCD1", "SCD2"] {
            let records = store.list_records(name, None, None).await.expect("records");
            let r = records.last().expect("a record").clone();
            store.delete_record(name, r.date).await.expect("delete");
            last.push((name, r));
        }
        last
    });
    nightly(
        &db,
        "2002-03-13",
        "cold: fresh database, passes computed",
        candidates,
    );
    rt.block_on(async {
        let store = spinaxis::api::open_store(&Settings::for_db(db.clone()))
            .await
            .expect("store");
        for (name, r) in &last {
            store.put_record(name, r, "bench").await.expect("put");
        }
    });
    nightly(
        &db,
        "2002-03-14",
        "warm: new process, one new record each, stored passes extended",
        candidates,
    );
    nightly(
        &db,
        "2002-03-15",
        "warm: new process, no new record, stored passes reused",
        candidates,
    );
}
