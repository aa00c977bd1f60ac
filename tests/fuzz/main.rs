//! Fuzz smoke run on the stable toolchain: the properties of the cargo-fuzz targets
//! (`fuzz/checks/`: records CSV and JSON parsers, date parsing, the AEM writer) driven by
//! a seeded mutation fuzzer (bit flips, byte edits, a dictionary of the formats' tokens,
//! splices of corpus entries), for `SPINAXIS_FUZZ_SECONDS` per target (default
//! [`DEFAULT_SECONDS`]; scripts/test sets it). The AEM writer's messages also go through
//! the independent parser (PyPI ccsds-ndm, `tests/jobs/aem_parse.py`).
//!
//! Every input in `fuzz/regressions/<target>/` (a crash found once) runs first, then the
//! seeds: the bundled data files, hand-written cases, and `fuzz/corpus/<target>/` when a
//! cargo-fuzz run left one. A failing input is written to
//! `<target dir>/tmp/fuzz-artifacts/<target>/` and named in the panic: copy it to
//! `fuzz/regressions/<target>/` before fixing the code. Coverage-guided runs of the same
//! properties: `scripts/fuzz.sh` (cargo-fuzz, libFuzzer).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

#[path = "../../fuzz/checks/aem_writer.rs"]
mod aem_writer;
#[path = "../../fuzz/checks/dates.rs"]
mod dates;
#[path = "../../fuzz/checks/records_csv.rs"]
mod records_csv;
#[path = "../../fuzz/checks/records_json.rs"]
mod records_json;

/// Seconds per target of a plain `cargo test`.
const DEFAULT_SECONDS: f64 = 2.0;
/// The mutation fuzzer's fixed seed (a run is repeatable up to its time budget).
const SEED: u64 = 0x5350_494e_4158_4953;
/// Largest input the mutator grows (bytes).
const MAX_INPUT_BYTES: usize = 16 * 1024;
/// Most entries kept in a target's pool of inputs to mutate.
const MAX_POOL: usize = 2_000;
/// AEM messages of the run read back by the independent parser.
const AEM_ROUND_TRIPS: usize = 12;
/// Agreement between a value on an AEM data line and the independent parser's (relative).
const AEM_VALUE_REL_TOL: f64 = 1e-12;

/// Tokens of the formats under test, inserted or substituted by the mutator.
const DICTIONARY: &[&[u8]] = &[
    b"date,alpha_deg,delta_deg,w_rpm",
    b",sun_aspect_deg,attitude_manoeuvre",
    b",a_m,e,i_deg,raan_deg,argp_deg,mean_anomaly_deg",
    b"1993-08-05",
    b"2100-12-31",
    b"1900-01-01",
    b"1899-12-31",
    b"2101-01-01",
    b"0000-01-01",
    b"+1993-08-07",
    b"1993-02-29",
    b"2000-02-29",
    b"T12:00:00",
    b"T24:00:00",
    b".123456789",
    b"Z",
    b"true",
    b"false",
    b"null",
    b"NaN",
    b"inf",
    b"-inf",
    b"1e308",
    b"-1e308",
    b"1e-320",
    b"-0",
    b"0.0",
    b"359.9999999",
    b"360",
    b"-90",
    b"90.0000001",
    b"1000",
    b"1000.0000001",
    b"7000000",
    b"0.99999",
    b"\"",
    b"\\u0000",
    b"\\\"",
    b"{",
    b"}",
    b"[",
    b"]",
    b":",
    b",",
    b"\n",
    b"\r\n",
    b"#",
    b" ",
    b"\t",
    b"\xef\xbb\xbf",
    b"\xff",
    b"\"date\":",
    b"\"w_rpm\":",
    b"\"elements\":",
    b"\"sun_aspect_deg\":",
    b"\"attitude_manoeuvre\":",
    b"\"a_m\":",
];

/// xorshift64*: a small, seeded generator (repeatable runs, no dependency).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

