//! The nightly scheduler under a controlled clock: tokio's clock is paused, so the
//! scheduler's sleeps complete as soon as every task is idle and days pass without real
//! waiting. Each firing records the clock's time.

use std::sync::{Arc, Mutex};

use crate::support::dates::utc;
use chrono::{DateTime, NaiveDate, Utc};
use spinaxis::jobs::schedule::{Clock, Schedule, TokioClock, run_schedule};

/// (date passed to the job, clock time when it ran)
type Firing = (NaiveDate, DateTime<Utc>);

/// Runs the scheduler from `start` until the clock passes `until`; returns (date passed to
/// the job, clock time when the job ran) for every firing.
async fn fire_times(schedule: &str, start: &str, until: &str) -> Vec<Firing> {
    let clock = TokioClock::starting_at(utc(start));
    let fired: Arc<Mutex<Vec<Firing>>> = Arc::default();
    let log = fired.clone();
    let job_clock = clock;
    let stop_clock = clock;
    let until = utc(until);
    let wall = std::time::Instant::now();
    let ran = run_schedule(
        Schedule::parse(schedule).unwrap(),
        clock,
        move |date| {
            let log = log.clone();
            async move {
                log.lock().unwrap().push((date, job_clock.now()));
            }
        },
        async move { stop_clock.sleep_until(until).await },
    )
    .await;
    // no real waiting: days of schedule in well under a second of wall time
    assert!(
        wall.elapsed() < std::time::Duration::from_secs(2),
        "{:?}",
        wall.elapsed()
    );
    let fired = fired.lock().unwrap().clone();
    assert_eq!(ran, fired.iter().map(|f| f.0).collect::<Vec<_>>());
    fired
}

#[tokio::test(start_paused = true)]
async fn fires_at_the_configured_time_once_per_day_and_again_the_next_day() {
    let fired = fire_times("02:00", "2026-09-01T01:59:00Z", "2026-09-03T12:00:00Z").await;
    assert_eq!(
        fired,
        vec![
            (
                NaiveDate::from_ymd_opt(2026, 9, 1).unwrap(),
                utc("2026-09-01T02:00:00Z")
            ),
            (
                NaiveDate::from_ymd_opt(2026, 9, 2).unwrap(),
                utc("2026-09-02T02:00:00Z")
            ),
            (
                NaiveDate::from_ymd_opt(2026, 9, 3).unwrap(),
                utc("2026-09-03T02:00:00Z")
            ),
        ]
    );
}

#[tokio::test(start_paused = true)]
async fn started_after_the_time_it_waits_for_the_next_day() {
    let fired = fire_times("02:00", "2026-09-01T02:00:01Z", "2026-09-02T23:00:00Z").await;
    assert_eq!(
        fired,
        vec![(
            NaiveDate::from_ymd_opt(2026, 9, 2).unwrap(),
            utc("2026-09-02T02:00:00Z")
        )]
    );
}

#[tokio::test(start_paused = true)]
async fn cron_expression_fires_at_its_time() {
    let fired = fire_times("30 1 * * *", "2026-09-01T00:00:00Z", "2026-09-02T12:00:00Z").await;
    assert_eq!(
        fired.iter().map(|f| f.1).collect::<Vec<_>>(),
        vec![utc("2026-09-01T01:30:00Z"), utc("2026-09-02T01:30:00Z")]
    );
}

#[tokio::test(start_paused = true)]
async fn a_cron_matching_several_times_a_day_still_runs_once_per_date() {
    // every 6 hours: 00, 06, 12, 18 — the per-date job runs at the first match of each day
    let fired = fire_times(
        "0 */6 * * *",
        "2026-09-01T03:00:00Z",
        "2026-09-03T01:00:00Z",
    )
    .await;
    assert_eq!(
        fired.iter().map(|f| f.1).collect::<Vec<_>>(),
        vec![
            utc("2026-09-01T06:00:00Z"),
            utc("2026-09-02T00:00:00Z"),
            utc("2026-09-03T00:00:00Z")
        ]
    );
}

#[tokio::test(start_paused = true)]
async fn shutdown_before_the_first_firing_runs_nothing() {
    let fired = fire_times("02:00", "2026-09-01T03:00:00Z", "2026-09-02T01:59:59Z").await;
    assert!(fired.is_empty());
}
