//! How a SQLite error becomes a [`StoreError`]: contention (the single writer's lock
//! held past the busy timeout, a locked table, no pooled connection free in time) is
//! [`StoreError::Busy`] — the API answers 503 with `Retry-After`, never 500; a value the
//! schema's CHECK constraints refuse is [`StoreError::Invalid`] (the API validates first,
//! so this is the last line); anything else stays [`StoreError::Database`].
//!
//! Contention policy (README "API"): every write is one `BEGIN IMMEDIATE` transaction,
//! so it takes the write lock before reading anything and never fails half-way; a
//! writer waits for the lock up to [`BUSY_TIMEOUT`] and a request for a pooled
//! connection up to [`ACQUIRE_TIMEOUT`]; bulk imports write their rows in multi-row
//! statements inside their one transaction, so the lock is held briefly.

use std::time::Duration;

use super::StoreError;

/// How long a write waits for SQLite's write lock before it is [`StoreError::Busy`].
pub const BUSY_TIMEOUT: Duration = Duration::from_secs(10);
/// How long a query waits for a free pooled connection before it is
/// [`StoreError::Busy`].
pub const ACQUIRE_TIMEOUT: Duration = Duration::from_secs(10);

/// Attempts at a job's end (a nightly row's, a work job's) when the store stays busy
/// past [`BUSY_TIMEOUT`]: an end that is not stored leaves the row running under a live
/// process until the next start's recovery.
pub const END_WRITE_ATTEMPTS: u32 = 4;
/// Pause after the first busy attempt at a job's end; it doubles after each further one
/// (0.5, 1 and 2 s between the [`END_WRITE_ATTEMPTS`]: 3.5 s of waiting besides each
/// attempt's own [`BUSY_TIMEOUT`]).
pub const END_WRITE_PAUSE: Duration = Duration::from_millis(500);

/// The pause after the `attempt`-th try (1-based) of something the store refused busy:
/// `first`, doubling with each further attempt, at most `longest` — the one back-off of
/// every busy retry (a job's end here, a scheduled night in `jobs::service`).
pub fn doubling_pause(first: Duration, attempt: u32, longest: Duration) -> Duration {
    first
        .saturating_mul(2u32.saturating_pow(attempt.saturating_sub(1)))
        .min(longest)
}

/// Runs the write `write` until the store does not refuse it busy, at most
/// [`END_WRITE_ATTEMPTS`] times, with a pause from [`END_WRITE_PAUSE`] doubling between
/// them (a bounded wait that gives a lock held for a while time to go); any other outcome
/// is returned at once. `what` names the write in the log.
pub async fn retry_when_busy<T, F, Fut>(what: &str, write: F) -> Result<T, StoreError>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Result<T, StoreError>>,
{
    retry_busy(
        &format!("storing {what}"),
        END_WRITE_PAUSE,
        Duration::MAX,
        GiveUp::AfterAttempts(END_WRITE_ATTEMPTS),
        write,
    )
    .await
}

/// When [`retry_busy`] gives up and returns the last busy error.
#[derive(Debug, Clone, Copy)]
enum GiveUp {
    /// After this many attempts in all.
    AfterAttempts(u32),
    /// Once this long has passed since the first attempt (the last pause is cut to it).
    AfterWait(Duration),
}

/// The one busy retry: runs `step` until the store does not refuse it busy or `give_up`
/// says so, pausing from `first` and doubling up to `longest` between attempts (each
/// attempt also waits its own busy timeout), with a warning naming `what` at each; any
/// other outcome is returned at once.
async fn retry_busy<T, F, Fut>(
    what: &str,
    first: Duration,
    longest: Duration,
    give_up: GiveUp,
    mut step: F,
) -> Result<T, StoreError>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Result<T, StoreError>>,
{
    let started = tokio::time::Instant::now();
    let mut attempt = 1;
    loop {
        let again = match give_up {
            GiveUp::AfterAttempts(n) => attempt < n,
            GiveUp::AfterWait(wait) => started.elapsed() < wait,
        };
        match step().await {
            Err(StoreError::Busy(cause)) if again => {
                let mut pause = doubling_pause(first, attempt, longest);
                if let GiveUp::AfterWait(wait) = give_up {
                    pause = pause.min(wait.saturating_sub(started.elapsed()));
                }
                tracing::warn!(
                    attempt,
                    %cause,
                    waited_s = started.elapsed().as_secs(),
                    pause_ms = pause.as_millis() as u64,
                    "{what}: another process holds the database's write lock; waiting for it"
                );
                attempt += 1;
                tokio::time::sleep(pause).await;
            }
            other => return other,
        }
    }
}

