-- no-transaction
-- spinaxis schema: long computations started over HTTP kept across restarts, and a
-- cancelled nightly job stored as `cancelled`.
-- Forward-only: never edit this file once it has landed.
-- Conventions as in 0001/0002 (units in column names, JSON as TEXT), except that the
-- work jobs' own times are the API's RFC 3339 UTC text with milliseconds
-- ('YYYY-MM-DDTHH:MM:SS.sssZ'), so that a job reads the same before and after a restart;
-- `lease_until` has the tables' 'YYYY-MM-DDTHH:MM:SSZ' form, compared with strftime.
--
-- The first line makes sqlx run this file outside a transaction: `jobs.status` gains
-- 'cancelled', and SQLite cannot alter a CHECK, so `jobs` is rebuilt by the 12 steps of
-- https://sqlite.org/lang_altertable.html §7. Foreign keys must be off while the old
-- table is dropped (with them on, DROP TABLE deletes its rows first, which would cascade
-- to job_runs and null the job ids of forecast points, scores, alerts and products), and
-- `PRAGMA foreign_keys` is a no-op inside a transaction. The rebuild itself is one
-- transaction; `Store::migrate` runs `PRAGMA foreign_key_check` after it and refuses to
-- start when it reports a row. Every statement may run again (a crash after COMMIT and
-- before sqlx records the migration re-runs it harmlessly).

PRAGMA foreign_keys = OFF;

BEGIN IMMEDIATE;

DROP TABLE IF EXISTS jobs_rebuilt;
CREATE TABLE jobs_rebuilt (
    id             INTEGER PRIMARY KEY,
    kind           TEXT    NOT NULL CHECK (kind IN ('nightly')),
    for_date       TEXT    NOT NULL CHECK (for_date GLOB '[0-9][0-9][0-9][0-9]-[0-1][0-9]-[0-3][0-9]'),
    status         TEXT    NOT NULL CHECK (status IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
    trigger        TEXT    NOT NULL,          -- schedule | api | cli | recovery
    attempts       INTEGER NOT NULL DEFAULT 0 CHECK (attempts >= 0),
    created_at     TEXT    NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
    started_at     TEXT,
    finished_at    TEXT,
    heartbeat_at   TEXT,                      -- refreshed while running; stale = crashed
    error          TEXT,
    summary        TEXT,                      -- JSON: per-satellite outcome
    owner          TEXT,                      -- see 0003
    lease_until    TEXT,                      -- see 0003
    UNIQUE (kind, for_date)
);
INSERT INTO jobs_rebuilt (id, kind, for_date, status, trigger, attempts, created_at, started_at,
                          finished_at, heartbeat_at, error, summary, owner, lease_until)
    SELECT id, kind, for_date, status, trigger, attempts, created_at, started_at,
           finished_at, heartbeat_at, error, summary, owner, lease_until
    FROM jobs;
DROP TABLE jobs;
ALTER TABLE jobs_rebuilt RENAME TO jobs;
CREATE INDEX IF NOT EXISTS jobs_status ON jobs (status);

-- The jobs of the runner of long computations (simulations, prediction runs,
-- evaluations, nightly runs started over HTTP): one row per job, written through at
-- every change of state. A job's input is not kept: a job left queued or running by a
-- process that is gone is marked failed at start-up and the client submits it again.
CREATE TABLE IF NOT EXISTS work_jobs (
    seq                  INTEGER PRIMARY KEY,      -- order of creation (retention drops the oldest)
    id                   TEXT    NOT NULL UNIQUE CHECK (length(id) BETWEEN 1 AND 64),  -- the API's id
    kind                 TEXT    NOT NULL CHECK (length(kind) BETWEEN 1 AND 32),
    satellite            TEXT,                     -- a name, not a key: the job outlives the satellite
    state                TEXT    NOT NULL CHECK (state IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
    created_at           TEXT    NOT NULL,
    started_at           TEXT,
    finished_at          TEXT,
    progress_fraction    REAL    NOT NULL DEFAULT 0 CHECK (progress_fraction BETWEEN 0 AND 1),
    progress_stage       TEXT    NOT NULL DEFAULT '',
    owner                TEXT    NOT NULL,         -- spinaxis::jobs::instance, as in jobs.owner
    lease_until          TEXT,                     -- extended while queued or running
    error_status         INTEGER CHECK (error_status IS NULL OR error_status BETWEEN 400 AND 599),
    error                TEXT,                     -- JSON: the error as the API shows it
    result_status        INTEGER CHECK (result_status IS NULL OR result_status BETWEEN 200 AND 299),
    result_content_type  TEXT,
    result_bytes         INTEGER CHECK (result_bytes IS NULL OR result_bytes >= 0),
    result_body          BLOB,                     -- NULL when larger than the cap (kept in memory only)
    CHECK ((state = 'succeeded') = (result_status IS NOT NULL)),
    CHECK ((state = 'failed') <= (error IS NOT NULL))
);
CREATE INDEX IF NOT EXISTS work_jobs_state ON work_jobs (state, seq);

COMMIT;

PRAGMA foreign_keys = ON;
