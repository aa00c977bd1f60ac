//! `spinaxis nightly` as cron runs it: the real binary on a temporary database.

use crate::support::bin::spinaxis_command;

fn nightly(dir: &std::path::Path, date: &str) -> std::process::Output {
    spinaxis_command()
        .args(["nightly", "--date", date, "--db"])
        .arg(dir.join("cli.db"))
        .arg("--products-dir")
        .arg(dir.join("products"))
        .env_remove("SPINAXIS_DB")
        .output()
        .unwrap()
}

#[test]
fn nightly_cli_runs_the_job_and_reports_failures_by_exit_status() {
    let dir = tempfile::tempdir().unwrap();
    // 13 Mar 2002: SCD2's latest record is of 12 Mar, SCD1's of 1 Sep 1993 (its bundled
    // records end there), so SCD1 is stale: the job succeeds in part, the exit status is
    // 1 with a one-line error naming SCD1, and the job is JSON on stdout; nothing is
    // written for SCD1
    let out = nightly(dir.path(), "2002-03-13");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("succeeded in part")
            && stderr.contains("SCD1: the latest record (1993-09-01) is 3115 days before"),
        "{stderr}"
    );
    let job: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (job["status"].as_str(), job["trigger"].as_str()),
        (Some("succeeded"), Some("cli"))
    );
    assert_eq!(
        (
            job["summary"]["succeeded"].as_u64(),
            job["summary"]["stale"].as_u64()
        ),
        (Some(1), Some(1)),
        "{job}"
    );
    assert!(!dir.path().join("products/SCD1").exists());
    assert!(
        dir.path()
            .join("products/SCD2/SCD2_2002-03-13.aem")
            .is_file()
    );
    assert!(dir.path().join("products/SCD2/latest.csv").is_file());
    // again: already done, the same job and the same answer
    let again = nightly(dir.path(), "2002-03-13");
    assert_eq!(again.status.code(), Some(1));
    let job2: serde_json::Value = serde_json::from_slice(&again.stdout).unwrap();
    assert_eq!(
        (job2["id"].clone(), job2["attempts"].as_i64()),
        (job["id"].clone(), Some(1))
    );
    // saying that it is the earlier job, not a new night
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(
        stderr.contains("succeeded earlier") && stderr.contains("--force runs it again"),
        "{stderr}"
    );
    // 1993: SCD2 has no records yet — exit 1 and a one-line error naming it
    let out = nightly(dir.path(), "1993-09-02");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("SCD2: no records up to 1993-09-02"),
        "{stderr}"
    );
    // a malformed date is a usage error
    let out = nightly(dir.path(), "1993-02-30");
    assert_eq!(out.status.code(), Some(2));
    // and so is a night after tomorrow (a typo, not a night)
    let out = nightly(dir.path(), "2100-12-31");
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--date") && stderr.contains("after tomorrow"),
        "{stderr}"
    );
}

#[test]
fn nightly_model_is_selectable_and_a_bad_one_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let run = |model: &str| {
        spinaxis_command()
            .args(["nightly", "--date", "2002-03-13", "--db"])
            .arg(dir.path().join("m.db"))
            .arg("--products-dir")
            .arg(dir.path().join("products"))
            .args(["--nightly-model", model])
            .env_remove("SPINAXIS_DB")
            .env_remove("SPINAXIS_NIGHTLY_MODEL")
            .output()
            .unwrap()
    };
    let out = run("persistence");
    // SCD1 is stale on 13 Mar 2002 (exit 1, see above); SCD2 is current
    let job: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(job["status"], "succeeded", "{job}");
    assert_eq!(job["summary"]["model"], "persistence", "{job}");
    // The product says so, and a persistence forecast repeats the latest record.
    let aem = std::fs::read_to_string(dir.path().join("products/SCD2/latest.aem")).unwrap();
    assert!(aem.contains("model persistence"), "{aem}");
    let csv = std::fs::read_to_string(dir.path().join("products/SCD2/latest.csv")).unwrap();
    let alphas: std::collections::BTreeSet<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap())
        .collect();
    assert_eq!(alphas.len(), 1, "{csv}");
    let out = run("tomorrow-equals-today");
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    // A usage error that names the refused value and lists the models.
    assert!(
        stderr.contains("invalid value 'tomorrow-equals-today'")
            && stderr.contains("possible values")
            && stderr.contains("combined"),
        "{stderr}"
    );
}

/// A night left `running` by a process that is gone (a kill or a crash in the middle of
/// it): the next `spinaxis nightly` for the date recovers it and says so, instead of
/// printing that the night "succeeded earlier" — which would tell the operator reading
/// the cron log that nothing ran.
#[test]
fn nightly_cli_says_when_its_recovery_ran_the_dates_interrupted_night() {
    let dir = tempfile::tempdir().unwrap();
    let first = nightly(dir.path(), "2002-03-13");
    let job: serde_json::Value = serde_json::from_slice(&first.stdout).unwrap();
    // The row as a killed process of this host leaves it (pid 4294967294 exists nowhere).
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .unwrap_or_else(|_| "localhost".into());
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        use sqlx::Connection;
        let url = format!("sqlite://{}", dir.path().join("cli.db").display());
        let mut conn = sqlx::SqliteConnection::connect(&url).await.unwrap();
        sqlx::query(
            "UPDATE jobs SET status = 'running', finished_at = NULL, owner = ?, \
             lease_until = strftime('%Y-%m-%dT%H:%M:%SZ', 'now', '+1 hour') WHERE for_date = '2002-03-13'",
        )
        .bind(format!("{host}:4294967294:1:0"))
        .execute(&mut conn)
        .await
        .unwrap();
        conn.close().await.unwrap();
    });
    let again = nightly(dir.path(), "2002-03-13");
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(
        stderr.contains("had been interrupted; this command's recovery ran it again (attempt 2)")
            && !stderr.contains("succeeded earlier"),
        "{stderr}"
    );
    let recovered: serde_json::Value = serde_json::from_slice(&again.stdout).unwrap();
    assert_eq!(recovered["id"], job["id"]);
    assert_eq!(recovered["attempts"], 2, "{recovered}");
    assert_eq!(recovered["trigger"], "recovery", "{recovered}");
}