/// One to four random edits of `input`.
fn mutate(rng: &mut Rng, input: &mut Vec<u8>, pool: &[Vec<u8>]) {
    for _ in 0..=rng.below(4) {
        let len = input.len();
        let at = rng.below(len + 1);
        match rng.below(9) {
            0 if len > 0 => {
                let i = rng.below(len);
                input[i] ^= 1 << rng.below(8);
            }
            1 if len > 0 => {
                let i = rng.below(len);
                input[i] = rng.next() as u8;
            }
            2 => input.insert(at, rng.next() as u8),
            3 if len > 0 => {
                let end = (at + 1 + rng.below(16)).min(len);
                input.drain(at.min(len - 1)..end);
            }
            4 if len > 0 => {
                let start = rng.below(len);
                let end = (start + 1 + rng.below(32)).min(len);
                let chunk = input[start..end].to_vec();
                let at = rng.below(input.len() + 1);
                input.splice(at..at, chunk);
            }
            5 | 6 => {
                let token = DICTIONARY[rng.below(DICTIONARY.len())];
                input.splice(at..at, token.iter().copied());
            }
            7 if len > 0 => {
                let token = DICTIONARY[rng.below(DICTIONARY.len())];
                let end = (at + token.len()).min(len);
                input.splice(at.min(len)..end, token.iter().copied());
            }
            8 if !pool.is_empty() => {
                let other = &pool[rng.below(pool.len())];
                let from = rng.below(other.len() + 1);
                input.truncate(at);
                input.extend_from_slice(&other[from..]);
            }
            _ => input.truncate(at),
        }
    }
    input.truncate(MAX_INPUT_BYTES);
}

/// FNV-1a of an input, for the artifact's name.
fn fnv(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The files of a folder, sorted by name (none when it does not exist).
fn files_in(dir: &Path) -> Vec<Vec<u8>> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| std::fs::read(p).expect("readable corpus file"))
        .collect()
}

fn budget() -> Duration {
    let seconds = std::env::var("SPINAXIS_FUZZ_SECONDS")
        .ok()
        .map(|v| {
            v.parse::<f64>()
                .unwrap_or_else(|_| panic!("SPINAXIS_FUZZ_SECONDS={v:?} is not a number"))
        })
        .unwrap_or(DEFAULT_SECONDS);
    Duration::from_secs_f64(seconds)
}

/// Runs `check` on the regression inputs, the seeds, then mutations until the budget is
/// spent; on a failing input writes it out and panics naming it. Returns the number of
/// inputs run.
fn fuzz(target: &str, seeds: Vec<Vec<u8>>, mut check: impl FnMut(&[u8]) -> bool) -> u64 {
    assert!(TARGETS.contains(&target), "{target} is not in TARGETS");
    let mut run_one = |input: &[u8]| -> bool {
        let outcome = catch_unwind(AssertUnwindSafe(|| check(input)));
        let Ok(accepted) = outcome else {
            let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
                .join("fuzz-artifacts")
                .join(target);
            std::fs::create_dir_all(&dir).expect("artifact folder");
            let path = dir.join(format!("crash-{:016x}", fnv(input)));
            std::fs::write(&path, input).expect("artifact written");
            panic!(
                "fuzz target {target} failed on the input in {} ({} bytes: {:?}); copy it to \
                 fuzz/regressions/{target}/ as a regression test",
                path.display(),
                input.len(),
                String::from_utf8_lossy(&input[..input.len().min(200)])
            );
        };
        accepted
    };
    let mut runs = 0u64;
    for input in files_in(&repo().join("fuzz/regressions").join(target)) {
        run_one(&input);
        runs += 1;
    }
    let mut pool = seeds;
    pool.extend(files_in(&repo().join("fuzz/corpus").join(target)));
    pool.retain(|s| s.len() <= MAX_INPUT_BYTES);
    for input in &pool {
        run_one(input);
        runs += 1;
    }
    if pool.is_empty() {
        pool.push(Vec::new());
    }
    let mut rng = Rng(SEED ^ fnv(target.as_bytes()));
    let deadline = Instant::now() + budget();
    while Instant::now() < deadline {
        let mut input = pool[rng.below(pool.len())].clone();
        mutate(&mut rng, &mut input, &pool);
        let accepted = run_one(&input);
        runs += 1;
        // No coverage feedback here: inputs the parser accepted are kept more often, as
        // the closest stand-in for "reached new code".
        if rng.below(if accepted { 2 } else { 64 }) == 0 {
            if pool.len() < MAX_POOL {
                pool.push(input);
            } else {
                let i = rng.below(pool.len());
                pool[i] = input;
            }
        }
    }
    eprintln!(
        "fuzz {target}: {runs} inputs in {:.1} s",
        budget().as_secs_f64()
    );
    runs
}

