-- spinaxis schema: the latest prediction run of a satellite is the one that reaches furthest.
-- Forward-only: never edit this file once it has landed.
--
-- `GET /api/v1/satellites/{name}/predictions` and the dashboard show a satellite's latest
-- run in a mode. Taken as the last one stored, it was the older forecast after an earlier
-- night was caught up (run after a later one: its products leave `latest.*` alone) or an
-- analysis run over an old span. The latest run is now the one whose last predicted day is
-- the latest, the last stored among those; `last_date` is that day (NULL: a run without rows).

ALTER TABLE prediction_runs ADD COLUMN last_date TEXT;

UPDATE prediction_runs
SET last_date = (SELECT MAX(date) FROM prediction_rows WHERE run_id = prediction_runs.id);

CREATE INDEX prediction_runs_latest_day ON prediction_runs (satellite_id, mode, last_date, id);
