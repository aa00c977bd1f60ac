//! The nightly scheduler inside `spinaxis serve`: recovers interrupted jobs at start-up
//! and whenever a job is found abandoned later (also when the scheduler is disabled),
//! runs today's job at once when a stop across its time missed it, and runs the job at
//! every firing of the schedule until shutdown, trying a night again while the store is
//! busy.

use std::future::Future;
use std::sync::Arc;

use chrono::{DateTime, NaiveDate, Utc};
use tokio::task::JoinHandle;

use super::runner::{JobError, NIGHTLY, NightlyRunner, Trigger};
use super::schedule::{Clock, Schedule, catch_up_date, run_schedule_catching_up};
use super::settings::JobSettings;
use crate::store::sqlite_error::doubling_pause;
use crate::store::{Store, StoreError};
use crate::work::Work;

/// First wait before a scheduled night that met a busy store is tried again.
pub const BUSY_RETRY_FIRST: std::time::Duration = std::time::Duration::from_secs(5);
/// Longest wait between two attempts of a night that meets a busy store.
pub const BUSY_RETRY_LONGEST: std::time::Duration = std::time::Duration::from_secs(600);
/// A night that meets a busy store is not tried again within this of the schedule's next
/// firing (s), which runs the next night.
pub const BUSY_RETRY_MARGIN_S: i64 = 60;

/// When a scheduled night whose attempt number `attempt` (1: the firing's) met a busy
/// store at `now` is tried again: after [`BUSY_RETRY_FIRST`], doubling with each attempt
/// up to [`BUSY_RETRY_LONGEST`]; `None` (given up) when that would be within
/// [`BUSY_RETRY_MARGIN_S`] of `next_firing`.
pub fn busy_retry_at(
    now: DateTime<Utc>,
    attempt: u32,
    next_firing: Option<DateTime<Utc>>,
) -> Option<DateTime<Utc>> {
    let pause = doubling_pause(BUSY_RETRY_FIRST, attempt, BUSY_RETRY_LONGEST);
    let wait = chrono::Duration::from_std(pause).ok()?;
    let at = now + wait;
    match next_firing {
        Some(next) if at + chrono::Duration::seconds(BUSY_RETRY_MARGIN_S) >= next => None,
        _ => Some(at),
    }
}

/// Starts the task that recovers interrupted jobs and then, when enabled, runs the
/// schedule. Await the handle after `shutdown` resolved so a job in progress finishes
/// before the database closes.
///
/// Every run (the recovery and each scheduled night) first takes one of `slots`, the
/// server's nightly slots (those of the nightly runs over HTTP, apart from the slots the
/// simulations, prediction runs and evaluations share), so that the nightly runs are
/// bounded together and never wait behind ad-hoc work, and computes under `work`: interrupting it (the server does at
/// shutdown, [`Work::interrupt`]) stops a run in progress at its next check and leaves
/// the job to the next start's recovery, which runs it again at once. Each running job
/// is held in `store`'s handle, through which it is cancelled alone by its row's id
/// ([`Store::cancel_running_job`]).
///
/// Started after today's firing time, the scheduler runs today's job at once when it has
/// not finished ([`catch_up_date`]). A night that meets a busy store
/// ([`StoreError::Busy`]) is tried again ([`busy_retry_at`], a warning each time) until
/// it runs, the next firing is near, or `shutdown` completes.
pub fn spawn_scheduler<C, S>(
    store: Store,
    settings: &JobSettings,
    clock: C,
    shutdown: S,
    slots: Arc<tokio::sync::Semaphore>,
    work: Work,
) -> Option<JoinHandle<()>>
where
    C: Clock + Clone,
    S: Future<Output = ()> + Send + 'static,
{
    let enabled = settings.scheduler_enabled;
    let runner = NightlyRunner::new(store.clone(), settings.config.clone());
    let schedule: Schedule = settings.schedule.clone();
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    tokio::spawn(async move {
        shutdown.await;
        let _ = stop_tx.send(true);
    });
    Some(tokio::spawn(async move {
        let recovered = match Arc::clone(&slots).acquire_owned().await {
            Ok(_slot) => runner.recover_interrupted(&work).await,
            Err(e) => {
                tracing::error!(error = %e, "no slot for recovering interrupted nightly jobs");
                return;
            }
        };
        match recovered {
            Ok(jobs) if !jobs.is_empty() => {
                tracing::warn!(count = jobs.len(), "recovered interrupted nightly jobs")
            }
            Ok(_) => {}
            Err(e) => tracing::error!(error = %e, "recovering interrupted nightly jobs failed"),
        }
        let periodic = recover_periodically(runner.clone(), Arc::clone(&slots), work.clone());
        if !enabled {
            tracing::info!("nightly scheduler disabled");
            tokio::select! {
                () = stopped(stop_rx) => {}
                () = periodic => {}
            }
            return;
        }
        tracing::info!(%schedule, "nightly scheduler started");
        let now = clock.now();
        let todays_job = match store.job_for_date(NIGHTLY, now.date_naive()).await {
            Ok(job) => job,
            Err(e) => {
                // The run's claim still never runs a date twice.
                tracing::warn!(error = %e, "reading today's nightly job at start-up failed");
                None
            }
        };
        let catch_up = catch_up_date(&schedule, now, todays_job.as_ref());
        let night = Night {
            runner,
            slots,
            work,
            clock: clock.clone(),
            schedule: schedule.clone(),
            stop: stop_rx.clone(),
        };
        let scheduled = run_schedule_catching_up(
            schedule,
            clock,
            catch_up,
            move |date| {
                let night = night.clone();
                async move { night.run(date).await }
            },
            stopped(stop_rx),
        );
        tokio::select! {
            _ = scheduled => {}
            () = periodic => {}
        }
        tracing::info!("nightly scheduler stopped");
    }))
}

