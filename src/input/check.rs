//! The value checks of records and satellites against the physical bounds of
//! [`super::limits`]: every bad value is listed with its 1-based row (in a bulk input) and
//! field, the unit in the message.

use super::FieldError;
// The Earth's equatorial radius (m), WGS-84: a perigee below it is impossible.
use crate::physics::orbit::R_EARTH_M;
use chrono::NaiveDate;

use crate::domain::{DailyRecord, OrbitalElementsDeg, Satellite};

/// Whether `name` is an acceptable satellite name (it appears in URLs and is the
/// satellite's folder under the products directory): see
/// [`crate::domain::SATELLITE_NAME_PATTERN`].
pub fn valid_name(name: &str) -> bool {
    crate::domain::is_valid_satellite_name(name)
}

struct Check<'a> {
    row: Option<u64>,
    errors: &'a mut Vec<FieldError>,
}

impl Check<'_> {
    fn fail(&mut self, field: &str, message: impl Into<String>) {
        self.errors.push(FieldError {
            row: self.row,
            field: Some(field.to_owned()),
            message: message.into(),
        });
    }
    /// `value` finite and inside [lo, hi] (`hi_open`: [lo, hi)).
    fn range(&mut self, field: &str, value: f64, lo: f64, hi: f64, hi_open: bool, unit: &str) {
        let ok = value.is_finite() && value >= lo && if hi_open { value < hi } else { value <= hi };
        if !ok {
            let value = crate::domain::ShownNumber(value);
            let close = if hi_open { ")" } else { "]" };
            self.fail(
                field,
                format!("{value} is outside [{lo}, {hi}{close} {unit}"),
            );
        }
    }
    /// `value` finite, > 0 and at most `max`.
    fn bounded(&mut self, field: &str, value: f64, max: f64, unit: &str) {
        if !(value.is_finite() && value > 0.0 && value <= max) {
            let value = crate::domain::ShownNumber(value);
            self.fail(field, format!("{value} is outside (0, {max}] {unit}"));
        }
    }
    fn spin_rate(&mut self, field: &str, value: f64) {
        use super::limits::{MAX_SPIN_RATE_RPM, MIN_SPIN_RATE_RPM};
        if !(value.is_finite() && (MIN_SPIN_RATE_RPM..=MAX_SPIN_RATE_RPM).contains(&value)) {
            let value = crate::domain::ShownNumber(value);
            self.fail(
                field,
                format!(
                    "{value} is outside [{MIN_SPIN_RATE_RPM}, {MAX_SPIN_RATE_RPM}] rpm (the \
                     spins the models carry)"
                ),
            );
        }
    }
    fn elements(&mut self, prefix: &str, e: &OrbitalElementsDeg) {
        self.bounded(
            &format!("{prefix}a_m"),
            e.a_m,
            super::limits::MAX_SEMI_MAJOR_AXIS_M,
            "m",
        );
        self.range(&format!("{prefix}e"), e.e, 0.0, 1.0, true, "");
        if e.a_m.is_finite() && e.e.is_finite() && e.a_m * (1.0 - e.e) <= R_EARTH_M {
            self.fail(
                &format!("{prefix}a_m"),
                format!(
                    "perigee radius a(1−e) = {:.0} m is inside the Earth",
                    e.a_m * (1.0 - e.e)
                ),
            );
        }
        self.range(&format!("{prefix}i_deg"), e.i_deg, 0.0, 180.0, false, "deg");
        self.range(
            &format!("{prefix}raan_deg"),
            e.raan_deg,
            0.0,
            360.0,
            true,
            "deg",
        );
        self.range(
            &format!("{prefix}argp_deg"),
            e.argp_deg,
            0.0,
            360.0,
            true,
            "deg",
        );
        self.range(
            &format!("{prefix}mean_anomaly_deg"),
            e.mean_anomaly_deg,
            0.0,
            360.0,
            true,
            "deg",
        );
    }
}

