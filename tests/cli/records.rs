//! `spinaxis records import|list` on a database: a satellite's daily records from a CSV or
//! a JSON file, by the API's rules (every bad row and field named and nothing written, a
//! stored date refused unless replaced, no date after tomorrow), and listed back in a
//! form the import reads unchanged.

use std::path::{Path, PathBuf};

use crate::support::bin::{spinaxis, stdout};
use crate::support::server::temp_db;

/// SCD1's bundled records end on 1993-09-01; these continue its drift (about 1° a day in
/// α at δ ≈ 78°, W falling 0.06 rpm a day).
const SCD1_SEPTEMBER_CSV: &str = "date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg\n\
    1993-09-02,276.38,77.56,85.25,83.2\n\
    1993-09-03,275.40,77.45,85.19,\n\
    1993-09-04,274.42,77.34,85.13,\n";

const SCD1_SEPTEMBER_JSON: &str = r#"[
  {"date": "1993-09-05", "alpha_deg": 273.44, "delta_deg": 77.23, "w_rpm": 85.07},
  {"date": "1993-09-06", "alpha_deg": 272.46, "delta_deg": 77.12, "w_rpm": 85.01,
   "sun_aspect_deg": 82.9}
]"#;

/// SCD1's bundled records.
const SCD1_BUNDLED_RECORDS: usize = 40;

/// A database as the server creates it: migrated, with the bundled data loaded; when
/// `copy` is given, also a satellite of that name with SCD1's parameters and no records.
pub(crate) fn database(path: &Path, copy: Option<&str>) {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let store =
            spinaxis::api::open_store(&spinaxis::config::Settings::for_db(path.to_path_buf()))
                .await
                .expect("open store");
        if let Some(name) = copy {
            let mut sat = store.get_satellite("SCD1").await.unwrap();
            sat.name = name.into();
            sat.norad_id = None;
            sat.international_designator = None;
            store.create_satellite(&sat).await.unwrap();
        }
        store.close().await;
    });
}

fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let path = dir.join(file);
    std::fs::write(&path, text).expect("write");
    path
}

/// Runs `spinaxis records …`, asserts success and returns stdout.
fn ok(args: &[&str]) -> String {
    let out = spinaxis(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout(&out)
}

/// Runs `spinaxis records …`, asserts a failure of exit status 1 with one line on stderr
/// and nothing on stdout, and returns the line.
fn fails(args: &[&str]) -> String {
    let out = spinaxis(args);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{args:?} must fail with status 1"
    );
    assert!(out.stdout.is_empty(), "{args:?}: nothing on stdout");
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err:?}");
    err
}

/// The arguments of `spinaxis records import FILE --satellite S --db DB …`.
fn import_args<'a>(
    db: &'a str,
    satellite: &'a str,
    file: &'a Path,
    more: &[&'a str],
) -> Vec<&'a str> {
    let mut args = vec![
        "records",
        "import",
        file.to_str().unwrap(),
        "--satellite",
        satellite,
        "--db",
        db,
    ];
    args.extend_from_slice(more);
    args
}

fn import(db: &str, satellite: &str, file: &Path, more: &[&str]) -> std::process::Output {
    spinaxis(&import_args(db, satellite, file, more))
}

fn list(db: &str, satellite: &str, more: &[&str]) -> String {
    let mut args = vec!["records", "list", "--satellite", satellite, "--db", db];
    args.extend_from_slice(more);
    ok(&args)
}

/// The data rows of a listed CSV (the header not counted).
fn listed_rows(db: &str, satellite: &str) -> usize {
    list(db, satellite, &[]).lines().count() - 1
}

