//! `spinaxis nightly` on any data: one satellite of a store (`--satellite NAME`), and a
//! records CSV with the satellite's JSON (`--records`, `--satellite-file`) in a throw-away
//! database. `persistence` keeps the runs short; the model is not what is tested here.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::support::bin::spinaxis_command;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// `spinaxis nightly ARGS --products-dir DIR/products --nightly-model persistence`, run in
/// `dir` with no database or model from the environment.
fn nightly(dir: &Path, args: &[&str]) -> Output {
    spinaxis_command()
        .current_dir(dir)
        .arg("nightly")
        .args(args)
        .arg("--products-dir")
        .arg(dir.join("products"))
        .args(["--nightly-model", "persistence", "--quiet"])
        .env_remove("SPINAXIS_DB")
        .env_remove("SPINAXIS_NIGHTLY_MODEL")
        .env_remove("SPINAXIS_PRODUCTS_DIR")
        .output()
        .expect("spinaxis runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn succeeded(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", stderr(out));
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

/// The job of a run on 13 Mar 2002 of the bundled satellites: SCD1's records end on
/// 1 Sep 1993, so it is stale on that date (the job succeeds in part, exit 1) and
/// nothing is computed or written for it.
fn with_scd1_stale(out: &Output) -> serde_json::Value {
    assert_eq!(out.status.code(), Some(1), "{}", stderr(out));
    assert!(
        stderr(out).contains("satellites stale: SCD1: "),
        "{}",
        stderr(out)
    );
    let job: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert_eq!(outcome(&job, "SCD1")["status"], "stale", "{job}");
    job
}

/// The outcome of `name` in a job's summary.
fn outcome<'a>(job: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    job["summary"]["satellites"]
        .as_array()
        .expect("satellites")
        .iter()
        .find(|o| o["satellite"] == name)
        .unwrap_or_else(|| panic!("no outcome of {name}: {job}"))
}

/// Every file directly in `dir` whose name ends with `suffix`.
fn files_ending(dir: &Path, suffix: &str) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .expect("read dir")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.to_string_lossy().ends_with(suffix))
        .collect()
}

#[test]
fn nightly_on_a_records_file_runs_in_a_throw_away_database() {
    let dir = tempfile::tempdir().unwrap();
    let csv = repo("data/scd2_records.csv");
    let out = nightly(
        dir.path(),
        &["--records", csv.to_str().unwrap(), "--satellite", "SCD2"],
    );
    let printed = succeeded(&out);
    let job = &printed["job"];
    // The date defaults to the day after the file's last record (12 Mar 2002).
    assert_eq!(
        (job["status"].as_str(), job["for_date"].as_str()),
        (Some("succeeded"), Some("2002-03-13")),
        "{printed}"
    );
    assert_eq!(
        job["summary"]["satellites"].as_array().map(Vec::len),
        Some(1)
    );
    assert_eq!(outcome(job, "SCD2")["latest_record"], "2002-03-12");
    assert!(printed["alerts"].is_array(), "{printed}");
    let products = dir.path().join("products/SCD2");
    assert!(products.join("SCD2_2002-03-13.aem").is_file());
    assert!(products.join("latest.csv").is_file());
    // No database is left behind, neither the default one nor any other.
    assert!(files_ending(dir.path(), ".db").is_empty());
}

/// A night run on a records file into a products folder that holds a later night leaves
/// that night's `latest.*` in place (its own dated files are written), though the
/// throw-away database knows of no later night; and the date defaults to the day after
/// the file's latest record, wherever that row is in the file.
#[test]
fn a_records_night_before_one_in_its_products_folder_leaves_that_nights_latest_files() {
    let dir = tempfile::tempdir().unwrap();
    let full = repo("data/scd2_records.csv");
    let later = succeeded(&nightly(
        dir.path(),
        &["--records", full.to_str().unwrap(), "--satellite", "SCD2"],
    ));
    assert_eq!(later["job"]["for_date"], "2002-03-13", "{later}");
    let products = dir.path().join("products/SCD2");
    let latest_csv = std::fs::read_to_string(products.join("latest.csv")).unwrap();
    // The records up to 19 Feb, the 19 Feb row last but one (a day appended late
    // after it): the night is the 20th.
    let text = std::fs::read_to_string(&full).unwrap();
    let mut rows: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .collect();
    let header = rows.remove(0);
    rows.retain(|r| r < &"2002-02-20");
    let feb_19 = rows.pop().unwrap();
    let feb_18 = rows.pop().unwrap();
    let part = dir.path().join("part.csv");
    std::fs::write(
        &part,
        [vec![header], rows, vec![feb_19, feb_18]]
            .concat()
            .join("\n")
            + "\n",
    )
    .unwrap();
    let earlier = succeeded(&nightly(
        dir.path(),
        &["--records", part.to_str().unwrap(), "--satellite", "SCD2"],
    ));
    assert_eq!(earlier["job"]["for_date"], "2002-02-20", "{earlier}");
    assert!(products.join("SCD2_2002-02-20.csv").is_file());
    assert_eq!(
        std::fs::read_to_string(products.join("latest.csv")).unwrap(),
        latest_csv,
        "latest.csv is still the night of 13 Mar"
    );
}