fn bundled(name: &str) -> Vec<u8> {
    std::fs::read(repo().join("data").join(name)).expect("bundled data file")
}

/// The fuzz targets, each with its folder of regression inputs under `fuzz/regressions/`.
const TARGETS: [&str; 4] = ["records_csv", "records_json", "dates", "aem_writer"];

/// A regression input in a folder no target reads would never run: every folder under
/// `fuzz/regressions/` names a target.
#[test]
fn every_regression_folder_names_a_fuzz_target() {
    let dir = repo().join("fuzz/regressions");
    let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for entry in entries {
        let path = entry.expect("readable folder entry").path();
        if path.is_dir() {
            let name = path.file_name().unwrap_or_default().to_string_lossy();
            assert!(
                TARGETS.contains(&name.as_ref()),
                "{} names no fuzz target (one of {TARGETS:?}): its inputs would never run",
                path.display()
            );
        }
    }
}

#[test]
fn fuzz_records_csv() {
    let seeds = vec![
        bundled("scd1_records.csv"),
        bundled("scd2_records.csv"),
        b"date,alpha_deg,delta_deg,w_rpm\n1993-08-05,280.0,-80.0,35.0\n".to_vec(),
        b"date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg,attitude_manoeuvre,a_m,e,i_deg,raan_deg,argp_deg,mean_anomaly_deg\n\
          2002-02-01,267.8,56.8,33.5,89.9,true,7131000,0.0015,24.97,120.0,90.0,10.0\n"
            .to_vec(),
        b"# comment\ndate,w_rpm,alpha_deg,delta_deg\n1993-08-05,35,0,0\n".to_vec(),
    ];
    let n = fuzz("records_csv", seeds, records_csv::check);
    assert!(n > 0);
}

#[test]
fn fuzz_records_json() {
    let seeds = vec![
        br#"[{"date":"1993-08-05","alpha_deg":280.0,"delta_deg":-80.0,"w_rpm":35.0}]"#.to_vec(),
        br#"[{"date":"2002-02-01","alpha_deg":267.8,"delta_deg":56.8,"w_rpm":33.5,"sun_aspect_deg":89.9,"attitude_manoeuvre":true,
             "elements":{"a_m":7131000.0,"e":0.0015,"i_deg":24.97,"raan_deg":120.0,"argp_deg":90.0,"mean_anomaly_deg":10.0}},
            {"date":"2002-02-02","alpha_deg":267.7,"delta_deg":56.7,"w_rpm":33.5}]"#
            .to_vec(),
        b"[]".to_vec(),
    ];
    let n = fuzz("records_json", seeds, records_json::check);
    assert!(n > 0);
}

#[test]
fn fuzz_dates() {
    let seeds = [
        "1993-08-05",
        "2100-12-31",
        "1900-01-01",
        "2000-02-29",
        "1993-08-05T12:30:00",
        "1993-08-05T12:30:00.250",
        " 1993-08-05",
        "1993-8-6",
        "+1993-08-07",
        "-0001-01-01",
    ]
    .iter()
    .map(|s| s.as_bytes().to_vec())
    .collect();
    let n = fuzz("dates", seeds, dates::check);
    assert!(n > 0);
}

