-- spinaxis schema: the sequential estimator's passes kept between processes.
-- Forward-only: never edit this file once it has landed.
-- Per satellite, the passes of every hyperparameter candidate of the `filter` model over
-- the records they cover (`passes`: the binary encoding of src/store/filter_passes.rs, the
-- records themselves included), so that the next nightly job, in a new process, extends
-- them by its new records instead of running every candidate over the whole history.
-- `fingerprint` is the SHA-256 of everything the passes are computed from besides the
-- records (the satellite's model, the prior, the candidate grid, the encoding's version):
-- a row of another fingerprint is never used. A record changed, added before the last or
-- deleted is found by comparing the stored records with the history, record by record;
-- the passes are then continued from the last record both share.
CREATE TABLE filter_passes (
    satellite_id  INTEGER PRIMARY KEY REFERENCES satellites (id) ON DELETE CASCADE,
    fingerprint   TEXT    NOT NULL CHECK (length(fingerprint) = 64),
    record_count  INTEGER NOT NULL CHECK (record_count > 0),
    candidates    INTEGER NOT NULL CHECK (candidates > 0),
    passes        BLOB    NOT NULL,
    updated_at    TEXT    NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))
);