/// Validates a satellite's parameters; every bad field is listed.
pub fn validate_satellite(s: &Satellite) -> Vec<FieldError> {
    let mut errors = Vec::new();
    let mut c = Check {
        row: None,
        errors: &mut errors,
    };
    if !valid_name(&s.name) {
        c.fail("name", crate::domain::SATELLITE_NAME_RULE);
    }
    use super::limits as v;
    if let Some(id) = s.norad_id
        && !(1..=v::MAX_NORAD_ID).contains(&id)
    {
        c.fail(
            "norad_id",
            format!("{id} is outside [1, {}]", v::MAX_NORAD_ID),
        );
    }
    if let Some(designator) = &s.international_designator
        && !crate::domain::is_valid_international_designator(designator)
    {
        c.fail(
            "international_designator",
            format!(
                "'{}': {}",
                designator.chars().take(40).collect::<String>(),
                crate::domain::INTERNATIONAL_DESIGNATOR_RULE
            ),
        );
    }
    for (i, x) in s.inertia_kg_m2.iter().enumerate() {
        c.range(
            &format!("inertia_kg_m2[{i}]"),
            *x,
            v::MIN_INERTIA_KG_M2,
            v::MAX_INERTIA_KG_M2,
            false,
            "kg·m²",
        );
    }
    // Principal moments of a real mass distribution obey I_a + I_b ≥ I_c (the physics'
    // own check, so that a satellite stored is one every model can integrate).
    let [ix, iy, iz] = s.inertia_kg_m2;
    if [ix, iy, iz]
        .iter()
        .all(|x| (v::MIN_INERTIA_KG_M2..=v::MAX_INERTIA_KG_M2).contains(x))
        && crate::physics::rigid_body::PrincipalInertia::new(ix, iy, iz).is_err()
    {
        c.fail(
            "inertia_kg_m2",
            format!(
                "[{ix}, {iy}, {iz}] kg·m² are no body's principal moments: each must be at most the sum of the other two"
            ),
        );
    }
    if let Some(m) = s.mass_kg {
        c.bounded("mass_kg", m, v::MAX_MASS_KG, "kg");
    }
    for (i, x) in s.static_margin_m.iter().enumerate() {
        c.range(
            &format!("static_margin_m[{i}]"),
            *x,
            -v::MAX_STATIC_MARGIN_M,
            v::MAX_STATIC_MARGIN_M,
            false,
            "m",
        );
    }
    c.bounded(
        "cross_section_m2",
        s.cross_section_m2,
        v::MAX_CROSS_SECTION_M2,
        "m²",
    );
    c.bounded(
        "drag_coefficient",
        s.drag_coefficient,
        v::MAX_DRAG_COEFFICIENT,
        "",
    );
    let i_min_kg_m2 = ix.min(iy).min(iz);
    let spin_down_s =
        i_min_kg_m2 / (s.eddy_coefficient_m4_ohm * v::MAX_GEOMAGNETIC_FIELD_T.powi(2));
    if i_min_kg_m2 >= v::MIN_INERTIA_KG_M2
        && s.eddy_coefficient_m4_ohm > 0.0
        && spin_down_s < v::MIN_EDDY_SPIN_DOWN_S
    {
        c.fail(
            "eddy_coefficient_m4_ohm",
            format!(
                "{} m⁴/Ω would de-spin the satellite within {spin_down_s:.0} s (I_min / (P B²) with \
                 B = {} T, I_min = {i_min_kg_m2} kg·m²); a spinner's eddy-current spin-down time is at \
                 least {} s: at most {:.4e} m⁴/Ω for these moments",
                s.eddy_coefficient_m4_ohm,
                v::MAX_GEOMAGNETIC_FIELD_T,
                v::MIN_EDDY_SPIN_DOWN_S,
                i_min_kg_m2 * v::MIN_EDDY_SPIN_DOWN_S / v::MAX_GEOMAGNETIC_FIELD_T.powi(2)
            ),
        );
    }
    // A negative eddy coefficient would pump energy into the spin (seed 000 ERRATA 6).
    c.range(
        "eddy_coefficient_m4_ohm",
        s.eddy_coefficient_m4_ohm,
        0.0,
        v::MAX_EDDY_COEFFICIENT_M4_OHM,
        false,
        "m⁴/Ω",
    );
    c.range(
        "sun_aspect_min_deg",
        s.sun_aspect_min_deg,
        0.0,
        180.0,
        false,
        "deg",
    );
    c.range(
        "sun_aspect_max_deg",
        s.sun_aspect_max_deg,
        0.0,
        180.0,
        false,
        "deg",
    );
    // The pair is named on the minimum, whichever of the two was changed, and the
    // message gives both values.
    if s.sun_aspect_min_deg >= s.sun_aspect_max_deg {
        c.fail(
            "sun_aspect_min_deg",
            format!(
                "sun_aspect_min_deg {} deg must be less than sun_aspect_max_deg {} deg",
                s.sun_aspect_min_deg, s.sun_aspect_max_deg
            ),
        );
    }
    c.bounded(
        "pointing_tolerance_deg",
        s.pointing_tolerance_deg,
        180.0,
        "deg",
    );
    c.bounded(
        "spin_rate_tolerance_rpm",
        s.spin_rate_tolerance_rpm,
        v::MAX_SPIN_RATE_RPM,
        "rpm",
    );
    if !crate::domain::date_in_span(s.reference_epoch.date()) {
        c.fail(
            "reference_epoch",
            format!(
                "{} is outside the years {}–{}",
                s.reference_epoch,
                crate::domain::FIRST_YEAR,
                crate::domain::LAST_YEAR
            ),
        );
    }
    c.elements("reference_elements.", &s.reference_elements);
    errors
}

