//! Dates on the command line are read by the same strict parser as the API's: exactly
//! `YYYY-MM-DD` within 1900–2100, else a usage error naming the rule.

use crate::support::bin::spinaxis_command;

#[test]
fn nightly_predict_and_evaluate_dates_are_read_strictly() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("never.db");
    for (bad, words) in [
        (" 1993-08-05", "YYYY-MM-DD"),
        ("1993-8-6", "YYYY-MM-DD"),
        ("1993-08-05T00:00:00", "YYYY-MM-DD"),
        ("+1993-08-07", "YYYY-MM-DD"),
        ("-0001-01-01", "YYYY-MM-DD"),
        ("0000-01-01", "outside the years 1900–2100"),
        ("3000-01-01", "outside the years 1900–2100"),
        ("1993-02-30", "not a calendar day"),
    ] {
        let out = spinaxis_command()
            .arg("nightly")
            .arg(format!("--date={bad}"))
            .arg("--db")
            .arg(&db)
            .env_remove("SPINAXIS_DB")
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "nightly --date={bad:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(words), "nightly --date={bad:?}: {stderr}");
        assert!(!db.exists(), "a refused date touches no database");
        for flag in ["--from", "--to"] {
            let out = spinaxis_command()
                .args(["predict", "--satellite", "SCD1", "--mode", "daily-update"])
                .arg(format!("{flag}={bad}"))
                .output()
                .unwrap();
            assert_eq!(out.status.code(), Some(2), "predict {flag}={bad:?}");
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(stderr.contains(words), "predict {flag}={bad:?}: {stderr}");
            let (from, to) = if flag == "--from" {
                (bad, "1993-08-20")
            } else {
                ("1993-08-05", bad)
            };
            let out = spinaxis_command()
                .args(["evaluate", "--satellite", "SCD1", "--mode", "daily-update"])
                .arg(format!("--from={from}"))
                .arg(format!("--to={to}"))
                .output()
                .unwrap();
            assert_eq!(out.status.code(), Some(2), "evaluate {flag}={bad:?}");
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(stderr.contains(words), "evaluate {flag}={bad:?}: {stderr}");
        }
    }
}