#[test]
fn records_import_from_csv_and_json_files() {
    let (dir, db) = temp_db();
    database(&db, None);
    let db = db.to_str().unwrap();
    let csv = write(dir.path(), "scd1-sep.csv", SCD1_SEPTEMBER_CSV);
    let out = import(db, "SCD1", &csv, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let said = stdout(&out);
    for needle in [
        "SCD1: 3 record(s) (1993-09-02 – 1993-09-04)",
        "scd1-sep.csv (csv)",
        "3 inserted, 0 replaced",
        &format!("{} record(s) stored", SCD1_BUNDLED_RECORDS + 3),
    ] {
        assert!(said.contains(needle), "{needle}: {said}");
    }
    // A JSON array, whatever the file's name.
    let json = write(dir.path(), "scd1-sep.txt", SCD1_SEPTEMBER_JSON);
    let said = stdout(&import(db, "SCD1", &json, &[]));
    assert!(
        said.contains("(json)") && said.contains("2 inserted, 0 replaced"),
        "{said}"
    );
    let listed: serde_json::Value = serde_json::from_str(&list(
        db,
        "SCD1",
        &[
            "--from",
            "1993-09-02",
            "--to",
            "1993-09-06",
            "--format",
            "json",
        ],
    ))
    .unwrap();
    let listed = listed.as_array().unwrap();
    assert_eq!(listed.len(), 5);
    assert_eq!(listed[0]["date"], "1993-09-02");
    assert_eq!(listed[0]["sun_aspect_deg"], 83.2);
    assert_eq!(listed[4]["w_rpm"], 85.01);
}

#[test]
fn a_records_file_with_bad_rows_names_each_and_writes_nothing() {
    let (dir, db) = temp_db();
    database(&db, None);
    let db = db.to_str().unwrap();
    let bad = write(
        dir.path(),
        "bad.csv",
        "date,alpha_deg,delta_deg,w_rpm\n\
         1993-09-02,276.38,77.56,85.25\n\
         1993-09-03,275.40,77.45,fast\n\
         1993-09-04,274.42,95.0,85.13\n",
    );
    let err = fails(&import_args(db, "SCD1", &bad, &[]));
    for needle in [
        "bad.csv",
        "2 invalid value(s) in 2 row(s)",
        "nothing was written",
        "row 2, field w_rpm",
        "row 3, field delta_deg",
    ] {
        assert!(err.contains(needle), "{needle}: {err}");
    }
    let json = write(
        dir.path(),
        "bad.json",
        r#"[{"date": "1993-09-02", "alpha_deg": 276.38, "delta_deg": 77.56, "w_rpm": 85.25},
            {"date": "1993-09-03", "alpha_deg": 360.5, "delta_deg": 77.45, "w_rpm": 85.19}]"#,
    );
    let err = fails(&import_args(db, "SCD1", &json, &[]));
    assert!(
        err.contains("bad.json") && err.contains("row 2, field alpha_deg"),
        "{err}"
    );
    assert_eq!(listed_rows(db, "SCD1"), SCD1_BUNDLED_RECORDS);
}

/// Rows of a refused file the error line names one by one; the rest are counted
/// (`spinaxis::input::MAX_ERROR_DETAILS`, the API's limit too).
const LISTED_ROWS: usize = 100;

#[test]
fn a_file_refused_in_every_row_names_the_first_rows_and_counts_the_rest() {
    let (dir, db) = temp_db();
    database(&db, None);
    let db = db.to_str().unwrap();
    // 150 days of 1994 with a spin rate no satellite has (negative).
    let mut csv = String::from("date,alpha_deg,delta_deg,w_rpm\n");
    let first = chrono::NaiveDate::from_ymd_opt(1994, 1, 1).unwrap();
    for day in first.iter_days().take(150) {
        csv.push_str(&format!("{day},276.38,77.56,-85.25\n"));
    }
    let file = write(dir.path(), "negative.csv", &csv);
    let err = fails(&import_args(db, "SCD1", &file, &[]));
    assert!(
        err.contains("150 invalid value(s) in 150 row(s), nothing was written"),
        "{err}"
    );
    assert!(
        err.contains(&format!("row {LISTED_ROWS}, field w_rpm")),
        "{err}"
    );
    assert!(
        !err.contains(&format!("row {}, ", LISTED_ROWS + 1)),
        "{err}"
    );
    assert!(
        err.contains(&format!("… and {} more", 150 - LISTED_ROWS)),
        "{err}"
    );
    // each row once, one count of the rest
    assert_eq!(err.matches("row 1, field w_rpm").count(), 1, "{err}");
    assert_eq!(err.matches(" more").count(), 1, "{err}");
    assert_eq!(listed_rows(db, "SCD1"), SCD1_BUNDLED_RECORDS);
}

