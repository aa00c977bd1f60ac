//! The nightly job runner on a temporary SQLite database loaded with the bundled SCD1/SCD2
//! data (seed 001 Tables 1 and 2): idempotency, crash recovery, failing-satellite
//! isolation, the θ'-band and missing-day alerts, scoring by lead time, products, and the
//! scheduler started as `serve` starts it.

use crate::support::dates::{date as d, utc};
use spinaxis::domain::DailyRecord;
use spinaxis::jobs::runner::{NightlyConfig, NightlyRunner, RunOutcome, Trigger};
use spinaxis::jobs::schedule::{Clock, ManualClock};
use spinaxis::jobs::settings::JobSettings;
use spinaxis::predict::Mode;
use spinaxis::store::jobs::{
    Claim, JobStatus, JobsTable, Lease, NightlyJobRequest, NightlyOutputs,
};
use spinaxis::store::{OnConflict, Store};

struct Env {
    _dir: tempfile::TempDir,
    products: std::path::PathBuf,
    store: Store,
}

async fn env() -> Env {
    let dir = tempfile::tempdir().unwrap();
    let settings = spinaxis::config::Settings::for_db(dir.path().join("jobs.db"));
    let store = spinaxis::api::open_store(&settings).await.unwrap();
    let products = dir.path().join("products");
    Env {
        _dir: dir,
        products,
        store,
    }
}

impl Env {
    fn runner(&self) -> NightlyRunner {
        self.runner_with(|_| {})
    }

    /// The job's mechanics (idempotency, recovery, scoring, alerts, products) do not
    /// depend on the model; these tests run `seed001` (sub-millisecond per run) and
    /// `the_default_nightly_model_is_combined_and_fits_before_each_day` covers the default.
    fn runner_with(&self, edit: impl FnOnce(&mut NightlyConfig)) -> NightlyRunner {
        let mut config = NightlyConfig {
            products_dir: Some(self.products.clone()),
            model: spinaxis::model::ModelKind::Seed001,
            ..NightlyConfig::default()
        };
        edit(&mut config);
        NightlyRunner::new(self.store.clone(), config)
    }

    async fn counts(&self) -> Vec<i64> {
        let mut out = Vec::new();
        for t in [
            JobsTable::Jobs,
            JobsTable::PredictionRuns,
            JobsTable::ForecastPoints,
            JobsTable::ForecastScores,
            JobsTable::Alerts,
            JobsTable::Products,
        ] {
            out.push(self.store.count_rows(t).await.unwrap());
        }
        out
    }
}

/// SCD1's bundled records (24 Jul – 1 Sep 1993) moved to end on 12 Mar 2002, the last day
/// of SCD2's: both satellites current on the nights of March 2002, as for the job's
/// mechanics a control room flying both at once would see (the moved records' θ' no
/// longer agrees with the Sun of their new dates; these tests do not look at it).
async fn scd1_moved_to_2002(e: &Env) {
    let records = e.store.list_records("SCD1", None, None).await.unwrap();
    let last = records.last().unwrap().date;
    let shift = d("2002-03-12") - last;
    for r in &records {
        e.store.delete_record("SCD1", r.date).await.unwrap();
    }
    let moved: Vec<DailyRecord> = records
        .into_iter()
        .map(|mut r| {
            r.date += shift;
            r
        })
        .collect();
    e.store
        .import_records("SCD1", &moved, "test", OnConflict::Error)
        .await
        .unwrap();
}

/// A process of this host that no longer exists: a pid above the kernel's maximum.
const GONE_OWNER: &str = "{host}:4294967294:1:0";

fn gone_owner() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .unwrap_or_else(|_| "localhost".into());
    GONE_OWNER.replace("{host}", &host)
}

/// A lease held by a process on another host (cannot be checked) for `lease_s` seconds.
fn other_host(lease_s: i64) -> Lease {
    Lease {
        owner: "another-host:1234:5678:0".into(),
        lease_s,
    }
}

/// `date`'s nightly job row claimed by the process of `lease` as `trigger` (`force`:
/// over a succeeded row; `taking_over`: the owner it takes the row from), as an
/// interrupted attempt of a process that did not store what it ran leaves it; the claim
/// must be granted.
async fn claimed(
    e: &Env,
    date: &str,
    trigger: &str,
    force: bool,
    lease: &Lease,
    taking_over: Option<&str>,
) -> spinaxis::store::jobs::Job {
    claimed_asking(e, date, trigger, force, lease, taking_over, None).await
}

/// As [`claimed`], the attempt asked to run `request` (what a runner's claim stores).
async fn claimed_asking(
    e: &Env,
    date: &str,
    trigger: &str,
    force: bool,
    lease: &Lease,
    taking_over: Option<&str>,
    request: Option<&NightlyJobRequest>,
) -> spinaxis::store::jobs::Job {
    match e
        .store
        .claim_job(
            "nightly",
            d(date),
            trigger,
            force,
            lease,
            taking_over,
            request,
        )
        .await
        .unwrap()
    {
        Claim::Claimed(job) => job,
        other => panic!("expected the claim of {date} to be granted, got {other:?}"),
    }
}

/// The nightly job of `date` with the model chosen by track record: `satellite`'s part
/// of its summary.
async fn night_by_track_record(e: &Env, date: &str, satellite: &str) -> serde_json::Value {
    let job = night_by(
        &e.runner_with(|c| c.model_by_track_record = true),
        date,
        Trigger::Cli,
    )
    .await;
    job.summary.as_ref().unwrap()["satellites"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["satellite"] == satellite)
        .cloned()
        .unwrap_or_else(|| panic!("no {satellite} in {:?}", job.summary))
}

/// `satellite`'s latest succeeded daily-update run, with its rows (there must be one).
async fn latest_daily_run(e: &Env, satellite: &str) -> spinaxis::store::StoredRun {
    e.store
        .latest_run(satellite, Mode::DailyUpdate)
        .await
        .unwrap()
        .unwrap_or_else(|| panic!("no daily-update run of {satellite}"))
}

/// `satellite`'s active alerts of `kind`.
async fn open_alerts(e: &Env, satellite: &str, kind: &str) -> Vec<spinaxis::store::jobs::Alert> {
    e.store
        .list_alerts(true, Some(satellite))
        .await
        .unwrap()
        .into_iter()
        .filter(|a| a.kind == kind)
        .collect()
}

/// The first and last days of `satellite`'s active `missing_record` alerts.
async fn gaps(e: &Env, satellite: &str) -> Vec<(chrono::NaiveDate, chrono::NaiveDate)> {
    open_alerts(e, satellite, "missing_record")
        .await
        .into_iter()
        .map(|a| (a.first_date, a.last_date))
        .collect()
}

/// The nightly job of `date` (`force`: again in place) with the runner of the tests
/// (`seed001`), from the command line; it must run.
async fn night(e: &Env, date: &str, force: bool) -> spinaxis::store::jobs::Job {
    ran(e
        .runner()
        .run(d(date), Trigger::Cli, force, &spinaxis::work::Work::new())
        .await
        .unwrap())
}

/// The night of `date` (forced or not) run by the tests' runner with `edit` applied to
/// its settings.
async fn night_with(
    e: &Env,
    date: &str,
    force: bool,
    edit: impl FnOnce(&mut NightlyConfig),
) -> spinaxis::store::jobs::Job {
    night_on(e, d(date), force, edit).await
}

/// [`night_with`] for a date given as a date.
async fn night_on(
    e: &Env,
    date: chrono::NaiveDate,
    force: bool,
    edit: impl FnOnce(&mut NightlyConfig),
) -> spinaxis::store::jobs::Job {
    ran(e
        .runner_with(edit)
        .run(date, Trigger::Cli, force, &spinaxis::work::Work::new())
        .await
        .unwrap())
}

/// The night of `date` run by `runner`, started by `trigger` (not forced).
async fn night_by(
    runner: &NightlyRunner,
    date: &str,
    trigger: Trigger,
) -> spinaxis::store::jobs::Job {
    ran(runner
        .run(d(date), trigger, false, &spinaxis::work::Work::new())
        .await
        .unwrap())
}

/// The night of `date` asked again without `force` by the tests' runner: it must not
/// run (the date's job had succeeded); the job it left as it was.
async fn not_run_again(e: &Env, date: &str) -> spinaxis::store::jobs::Job {
    match e
        .runner()
        .run(d(date), Trigger::Cli, false, &spinaxis::work::Work::new())
        .await
        .unwrap()
    {
        RunOutcome::AlreadySucceeded(j) => j,
        other => panic!("expected the succeeded job left as it was, got {other:?}"),
    }
}

fn ran(outcome: RunOutcome) -> spinaxis::store::jobs::Job {
    match outcome {
        RunOutcome::Ran(job) => job,
        other => panic!("expected the job to run, got {other:?}"),
    }
}

#[tokio::test]
async fn running_twice_for_a_date_duplicates_nothing() {
    let e = env().await;
    let job = night(&e, "2002-03-13", false).await;
    assert_eq!(job.status, JobStatus::Succeeded, "{:?}", job.error);
    // SCD1's bundled records end on 1 Sep 1993: stale on 13 Mar 2002, no runs or products
    // are computed for it
    let error = job.error.clone().unwrap_or_default();
    assert!(
        error.starts_with("1 of 2 satellites stale: SCD1: "),
        "{error}"
    );
    let before = e.counts().await;
    // 1 job; SCD2's 2 modes' runs; 2 × 7 forecast days; 2 products (AEM, CSV)
    assert_eq!(before[0], 1);
    assert_eq!(before[1], 2);
    assert_eq!(before[2], 14);
    assert_eq!(before[5], 2);
    // again, not forced: nothing runs
    let j = not_run_again(&e, "2002-03-13").await;
    assert_eq!((j.id, j.attempts), (job.id, 1));
    assert_eq!(e.counts().await, before);
    // forced: runs again in place — same row, same counts; its attempts count again from
    // 1 (the attempts since the night last ended, which bound its crash recovery)
    let again = ran(e
        .runner()
        .run(
            d("2002-03-13"),
            Trigger::Api,
            true,
            &spinaxis::work::Work::new(),
        )
        .await
        .unwrap());
    assert_eq!(
        (again.id, again.attempts, again.status),
        (job.id, 1, JobStatus::Succeeded)
    );
    assert_eq!(again.trigger, "api");
    assert_eq!(e.counts().await, before);
    // and the latest runs are the re-run's
    let summary = again.summary.unwrap();
    let ids: Vec<i64> = summary["satellites"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|s| {
            s["run_ids"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| p[1].as_i64().unwrap())
        })
        .collect();
    let latest = latest_daily_run(&e, "SCD2").await;
    assert!(ids.contains(&latest.header.id));
}

/// A night counts as done only when every active satellite has run for its date: a
/// satellite created after the night succeeded (an operations database started empty,
/// its satellites added the next morning) makes the next run of that date, without
/// `force`, run it, not answer "succeeded earlier".
#[tokio::test]
async fn a_satellite_added_after_its_night_succeeded_is_run_by_the_next_run_of_that_date() {
    let e = env().await;
    let first = night(&e, "2002-03-13", false).await;
    assert_eq!(first.status, JobStatus::Succeeded, "{:?}", first.error);
    assert_eq!(outcome_names(&first), ["SCD1", "SCD2"]);
    copy_of_scd1(&e, "MYSAT", |_| {}).await;
    // SCD1's records: stale on the date, an outcome like any other.
    let records = e.store.list_records("SCD1", None, None).await.unwrap();
    e.store
        .import_records("MYSAT", &records, "test", OnConflict::Error)
        .await
        .unwrap();
    let again = night(&e, "2002-03-13", false).await;
    assert_eq!(again.id, first.id);
    assert_eq!(outcome_names(&again), ["MYSAT", "SCD1", "SCD2"]);
    let mysat = again.summary.as_ref().unwrap()["satellites"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["satellite"] == "MYSAT")
        .cloned()
        .unwrap();
    assert_eq!(mysat["status"], "stale", "{mysat}");
    // Now every active satellite has run: the date is done.
    assert_eq!(not_run_again(&e, "2002-03-13").await.id, first.id);
}

