-- spinaxis schema: a satellite's international designator (COSPAR id).
-- Forward-only: never edit this file once it has landed.
--
-- CCSDS ADM (504.0-B-2) recommends the international designator, YYYY-NNNP{PP} (launch
-- year, launch number of the year, piece), for the AEM's OBJECT_ID; the ACM has a keyword
-- of its own for it, INTERNATIONAL_DESIGNATOR. The nightly products name the satellite by
-- it when it is known, by its NORAD id otherwise. The store checks the whole form
-- (`crate::domain::is_valid_international_designator`); the CHECK keeps its shape for
-- every writer of the table.
--
-- The bundled satellites get theirs, found by their NORAD catalogue numbers: 22490 is SCD1,
-- 1993-009B; 25504 is SCD2, 1998-060A (data/satellites.json, data/SOURCES.md). A NORAD
-- number names one object in the catalogue, so a row holding it is that satellite whatever
-- its name — unless a database written before migration 0011 lets two rows share it
-- (`spinaxis db check` lists those): which of them is the satellite is not known, so
-- neither gets it. No other satellite's designator is guessed: it stays NULL until an
-- operator gives it.
--
-- A designator names one satellite, as a NORAD id does (0011): the store refuses one that
-- another satellite holds (`StoreError::InternationalDesignatorTaken`, a 409 naming the
-- holder), and the triggers below keep the rule for every writer of the table.

ALTER TABLE satellites ADD COLUMN international_designator TEXT
    CHECK (international_designator IS NULL
        OR (length(international_designator) BETWEEN 9 AND 11
            AND international_designator GLOB '[12][0-9][0-9][0-9]-[0-9][0-9][0-9][A-Z]*'
            AND substr(international_designator, 9) NOT GLOB '*[^A-Z]*'));

UPDATE satellites SET international_designator = '1993-009B'
    WHERE norad_id = 22490 AND international_designator IS NULL
        AND (SELECT count(*) FROM satellites WHERE norad_id = 22490) = 1;
UPDATE satellites SET international_designator = '1998-060A'
    WHERE norad_id = 25504 AND international_designator IS NULL
        AND (SELECT count(*) FROM satellites WHERE norad_id = 25504) = 1;

CREATE TRIGGER satellites_international_designator_unique_on_insert BEFORE INSERT ON satellites
WHEN NEW.international_designator IS NOT NULL
    AND EXISTS (SELECT 1 FROM satellites WHERE international_designator = NEW.international_designator)
BEGIN
    SELECT RAISE(ABORT, 'international designator held by another satellite');
END;

CREATE TRIGGER satellites_international_designator_unique_on_update
BEFORE UPDATE OF international_designator ON satellites
WHEN NEW.international_designator IS NOT NULL
    AND NEW.international_designator IS NOT OLD.international_designator
    AND EXISTS (SELECT 1 FROM satellites
                WHERE international_designator = NEW.international_designator AND id <> NEW.id)
BEGIN
    SELECT RAISE(ABORT, 'international designator held by another satellite');
END;