#[test]
fn a_stored_date_is_refused_unless_the_records_replace_it() {
    let (dir, db) = temp_db();
    database(&db, None);
    let db = db.to_str().unwrap();
    // 1993-09-01 is bundled; 1993-09-02 is new.
    let file = write(
        dir.path(),
        "again.csv",
        "date,alpha_deg,delta_deg,w_rpm\n\
         1993-09-02,276.38,77.56,85.25\n\
         1993-09-01,277.40,77.66,85.30\n",
    );
    let args = [
        "records",
        "import",
        file.to_str().unwrap(),
        "--satellite",
        "SCD1",
        "--db",
        db,
    ];
    let err = fails(&args);
    for needle in [
        "again.csv",
        "1 record(s) already stored: 1993-09-01 (row 2)",
        "nothing was written",
        "--on-conflict replace",
    ] {
        assert!(err.contains(needle), "{needle}: {err}");
    }
    assert_eq!(listed_rows(db, "SCD1"), SCD1_BUNDLED_RECORDS);
    let said = ok(&[&args[..], &["--on-conflict", "replace"]].concat());
    assert!(said.contains("1 inserted, 1 replaced"), "{said}");
    let day: serde_json::Value = serde_json::from_str(&list(
        db,
        "SCD1",
        &[
            "--from",
            "1993-09-01",
            "--to",
            "1993-09-01",
            "--format",
            "json",
        ],
    ))
    .unwrap();
    assert_eq!(day[0]["alpha_deg"], 277.40);
}

#[test]
fn records_of_an_unknown_satellite_or_a_missing_database_are_refused() {
    let (dir, db) = temp_db();
    database(&db, None);
    let csv = write(dir.path(), "scd1-sep.csv", SCD1_SEPTEMBER_CSV);
    let csv = csv.to_str().unwrap();
    let db_arg = db.to_str().unwrap();
    let err = fails(&[
        "records",
        "import",
        csv,
        "--satellite",
        "SCD9",
        "--db",
        db_arg,
    ]);
    assert!(err.contains("SCD9") && err.contains("not found"), "{err}");
    let err = fails(&["records", "list", "--satellite", "SCD9", "--db", db_arg]);
    assert!(err.contains("SCD9"), "{err}");
    let missing = db.with_file_name("typo.db");
    let missing_arg = missing.to_str().unwrap();
    for args in [
        vec![
            "records",
            "import",
            csv,
            "--satellite",
            "SCD1",
            "--db",
            missing_arg,
        ],
        vec![
            "records",
            "list",
            "--satellite",
            "SCD1",
            "--db",
            missing_arg,
        ],
    ] {
        let err = fails(&args);
        assert!(
            err.contains("no database at") && err.contains("typo.db"),
            "{err}"
        );
    }
    assert!(!missing.exists(), "a missing database is not created");
}

#[test]
fn a_records_file_dated_after_tomorrow_is_refused() {
    let (dir, db) = temp_db();
    database(&db, None);
    let db = db.to_str().unwrap();
    let after_tomorrow = chrono::Utc::now().date_naive() + chrono::Days::new(2);
    let file = write(
        dir.path(),
        "future.csv",
        &format!(
            "date,alpha_deg,delta_deg,w_rpm\n\
             1993-09-02,276.38,77.56,85.25\n\
             {after_tomorrow},275.40,77.45,85.19\n"
        ),
    );
    let err = fails(&import_args(db, "SCD1", &file, &[]));
    assert!(
        err.contains("future.csv") && err.contains("row 2, field date") && err.contains("tomorrow"),
        "{err}"
    );
    assert_eq!(listed_rows(db, "SCD1"), SCD1_BUNDLED_RECORDS);
}

#[test]
fn listed_records_import_back_unchanged() {
    let (dir, db) = temp_db();
    database(&db, Some("COPY"));
    let db = db.to_str().unwrap();
    // A record with orbital elements and a manoeuvre mark beside the bundled ones.
    let full = write(
        dir.path(),
        "full.csv",
        "date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg,a_m,e,i_deg,raan_deg,argp_deg,mean_anomaly_deg,attitude_manoeuvre\n\
         1993-09-02,276.38,77.56,85.25,83.2,7133368.57,0.00178,24.994,209.015,339.798,12.5,true\n",
    );
    ok(&[
        "records",
        "import",
        full.to_str().unwrap(),
        "--satellite",
        "SCD1",
        "--db",
        db,
    ]);
    for format in ["csv", "json"] {
        let listed = list(db, "SCD1", &["--format", format]);
        let file = write(dir.path(), &format!("scd1.{format}"), &listed);
        let said = ok(&[
            "records",
            "import",
            file.to_str().unwrap(),
            "--satellite",
            "COPY",
            "--db",
            db,
            "--on-conflict",
            "replace",
        ]);
        assert!(
            said.contains(&format!("{} record(s) stored", SCD1_BUNDLED_RECORDS + 1)),
            "{said}"
        );
        assert_eq!(list(db, "COPY", &["--format", format]), listed, "{format}");
    }
    let csv = list(db, "COPY", &[]);
    assert!(
        csv.lines().last().unwrap()
            == "1993-09-02,276.38,77.56,85.25,83.2,7133368.57,0.00178,24.994,209.015,339.798,12.5,true",
        "{csv}"
    );
}

