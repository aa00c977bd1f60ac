use super::*;
use crate::domain::DailyRecord;
use chrono::{Datelike, NaiveDate};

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
    let StoreError::RecordsStored { clashes } = again else {
        panic!("{again:?}");
    };
    assert_eq!(
        clashes,
        [super::RecordClash {
            index: 0,
            date: rows[1].date
        }]
    );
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

/// A database first opened without the bundled data never gets it: a later open that
/// would load it writes nothing, so an operations database created with `--no-bundled`
/// keeps only its own satellites, whatever a later command line says.
#[tokio::test]
async fn a_database_first_opened_without_the_bundled_data_never_gets_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ops.db");
    let store = Store::open_loading_bundled(&path, false).await.unwrap();
    assert!(store.list_satellites().await.unwrap().is_empty());
    store.close().await;
    let store = Store::open_loading_bundled(&path, true).await.unwrap();
    assert!(store.list_satellites().await.unwrap().is_empty());
    assert!(store.list_space_weather().await.unwrap().is_empty());
    store.close().await;
}

/// A database that already holds satellites of its own when the bundled data is first
/// asked for is left alone: the bundled records are not merged into the operator's
/// satellite of the same name, and the other bundled satellite is not added.
#[tokio::test]
async fn the_bundled_records_are_never_merged_into_an_operators_satellite() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ops.db");
    let store = Store::open(&path).await.unwrap();
    let own = crate::bundled::satellite("SCD1").unwrap();
    store.create_satellite(&own).await.unwrap();
    store
        .import_records("SCD1", &[record(1, 10.0)], "operator", OnConflict::Error)
        .await
        .unwrap();
    let sat = crate::bundled::satellite("SCD2").unwrap();
    let recs = crate::bundled::records("SCD1").unwrap();
    let load = store
        .load_bundled_once(&[(own.clone(), recs), (sat, Vec::new())], &[], "bundled")
        .await
        .unwrap();
    assert_eq!(
        load,
        BundledLoad {
            declined: true,
            ..BundledLoad::default()
        }
    );
    let names: Vec<String> = store
        .list_satellites()
        .await
        .unwrap()
        .into_iter()
        .map(|s| s.name)
        .collect();
    assert_eq!(names, ["SCD1"]);
    assert_eq!(
        store.list_records("SCD1", None, None).await.unwrap(),
        [record(1, 10.0)]
    );
    store.close().await;
}

/// Finishing a work job deletes, in the same transaction, the oldest finished jobs beyond
/// the number kept; queued and running jobs are never deleted.
#[tokio::test]
async fn finishing_a_work_job_keeps_only_the_newest_finished() {
    use work_jobs::{JobState, NewWorkJob, StoredError, WorkJobEnd};
    const KEPT: usize = 3;
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("t.db")).await.unwrap();
    let new = |id: &'static str| NewWorkJob {
        id,
        kind: "simulation",
        satellite: None,
        created_at: "2026-01-01T00:00:00.000Z",
        owner: "host:1:1:0",
        lease_s: 30,
    };
    store.insert_work_job(&new("running")).await.unwrap();
    store
        .start_work_job("running", "2026-01-01T00:00:00.000Z")
        .await
        .unwrap();
    let ids = ["j1", "j2", "j3", "j4", "j5"];
    let mut deleted = 0;
    for id in ids {
        store.insert_work_job(&new(id)).await.unwrap();
        let end = WorkJobEnd {
            state: JobState::Cancelled,
            finished_at: "2026-01-01T00:00:02.000Z",
            progress_fraction: 0.5,
            progress_stage: "torque-free run",
            error: Some(StoredError {
                status: 503,
                json: r#"{"code":"cancelled","message":"cancelled"}"#,
            }),
            result: None,
        };
        deleted += store.finish_work_job(id, &end, KEPT).await.unwrap();
    }
    assert_eq!(deleted, 2);
    assert_eq!(store.count_work_jobs().await.unwrap(), KEPT as i64 + 1);
    for id in ["j1", "j2"] {
        assert!(store.get_work_job(id).await.unwrap().is_none(), "{id}");
    }
    for id in ["j3", "j4", "j5"] {
        let j = store.get_work_job(id).await.unwrap().unwrap();
        assert_eq!(j.state, JobState::Cancelled);
    }
    let running = store.get_work_job("running").await.unwrap().unwrap();
    assert_eq!(running.state, JobState::Running);
    // an end is written once
    let again = WorkJobEnd {
        state: JobState::Failed,
        finished_at: "2026-01-01T00:00:03.000Z",
        progress_fraction: 1.0,
        progress_stage: "",
        error: Some(StoredError {
            status: 500,
            json: "{}",
        }),
        result: None,
    };
    assert!(matches!(
        store.finish_work_job("j5", &again, KEPT).await,
        Err(StoreError::NotFound { .. })
    ));
}

/// A daily-update `persistence` run of SCD1 without rows, for `satellite_row`.
pub(crate) fn empty_run(satellite_row: Option<i64>) -> runs::NewRun {
    runs::NewRun {
        satellite: "SCD1".into(),
        satellite_row,
        mode: crate::predict::Mode::DailyUpdate,
        model: "persistence".into(),
        parameters: serde_json::json!({}),
        from_date: None,
        to_date: None,
        horizon_days: 0,
        summary: serde_json::json!({}),
        metadata: serde_json::json!({}),
        rows: Vec::new(),
        work_job_id: None,
    }
}

/// A run carries the satellite's row as its inputs were read: once the satellite has been
/// deleted and created again under its name, the run is refused (the satellite is "not
/// found") and nothing is stored into the new one; for the same row it is stored.
#[tokio::test]
async fn a_run_is_stored_only_into_the_satellite_row_it_was_computed_for() {
    let (_dir, store) = store_with_scd1().await;
    let run = |satellite_row| empty_run(Some(satellite_row));
    let first = store.satellite_row_id("SCD1").await.unwrap();
    store.insert_run(&run(first)).await.unwrap();
    let sat = store.get_satellite("SCD1").await.unwrap();
    store.delete_satellite("SCD1", true).await.unwrap();
    store.create_satellite(&sat).await.unwrap();
    let second = store.satellite_row_id("SCD1").await.unwrap();
    assert_ne!(first, second, "a satellite created again is another row");
    let refused = store.insert_run(&run(first)).await;
    assert!(
        matches!(
            refused,
            Err(StoreError::NotFound {
                entity: "satellite",
                ..
            })
        ),
        "{refused:?}"
    );
    assert_eq!(
        store
            .count_rows(jobs::JobsTable::PredictionRuns)
            .await
            .unwrap(),
        0
    );
    store.insert_run(&run(second)).await.unwrap();
    assert_eq!(
        store
            .count_rows(jobs::JobsTable::PredictionRuns)
            .await
            .unwrap(),
        1
    );
}

