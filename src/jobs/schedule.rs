//! When the nightly job runs: a daily UTC time (`HH:MM`) or a cron expression, a clock
//! that tests can control, and the scheduler loop.
//!
//! The loop asks the [`Clock`] for the time, computes the next firing time strictly after
//! it, sleeps until then through the clock, and calls the job with the UTC calendar date
//! of the firing. It fires **at most once per UTC date**: a cron expression that matches
//! several times a day (`0 */6 * * *`) still runs the job once that day, since the job is
//! per date. Tests drive it with [`TokioClock`] under `tokio::time::pause`, so days pass
//! in microseconds and nothing really waits.
//!
//! **A missed night.** A server started after today's firing time (a restart or a deploy
//! across it) runs today's job at once ([`catch_up_date`], [`run_schedule_catching_up`])
//! unless today's job has finished, is cancelled or runs elsewhere. Only today's: the
//! nights of a longer stop are run by hand (`spinaxis nightly --date`,
//! `POST /api/v1/jobs/nightly`), as an operator who stopped the server for a week does
//! not want a week of nights run at its start.

use std::future::Future;
use std::str::FromStr;

use chrono::{DateTime, Duration, NaiveDate, NaiveTime, Utc};

use super::runner::MAX_ATTEMPTS;
use crate::store::jobs::{Job, JobStatus};

/// The default nightly time (02:00 UTC).
pub const DEFAULT_SCHEDULE: &str = "02:00";

/// Errors of [`Schedule::parse`].
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ScheduleError {
    /// Neither `HH:MM` nor a valid cron expression.
    #[error("schedule {text:?} is neither a UTC time HH:MM nor a valid cron expression: {reason}")]
    Invalid {
        /// The text given.
        text: String,
        /// Why the cron parser refused it.
        reason: String,
    },
    /// The cron expression never fires again.
    #[error("schedule {text:?} has no future firing time")]
    NeverFires {
        /// The text given.
        text: String,
    },
}

/// A nightly schedule, in UTC.
#[derive(Debug, Clone)]
pub enum Schedule {
    /// Every day at this UTC time of day.
    DailyAt(NaiveTime),
    /// A cron expression (5 fields, minute granularity; 6 with seconds), evaluated in UTC
    /// by the `croner` crate.
    Cron(Box<croner::Cron>),
}

impl Schedule {
    /// Parses `HH:MM` (24 h, UTC) or a cron expression such as `30 1 * * *`.
    pub fn parse(text: &str) -> Result<Schedule, ScheduleError> {
        let t = text.trim();
        if let Ok(time) = NaiveTime::parse_from_str(t, "%H:%M") {
            return Ok(Schedule::DailyAt(time));
        }
        let cron = croner::Cron::from_str(t).map_err(|e| ScheduleError::Invalid {
            text: t.to_string(),
            reason: e.to_string(),
        })?;
        let schedule = Schedule::Cron(Box::new(cron));
        // reject expressions that can never fire (e.g. 30 February)
        if schedule.next_after(Utc::now()).is_none() {
            return Err(ScheduleError::NeverFires {
                text: t.to_string(),
            });
        }
        Ok(schedule)
    }

    /// The first firing time strictly after `now`; `None` when there is none.
    pub fn next_after(&self, now: DateTime<Utc>) -> Option<DateTime<Utc>> {
        match self {
            Schedule::DailyAt(time) => {
                let today = now.date_naive().and_time(*time).and_utc();
                Some(if today > now {
                    today
                } else {
                    today + Duration::days(1)
                })
            }
            Schedule::Cron(cron) => cron.find_next_occurrence(&now, false).ok(),
        }
    }

    /// The first firing of `now`'s UTC date if it is at or before `now` (today's night
    /// has come); `None` when today's first firing is still to come or there is none
    /// today.
    pub fn fired_today_by(&self, now: DateTime<Utc>) -> Option<DateTime<Utc>> {
        let midnight = now.date_naive().and_time(NaiveTime::MIN).and_utc();
        let first = match self {
            Schedule::DailyAt(time) => now.date_naive().and_time(*time).and_utc(),
            Schedule::Cron(cron) => cron.find_next_occurrence(&midnight, true).ok()?,
        };
        (first <= now && first.date_naive() == now.date_naive()).then_some(first)
    }
}

