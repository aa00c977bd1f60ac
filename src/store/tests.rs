use super::*;
use crate::domain::DailyRecord;
use chrono::NaiveDate;

fn record(day: u32, alpha_deg: f64) -> DailyRecord {
    DailyRecord {
        date: NaiveDate::from_ymd_opt(1993, 8, day).unwrap(),
        alpha_deg,
        delta_deg: 77.0,
        w_rpm: 85.0,
        sun_aspect_deg: None,
        elements: None,
        attitude_manoeuvre: false,
    }
}

async fn store_with_scd1() -> (tempfile::TempDir, Store) {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("t.db")).await.unwrap();
    let sat = crate::bundled::satellite("SCD1").unwrap();
    store
        .load_bundled_once(&[(sat, Vec::new())], &[], "test")
        .await
        .unwrap();
    (dir, store)
}

/// A row the database itself rejects (CHECK on α) in the middle of an import rolls
/// the whole transaction back: the rows before it are not kept.
#[tokio::test]
async fn import_is_all_or_nothing_even_when_the_database_rejects_a_row() {
    let (_dir, store) = store_with_scd1().await;
    let rows = [
        record(1, 10.0),
        record(2, 20.0),
        record(3, 400.0),
        record(4, 40.0),
    ];
    let err = store
        .import_records("SCD1", &rows, "test", OnConflict::Error)
        .await
        .unwrap_err();
    assert!(matches!(err, StoreError::Invalid(_)), "{err:?}");
    assert_eq!(store.count_records("SCD1").await.unwrap(), 0);
    let ok = store
        .import_records("SCD1", &rows[..2], "test", OnConflict::Error)
        .await
        .unwrap();
    assert_eq!(
        ok,
        ImportOutcome {
            inserted: 2,
            replaced: 0
        }
    );
    let again = store
        .import_records("SCD1", &rows[1..2], "test", OnConflict::Error)
        .await
        .unwrap_err();
    assert!(matches!(
        again,
        StoreError::Conflict {
            entity: "record",
            ..
        }
    ));
    let replaced = store
        .import_records("SCD1", &[record(2, 21.0)], "test", OnConflict::Replace)
        .await
        .unwrap();
    assert_eq!(
        replaced,
        ImportOutcome {
            inserted: 0,
            replaced: 1
        }
    );
    let stored = store.list_records("SCD1", None, None).await.unwrap();
    assert_eq!(stored, vec![record(1, 10.0), record(2, 21.0)]);
    store.close().await;
}

/// The bundled data loads once per database: a second call writes nothing, and the
/// migrations are idempotent across reopenings.
#[tokio::test]
async fn bundled_load_and_migrations_are_idempotent() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.db");
    let sat = crate::bundled::satellite("SCD2").unwrap();
    let recs = crate::bundled::records("SCD2").unwrap();
    let store = Store::open(&path).await.unwrap();
    let first = store
        .load_bundled_once(&[(sat.clone(), recs.clone())], &[], "bundled")
        .await
        .unwrap();
    assert_eq!(
        (first.loaded, first.satellites, first.records),
        (true, 1, recs.len() as u64)
    );
    store.close().await;
    let store = Store::open(&path).await.unwrap();
    let second = store
        .load_bundled_once(&[(sat.clone(), recs.clone())], &[], "bundled")
        .await
        .unwrap();
    assert_eq!(second, BundledLoad::default());
    assert_eq!(store.get_satellite("SCD2").await.unwrap(), sat);
    assert_eq!(store.list_records("SCD2", None, None).await.unwrap(), recs);
    store.close().await;
}
