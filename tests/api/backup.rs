//! `spinaxis db backup`: a copy taken while the server's store is in the middle of a
//! large records import opens, passes the integrity check and holds the import wholly
//! or not at all; an existing file is not overwritten unless asked, and the database itself
//! is never overwritten.

use std::time::Duration;

use chrono::{Days, NaiveDate};
use spinaxis::domain::DailyRecord;
use spinaxis::store::{OnConflict, Store};

use crate::support::bin::spinaxis;
use crate::support::server::{start, temp_db};

/// Records in the import (one transaction; takes long enough to back up during it).
const IMPORT_RECORDS: usize = 40_000;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn backups_during_an_import_are_consistent() {
    let (dir, db) = temp_db();
    let srv = start(&db).await;
    let mut big = srv.store.get_satellite("SCD1").await.unwrap();
    big.name = "BIG".into();
    big.norad_id = None;
    big.international_designator = None;
    srv.store.create_satellite(&big).await.unwrap();
    let first = NaiveDate::from_ymd_opt(1950, 1, 1).unwrap();
    let records: Vec<DailyRecord> = (0..IMPORT_RECORDS)
        .map(|k| DailyRecord {
            date: first.checked_add_days(Days::new(k as u64)).unwrap(),
            alpha_deg: (k % 360) as f64,
            delta_deg: 10.0,
            w_rpm: 30.0,
            sun_aspect_deg: None,
            elements: None,
            attitude_manoeuvre: false,
        })
        .collect();
    let store = srv.store.clone();
    let import = tokio::spawn(async move {
        store
            .import_records("BIG", &records, "test", OnConflict::Error)
            .await
    });
    // Back up repeatedly until the import has committed, then once more.
    let mut backups = Vec::new();
    let mut during = 0;
    loop {
        let finished = import.is_finished();
        let path = dir.path().join(format!("backup-{}.db", backups.len()));
        let out = spinaxis(&[
            "db",
            "backup",
            path.to_str().unwrap(),
            "--db",
            db.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        backups.push(path);
        if finished {
            break;
        }
        during += 1;
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    import.await.unwrap().unwrap();
    assert!(during >= 1, "no backup was taken while the import ran");
    let mut seen = Vec::new();
    for path in &backups {
        let copy = Store::open_read_only(path).await.unwrap();
        let report = copy.check().await.unwrap();
        assert_eq!(report.integrity, ["ok"], "{}", path.display());
        let n = copy.count_records("BIG").await.unwrap();
        assert!(
            n == 0 || n == IMPORT_RECORDS as i64,
            "{}: {n} records",
            path.display()
        );
        seen.push(n);
        copy.close().await;
    }
    assert_eq!(seen.last(), Some(&(IMPORT_RECORDS as i64)), "{seen:?}");

    // An existing file is kept unless --force.
    let target = backups[0].to_str().unwrap();
    let out = spinaxis(&["db", "backup", target, "--db", db.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
    let out = spinaxis(&[
        "db",
        "backup",
        target,
        "--force",
        "--db",
        db.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let copy = Store::open_read_only(&backups[0]).await.unwrap();
    assert_eq!(
        copy.count_records("BIG").await.unwrap(),
        IMPORT_RECORDS as i64
    );
    copy.close().await;
    assert!(!spinaxis::store::backup::partial_path(&backups[0]).exists());

    // The database itself is never a backup target, by its path or another (a symlink, a
    // hard link): with --force it is refused and the server's database is untouched.
    let symlink = dir.path().join("link.db");
    std::os::unix::fs::symlink(&db, &symlink).unwrap();
    let hard_link = dir.path().join("hard.db");
    std::fs::hard_link(&db, &hard_link).unwrap();
    for target in [&db, &symlink, &hard_link] {
        let out = spinaxis(&[
            "db",
            "backup",
            target.to_str().unwrap(),
            "--force",
            "--db",
            db.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{}", target.display());
        assert!(stderr.contains("is the database itself"), "{stderr}");
    }
    // Nor are the files SQLite keeps beside it: a copy renamed over the live write-ahead
    // log would lose the writes it holds.
    for (suffix, what) in [
        ("-wal", "write-ahead log"),
        ("-shm", "shared-memory index"),
        ("-journal", "rollback journal"),
    ] {
        let target = format!("{}{suffix}", db.display());
        for force in [true, false] {
            let mut args = vec![
                "db",
                "backup",
                target.as_str(),
                "--db",
                db.to_str().unwrap(),
            ];
            if force {
                args.push("--force");
            }
            let out = spinaxis(&args);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(!out.status.success(), "{target} {force}");
            assert!(stderr.contains(what), "{stderr}");
        }
    }
    assert!(
        db.with_extension("db-wal").exists(),
        "the live WAL is left where it was"
    );
    assert!(db.exists());
    // A backup into a folder that does not exist is refused naming the folder.
    let nowhere = dir.path().join("no such folder").join("b.db");
    let out = spinaxis(&[
        "db",
        "backup",
        nowhere.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("the folder")
            && stderr.contains("no such folder")
            && stderr.contains("does not exist"),
        "{stderr}"
    );
    assert_eq!(
        srv.store.count_records("BIG").await.unwrap(),
        IMPORT_RECORDS as i64
    );
    let check = Store::open_read_only(&db).await.unwrap();
    assert_eq!(check.check().await.unwrap().integrity, ["ok"]);
    check.close().await;
    srv.stop().await;
}