#[tokio::test]
async fn a_job_left_running_by_a_crash_is_recovered_at_start_up() {
    let e = env().await;
    // a process on another host claims the job: within its lease it may still be alive,
    // and a process starting now leaves it alone
    let live = claimed(&e, "1993-09-02", "schedule", false, &other_host(120), None).await;
    assert_eq!(live.status, JobStatus::Running);
    assert!(
        e.runner()
            .recover_interrupted(&spinaxis::work::Work::new())
            .await
            .unwrap()
            .is_empty()
    );
    // a process of this host claims it (taking it over as the earlier owner's gone,
    // as the test says) and dies before finishing it: recovered at once, no lease wait
    let gone = gone_owner();
    let lease = Lease {
        owner: gone.clone(),
        lease_s: 3600,
    };
    let crashed = claimed(
        &e,
        "1993-09-02",
        "schedule",
        false,
        &lease,
        Some("another-host:1234:5678:0"),
    )
    .await;
    assert_eq!(crashed.owner.as_deref(), Some(gone.as_str()));
    let recovered = e
        .runner()
        .recover_interrupted(&spinaxis::work::Work::new())
        .await
        .unwrap();
    assert_eq!(recovered.len(), 1);
    let job = &recovered[0];
    assert_eq!(
        (job.id, job.attempts, job.trigger.as_str()),
        (crashed.id, 3, "recovery")
    );
    // SCD2 has no record up to 1993: it fails, SCD1 succeeds, so the job succeeds
    assert_eq!(job.status, JobStatus::Succeeded);
    let reason = job.summary.as_ref().unwrap()["recovered_from"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(reason.starts_with("interrupted"), "{reason}");
    // the crashed attempt's settings are unknown: re-run with the recovering process's,
    // for every active satellite, and its row now says what that re-run was asked
    assert!(reason.contains("settings were not stored"), "{reason}");
    assert_eq!(outcome_names(job), ["SCD1", "SCD2"]);
    let asked = job
        .request
        .as_ref()
        .expect("the re-run's request is stored");
    assert_eq!(
        (asked.satellite.as_deref(), asked.model, asked.horizon_days),
        (None, spinaxis::model::ModelKind::Seed001, 7)
    );
    assert_eq!(
        e.store.get_job(crashed.id).await.unwrap().status,
        JobStatus::Succeeded
    );
    assert_eq!(e.store.count_rows(JobsTable::Jobs).await.unwrap(), 1);
}

/// The satellites of a job's summary, in its order.
fn outcome_names(job: &spinaxis::store::jobs::Job) -> Vec<String> {
    job.summary.as_ref().unwrap()["satellites"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["satellite"].as_str().unwrap().to_owned())
        .collect()
}

/// A night of SCD1 alone asked with settings other than the tests' runner's: model
/// `persistence` with `trend` scored beside it, 12 forecast days, 20 days of history, its
/// own products folder and originator.
fn scd1_alone_asked(products_dir: std::path::PathBuf) -> NightlyJobRequest {
    NightlyJobRequest {
        satellite: Some("SCD1".into()),
        model: spinaxis::model::ModelKind::Persistence,
        model_by_track_record: false,
        candidate_models: vec![spinaxis::model::ModelKind::Trend],
        horizon_days: 12,
        stale_after_days: 25,
        history_days: 20,
        products_dir: Some(products_dir),
        originator: "INPE-CCS".into(),
    }
}

/// `request`'s night of 1993-09-02 claimed by a process of this host that died before
/// finishing it, then recovered by a start of the tests' runner (model `seed001`, 7
/// forecast days, 30 days of history, its own products folder): the recovered row.
async fn recovered_after_a_crash(
    e: &Env,
    request: &NightlyJobRequest,
) -> spinaxis::store::jobs::Job {
    let lease = Lease {
        owner: gone_owner(),
        lease_s: 3600,
    };
    let crashed = claimed_asking(e, "1993-09-02", "cli", false, &lease, None, Some(request)).await;
    assert_eq!(crashed.request.as_ref(), Some(request));
    let recovered = e
        .runner()
        .recover_interrupted(&spinaxis::work::Work::new())
        .await
        .unwrap();
    assert_eq!(recovered.len(), 1);
    let job = recovered[0].clone();
    assert_eq!(
        (job.id, job.attempts, job.trigger.as_str()),
        (crashed.id, 2, "recovery")
    );
    job
}

#[tokio::test]
async fn a_one_satellite_night_left_by_a_crash_is_recovered_as_it_was_asked() {
    let e = env().await;
    let asked_products = e._dir.path().join("asked-products");
    let asked = scd1_alone_asked(asked_products.clone());
    let job = recovered_after_a_crash(&e, &asked).await;
    // SCD1 alone ran again (SCD2, active, has not run for the date: the job is failed
    // saying so, as a night of one satellite is)
    assert_eq!(outcome_names(&job), ["SCD1"]);
    assert_eq!(job.status, JobStatus::Failed);
    let error = job.error.clone().unwrap_or_default();
    assert!(error.contains("not run for this date yet: SCD2"), "{error}");
    assert_eq!(
        job.summary.as_ref().unwrap()["not_run"],
        serde_json::json!(["SCD2"])
    );
    let reason = job.summary.as_ref().unwrap()["recovered_from"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        reason.starts_with("interrupted")
            && reason.contains("re-run with the night's stored settings: SCD1 only, model persistence, candidate models trend, horizon 12 days"),
        "{reason}"
    );
    // with the night's model, horizon, history, products folder and originator
    let scd1 = &job.summary.as_ref().unwrap()["satellites"][0];
    assert_eq!(scd1["status"], "succeeded", "{scd1}");
    assert_eq!(scd1["model"], "persistence", "{scd1}");
    assert_eq!(scd1["candidates"][0]["model"], "trend", "{scd1}");
    assert_eq!(scd1["record_age_days"], 1, "{scd1}");
    assert_eq!(scd1["forecast_days"], 12, "{scd1}");
    let latest: chrono::NaiveDate = serde_json::from_value(scd1["latest_record"].clone()).unwrap();
    let from: chrono::NaiveDate = serde_json::from_value(scd1["from"].clone()).unwrap();
    assert!(
        (latest - from).num_days() <= i64::from(asked.history_days),
        "runs from {from} to {latest}: more than the night's {} days of history",
        asked.history_days
    );
    let run = latest_daily_run(&e, "SCD1").await;
    assert_eq!(
        (run.header.model.as_str(), run.header.horizon_days),
        ("persistence", 12)
    );
    let aem = std::fs::read_to_string(asked_products.join("SCD1/latest.aem")).unwrap();
    assert!(aem.contains("ORIGINATOR = INPE-CCS"), "{aem}");
    assert!(
        !e.products.join("SCD1").exists(),
        "the recovering runner's own products folder got the night's files"
    );
    // the lease is the recovering process's; the re-run's claim stored the same request,
    // so a crash of the recovery is recovered the same way again
    assert_eq!(
        job.owner.as_deref(),
        Some(spinaxis::jobs::instance::current())
    );
    assert_eq!(job.request.as_ref(), Some(&asked));
}

#[tokio::test]
async fn a_recovered_night_whose_products_folder_cannot_be_written_fails_that_satellite() {
    let e = env().await;
    // the night's products folder is now under a file: it cannot be made again
    let blocked = e._dir.path().join("a-file");
    std::fs::write(&blocked, "not a folder").unwrap();
    let job = recovered_after_a_crash(&e, &scd1_alone_asked(blocked.join("products"))).await;
    let scd1 = &job.summary.as_ref().unwrap()["satellites"][0];
    assert_eq!(
        (scd1["satellite"].as_str(), scd1["status"].as_str()),
        (Some("SCD1"), Some("failed")),
        "{scd1}"
    );
    let error = scd1["error"].as_str().unwrap_or_default();
    assert!(
        error.contains("its night is stored, but its product files were not written"),
        "{error}"
    );
    // the night itself is stored, with its own settings
    let run = latest_daily_run(&e, "SCD1").await;
    assert_eq!(
        (run.header.model.as_str(), run.header.horizon_days),
        ("persistence", 12)
    );
}

/// Forced re-runs of a night that succeeded (after a corrected record, as README advises)
/// do not use up its crash recovery: attempts count again from 1 after a night ends, so a
/// crash of the third forced re-run is recovered, not failed for good.
#[tokio::test]
async fn forced_re_runs_of_a_finished_night_leave_its_crash_recovery_whole() {
    let e = env().await;
    for _ in 0..3 {
        let job = claimed(&e, "1993-09-02", "api", true, &other_host(30), None).await;
        assert_eq!(job.attempts, 1, "{job:?}");
        e.store
            .finish_job(job.id, JobStatus::Succeeded, None, &serde_json::json!({}))
            .await
            .unwrap();
    }
    // the next forced re-run is interrupted by a crash of its process
    let crashed = claimed(&e, "1993-09-02", "api", true, &other_host(-1), None).await;
    assert_eq!(crashed.attempts, 1);
    let recovered = e
        .runner()
        .recover_interrupted(&spinaxis::work::Work::new())
        .await
        .unwrap();
    assert_eq!(recovered.len(), 1);
    assert_eq!(
        (recovered[0].trigger.as_str(), recovered[0].attempts),
        ("recovery", 2),
        "{:?}",
        recovered[0]
    );
    assert_ne!(recovered[0].status, JobStatus::Failed, "{:?}", recovered[0]);
}

#[tokio::test]
async fn a_job_interrupted_too_often_is_marked_failed_with_a_reason() {
    let e = env().await;
    for _ in 0..3 {
        // three attempts that never finished
        claimed(&e, "1993-09-02", "schedule", true, &other_host(-1), None).await;
    }
    let recovered = e
        .runner()
        .recover_interrupted(&spinaxis::work::Work::new())
        .await
        .unwrap();
    assert_eq!(recovered.len(), 1);
    assert_eq!(recovered[0].status, JobStatus::Failed);
    assert_eq!(recovered[0].attempts, 3);
    let error = recovered[0].error.clone().unwrap();
    assert!(
        error.contains("interrupted") && error.contains("not re-run after 3 attempts"),
        "{error}"
    );
    // Failed as a whole, no satellite has an outcome: `/metrics`' failed-satellite count,
    // the one operators alert on, counts every active satellite (SCD1 and SCD2).
    let latest = e.store.metrics().await.unwrap().latest_nightly.unwrap();
    assert_eq!(latest.status, "failed");
    assert_eq!(latest.failed_satellites(), 2);
}

/// Stores a satellite `name` with SCD1's parameters (`edit` applied), without SCD1's
/// NORAD id and designator (which another satellite may not hold) and without records.
async fn copy_of_scd1(e: &Env, name: &str, edit: impl FnOnce(&mut spinaxis::domain::Satellite)) {
    let mut sat = e.store.get_satellite("SCD1").await.unwrap();
    sat.name = name.into();
    sat.norad_id = None;
    sat.international_designator = None;
    edit(&mut sat);
    e.store.create_satellite(&sat).await.unwrap();
}

#[tokio::test]
async fn a_failing_satellite_does_not_stop_the_others() {
    let e = env().await;
    // a copy of SCD1 whose records are dated 2010, where there is no space weather: its
    // engine runs fail (MissingSpaceWeather); SCD1 and SCD2 must still be run after it
    // (their latest records are years before the job's date: they are stale)
    copy_of_scd1(&e, "SCD1-2010", |_| {}).await;
    let shifted: Vec<DailyRecord> = e
        .store
        .list_records("SCD1", None, None)
        .await
        .unwrap()
        .into_iter()
        .map(|mut r| {
            r.date = r.date.with_year(2010).unwrap();
            r
        })
        .collect();
    e.store
        .import_records("SCD1-2010", &shifted, "test", OnConflict::Error)
        .await
        .unwrap();

    let job = night(&e, "2010-09-02", false).await;
    // no satellite is current: the job failed
    assert_eq!(job.status, JobStatus::Failed);
    let error = job.error.clone().unwrap();
    assert!(
        error.starts_with("1 of 3 satellites failed: SCD1-2010: ")
            && error.contains("; 2 of 3 satellites stale: SCD1: "),
        "{error}"
    );
    let summary = job.summary.unwrap();
    assert_eq!(
        (
            summary["succeeded"].as_u64(),
            summary["failed"].as_u64(),
            summary["stale"].as_u64()
        ),
        (Some(0), Some(1), Some(2))
    );
    let by_name = |name: &str| {
        summary["satellites"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["satellite"] == name)
            .unwrap()
            .clone()
    };
    let failed = by_name("SCD1-2010");
    assert_eq!(failed["status"], "failed");
    assert!(
        failed["error"].as_str().unwrap().contains("space weather"),
        "{failed}"
    );
    // what was known when it failed: the records it had and the model it tried, and why
    assert_eq!(
        (
            &failed["latest_record"],
            &failed["record_age_days"],
            &failed["model"],
            &failed["model_choice"]["basis"],
        ),
        (
            &serde_json::json!("2010-09-01"),
            &serde_json::json!(1),
            &serde_json::json!("seed001"),
            &serde_json::json!("explicit"),
        ),
        "{failed}"
    );
    for stale in ["SCD1", "SCD2"] {
        assert_eq!(by_name(stale)["status"], "stale");
        assert_eq!(by_name(stale)["run_ids"], serde_json::json!([]));
        assert!(
            e.store
                .latest_product(stale, "aem")
                .await
                .unwrap()
                .is_none()
        );
    }
    assert!(
        e.store
            .latest_product("SCD1-2010", "aem")
            .await
            .unwrap()
            .is_none()
    );

    // every satellite failing fails the job
    let none = night(&e, "1990-01-01", false).await;
    assert_eq!(none.status, JobStatus::Failed);
    assert!(none.error.unwrap().starts_with("3 of 3 satellites failed"));
}

use chrono::Datelike;

#[tokio::test]
async fn predicted_sun_aspect_leaving_the_band_raises_an_alert() {
    let e = env().await;
    // Constructed case: SCD2's forecast after its last record of 12 Mar 2002 (θ' = 89.86°
    // there, seed 001 Table 2; predicted to rise by ~0.17°/day as the Sun moves) stays in
    // the real 80–100° band, so the band's top is lowered to 90.5° for this test.
    let mut sat = e.store.get_satellite("SCD2").await.unwrap();
    sat.sun_aspect_max_deg = 90.5;
    e.store.update_satellite("SCD2", &sat).await.unwrap();
    night(&e, "2002-03-13", false).await;

    let run = latest_daily_run(&e, "SCD2").await;
    let forecast: Vec<_> = run
        .rows
        .iter()
        .filter(|r| r.date > d("2002-03-12"))
        .collect();
    let outside: Vec<_> = forecast
        .iter()
        .filter(|r| r.sun_aspect_deg > 90.5)
        .collect();
    assert!(
        !outside.is_empty() && outside.len() < forecast.len(),
        "the constructed case must cross the edge"
    );
    let worst = outside
        .iter()
        .map(|r| r.sun_aspect_deg - 90.5)
        .fold(0.0, f64::max);

    let alerts = e.store.list_alerts(true, Some("SCD2")).await.unwrap();
    let band: Vec<_> = alerts
        .iter()
        .filter(|a| a.kind == "sun_aspect_out_of_band")
        .collect();
    assert_eq!(band.len(), 1, "{alerts:?}");
    let a = band[0];
    assert_eq!(a.category, "constraint");
    // θ' crosses the edge during the day before the first day predicted outside (the
    // run has that day's row, inside the band).
    let day_before = outside[0].date.pred_opt().unwrap();
    assert!(
        run.rows
            .iter()
            .any(|r| r.date == day_before && r.sun_aspect_deg <= 90.5)
    );
    assert_eq!(a.first_date, day_before);
    assert!(
        a.message.contains(&format!("on {day_before} near ")),
        "{}",
        a.message
    );
    assert!((a.margin_deg.unwrap() - worst).abs() < SAME_COMPUTATION_TOL);
    assert!(a.constraint.contains("90.5"), "{}", a.constraint);
    assert!(a.active);
    // SCD1's forecast stays inside its 60–90° band
    assert!(
        e.store
            .list_alerts(true, Some("SCD1"))
            .await
            .unwrap()
            .iter()
            .all(|a| a.kind != "sun_aspect_out_of_band")
    );

    // the band restored, a re-run no longer predicts the violation: the alert resolves
    sat.sun_aspect_max_deg = 100.0;
    e.store.update_satellite("SCD2", &sat).await.unwrap();
    night(&e, "2002-03-13", true).await;
    let after = e.store.get_alert(a.id).await.unwrap();
    assert!(after.resolved_at.is_some() && !after.active);
}

/// The record a night's window starts from is judged by the band and the θ'
/// consistency rules too, though the run has no row of it: a satellite with one record,
/// its axis outside the band and its recorded θ' off the axis's, raises both alerts on
/// its first night.
#[tokio::test]
async fn the_record_a_night_starts_from_is_judged_by_the_band_and_consistency_rules() {
    let e = env().await;
    let mut first = e.store.list_records("SCD1", None, None).await.unwrap()[0].clone();
    // θ' of SCD1's first recorded axis is near 75° (seed 001 Table 1): the band's top
    // is lowered below it, and the record's own θ' is set 3° off it
    let axis_deg = spinaxis::predict::RecordSunAspect::of(&first).axis_sun_aspect_deg;
    first.sun_aspect_deg = Some(axis_deg - 3.0);
    copy_of_scd1(&e, "SCD1-FIRST", |sat| {
        sat.sun_aspect_max_deg = axis_deg - 1.0
    })
    .await;
    e.store
        .import_records("SCD1-FIRST", &[first.clone()], "test", OnConflict::Error)
        .await
        .unwrap();
    let next_day = first.date.succ_opt().unwrap();
    night_on(&e, next_day, false, |_| {}).await;
    let alerts = e.store.list_alerts(true, Some("SCD1-FIRST")).await.unwrap();
    let band = alerts
        .iter()
        .find(|a| a.kind == "sun_aspect_out_of_band")
        .unwrap_or_else(|| panic!("no band alert: {alerts:?}"));
    assert_eq!(band.first_date, first.date, "{}", band.message);
    assert!(
        band.message
            .contains("the latest record (1 record day(s) outside)"),
        "{}",
        band.message
    );
    let inconsistent = alerts
        .iter()
        .find(|a| a.kind == "record_sun_aspect_inconsistent")
        .unwrap_or_else(|| panic!("no consistency alert: {alerts:?}"));
    assert_eq!(inconsistent.first_date, first.date);
}

#[tokio::test]
async fn a_missing_day_raises_an_alert() {
    let e = env().await;
    night(&e, "1993-09-02", false).await;
    // SCD1's records are daily from 24 Jul to 1 Sep 1993: nothing missing
    assert!(open_alerts(&e, "SCD1", "missing_record").await.is_empty());
    // seed 001 Table 1, 3→4 Aug 1993: a 0.69° step unmarked as a manoeuvre
    let jumps = open_alerts(&e, "SCD1", "unmarked_jump").await;
    assert!(
        jumps.iter().any(|a| a.first_date == d("1993-08-04")),
        "{jumps:?}"
    );

    e.store
        .delete_record("SCD1", d("1993-08-10"))
        .await
        .unwrap();
    night(&e, "1993-09-02", true).await;
    let m = open_alerts(&e, "SCD1", "missing_record").await;
    assert_eq!(m.len(), 1, "{m:?}");
    assert_eq!(
        (m[0].first_date, m[0].last_date),
        (d("1993-08-10"), d("1993-08-10"))
    );
    assert_eq!(m[0].category, "data");
    assert!(
        m[0].message.contains("no record for 1993-08-10"),
        "{}",
        m[0].message
    );
    // the day the record of 2 Sep should be there but is not: a job for 4 Sep flags 2–3 Sep
    night(&e, "1993-09-04", false).await;
    let m = open_alerts(&e, "SCD1", "missing_record").await;
    assert!(
        m.iter()
            .any(|a| (a.first_date, a.last_date) == (d("1993-09-02"), d("1993-09-03"))),
        "{m:?}"
    );
}

/// How close a stored margin must be to the one computed from the records (the records
/// carry four decimals; the margins are read back as computed).
const JUMP_MARGIN_TOLERANCE: f64 = 1e-3;
/// One number computed by the same code on two paths (deg or rpm, as compared): equal up
/// to the rounding of its storage as text or REAL.
const SAME_COMPUTATION_TOL: f64 = 1e-9;

/// A record that breaks both SCD2's pointing tolerance (0.5°/day) and its spin-rate
/// tolerance (0.5 rpm/day) without being marked as a manoeuvre raises one
/// `unmarked_jump` alert that keeps both margins: the axis's in degrees and W's in rpm.
#[tokio::test]
async fn an_unmarked_jump_of_axis_and_spin_rate_keeps_both_margins() {
    let e = env().await;
    let records = [
        DailyRecord::axis_and_spin(d("2002-03-13"), 267.318, 57.229, 33.53),
        DailyRecord::axis_and_spin(d("2002-03-14"), 266.7962, 57.6612, 33.55),
        DailyRecord {
            sun_aspect_deg: Some(91.27),
            ..DailyRecord::axis_and_spin(d("2002-03-15"), 266.0, 58.3, 34.2)
        },
    ];
    e.store
        .import_records("SCD2", &records, "test", OnConflict::Error)
        .await
        .unwrap();
    night(&e, "2002-03-16", false).await;

    let alerts = e.store.list_alerts(true, Some("SCD2")).await.unwrap();
    let jumps: Vec<_> = alerts
        .iter()
        .filter(|a| a.kind == "unmarked_jump" && a.first_date == d("2002-03-15"))
        .collect();
    assert_eq!(jumps.len(), 1, "{alerts:?}");
    let jump = jumps[0];
    assert!(
        jump.message.contains("0.766°/day") && jump.message.contains("0.650 rpm/day"),
        "{}",
        jump.message
    );
    let margin_deg = jump.margin_deg.unwrap_or_else(|| panic!("{jump:?}"));
    let margin_rpm = jump.margin_rpm.unwrap_or_else(|| panic!("{jump:?}"));
    assert!(
        (margin_deg - 0.266).abs() < JUMP_MARGIN_TOLERANCE,
        "{jump:?}"
    );
    assert!(
        (margin_rpm - 0.150).abs() < JUMP_MARGIN_TOLERANCE,
        "{jump:?}"
    );
    // its value is the axis's change, and says so
    assert_eq!(jump.value_unit, Some("deg/day"), "{jump:?}");
    assert!(
        (jump.value.unwrap() - 0.766).abs() < JUMP_MARGIN_TOLERANCE,
        "{jump:?}"
    );
    // its measure is still the axis's margin
    let acked = e
        .store
        .acknowledge_alert(jump.id, "night-operator")
        .await
        .unwrap();
    assert_eq!(acked.acknowledged_measure, Some(margin_deg));
    assert_eq!(acked.margin_rpm, Some(margin_rpm));
    assert_eq!(acked.acknowledged_margin_rpm, Some(margin_rpm));
}

/// A record the daily-update prediction missed by more than SCD2's 0.5° is an alert of
/// its own, even where the record-to-record rule sees no jump: with 14 March 2002
/// missing, the axis of 15 March lies 0.57° from that of 13 March — 0.28° a day to the
/// record-to-record rule, inside its tolerance — and the prediction from 13 March
/// (`seed001`, the model of these tests, which turns SCD2's axis little in two days)
/// misses it by about that much.
#[tokio::test]
async fn a_record_the_prediction_missed_beyond_the_precision_raises_an_alert() {
    let e = env().await;
    let records = [
        DailyRecord::axis_and_spin(d("2002-03-13"), 267.318, 57.229, 33.53),
        DailyRecord::axis_and_spin(d("2002-03-15"), 266.276, 57.293, 33.57),
    ];
    e.store
        .import_records("SCD2", &records, "test", OnConflict::Error)
        .await
        .unwrap();
    night(&e, "2002-03-16", false).await;

    let alerts = e.store.list_alerts(true, Some("SCD2")).await.unwrap();
    assert!(
        !alerts
            .iter()
            .any(|a| a.kind == "unmarked_jump" && a.first_date == d("2002-03-15")),
        "{alerts:?}"
    );
    let missed: Vec<_> = alerts
        .iter()
        .filter(|a| a.kind == "prediction_error_exceeded" && a.first_date == d("2002-03-15"))
        .collect();
    assert_eq!(missed.len(), 1, "{alerts:?}");
    let missed = missed[0];
    assert_eq!(
        (missed.first_date, missed.last_date),
        (d("2002-03-15"), d("2002-03-15"))
    );
    assert_eq!(missed.category, "constraint");
    let theta_deg = missed.value.unwrap_or_else(|| panic!("{missed:?}"));
    assert!(theta_deg > 0.5, "{missed:?}");
    let margin_deg = missed.margin_deg.unwrap_or_else(|| panic!("{missed:?}"));
    assert!(
        (margin_deg - (theta_deg - 0.5)).abs() < JUMP_MARGIN_TOLERANCE,
        "{missed:?}"
    );
    assert!(
        missed.message.contains("the record of 2002-03-15")
            && missed
                .message
                .contains("a 2-day prediction from the record of 2002-03-13"),
        "{}",
        missed.message
    );
}

/// A night run again after a satellite was set inactive is judged by the satellites it
/// runs: SCD1, stale on the first attempt, is kept in the summary marked inactive and no
/// longer makes the night's error.
#[tokio::test]
async fn a_night_run_again_does_not_count_a_satellite_set_inactive_since() {
    let e = env().await;
    let first = night(&e, "2002-03-13", false).await;
    assert_eq!(first.status, JobStatus::Succeeded);
    let error = first.error.clone().unwrap_or_default();
    assert!(error.contains("1 of 2 satellites stale: SCD1"), "{error}");

    let mut sat = e.store.get_satellite("SCD1").await.unwrap();
    sat.active = false;
    e.store.update_satellite("SCD1", &sat).await.unwrap();
    let again = night(&e, "2002-03-13", true).await;
    assert_eq!(again.status, JobStatus::Succeeded);
    assert_eq!(again.error, None, "{:?}", again.summary);
    let summary = again.summary.as_ref().unwrap();
    assert_eq!(
        (
            summary["succeeded"].as_u64(),
            summary["stale"].as_u64(),
            summary["failed"].as_u64()
        ),
        (Some(1), Some(0), Some(0)),
        "{summary}"
    );
    let scd1 = outcome_of(&again, "SCD1");
    assert_eq!(
        (scd1["status"].as_str(), scd1["inactive"].as_bool()),
        (Some("stale"), Some(true)),
        "{scd1}"
    );
    assert!(outcome_of(&again, "SCD2")["inactive"].is_null());
}

/// Records that stop arriving: the forecast still covers the job's date and the horizon
/// after it, the days without a record are named, and a satellite whose latest record is
/// older than the stale limit is not reported as a success.
#[tokio::test]
async fn late_records_extend_the_forecast_to_the_jobs_date_and_old_ones_make_the_satellite_stale() {
    let e = env().await;
    // SCD1's latest bundled record is of 1 Sep 1993; the job is for 6 Sep: four days
    // (2–5 Sep) without a record before it
    let job = night(&e, "1993-09-06", false).await;
    let scd1 = outcome_of(&job, "SCD1");
    assert_eq!(scd1["status"], "succeeded", "{scd1}");
    assert_eq!(
        (
            scd1["record_age_days"].as_i64(),
            scd1["forecast_days"].as_u64()
        ),
        (Some(5), Some(7 + 4)),
        "{scd1}"
    );
    let run = latest_daily_run(&e, "SCD1").await;
    let forecast: Vec<_> = run
        .rows
        .iter()
        .filter(|r| r.date > d("1993-09-01"))
        .map(|r| r.date)
        .collect();
    // the job's date and the six days after it, as with a record of 5 Sep
    assert_eq!(
        (forecast.first(), forecast.last(), forecast.len()),
        (Some(&d("1993-09-02")), Some(&d("1993-09-12")), 11)
    );
    let aem = e
        .store
        .latest_product("SCD1", "aem")
        .await
        .unwrap()
        .unwrap();
    assert!(
        aem.content.contains("1993-09-12T00:00:00"),
        "{}",
        aem.content
    );
    let missing = gaps(&e, "SCD1").await;
    assert_eq!(missing, vec![(d("1993-09-02"), d("1993-09-05"))]);

    // 40 days after the latest record (limit 30): stale — no runs or products for SCD1,
    // its days without a record brought up to date, the reason in the outcome and the
    // job's error; no satellite is current (SCD2's records begin in 2002), so the job
    // failed
    let runs_before = e.counts().await;
    let job = night(&e, "1993-10-11", false).await;
    let scd1 = outcome_of(&job, "SCD1");
    assert_eq!(scd1["status"], "stale", "{scd1}");
    assert_eq!(scd1["record_age_days"].as_i64(), Some(40), "{scd1}");
    assert!(
        scd1["error"].as_str().unwrap_or_default().contains(
            "the latest record (1993-09-01) is 40 days before the job's date (stale after 30 days): no runs or products were computed for it"
        ),
        "{scd1}"
    );
    assert_eq!(job.status, JobStatus::Failed);
    assert!(
        job.error
            .as_deref()
            .unwrap_or_default()
            .contains("1 of 2 satellites stale: SCD1: "),
        "{:?}",
        job.error
    );
    // runs, forecast points, scores, alerts and products are as many as the night of 6 Sep
    // left (one job row more), `latest.aem` is its, and the gap's alert now reaches 10 Oct
    let runs_after = e.counts().await;
    assert_eq!(runs_after[0], runs_before[0] + 1);
    assert_eq!(runs_after[1..], runs_before[1..]);
    let missing = gaps(&e, "SCD1").await;
    assert_eq!(missing, vec![(d("1993-09-02"), d("1993-10-10"))]);
    let latest = e
        .store
        .latest_product("SCD1", "aem")
        .await
        .unwrap()
        .unwrap();
    assert_eq!(latest.content, aem.content);
    // and the stale night does not make the night of 6 Sep a replay: run again, it is
    // still the newest and keeps its alerts up to date
    let again = night(&e, "1993-09-06", true).await;
    let scd1 = outcome_of(&again, "SCD1");
    assert_eq!(scd1["status"], "succeeded", "{scd1}");
    assert_ne!(scd1["alerts"]["superseded"], true, "{scd1}");
}

#[tokio::test]
async fn earlier_forecasts_are_scored_by_lead_time() {
    let e = env().await;
    // the night of 20 Aug 1993 forecasts 21–27 Aug; on 25 Aug the records of 21–25 Aug
    // have arrived and score it at lead times 1–5 days
    night(&e, "1993-08-20", false).await;
    night(&e, "1993-08-25", false).await;
    let scores = e.store.scores("SCD1").await.unwrap();
    let from_20: Vec<_> = scores
        .iter()
        .filter(|s| s.base_date == d("1993-08-20"))
        .collect();
    assert_eq!(from_20.len(), 5, "{scores:?}");
    let leads: Vec<i64> = from_20
        .iter()
        .filter(|s| s.mode == "daily_update")
        .map(|s| s.lead_days)
        .collect();
    assert_eq!(leads, vec![1, 2, 3, 4, 5]);
    // the no-update forecast of 20 Aug ran on from the start of its arc, the first record
    // of the night's 30-day window (24 Jul; SCD1 has no manoeuvre): its lead is counted
    // from there, 28–32 days for 21–25 Aug
    let no_update: Vec<(chrono::NaiveDate, i64)> = scores
        .iter()
        .filter(|s| s.mode == "no_update" && s.target_date <= d("1993-08-25"))
        .map(|s| (s.base_date, s.lead_days))
        .collect();
    assert_eq!(
        no_update,
        (28..=32).map(|l| (d("1993-07-24"), l)).collect::<Vec<_>>()
    );
    // the lead-1 daily-update forecast for 21 Aug started from the record of 20 Aug, as
    // the daily-update run of the 25 Aug job does for that day: same pointing error
    let run = latest_daily_run(&e, "SCD1").await;
    let row = run.rows.iter().find(|r| r.date == d("1993-08-21")).unwrap();
    let lead1 = from_20
        .iter()
        .find(|s| s.mode == "daily_update" && s.lead_days == 1)
        .unwrap();
    assert!(
        (lead1.pointing_error_deg - row.pointing_error_deg.unwrap()).abs() < SAME_COMPUTATION_TOL
    );
    assert!((lead1.d_w_rpm - row.d_w_rpm.unwrap()).abs() < SAME_COMPUTATION_TOL);
    // errors grow with lead time for the open-loop forecast (seed 001 Fig. 9–11 behaviour)
    let acc = spinaxis::rules::scoring::accuracy_by_lead(&scores);
    let theta = |lead: i64| {
        acc.iter()
            .find(|a| a.mode == "daily_update" && a.lead_days == lead)
            .unwrap()
            .pointing_error_deg
            .mean
    };
    assert!(
        theta(5) > theta(1),
        "θ(5 d) = {} vs θ(1 d) = {}",
        theta(5),
        theta(1)
    );
}

/// A score stands only while its record does: a record marked afterwards as following a
/// manoeuvre (no model predicts a commanded manoeuvre) or deleted takes its forecast
/// days' scores out of the track record and the accuracy at the next night, and the
/// night's outcome counts them; the scores of other days stay as they were.
#[tokio::test]
async fn scores_of_a_record_marked_as_a_manoeuvre_or_deleted_are_withdrawn() {
    let e = env().await;
    night(&e, "1993-08-20", false).await;
    night(&e, "1993-08-25", false).await;
    let scored = |scores: &[spinaxis::rules::scoring::ForecastScore], target: &str| {
        scores.iter().filter(|s| s.target_date == d(target)).count()
    };
    let before = e.store.scores("SCD1").await.unwrap();
    assert!(scored(&before, "1993-08-23") > 0, "{before:?}");
    assert!(scored(&before, "1993-08-24") > 0, "{before:?}");
    // 23 Aug now follows a manoeuvre; 24 Aug is deleted
    let records = e.store.list_records("SCD1", None, None).await.unwrap();
    let mut manoeuvre = records
        .iter()
        .find(|r| r.date == d("1993-08-23"))
        .unwrap()
        .clone();
    manoeuvre.attitude_manoeuvre = true;
    e.store
        .put_record("SCD1", &manoeuvre, "test")
        .await
        .unwrap();
    e.store
        .delete_record("SCD1", d("1993-08-24"))
        .await
        .unwrap();
    let job = night(&e, "1993-08-26", false).await;
    let after = e.store.scores("SCD1").await.unwrap();
    assert_eq!(scored(&after, "1993-08-23"), 0, "{after:?}");
    assert_eq!(scored(&after, "1993-08-24"), 0, "{after:?}");
    // a forecast across the manoeuvre is not scored either: 25 Aug from 20–22 Aug
    assert!(
        after
            .iter()
            .all(|s| !(s.target_date == d("1993-08-25") && s.base_date < d("1993-08-23"))),
        "{after:?}"
    );
    // the other days keep their scores
    assert_eq!(scored(&after, "1993-08-22"), scored(&before, "1993-08-22"));
    let withdrawn = outcome_of(&job, "SCD1")["withdrawn_scores"]
        .as_u64()
        .unwrap();
    assert!(withdrawn > 0, "{withdrawn}");
}

#[tokio::test]
async fn products_are_written_to_the_output_directory_and_stored() {
    let e = env().await;
    night(&e, "2002-03-13", false).await;
    // SCD1 is stale on this date (its records end in 1993): no products for it
    assert!(!e.products.join("SCD1").exists());
    for sat in ["SCD2"] {
        for ext in ["aem", "csv"] {
            let dated = e.products.join(sat).join(format!("{sat}_2002-03-13.{ext}"));
            let latest = e.products.join(sat).join(format!("latest.{ext}"));
            let text = std::fs::read_to_string(&dated).unwrap();
            assert_eq!(std::fs::read_to_string(&latest).unwrap(), text);
            assert_eq!(
                e.store
                    .latest_product(sat, ext)
                    .await
                    .unwrap()
                    .unwrap()
                    .content,
                text
            );
        }
    }
    let aem = std::fs::read_to_string(e.products.join("SCD2/latest.aem")).unwrap();
    assert!(aem.starts_with("CCSDS_AEM_VERS = 2.0\n"));
    assert!(
        aem.contains("START_TIME = 2002-03-13T00:00:00.000\nSTOP_TIME = 2002-03-19T00:00:00.000\n"),
        "{aem}"
    );
    let csv = std::fs::read_to_string(e.products.join("SCD2/latest.csv")).unwrap();
    assert_eq!(csv.lines().count(), 8); // header + 7 forecast days
    // seed001 gives no uncertainty: no ACM.
    assert!(!e.products.join("SCD2/latest.acm").exists());
    assert!(
        e.store
            .latest_product("SCD2", "acm")
            .await
            .unwrap()
            .is_none()
    );
}

/// A night earlier than one already run (a replay, a late catch-up) stores its runs,
/// points and dated products, but leaves the satellite's alerts as the later night found
/// them, the products' `latest.*` files as the later night wrote them and its latest
/// predictions (what the API and the dashboard show) the later night's.
#[tokio::test]
async fn an_earlier_night_run_after_a_later_one_leaves_its_alerts_and_latest_products() {
    let e = env().await;
    let later = ran(e
        .runner()
        .run(d("2002-03-13"), Trigger::Api, false, &Default::default())
        .await
        .unwrap());
    assert_eq!(later.status, JobStatus::Succeeded);
    let alerts = e.store.list_alerts(false, None).await.unwrap();
    assert!(!alerts.is_empty(), "the later night raises alerts");
    let latest = e.products.join("SCD2").join("latest.aem");
    let latest_text = std::fs::read_to_string(&latest).unwrap();
    assert!(latest_text.contains("2002-03-13"), "{latest_text}");

    let earlier = ran(e
        .runner()
        .run(d("2002-03-06"), Trigger::Api, false, &Default::default())
        .await
        .unwrap());
    assert_eq!(earlier.status, JobStatus::Succeeded);
    assert_eq!(e.store.list_alerts(false, None).await.unwrap(), alerts);
    assert_eq!(std::fs::read_to_string(&latest).unwrap(), latest_text);
    assert!(e.products.join("SCD2").join("SCD2_2002-03-06.aem").exists());
    for (mode, run) in outcome_of(&later, "SCD2")["run_ids"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| (m[0].as_str().unwrap(), m[1].as_i64()))
    {
        let mode = Mode::from_stored(mode).unwrap();
        assert_eq!(
            e.store.latest_run_id("SCD2", mode).await.unwrap(),
            run,
            "{mode:?}"
        );
        let latest = e.store.latest_run("SCD2", mode).await.unwrap().unwrap();
        assert_eq!(Some(latest.header.id), run, "{mode:?}");
    }
    let outcomes = earlier.summary.as_ref().unwrap()["satellites"]
        .as_array()
        .unwrap()
        .clone();
    assert!(
        outcomes
            .iter()
            .all(|o| o["alerts"]["superseded"] == serde_json::json!(true)),
        "{outcomes:?}"
    );
}

#[tokio::test]
async fn the_scheduler_started_by_serve_recovers_then_runs_the_job_at_its_time() {
    let e = env().await;
    // an interrupted job from before the (simulated) restart
    claimed(
        &e,
        "2002-03-13",
        "schedule",
        false,
        &Lease {
            owner: gone_owner(),
            lease_s: 3600,
        },
        None,
    )
    .await;
    let mut settings = JobSettings::default();
    settings.config.products_dir = Some(e.products.clone());
    // a clock under the test's control: 01:00 UTC on 14 Mar 2002
    let clock = ManualClock::new(utc("2002-03-14T01:00:00Z"));
    let handle = scheduler_until_15_march(&e.store, &settings, &clock, Default::default());
    // asleep (the shutdown future and the scheduler): nothing has fired at 01:59:59
    clock.sleeps_started(2).await;
    clock.set(utc("2002-03-14T01:59:59Z"));
    clock.sleeps_started(2).await;
    assert!(
        e.store
            .list_jobs(10)
            .await
            .unwrap()
            .iter()
            .all(|j| j.for_date != d("2002-03-14"))
    );
    // 02:00: the job runs, then the scheduler sleeps until tomorrow (a third sleep)
    clock.set(utc("2002-03-14T02:00:00Z"));
    clock.sleeps_started(3).await;
    clock.set(utc("2002-03-15T00:00:00Z"));
    handle.await.unwrap();
    let jobs = e.store.list_jobs(10).await.unwrap();
    assert_eq!(jobs.len(), 2, "{jobs:?}");
    let scheduled = jobs.iter().find(|j| j.for_date == d("2002-03-14")).unwrap();
    assert_eq!(
        (scheduled.trigger.as_str(), scheduled.status),
        ("schedule", JobStatus::Succeeded)
    );
    let recovered = jobs.iter().find(|j| j.for_date == d("2002-03-13")).unwrap();
    assert_eq!(
        (
            recovered.trigger.as_str(),
            recovered.status,
            recovered.attempts
        ),
        ("recovery", JobStatus::Succeeded, 2)
    );
}

/// The scheduler over `store` with `settings` on `clock`, with one slot of long
/// computations, computing under `work`, shut down when `clock` reaches 00:00 UTC of 15
/// March 2002.
fn scheduler_until_15_march(
    store: &Store,
    settings: &JobSettings,
    clock: &ManualClock,
    work: spinaxis::work::Work,
) -> tokio::task::JoinHandle<()> {
    let stop = clock.clone();
    spinaxis::jobs::service::spawn_scheduler(
        store.clone(),
        settings,
        clock.clone(),
        async move { stop.sleep_until(utc("2002-03-15T00:00:00Z")).await },
        std::sync::Arc::new(tokio::sync::Semaphore::new(1)),
        work,
    )
    .expect("the scheduler starts")
}

/// How long the store waits for the write lock in the busy-store test before a write is
/// refused busy.
const SHORT_BUSY_TIMEOUT: std::time::Duration = std::time::Duration::from_millis(200);
/// Longest a scheduler test waits for the scheduler to reach its next sleep.
const SCHEDULER_STEP: std::time::Duration = std::time::Duration::from_secs(60);

/// A scheduled night that meets a busy store (another process holds SQLite's write lock
/// past the busy timeout) is tried again after a pause, by the scheduler's clock, and
/// runs once the store is free; before, it was logged and the night was lost.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_scheduled_night_that_meets_a_busy_store_runs_once_the_store_is_free() {
    use sqlx::Connection;
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("jobs.db");
    let opened = spinaxis::api::open_store(&spinaxis::config::Settings::for_db(db.clone()))
        .await
        .unwrap();
    opened.close().await;
    let store = Store::open_with_busy_timeout(&db, SHORT_BUSY_TIMEOUT)
        .await
        .unwrap();
    let mut holder = sqlx::SqliteConnection::connect(&format!("sqlite://{}", db.display()))
        .await
        .unwrap();
    sqlx::query("BEGIN IMMEDIATE")
        .execute(&mut holder)
        .await
        .unwrap();
    let mut settings = JobSettings::default();
    settings.config.model = spinaxis::model::ModelKind::Seed001;
    let clock = ManualClock::new(utc("2002-03-14T01:00:00Z"));
    let handle = scheduler_until_15_march(&store, &settings, &clock, Default::default());
    let step = |n| tokio::time::timeout(SCHEDULER_STEP, clock.sleeps_started(n));
    // asleep (the shutdown and the scheduler); at 02:00 the claim meets the held lock
    step(2).await.expect("the scheduler waits for 02:00");
    clock.set(utc("2002-03-14T02:00:00Z"));
    step(3)
        .await
        .expect("the busy night waits to be tried again");
    assert!(
        store
            .job_for_date("nightly", d("2002-03-14"))
            .await
            .unwrap()
            .is_none(),
        "nothing was claimed while the store was busy"
    );
    // the lock is released; the retry 5 s later runs the night
    sqlx::query("ROLLBACK").execute(&mut holder).await.unwrap();
    holder.close().await.unwrap();
    clock.set(utc("2002-03-14T02:00:05Z"));
    step(4)
        .await
        .expect("the scheduler waits for the next night");
    let job = store
        .job_for_date("nightly", d("2002-03-14"))
        .await
        .unwrap()
        .expect("the night ran once the store was free");
    assert_eq!(
        (job.trigger.as_str(), job.status, job.attempts),
        ("schedule", JobStatus::Succeeded, 1)
    );
    clock.set(utc("2002-03-15T00:00:00Z"));
    handle.await.unwrap();
}

