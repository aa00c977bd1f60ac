-- spinaxis schema: a satellite's row id is never given twice.
-- Forward-only: never edit this file once it has landed.
--
-- A long computation reads a satellite's inputs, keeps the satellite's row id, and stores
-- its runs into that row only (`NewRun::satellite_row`), so that a satellite deleted and
-- created again under its name while the computation runs gets none of the old one's
-- runs. `satellites.id` is an INTEGER PRIMARY KEY without AUTOINCREMENT: SQLite gives a
-- new row max(id) + 1, which is the id of a deleted last row again. The highest id ever
-- given is kept here and a new satellite takes the next one (the rule of AUTOINCREMENT,
-- https://sqlite.org/autoinc.html, without rebuilding the table that records, runs and
-- jobs refer to). Every insert of a satellite names its id from this table
-- (`store::satellites::insert_satellite_row`); the trigger keeps the table up to date
-- whatever the insert.

CREATE TABLE satellite_ids (
    singleton INTEGER PRIMARY KEY CHECK (singleton = 1),
    last_id   INTEGER NOT NULL CHECK (last_id >= 0)
);

INSERT INTO satellite_ids (singleton, last_id)
    SELECT 1, COALESCE(MAX(id), 0) FROM satellites;

CREATE TRIGGER satellite_ids_given AFTER INSERT ON satellites
BEGIN
    UPDATE satellite_ids SET last_id = MAX(last_id, NEW.id) WHERE singleton = 1;
END;