/// The date whose nightly job a scheduler started at `now` runs at once, as a night that
/// a stop across its time missed: today's (UTC, the date the firing would have passed,
/// as [`run_schedule`] dates a firing) when today's firing time has passed
/// ([`Schedule::fired_today_by`]) and `todays_job`, the row of today's job if any, has
/// not finished — none, or failed fewer than [`MAX_ATTEMPTS`] times (a night that failed
/// that often is left to the operator, as the start-up recovery leaves it). A job that
/// succeeded, was cancelled (final) or is queued or running (in another process, or
/// recovered by this start) is left alone. Never an earlier date.
pub fn catch_up_date(
    schedule: &Schedule,
    now: DateTime<Utc>,
    todays_job: Option<&Job>,
) -> Option<NaiveDate> {
    let fired = schedule.fired_today_by(now)?;
    let unfinished = match todays_job {
        None => true,
        Some(job) => job.status == JobStatus::Failed && job.attempts < MAX_ATTEMPTS,
    };
    unfinished.then(|| fired.date_naive())
}

impl PartialEq for Schedule {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Schedule::DailyAt(a), Schedule::DailyAt(b)) => a == b,
            (Schedule::Cron(a), Schedule::Cron(b)) => a.as_str() == b.as_str(),
            _ => false,
        }
    }
}

impl std::fmt::Display for Schedule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Schedule::DailyAt(t) => write!(f, "daily at {} UTC", t.format("%H:%M")),
            Schedule::Cron(c) => write!(f, "cron '{}' (UTC)", c.as_str()),
        }
    }
}

/// A source of UTC time that can also sleep until a UTC instant.
pub trait Clock: Send + Sync + 'static {
    /// The current time (UTC).
    fn now(&self) -> DateTime<Utc>;
    /// Completes at or after `deadline` (by this clock).
    fn sleep_until(&self, deadline: DateTime<Utc>) -> impl Future<Output = ()> + Send;
}

/// The system clock. Sleeps in slices of at most a minute and re-reads the wall clock, so
/// a clock step (NTP, suspend) delays a firing by at most a minute.
#[derive(Debug, Clone, Copy, Default)]
pub struct SystemClock;

impl Clock for SystemClock {
    fn now(&self) -> DateTime<Utc> {
        Utc::now()
    }

    async fn sleep_until(&self, deadline: DateTime<Utc>) {
        loop {
            let left = deadline - Utc::now();
            if left <= Duration::zero() {
                return;
            }
            let slice = left
                .to_std()
                .unwrap_or_default()
                .min(std::time::Duration::from_secs(60));
            tokio::time::sleep(slice).await;
        }
    }
}

/// A clock that starts at a chosen UTC instant and advances with tokio's clock. Under
/// `tokio::time::pause()` (e.g. `#[tokio::test(start_paused = true)]`) tokio jumps straight
/// to the next timer whenever every task is idle, so a test can let days pass without
/// waiting; `tokio::time::advance` moves it by hand.
#[derive(Debug, Clone, Copy)]
pub struct TokioClock {
    start_utc: DateTime<Utc>,
    start_instant: tokio::time::Instant,
}

impl TokioClock {
    /// A clock that reads `start_utc` now.
    pub fn starting_at(start_utc: DateTime<Utc>) -> Self {
        Self {
            start_utc,
            start_instant: tokio::time::Instant::now(),
        }
    }
}

impl Clock for TokioClock {
    fn now(&self) -> DateTime<Utc> {
        let elapsed = tokio::time::Instant::now() - self.start_instant;
        self.start_utc + Duration::from_std(elapsed).unwrap_or_else(|_| Duration::zero())
    }

    async fn sleep_until(&self, deadline: DateTime<Utc>) {
        let offset = (deadline - self.start_utc).to_std().unwrap_or_default();
        tokio::time::sleep_until(self.start_instant + offset).await;
    }
}