/// A scheduled nightly job is cancelled alone by its row's id: it ends `cancelled`
/// while the scheduler, whose handle the server's shutdown interrupts, runs on.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_scheduled_nightly_job_is_cancelled_alone_by_its_row_id() {
    let e = env().await;
    let mut settings = JobSettings::default();
    // `combined` computes for seconds in this build: the job is caught running
    settings.config.model = spinaxis::model::ModelKind::Combined;
    settings.config.products_dir = Some(e.products.clone());
    let clock = ManualClock::new(utc("2002-03-14T01:00:00Z"));
    let scheduler_work = spinaxis::work::Work::new();
    let handle = scheduler_until_15_march(&e.store, &settings, &clock, scheduler_work.clone());
    let step = |n| tokio::time::timeout(SCHEDULER_STEP, clock.sleeps_started(n));
    step(2).await.expect("the scheduler waits for 02:00");
    clock.set(utc("2002-03-14T02:00:00Z"));
    let job = wait_until_running(&e, "2002-03-14").await;
    assert!(e.store.cancel_running_job(job.id));
    assert!(
        !e.store.cancel_running_job(job.id + 1000),
        "no such job runs"
    );
    step(3)
        .await
        .expect("the scheduler waits for the next night");
    let job = e.store.get_job(job.id).await.unwrap();
    assert_eq!(job.status, JobStatus::Cancelled, "{job:?}");
    assert!(!e.store.is_running_job_here(job.id));
    assert!(!scheduler_work.is_cancelled(), "the scheduler runs on");
    clock.set(utc("2002-03-15T00:00:00Z"));
    handle.await.unwrap();
}

