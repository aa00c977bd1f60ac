//! The nightly scheduler inside `spinaxis serve`: recovers interrupted jobs at start-up
//! (also when the scheduler is disabled), then runs the job at every firing of the
//! schedule until shutdown.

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
        if !enabled {
            tracing::info!("nightly scheduler disabled");
            return;
        }
        tracing::info!(%schedule, "nightly scheduler started");
        let job_runner = runner.clone();
        run_schedule(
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
                        Err(e) => tracing::error!(%date, error = %e, "scheduled nightly job failed"),
                    }
                }
            },
            shutdown,
        )
        .await;
        tracing::info!("nightly scheduler stopped");
    }))
}