/// The job row, a run, a forecast point, an alert and a product of one satellite's nightly
/// outputs, for [`a_satellites_nightly_outputs_are_stored_all_or_nothing`].
struct NightlyFixture {
    run: runs::NewRun,
    point: (crate::rules::scoring::ForecastPoint, f64),
    alert: crate::rules::alerts::AlertCandidate,
    product: jobs::NewProduct,
}

fn nightly_fixture() -> NightlyFixture {
    let day = |d| NaiveDate::from_ymd_opt(1993, 8, d).unwrap();
    NightlyFixture {
        run: empty_run(None),
        point: (
            crate::rules::scoring::ForecastPoint {
                model: "persistence".into(),
                mode: "daily_update".into(),
                base_date: day(1),
                target_date: day(2),
                alpha_deg: 10.0,
                delta_deg: 77.0,
                w_rpm: 85.0,
            },
            75.0,
        ),
        alert: crate::rules::alerts::AlertCandidate {
            kind: crate::rules::alerts::AlertKind::SunAspectOutOfBand,
            key: "1993-08-02".into(),
            first_date: day(2),
            last_date: day(2),
            constraint: "sun_aspect_deg in [60, 90]".into(),
            margin_deg: Some(1.0),
            margin_rpm: None,
            value: Some(91.0),
            message: "θ' leaves its band".into(),
            worse_beyond: None,
        },
        product: jobs::NewProduct {
            for_date: day(1),
            format: "csv".into(),
            file_name: "SCD1_1993-08-01.csv".into(),
            path: None,
            content: "date\n".into(),
        },
    }
}

/// Counts of the tables a satellite's nightly outputs write.
async fn nightly_rows(store: &Store) -> [i64; 4] {
    let mut n = [0; 4];
    for (k, table) in [
        jobs::JobsTable::PredictionRuns,
        jobs::JobsTable::ForecastPoints,
        jobs::JobsTable::Alerts,
        jobs::JobsTable::Products,
    ]
    .into_iter()
    .enumerate()
    {
        n[k] = store.count_rows(table).await.unwrap();
    }
    n
}

/// The nightly job of `night` (August 1993), claimed.
async fn claimed_night(store: &Store, night: u32) -> jobs::Job {
    match store
        .claim_job(
            "nightly",
            NaiveDate::from_ymd_opt(1993, 8, night).unwrap(),
            "cli",
            false,
            &jobs::Lease {
                owner: "test".into(),
                lease_s: 60,
            },
            None,
            None,
        )
        .await
        .unwrap()
    {
        jobs::Claim::Claimed(job) => job,
        other => panic!("{other:?}"),
    }
}

/// Stores SCD1's outputs of night `job` for `for_date`: the fixture's run and `alerts`,
/// every alert kind evaluated over the data window from `window_start`.
async fn scd1_night_alerts(
    store: &Store,
    f: &NightlyFixture,
    row: i64,
    job: i64,
    for_date: NaiveDate,
    window_start: NaiveDate,
    alerts: &[crate::rules::alerts::AlertCandidate],
) -> jobs::NightlyStored {
    store
        .store_nightly_outputs(&jobs::NightlyOutputs {
            job_id: job,
            for_date,
            satellite: "SCD1",
            satellite_row: row,
            runs: std::slice::from_ref(&f.run),
            forecast_points: &[],
            scores: &[],
            scored_targets: None,
            alerts,
            evaluated_alerts: &crate::rules::alerts::AlertKind::ALL,
            data_window_start: window_start,
            products: &[],
            stale: false,
        })
        .await
        .unwrap()
}

/// A night's `sun_aspect_may_leave_band` alert of SCD1: θ' may leave its band from
/// `first_day` (August 1993) with probability `p`.
fn band_exit_alert(first_day: u32, p: f64) -> crate::rules::alerts::AlertCandidate {
    let first = NaiveDate::from_ymd_opt(1993, 8, first_day).unwrap();
    crate::rules::alerts::AlertCandidate {
        kind: crate::rules::alerts::AlertKind::SunAspectMayLeaveBand,
        key: "forecast".into(),
        first_date: first,
        last_date: NaiveDate::from_ymd_opt(1993, 8, 20).unwrap(),
        constraint: "P(sun_aspect_deg outside [60, 90]) <= 0.05".into(),
        margin_deg: None,
        margin_rpm: None,
        value: Some(p),
        message: format!("θ' may leave its band on {first} with probability {p}"),
        worse_beyond: None,
    }
}

