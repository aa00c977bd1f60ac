//! `predict`, `evaluate` and `simulate` on data other than the bundled: a spinaxis
//! database (`--db`), a records CSV in the API's import layout (`--records`) and a
//! satellite in the API's JSON (`--satellite-file`). Errors name the file, row and field.

use std::path::{Path, PathBuf};

use crate::support::bin::{json, spinaxis};
use crate::support::server::temp_db;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// The bundled SCD1 in the API's satellite JSON, renamed.
fn satellite_json(name: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(repo("data/satellites.json")).expect("satellites.json");
    let all: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let mut sat = all["satellites"][0].clone();
    assert_eq!(sat["name"], "SCD1");
    sat["name"] = name.into();
    sat
}

fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let path = dir.join(file);
    std::fs::write(&path, text).expect("write");
    path
}

/// A database as the server creates it: migrated, with the bundled data loaded.
fn bundled_database(path: &Path) {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let store =
            spinaxis::api::open_store(&spinaxis::config::Settings::for_db(path.to_path_buf()))
                .await
                .expect("open store");
        store.close().await;
    });
}

fn failure(args: &[&str]) -> String {
    let out = spinaxis(args);
    assert!(!out.status.success(), "{args:?} must fail");
    assert!(out.stdout.is_empty(), "{args:?}: nothing on stdout");
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err:?}");
    err
}

const PREDICT: &[&str] = &[
    "predict",
    "--satellite",
    "SCD1",
    "--mode",
    "daily-update",
    "--format",
    "json",
];

fn with(base: &[&str], more: &[&str]) -> Vec<String> {
    base.iter().chain(more).map(|s| s.to_string()).collect()
}

fn failure_of(args: &[String]) -> String {
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    failure(&refs)
}

fn json_of(args: &[String]) -> serde_json::Value {
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    json(&refs)
}

#[test]
fn predict_on_the_bundled_records_csv_is_the_bundled_run() {
    let bundled = json(PREDICT);
    let csv = repo("data/scd1_records.csv");
    let from_file = json_of(&with(PREDICT, &["--records", csv.to_str().unwrap()]));
    assert_eq!(from_file, bundled);
}

#[test]
fn predict_and_evaluate_on_a_database_match_the_bundled_data() {
    let (_dir, db) = temp_db();
    bundled_database(&db);
    let db_arg = db.to_str().unwrap();
    assert_eq!(
        json_of(&with(PREDICT, &["--db", db_arg])),
        json(PREDICT),
        "the database holds the bundled records and space weather"
    );
    let evaluate = [
        "evaluate",
        "--satellite",
        "SCD2",
        "--model",
        "seed001",
        "--mode",
        "daily-update",
        "--from",
        "2002-02-12",
        "--to",
        "2002-02-20",
        "--format",
        "json",
    ];
    let from_db = json_of(&with(&evaluate, &["--db", db_arg]));
    assert_eq!(from_db, json(&evaluate));
    assert_eq!(from_db["models"]["seed001"]["by_lead_day"][0]["n"], 8);
    // Read-only: an unknown satellite is an error naming the database, and nothing is
    // created for a missing file.
    let err = failure(&[
        "predict",
        "--satellite",
        "NOPE",
        "--mode",
        "daily-update",
        "--db",
        db_arg,
    ]);
    assert!(err.contains(db_arg) && err.contains("NOPE"), "{err}");
    let missing = db.with_file_name("missing.db");
    let err = failure_of(&with(PREDICT, &["--db", missing.to_str().unwrap()]));
    assert!(err.contains("missing.db"), "{err}");
    assert!(!missing.exists(), "a read-only open creates nothing");
}