#[test]
fn nightly_on_a_satellite_file_of_ones_own() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo("data/satellites.json")).unwrap();
    let all: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut sat = all["satellites"][1].clone();
    assert_eq!(sat["name"], "SCD2");
    sat["name"] = "MYSAT".into();
    let sat_file = dir.path().join("mysat.json");
    std::fs::write(&sat_file, sat.to_string()).unwrap();
    let csv = repo("data/scd2_records.csv");
    // The name comes from the satellite file; the date is given.
    let out = nightly(
        dir.path(),
        &[
            "--records",
            csv.to_str().unwrap(),
            "--satellite-file",
            sat_file.to_str().unwrap(),
            "--date",
            "2002-03-01",
        ],
    );
    let printed = succeeded(&out);
    let job = &printed["job"];
    assert_eq!(job["for_date"], "2002-03-01", "{printed}");
    assert_eq!(outcome(job, "MYSAT")["latest_record"], "2002-03-01");
    // The AEM names the satellite by the file's international designator.
    let aem =
        std::fs::read_to_string(dir.path().join("products/MYSAT/MYSAT_2002-03-01.aem")).unwrap();
    assert_eq!(sat["international_designator"], "1998-060A");
    assert!(aem.contains("\nOBJECT_ID = 1998-060A\n"), "{aem}");
    // A --satellite that differs from the file's name is refused, naming both.
    let out = nightly(
        dir.path(),
        &[
            "--records",
            csv.to_str().unwrap(),
            "--satellite-file",
            sat_file.to_str().unwrap(),
            "--satellite",
            "SCD2",
        ],
    );
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("MYSAT") && err.contains("mysat.json"), "{err}");
}