/// An acknowledgement covers what was acknowledged: a later night that finds the alert
/// starting earlier or more probable makes it active again and says which
/// acknowledgement it took back; a night that finds it the same or better leaves it
/// acknowledged.
#[tokio::test]
async fn an_acknowledged_alert_found_worse_is_active_again() {
    let (_dir, store) = store_with_scd1().await;
    let f = nightly_fixture();
    let row = store.satellite_row_id("SCD1").await.unwrap();
    let store_night = |job: i64, night: u32, alert: crate::rules::alerts::AlertCandidate| {
        let day = NaiveDate::from_ymd_opt(1993, 8, night).unwrap();
        let window_start = NaiveDate::from_ymd_opt(1993, 7, 1).unwrap();
        let (store, f) = (&store, &f);
        async move { scd1_night_alerts(store, f, row, job, day, window_start, &[alert]).await }
    };
    let night1 = claimed_night(&store, 1).await;
    let first = store_night(night1.id, 1, band_exit_alert(10, 0.086)).await;
    assert_eq!(first.alerts.raised, 1);
    let id = store.list_alerts(true, None).await.unwrap()[0].id;
    let acked = store.acknowledge_alert(id, "night-operator").await.unwrap();
    assert!(!acked.active);
    assert_eq!(
        (acked.acknowledged_first_date, acked.acknowledged_measure),
        (NaiveDate::from_ymd_opt(1993, 8, 10), Some(0.086))
    );

    // The same finding again (a later attempt of the night) and a better one next night:
    // still acknowledged.
    let again = store_night(night1.id, 1, band_exit_alert(10, 0.086)).await;
    assert_eq!((again.alerts.updated, again.alerts.reopened), (1, 0));
    let night2 = claimed_night(&store, 2).await;
    let better = store_night(night2.id, 2, band_exit_alert(11, 0.06)).await;
    assert_eq!((better.alerts.updated, better.alerts.reopened), (1, 0));
    assert!(store.list_alerts(true, None).await.unwrap().is_empty());

    // Worse: it starts earlier and is more probable than acknowledged.
    let night3 = claimed_night(&store, 3).await;
    let worse = store_night(night3.id, 3, band_exit_alert(8, 0.723)).await;
    assert_eq!((worse.alerts.updated, worse.alerts.reopened), (1, 1));
    let active = store.list_alerts(true, None).await.unwrap();
    assert_eq!(active.len(), 1, "{active:?}");
    let back = &active[0];
    assert_eq!(back.id, id);
    assert!(back.active);
    assert_eq!(
        (
            back.acknowledged_at.as_deref(),
            back.acknowledged_by.as_deref()
        ),
        (None, None)
    );
    assert_eq!(back.value, Some(0.723));
    // what was acknowledged, by whom and when, and which night took it back
    assert_eq!(
        (back.acknowledged_first_date, back.acknowledged_measure),
        (NaiveDate::from_ymd_opt(1993, 8, 10), Some(0.086))
    );
    let reopened = back.reopened.as_ref().unwrap();
    assert_eq!(reopened.by_job_id, Some(night3.id));
    assert_eq!(reopened.acknowledged_by.as_deref(), Some("night-operator"));
    assert_eq!(reopened.acknowledged_at, acked.acknowledged_at);

    // Acknowledged again, it covers the worse finding; that night again leaves it so.
    let reacked = store.acknowledge_alert(id, "night-operator").await.unwrap();
    assert_eq!(reacked.acknowledged_measure, Some(0.723));
    let same = store_night(night3.id, 3, band_exit_alert(8, 0.723)).await;
    assert_eq!(same.alerts.reopened, 0);
    assert!(store.list_alerts(true, None).await.unwrap().is_empty());

    // A worse margin counts the same way for an alert measured by its margin.
    let band = |margin: f64| crate::rules::alerts::AlertCandidate {
        key: "forecast".into(),
        margin_deg: Some(margin),
        ..f.alert.clone()
    };
    let night4 = claimed_night(&store, 4).await;
    store_night(night4.id, 4, band(1.0)).await;
    let band_id = store.list_alerts(true, None).await.unwrap()[0].id;
    store
        .acknowledge_alert(band_id, "night-operator")
        .await
        .unwrap();
    let night5 = claimed_night(&store, 5).await;
    let deeper = store_night(night5.id, 5, band(1.5)).await;
    assert_eq!(deeper.alerts.reopened, 1);
    assert_eq!(store.list_alerts(true, None).await.unwrap()[0].id, band_id);
}

/// An acknowledged band exit stays acknowledged while the nightly forecast horizon slides
/// over deeper days, until it is deeper than acknowledged by more than the required
/// precision; the acknowledgement shows the days it covered.
#[tokio::test]
async fn an_acknowledged_band_exit_comes_back_only_once_deeper_by_the_precision() {
    let (_dir, store) = store_with_scd1().await;
    let f = nightly_fixture();
    let row = store.satellite_row_id("SCD1").await.unwrap();
    let day = |d: u32| NaiveDate::from_ymd_opt(1993, 8, d).unwrap();
    // Night n forecasts 10 August onward to the horizon's end, n + 6; θ' goes 0.2° deeper
    // beyond the band each day: the worst is 0.2° × (n − 3).
    let exit = |night: u32| crate::rules::alerts::AlertCandidate {
        key: "forecast".into(),
        first_date: day(10),
        last_date: day(night + 6),
        margin_deg: Some(0.2 * (f64::from(night) - 3.0)),
        worse_beyond: Some(0.5),
        ..f.alert.clone()
    };
    let store_night = |night: u32| {
        let (store, f) = (&store, &f);
        async move {
            let job = claimed_night(store, night).await;
            let window_start = day(1);
            scd1_night_alerts(
                store,
                f,
                row,
                job.id,
                day(night),
                window_start,
                &[exit(night)],
            )
            .await
        }
    };
    store_night(8).await;
    let id = store.list_alerts(true, None).await.unwrap()[0].id;
    let acked = store.acknowledge_alert(id, "night-operator").await.unwrap();
    assert_eq!(
        (acked.acknowledged_first_date, acked.acknowledged_last_date),
        (Some(day(10)), Some(day(14)))
    );
    for night in 9..=10 {
        let slid = store_night(night).await;
        assert_eq!(slid.alerts.reopened, 0, "night of {}", day(night));
    }
    let alert = store.get_alert(id).await.unwrap();
    assert!(!alert.active);
    assert_eq!(alert.last_date, day(16));
    // 1.6° beyond the band against the 1.0° acknowledged
    let deeper = store_night(11).await;
    assert_eq!(deeper.alerts.reopened, 1);
    let back = store.get_alert(id).await.unwrap();
    assert!(back.active);
    assert_eq!(back.acknowledged_last_date, Some(day(14)));
}

/// An `unmarked_jump` of SCD1 on 4 August 1993 that broke both the pointing tolerance
/// (by `margin_deg`) and the spin-rate tolerance (by `margin_rpm`).
fn axis_and_spin_rate_jump(
    margin_deg: f64,
    margin_rpm: f64,
) -> crate::rules::alerts::AlertCandidate {
    let day = NaiveDate::from_ymd_opt(1993, 8, 4).unwrap();
    crate::rules::alerts::AlertCandidate {
        kind: crate::rules::alerts::AlertKind::UnmarkedJump,
        key: day.to_string(),
        first_date: day,
        last_date: day,
        constraint: "axis change <= 0.5°/day and |ΔW| <= 0.5 rpm/day".into(),
        margin_deg: Some(margin_deg),
        margin_rpm: Some(margin_rpm),
        value: Some(0.5 + margin_deg),
        message: "SCD1: the spin axis and the spin rate jumped".into(),
        worse_beyond: None,
    }
}