#[test]
fn fuzz_aem_writer_and_read_back_independently() {
    let mut rng = Rng(SEED);
    let seeds = (0..32)
        .map(|k| (0..64 + 32 * k).map(|_| rng.next() as u8).collect())
        .collect();
    let mut written: Vec<(String, usize)> = Vec::new();
    let n = fuzz("aem_writer", seeds, |data| {
        let Some((text, samples)) = aem_writer::check(data) else {
            return false;
        };
        if written.len() < AEM_ROUND_TRIPS && !samples.is_empty() {
            written.push((text, samples.len()));
        }
        true
    });
    assert!(n > 0);
    assert!(!written.is_empty(), "the run wrote no AEM to read back");
    let texts: Vec<&str> = written.iter().map(|(t, _)| t.as_str()).collect();
    let Some(parsed) = ccsds_ndm(&texts) else {
        return;
    };
    let parsed = parsed.unwrap_or_else(|e| panic!("ccsds-ndm rejected a fuzzed AEM: {e}"));
    assert_eq!(parsed.len(), written.len());
    for ((text, n_samples), json) in written.iter().zip(&parsed) {
        let states = json["states"].as_array().expect("states");
        assert_eq!(states.len(), *n_samples, "{text}");
        let lines: Vec<&str> = text
            .lines()
            .skip_while(|l| *l != "DATA_START")
            .skip(1)
            .take_while(|l| *l != "DATA_STOP")
            .filter(|l| !l.starts_with("COMMENT"))
            .collect();
        for (line, state) in lines.iter().zip(states) {
            let fields: Vec<&str> = line.split_whitespace().collect();
            let epoch = state[0].as_str().expect("epoch text");
            assert!(
                epoch.trim_end_matches('Z').starts_with(&fields[0][..19]),
                "{line} vs {state}"
            );
            for (k, f) in fields[1..].iter().enumerate() {
                let ours: f64 = f.parse().expect("a number");
                let theirs = state[k + 1].as_f64().expect("a number");
                assert!(
                    (ours - theirs).abs() <= AEM_VALUE_REL_TOL * ours.abs().max(1.0),
                    "{line} vs {state}"
                );
            }
        }
    }
    eprintln!(
        "aem_writer: {} messages read back by ccsds-ndm",
        written.len()
    );
}

/// The independent parser on `texts` (one process for all): `None` when it is not
/// installed (allowed only outside scripts/test, which sets SPINAXIS_REQUIRE_CCSDS_NDM=1).
fn ccsds_ndm(texts: &[&str]) -> Option<Result<Vec<serde_json::Value>, String>> {
    let python = std::env::var("SPINAXIS_PYTHON").unwrap_or_else(|_| "python3".into());
    let required = std::env::var("SPINAXIS_REQUIRE_CCSDS_NDM").is_ok_and(|v| v == "1");
    let dir = tempfile::tempdir().expect("tempdir");
    let paths: Vec<PathBuf> = texts
        .iter()
        .enumerate()
        .map(|(i, text)| {
            let path = dir.path().join(format!("fuzzed-{i:02}.aem"));
            std::fs::write(&path, text).expect("write");
            path
        })
        .collect();
    let script = repo().join("tests/jobs/aem_parse.py");
    let out = Command::new(&python).arg(script).args(&paths).output();
    let absent = |why: String| {
        assert!(!required, "SPINAXIS_REQUIRE_CCSDS_NDM=1 but {why}");
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "\n*** SKIPPED: the fuzzed AEMs were NOT read back by ccsds-ndm: {why} \
             (pip install ccsds-ndm==3.1.1, or run ./scripts/test)\n"
        );
    };
    match out {
        Err(e) => {
            absent(format!("{python} cannot run: {e}"));
            None
        }
        Ok(o) if o.status.code() == Some(3) => {
            absent(format!("ccsds-ndm is not installed for {python}"));
            None
        }
        Ok(o) if o.status.success() => Some(Ok(String::from_utf8_lossy(&o.stdout)
            .lines()
            .map(|l| serde_json::from_str(l).expect("parser JSON"))
            .collect())),
        Ok(o) => {
            let rejected = String::from_utf8_lossy(&o.stderr).into_owned();
            let which = paths
                .iter()
                .position(|p| rejected.contains(&p.display().to_string()))
                .map(|i| texts[i].to_owned())
                .unwrap_or_default();
            Some(Err(format!("{rejected}\n{which}")))
        }
    }
}
