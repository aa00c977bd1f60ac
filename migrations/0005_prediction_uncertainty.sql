-- spinaxis schema: the uncertainty of predicted rows.
-- Forward-only: never edit this file once it has landed.
-- The uncertainty of each predicted row, for models that give one (empty otherwise):
-- the 90 % cone half-angle of the axis (deg), σ of W (rpm), σ of θ' (deg), the
-- probability that θ' is outside the satellite's band, and the axis covariance in the
-- local tangent plane (east = increasing α, north = increasing δ; rad²).
ALTER TABLE prediction_rows ADD COLUMN axis_cone_90_deg REAL
    CHECK (axis_cone_90_deg IS NULL OR axis_cone_90_deg >= 0);
ALTER TABLE prediction_rows ADD COLUMN w_sigma_rpm REAL
    CHECK (w_sigma_rpm IS NULL OR w_sigma_rpm >= 0);
ALTER TABLE prediction_rows ADD COLUMN sun_aspect_sigma_deg REAL
    CHECK (sun_aspect_sigma_deg IS NULL OR sun_aspect_sigma_deg >= 0);
ALTER TABLE prediction_rows ADD COLUMN sun_aspect_out_of_band_probability REAL
    CHECK (sun_aspect_out_of_band_probability IS NULL
           OR sun_aspect_out_of_band_probability BETWEEN 0 AND 1);
ALTER TABLE prediction_rows ADD COLUMN axis_cov_east_rad2 REAL;
ALTER TABLE prediction_rows ADD COLUMN axis_cov_east_north_rad2 REAL;
ALTER TABLE prediction_rows ADD COLUMN axis_cov_north_rad2 REAL;

-- Products may also be the CCSDS ACM carrying the forecast's axis covariance (SQLite
-- cannot change a CHECK in place: the table is rebuilt with its rows, ids kept).
CREATE TABLE products_v5 (
    id            INTEGER PRIMARY KEY,
    satellite_id  INTEGER NOT NULL REFERENCES satellites (id) ON DELETE CASCADE,
    job_id        INTEGER REFERENCES jobs (id) ON DELETE SET NULL,
    for_date      TEXT    NOT NULL,
    format        TEXT    NOT NULL CHECK (format IN ('aem', 'csv', 'acm')),
    file_name     TEXT    NOT NULL,
    path          TEXT,                       -- where it was written, if an output dir is set
    content       TEXT    NOT NULL,
    sha256        TEXT    NOT NULL CHECK (length(sha256) = 64),
    created_at    TEXT    NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
    UNIQUE (satellite_id, for_date, format)
);
INSERT INTO products_v5 (id, satellite_id, job_id, for_date, format, file_name, path, content,
                         sha256, created_at)
    SELECT id, satellite_id, job_id, for_date, format, file_name, path, content, sha256,
           created_at
    FROM products;
DROP TABLE products;
ALTER TABLE products_v5 RENAME TO products;