/// A stored alert with both an angle and a spin-rate margin reads back with both, when
/// raised and when a later night finds it again; its measure stays the angle's margin.
#[tokio::test]
async fn an_alert_with_angle_and_spin_rate_margins_reads_back_both() {
    let (_dir, store) = store_with_scd1().await;
    let f = nightly_fixture();
    let row = store.satellite_row_id("SCD1").await.unwrap();
    let window_start = NaiveDate::from_ymd_opt(1993, 7, 1).unwrap();
    let night1 = claimed_night(&store, 5).await;
    let day = NaiveDate::from_ymd_opt(1993, 8, 5).unwrap();
    let jump = axis_and_spin_rate_jump(0.194, 0.1);
    scd1_night_alerts(&store, &f, row, night1.id, day, window_start, &[jump]).await;
    let raised = store.list_alerts(true, None).await.unwrap();
    assert_eq!(raised.len(), 1, "{raised:?}");
    assert_eq!(
        (raised[0].margin_deg, raised[0].margin_rpm),
        (Some(0.194), Some(0.1))
    );

    let night2 = claimed_night(&store, 6).await;
    let day = NaiveDate::from_ymd_opt(1993, 8, 6).unwrap();
    let again = axis_and_spin_rate_jump(0.194, 0.2);
    let stored = scd1_night_alerts(&store, &f, row, night2.id, day, window_start, &[again]).await;
    assert_eq!(stored.alerts.updated, 1);
    let acked = store
        .acknowledge_alert(raised[0].id, "night-operator")
        .await
        .unwrap();
    assert_eq!(
        (acked.margin_deg, acked.margin_rpm),
        (Some(0.194), Some(0.2))
    );
    assert_eq!(acked.acknowledged_measure, Some(0.194));
}

/// A night's `record_sun_aspect_inconsistent` alert of SCD1 over the records of
/// `first`..`last` (days of August 1993) as a night sees them: keyed by its first day in
/// view.
fn inconsistent_records_alert(first: u32, last: u32) -> crate::rules::alerts::AlertCandidate {
    let day = |d: u32| NaiveDate::from_ymd_opt(1993, 8, d).unwrap();
    crate::rules::alerts::AlertCandidate {
        kind: crate::rules::alerts::AlertKind::RecordSunAspectInconsistent,
        key: day(first).to_string(),
        first_date: day(first),
        last_date: day(last),
        constraint: "|recorded θ' − θ' of the recorded axis| <= 0.5°".into(),
        margin_deg: Some(0.3),
        margin_rpm: None,
        value: Some(0.8),
        message: format!(
            "recorded θ' inconsistent with the recorded axis, {} to {}",
            day(first),
            day(last)
        ),
        worse_beyond: None,
    }
}

/// The open alerts (acknowledged or not).
async fn open_alerts(store: &Store) -> Vec<jobs::Alert> {
    let all = store.list_alerts(false, None).await.unwrap();
    all.into_iter()
        .filter(|a| a.resolved_at.is_none())
        .collect()
}

/// A run of inconsistent records that the nights' sliding data window cuts is one alert:
/// each night sees it from a later first day, continues the same alert (its first date,
/// its acknowledgement) and raises no new one; once all its days have left the window,
/// it resolves.
#[tokio::test]
async fn a_run_of_days_cut_by_the_sliding_window_stays_one_alert_until_it_leaves_it() {
    let (_dir, store) = store_with_scd1().await;
    let f = nightly_fixture();
    let row = store.satellite_row_id("SCD1").await.unwrap();
    let day = |d: u32| NaiveDate::from_ymd_opt(1993, 8, d).unwrap();
    let store_night = |job: i64,
                       window_start: u32,
                       alerts: Vec<crate::rules::alerts::AlertCandidate>| {
        let (store, f) = (&store, &f);
        async move { scd1_night_alerts(store, f, row, job, day(28), day(window_start), &alerts).await }
    };
    let night1 = claimed_night(&store, 1).await;
    let first = store_night(night1.id, 1, vec![inconsistent_records_alert(7, 20)]).await;
    assert_eq!(first.alerts.raised, 1);
    let id = store.list_alerts(true, None).await.unwrap()[0].id;
    store.acknowledge_alert(id, "night-operator").await.unwrap();

    // The window now starts on the 11th: the run is seen from there.
    let night2 = claimed_night(&store, 2).await;
    let later = store_night(night2.id, 11, vec![inconsistent_records_alert(11, 20)]).await;
    assert_eq!(
        (
            later.alerts.raised,
            later.alerts.updated,
            later.alerts.reopened
        ),
        (0, 1, 0)
    );
    let open = open_alerts(&store).await;
    assert_eq!(open.len(), 1, "{open:?}");
    assert_eq!(
        (open[0].id, open[0].first_date, open[0].last_date),
        (id, day(7), day(20))
    );
    assert!(
        store.list_alerts(true, None).await.unwrap().is_empty(),
        "still acknowledged"
    );

    // A second run beside it (a good record between) is an alert of its own.
    let night3 = claimed_night(&store, 3).await;
    let two = store_night(
        night3.id,
        12,
        vec![
            inconsistent_records_alert(12, 20),
            inconsistent_records_alert(22, 24),
        ],
    )
    .await;
    assert_eq!((two.alerts.raised, two.alerts.updated), (1, 1));

    // All the first run's days have left the window: it resolves; the second stays.
    let night4 = claimed_night(&store, 4).await;
    let gone = store_night(night4.id, 21, vec![inconsistent_records_alert(22, 24)]).await;
    assert_eq!((gone.alerts.resolved, gone.alerts.updated), (1, 1));
    let open = open_alerts(&store).await;
    assert_eq!(open.len(), 1, "{open:?}");
    assert_eq!(open[0].first_date, day(22));
}

/// One satellite's nightly outputs (runs, forecast points, scores, alerts, products) are one
/// transaction: refused for a satellite row that is gone, or failing on a later write, they
/// leave nothing behind; stored again by a later attempt of the job, they replace its runs.
#[tokio::test]
async fn a_satellites_nightly_outputs_are_stored_all_or_nothing() {
    let (_dir, store) = store_with_scd1().await;
    let f = nightly_fixture();
    let job = claimed_night(&store, 1).await;
    let row = store.satellite_row_id("SCD1").await.unwrap();
    let outputs = |job_id, satellite_row| jobs::NightlyOutputs {
        job_id,
        for_date: NaiveDate::from_ymd_opt(1993, 8, 1).unwrap(),
        satellite: "SCD1",
        satellite_row,
        runs: std::slice::from_ref(&f.run),
        forecast_points: std::slice::from_ref(&f.point),
        scores: &[],
        scored_targets: None,
        alerts: std::slice::from_ref(&f.alert),
        evaluated_alerts: &crate::rules::alerts::AlertKind::ALL,
        data_window_start: NaiveDate::from_ymd_opt(1993, 7, 1).unwrap(),
        products: std::slice::from_ref(&f.product),
        stale: false,
    };
    // The job row does not exist: the run is inserted first, then its link to the job fails.
    let err = store.store_nightly_outputs(&outputs(job.id + 1, row)).await;
    assert!(err.is_err(), "{err:?}");
    assert_eq!(
        nightly_rows(&store).await,
        [0; 4],
        "nothing of a failed store is kept"
    );
    // Another row of the name: refused as the satellite not found.
    let err = store.store_nightly_outputs(&outputs(job.id, row + 1)).await;
    assert!(
        matches!(
            err,
            Err(StoreError::NotFound {
                entity: "satellite",
                ..
            })
        ),
        "{err:?}"
    );
    assert_eq!(nightly_rows(&store).await, [0; 4]);
    let stored = store
        .store_nightly_outputs(&outputs(job.id, row))
        .await
        .unwrap();
    assert_eq!(stored.run_ids.len(), 1);
    assert_eq!(stored.alerts.raised, 1);
    assert_eq!(nightly_rows(&store).await, [1; 4]);
    // A later attempt of the job replaces its run and upserts the rest.
    let again = store
        .store_nightly_outputs(&outputs(job.id, row))
        .await
        .unwrap();
    assert_ne!(again.run_ids, stored.run_ids);
    assert_eq!(again.alerts.updated, 1);
    assert_eq!(nightly_rows(&store).await, [1; 4]);
}

