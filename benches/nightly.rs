//! The nightly job with `filter` for each bundled satellite as cron runs it: each night a
//! new `spinaxis nightly` process (the release binary) on one database. SCD1's records
//! (1993) and SCD2's (2002) are years apart, so each satellite has a database of its own
//! (the other one inactive) and its own nights after its last record; a night's figure
//! for both is the sum of the two processes.
//!
//! 1. cold: a fresh database (bundled data) without the satellite's last record, so no
//!    filter pass is stored yet: every hyperparameter candidate runs over its history;
//! 2. warm, next night: the last record is back (one new record), a new process extends
//!    the stored passes by it;
//! 3. warm, a night without a new record (passes reused as stored).
//!
//! The three nights run with the night's own model alone (`--nightly-candidate-models
//! none`), then with the default candidate models scored beside it (`seed001`,
//! `persistence`, `trend`, `combined`: `filter` is the night's), each series [`REPEATS`]
//! times on fresh databases. Prints each night's median wall time with its range and the
//! machine's load average beside it (`/proc/loadavg`), the figures README's benchmark
//! section quotes. Run with `cargo bench --bench nightly`.

use spinaxis::config::Settings;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

/// One `spinaxis nightly` process: its wall time (s).
fn nightly(db: &Path, date: &str, candidates: &Candidates) -> f64 {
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
    s
}

/// The candidate models of a series of nights.
struct Candidates {
    /// `--nightly-candidate-models`, or `None` for the default.
    flag: Option<&'static str>,
    /// For the printed figures.
    label: &'static str,
}

const NIGHTS: [&str; 3] = [
    "cold: fresh database, passes computed",
    "warm: new process, one new record, stored passes extended",
    "warm: new process, no new record, stored passes reused",
];

/// Series of nights per setting, each on fresh databases: the figures are their medians
/// (a shared machine's wall times vary by tens of percent from one run to the next), with
/// the range beside them. `SPINAXIS_BENCH_REPEATS` overrides it.
const REPEATS: usize = 5;

/// The median and the range of `values` (not empty).
fn median_and_range(values: &mut [f64]) -> (f64, f64, f64) {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    let median = if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) / 2.0
    };
    (median, values[0], values[n - 1])
}

fn main() {
    // `cargo bench` passes `--bench`; nothing else is taken.
    let repeats = std::env::var("SPINAXIS_BENCH_REPEATS")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or(REPEATS);
    let dir = tempfile::tempdir().expect("temporary directory");
    println!("load average before: {}", load_average());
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
        // seconds[satellite][night][repeat]
        let mut seconds = vec![vec![Vec::new(); NIGHTS.len()]; 2];
        for repeat in 0..repeats {
            for (k, (satellite, other)) in
                [("SCD1", "SCD2"), ("SCD2", "SCD1")].into_iter().enumerate()
            {
                let db = dir.path().join(format!(
                    "{satellite}-{}-{repeat}.db",
                    candidates.flag.unwrap_or("default")
                ));
                for (night, s) in three_nights(&db, satellite, other, &candidates)
                    .into_iter()
                    .enumerate()
                {
                    seconds[k][night].push(s);
                }
            }
        }
        for (night, label) in NIGHTS.iter().enumerate() {
            let mut both: Vec<f64> = (0..repeats)
                .map(|r| seconds[0][night][r] + seconds[1][night][r])
                .collect();
            let (scd1, _, _) = median_and_range(&mut seconds[0][night]);
            let (scd2, _, _) = median_and_range(&mut seconds[1][night]);
            let (m, lo, hi) = median_and_range(&mut both);
            println!(
                "nightly job with filter, {}, SCD1 + SCD2 ({label}): median {m:.2} s of {repeats} (range {lo:.2}–{hi:.2} s; SCD1 {scd1:.2} s, SCD2 {scd2:.2} s) (load average {})",
                candidates.label,
                load_average()
            );
        }
    }
}

/// `satellite`'s cold night, its next night with a new record and a night without one,
/// on a fresh database `db` where `other` is inactive: each process's wall time (s).
fn three_nights(db: &Path, satellite: &str, other: &str, candidates: &Candidates) -> [f64; 3] {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("tokio runtime");
    let open = || async {
        spinaxis::api::open_store(&Settings::for_db(db.to_path_buf()))
            .await
            .expect("store")
    };
    let last = rt.block_on(async {
        let store = open().await;
        let mut off = store.get_satellite(other).await.expect("satellite");
        off.active = false;
        store
            .update_satellite(other, &off)
            .await
            .expect("deactivate");
        let records = store
            .list_records(satellite, None, None)
            .await
            .expect("records");
        let r = records.last().expect("a record").clone();
        store
            .delete_record(satellite, r.date)
            .await
            .expect("delete");
        r
    });
    let night = |k: u64| (last.date + chrono::Days::new(k)).to_string();
    let mut seconds = [0.0; 3];
    seconds[0] = nightly(db, &night(1), candidates);
    rt.block_on(async {
        open()
            .await
            .put_record(satellite, &last, "bench")
            .await
            .expect("put");
    });
    seconds[1] = nightly(db, &night(2), candidates);
    seconds[2] = nightly(db, &night(3), candidates);
    seconds
}