/// Validates one record's values; `row` is its 1-based position in a bulk request.
pub fn validate_record(r: &DailyRecord, row: Option<u64>, errors: &mut Vec<FieldError>) {
    let mut c = Check { row, errors };
    c.range("alpha_deg", r.alpha_deg, 0.0, 360.0, true, "deg");
    if !(r.delta_deg.is_finite() && r.delta_deg.abs() < 90.0) {
        // α is undefined at a pole, and the predictions' (α, δ) equations divide by cos δ
        let why = if r.delta_deg.abs() == 90.0 {
            ": an axis at a celestial pole has no right ascension"
        } else {
            ""
        };
        c.fail(
            "delta_deg",
            format!(
                "{} is outside (-90, 90) deg{why}",
                crate::domain::ShownNumber(r.delta_deg)
            ),
        );
    }
    c.spin_rate("w_rpm", r.w_rpm);
    if let Some(s) = r.sun_aspect_deg {
        c.range("sun_aspect_deg", s, 0.0, 180.0, false, "deg");
    }
    if let Some(e) = &r.elements {
        c.elements("elements.", e);
    }
    if !crate::domain::date_in_span(r.date) {
        c.fail(
            "date",
            format!(
                "{} is outside the years {}–{}",
                r.date,
                crate::domain::FIRST_YEAR,
                crate::domain::LAST_YEAR
            ),
        );
    }
}

/// Refuses every record dated after [`crate::domain::latest_operational_date`] of `today`
/// (tomorrow, the bound of a nightly job's date too), each error with
/// the record's 1-based row when `bulk` (a request of many records), without one for a
/// request of one record.
pub fn refuse_future_records(
    records: &[DailyRecord],
    bulk: bool,
    today: NaiveDate,
    errors: &mut Vec<FieldError>,
) {
    let latest = crate::domain::latest_operational_date(today);
    for (i, r) in records.iter().enumerate() {
        if r.date > latest {
            errors.push(FieldError {
                row: bulk.then_some(i as u64 + 1),
                field: Some("date".into()),
                message: format!(
                    "{} is after {latest} (tomorrow, UTC): a determination is dated by its past epoch",
                    r.date
                ),
            });
        }
    }
}

/// Validates a bulk import: every record's values, and no date twice.
pub fn validate_records(records: &[DailyRecord]) -> Vec<FieldError> {
    let numbered: Vec<(u64, &DailyRecord)> = records
        .iter()
        .enumerate()
        .map(|(i, r)| (i as u64 + 1, r))
        .collect();
    validate_numbered(&numbered)
}

/// Validates records that carry their 1-based row numbers (rows that failed to decode
/// are absent, so the numbers are not contiguous).
pub fn validate_numbered(records: &[(u64, &DailyRecord)]) -> Vec<FieldError> {
    let mut errors = Vec::new();
    let mut seen = std::collections::HashMap::new();
    for &(row, r) in records {
        validate_record(r, Some(row), &mut errors);
        if let Some(first) = seen.insert(r.date, row) {
            errors.push(FieldError {
                row: Some(row),
                field: Some("date".into()),
                message: format!("{} appears twice (also row {first})", r.date),
            });
        }
    }
    errors
}

#[cfg(test)]
mod tests {
    use super::*;
    use chrono::NaiveDate;

    #[test]
    fn duplicate_dates_in_one_import_are_rejected() {
        let r = DailyRecord::axis_and_spin(
            NaiveDate::from_ymd_opt(1993, 7, 24).unwrap(),
            1.0,
            2.0,
            3.0,
        );
        let errors = validate_records(&[r.clone(), r]);
        assert_eq!(errors.len(), 1);
        assert_eq!(errors[0].row, Some(2));
    }

    /// W below the slowest spin the models carry (a W in rad/s or Hz, 5e-324 rpm) is
    /// refused naming the field; the slowest accepted W and the fastest pass. A δ beyond
    /// ±90° is out of range, and only ±90° is called a pole.
    #[test]
    fn a_spin_rate_below_the_slowest_spin_or_a_declination_past_the_pole_is_refused() {
        use super::super::limits::{MAX_SPIN_RATE_RPM, MIN_SPIN_RATE_RPM};
        let date = NaiveDate::from_ymd_opt(1993, 7, 24).unwrap();
        let refused = |alpha: f64, delta: f64, w: f64| {
            validate_records(&[DailyRecord::axis_and_spin(date, alpha, delta, w)])
        };
        for w in [
            5e-324,
            0.0,
            MIN_SPIN_RATE_RPM * 0.99,
            MAX_SPIN_RATE_RPM * 1.01,
        ] {
            let e = refused(10.0, 20.0, w);
            assert_eq!(e.len(), 1, "{w}: {e:?}");
            assert_eq!(e[0].field.as_deref(), Some("w_rpm"));
            assert!(e[0].message.contains("[0.1, 1000] rpm"), "{}", e[0].message);
        }
        for w in [MIN_SPIN_RATE_RPM, MAX_SPIN_RATE_RPM] {
            assert!(refused(10.0, 20.0, w).is_empty(), "{w}");
        }
        let past = refused(10.0, 95.0, 30.0);
        assert!(!past[0].message.contains("pole"), "{}", past[0].message);
        let pole = refused(10.0, -90.0, 30.0);
        assert!(pole[0].message.contains("pole"), "{}", pole[0].message);
    }
}