/// Reads every page of a list, `page_of(before)` giving one: the items in the order read,
/// and how many pages.
async fn every_page<T, F, Fut>(mut page_of: F) -> (Vec<T>, usize)
where
    F: FnMut(Option<i64>) -> Fut,
    Fut: std::future::Future<Output = Page<T>>,
{
    let (mut items, mut pages, mut before) = (Vec::new(), 0, None);
    loop {
        let page = page_of(before).await;
        pages += 1;
        items.extend(page.items);
        match page.next_before {
            Some(next) => before = Some(next),
            None => return (items, pages),
        }
    }
}

/// A satellite's runs read page by page are every run once, newest first, each page full
/// but the last, and only a page with runs after it names the next one; a page of one
/// mode holds that mode's runs only.
#[tokio::test]
async fn a_satellites_runs_read_page_by_page_are_each_run_once_newest_first() {
    const RUNS: usize = 7;
    const PER_PAGE: u32 = 3;
    let (_dir, store) = store_with_scd1().await;
    let mut stored = Vec::new();
    for _ in 0..RUNS {
        stored.push(store.insert_run(&empty_run(None)).await.unwrap());
    }
    stored.reverse();
    let (read, pages) = every_page(|before| {
        let store = &store;
        async move {
            let page = store
                .runs_page(
                    "SCD1",
                    None,
                    PageRequest {
                        limit: PER_PAGE,
                        before,
                    },
                )
                .await
                .unwrap();
            assert!(page.items.len() <= PER_PAGE as usize);
            page
        }
    })
    .await;
    let read: Vec<i64> = read.iter().map(|r| r.id).collect();
    assert_eq!(read, stored);
    assert_eq!(pages, RUNS.div_ceil(PER_PAGE as usize));
    // A page that holds the last run exactly names no next page.
    let exact = store
        .runs_page("SCD1", None, PageRequest::first(RUNS as u32))
        .await
        .unwrap();
    assert_eq!((exact.items.len(), exact.next_before), (RUNS, None));
    let no_update = store
        .runs_page(
            "SCD1",
            Some(crate::predict::Mode::NoUpdate),
            PageRequest::first(1),
        )
        .await
        .unwrap();
    assert_eq!(
        no_update,
        Page {
            items: Vec::new(),
            next_before: None
        }
    );
    let daily = store
        .runs_page(
            "SCD1",
            Some(crate::predict::Mode::DailyUpdate),
            PageRequest::first(1),
        )
        .await
        .unwrap();
    assert_eq!(
        (daily.items[0].id, daily.next_before),
        (stored[0], Some(stored[0]))
    );
    assert_eq!(store.list_runs("SCD1").await.unwrap().len(), RUNS);
}

/// The jobs read page by page are every job once, by date newest first, also when a
/// night was run after later nights (its id is then larger than theirs); a `before` that
/// names no job is not found.
#[tokio::test]
async fn the_jobs_read_page_by_page_follow_their_dates() {
    let (_dir, store) = store_with_scd1().await;
    for night in [3, 5, 4, 1, 2] {
        claimed_night(&store, night).await;
    }
    let (read, _) = every_page(|before| {
        let store = &store;
        async move {
            store
                .jobs_page(PageRequest { limit: 2, before })
                .await
                .unwrap()
        }
    })
    .await;
    let dates: Vec<u32> = read.iter().map(|j| j.for_date.day()).collect();
    assert_eq!(dates, [5, 4, 3, 2, 1]);
    let unknown = store
        .jobs_page(PageRequest {
            limit: 2,
            before: Some(999),
        })
        .await;
    assert!(
        matches!(unknown, Err(StoreError::NotFound { entity: "job", .. })),
        "{unknown:?}"
    );
}

/// What a night's attempt was asked to run is stored with its claim and read back as it
/// was, on every read of the row, until the next claim stores its own (none: unknown, as
/// on a row claimed before requests were stored).
#[tokio::test]
async fn a_nights_request_is_stored_with_its_claim_and_read_back_as_it_was() {
    let (_dir, store) = store_with_scd1().await;
    let night = NaiveDate::from_ymd_opt(1993, 8, 20).unwrap();
    // expired at once, so that each claim takes the row over
    let lease = jobs::Lease {
        owner: "test".into(),
        lease_s: -1,
    };
    let asked = jobs::NightlyJobRequest {
        satellite: Some("SCD1".into()),
        model: crate::model::ModelKind::Filter,
        model_by_track_record: false,
        candidate_models: vec![crate::model::ModelKind::Trend],
        horizon_days: 14,
        stale_after_days: 21,
        history_days: 45,
        products_dir: Some(std::path::PathBuf::from("/srv/spinaxis/products")),
        originator: "INPE-CCS".into(),
    };
    let claim = |request: Option<jobs::NightlyJobRequest>| {
        let (store, lease) = (&store, &lease);
        async move {
            match store
                .claim_job("nightly", night, "cli", true, lease, None, request.as_ref())
                .await
                .unwrap()
            {
                jobs::Claim::Claimed(job) => job,
                other => panic!("{other:?}"),
            }
        }
    };
    let job = claim(Some(asked.clone())).await;
    assert_eq!(job.request.as_ref(), Some(&asked));
    assert_eq!(
        store.get_job(job.id).await.unwrap().request,
        Some(asked.clone())
    );
    let unfinished = store.unfinished_jobs().await.unwrap();
    assert_eq!(unfinished[0].job.request.as_ref(), Some(&asked));
    let ended = store
        .finish_job(
            job.id,
            jobs::JobStatus::Failed,
            Some("x"),
            &serde_json::json!({}),
        )
        .await
        .unwrap();
    assert_eq!(ended.request, Some(asked.clone()));
    // every active satellite, products in the database only
    let all = jobs::NightlyJobRequest {
        satellite: None,
        products_dir: None,
        model_by_track_record: true,
        ..asked
    };
    assert_eq!(claim(Some(all.clone())).await.request, Some(all));
    assert_eq!(claim(None).await.request, None);
    assert_eq!(store.get_job(job.id).await.unwrap().request, None);
}