/// A job whose lease passes after the server started (an owner on another host, as after
/// a container was created anew under another host name) is run again by the running
/// server without waiting for its next start; with the scheduler disabled too.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_lease_that_passes_after_start_up_is_recovered_by_the_running_server() {
    let e = env().await;
    let lease_s = 2;
    claimed(
        &e,
        "2002-03-13",
        "schedule",
        false,
        &other_host(lease_s),
        None,
    )
    .await;
    let mut settings = JobSettings {
        scheduler_enabled: false,
        ..JobSettings::default()
    };
    settings.config.products_dir = Some(e.products.clone());
    settings.config.model = spinaxis::model::ModelKind::Seed001;
    settings.config.lease_s = 1;
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let handle = spinaxis::jobs::service::spawn_scheduler(
        e.store.clone(),
        &settings,
        ManualClock::new(utc("2002-03-14T01:00:00Z")),
        async move {
            let _ = stopped.await;
        },
        std::sync::Arc::new(tokio::sync::Semaphore::new(1)),
        spinaxis::work::Work::new(),
    )
    .unwrap();
    // Within its lease at start-up: left alone, then taken up once the lease has passed.
    let t0 = std::time::Instant::now();
    let job = loop {
        let job = e.store.list_jobs(10).await.unwrap().remove(0);
        if !matches!(job.status, JobStatus::Queued | JobStatus::Running) {
            break job;
        }
        assert!(t0.elapsed().as_secs() < 30, "never recovered: {job:?}");
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    };
    assert!(
        t0.elapsed().as_secs_f64() >= 1.0,
        "taken up within its lease"
    );
    assert_eq!(
        (job.trigger.as_str(), job.status, job.attempts),
        ("recovery", JobStatus::Succeeded, 2)
    );
    stop.send(()).unwrap();
    handle.await.unwrap();
}

