//! The SQLite store: every SQL statement of spinaxis lives in this module.
//!
//! Typed rows go in and domain types ([`Satellite`], [`DailyRecord`]) come out. The
//! database runs in WAL mode with foreign keys on; every multi-row write is one
//! `BEGIN IMMEDIATE` transaction, so a bulk import with any bad row writes nothing and
//! two concurrent writers serialize instead of failing half-way.
//!
//! Storage conventions (see `migrations/0001_init.sql`): a record's `date` is the
//! calendar day `YYYY-MM-DD` whose 00:00 UTC is its epoch; timestamps are
//! `YYYY-MM-DDTHH:MM:SSZ` (UTC); booleans are 0/1; JSON documents are TEXT.
//!
//! Files by concern: [`satellites`], [`records`], [`element_sets`], [`space_weather`],
//! [`runs`], [`tokens`], [`paging`] (the pages of the lists read newest first),
//! [`bundled_load`] (the one-time load of the bundled data), [`jobs`] (the nightly jobs'
//! tables), [`work_jobs`] (the jobs of the runner of long computations) and
//! [`track_record`] (the models' scored forecasts); this
//! file holds the handle, the errors and the shared helpers.

pub mod backup;
mod bulk;
pub mod bundled_load;
pub mod check;
pub mod element_sets;
pub mod filter_passes;
pub mod jobs;
pub mod metrics;
mod migrations;
pub use migrations::migrator_before;
pub mod paging;
pub mod records;
pub mod runs;
pub mod satellites;
pub mod space_weather;
pub mod sqlite_error;
pub mod tokens;
pub mod track_record;
pub mod work_jobs;

pub use bundled_load::{BundledLoad, OpenError};
pub use element_sets::{ElementSetsWritten, RunRecords};
pub use paging::{Page, PageRequest};
pub use records::{ImportOutcome, OnConflict, RecordsImportError, RecordsImported};
pub use runs::{NewRun, RunHeader, StoredRun};
pub use space_weather::SpaceWeatherDay;
pub use tokens::{LastAdmin, Role, TokenInfo};

use std::path::Path;

use chrono::NaiveDate;
use sqlx::SqlitePool;
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};

/// Date format of `records.date`, `space_weather.date` and run ranges.
const DATE_FMT: &str = "%Y-%m-%d";
/// Date-time format of `satellites.reference_epoch_utc`.
const EPOCH_FMT: &str = "%Y-%m-%dT%H:%M:%S";
/// SQLite's primary result code for a file it cannot open or create (extended codes
/// carry it in the low byte).
const SQLITE_CANTOPEN: i64 = 14;
/// SQLite's primary result code for a write to a database it opened read-only: the file,
/// or the `-shm` file beside it, is not writable (extended codes carry it in the low
/// byte).
const SQLITE_READONLY: i64 = 8;

/// SQLite's message when an error of opening a database is one of a file it cannot
/// write ([`SQLITE_CANTOPEN`], [`SQLITE_READONLY`], any extended code).
fn sqlite_cannot_write(e: &StoreError) -> Option<String> {
    use sqlx::migrate::MigrateError;
    let d = match e {
        StoreError::Database(sqlx::Error::Database(d))
        | StoreError::Migrate(
            MigrateError::Execute(sqlx::Error::Database(d))
            | MigrateError::ExecuteMigration(sqlx::Error::Database(d), _),
        ) => d,
        _ => return None,
    };
    let code = d.code().and_then(|c| c.parse::<i64>().ok())? & 0xff;
    (code == SQLITE_CANTOPEN || code == SQLITE_READONLY).then(|| d.message().to_owned())
}

/// A `LIMIT` that limits nothing (SQLite reads a negative limit so).
const NO_LIMIT: i64 = -1;

