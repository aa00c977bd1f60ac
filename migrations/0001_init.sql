-- spinaxis schema, version 1: the prediction service.
-- Forward-only: never edit this file once it has landed; add 0002_… instead.
-- Units are in the column names (deg, rpm, m, kg_m2, m4_ohm, sfu). Dates are ISO 8601
-- text: a record's `date` is the calendar day 'YYYY-MM-DD' whose 00:00 UTC is its epoch;
-- timestamps are 'YYYY-MM-DDTHH:MM:SSZ' (UTC).

CREATE TABLE satellites (
    id                       INTEGER PRIMARY KEY,
    name                     TEXT    NOT NULL UNIQUE CHECK (length(name) BETWEEN 1 AND 64),
    norad_id                 INTEGER CHECK (norad_id IS NULL OR norad_id > 0),
    inertia_x_kg_m2          REAL    NOT NULL CHECK (inertia_x_kg_m2 > 0),
    inertia_y_kg_m2          REAL    NOT NULL CHECK (inertia_y_kg_m2 > 0),
    inertia_z_kg_m2          REAL    NOT NULL CHECK (inertia_z_kg_m2 > 0),
    mass_kg                  REAL    CHECK (mass_kg IS NULL OR mass_kg > 0),
    static_margin_x_m        REAL    NOT NULL,
    static_margin_y_m        REAL    NOT NULL,
    static_margin_z_m        REAL    NOT NULL,
    cross_section_m2         REAL    NOT NULL CHECK (cross_section_m2 > 0),
    drag_coefficient         REAL    NOT NULL CHECK (drag_coefficient > 0),
    eddy_coefficient_m4_ohm  REAL    NOT NULL,
    sun_aspect_min_deg       REAL    NOT NULL,
    sun_aspect_max_deg       REAL    NOT NULL,
    pointing_tolerance_deg   REAL    NOT NULL CHECK (pointing_tolerance_deg > 0),
    spin_rate_tolerance_rpm  REAL    NOT NULL CHECK (spin_rate_tolerance_rpm > 0),
    ref_a_m                  REAL    NOT NULL CHECK (ref_a_m > 0),
    ref_e                    REAL    NOT NULL CHECK (ref_e >= 0 AND ref_e < 1),
    ref_i_deg                REAL    NOT NULL,
    ref_raan_deg             REAL    NOT NULL,
    ref_argp_deg             REAL    NOT NULL,
    ref_mean_anomaly_deg     REAL    NOT NULL,
    reference_epoch_utc      TEXT    NOT NULL,
    active                   INTEGER NOT NULL DEFAULT 1 CHECK (active IN (0, 1)),
    created_at               TEXT    NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
    updated_at               TEXT    NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
    CHECK (sun_aspect_min_deg < sun_aspect_max_deg)
);

-- The control centre's daily attitude determinations: one per satellite and day.
CREATE TABLE records (
    id                  INTEGER PRIMARY KEY,
    satellite_id        INTEGER NOT NULL REFERENCES satellites (id) ON DELETE RESTRICT,
    date                TEXT    NOT NULL CHECK (date GLOB '[0-9][0-9][0-9][0-9]-[0-1][0-9]-[0-3][0-9]'),
    alpha_deg           REAL    NOT NULL CHECK (alpha_deg >= 0 AND alpha_deg < 360),
    delta_deg           REAL    NOT NULL CHECK (delta_deg >= -90 AND delta_deg <= 90),
    w_rpm               REAL    NOT NULL CHECK (w_rpm > 0),
    sun_aspect_deg      REAL    CHECK (sun_aspect_deg IS NULL OR (sun_aspect_deg >= 0 AND sun_aspect_deg <= 180)),
    -- orbital elements of the day: all present or all absent
    a_m                 REAL,
    e                   REAL,
    i_deg               REAL,
    raan_deg            REAL,
    argp_deg            REAL,
    mean_anomaly_deg    REAL,
    attitude_manoeuvre  INTEGER NOT NULL DEFAULT 0 CHECK (attitude_manoeuvre IN (0, 1)),
    source              TEXT    NOT NULL,
    created_at          TEXT    NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
    UNIQUE (satellite_id, date),
    CHECK ((a_m IS NULL AND e IS NULL AND i_deg IS NULL AND raan_deg IS NULL
            AND argp_deg IS NULL AND mean_anomaly_deg IS NULL)
        OR (a_m IS NOT NULL AND e IS NOT NULL AND i_deg IS NOT NULL AND raan_deg IS NOT NULL
            AND argp_deg IS NOT NULL AND mean_anomaly_deg IS NOT NULL))
);