#[test]
fn a_records_file_in_radians_is_stored_with_a_warning_line_for_its_date() {
    let (dir, db) = temp_db();
    database(&db, None);
    let db = db.to_str().unwrap();
    // 1993-09-02's α and δ in radians, after the bundled 1993-09-01.
    let file = write(
        dir.path(),
        "radians.csv",
        &format!(
            "date,alpha_deg,delta_deg,w_rpm\n1993-09-02,{},{},85.25\n",
            276.38_f64.to_radians(),
            77.56_f64.to_radians()
        ),
    );
    let said = ok(&[
        "records",
        "import",
        file.to_str().unwrap(),
        "--satellite",
        "SCD1",
        "--db",
        db,
    ]);
    assert!(said.contains("1 inserted"), "kept: {said}");
    let warnings: Vec<&str> = said
        .lines()
        .filter(|l| l.starts_with("warning: "))
        .collect();
    assert_eq!(warnings.len(), 1, "{said}");
    for needle in [
        "warning: 1993-09-02: from 1993-09-01 to 1993-09-02 the spin axis changed by",
        "not marked as following an attitude manoeuvre",
        "radians",
    ] {
        assert!(warnings[0].contains(needle), "{needle}: {said}");
    }
    // The drift continued: no warning.
    let plain = write(dir.path(), "scd1-sep.csv", SCD1_SEPTEMBER_CSV);
    let said = ok(&[
        "records",
        "import",
        plain.to_str().unwrap(),
        "--satellite",
        "SCD1",
        "--db",
        db,
        "--on-conflict",
        "replace",
    ]);
    assert!(!said.contains("warning"), "{said}");
}

/// A listing cut short by its reader (`spinaxis records list … | head -0`) ends quietly
/// with success, as Unix tools do: no panic, no backtrace, no error line.
#[test]
fn a_listing_whose_reader_went_away_ends_quietly() {
    let (_dir, db) = temp_db();
    database(&db, None);
    let db = db.to_str().unwrap();
    ends_quietly_into_a_closed_pipe(&["records", "list", "--satellite", "SCD1", "--db", db]);
}

/// Runs `spinaxis args` with its standard output a pipe whose reader is gone, and
/// asserts that it ends with success and prints nothing on stderr.
fn ends_quietly_into_a_closed_pipe(args: &[&str]) {
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let out = crate::support::bin::spinaxis_command()
        .args(args)
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .output()
        .expect("spinaxis runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{args:?}: {:?}: {err}", out.status);
    assert!(err.is_empty(), "{args:?}: {err}");
}

/// So does a prediction's CSV (`spinaxis predict … | head -0`).
#[test]
fn a_prediction_whose_reader_went_away_ends_quietly() {
    ends_quietly_into_a_closed_pipe(&[
        "predict",
        "--satellite",
        "SCD2",
        "--mode",
        "daily-update",
        "--model",
        "persistence",
        "--format",
        "csv",
    ]);
}

/// An import while another process holds the database's write lock (the server's long
/// write, a backup, an operator's `sqlite3 BEGIN IMMEDIATE`) waits the busy timeout, then
/// gives up with nothing written: one line that says who holds the lock and what to do,
/// and exit status 75 (sysexits' `EX_TEMPFAIL`), which a scheduled script retries.
#[test]
fn an_import_beside_another_processs_write_lock_gives_up_with_status_75_and_says_why() {
    /// sysexits' `EX_TEMPFAIL`: try again later.
    const EX_TEMPFAIL: i32 = 75;
    let (dir, db) = temp_db();
    database(&db, None);
    let csv = write(dir.path(), "sept.csv", SCD1_SEPTEMBER_CSV);
    let holder = crate::support::lock::LockHolder::take(&db);
    let out = import(db.to_str().unwrap(), "SCD1", &csv, &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(EX_TEMPFAIL), "{err}");
    assert!(out.stdout.is_empty());
    assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
    assert!(
        err.contains("database busy") && err.contains("another process") && err.contains("again"),
        "{err}"
    );
    holder.release();
    assert_eq!(
        listed_rows(db.to_str().unwrap(), "SCD1"),
        SCD1_BUNDLED_RECORDS
    );
    ok(&import_args(db.to_str().unwrap(), "SCD1", &csv, &[]));
    assert_eq!(
        listed_rows(db.to_str().unwrap(), "SCD1"),
        SCD1_BUNDLED_RECORDS + 3
    );
}
