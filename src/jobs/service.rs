//! The nightly scheduler inside `spinaxis serve`: recovers interrupted jobs at start-up,
//! then runs the job at every firing of the schedule until shutdown.

use std::future::Future;

use tokio::task::JoinHandle;

use super::runner::{NightlyRunner, Trigger};
use super::schedule::{Clock, Schedule, run_schedule};
use super::settings::JobSettings;
use crate::store::Store;
use crate::work::Work;

/// Starts the scheduler task (when enabled). Await the handle after `shutdown` resolved
/// so a job in progress finishes before the database closes.
pub fn spawn_scheduler<C, S>(
    store: Store,
    settings: &JobSettings,
    clock: C,
    shutdown: S,
) -> Option<JoinHandle<()>>
where
    C: Clock,
    S: Future<Output = ()> + Send + 'static,
{
    if !settings.scheduler_enabled {
        tracing::info!("nightly scheduler disabled");
        return None;
    }
    let runner = NightlyRunner::new(store, settings.config.clone());
    let schedule: Schedule = settings.schedule.clone();
    Some(tokio::spawn(async move {
        match runner.recover_interrupted(&Work::new()).await {
            Ok(jobs) if !jobs.is_empty() => {
                tracing::warn!(count = jobs.len(), "recovered interrupted nightly jobs")
            }
            Ok(_) => {}
            Err(e) => tracing::error!(error = %e, "recovering interrupted nightly jobs failed"),
        }
        tracing::info!(%schedule, "nightly scheduler started");
        let job_runner = runner.clone();
        run_schedule(
            schedule,
            clock,
            move |date| {
                let runner = job_runner.clone();
                async move {
                    match runner.run(date, Trigger::Schedule, false, &Work::new()).await {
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