-- Daily space-weather inputs of the TD88 thermosphere model (global, one row per day).
CREATE TABLE space_weather (
    date          TEXT PRIMARY KEY CHECK (date GLOB '[0-9][0-9][0-9][0-9]-[0-1][0-9]-[0-3][0-9]'),
    f107_sfu      REAL NOT NULL CHECK (f107_sfu > 0),
    f107_81d_sfu  REAL NOT NULL CHECK (f107_81d_sfu > 0),
    kp            REAL NOT NULL CHECK (kp >= 0 AND kp <= 9),
    source        TEXT NOT NULL
);

-- One run of the prediction engine over a satellite's stored records.
CREATE TABLE prediction_runs (
    id            INTEGER PRIMARY KEY AUTOINCREMENT,  -- never reused: caches key on it
    satellite_id  INTEGER NOT NULL REFERENCES satellites (id) ON DELETE CASCADE,
    mode          TEXT    NOT NULL CHECK (mode IN ('daily_update', 'no_update')),
    model         TEXT    NOT NULL,
    parameters    TEXT    NOT NULL,  -- JSON: the request and the engine's options
    from_date     TEXT,
    to_date       TEXT,
    horizon_days  INTEGER NOT NULL CHECK (horizon_days >= 0),
    status        TEXT    NOT NULL CHECK (status IN ('running', 'succeeded', 'failed')),
    summary       TEXT,              -- JSON: the engine's run summary
    metadata      TEXT,              -- JSON: the engine's run metadata (e.g. derived elements)
    error         TEXT,
    created_at    TEXT    NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))
);
CREATE INDEX prediction_runs_latest ON prediction_runs (satellite_id, mode, id);

-- The rows of a run, in order; the flags are 0/1.
CREATE TABLE prediction_rows (
    run_id                          INTEGER NOT NULL REFERENCES prediction_runs (id) ON DELETE CASCADE,
    seq                             INTEGER NOT NULL,
    date                            TEXT    NOT NULL,
    alpha_deg                       REAL    NOT NULL,
    delta_deg                       REAL    NOT NULL,
    w_rpm                           REAL    NOT NULL,
    sun_aspect_deg                  REAL    NOT NULL,
    rec_alpha_deg                   REAL,
    rec_delta_deg                   REAL,
    rec_w_rpm                       REAL,
    rec_sun_aspect_deg              REAL,
    rec_axis_sun_aspect_deg         REAL,
    d_alpha_deg                     REAL,
    d_delta_deg                     REAL,
    d_w_rpm                         REAL,
    d_sun_aspect_deg                REAL,
    pointing_error_deg              REAL,
    manoeuvre                       INTEGER NOT NULL CHECK (manoeuvre IN (0, 1)),
    sun_aspect_out_of_band          INTEGER NOT NULL CHECK (sun_aspect_out_of_band IN (0, 1)),
    pointing_error_exceeded         INTEGER NOT NULL CHECK (pointing_error_exceeded IN (0, 1)),
    spin_rate_error_exceeded        INTEGER NOT NULL CHECK (spin_rate_error_exceeded IN (0, 1)),
    record_sun_aspect_inconsistent  INTEGER NOT NULL CHECK (record_sun_aspect_inconsistent IN (0, 1)),
    PRIMARY KEY (run_id, seq)
) WITHOUT ROWID;

-- Bearer tokens for writes; only the SHA-256 of a token is stored.
CREATE TABLE api_tokens (
    id            INTEGER PRIMARY KEY,
    name          TEXT NOT NULL CHECK (length(name) BETWEEN 1 AND 64),
    role          TEXT NOT NULL CHECK (role IN ('operator', 'admin')),
    token_sha256  TEXT NOT NULL UNIQUE CHECK (length(token_sha256) = 64),
    created_at    TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
    revoked_at    TEXT
);
-- A name is unique among the tokens in force; revoked ones are kept for the record.
CREATE UNIQUE INDEX api_tokens_active_name ON api_tokens (name) WHERE revoked_at IS NULL;

-- Small key/value facts about this database (e.g. when the bundled data was loaded).
CREATE TABLE app_meta (
    key    TEXT PRIMARY KEY,
    value  TEXT NOT NULL
);