/// How long a process's start waits out a database whose write lock another process
/// holds (an import, a backup, an operator's `sqlite3`): the migrations, the bundled-data
/// decision and the recovery of interrupted work each wait up to this long, so that a
/// server restarted beside a long write starts once the write is done instead of
/// exiting.
pub const START_BUSY_WAIT: Duration = Duration::from_secs(300);
/// Pause after the first busy attempt of a start; it doubles after each further one, up
/// to [`START_BUSY_PAUSE_LONGEST`].
pub const START_BUSY_PAUSE: Duration = Duration::from_millis(500);
/// The longest pause between two busy attempts of a start.
pub const START_BUSY_PAUSE_LONGEST: Duration = Duration::from_secs(5);

/// Runs `step` until the store does not refuse it busy or `longest` has passed since the
/// first attempt (then the last busy error is returned); pauses from
/// [`START_BUSY_PAUSE`], doubling up to [`START_BUSY_PAUSE_LONGEST`], lie between the
/// attempts, each of which also waits up to its own busy timeout. Any other outcome is
/// returned at once. `what` names the step in the log, where every wait is a warning
/// that says what it waits for.
pub async fn wait_out_busy<T, F, Fut>(
    what: &str,
    longest: Duration,
    step: F,
) -> Result<T, StoreError>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Result<T, StoreError>>,
{
    retry_busy(
        what,
        START_BUSY_PAUSE,
        START_BUSY_PAUSE_LONGEST,
        GiveUp::AfterWait(longest),
        step,
    )
    .await
}

/// SQLite's primary result codes for contention (extended codes carry them in the low
/// byte): `SQLITE_BUSY` and `SQLITE_LOCKED`.
const SQLITE_BUSY: i64 = 5;
const SQLITE_LOCKED: i64 = 6;

/// Whether a database error is SQLite contention (busy or locked, any extended code).
fn is_contention(e: &dyn sqlx::error::DatabaseError) -> bool {
    let code = e.code().and_then(|c| c.parse::<i64>().ok());
    matches!(code.map(|c| c & 0xff), Some(SQLITE_BUSY | SQLITE_LOCKED))
        || e.message().contains("database is locked")
        || e.message().contains("database table is locked")
}

/// A migration that could not take the write lock is contention like any other write
/// ([`StoreError::Busy`], which a start waits out); any other failure of the migrations
/// is [`StoreError::Migrate`].
impl From<sqlx::migrate::MigrateError> for StoreError {
    fn from(e: sqlx::migrate::MigrateError) -> Self {
        use sqlx::migrate::MigrateError;
        match &e {
            MigrateError::Execute(sqlx::Error::Database(d))
            | MigrateError::ExecuteMigration(sqlx::Error::Database(d), _)
                if is_contention(d.as_ref()) =>
            {
                StoreError::Busy(format!("applying the migrations: {}", d.message()))
            }
            _ => StoreError::Migrate(e),
        }
    }
}