#[test]
fn a_satellite_of_ones_own_from_files() {
    let dir = tempfile::tempdir().unwrap();
    let sat = write(
        dir.path(),
        "mysat.json",
        &satellite_json("MYSAT").to_string(),
    );
    let records = write(
        dir.path(),
        "mysat.csv",
        "date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg\n\
         1993-08-01,285.46,-80.80,34.49,70.5\n\
         1993-08-02,285.71,-80.60,34.46,\n\
         1993-08-03,285.98,-80.40,34.43,\n\
         1993-08-04,286.20,-80.21,34.40,\n",
    );
    let (sat, records) = (sat.to_str().unwrap(), records.to_str().unwrap());
    let run = json(&[
        "predict",
        "--satellite",
        "MYSAT",
        "--mode",
        "daily-update",
        "--records",
        records,
        "--satellite-file",
        sat,
        "--horizon-days",
        "2",
        "--format",
        "json",
    ]);
    assert_eq!(run["satellite"], "MYSAT");
    assert_eq!(run["rows"].as_array().unwrap().len(), 3 + 2);
    let report = json(&[
        "evaluate",
        "--satellite",
        "MYSAT",
        "--model",
        "trend",
        "--mode",
        "daily-update",
        "--from",
        "1993-08-01",
        "--to",
        "1993-08-04",
        "--records",
        records,
        "--satellite-file",
        sat,
        "--format",
        "json",
    ]);
    assert_eq!(report["satellite"], "MYSAT");
    assert_eq!(report["models"]["persistence"]["by_lead_day"][0]["n"], 3);
    let sim = json(&[
        "simulate",
        "--satellite",
        "MYSAT",
        "--satellite-file",
        sat,
        "--alpha-deg",
        "280",
        "--delta-deg",
        "-80",
        "--spin-rate-rpm",
        "34",
        "--duration-s",
        "600",
        "--format",
        "json",
    ]);
    assert_eq!(sim["inputs"]["satellite"], "MYSAT");
    // --satellite must be the file's satellite.
    let err = failure(&[
        "predict",
        "--satellite",
        "OTHER",
        "--mode",
        "daily-update",
        "--records",
        records,
        "--satellite-file",
        sat,
    ]);
    assert!(err.contains("OTHER") && err.contains("mysat.json"), "{err}");
}

#[test]
fn bad_files_are_named_with_their_row_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let csv = write(
        dir.path(),
        "bad.csv",
        "date,alpha_deg,delta_deg,w_rpm\n\
         1993-08-01,285.46,-80.80,34.49\n\
         1993-08-02,285.71,-80.60,fast\n\
         1993-08-03,285.98,-95.0,34.43\n",
    );
    let err = failure_of(&with(PREDICT, &["--records", csv.to_str().unwrap()]));
    for needle in ["bad.csv", "row 2, field w_rpm", "row 3, field delta_deg"] {
        assert!(err.contains(needle), "{needle}: {err}");
    }
    let header = write(dir.path(), "header.csv", "date,alpha_deg,w_rpm\n");
    let err = failure_of(&with(PREDICT, &["--records", header.to_str().unwrap()]));
    assert!(
        err.contains("header.csv") && err.contains("field delta_deg"),
        "{err}"
    );
    let mut sat = satellite_json("SCD1");
    sat["inertia_kg_m2"][1] = (-1.0).into();
    let sat = write(dir.path(), "sat.json", &sat.to_string());
    let err = failure_of(&with(PREDICT, &["--satellite-file", sat.to_str().unwrap()]));
    assert!(
        err.contains("sat.json") && err.contains("field inertia_kg_m2[1]"),
        "{err}"
    );
    let mut sat = satellite_json("SCD1");
    sat["international_designator"] = "93009B".into();
    let sat = write(dir.path(), "designator.json", &sat.to_string());
    let err = failure_of(&with(PREDICT, &["--satellite-file", sat.to_str().unwrap()]));
    assert!(
        err.contains("designator.json") && err.contains("field international_designator"),
        "{err}"
    );
    let typo = write(dir.path(), "typo.json", r#"{"name": "SCD1", "inertia": 1}"#);
    let err = failure_of(&with(
        PREDICT,
        &["--satellite-file", typo.to_str().unwrap()],
    ));
    assert!(
        err.contains("typo.json") && err.contains("inertia"),
        "{err}"
    );
    let err = failure_of(&with(PREDICT, &["--records", "/nonexistent/records.csv"]));
    assert!(err.contains("/nonexistent/records.csv"), "{err}");
    // the cause is said once, not once by the message and again as its source
    let cause = "No such file or directory";
    assert_eq!(err.matches(cause).count(), 1, "{err}");
    // --db excludes the files.
    let err = failure_of(&with(PREDICT, &["--db", "x.db", "--records", "y.csv"]));
    assert!(err.contains("--db") || err.contains("--records"), "{err}");
}