/// Errors of the store. The HTTP layer maps them to status codes; the `Database`
/// variant's text is logged, never sent to a client.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The named entity does not exist.
    #[error("{entity} '{key}' not found")]
    NotFound {
        /// What was looked up ("satellite", "record", "run", "token").
        entity: &'static str,
        /// The key that was not found.
        key: String,
    },
    /// A unique key is already taken.
    #[error("{entity} '{key}' already exists")]
    Conflict {
        /// What collided ("satellite", "record", "token").
        entity: &'static str,
        /// The colliding key.
        key: String,
    },
    /// Another satellite holds this NORAD catalogue number: the products (the ACM's
    /// OBJECT_DESIGNATOR, the AEM's OBJECT_ID without a designator) and the element sets
    /// would not tell the two apart (migrations/0011_satellite_norad_ids.sql).
    #[error("NORAD id {norad_id} is already held by satellite '{holder}'")]
    NoradIdTaken {
        /// The NORAD id asked for.
        norad_id: u32,
        /// The satellite that holds it.
        holder: String,
    },
    /// An upload holds two element sets of the same epoch (which one to keep is not
    /// said); nothing was written.
    #[error("element set {set} has the epoch of element set {first} ({epoch}): one set per epoch")]
    ElementSetEpochTwice {
        /// The later set's place in the upload, 1-based.
        set: usize,
        /// The earlier one's.
        first: usize,
        /// The epoch (as stored).
        epoch: String,
    },
    /// A satellite without a NORAD id takes the element sets of one object: an uploaded set
    /// is of another object than its stored sets or the upload's first set; nothing was
    /// written.
    #[error(
        "element set {set} is of NORAD id {set_norad_id}, but the satellite has no NORAD id and takes one object's sets: those of NORAD id {object_norad_id} ({})",
        if *.stored { "its stored sets'" } else { "the upload's first set's" }
    )]
    ElementSetsOfSeveralObjects {
        /// The set's place in the upload, 1-based.
        set: usize,
        /// The set's NORAD catalogue number.
        set_norad_id: u64,
        /// The object the satellite's sets are of.
        object_norad_id: u64,
        /// Whether that object is the stored sets' (else the upload's first set's).
        stored: bool,
    },
    /// An uploaded element set is of another object than the satellite's NORAD id; nothing
    /// was written.
    #[error(
        "element set {set} is of NORAD id {set_norad_id}, the satellite's is {satellite_norad_id}"
    )]
    ElementSetOfAnotherObject {
        /// The set's place in the upload, 1-based.
        set: usize,
        /// The set's NORAD catalogue number.
        set_norad_id: u64,
        /// The satellite's.
        satellite_norad_id: u32,
    },
    /// The international designator is held by another satellite: the products would
    /// name both alike (migrations/0012_satellite_international_designators.sql).
    #[error("international designator {designator} is already held by satellite '{holder}'")]
    InternationalDesignatorTaken {
        /// The designator asked for.
        designator: String,
        /// The satellite holding it.
        holder: String,
    },
    /// An element set uploaded for a satellite carries another international designator
    /// than the satellite's; nothing was written.
    #[error(
        "element set {set} is of international designator {set_designator}, the satellite's is {satellite_designator}"
    )]
    ElementSetOfAnotherDesignator {
        /// The set's place in the upload, 1-based.
        set: usize,
        /// The set's designator (full form).
        set_designator: String,
        /// The satellite's.
        satellite_designator: String,
    },
    /// A satellite's NORAD id or international designator was to change to one that its
    /// stored element sets are not of: the runs would take another object's orbit for it.
    /// Nothing was written; the sets are deleted one by one
    /// ([`Store::delete_element_set`]) or replaced by uploads of the same epochs.
    #[error("{0}")]
    StoredElementSetsOfAnotherObject(Box<element_sets::StoredSetsOfAnotherObject>),
    /// A records import ([`OnConflict::Error`]) met dates already stored; nothing was
    /// written.
    #[error("{} record(s) already stored, the first on {}", clashes.len(), clashes.first().map_or_else(String::new, |c| c.date.to_string()))]
    RecordsStored {
        /// Every colliding record of the import, in the import's order.
        clashes: Vec<RecordClash>,
    },
    /// The token is the last admin token in force, and the revocation keeps one.
    #[error(
        "token '{name}' is the last admin token in force: create another admin token first (POST /api/v1/tokens with role admin), then revoke this one"
    )]
    LastAdminToken {
        /// The token's name.
        name: String,
    },
    /// The satellite still has records and `cascade` was not requested.
    #[error("satellite '{name}' still has {records} records")]
    HasRecords {
        /// The satellite's name.
        name: String,
        /// How many records it has.
        records: i64,
    },
    /// The alert was resolved (a later night no longer found it, or its satellite was
    /// taken out of service) before anyone acknowledged it: there is nothing to act on.
    #[error("alert {id} was resolved at {resolved_at}; a resolved alert is not acknowledged")]
    AlertResolved {
        /// The alert.
        id: i64,
        /// When it was resolved (UTC).
        resolved_at: String,
    },
    /// A stored value could not be decoded (the database was edited by hand?).
    #[error("corrupt stored value: {0}")]
    Corrupt(String),
    /// The file is another application's SQLite database: it has tables and none of the
    /// migrations' bookkeeping. Nothing was written to it.
    #[error("not a spinaxis database: it has tables ({}) and no migrations", tables.join(", "))]
    NotSpinaxis {
        /// Its tables (the first few).
        tables: Vec<String>,
    },
    /// The database holds a migration this binary does not know: a newer spinaxis wrote
    /// it. Nothing was written to it.
    #[error(
        "written by a newer spinaxis (schema {schema}, this one knows {known}): run that version or restore a backup"
    )]
    NewerSchema {
        /// The newest migration applied to the database.
        schema: i64,
        /// The newest migration of this binary.
        known: i64,
    },
    /// The database's path is a folder (a mistyped `--db`): nothing was opened.
    #[error("database {}: is a folder, not a database file", path.display())]
    NotAFile {
        /// The path asked for.
        path: std::path::PathBuf,
    },
    /// The database file does not exist and its folder does not either: nothing was
    /// created.
    #[error("database {}: its folder {} does not exist", path.display(), folder.display())]
    FolderMissing {
        /// The database file asked for.
        path: std::path::PathBuf,
        /// Its folder.
        folder: std::path::PathBuf,
    },
    /// SQLite could not open (or create) the database file for writing: its folder is
    /// not writable, or the file is not, or the `-wal` or `-shm` file beside it is not
    /// (`SQLITE_CANTOPEN`, code 14; `SQLITE_READONLY`, code 8).
    #[error(
        "database {}: cannot be opened for writing (are it, {}-wal and {}-shm beside it, and its folder {} writable?): {cause}",
        path.display(),
        path.display(),
        path.display(),
        folder.display()
    )]
    CannotOpen {
        /// The database file.
        path: std::path::PathBuf,
        /// Its folder.
        folder: std::path::PathBuf,
        /// SQLite's message.
        cause: String,
    },
    /// The file at the database's path is no longer the database the store opened:
    /// deleted, replaced or overwritten under the running process. Writes would go to a
    /// file no one will read again, or fail.
    #[error("database {}: {reason}", path.display())]
    FileGone {
        /// The database file.
        path: std::path::PathBuf,
        /// What changed.
        reason: String,
    },
    /// Applying the migrations failed.
    #[error("migration failed: {0}")]
    Migrate(#[source] sqlx::migrate::MigrateError),
    /// The database stayed busy (another writer held the lock, or no pooled connection
    /// was free) past the timeouts of [`sqlite_error`]; nothing was written. The text is
    /// logged, never sent.
    #[error("database busy: {0}")]
    Busy(String),
    /// The database's CHECK constraints refused a value.
    #[error("{0}")]
    Invalid(String),
    /// A file beside the database (a backup) could not be written, renamed or removed.
    #[error("{}: {source}", path.display())]
    File {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Any other database error (see [`sqlite_error`] for how errors are classified).
    #[error("database error: {0}")]
    Database(#[source] sqlx::Error),
}

/// One record of an import whose date is already stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordClash {
    /// Its 0-based position among the import's records.
    pub index: usize,
    /// Its date.
    pub date: NaiveDate,
}

/// Result alias of the store.
pub type StoreResult<T> = Result<T, StoreError>;

/// The database handle (a connection pool; cheap to clone).
#[derive(Debug, Clone)]
pub struct Store {
    pool: SqlitePool,
    /// Permits to begin a write: fewer than the pool has connections, so writers waiting
    /// for SQLite's write lock never hold every connection and reads (and `/health`)
    /// always find one (see [`Store::write_permit`]).
    write_gate: std::sync::Arc<tokio::sync::Semaphore>,
    /// How long a write waits for a permit of `write_gate` before it is
    /// [`StoreError::Busy`]: the busy timeout of the connections.
    busy_timeout: std::time::Duration,
    /// The file the store opened, to tell on each health check that the file at its path
    /// is still that one ([`Store::ping`]); `None` for a store not opened at a path.
    file: Option<std::sync::Arc<OpenedFile>>,
    /// Prediction runs stored or deleted through this handle and its clones (see
    /// [`Store::runs_generation`]).
    runs_written: std::sync::Arc<std::sync::atomic::AtomicU64>,
    /// The jobs that an attempt through this handle and its clones is running or about to
    /// claim (see [`Store::hold_running`]).
    running_here: jobs::SharedRunningHere,
}

/// Connections of the pool of a store opened for writing.
const POOL_CONNECTIONS: u32 = 8;
/// Connections kept free of writers waiting for SQLite's write lock: one for the reads,
/// one for `/health`.
const CONNECTIONS_KEPT_FOR_READS: u32 = 2;

/// The permits of the write gate of a pool of `connections`: two fewer, at least one.
fn write_permits(connections: u32) -> usize {
    connections
        .saturating_sub(CONNECTIONS_KEPT_FOR_READS)
        .max(1) as usize
}

/// The database file as the store opened it: its path, its identity on disk and a handle
/// kept open for the store's lifetime.
///
/// SQLite's locks are POSIX advisory locks, which belong to the process: closing *any*
/// descriptor of the file releases every lock the process holds on it
/// (https://sqlite.org/howtocorrupt.html, §2.2). A check that opened the file and closed
/// it again would so leave the server's connections unlocked, and the next client of
/// another process to close the database would delete the live WAL under them, losing
/// the writes it held. The header is therefore read through this one handle, which is
/// closed only when the store is dropped.
#[derive(Debug)]
struct OpenedFile {
    path: std::path::PathBuf,
    /// Device and inode (Unix) of the file when it was opened.
    identity: Option<(u64, u64)>,
    /// The file, opened once; read by position, never reopened.
    handle: std::sync::Mutex<std::fs::File>,
}

/// The first bytes of every SQLite database file (https://sqlite.org/fileformat.html).
const SQLITE_MAGIC: &[u8; 16] = b"SQLite format 3\0";

/// Device and inode of a file (Unix); `None` elsewhere.
fn file_identity(meta: &std::fs::Metadata) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        Some((meta.dev(), meta.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = meta;
        None
    }
}

impl OpenedFile {
    fn at(path: &Path) -> std::io::Result<OpenedFile> {
        let handle = std::fs::File::open(path)?;
        let meta = handle.metadata()?;
        Ok(OpenedFile {
            path: path.to_owned(),
            identity: file_identity(&meta),
            handle: std::sync::Mutex::new(handle),
        })
    }

    /// The first bytes of the opened file, read through the handle kept open (never by
    /// opening the path again: see the type's notes).
    fn header(&self) -> std::io::Result<[u8; SQLITE_MAGIC.len()]> {
        use std::io::{Read, Seek, SeekFrom};
        let mut header = [0u8; SQLITE_MAGIC.len()];
        let mut file = self
            .handle
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        file.seek(SeekFrom::Start(0))?;
        file.read_exact(&mut header)?;
        Ok(header)
    }

    /// Why the file at the path is no longer the database the store opened: missing,
    /// replaced by another file (another inode), or no longer starting as an SQLite
    /// database does (overwritten in place); `None` while it is.
    fn problem(&self) -> Option<String> {
        let meta = match std::fs::metadata(&self.path) {
            Ok(m) => m,
            Err(e) => return Some(format!("the file cannot be found ({e})")),
        };
        if self.identity.is_some() && file_identity(&meta) != self.identity {
            return Some(
                "the file at the path is another file than the one opened (deleted or replaced)"
                    .into(),
            );
        }
        match self.header() {
            Ok(header) if &header == SQLITE_MAGIC => None,
            Ok(_) => Some("the file no longer starts as an SQLite database (overwritten?)".into()),
            Err(e) => Some(format!("the file's header cannot be read ({e})")),
        }
    }
}

impl Store {
    fn over(pool: SqlitePool, busy_timeout: std::time::Duration) -> Self {
        let connections = pool.options().get_max_connections();
        Store {
            pool,
            write_gate: std::sync::Arc::new(tokio::sync::Semaphore::new(write_permits(
                connections,
            ))),
            busy_timeout,
            file: None,
            runs_written: Default::default(),
            running_here: Default::default(),
        }
    }

    /// A permit to write, waited for at most the busy timeout ([`StoreError::Busy`]
    /// past it): held until the write's transaction ends, it keeps
    /// [`CONNECTIONS_KEPT_FOR_READS`] of the pool's connections out of the reach of
    /// writers waiting for SQLite's write lock.
    async fn write_permit(&self) -> StoreResult<tokio::sync::OwnedSemaphorePermit> {
        match tokio::time::timeout(self.busy_timeout, self.write_gate.clone().acquire_owned()).await
        {
            Ok(Ok(permit)) => Ok(permit),
            Ok(Err(_closed)) => Err(StoreError::Busy("the store is closing".into())),
            Err(_elapsed) => Err(StoreError::Busy(format!(
                "other writes kept every write slot past {} ms",
                self.busy_timeout.as_millis()
            ))),
        }
    }

    /// Begins a write transaction (`BEGIN IMMEDIATE`) behind a permit of the write gate
    /// ([`Store::write_permit`]); the permit is to be held until the transaction ends.
    async fn begin_write(
        &self,
    ) -> StoreResult<(
        tokio::sync::OwnedSemaphorePermit,
        sqlx::Transaction<'static, sqlx::Sqlite>,
    )> {
        let permit = self.write_permit().await?;
        let tx = self.pool.begin_with("BEGIN IMMEDIATE").await?;
        Ok((permit, tx))
    }

    /// A counter that changes whenever this process stores or deletes a prediction run
    /// through this store (or a clone of it): what a reader that keeps runs in memory
    /// compares to know at once that they may be stale. Runs written by another process
    /// do not move it.
    pub fn runs_generation(&self) -> u64 {
        self.runs_written.load(std::sync::atomic::Ordering::Acquire)
    }

    fn runs_changed(&self) {
        self.runs_written
            .fetch_add(1, std::sync::atomic::Ordering::AcqRel);
    }
}

fn parse_date(s: &str) -> StoreResult<NaiveDate> {
    NaiveDate::parse_from_str(s, DATE_FMT)
        .map_err(|e| StoreError::Corrupt(format!("date '{s}': {e}")))
}

fn parse_opt_date(s: Option<String>) -> StoreResult<Option<NaiveDate>> {
    s.as_deref().map(parse_date).transpose()
}

fn parse_json(s: &str) -> StoreResult<serde_json::Value> {
    serde_json::from_str(s).map_err(|e| StoreError::Corrupt(format!("JSON: {e}")))
}

fn is_unique_violation(e: &sqlx::Error) -> bool {
    e.as_database_error()
        .is_some_and(|d| d.is_unique_violation())
}

/// Looks up a satellite's row id inside a connection or transaction.
async fn satellite_id<'e, E>(exec: E, name: &str) -> StoreResult<i64>
where
    E: sqlx::Executor<'e, Database = sqlx::Sqlite>,
{
    sqlx::query_scalar("SELECT id FROM satellites WHERE name = ?")
        .bind(name.to_owned())
        .fetch_optional(exec)
        .await?
        .ok_or_else(|| StoreError::NotFound {
            entity: "satellite",
            key: name.to_owned(),
        })
}

impl Store {
    /// Opens (creating if missing) the database file at `path`: WAL journal, foreign keys
    /// on, the busy and acquire timeouts of [`sqlite_error`], then applies the embedded
    /// migrations.
    pub async fn open(path: &Path) -> StoreResult<Store> {
        Self::open_with_busy_timeout(path, sqlite_error::BUSY_TIMEOUT).await
    }

    /// [`Store::open`] with another busy timeout (tests of the contention policy).
    ///
    /// A file SQLite cannot write — the database, the `-wal` or `-shm` file beside it, or
    /// its folder (`SQLITE_CANTOPEN`, code 14, or `SQLITE_READONLY`, code 8, with any
    /// extended code) — is [`StoreError::CannotOpen`], naming them.
    pub async fn open_with_busy_timeout(
        path: &Path,
        busy_timeout: std::time::Duration,
    ) -> StoreResult<Store> {
        let folder = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        Self::open_in(path, folder, busy_timeout)
            .await
            .map_err(|e| match sqlite_cannot_write(&e) {
                Some(cause) => StoreError::CannotOpen {
                    path: path.to_owned(),
                    folder: folder.to_owned(),
                    cause,
                },
                None => e,
            })
    }

    async fn open_in(
        path: &Path,
        folder: &Path,
        busy_timeout: std::time::Duration,
    ) -> StoreResult<Store> {
        if path.is_dir() {
            return Err(StoreError::NotAFile {
                path: path.to_owned(),
            });
        }
        if !path.exists() && !folder.is_dir() {
            return Err(StoreError::FolderMissing {
                path: path.to_owned(),
                folder: folder.to_owned(),
            });
        }
        if path.exists() {
            // Another application's database, or a newer spinaxis's, is refused on a
            // read-only connection that sets no journal mode: the WAL switch below
            // rewrites the file's header (bytes 18–19) before a single table is read.
            let existing = Store::open_read_only_with_busy_timeout(path, busy_timeout).await?;
            let known = existing.known_schema().await;
            existing.close().await;
            known?;
        }
        let options = SqliteConnectOptions::new()
            .filename(path)
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            // FULL: each commit is on disk before it is answered. NORMAL, WAL's usual
            // setting, may lose the last commits to a power cut or an OS crash — a
            // records import already answered 201 (https://sqlite.org/pragma.html#pragma_synchronous).
            .synchronous(SqliteSynchronous::Full)
            .foreign_keys(true)
            .busy_timeout(busy_timeout);
        let pool = SqlitePoolOptions::new()
            .max_connections(POOL_CONNECTIONS)
            .min_connections(1)
            .acquire_timeout(sqlite_error::ACQUIRE_TIMEOUT)
            .connect_with(options)
            .await?;
        let mut store = Store::over(pool, busy_timeout);
        store.file = OpenedFile::at(path).ok().map(std::sync::Arc::new);
        store.migrate().await?;
        Ok(store)
    }

    /// Applies every migration in `migrations/` that is not applied yet (forward-only),
    /// then checks that every foreign key still points at a row (`PRAGMA
    /// foreign_key_check`: a table rebuilt with foreign keys off, as 0007 does, must not
    /// leave a dangling reference); a dangling one is [`StoreError::Corrupt`].
    ///
    /// Before migrating, a database with tables but no migrations' bookkeeping (another
    /// application's) is refused, [`StoreError::NotSpinaxis`], and one holding a migration
    /// this binary does not know, [`StoreError::NewerSchema`]; nothing is written to
    /// either. The migrations applied are logged (`applied migrations 11–16`).
    pub async fn migrate(&self) -> StoreResult<()> {
        let migrator = migrations::migrator().await?;
        let known = migrator.iter().map(|m| m.version).max().unwrap_or(0);
        let before = self.known_schema().await?;
        migrator.run(&self.pool).await?;
        let applied: Vec<i64> = self
            .applied_migrations()
            .await?
            .into_iter()
            .filter(|v| !before.contains(v))
            .collect();
        if let (Some(first), Some(last)) = (applied.first(), applied.last()) {
            let range = if first == last {
                first.to_string()
            } else {
                format!("{first}–{last}")
            };
            tracing::info!(schema = known, "applied migrations {range}");
        }
        let dangling: Vec<(String, Option<i64>, String)> =
            sqlx::query_as("SELECT \"table\", rowid, parent FROM pragma_foreign_key_check")
                .fetch_all(&self.pool)
                .await?;
        if let Some((table, rowid, parent)) = dangling.first() {
            return Err(StoreError::Corrupt(format!(
                "{} row(s) with a dangling foreign key, the first in {table} (rowid {}) to {parent}",
                dangling.len(),
                rowid.map_or_else(|| "-".to_owned(), |r| r.to_string())
            )));
        }
        Ok(())
    }

    /// The versions of the migrations applied to the database, in order, once it is known
    /// to be a spinaxis database this binary can migrate: [`StoreError::NotSpinaxis`] for
    /// another application's, [`StoreError::NewerSchema`] for one holding a migration
    /// this binary does not know. Reads only.
    async fn known_schema(&self) -> StoreResult<Vec<i64>> {
        let migrator = migrations::migrator().await?;
        let known = migrator.iter().map(|m| m.version).max().unwrap_or(0);
        let applied = self.applied_migrations().await?;
        if let Some(&unknown) = applied
            .iter()
            .find(|&&v| !migrator.iter().any(|m| m.version == v))
        {
            return Err(StoreError::NewerSchema {
                schema: applied.iter().copied().max().unwrap_or(unknown),
                known,
            });
        }
        Ok(applied)
    }

    /// The versions of the migrations applied to the database, in order; none for a new
    /// (empty) database; [`StoreError::NotSpinaxis`] for one with tables and no
    /// migrations' bookkeeping.
    async fn applied_migrations(&self) -> StoreResult<Vec<i64>> {
        /// Tables named in the refusal of another application's database.
        const TABLES_SHOWN: i64 = 5;
        let tables: Vec<String> = sqlx::query_scalar(
            "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' \
             ORDER BY name = '_sqlx_migrations' DESC, name",
        )
        .fetch_all(&self.pool)
        .await?;
        match tables.first().map(String::as_str) {
            None => Ok(Vec::new()),
            Some("_sqlx_migrations") => Ok(sqlx::query_scalar(
                "SELECT version FROM _sqlx_migrations ORDER BY version",
            )
            .fetch_all(&self.pool)
            .await?),
            Some(_) => Err(StoreError::NotSpinaxis {
                tables: tables.into_iter().take(TABLES_SHOWN as usize).collect(),
            }),
        }
    }

    /// Closes the pool, waiting for connections to be returned.
    pub async fn close(&self) {
        self.pool.close().await;
    }

    /// Checks that the database is the file the store opened and answers: the file at
    /// the path is the one opened (same device and inode: not deleted or replaced under
    /// the running server) and still starts as an SQLite database (not overwritten in
    /// place) — else [`StoreError::FileGone`] — and a row of a table is read (`app_meta`,
    /// through SQLite's pager, so a file it cannot read fails here).
    pub async fn ping(&self) -> StoreResult<()> {
        if let Some(file) = &self.file
            && let Some(reason) = file.problem()
        {
            return Err(StoreError::FileGone {
                path: file.path.clone(),
                reason,
            });
        }
        sqlx::query_scalar::<_, i64>("SELECT COUNT(*) FROM (SELECT 1 FROM app_meta LIMIT 1)")
            .fetch_one(&self.pool)
            .await?;
        Ok(())
    }
}

#[cfg(test)]
pub(crate) mod tests;