impl From<sqlx::Error> for StoreError {
    fn from(e: sqlx::Error) -> Self {
        match &e {
            sqlx::Error::PoolTimedOut => StoreError::Busy(format!(
                "no database connection was free within {} s",
                ACQUIRE_TIMEOUT.as_secs()
            )),
            sqlx::Error::Database(d) if is_contention(d.as_ref()) => {
                StoreError::Busy(d.message().to_owned())
            }
            sqlx::Error::Database(d) if d.is_check_violation() => StoreError::Invalid(format!(
                "a value is outside what the store accepts ({})",
                d.message()
                    .strip_prefix("CHECK constraint failed: ")
                    .unwrap_or("a CHECK constraint")
            )),
            _ => StoreError::Database(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicU32, Ordering};

    /// The pauses between the attempts at a write the store keeps refusing busy (ms).
    const BACKED_OFF_MS: u64 = 3_500;

    /// A write refused busy is tried again, at most [`END_WRITE_ATTEMPTS`] times in all,
    /// with pauses that double; any other outcome is returned at once.
    #[tokio::test(start_paused = true)]
    async fn a_busy_write_is_tried_again_a_bounded_number_of_times() {
        let calls = AtomicU32::new(0);
        let busy_twice = retry_when_busy("a test write", || {
            let n = calls.fetch_add(1, Ordering::SeqCst);
            async move {
                if n < 2 {
                    Err(StoreError::Busy("database is locked".into()))
                } else {
                    Ok(n)
                }
            }
        })
        .await;
        assert_eq!(busy_twice.unwrap(), 2);
        assert_eq!(calls.load(Ordering::SeqCst), 3);

        calls.store(0, Ordering::SeqCst);
        let started = tokio::time::Instant::now();
        let always_busy: Result<(), StoreError> = retry_when_busy("a test write", || {
            calls.fetch_add(1, Ordering::SeqCst);
            async { Err(StoreError::Busy("database is locked".into())) }
        })
        .await;
        assert!(matches!(always_busy, Err(StoreError::Busy(_))));
        assert_eq!(calls.load(Ordering::SeqCst), END_WRITE_ATTEMPTS);
        // backing off: 0.5 + 1 + 2 s between the four attempts, then it gives up
        assert_eq!(started.elapsed(), Duration::from_millis(BACKED_OFF_MS));

        calls.store(0, Ordering::SeqCst);
        let other: Result<(), StoreError> = retry_when_busy("a test write", || {
            calls.fetch_add(1, Ordering::SeqCst);
            async { Err(StoreError::Corrupt("x".into())) }
        })
        .await;
        assert!(matches!(other, Err(StoreError::Corrupt(_))));
        assert_eq!(calls.load(Ordering::SeqCst), 1);
    }

    /// The wait of a start that the store keeps refusing busy, in the paused test clock.
    const START_WAIT_IN_TEST: Duration = Duration::from_secs(20);

    /// A start's step refused busy is tried again until it is not, and given up only once
    /// the whole wait has passed, with pauses that double to at most 5 s; any other
    /// outcome is returned at once.
    #[tokio::test(start_paused = true)]
    async fn a_busy_start_waits_for_the_lock_for_a_bounded_time() {
        let calls = AtomicU32::new(0);
        let busy_for_a_while = wait_out_busy("a test start", START_WAIT_IN_TEST, || {
            let n = calls.fetch_add(1, Ordering::SeqCst);
            async move {
                if n < 5 {
                    Err(StoreError::Busy("database is locked".into()))
                } else {
                    Ok(n)
                }
            }
        })
        .await;
        assert_eq!(busy_for_a_while.unwrap(), 5);

        calls.store(0, Ordering::SeqCst);
        let started = tokio::time::Instant::now();
        let always_busy: Result<(), StoreError> =
            wait_out_busy("a test start", START_WAIT_IN_TEST, || {
                calls.fetch_add(1, Ordering::SeqCst);
                async { Err(StoreError::Busy("database is locked".into())) }
            })
            .await;
        assert!(matches!(always_busy, Err(StoreError::Busy(_))));
        // 0.5 + 1 + 2 + 4 + 5 + 5 + 2.5 s (the last pause cut to the wait's end), then the
        // last attempt at 20 s
        assert_eq!(started.elapsed(), START_WAIT_IN_TEST);
        assert_eq!(calls.load(Ordering::SeqCst), 8);

        calls.store(0, Ordering::SeqCst);
        let other: Result<(), StoreError> =
            wait_out_busy("a test start", START_WAIT_IN_TEST, || {
                calls.fetch_add(1, Ordering::SeqCst);
                async { Err(StoreError::Corrupt("x".into())) }
            })
            .await;
        assert!(matches!(other, Err(StoreError::Corrupt(_))));
        assert_eq!(calls.load(Ordering::SeqCst), 1);
    }
}
