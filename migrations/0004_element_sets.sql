-- spinaxis schema, version 4: orbital element sets per satellite (TLE, CCSDS OMM).
-- Forward-only: never edit this file once it has landed.
-- `elements` is the set as SGP4 takes it (JSON of the OMM keywords: EPOCH, MEAN_MOTION,
-- ECCENTRICITY, …); `epoch_utc` is its epoch 'YYYY-MM-DDTHH:MM:SS.ffffff' (UTC).
-- One set per satellite and epoch: an upload replaces a stored set of the same epoch.

CREATE TABLE element_sets (
    id            INTEGER PRIMARY KEY,
    satellite_id  INTEGER NOT NULL REFERENCES satellites (id) ON DELETE CASCADE,
    epoch_utc     TEXT    NOT NULL CHECK (epoch_utc GLOB '[0-9][0-9][0-9][0-9]-[0-1][0-9]-[0-3][0-9]T*'),
    norad_id      INTEGER NOT NULL CHECK (norad_id > 0),
    object_name   TEXT,
    format        TEXT    NOT NULL CHECK (format IN ('tle', 'omm-kvn', 'omm-xml', 'omm-json')),
    elements      TEXT    NOT NULL,
    source        TEXT    NOT NULL,
    created_at    TEXT    NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
    UNIQUE (satellite_id, epoch_utc)
);