#[tokio::test]
async fn the_default_nightly_model_is_combined_and_fits_before_each_day() {
    assert_eq!(
        NightlyConfig::default().model,
        spinaxis::model::ModelKind::Combined
    );
    let e = env().await;
    let job = night_by(
        &NightlyRunner::new(
            e.store.clone(),
            NightlyConfig {
                products_dir: Some(e.products.clone()),
                ..NightlyConfig::default()
            },
        ),
        "2002-03-13",
        Trigger::Cli,
    )
    .await;
    assert_eq!(job.status, JobStatus::Succeeded, "{:?}", job.error);
    assert_eq!(job.summary.as_ref().unwrap()["model"], "combined");
    let runs = e.store.list_runs("SCD2").await.unwrap();
    assert_eq!(runs.len(), 2);
    for h in &runs {
        assert_eq!(h.model, "combined");
        let notes: Vec<String> = h.metadata.as_ref().unwrap()["notes"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|n| n.as_str())
            .filter(|n| n.starts_with("combined parameters before"))
            .map(str::to_owned)
            .collect();
        assert!(!notes.is_empty(), "{:?}", h.metadata);
        if h.mode == Mode::DailyUpdate {
            // One fit per predicted record day (30 days of history) plus the forecast's.
            assert!(notes.len() >= 25, "{}", notes.len());
        }
    }
    // The forecast moves (a fitted model), unlike persistence.
    let daily = runs.iter().find(|h| h.mode == Mode::DailyUpdate).unwrap();
    let run = e.store.get_run(daily.id).await.unwrap();
    let fc: Vec<_> = run
        .rows
        .iter()
        .filter(|r| r.date > d("2002-03-12"))
        .collect();
    assert_eq!(fc.len(), 7);
    assert!(
        (fc[6].alpha_deg - fc[0].alpha_deg).abs() > 0.5,
        "{:?}",
        fc[6]
    );
}

#[tokio::test]
async fn a_cancelled_handle_runs_no_job() {
    let e = env().await;
    let work = spinaxis::work::Work::new();
    work.cancel();
    let r = e
        .runner()
        .run(d("2002-03-13"), Trigger::Api, false, &work)
        .await;
    assert!(
        matches!(r, Err(spinaxis::jobs::runner::JobError::Cancelled(_))),
        "{r:?}"
    );
    assert_eq!(e.store.count_rows(JobsTable::Jobs).await.unwrap(), 0);
}

/// Runs `runner`'s job for `date` on its own task, calls `stop` on its handle once the
/// first satellite's runs are being computed (the runner's stage, then the engine's), and
/// checks that the run ended cancelled: `combined` fits before every predicted day,
/// seconds of CPU per satellite, so the stop lands while it computes.
async fn stopped_while_computing(
    runner: NightlyRunner,
    date: chrono::NaiveDate,
    trigger: Trigger,
    force: bool,
    stop: impl FnOnce(&spinaxis::work::Work),
) {
    let work = spinaxis::work::Work::new();
    let stopper = work.clone();
    let job = tokio::spawn(async move { runner.run(date, trigger, force, &work).await });
    while stopper.progress().fraction <= 0.02 {
        tokio::time::sleep(std::time::Duration::from_millis(5)).await;
    }
    stop(&stopper);
    let r = job.await.unwrap();
    assert!(
        matches!(r, Err(spinaxis::jobs::runner::JobError::Cancelled(_))),
        "{r:?}"
    );
}

/// Lease of the interrupted job's runner (s): short, so that the test sees it expire as
/// a process starting after the shutdown would see its owner gone.
const SHORT_LEASE_S: i64 = 1;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_interrupted_by_a_shutdown_is_left_to_recovery_which_runs_it_again() {
    let e = env().await;
    let runner = e.runner_with(|c| {
        c.model = spinaxis::model::ModelKind::Combined;
        c.lease_s = SHORT_LEASE_S;
    });
    stopped_while_computing(runner, d("2002-03-13"), Trigger::Schedule, false, |w| {
        w.interrupt()
    })
    .await;
    // Not cancelled: the row is left unfinished, for the next start.
    let jobs = e.store.list_jobs(10).await.unwrap();
    assert_eq!(jobs.len(), 1);
    assert_eq!(jobs[0].status, JobStatus::Running);
    // Once its lease has passed (or at once, when its process is gone), recovery runs the
    // date again.
    tokio::time::sleep(std::time::Duration::from_millis(
        (SHORT_LEASE_S as u64 + 1) * 1000 + 200,
    ))
    .await;
    let recovered = e
        .runner()
        .recover_interrupted(&spinaxis::work::Work::new())
        .await
        .unwrap();
    assert_eq!(recovered.len(), 1);
    assert_eq!(recovered[0].id, jobs[0].id);
    assert_eq!(recovered[0].status, JobStatus::Succeeded);
    assert_eq!(recovered[0].trigger.as_str(), "recovery");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_cancelled_while_it_computes_stops_and_is_stored_cancelled_for_good() {
    let e = env().await;
    let runner = e.runner_with(|c| c.model = spinaxis::model::ModelKind::Combined);
    stopped_while_computing(runner, d("2002-03-13"), Trigger::Api, false, |w| w.cancel()).await;
    let jobs = e.store.list_jobs(10).await.unwrap();
    assert_eq!(jobs.len(), 1);
    assert_eq!(jobs[0].status, JobStatus::Cancelled);
    assert!(
        jobs[0]
            .error
            .as_deref()
            .unwrap_or("")
            .starts_with("cancelled"),
        "{:?}",
        jobs[0].error
    );
    // Nothing of the cancelled satellite's part was stored.
    assert_eq!(
        e.store.count_rows(JobsTable::PredictionRuns).await.unwrap(),
        0
    );
    // Final: recovery does not re-run it, nor does a run for the date without `force`
    // (the scheduler's); with `force` it runs again in place.
    let work = spinaxis::work::Work::new();
    assert!(
        e.runner()
            .recover_interrupted(&work)
            .await
            .unwrap()
            .is_empty()
    );
    let again = e
        .runner()
        .run(d("2002-03-13"), Trigger::Schedule, false, &work)
        .await
        .unwrap();
    match again {
        RunOutcome::Cancelled(job) => {
            assert_eq!((job.id, job.attempts), (jobs[0].id, jobs[0].attempts))
        }
        other => panic!("expected the cancelled job left as it is, got {other:?}"),
    }
    assert_eq!(
        e.store.get_job(jobs[0].id).await.unwrap().status,
        JobStatus::Cancelled
    );
    let forced = ran(e
        .runner()
        .run(d("2002-03-13"), Trigger::Api, true, &work)
        .await
        .unwrap());
    assert_eq!(forced.id, jobs[0].id);
    assert_eq!(forced.status, JobStatus::Succeeded);
    // the cancelled night had ended: its attempts count again from 1
    assert_eq!(forced.attempts, 1);

    // A forced attempt cancelled while it computes its first satellite leaves what the
    // succeeded attempt stored, and its summary still says so for every satellite.
    let runs_before = e.store.count_rows(JobsTable::PredictionRuns).await.unwrap();
    let runner = e.runner_with(|c| c.model = spinaxis::model::ModelKind::Combined);
    stopped_while_computing(runner, d("2002-03-13"), Trigger::Api, true, |w| w.cancel()).await;
    let cancelled = e.store.get_job(jobs[0].id).await.unwrap();
    assert_eq!(cancelled.status, JobStatus::Cancelled);
    let outcomes = |job: &spinaxis::store::jobs::Job| -> Vec<serde_json::Value> {
        job.summary.as_ref().unwrap()["satellites"]
            .as_array()
            .unwrap()
            .clone()
    };
    let mut kept = outcomes(&cancelled);
    let mut succeeded = outcomes(&forced);
    let by_name = |o: &serde_json::Value| o["satellite"].as_str().unwrap().to_owned();
    kept.sort_by_key(by_name);
    succeeded.sort_by_key(by_name);
    assert_eq!(kept, succeeded);
    assert_eq!(
        e.store.count_rows(JobsTable::PredictionRuns).await.unwrap(),
        runs_before
    );
}

/// Every table of the schema before 0007 (none is dropped by it).
const TABLES_BEFORE_0007: &[&str] = &[
    "satellites",
    "records",
    "space_weather",
    "prediction_runs",
    "prediction_rows",
    "api_tokens",
    "app_meta",
    "jobs",
    "job_runs",
    "forecast_points",
    "forecast_scores",
    "alerts",
    "products",
    "element_sets",
    "filter_passes",
];

async fn table_rows(pool: &sqlx::SqlitePool, table: &str) -> i64 {
    sqlx::query_scalar(sqlx::AssertSqlSafe(format!(
        "SELECT count(*) FROM \"{table}\""
    )))
    .fetch_one(pool)
    .await
    .unwrap()
}

/// A database made by migrations 0001–0006 (the files themselves, applied by sqlx from a
/// folder) and holding jobs, runs, their links, points, scores, alerts and products
/// migrates with every row and every reference to a job kept — but a forecast day whose
/// run is gone, which has no model to be compared by, and its score — each forecast day
/// and score taking the model of its night's run, and then takes a `cancelled` job.
#[tokio::test]
async fn a_database_of_migrations_0001_to_0006_migrates_keeping_its_rows() {
    // The rows: real nightly jobs (runs, points, scores, alerts, products) over the full
    // schema. The night of 20 Aug 1993 is scored on 25 Aug; a deleted record of 22 Aug
    // raises a missing-record alert.
    let e = env().await;
    e.store
        .delete_record("SCD1", d("1993-08-22"))
        .await
        .unwrap();
    for date in ["1993-08-20", "1993-08-25", "2002-03-13"] {
        night_by(&e.runner(), date, Trigger::Cli).await;
    }
    let full_path = e._dir.path().join("jobs.db");

    // The old schema: the migrations up to 0006, as the spinaxis of then ran them.
    let dir = tempfile::tempdir().unwrap();
    let old_path = dir.path().join("old.db");
    let pool = sqlx::sqlite::SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(
            sqlx::sqlite::SqliteConnectOptions::new()
                .filename(&old_path)
                .create_if_missing(true)
                .foreign_keys(false),
        )
        .await
        .unwrap();
    spinaxis::store::migrator_before(7)
        .await
        .unwrap()
        .run(&pool)
        .await
        .unwrap();
    let status_check: String =
        sqlx::query_scalar("SELECT sql FROM sqlite_master WHERE name = 'jobs'")
            .fetch_one(&pool)
            .await
            .unwrap();
    assert!(!status_check.contains("cancelled"), "{status_check}");
    sqlx::query(sqlx::AssertSqlSafe(format!(
        "ATTACH DATABASE '{}' AS full",
        full_path.display()
    )))
    .execute(&pool)
    .await
    .unwrap();
    for table in TABLES_BEFORE_0007 {
        // the old schema's columns only (later migrations add columns, e.g. to alerts)
        let columns: Vec<String> = sqlx::query_scalar(sqlx::AssertSqlSafe(format!(
            "SELECT name FROM pragma_table_info('{table}', 'main')"
        )))
        .fetch_all(&pool)
        .await
        .unwrap();
        let columns = columns
            .iter()
            .map(|c| format!("\"{c}\""))
            .collect::<Vec<_>>()
            .join(", ");
        sqlx::query(sqlx::AssertSqlSafe(format!(
            "INSERT INTO main.\"{table}\" ({columns}) SELECT {columns} FROM full.\"{table}\""
        )))
        .execute(&pool)
        .await
        .unwrap();
    }
    sqlx::query("DETACH DATABASE full")
        .execute(&pool)
        .await
        .unwrap();
    // a forecast day and its score of a night whose job is no longer stored
    for orphan in [
        "INSERT INTO forecast_points (satellite_id, mode, base_date, target_date, alpha_deg, delta_deg, \
         w_rpm, sun_aspect_deg, job_id) SELECT satellite_id, mode, '1990-01-01', '1990-01-02', alpha_deg, \
         delta_deg, w_rpm, sun_aspect_deg, NULL FROM forecast_points LIMIT 1",
        "INSERT INTO forecast_scores (satellite_id, mode, base_date, target_date, lead_days, \
         pointing_error_deg, d_alpha_deg, d_delta_deg, d_w_rpm, job_id) SELECT satellite_id, mode, \
         '1990-01-01', '1990-01-02', 1, 0.1, 0.0, 0.0, 0.0, NULL FROM forecast_points LIMIT 1",
    ] {
        sqlx::query(orphan).execute(&pool).await.unwrap();
    }
    let mut before = Vec::new();
    for table in TABLES_BEFORE_0007 {
        before.push(table_rows(&pool, table).await);
    }
    let linked = "SELECT (SELECT count(*) FROM job_runs) + (SELECT count(job_id) FROM forecast_points) \
                  + (SELECT count(job_id) FROM forecast_scores) + (SELECT count(raised_by_job_id) FROM alerts) \
                  + (SELECT count(job_id) FROM products)";
    let links_before: i64 = sqlx::query_scalar(linked).fetch_one(&pool).await.unwrap();
    let jobs_before: Vec<(i64, String, String)> =
        sqlx::query_as("SELECT id, for_date, status FROM jobs ORDER BY id")
            .fetch_all(&pool)
            .await
            .unwrap();
    pool.close().await;
    assert_eq!(jobs_before.len(), 3);
    for (table, n) in TABLES_BEFORE_0007.iter().zip(&before) {
        if [
            "jobs",
            "job_runs",
            "prediction_runs",
            "forecast_points",
            "forecast_scores",
            "alerts",
            "products",
        ]
        .contains(table)
        {
            assert!(*n > 0, "no rows in {table}");
        }
    }
    assert!(links_before > 0);

    // 0007 (and the foreign key check after it).
    let store = Store::open(&old_path).await.unwrap();
    store.close().await;
    let pool = sqlx::sqlite::SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(sqlx::sqlite::SqliteConnectOptions::new().filename(&old_path))
        .await
        .unwrap();
    let mut after = Vec::new();
    for table in TABLES_BEFORE_0007 {
        after.push(table_rows(&pool, table).await);
    }
    let kept: Vec<i64> = TABLES_BEFORE_0007
        .iter()
        .zip(&before)
        .map(|(table, n)| match *table {
            "forecast_points" | "forecast_scores" => n - 1,
            _ => *n,
        })
        .collect();
    assert_eq!(kept, after, "rows per table of {TABLES_BEFORE_0007:?}");
    let of_their_runs_model: i64 = sqlx::query_scalar(
        "SELECT count(*) FROM forecast_points p \
         JOIN job_runs jr ON jr.job_id = p.job_id AND jr.satellite_id = p.satellite_id AND jr.mode = p.mode \
         JOIN prediction_runs r ON r.id = jr.run_id WHERE r.model = p.model",
    )
    .fetch_one(&pool)
    .await
    .unwrap();
    let scores_of_their_points_model: i64 = sqlx::query_scalar(
        "SELECT count(*) FROM forecast_scores s JOIN forecast_points p ON p.satellite_id = s.satellite_id \
         AND p.model = s.model AND p.mode = s.mode AND p.base_date = s.base_date AND p.target_date = s.target_date",
    )
    .fetch_one(&pool)
    .await
    .unwrap();
    let points = TABLES_BEFORE_0007
        .iter()
        .position(|t| *t == "forecast_points")
        .unwrap();
    let scores = TABLES_BEFORE_0007
        .iter()
        .position(|t| *t == "forecast_scores")
        .unwrap();
    assert_eq!(
        (of_their_runs_model, scores_of_their_points_model),
        (after[points], after[scores])
    );
    // every run knows its last recorded day (the latest run is the one from the latest
    // record)
    let (runs_with_a_record, off): (i64, i64) = sqlx::query_as(
        "SELECT count(last_record_date), count(*) FILTER (WHERE last_record_date IS NOT \
         (SELECT MAX(date) FROM prediction_rows WHERE run_id = r.id AND rec_alpha_deg IS NOT NULL)) \
         FROM prediction_runs r",
    )
    .fetch_one(&pool)
    .await
    .unwrap();
    assert!(runs_with_a_record > 0);
    assert_eq!(off, 0);
    let links_after: i64 = sqlx::query_scalar(linked).fetch_one(&pool).await.unwrap();
    assert_eq!(links_before, links_after);
    let jobs_after: Vec<(i64, String, String)> =
        sqlx::query_as("SELECT id, for_date, status FROM jobs ORDER BY id")
            .fetch_all(&pool)
            .await
            .unwrap();
    assert_eq!(jobs_before, jobs_after);
    let dangling: i64 = sqlx::query_scalar("SELECT count(*) FROM pragma_foreign_key_check")
        .fetch_one(&pool)
        .await
        .unwrap();
    assert_eq!(dangling, 0);
    pool.close().await;

    // The migrated table takes the new status, and the store opens it again as it is.
    let store = Store::open(&old_path).await.unwrap();
    let id = jobs_after[0].0;
    let job = store
        .finish_job(
            id,
            JobStatus::Cancelled,
            Some("cancelled during SCD1"),
            &serde_json::json!({}),
        )
        .await
        .unwrap();
    assert_eq!(job.status, JobStatus::Cancelled);
    assert_eq!(
        store.get_job(id).await.unwrap().status,
        JobStatus::Cancelled
    );
    // the store's own connections still enforce foreign keys: outputs of a job that does
    // not exist are refused
    let run = crate::support::runs::header_only_run(Mode::DailyUpdate);
    let err = store
        .store_nightly_outputs(&NightlyOutputs {
            job_id: 9_999,
            for_date: d("1993-08-01"),
            satellite: "SCD1",
            satellite_row: store.satellite_row_id("SCD1").await.unwrap(),
            runs: std::slice::from_ref(&run),
            forecast_points: &[],
            scores: &[],
            scored_targets: None,
            alerts: &[],
            evaluated_alerts: &[],
            data_window_start: d("1993-08-01"),
            products: &[],
            stale: false,
        })
        .await;
    assert!(err.is_err(), "{err:?}");
    store.close().await;
}

#[tokio::test]
async fn a_filter_forecast_likely_to_leave_the_band_raises_an_alert_on_its_first_day_above_five_percent()
 {
    let e = env().await;
    // SCD2 alone, replayed on 9 Feb 2002 (eight records: a short filter history).
    let mut scd1 = e.store.get_satellite("SCD1").await.unwrap();
    scd1.active = false;
    e.store.update_satellite("SCD1", &scd1).await.unwrap();
    let runner = || {
        e.runner_with(|c| {
            c.model = spinaxis::model::ModelKind::Filter;
            c.history_days = 5;
        })
    };
    let date = d("2002-02-09");
    ran(runner()
        .run(date, Trigger::Cli, false, &spinaxis::work::Work::new())
        .await
        .unwrap());
    let forecast =
        |run: &spinaxis::store::runs::StoredRun| -> Vec<spinaxis::predict::PredictionRow> {
            run.rows
                .iter()
                .filter(|r| r.is_forecast())
                .cloned()
                .collect()
        };
    let run = latest_daily_run(&e, "SCD2").await;
    let fc = forecast(&run);
    assert_eq!(fc.len(), 7);
    // The real 80–100° band is far: no probability alert.
    assert!(
        fc.iter()
            .all(|r| r.sun_aspect_out_of_band_probability.unwrap() < 0.05)
    );
    assert!(
        e.store
            .list_alerts(true, Some("SCD2"))
            .await
            .unwrap()
            .iter()
            .all(|a| a.kind != "sun_aspect_may_leave_band")
    );
    // The CSV carries each forecast day's uncertainty as the run's rows do (printed with
    // 6 decimals: within half of the last one).
    const PRINTED_TOL: f64 = 5e-7;
    let csv = std::fs::read_to_string(e.products.join("SCD2/SCD2_2002-02-09.csv")).unwrap();
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let header = reader.headers().unwrap().clone();
    let column = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), fc.len());
    for (row, r) in rows.iter().zip(&fc) {
        let value = |name: &str| row[column(name)].parse::<f64>().unwrap();
        assert!((value("axis_cone_90_deg") - r.axis_cone_90_deg.unwrap()).abs() <= PRINTED_TOL);
        assert!((value("w_sigma_rpm") - r.w_sigma_rpm.unwrap()).abs() <= PRINTED_TOL);
        assert!(
            (value("sun_aspect_out_of_band_probability")
                - r.sun_aspect_out_of_band_probability.unwrap())
            .abs()
                <= PRINTED_TOL
        );
    }
    // The forecast's covariance is a CCSDS ACM beside the AEM, one line per forecast day
    // with the spin-averaged transverse variance (Σ_ee + Σ_nn)/2 in deg².
    let acm = std::fs::read_to_string(e.products.join("SCD2/SCD2_2002-02-09.acm")).unwrap();
    assert_eq!(
        std::fs::read_to_string(e.products.join("SCD2/latest.acm")).unwrap(),
        acm
    );
    // The night's AEM and ACM are two messages: each has its own MESSAGE_ID, the night's
    // with the message's type after it.
    let aem = std::fs::read_to_string(e.products.join("SCD2/SCD2_2002-02-09.aem")).unwrap();
    let message_id = |text: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix("MESSAGE_ID = "))
            .unwrap()
            .to_owned()
    };
    let (aem_id, acm_id) = (message_id(&aem), message_id(&acm));
    // Both name SCD2 by its international designator, the ACM its NORAD number beside it.
    assert!(aem.contains("\nOBJECT_ID = 1998-060A\n"), "{aem}");
    assert!(
        acm.contains(
            "\nINTERNATIONAL_DESIGNATOR = 1998-060A\nCATALOG_NAME = SATCAT\nOBJECT_DESIGNATOR = 25504\n"
        ),
        "{acm}"
    );
    assert!(aem_id.starts_with("SCD2-2002-02-09-nightly-"), "{aem_id}");
    assert!(
        aem_id.ends_with("-AEM") && acm_id.ends_with("-ACM"),
        "{aem_id} {acm_id}"
    );
    assert_eq!(
        aem_id.trim_end_matches("-AEM"),
        acm_id.trim_end_matches("-ACM")
    );
    assert_eq!(
        e.store
            .latest_product("SCD2", "acm")
            .await
            .unwrap()
            .unwrap()
            .content,
        acm
    );
    let lines: Vec<Vec<f64>> = acm
        .lines()
        .skip_while(|l| *l != "COV_TYPE = ANGLE")
        .skip(1)
        .take_while(|l| *l != "COV_STOP")
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(lines.len(), fc.len());
    for (line, r) in lines.iter().zip(&fc) {
        let expect = 0.5
            * (r.axis_cov_east_rad2.unwrap() + r.axis_cov_north_rad2.unwrap())
            * (180.0 / std::f64::consts::PI).powi(2);
        assert!(
            (line[1] - expect).abs() <= 1e-6 * expect,
            "{line:?} vs {expect}"
        );
    }
    // Constructed case: the band's top lowered to the largest θ' + σ_θ' of the forecast,
    // so every predicted θ' stays inside but at least one day has P(outside) ≥ 1 − Φ(1).
    let top = fc
        .iter()
        .map(|r| r.sun_aspect_deg + r.sun_aspect_sigma_deg.unwrap())
        .fold(f64::MIN, f64::max);
    let mut sat = e.store.get_satellite("SCD2").await.unwrap();
    sat.sun_aspect_max_deg = top;
    e.store.update_satellite("SCD2", &sat).await.unwrap();
    ran(runner()
        .run(date, Trigger::Cli, true, &spinaxis::work::Work::new())
        .await
        .unwrap());
    let run = latest_daily_run(&e, "SCD2").await;
    let fc = forecast(&run);
    assert!(fc.iter().all(|r| !r.sun_aspect_out_of_band));
    let first = fc
        .iter()
        .find(|r| r.sun_aspect_out_of_band_probability.unwrap() > 0.05)
        .expect("a day above 5 %");
    let alerts = e.store.list_alerts(true, Some("SCD2")).await.unwrap();
    let a: Vec<_> = alerts
        .iter()
        .filter(|a| a.kind == "sun_aspect_may_leave_band")
        .collect();
    assert_eq!(a.len(), 1, "{alerts:?}");
    assert_eq!(a[0].category, "constraint");
    assert_eq!(a[0].first_date, first.date);
    assert_eq!(a[0].value, first.sun_aspect_out_of_band_probability);
    assert!(
        a[0].message.contains(&format!(
            "θ' may leave its 80°–{top}° band on {} with probability",
            first.date
        )),
        "{}",
        a[0].message
    );
    assert!(alerts.iter().all(|a| a.kind != "sun_aspect_out_of_band"));
    // The next night runs a model without uncertainty: it cannot tell whether the risk
    // has gone, so the alert stays open as the filter's night left it.
    let may_leave = a[0].id;
    night_with(&e, "2002-02-10", false, |c| {
        c.model = spinaxis::model::ModelKind::Seed001;
        c.history_days = 5;
    })
    .await;
    let still = e.store.get_alert(may_leave).await.unwrap();
    assert!(still.resolved_at.is_none(), "{still:?}");
}

