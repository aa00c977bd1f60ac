-- spinaxis schema, version 2: nightly jobs, forecasts scoring, alerts, products.
-- Forward-only: never edit this file once it has landed; add 0003_… instead.
-- Conventions as in 0001: dates 'YYYY-MM-DD', timestamps 'YYYY-MM-DDTHH:MM:SSZ' (UTC),
-- booleans 0/1, JSON documents as TEXT, units in column names.

-- One row per job and date: running the nightly job again for the same date reuses the
-- row (attempts counts the runs), so nothing is duplicated.
CREATE TABLE jobs (
    id             INTEGER PRIMARY KEY,
    kind           TEXT    NOT NULL CHECK (kind IN ('nightly')),
    for_date       TEXT    NOT NULL CHECK (for_date GLOB '[0-9][0-9][0-9][0-9]-[0-1][0-9]-[0-3][0-9]'),
    status         TEXT    NOT NULL CHECK (status IN ('queued', 'running', 'succeeded', 'failed')),
    trigger        TEXT    NOT NULL,          -- schedule | api | cli | recovery
    attempts       INTEGER NOT NULL DEFAULT 0 CHECK (attempts >= 0),
    created_at     TEXT    NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
    started_at     TEXT,
    finished_at    TEXT,
    heartbeat_at   TEXT,                      -- refreshed while running; stale = crashed
    error          TEXT,
    summary        TEXT,                      -- JSON: per-satellite outcome
    UNIQUE (kind, for_date)
);
CREATE INDEX jobs_status ON jobs (status);

-- The prediction runs a job stored, so a re-run of the same date replaces them.
CREATE TABLE job_runs (
    job_id        INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    satellite_id  INTEGER NOT NULL REFERENCES satellites (id) ON DELETE CASCADE,
    run_id        INTEGER NOT NULL REFERENCES prediction_runs (id) ON DELETE CASCADE,
    mode          TEXT    NOT NULL CHECK (mode IN ('daily_update', 'no_update')),
    PRIMARY KEY (job_id, satellite_id, mode)
) WITHOUT ROWID;

-- Forecast days kept for scoring: one per satellite, mode, base record and target day.
CREATE TABLE forecast_points (
    satellite_id    INTEGER NOT NULL REFERENCES satellites (id) ON DELETE CASCADE,
    mode            TEXT    NOT NULL CHECK (mode IN ('daily_update', 'no_update')),
    base_date       TEXT    NOT NULL,         -- last record the forecast starts from
    target_date     TEXT    NOT NULL,
    alpha_deg       REAL    NOT NULL,
    delta_deg       REAL    NOT NULL,
    w_rpm           REAL    NOT NULL,
    sun_aspect_deg  REAL    NOT NULL,
    job_id          INTEGER REFERENCES jobs (id) ON DELETE SET NULL,
    PRIMARY KEY (satellite_id, mode, base_date, target_date),
    CHECK (target_date > base_date)
) WITHOUT ROWID;

-- Scores of forecast days against the records that arrived since.
CREATE TABLE forecast_scores (
    satellite_id        INTEGER NOT NULL REFERENCES satellites (id) ON DELETE CASCADE,
    mode                TEXT    NOT NULL CHECK (mode IN ('daily_update', 'no_update')),
    base_date           TEXT    NOT NULL,
    target_date         TEXT    NOT NULL,
    lead_days           INTEGER NOT NULL CHECK (lead_days >= 1),
    pointing_error_deg  REAL    NOT NULL CHECK (pointing_error_deg >= 0),
    d_alpha_deg         REAL    NOT NULL,
    d_delta_deg         REAL    NOT NULL,
    d_w_rpm             REAL    NOT NULL,
    job_id              INTEGER REFERENCES jobs (id) ON DELETE SET NULL,
    PRIMARY KEY (satellite_id, mode, base_date, target_date)
) WITHOUT ROWID;

-- Alerts. An open alert (resolved_at NULL) is unique per (satellite, kind, key); a later
-- job that raises it again updates it, one that no longer finds it resolves it.
-- "Active" = open and not acknowledged.
CREATE TABLE alerts (
    id                INTEGER PRIMARY KEY,
    satellite_id      INTEGER NOT NULL REFERENCES satellites (id) ON DELETE CASCADE,
    kind              TEXT    NOT NULL,
    category          TEXT    NOT NULL CHECK (category IN ('constraint', 'data')),
    key               TEXT    NOT NULL,
    first_date        TEXT    NOT NULL,
    last_date         TEXT    NOT NULL,
    constraint_text   TEXT    NOT NULL,
    margin            REAL,
    margin_unit       TEXT    CHECK (margin_unit IS NULL OR margin_unit IN ('deg', 'rpm')),
    value             REAL,
    message           TEXT    NOT NULL,
    raised_by_job_id  INTEGER REFERENCES jobs (id) ON DELETE SET NULL,
    last_job_id       INTEGER REFERENCES jobs (id) ON DELETE SET NULL,
    created_at        TEXT    NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
    updated_at        TEXT    NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
    resolved_at       TEXT,
    acknowledged_at   TEXT,
    acknowledged_by   TEXT
);
CREATE UNIQUE INDEX alerts_open_key ON alerts (satellite_id, kind, key) WHERE resolved_at IS NULL;
CREATE INDEX alerts_active ON alerts (resolved_at, acknowledged_at);

-- Nightly products (AEM, CSV): one per satellite, date and format; the text is kept so
-- the API serves it even when the output directory is elsewhere.
CREATE TABLE products (
    id            INTEGER PRIMARY KEY,
    satellite_id  INTEGER NOT NULL REFERENCES satellites (id) ON DELETE CASCADE,
    job_id        INTEGER REFERENCES jobs (id) ON DELETE SET NULL,
    for_date      TEXT    NOT NULL,
    format        TEXT    NOT NULL CHECK (format IN ('aem', 'csv')),
    file_name     TEXT    NOT NULL,
    path          TEXT,                       -- where it was written, if an output dir is set
    content       TEXT    NOT NULL,
    sha256        TEXT    NOT NULL CHECK (length(sha256) = 64),
    created_at    TEXT    NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
    UNIQUE (satellite_id, for_date, format)
);
