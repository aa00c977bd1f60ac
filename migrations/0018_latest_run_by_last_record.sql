-- spinaxis schema: the latest prediction run of a satellite is the one from its latest record.
-- Forward-only: never edit this file once it has landed.
--
-- `GET /api/v1/satellites/{name}/predictions` and the dashboard show a satellite's latest
-- run in a mode. Taken as the run whose last predicted day is the latest (0013), a run
-- with a long horizon from an older record (an operator's 30-day run) stood over every
-- later night's 7-day forecast from newer records until one reached past it. The latest
-- run is now the one computed from the latest record, then the one reaching furthest,
-- then the last stored: `last_record_date` is the run's last day with a record (NULL: a
-- run without a recorded day).

ALTER TABLE prediction_runs ADD COLUMN last_record_date TEXT;

UPDATE prediction_runs
SET last_record_date = (SELECT MAX(date) FROM prediction_rows
                        WHERE run_id = prediction_runs.id AND rec_alpha_deg IS NOT NULL);

CREATE INDEX prediction_runs_latest_record
    ON prediction_runs (satellite_id, mode, last_record_date, last_date, id);

-- The order of 0013 is no longer asked for.
DROP INDEX prediction_runs_latest_day;
