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
pub async fn retry_when_busy<T, F, Fut>(what: &str, mut write: F) -> Result<T, StoreError>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Result<T, StoreError>>,
{
    let mut attempt = 1;
    loop {
        match write().await {
            Err(StoreError::Busy(cause)) if attempt < END_WRITE_ATTEMPTS => {
                let pause = doubling_pause(END_WRITE_PAUSE, attempt, Duration::MAX);
                tracing::warn!(attempt, %cause, pause_ms = pause.as_millis() as u64, "store busy when storing {what}; trying again");
                attempt += 1;
                tokio::time::sleep(pause).await;
            }
            other => return other,
        }
    }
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
}
