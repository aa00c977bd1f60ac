-- spinaxis schema: an acknowledgement shows the days the alert concerned.
-- Forward-only: never edit this file once it has landed.
--
-- acknowledged_last_date: the alert's last date when an operator acknowledged it, beside
-- acknowledged_first_date, so that an operator sees which days an acknowledgement covered
-- after later nights moved the alert's last date (a forecast horizon slides a day each
-- night). NULL for acknowledgements given before this migration: their last day was not
-- kept.
ALTER TABLE alerts ADD COLUMN acknowledged_last_date TEXT;