#[test]
fn nightly_on_a_bad_records_file_names_the_file_row_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bad.csv");
    std::fs::write(
        &csv,
        "date,alpha_deg,delta_deg,w_rpm\n\
         2002-02-01,281.72,62.74,34.57\n\
         2002-02-02,281.80,62.70,fast\n\
         2002-02-03,281.90,95.0,34.55\n",
    )
    .unwrap();
    let out = nightly(
        dir.path(),
        &["--records", csv.to_str().unwrap(), "--satellite", "SCD2"],
    );
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(out.stdout.is_empty());
    let err = stderr(&out);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    for needle in ["bad.csv", "row 2, field w_rpm", "row 3, field delta_deg"] {
        assert!(err.contains(needle), "{needle}: {err}");
    }
    assert!(!dir.path().join("products").exists());
    // --records needs the satellite, and excludes --db: usage errors.
    let out = nightly(dir.path(), &["--records", csv.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let out = nightly(
        dir.path(),
        &[
            "--records",
            csv.to_str().unwrap(),
            "--satellite",
            "SCD2",
            "--db",
            "x.db",
        ],
    );
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    // --force means nothing to a throw-away database nor to one satellite's run (always
    // made again): refused, not ignored.
    for more in [
        &["--records", csv.to_str().unwrap(), "--satellite", "SCD2"][..],
        &["--satellite", "SCD2"][..],
    ] {
        let out = nightly(dir.path(), &[more, &["--force"]].concat());
        assert_eq!(out.status.code(), Some(2), "{more:?}: {}", stderr(&out));
        assert!(stderr(&out).contains("--force"), "{}", stderr(&out));
    }
}

/// The modification time of a file.
fn modified(path: &Path) -> std::time::SystemTime {
    std::fs::metadata(path)
        .and_then(|m| m.modified())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn nightly_satellite_runs_only_that_one_and_leaves_the_other_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("ops.db");
    let db = db.to_str().unwrap();
    let date = "2002-03-13";
    // The whole job first: both satellites.
    let full = with_scd1_stale(&nightly(dir.path(), &["--db", db, "--date", date]));
    let scd1_before = outcome(&full, "SCD1").clone();
    let scd2_before = outcome(&full, "SCD2").clone();
    let scd2_aem = dir.path().join(format!("products/SCD2/SCD2_{date}.aem"));
    let scd2_written = modified(&scd2_aem);
    // stale: nothing is written for SCD1
    let scd1_products = dir.path().join("products/SCD1");
    assert!(!scd1_products.exists());
    std::thread::sleep(std::time::Duration::from_millis(1100));

    // SCD2 alone: it runs again (new runs, new products) in the same job row.
    let one = with_scd1_stale(&nightly(
        dir.path(),
        &["--db", db, "--date", date, "--satellite", "SCD2"],
    ));
    assert_eq!(one["id"], full["id"], "{one}");
    assert_eq!(one["status"], "succeeded", "{one}");
    assert_eq!(outcome(&one, "SCD1"), &scd1_before, "SCD1 untouched: {one}");
    assert_ne!(
        outcome(&one, "SCD2")["run_ids"],
        scd2_before["run_ids"],
        "SCD2 ran again: {one}"
    );
    assert!(!scd1_products.exists(), "SCD1 untouched");
    assert!(
        modified(&scd2_aem) > scd2_written,
        "SCD2's product rewritten"
    );

    // An unknown satellite: an error naming it and the stored ones; the job is as it was.
    let out = nightly(
        dir.path(),
        &["--db", db, "--date", date, "--satellite", "SCD9"],
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    let err = stderr(&out);
    assert!(err.contains("SCD9") && err.contains("SCD1, SCD2"), "{err}");
    let again = with_scd1_stale(&nightly(dir.path(), &["--db", db, "--date", date]));
    assert_eq!(
        (again["id"].clone(), again["attempts"].clone()),
        (one["id"].clone(), one["attempts"].clone()),
        "the unknown name touched no job"
    );
}

#[test]
fn a_one_satellite_job_leaves_the_date_to_the_full_job() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("fresh.db");
    let db = db.to_str().unwrap();
    let date = "2002-03-13";
    // SCD2 alone on a fresh database: SCD1 has not run for the date, so the job is not
    // done (exit 1, the error names SCD1) ...
    let out = nightly(
        dir.path(),
        &["--db", db, "--date", date, "--satellite", "SCD2"],
    );
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let job: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(outcome(&job, "SCD2")["status"], "succeeded", "{job}");
    assert!(
        job["error"]
            .as_str()
            .is_some_and(|e| e.contains("not run for this date yet: SCD1")),
        "{job}"
    );
    assert!(!dir.path().join("products/SCD1").exists());
    // ... and the job without a satellite (cron's) runs them all, without --force.
    let full = with_scd1_stale(&nightly(dir.path(), &["--db", db, "--date", date]));
    assert_eq!(full["status"], "succeeded", "{full}");
    assert!(!dir.path().join("products/SCD1").exists(), "SCD1 is stale");
}

#[test]
fn a_job_where_one_satellite_fails_says_it_succeeded_only_in_part() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("ops.db");
    let db = db.to_str().unwrap();
    // SCD2's records start in 2002: on this date SCD1 runs and SCD2 has nothing to start from.
    let out = nightly(dir.path(), &["--db", db, "--date", "1993-08-21"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let job: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(job["status"], "succeeded", "{job}");
    assert_eq!(outcome(&job, "SCD1")["status"], "succeeded", "{job}");
    assert_eq!(outcome(&job, "SCD2")["status"], "failed", "{job}");
    let err = stderr(&out);
    assert!(
        err.contains("for 1993-08-21: succeeded in part: 1 of 2 satellites failed: SCD2: "),
        "{err}"
    );
}

/// A night run while another process holds the database's write lock (a long import, a
/// backup, an operator's `sqlite3`) gives up after the busy timeout with nothing run, and
/// says so with exit status 75 (sysexits' `EX_TEMPFAIL`), which a cron script retries;
/// run again once the lock is gone, the night runs.
#[test]
fn a_night_beside_another_processs_write_lock_exits_75_and_runs_once_it_is_gone() {
    /// sysexits' `EX_TEMPFAIL`: try again later.
    const EX_TEMPFAIL: i32 = 75;
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("ops.db");
    let db_text = db.to_str().unwrap();
    with_scd1_stale(&nightly(
        dir.path(),
        &["--db", db_text, "--date", "2002-03-12"],
    ));
    let holder = crate::support::lock::LockHolder::take(&db);
    let busy = nightly(dir.path(), &["--db", db_text, "--date", "2002-03-13"]);
    let err = stderr(&busy);
    assert_eq!(busy.status.code(), Some(EX_TEMPFAIL), "{err}");
    assert!(
        err.contains("database busy") && err.contains("again"),
        "{err}"
    );
    holder.release();
    with_scd1_stale(&nightly(
        dir.path(),
        &["--db", db_text, "--date", "2002-03-13"],
    ));
}

/// A satellite or space-weather file without `--records` would be ignored by a night of
/// the database, which would then be recorded as run: refused as a bad argument.
#[test]
fn a_satellite_file_without_a_records_file_is_refused_as_a_bad_argument() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("ops.db");
    let out = nightly(
        dir.path(),
        &[
            "--db",
            db.to_str().unwrap(),
            "--satellite-file",
            repo("data/examples/mysat.json").to_str().unwrap(),
            "--date",
            "2002-03-12",
        ],
    );
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("--satellite-file goes with --records FILE.csv only"),
        "{}",
        stderr(&out)
    );
    assert!(!db.exists(), "nothing opened or created");
}