/// A clock that moves only when told to ([`ManualClock::set`], [`ManualClock::advance`]);
/// for tests that must not race real time. [`ManualClock::sleeps_started`] counts the
/// `sleep_until` calls made so far, so a test can wait until the scheduler is asleep
/// again before moving the clock.
#[derive(Debug, Clone)]
pub struct ManualClock {
    now: std::sync::Arc<tokio::sync::watch::Sender<DateTime<Utc>>>,
    sleeps: std::sync::Arc<tokio::sync::watch::Sender<u64>>,
}

impl ManualClock {
    /// A clock reading `start`.
    pub fn new(start: DateTime<Utc>) -> Self {
        Self {
            now: std::sync::Arc::new(tokio::sync::watch::Sender::new(start)),
            sleeps: std::sync::Arc::new(tokio::sync::watch::Sender::new(0)),
        }
    }

    /// Sets the time (sleepers whose deadline has come wake up).
    pub fn set(&self, t: DateTime<Utc>) {
        self.now.send_replace(t);
    }

    /// Moves the time forward by `d`.
    pub fn advance(&self, d: Duration) {
        self.now.send_modify(|t| *t += d);
    }

    /// Waits until at least `n` `sleep_until` calls have started.
    pub async fn sleeps_started(&self, n: u64) {
        let mut rx = self.sleeps.subscribe();
        let _ = rx.wait_for(|c| *c >= n).await;
    }
}

impl Clock for ManualClock {
    fn now(&self) -> DateTime<Utc> {
        *self.now.borrow()
    }

    async fn sleep_until(&self, deadline: DateTime<Utc>) {
        let mut rx = self.now.subscribe();
        self.sleeps.send_modify(|c| *c += 1);
        let _ = rx.wait_for(|t| *t >= deadline).await;
    }
}

/// Runs `job(date)` at every firing of `schedule` (at most once per UTC date) until
/// `shutdown` completes. A job still running when `shutdown` completes is finished first
/// (the job itself is crash-safe, see the runner). Returns the dates it ran.
pub async fn run_schedule<C, F, Fut, S>(
    schedule: Schedule,
    clock: C,
    job: F,
    shutdown: S,
) -> Vec<NaiveDate>
where
    C: Clock,
    F: FnMut(NaiveDate) -> Fut,
    Fut: Future<Output = ()>,
    S: Future<Output = ()>,
{
    run_schedule_catching_up(schedule, clock, None, job, shutdown).await
}

