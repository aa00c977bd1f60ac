//! The nightly scheduler inside `spinaxis serve`: recovers interrupted jobs at start-up
//! and whenever a job is found abandoned later (also when the scheduler is disabled),
//! and runs the job at every firing of the schedule until shutdown.

use std::future::Future;
use std::sync::Arc;

use tokio::task::JoinHandle;

use super::runner::{NightlyRunner, Trigger};
use super::schedule::{Clock, Schedule, run_schedule};
use super::settings::JobSettings;
use crate::store::Store;
use crate::work::Work;

/// Starts the task that recovers interrupted jobs and then, when enabled, runs the
/// schedule. Await the handle after `shutdown` resolved so a job in progress finishes
/// before the database closes.
///
/// Every run (the recovery and each scheduled night) first takes one of `slots`, the
/// server's slots of long computations, so that the bound on concurrent heavy work holds
/// for the scheduler too, and computes under `work`: interrupting it (the server does at
/// shutdown, [`Work::interrupt`]) stops a run in progress at its next check and leaves
/// the job to the next start's recovery, which runs it again at once.
pub fn spawn_scheduler<C, S>(
    store: Store,
    settings: &JobSettings,
    clock: C,
    shutdown: S,
    slots: Arc<tokio::sync::Semaphore>,
    work: Work,
) -> Option<JoinHandle<()>>
where
    C: Clock,
    S: Future<Output = ()> + Send + 'static,
{
    let enabled = settings.scheduler_enabled;
    let runner = NightlyRunner::new(store, settings.config.clone());
    let schedule: Schedule = settings.schedule.clone();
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
                () = shutdown => {}
                () = periodic => {}
            }
            return;
        }
        tracing::info!(%schedule, "nightly scheduler started");
        let job_runner = runner.clone();
        let scheduled = run_schedule(
            schedule,
            clock,
            move |date| {
                let runner = job_runner.clone();
                let slots = Arc::clone(&slots);
                let work = work.clone();
                async move {
                    let Ok(_slot) = slots.acquire_owned().await else {
                        tracing::error!(%date, "no slot for the scheduled nightly job");
                        return;
                    };
                    match runner.run(date, Trigger::Schedule, false, &work).await {
                        Ok(outcome) => {
                            let job = outcome.job();
                            tracing::info!(job_id = job.id, %date, status = job.status.as_str(), "scheduled nightly job done")
                        }
                        Err(e) => {
                            tracing::error!(%date, error = %e, "scheduled nightly job failed")
                        }
                    }
                }
            },
            shutdown,
        );
        tokio::select! {
            _ = scheduled => {}
            () = periodic => {}
        }
        tracing::info!("nightly scheduler stopped");
    }))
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
