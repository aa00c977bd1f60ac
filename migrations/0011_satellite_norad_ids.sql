-- spinaxis schema: a NORAD catalogue number names one satellite.
-- Forward-only: never edit this file once it has landed.
--
-- The nightly products name the satellite by its NORAD id (the AEM's and ACM's OBJECT_ID)
-- and two-line element sets are matched to it by that number: two satellites that share
-- one would be told apart by neither. The store refuses a satellite whose NORAD id another
-- holds (`StoreError::NoradIdTaken`, a 409 naming the holder); these triggers keep the rule
-- for every writer of the table. They are triggers rather than a unique index so that a
-- database written before the rule still opens: its shared ids are listed by
-- `spinaxis db check`, and a satellite keeping the id it already has can still be updated.

CREATE TRIGGER satellites_norad_id_unique_on_insert BEFORE INSERT ON satellites
WHEN NEW.norad_id IS NOT NULL
    AND EXISTS (SELECT 1 FROM satellites WHERE norad_id = NEW.norad_id)
BEGIN
    SELECT RAISE(ABORT, 'NORAD id held by another satellite');
END;

CREATE TRIGGER satellites_norad_id_unique_on_update BEFORE UPDATE OF norad_id ON satellites
WHEN NEW.norad_id IS NOT NULL
    AND NEW.norad_id IS NOT OLD.norad_id
    AND EXISTS (SELECT 1 FROM satellites WHERE norad_id = NEW.norad_id AND id <> NEW.id)
BEGIN
    SELECT RAISE(ABORT, 'NORAD id held by another satellite');
END;