/// A page of the active alerts of one satellite holds only those, newest first.
#[tokio::test]
async fn a_page_of_alerts_keeps_its_filter() {
    let (_dir, store) = store_with_scd1().await;
    let f = nightly_fixture();
    let row = store.satellite_row_id("SCD1").await.unwrap();
    let night = claimed_night(&store, 1).await;
    let alerts: Vec<_> = (2..6)
        .map(|d| crate::rules::alerts::AlertCandidate {
            key: format!("1993-08-0{d}"),
            ..f.alert.clone()
        })
        .collect();
    store
        .store_nightly_outputs(&jobs::NightlyOutputs {
            job_id: night.id,
            for_date: NaiveDate::from_ymd_opt(1993, 8, 1).unwrap(),
            satellite: "SCD1",
            satellite_row: row,
            runs: &[],
            forecast_points: &[],
            scores: &[],
            scored_targets: None,
            alerts: &alerts,
            evaluated_alerts: &crate::rules::alerts::AlertKind::ALL,
            data_window_start: NaiveDate::from_ymd_opt(1993, 7, 1).unwrap(),
            products: &[],
            stale: false,
        })
        .await
        .unwrap();
    let all = store.list_alerts(true, Some("SCD1")).await.unwrap();
    assert_eq!(all.len(), alerts.len());
    store
        .acknowledge_alert(all[1].id, "night-operator")
        .await
        .unwrap();
    let (read, pages) = every_page(|before| {
        let store = &store;
        async move {
            store
                .alerts_page(true, Some("SCD1"), PageRequest { limit: 2, before })
                .await
                .unwrap()
        }
    })
    .await;
    let ids: Vec<i64> = read.iter().map(|a| a.id).collect();
    let active: Vec<i64> = all
        .iter()
        .map(|a| a.id)
        .filter(|&id| id != all[1].id)
        .collect();
    assert_eq!((ids, pages), (active, 2));
    let none = store
        .alerts_page(false, Some("SCD2"), PageRequest::first(2))
        .await
        .unwrap();
    assert_eq!(
        none,
        Page {
            items: Vec::new(),
            next_before: None
        }
    );
}

/// Every page query of a list is read in its index's order: no sort of the whole list
/// (`USE TEMP B-TREE`), and the listed table is searched by an index.
#[tokio::test]
async fn every_page_of_a_list_is_read_in_an_indexs_order() {
    let (_dir, store) = store_with_scd1().await;
    // (list, the listed table's name in the plan, query, bound values)
    let mut queries: Vec<(&str, &str, &str, usize)> = vec![
        ("runs", "r", runs::RUNS_PAGE_SQL, 3),
        ("runs of a mode", "r", runs::RUNS_OF_MODE_PAGE_SQL, 4),
        ("jobs", "jobs", jobs::JOBS_FIRST_PAGE_SQL, 1),
        ("jobs after one", "jobs", jobs::JOBS_AFTER_SQL, 3),
    ];
    for (active, one_satellite) in [(false, false), (true, false), (false, true), (true, true)] {
        let binds = 2 + usize::from(one_satellite);
        let sql = jobs::alerts_page_sql(active, one_satellite);
        queries.push(("alerts", "a", sql, binds));
    }
    for (list, table, sql, binds) in queries {
        let mut query = sqlx::query_as::<_, (i64, i64, i64, String)>(sqlx::AssertSqlSafe(format!(
            "EXPLAIN QUERY PLAN {sql}"
        )));
        for _ in 0..binds {
            query = query.bind(1_i64);
        }
        let plan: Vec<String> = query
            .fetch_all(&store.pool)
            .await
            .unwrap()
            .into_iter()
            .map(|(_, _, _, detail)| detail)
            .collect();
        assert!(
            plan.iter().all(|d| !d.contains("TEMP B-TREE")),
            "{list}: {plan:?}"
        );
        let read = plan
            .iter()
            .find(|d| {
                d.starts_with(&format!("SEARCH {table} "))
                    || d.starts_with(&format!("SCAN {table} "))
            })
            .unwrap_or_else(|| panic!("{list}: {plan:?}"));
        assert!(
            read.contains("INDEX") || read.contains("PRIMARY KEY"),
            "{list}: {plan:?}"
        );
    }
}

/// A NORAD id names one satellite: a second satellite asking for SCD1's is refused
/// naming SCD1 and nothing is written; changing a satellite's id to SCD1's is refused
/// the same way, keeping its own is not; satellites without a NORAD id never clash; the
/// database's triggers refuse a writer that bypasses the store.
#[tokio::test]
async fn a_norad_id_is_held_by_one_satellite_only() {
    let (_dir, store) = store_with_scd1().await;
    let scd1 = store.get_satellite("SCD1").await.unwrap();
    let scd1_norad = scd1.norad_id.unwrap();
    let mut copy = scd1.clone();
    copy.name = "SCD1-spare".into();
    match store.create_satellite(&copy).await {
        Err(StoreError::NoradIdTaken { norad_id, holder }) => {
            assert_eq!((norad_id, holder.as_str()), (scd1_norad, "SCD1"));
        }
        other => panic!("expected NoradIdTaken, got {other:?}"),
    }
    assert!(matches!(
        store.get_satellite("SCD1-spare").await,
        Err(StoreError::NotFound { .. })
    ));

    copy.norad_id = Some(99_999);
    copy.international_designator = None;
    store.create_satellite(&copy).await.unwrap();
    let mut moved = copy.clone();
    moved.norad_id = Some(scd1_norad);
    assert!(matches!(
        store.update_satellite("SCD1-spare", &moved).await,
        Err(StoreError::NoradIdTaken { holder, .. }) if holder == "SCD1"
    ));
    assert_eq!(
        store.get_satellite("SCD1-spare").await.unwrap().norad_id,
        Some(99_999),
        "a refused update writes nothing"
    );
    let mut kept = scd1.clone();
    kept.spin_rate_tolerance_rpm = 0.4;
    store.update_satellite("SCD1", &kept).await.unwrap();

    for name in ["unnamed-1", "unnamed-2"] {
        let mut anonymous = scd1.clone();
        anonymous.name = name.into();
        anonymous.norad_id = None;
        anonymous.international_designator = None;
        store.create_satellite(&anonymous).await.unwrap();
    }

    let bypass = sqlx::query("UPDATE satellites SET norad_id = ? WHERE name = 'SCD1-spare'")
        .bind(i64::from(scd1_norad))
        .execute(&store.pool)
        .await;
    assert!(bypass.is_err(), "the trigger refuses a shared NORAD id");
}