/// [`run_schedule`] that first runs `job(date)` for `catch_up` (a missed night,
/// [`catch_up_date`]) at once, unless `shutdown` has already completed; that date counts
/// as run, so a later firing the same UTC date does not run it again.
pub async fn run_schedule_catching_up<C, F, Fut, S>(
    schedule: Schedule,
    clock: C,
    catch_up: Option<NaiveDate>,
    mut job: F,
    shutdown: S,
) -> Vec<NaiveDate>
where
    C: Clock,
    F: FnMut(NaiveDate) -> Fut,
    Fut: Future<Output = ()>,
    S: Future<Output = ()>,
{
    let mut ran: Vec<NaiveDate> = Vec::new();
    tokio::pin!(shutdown);
    if let Some(date) = catch_up {
        tokio::select! {
            biased;
            _ = &mut shutdown => return ran,
            _ = std::future::ready(()) => {}
        }
        tracing::info!(%date, "the nightly schedule's time today passed before the start: running today's job now");
        job(date).await;
        ran.push(date);
    }
    loop {
        let now = clock.now();
        let Some(next) = schedule.next_after(now) else {
            tracing::warn!(%schedule, "the nightly schedule never fires again; scheduler stops");
            return ran;
        };
        tokio::select! {
            _ = &mut shutdown => return ran,
            _ = clock.sleep_until(next) => {}
        }
        let date = next.date_naive();
        if ran.last() == Some(&date) {
            continue;
        }
        tracing::info!(%date, at = %next, "nightly schedule fired");
        job(date).await;
        ran.push(date);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn utc(s: &str) -> DateTime<Utc> {
        DateTime::parse_from_rfc3339(s).unwrap().with_timezone(&Utc)
    }

    #[test]
    fn parses_hh_mm_and_cron() {
        let s = Schedule::parse("02:00").unwrap();
        assert_eq!(
            s.next_after(utc("2026-09-01T01:59:00Z")),
            Some(utc("2026-09-01T02:00:00Z"))
        );
        assert_eq!(
            s.next_after(utc("2026-09-01T02:00:00Z")),
            Some(utc("2026-09-02T02:00:00Z"))
        );
        let c = Schedule::parse("30 1 * * *").unwrap();
        assert_eq!(
            c.next_after(utc("2026-09-01T02:00:00Z")),
            Some(utc("2026-09-02T01:30:00Z"))
        );
        assert!(matches!(
            Schedule::parse("25:00"),
            Err(ScheduleError::Invalid { .. })
        ));
        assert!(matches!(
            Schedule::parse("every night"),
            Err(ScheduleError::Invalid { .. })
        ));
    }

    fn job_of(date: &str, status: JobStatus, attempts: i64) -> Job {
        Job {
            id: 9,
            kind: "nightly".into(),
            for_date: date.parse().unwrap(),
            status,
            trigger: "schedule".into(),
            attempts,
            created_at: format!("{date}T02:00:00Z"),
            started_at: None,
            finished_at: None,
            heartbeat_at: None,
            error: None,
            summary: None,
            owner: None,
            lease_until: None,
            request: None,
        }
    }

    /// A server started after today's firing time runs today's job at once, unless it has
    /// finished, was cancelled or runs already; never a night before today.
    #[test]
    fn a_start_after_todays_time_catches_up_today_and_only_today() {
        let daily = Schedule::parse("02:00").unwrap();
        let today = NaiveDate::from_ymd_opt(2026, 9, 1);
        // two minutes after the time, no job yet: today's, at once
        assert_eq!(
            catch_up_date(&daily, utc("2026-09-01T02:02:00Z"), None),
            today
        );
        // at the very time too (the loop would wait for tomorrow's)
        assert_eq!(
            catch_up_date(&daily, utc("2026-09-01T02:00:00Z"), None),
            today
        );
        // before the time: the loop fires today, nothing to catch up
        assert_eq!(
            catch_up_date(&daily, utc("2026-09-01T01:59:59Z"), None),
            None
        );
        // late in the day, after a stop of a week: today's only
        assert_eq!(
            catch_up_date(&daily, utc("2026-09-01T23:59:00Z"), None),
            today
        );
        let at = utc("2026-09-01T08:00:00Z");
        for (status, attempts, runs) in [
            (JobStatus::Failed, 1, true),
            (JobStatus::Failed, MAX_ATTEMPTS - 1, true),
            (JobStatus::Failed, MAX_ATTEMPTS, false),
            (JobStatus::Succeeded, 1, false),
            (JobStatus::Cancelled, 1, false),
            (JobStatus::Running, 1, false),
            (JobStatus::Queued, 1, false),
        ] {
            let job = job_of("2026-09-01", status, attempts);
            assert_eq!(
                catch_up_date(&daily, at, Some(&job)),
                today.filter(|_| runs),
                "{status:?} after {attempts} attempts"
            );
        }
        // a cron expression: once its first firing of the day has passed
        let cron = Schedule::parse("30 1,13 * * *").unwrap();
        assert_eq!(
            catch_up_date(&cron, utc("2026-09-01T01:29:00Z"), None),
            None
        );
        assert_eq!(
            catch_up_date(&cron, utc("2026-09-01T01:31:00Z"), None),
            today
        );
        // a cron expression that does not fire today: nothing
        let mondays = Schedule::parse("0 2 * * 1").unwrap(); // 2026-09-01 is a Tuesday
        assert_eq!(
            catch_up_date(&mondays, utc("2026-09-01T12:00:00Z"), None),
            None
        );
    }
}
