-- Owner and lease of a job's running attempt, for crash recovery without waiting.
--
-- owner:       the process running the attempt, "<host>:<pid>:<process start ticks>:<instance>"
--              (spinaxis::jobs::instance); NULL for rows written before this migration.
-- lease_until: the attempt holds the job until this time (UTC); the runner extends it
--              with every heartbeat. A running row whose lease has passed, or whose owner
--              is a process of this host that no longer exists, is not running anywhere.
ALTER TABLE jobs ADD COLUMN owner TEXT;
ALTER TABLE jobs ADD COLUMN lease_until TEXT;