/// The `latest.*` files are one night's set: a night whose model gives no covariance
/// removes the earlier night's `latest.acm` (its dated ACM stays), and a `latest.acm` that
/// cannot be removed fails the satellite's products step before it writes the others. A
/// night's dated files are one set too: that earlier night run again with a model
/// without a covariance removes its own dated ACM (the other model's covariance) and
/// leaves the newest night's `latest.*` alone.
#[tokio::test]
async fn a_night_without_an_acm_removes_the_earlier_nights_latest_acm() {
    let e = env().await;
    let mut scd1 = e.store.get_satellite("SCD1").await.unwrap();
    scd1.active = false;
    e.store.update_satellite("SCD1", &scd1).await.unwrap();
    let night = |date: &str, model| {
        let runner = e.runner_with(|c| {
            c.model = model;
            c.history_days = 5;
        });
        let date = d(date);
        async move {
            ran(runner
                .run(date, Trigger::Cli, false, &spinaxis::work::Work::new())
                .await
                .unwrap())
        }
    };
    let dir = e.products.join("SCD2");
    let filter = night("2002-02-09", spinaxis::model::ModelKind::Filter).await;
    assert_eq!(filter.status, JobStatus::Succeeded);
    assert!(dir.join("latest.acm").is_file());

    // a covariance-less model that night after: no latest.acm beside its latest.aem
    let plain = night("2002-02-10", spinaxis::model::ModelKind::Seed001).await;
    assert_eq!(plain.status, JobStatus::Succeeded);
    let aem = std::fs::read_to_string(dir.join("latest.aem")).unwrap();
    assert_eq!(
        aem,
        std::fs::read_to_string(dir.join("SCD2_2002-02-10.aem")).unwrap()
    );
    assert!(aem.contains("model seed001"), "{aem}");
    assert!(!dir.join("latest.acm").exists());
    assert!(dir.join("SCD2_2002-02-09.acm").is_file());

    // the earlier night again, forced, with the covariance-less model: its dated AEM is
    // the new model's and no dated ACM of the filter's sits beside it
    let again = e
        .runner_with(|c| {
            c.model = spinaxis::model::ModelKind::Seed001;
            c.history_days = 5;
        })
        .run(
            d("2002-02-09"),
            Trigger::Cli,
            true,
            &spinaxis::work::Work::new(),
        )
        .await
        .unwrap();
    let again = ran(again);
    assert_eq!(again.status, JobStatus::Succeeded);
    let dated = std::fs::read_to_string(dir.join("SCD2_2002-02-09.aem")).unwrap();
    assert!(dated.contains("model seed001"), "{dated}");
    assert!(!dir.join("SCD2_2002-02-09.acm").exists());
    assert!(dir.join("SCD2_2002-02-09.csv").is_file());
    assert_eq!(
        std::fs::read_to_string(dir.join("latest.aem")).unwrap(),
        aem,
        "an earlier night run again left the newest night's latest.aem"
    );

    // a latest.acm the file system will not remove (here a folder with a file in it):
    // the satellite's part fails like a failed write and latest.aem stays the earlier one
    let stuck = dir.join("latest.acm");
    std::fs::create_dir(&stuck).unwrap();
    std::fs::write(stuck.join("keep"), "x").unwrap();
    let failed = night("2002-02-11", spinaxis::model::ModelKind::Seed001).await;
    assert_eq!(failed.status, JobStatus::Failed);
    let error = outcome_of(&failed, "SCD2")["error"]
        .as_str()
        .unwrap()
        .to_owned();
    assert!(
        error.contains("removing") && error.contains("latest.acm"),
        "{error}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("latest.aem")).unwrap(),
        aem
    );
}

/// A night run again after later nights (`--date` replaying it, or forced) chooses its
/// model as the night did: from the night before's model and from the scores on the
/// records before its own latest one, not from what the later nights stored.
#[tokio::test]
async fn a_night_run_again_after_later_nights_chooses_its_model_as_it_did() {
    use spinaxis::model::ModelKind;
    let e = env().await;
    let by_track_record = |c: &mut NightlyConfig| {
        c.model = ModelKind::Persistence;
        c.model_by_track_record = true;
        c.candidate_models = vec![ModelKind::Trend];
    };
    let mut choices = Vec::new();
    for k in 0..17u64 {
        let date = d("2002-02-03") + chrono::Days::new(k);
        let job = night_on(&e, date, false, by_track_record).await;
        choices.push((date, outcome_of(&job, "SCD2")["model_choice"].clone()));
    }
    // 2002-02-16, with three later nights stored.
    let (date, as_it_was) = &choices[13];
    assert_eq!(as_it_was["basis"], "track_record", "{as_it_was}");
    let again = night_on(&e, *date, true, by_track_record).await;
    let replayed = &outcome_of(&again, "SCD2")["model_choice"];
    assert_eq!(replayed, as_it_was, "{date}");
}

#[tokio::test]
async fn without_an_explicit_model_each_satellite_uses_its_best_scored_model() {
    use spinaxis::model::ModelKind;
    let e = env().await;
    // A track record: sixteen nights of persistence given explicitly, trend scored beside
    // it as a candidate model (the same base records, the same scored days).
    for k in 0..16u64 {
        let date = d("2002-02-03") + chrono::Days::new(k);
        let job = night_on(&e, date, false, |c| {
            c.model = ModelKind::Persistence;
            c.candidate_models = vec![ModelKind::Trend];
        })
        .await;
        let sat = outcome_of(&job, "SCD2");
        assert_eq!(sat["model_choice"]["basis"], "explicit", "{sat}");
        assert_eq!(sat["model"], "persistence");
    }
    // By track record: the model with the lower mean θ on the forecast days both scored,
    // per satellite, strictly from the scores of forecasts made before the latest record.
    let sat = &night_by_track_record(&e, "2002-02-19", "SCD2").await;
    let choice = &sat["model_choice"];
    assert_eq!(choice["basis"], "track_record", "{choice}");
    let compared = choice["compared"].as_array().unwrap();
    let models: Vec<&str> = compared
        .iter()
        .map(|c| c["model"].as_str().unwrap())
        .collect();
    assert_eq!(models, ["persistence", "trend"], "{choice}");
    let days = compared[0]["scored_days"].as_i64().unwrap();
    assert!(days >= 10, "{choice}");
    assert_eq!(compared[1]["scored_days"].as_i64(), Some(days), "{choice}");
    let model = sat["model"].as_str().unwrap();
    let reason = choice["reason"].as_str().unwrap();
    assert!(
        reason.contains("the lowest mean pointing error θ̄ on the forecast days both models"),
        "{choice}"
    );
    assert!(
        reason.contains("trend against persistence: leads 1–"),
        "{choice}"
    );
    assert!(
        reason.contains(&format!(", {days} forecast days scored by both")),
        "{choice}"
    );
    assert!(reason.contains(&format!("{model} lower")), "{choice}");
    for c in compared {
        assert!(!c["by_lead"].as_array().unwrap().is_empty(), "{c}");
    }
    let run = latest_daily_run(&e, "SCD2").await;
    assert_eq!(run.header.model, model);
}