/// Completes once the scheduler's shutdown has.
async fn stopped(mut stop: tokio::sync::watch::Receiver<bool>) {
    let _ = stop.wait_for(|s| *s).await;
}

/// What a scheduled night needs: the runner, the slots, the shutdown's handle and
/// signal, and the clock and schedule its retries wait by.
#[derive(Clone)]
struct Night<C> {
    runner: NightlyRunner,
    slots: Arc<tokio::sync::Semaphore>,
    work: Work,
    clock: C,
    schedule: Schedule,
    stop: tokio::sync::watch::Receiver<bool>,
}

impl<C: Clock> Night<C> {
    /// Runs the scheduled job for `date`, trying again while the store is busy.
    async fn run(mut self, date: NaiveDate) {
        let mut attempt: u32 = 1;
        loop {
            let result = {
                let Ok(_slot) = Arc::clone(&self.slots).acquire_owned().await else {
                    tracing::error!(%date, "no slot for the scheduled nightly job");
                    return;
                };
                self.runner
                    .run(date, Trigger::Schedule, false, &self.work)
                    .await
            };
            let cause = match result {
                Ok(outcome) => {
                    let job = outcome.job();
                    tracing::info!(job_id = job.id, %date, status = job.status.as_str(), "scheduled nightly job done");
                    return;
                }
                Err(JobError::Store(StoreError::Busy(cause))) => cause,
                Err(e) => {
                    tracing::error!(%date, error = %e, "scheduled nightly job failed");
                    return;
                }
            };
            let now = self.clock.now();
            let Some(at) = busy_retry_at(now, attempt, self.schedule.next_after(now)) else {
                tracing::error!(%date, attempt, %cause, "scheduled nightly job failed: the store stayed busy until the next firing is near; not tried again");
                return;
            };
            tracing::warn!(%date, attempt, %cause, retry_at = %at, "scheduled nightly job met a busy store; trying again");
            tokio::select! {
                _ = self.stop.wait_for(|s| *s) => {
                    tracing::info!(%date, "shutdown: the scheduled nightly job is not tried again");
                    return;
                }
                () = self.clock.sleep_until(at) => {}
            }
            if self.work.is_cancelled() {
                return;
            }
            attempt += 1;
        }
    }
}

/// Runs the recovery of abandoned jobs again whenever a job is found abandoned after
/// start-up — a lease that passes later (an owner on another host, a container started
/// anew under another host name), an owner found gone later, or an attempt of this
/// server that ended without its end stored (a store busy past every retry) — every lease length
/// ([`super::runner::NightlyConfig::lease_s`], 1–60 s), so that such a job is run again
/// without waiting for the next start. Never returns (ends when dropped); stops looking
/// once `work` is cancelled (a shutdown).
async fn recover_periodically(
    runner: NightlyRunner,
    slots: Arc<tokio::sync::Semaphore>,
    work: Work,
) {
    let period = std::time::Duration::from_secs(runner.config().lease_s.clamp(1, 60) as u64);
    loop {
        tokio::time::sleep(period).await;
        if work.is_cancelled() {
            return std::future::pending().await;
        }
        match runner.any_abandoned().await {
            Ok(false) => continue,
            Ok(true) => {}
            Err(e) => {
                tracing::warn!(error = %e, "looking for abandoned nightly jobs failed");
                continue;
            }
        }
        let Ok(_slot) = Arc::clone(&slots).acquire_owned().await else {
            return std::future::pending().await;
        };
        match runner.recover_abandoned(&work).await {
            Ok(jobs) if !jobs.is_empty() => {
                tracing::warn!(count = jobs.len(), "recovered abandoned nightly jobs")
            }
            Ok(_) => {}
            Err(e) => tracing::error!(error = %e, "recovering abandoned nightly jobs failed"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn utc(s: &str) -> DateTime<Utc> {
        DateTime::parse_from_rfc3339(s).unwrap().with_timezone(&Utc)
    }

    /// A night that met a busy store is tried again 5 s later, then 10 s, 20 s, … at
    /// most ten minutes apart, and not once the next firing is within a minute.
    #[test]
    fn a_busy_night_is_tried_again_after_doubling_pauses_until_the_next_firing_is_near() {
        let now = utc("2026-09-01T02:00:00Z");
        let tomorrow = Some(utc("2026-09-02T02:00:00Z"));
        let waits: Vec<i64> = (1..=10)
            .map(|n| (busy_retry_at(now, n, tomorrow).unwrap() - now).num_seconds())
            .collect();
        assert_eq!(waits, vec![5, 10, 20, 40, 80, 160, 320, 600, 600, 600]);
        // a huge attempt number neither overflows nor waits longer
        assert_eq!(
            busy_retry_at(now, u32::MAX, tomorrow),
            Some(now + chrono::Duration::seconds(600))
        );
        // near the next firing: given up (that firing runs the next night)
        let late = utc("2026-09-02T01:58:00Z");
        assert_eq!(
            busy_retry_at(late, 1, tomorrow),
            Some(late + chrono::Duration::seconds(5))
        );
        assert_eq!(busy_retry_at(late, 6, tomorrow), None);
        assert_eq!(
            busy_retry_at(utc("2026-09-02T01:59:00Z"), 1, tomorrow),
            None
        );
        // a schedule that never fires again: tried on
        assert!(busy_retry_at(now, 3, None).is_some());
    }
}