/// Every connection commits to disk before a write is answered: `synchronous = FULL`
/// (2), not WAL's usual NORMAL (1), which may lose the last commits to a power cut.
#[tokio::test]
async fn every_connection_syncs_each_commit_to_disk() {
    let (_dir, store) = store_with_scd1().await;
    let mut held = Vec::new();
    for _ in 0..3 {
        let mut conn = store.pool.acquire().await.unwrap();
        let level: i64 = sqlx::query_scalar("PRAGMA synchronous")
            .fetch_one(&mut *conn)
            .await
            .unwrap();
        assert_eq!(level, 2, "PRAGMA synchronous");
        held.push(conn);
    }
}

/// A database at `dir/old.db` migrated by the migrations before version `before` (e.g.
/// 11: 0001–0010 only), as an older spinaxis left it, and a connection to it.
async fn older_database(
    dir: &std::path::Path,
    before: i64,
) -> (std::path::PathBuf, sqlx::SqlitePool) {
    let path = dir.join("old.db");
    let pool = sqlx::sqlite::SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(
            sqlx::sqlite::SqliteConnectOptions::new()
                .filename(&path)
                .create_if_missing(true),
        )
        .await
        .unwrap();
    super::migrator_before(before)
        .await
        .unwrap()
        .run(&pool)
        .await
        .unwrap();
    (path, pool)
}

/// An alert stored before an alert kept its spin-rate margin apart (one `margin` column
/// in rpm), acknowledged then, reads back on opening with the margin and what its
/// acknowledgement covered both in rpm, and no angle measure.
#[tokio::test]
async fn an_older_databases_spin_rate_margins_move_to_their_own_columns() {
    let dir = tempfile::tempdir().unwrap();
    let (path, pool) = older_database(dir.path(), 16).await;
    sqlx::query(
        "INSERT INTO satellites (id, name, norad_id, inertia_x_kg_m2, inertia_y_kg_m2, \
         inertia_z_kg_m2, static_margin_x_m, static_margin_y_m, static_margin_z_m, \
         cross_section_m2, drag_coefficient, eddy_coefficient_m4_ohm, sun_aspect_min_deg, \
         sun_aspect_max_deg, pointing_tolerance_deg, spin_rate_tolerance_rpm, ref_a_m, ref_e, \
         ref_i_deg, ref_raan_deg, ref_argp_deg, ref_mean_anomaly_deg, reference_epoch_utc) \
         VALUES (1, 'SCD2', 25504, 11.06, 10.67, 13.0, 0, 0, 0.1, 1.5, 2.2, 217.8, 80, 100, \
         0.5, 0.5, 7139606.13, 0.00453, 24.96, 27.85, 299.48, 0, '2002-03-12T00:00:00')",
    )
    .execute(&pool)
    .await
    .unwrap();
    sqlx::query(
        "INSERT INTO alerts (satellite_id, kind, category, key, first_date, last_date, \
         constraint_text, margin, margin_unit, value, message, acknowledged_at, acknowledged_by, \
         acknowledged_first_date, acknowledged_measure) VALUES (1, 'unmarked_jump', 'data', \
         '2002-03-15', '2002-03-15', '2002-03-15', '|ΔW| <= 0.5 rpm/day', 0.15, 'rpm', 0.65, \
         'SCD2: W jumped', '2002-03-16T02:10:00Z', 'night-operator', '2002-03-15', 0.15)",
    )
    .execute(&pool)
    .await
    .unwrap();
    pool.close().await;

    let store = Store::open(&path).await.unwrap();
    let alert = &store.list_alerts(false, Some("SCD2")).await.unwrap()[0];
    assert_eq!((alert.margin_deg, alert.margin_rpm), (None, Some(0.15)));
    assert_eq!(
        (alert.acknowledged_measure, alert.acknowledged_margin_rpm),
        (None, Some(0.15))
    );
    store.close().await;
}

/// A database written before satellites had an international designator (migrations
/// 0001–0010, before a NORAD id was one satellite's) gets SCD2's on opening, found by its
/// NORAD id whatever its name; two satellites sharing SCD1's NORAD id are not told apart
/// and get none, nor does a satellite of another NORAD id or of none.
#[tokio::test]
async fn an_older_database_gets_the_bundled_designators_by_norad_id() {
    let dir = tempfile::tempdir().unwrap();
    let (path, pool) = older_database(dir.path(), 11).await;
    for (id, name, norad_id) in [
        (1, "SCD1", Some(22490)),
        (2, "SCD1-copy", Some(22490)),
        (3, "SCD2-ops", Some(25504)),
        (4, "MYSAT", Some(12345)),
        (5, "UNLISTED", None),
    ] {
        sqlx::query(
            "INSERT INTO satellites (id, name, norad_id, inertia_x_kg_m2, inertia_y_kg_m2, \
             inertia_z_kg_m2, static_margin_x_m, static_margin_y_m, static_margin_z_m, \
             cross_section_m2, drag_coefficient, eddy_coefficient_m4_ohm, sun_aspect_min_deg, \
             sun_aspect_max_deg, pointing_tolerance_deg, spin_rate_tolerance_rpm, ref_a_m, ref_e, \
             ref_i_deg, ref_raan_deg, ref_argp_deg, ref_mean_anomaly_deg, reference_epoch_utc) \
             VALUES (?, ?, ?, 11.06, 10.67, 13.0, 0, 0, 0.1, 1.5, 2.2, 217.8, 60, 90, 0.5, 0.5, \
             7139606.13, 0.00453, 24.96, 27.85, 299.48, 0, '1993-08-31T00:00:00')",
        )
        .bind(id)
        .bind(name)
        .bind(norad_id)
        .execute(&pool)
        .await
        .unwrap();
    }
    pool.close().await;

    let store = Store::open(&path).await.unwrap();
    let designators: Vec<(String, Option<String>)> = store
        .list_satellites()
        .await
        .unwrap()
        .into_iter()
        .map(|s| (s.name, s.international_designator))
        .collect();
    assert_eq!(
        designators,
        [
            ("MYSAT".to_owned(), None),
            ("SCD1".to_owned(), None),
            ("SCD1-copy".to_owned(), None),
            ("SCD2-ops".to_owned(), Some("1998-060A".to_owned())),
            ("UNLISTED".to_owned(), None),
        ]
    );
    store.close().await;
}

