-- spinaxis schema: an alert keeps its spin-rate margin beside its angle margin.
-- Forward-only: never edit this file once it has landed.
--
-- An `unmarked_jump` alert whose record broke both the pointing tolerance and the
-- spin-rate tolerance has two margins, one in degrees and one in rpm; the one `margin`
-- column (with `margin_unit`) kept only the angle's. From here:
--   margin      the margin beyond an angle limit (deg), `margin_unit` 'deg';
--   margin_rpm  the margin beyond a spin-rate limit (rpm).
--   acknowledged_margin_rpm  the spin-rate margin an acknowledgement covered.
-- An alert's measure (rules::alerts::alert_measure) is its angle margin, else (when it
-- has no margin) its value; its spin-rate margin is compared apart, in rpm, so that a
-- finding that breaks the other tolerance from one night to the next is never compared
-- across units. Alerts stored before with an rpm margin move it to the new column, and
-- so does what their acknowledgement covered (COALESCE(margin, value) then: the rpm
-- margin).

ALTER TABLE alerts ADD COLUMN margin_rpm REAL;
ALTER TABLE alerts ADD COLUMN acknowledged_margin_rpm REAL;

UPDATE alerts
   SET acknowledged_margin_rpm = acknowledged_measure,
       acknowledged_measure = NULL
 WHERE margin_unit = 'rpm' AND acknowledged_measure IS NOT NULL;

UPDATE alerts
   SET margin_rpm = margin,
       margin = NULL,
       margin_unit = NULL
 WHERE margin_unit = 'rpm';
