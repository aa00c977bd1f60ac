//! `spinaxis satellites create|update|list` on a database: a satellite from its JSON file
//! by the API's rules (every bad field named and nothing written, a name or NORAD id held
//! by another refused), listed back in the JSON the create reads.

use crate::support::bin::{spinaxis, stdout};
use crate::support::server::temp_db;

/// The bundled SCD1 in the satellite's JSON, renamed and without SCD1's identity.
fn satellite_json(name: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/satellites.json"),
    )
    .expect("satellites.json");
    let all: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let mut sat = all["satellites"][0].clone();
    assert_eq!(sat["name"], "SCD1");
    sat["name"] = name.into();
    sat["norad_id"] = serde_json::Value::Null;
    sat["international_designator"] = serde_json::Value::Null;
    sat
}

fn run(args: &[&str]) -> (bool, String, String) {
    let out = spinaxis(args);
    (
        out.status.success(),
        stdout(&out),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_satellite_is_created_updated_and_listed_from_its_json_without_a_server() {
    let (dir, db) = temp_db();
    let db_arg = db.to_str().unwrap();
    // a database as `spinaxis nightly` creates it (no server), without the bundled data
    // (with no satellite yet, its night has nothing to run)
    run(&[
        "nightly",
        "--db",
        db_arg,
        "--no-bundled",
        "--date",
        "2026-12-01",
    ]);
    assert!(db.exists());
    let file = dir.path().join("opsat.json");
    let mut sat = satellite_json("OPSAT-3");
    sat["norad_id"] = 99901.into();
    std::fs::write(&file, sat.to_string()).unwrap();
    let (ok, out, err) = run(&[
        "satellites",
        "create",
        file.to_str().unwrap(),
        "--db",
        db_arg,
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("satellite OPSAT-3 created"), "{out}");
    // listed back: the same JSON the create read
    let (ok, out, err) = run(&["satellites", "list", "--format", "json", "--db", db_arg]);
    assert!(ok, "{err}");
    let listed: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(listed.as_array().unwrap().len(), 1, "{listed}");
    assert_eq!(listed[0]["name"], "OPSAT-3");
    assert_eq!(listed[0]["norad_id"], 99901);
    assert_eq!(listed[0]["sun_aspect_min_deg"], sat["sun_aspect_min_deg"]);
    // created again: refused, naming the satellite; nothing changes
    let (ok, _, err) = run(&[
        "satellites",
        "create",
        file.to_str().unwrap(),
        "--db",
        db_arg,
    ]);
    assert!(!ok);
    assert!(err.contains("OPSAT-3"), "{err}");
    // a bad field: named, nothing written
    let mut bad = satellite_json("OPSAT-4");
    bad["sun_aspect_max_deg"] = 400.0.into();
    let bad_file = dir.path().join("bad.json");
    std::fs::write(&bad_file, bad.to_string()).unwrap();
    let (ok, _, err) = run(&[
        "satellites",
        "create",
        bad_file.to_str().unwrap(),
        "--db",
        db_arg,
    ]);
    assert!(!ok);
    assert!(
        err.contains("bad.json") && err.contains("sun_aspect_max_deg"),
        "{err}"
    );
    // updated: taken out of service, shown in the table
    sat["active"] = false.into();
    std::fs::write(&file, sat.to_string()).unwrap();
    let (ok, out, err) = run(&[
        "satellites",
        "update",
        file.to_str().unwrap(),
        "--db",
        db_arg,
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("satellite OPSAT-3 updated"), "{out}");
    let (ok, out, err) = run(&["satellites", "list", "--db", db_arg]);
    assert!(ok, "{err}");
    let line = out.lines().find(|l| l.starts_with("OPSAT-3")).unwrap();
    assert!(
        line.contains("99901") && line.ends_with("inactive"),
        "{out}"
    );
    assert!(!out.contains("OPSAT-4"), "{out}");
    // a missing database is an error, not a new file
    let missing = dir.path().join("none.db");
    let (ok, _, _) = run(&["satellites", "list", "--db", missing.to_str().unwrap()]);
    assert!(!ok);
    assert!(!missing.exists());
}