/// A satellite's international designator is stored, read back, changed and cleared
/// with the satellite; the bundled SCD1 has its own from the first start, and no other
/// satellite may take it.
#[tokio::test]
async fn a_satellite_keeps_its_international_designator() {
    let (_dir, store) = store_with_scd1().await;
    let mut scd1 = store.get_satellite("SCD1").await.unwrap();
    assert_eq!(scd1.international_designator.as_deref(), Some("1993-009B"));
    let mut spare = scd1.clone();
    spare.name = "SPARE".into();
    spare.norad_id = None;
    match store.create_satellite(&spare).await {
        Err(StoreError::InternationalDesignatorTaken { designator, holder }) => {
            assert_eq!(
                (designator.as_str(), holder.as_str()),
                ("1993-009B", "SCD1")
            );
        }
        other => panic!("expected InternationalDesignatorTaken, got {other:?}"),
    }
    spare.international_designator = None;
    store.create_satellite(&spare).await.unwrap();
    assert_eq!(store.get_satellite("SPARE").await.unwrap(), spare);
    let mut taking = spare.clone();
    taking.international_designator = Some("1993-009B".into());
    assert!(matches!(
        store.update_satellite("SPARE", &taking).await,
        Err(StoreError::InternationalDesignatorTaken { holder, .. }) if holder == "SCD1"
    ));
    spare.international_designator = Some("2099-123ABC".into());
    store.update_satellite("SPARE", &spare).await.unwrap();
    assert_eq!(store.get_satellite("SPARE").await.unwrap(), spare);
    scd1.international_designator = None;
    store.update_satellite("SCD1", &scd1).await.unwrap();
    assert_eq!(
        store
            .get_satellite("SCD1")
            .await
            .unwrap()
            .international_designator,
        None
    );
    let bypass = sqlx::query(
        "UPDATE satellites SET international_designator = '93009B' WHERE name = 'SPARE'",
    )
    .execute(&store.pool)
    .await;
    assert!(
        bypass.is_err(),
        "the CHECK refuses a designator's short form"
    );
    store.close().await;
}

/// A write SQLite refuses as read-only (`SQLITE_READONLY`: the database or the `-shm`
/// file beside it not writable) at open is the clear "cannot be opened for writing"
/// refusal naming the `-wal` and `-shm` files, not SQLite's raw text.
#[tokio::test]
async fn a_read_only_refusal_at_open_names_the_database_its_wal_and_shm_files() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("db.sqlite");
    Store::open(&path).await.unwrap().close().await;
    let options = SqliteConnectOptions::new().filename(&path).read_only(true);
    let pool = SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(options)
        .await
        .unwrap();
    let refused = sqlx::query("INSERT INTO app_meta (key, value) VALUES ('k', 'v')")
        .execute(&pool)
        .await
        .unwrap_err();
    pool.close().await;
    let refused = StoreError::from(refused);
    assert!(
        refused.to_string().contains("readonly"),
        "SQLite's read-only refusal: {refused}"
    );
    let cause = sqlite_cannot_write(&refused).expect("SQLITE_READONLY is a file not writable");
    let e = StoreError::CannotOpen {
        path: path.clone(),
        folder: dir.path().to_owned(),
        cause,
    };
    let text = e.to_string();
    for named in [
        "db.sqlite-wal",
        "db.sqlite-shm",
        "cannot be opened for writing",
    ] {
        assert!(text.contains(named), "{text}");
    }
    assert!(
        sqlite_cannot_write(&StoreError::Corrupt("x".into())).is_none(),
        "another error is left as it is"
    );
}

/// A satellite without a NORAD id takes the element sets of one object: an upload mixing
/// two objects is refused naming the first set of the other, and so is a later upload of
/// another object than its stored sets'; one object's sets are taken.
#[tokio::test]
async fn a_satellite_without_a_norad_id_takes_the_sets_of_one_object() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("t.db")).await.unwrap();
    let mut sat = crate::bundled::satellite("SCD1").unwrap();
    sat.name = "MYSAT".into();
    sat.norad_id = None;
    sat.international_designator = None;
    store.create_satellite(&sat).await.unwrap();
    // ISS (25544) and the SGP4 verification set 06251.
    let iss = "1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\n\
               2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n";
    let other = "1 06251U 62025E   06176.82412014  .00008885  00000-0  12808-3 0  3985\n\
                 2 06251  58.0579  54.0425 0030035 139.1568 221.1854 15.56387291  6774\n";
    let parse =
        |t: &str| crate::elements::parse(t, crate::elements::ElementFormat::Tle, "t").unwrap();
    let mixed = [parse(iss), parse(other)].concat();
    let err = store.put_element_sets("MYSAT", &mixed).await.unwrap_err();
    assert!(
        matches!(
            err,
            StoreError::ElementSetsOfSeveralObjects {
                set: 2,
                set_norad_id: 6251,
                object_norad_id: 25544,
                stored: false
            }
        ),
        "{err}"
    );
    assert!(store.list_element_sets("MYSAT").await.unwrap().is_empty());
    store.put_element_sets("MYSAT", &parse(iss)).await.unwrap();
    let err = store
        .put_element_sets("MYSAT", &parse(other))
        .await
        .unwrap_err();
    assert!(
        matches!(
            err,
            StoreError::ElementSetsOfSeveralObjects {
                set: 1,
                object_norad_id: 25544,
                stored: true,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("its stored sets'"), "{err}");
    assert_eq!(store.list_element_sets("MYSAT").await.unwrap().len(), 1);
    // One set per epoch in an upload: the same set twice is taken once (replacing the
    // stored one); two different sets of one epoch are refused, nothing written.
    let twice = [parse(iss), parse(iss)].concat();
    let written = store.put_element_sets("MYSAT", &twice).await.unwrap();
    assert_eq!(
        (written.inserted, written.replaced, written.repeated),
        (0, 1, 1)
    );
    let mut other_elements = parse(iss);
    other_elements[0].elements.inclination = 51.7;
    let differing = [parse(iss), other_elements].concat();
    let err = store
        .put_element_sets("MYSAT", &differing)
        .await
        .unwrap_err();
    assert!(
        matches!(
            err,
            StoreError::ElementSetEpochTwice {
                set: 2,
                first: 1,
                ..
            }
        ),
        "{err}"
    );
    assert_eq!(store.list_element_sets("MYSAT").await.unwrap().len(), 1);
}