/// A candidate model's forecast is the one the model makes as the night's model: kept
/// for scoring beside the night's, scored on the next nights like it, and no run,
/// product or alert of the night is its.
#[tokio::test]
async fn a_candidate_models_forecast_is_the_one_it_makes_as_the_nights_model() {
    use spinaxis::model::ModelKind;
    let e = env().await;
    let stored = |model: &'static str| {
        let store = e.store.clone();
        async move {
            let mut points = store
                .forecast_points("SCD1", d("1993-08-01"), d("1993-09-30"))
                .await
                .unwrap();
            points.retain(|p| p.model == model && p.mode == "daily_update");
            points
        }
    };
    let job = night_with(&e, "1993-08-20", false, |c| {
        c.model = ModelKind::Persistence;
        c.candidate_models = vec![ModelKind::Trend, ModelKind::Filter, ModelKind::Persistence];
    })
    .await;
    let sat = outcome_of(&job, "SCD1");
    // the night's own model is not computed again as a candidate
    let given: Vec<(&str, i64)> = sat["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            assert!(c.get("error").is_none(), "{c}");
            (
                c["model"].as_str().unwrap(),
                c["forecast_days"].as_i64().unwrap(),
            )
        })
        .collect();
    assert_eq!(given, [("trend", 7), ("filter", 7)], "{sat}");
    assert_eq!(
        latest_daily_run(&e, "SCD1").await.header.model,
        "persistence"
    );
    let as_candidate = stored("filter").await;
    assert_eq!(as_candidate.len(), 7);
    assert!(
        as_candidate.iter().all(|p| p.base_date == d("1993-08-20")),
        "{as_candidate:?}"
    );
    // the next nights score every model's forecasts on the same days
    for date in ["1993-08-21", "1993-08-22"] {
        night(&e, date, false).await;
    }
    let scored_from_0820 = |model: &'static str| {
        let store = e.store.clone();
        async move {
            let by_model = store.scores_by_model("SCD1").await.unwrap();
            let mut days: Vec<(chrono::NaiveDate, chrono::NaiveDate)> = by_model
                .iter()
                .filter(|m| m.model == model)
                .flat_map(|m| &m.scores)
                .filter(|s| s.mode == "daily_update" && s.base_date == d("1993-08-20"))
                .map(|s| (s.base_date, s.target_date))
                .collect();
            days.sort();
            days
        }
    };
    let persistence_days = scored_from_0820("persistence").await;
    assert_eq!(persistence_days.len(), 2, "{persistence_days:?}");
    assert_eq!(scored_from_0820("trend").await, persistence_days);
    assert_eq!(scored_from_0820("filter").await, persistence_days);
    // the same night again with filter as its model and no candidates: the same
    // forecast, to the bit, and the earlier attempt's other forecasts and their scores
    // are gone (the night's kept forecast is its latest attempt's)
    let again = night_with(&e, "1993-08-20", true, |c| c.model = ModelKind::Filter).await;
    assert_eq!(outcome_of(&again, "SCD1")["model"], "filter");
    assert_eq!(stored("filter").await, as_candidate);
    assert_eq!(scored_from_0820("filter").await, persistence_days);
    for gone in ["persistence", "trend"] {
        assert!(stored(gone).await.is_empty(), "{gone}");
        assert!(scored_from_0820(gone).await.is_empty(), "{gone}");
    }
}

/// The space weather a night needs is the chosen model's: a model taken by its track
/// record that uses TD88 gets the stand-in for the forecast days past the table, as when
/// it is given explicitly, even when the configured default does not use space weather.
#[tokio::test]
async fn a_model_chosen_by_track_record_gets_the_space_weather_it_needs() {
    use spinaxis::model::ModelKind;
    let e = env().await;
    // a track record of seed001 (which uses TD88) only: eight nights given explicitly
    for k in 0..8u64 {
        let date = d("2002-02-03") + chrono::Days::new(k);
        night_on(&e, date, false, |c| c.model = ModelKind::Seed001).await;
    }
    // 28 Mar: SCD2's latest record is of 12 Mar, so its forecast runs to 3 Apr, past the
    // bundled space weather (to 31 Mar); the default model, persistence, needs none
    let job = night_with(&e, "2002-03-28", false, |c| {
        c.model = ModelKind::Persistence;
        c.model_by_track_record = true;
    })
    .await;
    let scd2 = outcome_of(&job, "SCD2");
    assert_eq!(
        (scd2["status"].as_str(), scd2["model"].as_str()),
        (Some("succeeded"), Some("seed001")),
        "{scd2}"
    );
    let weather = open_alerts(&e, "SCD2", "missing_space_weather").await;
    assert!(
        weather.iter().any(|a| a.last_date >= d("2002-04-01")),
        "{weather:?}"
    );
}

/// A model chosen by its track record that fails on the night is replaced by the
/// default, so that the satellite still gets its forecast; the summary names the model
/// that failed and its error. A model given explicitly is not replaced.
#[tokio::test]
async fn a_model_chosen_by_track_record_that_fails_is_replaced_by_the_default() {
    use spinaxis::model::ModelKind;
    let e = env().await;
    // a track record of trend only: SCD2's nights of 3…10 Feb given explicitly
    for k in 0..8u64 {
        let date = d("2002-02-03") + chrono::Days::new(k);
        night_on(&e, date, false, |c| c.model = ModelKind::Trend).await;
    }
    // 11 Feb recorded 6 rpm below 10 Feb: continued at that rate, W runs down through
    // zero within the week's forecast, which trend refuses
    let mut records = e
        .store
        .list_records("SCD2", Some(d("2002-02-11")), Some(d("2002-02-11")))
        .await
        .unwrap();
    records[0].w_rpm -= 6.0;
    e.store
        .import_records("SCD2", &records, "test", OnConflict::Replace)
        .await
        .unwrap();
    let night = |by_track_record: bool| {
        let runner = e.runner_with(|c| {
            c.model = if by_track_record {
                ModelKind::Persistence
            } else {
                ModelKind::Trend
            };
            c.model_by_track_record = by_track_record;
            c.candidate_models = vec![ModelKind::Trend];
        });
        async move {
            let job = ran(runner
                .run(
                    d("2002-02-11"),
                    Trigger::Cli,
                    true,
                    &spinaxis::work::Work::new(),
                )
                .await
                .unwrap());
            outcome_of(&job, "SCD2").clone()
        }
    };
    let sat = night(true).await;
    let choice = &sat["model_choice"];
    assert_eq!(
        (
            sat["status"].as_str(),
            sat["model"].as_str(),
            choice["basis"].as_str(),
            choice["failed"]["model"].as_str(),
        ),
        (
            Some("succeeded"),
            Some("persistence"),
            Some("fallback"),
            Some("trend")
        ),
        "{sat}"
    );
    let error = choice["failed"]["error"].as_str().unwrap();
    assert!(error.contains("stopped spinning"), "{error}");
    // the model that failed is not computed again as a candidate: its error is noted
    assert_eq!(
        sat["candidates"],
        serde_json::json!([{"model": "trend", "forecast_days": 0, "error": error}]),
        "{sat}"
    );
    let reason = choice["reason"].as_str().unwrap();
    assert!(
        reason
            .starts_with("persistence (default): the model chosen by track record, trend, failed")
            && reason.contains("no other model to compare"),
        "{reason}"
    );
    assert_eq!(
        latest_daily_run(&e, "SCD2").await.header.model,
        "persistence"
    );
    // given explicitly, the same model's failure is the satellite's
    let sat = night(false).await;
    assert_eq!(
        (
            sat["status"].as_str(),
            sat["model_choice"]["basis"].as_str()
        ),
        (Some("failed"), Some("explicit")),
        "{sat}"
    );
    assert!(
        sat["error"].as_str().unwrap().contains("stopped spinning"),
        "{sat}"
    );
    // as a candidate beside another model, its failure is noted and the night goes on
    let job = night_with(&e, "2002-02-11", true, |c| {
        c.model = ModelKind::Persistence;
        c.candidate_models = vec![ModelKind::Trend];
    })
    .await;
    let sat = outcome_of(&job, "SCD2");
    assert_eq!(sat["status"], "succeeded", "{sat}");
    let candidate = &sat["candidates"][0];
    assert_eq!(
        (
            candidate["model"].as_str(),
            candidate["forecast_days"].as_i64()
        ),
        (Some("trend"), Some(0)),
        "{sat}"
    );
    assert!(
        candidate["error"]
            .as_str()
            .unwrap()
            .contains("stopped spinning"),
        "{sat}"
    );
}

/// A satellite taken out of service keeps no active alert: deactivating it resolves its
/// open alerts, and a night after it is active again finds what still holds.
#[tokio::test]
async fn deactivating_a_satellite_resolves_its_open_alerts() {
    let e = env().await;
    // 10 Sep 1993: SCD1's latest record is of 1 Sep, so the night finds days missing
    night(&e, "1993-09-10", false).await;
    let open = open_alerts(&e, "SCD1", "missing_record").await;
    assert!(!open.is_empty(), "a missing_record alert to start from");
    let mut sat = e.store.get_satellite("SCD1").await.unwrap();
    sat.active = false;
    e.store.update_satellite("SCD1", &sat).await.unwrap();
    assert!(
        e.store
            .list_alerts(true, Some("SCD1"))
            .await
            .unwrap()
            .is_empty()
    );
    let resolved = e.store.list_alerts(false, Some("SCD1")).await.unwrap();
    for a in resolved
        .iter()
        .filter(|a| open.iter().any(|o| o.id == a.id))
    {
        assert!(a.resolved_at.is_some(), "{a:?}");
    }
    // active again: the next night raises what still holds
    sat.active = true;
    e.store.update_satellite("SCD1", &sat).await.unwrap();
    night(&e, "1993-09-11", false).await;
    assert!(!open_alerts(&e, "SCD1", "missing_record").await.is_empty());
}

#[tokio::test]
async fn force_takes_over_a_running_job_only_once_its_lease_expired() {
    let e = env().await;
    let work = spinaxis::work::Work::new();
    // held by a live process of another host: busy, with or without force
    claimed(&e, "1993-09-02", "schedule", false, &other_host(3600), None).await;
    for force in [false, true] {
        let r = e
            .runner()
            .run(d("1993-09-02"), Trigger::Api, force, &work)
            .await
            .unwrap();
        assert!(matches!(r, RunOutcome::Busy(_)), "force {force}: {r:?}");
    }
    // its lease expired: busy without force, taken over with it
    claimed(&e, "1993-09-03", "schedule", false, &other_host(-1), None).await;
    let r = e
        .runner()
        .run(d("1993-09-03"), Trigger::Api, false, &work)
        .await
        .unwrap();
    assert!(matches!(r, RunOutcome::Busy(_)), "{r:?}");
    let job = ran(e
        .runner()
        .run(d("1993-09-03"), Trigger::Api, true, &work)
        .await
        .unwrap());
    assert_eq!(job.status, JobStatus::Succeeded);
    assert_eq!(job.attempts, 2);
    assert_eq!(
        job.owner.as_deref(),
        Some(spinaxis::jobs::instance::current())
    );
    assert_eq!(job.lease_until, None);
}

/// Runs `runner`'s job for `date` on its own task and, once the first satellite's (SCD1's)
/// runs are being computed, calls `meanwhile` (which deletes it); the job's row.
async fn with_scd1_deleted_while_computing<F, Fut>(
    runner: NightlyRunner,
    date: chrono::NaiveDate,
    meanwhile: F,
) -> spinaxis::store::jobs::Job
where
    F: FnOnce() -> Fut,
    Fut: std::future::Future<Output = ()>,
{
    let work = spinaxis::work::Work::new();
    let watch = work.clone();
    let job = tokio::spawn(async move { runner.run(date, Trigger::Api, false, &work).await });
    // SCD1 comes first (by name): its part is the first half of the job's progress
    while watch.progress().fraction <= 0.02 {
        tokio::time::sleep(std::time::Duration::from_millis(5)).await;
    }
    meanwhile().await;
    let reached = watch.progress().fraction;
    assert!(
        reached < 0.5,
        "SCD1's part was over when it was deleted: {reached}"
    );
    ran(job.await.unwrap().unwrap())
}

/// The summary's outcome of `sat`.
fn outcome_of<'a>(job: &'a spinaxis::store::jobs::Job, sat: &str) -> &'a serde_json::Value {
    job.summary.as_ref().unwrap()["satellites"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["satellite"] == sat)
        .unwrap_or_else(|| panic!("no outcome of {sat}: {:?}", job.summary))
}

/// A satellite deleted while the nightly job computes its runs is not a failure: its
/// outcome says it was deleted, nothing is stored for it, and the job goes on and
/// succeeds with the other satellite.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_satellite_deleted_while_the_nightly_job_runs_is_deleted_not_failed() {
    let e = env().await;
    scd1_moved_to_2002(&e).await;
    let runner = e.runner_with(|c| c.model = spinaxis::model::ModelKind::Combined);
    let store = e.store.clone();
    let job = with_scd1_deleted_while_computing(runner, d("2002-03-13"), || async move {
        store.delete_satellite("SCD1", true).await.unwrap();
    })
    .await;
    assert_eq!(job.status, JobStatus::Succeeded, "{:?}", job.error);
    assert_eq!(job.error, None);
    let scd1 = outcome_of(&job, "SCD1");
    assert_eq!(scd1["status"], spinaxis::jobs::runner::DELETED, "{scd1}");
    assert_eq!(
        scd1["error"],
        spinaxis::jobs::runner::DELETED_REASON,
        "{scd1}"
    );
    assert_eq!(outcome_of(&job, "SCD2")["status"], "succeeded");
    let summary = job.summary.as_ref().unwrap();
    assert_eq!(
        (
            &summary["succeeded"],
            &summary["failed"],
            &summary["deleted"]
        ),
        (
            &serde_json::json!(1),
            &serde_json::json!(0),
            &serde_json::json!(1)
        )
    );
    // SCD2's two runs only
    assert_eq!(
        e.store.count_rows(JobsTable::PredictionRuns).await.unwrap(),
        2
    );
}

