-- spinaxis schema: an alert keeps its spin-rate margin beside its angle margin.
-- Forward-only: never edit this file once it has landed.
--
-- An `unmarked_jump` alert whose record broke both the pointing tolerance and the
-- spin-rate tolerance has two margins, one in degrees and one in rpm; the one `margin`
-- column (with `margin_unit`) kept only the angle's. From here:
--   margin      the margin beyond an angle limit (deg), `margin_unit` 'deg';
--   margin_rpm  the margin beyond a spin-rate limit (rpm).
-- An alert's measure (rules::alerts::alert_measure) is unchanged: the angle margin when
-- it has one, else the spin-rate margin, else the value — COALESCE(margin, margin_rpm,
-- value). Alerts stored before with an rpm margin move it to the new column.

ALTER TABLE alerts ADD COLUMN margin_rpm REAL;

UPDATE alerts
   SET margin_rpm = margin,
       margin = NULL,
       margin_unit = NULL
 WHERE margin_unit = 'rpm';
