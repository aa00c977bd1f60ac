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