/// A satellite deleted and created again under its name while the nightly job computes
/// its runs gets nothing computed from the deleted one's records; a job whose only
/// satellite was so deleted does not fail.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_satellite_created_again_while_the_nightly_job_runs_gets_none_of_its_runs() {
    let e = env().await;
    let mut scd2 = e.store.get_satellite("SCD2").await.unwrap();
    scd2.active = false;
    e.store.update_satellite("SCD2", &scd2).await.unwrap();
    let scd1 = e.store.get_satellite("SCD1").await.unwrap();
    let runner = e.runner_with(|c| c.model = spinaxis::model::ModelKind::Combined);
    let store = e.store.clone();
    let job = with_scd1_deleted_while_computing(runner, d("1993-09-02"), || async move {
        store.delete_satellite("SCD1", true).await.unwrap();
        store.create_satellite(&scd1).await.unwrap();
    })
    .await;
    assert_eq!(job.status, JobStatus::Succeeded, "{:?}", job.error);
    assert_eq!(
        outcome_of(&job, "SCD1")["status"],
        spinaxis::jobs::runner::DELETED
    );
    assert!(
        e.store
            .latest_run("SCD1", Mode::DailyUpdate)
            .await
            .unwrap()
            .is_none()
    );
    assert_eq!(
        e.store.count_rows(JobsTable::PredictionRuns).await.unwrap(),
        0
    );
}

/// What a run would answer without running is the claim's answer, and writes nothing:
/// no row, a row running within a live lease (busy, forced or not), a lease expired
/// (busy without force), already succeeded (unless forced), cancelled (unless forced).
#[tokio::test]
async fn a_runs_refusal_is_what_its_claim_would_answer() {
    let e = env().await;
    let runner = e.runner();
    let kind = |r: Option<RunOutcome>| match r {
        None => "runs",
        Some(RunOutcome::Busy(_)) => "busy",
        Some(RunOutcome::AlreadySucceeded(_)) => "already succeeded",
        Some(RunOutcome::Cancelled(_)) => "cancelled",
        Some(RunOutcome::Ran(_)) => "ran",
    };
    assert_eq!(
        kind(runner.refusal(d("1993-09-01"), false).await.unwrap()),
        "runs"
    );
    claimed(&e, "1993-09-02", "cli", false, &other_host(3600), None).await;
    claimed(&e, "1993-09-03", "cli", false, &other_host(-1), None).await;
    // A succeeded night with an outcome for every active satellite is done; one that
    // lacks an active satellite's is not (the satellite was added after it ran).
    let succeeded = claimed(&e, "1993-09-04", "cli", false, &other_host(3600), None).await;
    let every_outcome = serde_json::json!({"satellites": [
        {"satellite": "SCD1", "status": "succeeded"},
        {"satellite": "SCD2", "status": "stale"}
    ]});
    e.store
        .finish_job(succeeded.id, JobStatus::Succeeded, None, &every_outcome)
        .await
        .unwrap();
    let without_scd2 = claimed(&e, "1993-09-06", "cli", false, &other_host(3600), None).await;
    e.store
        .finish_job(
            without_scd2.id,
            JobStatus::Succeeded,
            None,
            &serde_json::json!({"satellites": [{"satellite": "SCD1", "status": "succeeded"}]}),
        )
        .await
        .unwrap();
    let cancelled = claimed(&e, "1993-09-05", "cli", false, &other_host(3600), None).await;
    e.store
        .finish_job(
            cancelled.id,
            JobStatus::Cancelled,
            Some("cancelled"),
            &serde_json::json!({}),
        )
        .await
        .unwrap();
    let before = e.counts().await;
    for (day, unforced, forced) in [
        ("1993-09-02", "busy", "busy"),
        ("1993-09-03", "busy", "runs"),
        ("1993-09-04", "already succeeded", "runs"),
        ("1993-09-05", "cancelled", "runs"),
        ("1993-09-06", "runs", "runs"),
    ] {
        assert_eq!(
            kind(runner.refusal(d(day), false).await.unwrap()),
            unforced,
            "{day}"
        );
        assert_eq!(
            kind(runner.refusal(d(day), true).await.unwrap()),
            forced,
            "{day} forced"
        );
    }
    assert_eq!(e.counts().await, before);
    let attempts: Vec<i64> = e
        .store
        .list_jobs(10)
        .await
        .unwrap()
        .iter()
        .map(|j| j.attempts)
        .collect();
    assert_eq!(attempts, [1, 1, 1, 1, 1]);
}

/// Runs `statement` on the test's database through a connection of its own (as another
/// process, or an operator's `sqlite3`, would).
async fn on_the_database(e: &Env, statement: &'static str) {
    use sqlx::Connection;
    let db = e._dir.path().join("jobs.db");
    let mut conn = sqlx::SqliteConnection::connect(&format!("sqlite://{}", db.display()))
        .await
        .expect("a second connection");
    sqlx::query(statement).execute(&mut conn).await.unwrap();
    conn.close().await.unwrap();
}

/// A store that answers a running job's heartbeat busy, as SQLite does while another
/// process holds the write lock past the busy timeout ("database is locked", which the
/// store reads as busy): deterministic where a held lock would have to be taken between
/// the claim and the heartbeat, and lifted only for the job's end.
const HEARTBEAT_BUSY: &str = "CREATE TRIGGER heartbeat_busy BEFORE UPDATE OF heartbeat_at ON jobs \
     WHEN OLD.status = 'running' AND NEW.status = 'running' \
     BEGIN SELECT RAISE(ABORT, 'database is locked'); END";

/// A store that answers the end of a running job busy, every time, as above.
const END_BUSY: &str = "CREATE TRIGGER end_busy BEFORE UPDATE OF status ON jobs \
     WHEN OLD.status = 'running' AND NEW.status <> 'running' \
     BEGIN SELECT RAISE(ABORT, 'database is locked'); END";

/// A store that refuses a night's products (and so the whole night's outputs, one
/// transaction), as a full disk or a broken database would.
const PRODUCTS_REFUSED: &str = "CREATE TRIGGER products_refused BEFORE INSERT ON products \
     BEGIN SELECT RAISE(ABORT, 'the store refuses the products'); END";

/// A heartbeat after a satellite that meets a busy store is a warning, as the background
/// heartbeat's is: the job goes on with the next satellite and ends, never left `running`
/// under a live server with its lease passing.
#[tokio::test]
async fn a_busy_heartbeat_after_a_satellite_does_not_stop_the_night() {
    let e = env().await;
    scd1_moved_to_2002(&e).await;
    on_the_database(&e, HEARTBEAT_BUSY).await;
    let job = night(&e, "2002-03-13", false).await;
    assert_eq!(job.status, JobStatus::Succeeded, "{:?}", job.error);
    for sat in ["SCD1", "SCD2"] {
        assert_eq!(outcome_of(&job, sat)["status"], "succeeded", "{sat}");
    }
    let stored = e.store.get_job(job.id).await.unwrap();
    assert_eq!(stored.status, JobStatus::Succeeded);
    assert_eq!(stored.lease_until, None);
}

/// A night whose end the store keeps refusing busy (past the bounded, backed-off retries)
/// is left `running` with no attempt of this server holding it: the server's own
/// recovery — what it runs periodically, without a restart — takes it up once its lease
/// has passed and stores the end the attempt reached, without computing the night again;
/// a row of this server's with no end kept is ended `failed` with the reason and its date
/// run again. While an attempt of this server runs a date, its row is never taken up,
/// whatever its lease says.
#[tokio::test]
async fn a_night_whose_end_cannot_be_stored_is_ended_by_the_servers_own_recovery() {
    use spinaxis::jobs::runner::JobError;
    let e = env().await;
    // a lease that has passed at once, so that the test need not wait for one
    let runner = e.runner_with(|c| c.lease_s = -1);
    let work = spinaxis::work::Work::new();

    // held by an attempt of this process: left, its lease passed or not
    let held = e.store.hold_running("nightly", d("2002-03-12"));
    let me = Lease {
        owner: spinaxis::jobs::instance::current().into(),
        lease_s: -1,
    };
    claimed(&e, "2002-03-12", "api", false, &me, None).await;
    assert!(!runner.any_abandoned().await.unwrap());
    assert!(runner.recover_abandoned(&work).await.unwrap().is_empty());
    drop(held);
    let held_no_more = runner.recover_abandoned(&work).await.unwrap();
    assert_eq!(held_no_more.len(), 1, "{held_no_more:?}");
    assert_eq!(held_no_more[0].status, JobStatus::Succeeded);

    on_the_database(&e, END_BUSY).await;
    match runner
        .run(d("2002-03-13"), Trigger::Api, false, &work)
        .await
    {
        Err(JobError::Store(spinaxis::store::StoreError::Busy(_))) => {}
        other => panic!("expected the end to meet a busy store, got {other:?}"),
    }
    let left = e
        .store
        .unfinished_jobs()
        .await
        .unwrap()
        .into_iter()
        .find(|u| u.job.for_date == d("2002-03-13"))
        .expect("the night's row is left unfinished");
    assert_eq!(left.job.status, JobStatus::Running);
    // once the store takes writes again, the same server stores the end its attempt
    // reached: the night is not computed again
    on_the_database(&e, "DROP TRIGGER end_busy").await;
    assert!(runner.any_abandoned().await.unwrap());
    let recovered = runner.recover_abandoned(&work).await.unwrap();
    assert_eq!(recovered.len(), 1, "{recovered:?}");
    let job = &recovered[0];
    assert_eq!(
        (job.id, job.status, job.attempts, job.trigger.as_str()),
        (left.job.id, JobStatus::Succeeded, 1, "api")
    );
    let summary = job.summary.as_ref().unwrap();
    assert!(summary["recovered_from"].is_null(), "{summary}");
    assert_eq!(outcome_of(job, "SCD2")["status"], "succeeded", "{summary}");
    assert!(e.store.unfinished_jobs().await.unwrap().is_empty());
    assert!(
        e.store.unstored_end(job.id).is_none(),
        "the kept end is dropped"
    );
}

/// A cancelled night whose end the store refused stays cancelled: the server's recovery
/// stores the cancellation its attempt reached instead of running the date again.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cancelled_night_whose_end_cannot_be_stored_stays_cancelled() {
    use spinaxis::jobs::runner::JobError;
    let e = env().await;
    // `combined` computes for seconds in this build: the night is caught running; a lease
    // that has passed at once, so that the test need not wait for one
    let runner = e.runner_with(|c| {
        c.lease_s = -1;
        c.model = spinaxis::model::ModelKind::Combined;
    });
    on_the_database(&e, END_BUSY).await;
    let work = spinaxis::work::Work::new();
    let night = tokio::spawn({
        let (runner, work) = (runner.clone(), work.clone());
        async move {
            runner
                .run(d("2002-03-13"), Trigger::Api, false, &work)
                .await
        }
    });
    let job = wait_until_running(&e, "2002-03-13").await;
    assert!(e.store.cancel_running_job(job.id));
    match night.await.unwrap() {
        Err(JobError::Store(spinaxis::store::StoreError::Busy(_))) => {}
        other => panic!("expected the cancelled end to meet a busy store, got {other:?}"),
    }
    assert_eq!(
        e.store.get_job(job.id).await.unwrap().status,
        JobStatus::Running
    );
    on_the_database(&e, "DROP TRIGGER end_busy").await;
    let recovered = runner.recover_abandoned(&work).await.unwrap();
    assert_eq!(recovered.len(), 1, "{recovered:?}");
    let ended = &recovered[0];
    assert_eq!(
        (ended.id, ended.status, ended.attempts),
        (job.id, JobStatus::Cancelled, 1),
        "{ended:?}"
    );
    let error = ended.error.as_deref().unwrap_or_default();
    assert!(error.contains("cancelled"), "{error}");
    assert!(e.store.unfinished_jobs().await.unwrap().is_empty());
}

/// The row of a date once an attempt of this process has claimed it and runs it.
async fn wait_until_running(e: &Env, date: &str) -> spinaxis::store::jobs::Job {
    let t0 = std::time::Instant::now();
    loop {
        if let Some(job) = e.store.job_for_date("nightly", d(date)).await.unwrap()
            && e.store.is_running_job_here(job.id)
        {
            return job;
        }
        assert!(t0.elapsed() < SCHEDULER_STEP, "the night never ran");
        tokio::time::sleep(std::time::Duration::from_millis(10)).await;
    }
}

/// A night the store refuses writes no product file: the products folder shows only the
/// nights the store holds, and `latest.*` stays the store's latest product.
#[tokio::test]
async fn a_night_the_store_refuses_writes_no_product_files() {
    let e = env().await;
    let first = night(&e, "2002-03-12", false).await;
    assert_eq!(first.status, JobStatus::Succeeded, "{:?}", first.error);
    on_the_database(&e, PRODUCTS_REFUSED).await;
    let refused = night(&e, "2002-03-13", false).await;
    assert_eq!(refused.status, JobStatus::Failed);
    let error = outcome_of(&refused, "SCD2")["error"].as_str().unwrap();
    assert!(error.contains("the store refuses the products"), "{error}");
    let dir = e.products.join("SCD2");
    for ext in ["aem", "csv"] {
        assert!(
            !dir.join(format!("SCD2_2002-03-13.{ext}")).exists(),
            "{ext} of a night the store does not hold"
        );
        let latest = std::fs::read_to_string(dir.join(format!("latest.{ext}"))).unwrap();
        let stored = e.store.latest_product("SCD2", ext).await.unwrap().unwrap();
        assert_eq!(stored.for_date, d("2002-03-12"));
        assert_eq!(latest, stored.content, "latest.{ext} is the store's latest");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|f| f.unwrap().file_name())
        .filter(|n| n.to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// Two nights written at once: an earlier night whose outputs are stored but whose files
/// wait for the satellite folder (another writer holds it) while a later night is stored
/// writes only its dated files once it gets the folder — whether it is the newest is
/// decided from the store then, not before its outputs were stored.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_earlier_night_writing_its_files_after_a_later_night_is_stored_leaves_latest_alone() {
    let e = env().await;
    let dir = e.products.join("SCD2");
    std::fs::create_dir_all(&dir).unwrap();
    // another writer holds SCD2's folder
    let writer = spinaxis::products::files::lock_satellite_folder(&e.products, "SCD2").unwrap();
    let earlier = {
        let runner = e.runner();
        tokio::spawn(async move {
            runner
                .run(
                    d("2002-03-12"),
                    Trigger::Api,
                    false,
                    &spinaxis::work::Work::new(),
                )
                .await
        })
    };
    // the earlier night's outputs are stored; its files wait for the folder
    let stored_within = std::time::Instant::now();
    while e
        .store
        .latest_product("SCD2", "aem")
        .await
        .unwrap()
        .is_none()
    {
        assert!(
            stored_within.elapsed() < std::time::Duration::from_secs(STORED_WITHIN_S),
            "the earlier night stored nothing"
        );
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    }
    assert!(!earlier.is_finished());
    assert!(!dir.join("SCD2_2002-03-12.aem").exists());
    // meanwhile a later night is stored (its files go elsewhere)
    let later = night_by(
        &e.runner_with(|c| c.products_dir = None),
        "2002-03-13",
        Trigger::Api,
    )
    .await;
    assert_eq!(later.status, JobStatus::Succeeded, "{:?}", later.error);
    drop(writer);
    let earlier = ran(earlier.await.unwrap().unwrap());
    assert_eq!(earlier.status, JobStatus::Succeeded, "{:?}", earlier.error);
    assert!(dir.join("SCD2_2002-03-12.aem").is_file());
    for ext in ["aem", "csv"] {
        assert!(
            !dir.join(format!("latest.{ext}")).exists(),
            "latest.{ext} of a night earlier than one stored"
        );
    }
}

/// How long the earlier night may take to store its outputs (s).
const STORED_WITHIN_S: u64 = 60;
