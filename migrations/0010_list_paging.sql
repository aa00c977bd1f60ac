-- spinaxis schema: indexes for the paged lists, newest first.
-- Forward-only: never edit this file once it has landed.
--
-- The lists of the API are read a page at a time by keyset: `WHERE <filter> AND id < ?
-- ORDER BY id DESC LIMIT ?` (a job's list by `(for_date, id)`). Each index below holds
-- the filter's column and, as every SQLite index does, the row id after it, so that a page
-- is one range search in the index's order, never a sort of the whole list:
-- - a satellite's runs (`prediction_runs_latest` leads with `mode` after the satellite,
--   which leaves the runs of both modes to be sorted);
-- - one satellite's alerts (active ones have `alerts_active`);
-- - the jobs by date.

CREATE INDEX prediction_runs_by_satellite ON prediction_runs (satellite_id);
CREATE INDEX alerts_by_satellite ON alerts (satellite_id);
CREATE INDEX jobs_by_date ON jobs (for_date);
