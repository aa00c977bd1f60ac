-- spinaxis schema: forecast days and their scores by the model that made them.
-- Forward-only: never edit this file once it has landed.
--
-- A night keeps, beside the forecast of the model whose products it writes, the forecast
-- of every candidate model from the same latest record (`--nightly-candidate-models`), so
-- that the nightly model by track record compares models on the same forecast days. A
-- kept forecast day is then one per satellite, model, mode, base and target date, and its
-- score names the model too. The forecast days kept so far were made by the model of the
-- run of the night that kept them (forecast point -> its job -> `job_runs` ->
-- `prediction_runs.model`, as the track record read them until now); a forecast day whose
-- run is no longer stored has no model to compare, so it and its score are not kept. (A
-- night forced again with another model and a shorter horizon left the first attempt's
-- last days under the job; they take the later attempt's model, as they were read before.)

CREATE TABLE forecast_points_by_model (
    satellite_id    INTEGER NOT NULL REFERENCES satellites (id) ON DELETE CASCADE,
    model           TEXT    NOT NULL CHECK (model <> ''),
    mode            TEXT    NOT NULL CHECK (mode IN ('daily_update', 'no_update')),
    base_date       TEXT    NOT NULL,         -- last record the forecast starts from
    target_date     TEXT    NOT NULL,
    alpha_deg       REAL    NOT NULL,
    delta_deg       REAL    NOT NULL,
    w_rpm           REAL    NOT NULL,
    sun_aspect_deg  REAL    NOT NULL,
    job_id          INTEGER REFERENCES jobs (id) ON DELETE SET NULL,
    PRIMARY KEY (satellite_id, model, mode, base_date, target_date),
    CHECK (target_date > base_date)
) WITHOUT ROWID;

INSERT INTO forecast_points_by_model
    (satellite_id, model, mode, base_date, target_date, alpha_deg, delta_deg, w_rpm,
     sun_aspect_deg, job_id)
SELECT p.satellite_id, r.model, p.mode, p.base_date, p.target_date, p.alpha_deg,
       p.delta_deg, p.w_rpm, p.sun_aspect_deg, p.job_id
FROM forecast_points p
JOIN job_runs jr ON jr.job_id = p.job_id AND jr.satellite_id = p.satellite_id
     AND jr.mode = p.mode
JOIN prediction_runs r ON r.id = jr.run_id;

CREATE TABLE forecast_scores_by_model (
    satellite_id        INTEGER NOT NULL REFERENCES satellites (id) ON DELETE CASCADE,
    model               TEXT    NOT NULL CHECK (model <> ''),
    mode                TEXT    NOT NULL CHECK (mode IN ('daily_update', 'no_update')),
    base_date           TEXT    NOT NULL,
    target_date         TEXT    NOT NULL,
    lead_days           INTEGER NOT NULL CHECK (lead_days >= 1),
    pointing_error_deg  REAL    NOT NULL CHECK (pointing_error_deg >= 0),
    d_alpha_deg         REAL    NOT NULL,
    d_delta_deg         REAL    NOT NULL,
    d_w_rpm             REAL    NOT NULL,
    job_id              INTEGER REFERENCES jobs (id) ON DELETE SET NULL,
    PRIMARY KEY (satellite_id, model, mode, base_date, target_date)
) WITHOUT ROWID;

INSERT INTO forecast_scores_by_model
    (satellite_id, model, mode, base_date, target_date, lead_days, pointing_error_deg,
     d_alpha_deg, d_delta_deg, d_w_rpm, job_id)
SELECT s.satellite_id, p.model, s.mode, s.base_date, s.target_date, s.lead_days,
       s.pointing_error_deg, s.d_alpha_deg, s.d_delta_deg, s.d_w_rpm, s.job_id
FROM forecast_scores s
JOIN forecast_points_by_model p ON p.satellite_id = s.satellite_id AND p.mode = s.mode
     AND p.base_date = s.base_date AND p.target_date = s.target_date;

DROP TABLE forecast_scores;
DROP TABLE forecast_points;
ALTER TABLE forecast_points_by_model RENAME TO forecast_points;
ALTER TABLE forecast_scores_by_model RENAME TO forecast_scores;

-- The nightly job reads a satellite's forecast days and scores by target date.
CREATE INDEX forecast_points_by_target ON forecast_points (satellite_id, target_date);
CREATE INDEX forecast_scores_by_target ON forecast_scores (satellite_id, target_date);
