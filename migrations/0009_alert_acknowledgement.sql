-- spinaxis schema: an acknowledgement covers what was acknowledged.
-- Forward-only: never edit this file once it has landed.
--
-- An operator's acknowledgement of an alert records the alert's first date and measure
-- (COALESCE(margin, value): the margin beyond the limit, else the value) at that moment.
-- A later job that finds the open alert worse (an earlier first date or a larger
-- measure, `rules::alerts::AlertStanding::is_worse_than`) takes the acknowledgement back:
-- `acknowledged_at`/`acknowledged_by` are cleared, the acknowledgement it undid is kept
-- in `reopened_acknowledged_at`/`reopened_acknowledged_by`, with when and by which job
-- (`reopened_at`, `reopened_by_job_id`); `acknowledged_first_date` and
-- `acknowledged_measure` keep what was acknowledged until the next acknowledgement.

ALTER TABLE alerts ADD COLUMN acknowledged_first_date TEXT;
ALTER TABLE alerts ADD COLUMN acknowledged_measure REAL;
ALTER TABLE alerts ADD COLUMN reopened_at TEXT;
ALTER TABLE alerts ADD COLUMN reopened_by_job_id INTEGER REFERENCES jobs (id) ON DELETE SET NULL;
ALTER TABLE alerts ADD COLUMN reopened_acknowledged_at TEXT;
ALTER TABLE alerts ADD COLUMN reopened_acknowledged_by TEXT;

-- Alerts acknowledged before: what they show now is the best known of what was
-- acknowledged.
UPDATE alerts
   SET acknowledged_first_date = first_date,
       acknowledged_measure = COALESCE(margin, value)
 WHERE acknowledged_at IS NOT NULL;
