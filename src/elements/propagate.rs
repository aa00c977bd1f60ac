//! SGP4 propagation of an element set to a day's 00:00 UTC and the choice of the set
//! for each day (see the [module docs](super)).

use chrono::{NaiveDate, NaiveDateTime};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::ElementSet;
use crate::domain::{DailyRecord, OrbitalElementsDeg};
use crate::physics::orbit::KeplerElements;
use crate::physics::time::SECONDS_PER_DAY;

/// Milliseconds in a day, for chrono's millisecond durations.
const MS_PER_DAY: f64 = SECONDS_PER_DAY * 1000.0;

/// An element set is used for days at most this far (days) from its epoch; SGP4's
/// along-track error grows by about 1–3 km per day from the epoch, and beyond a month a
/// low orbit's drag has moved it more than any set can tell.
pub const MAX_ELEMENT_SET_DISTANCE_DAYS: f64 = 30.0;

/// Which element set gave a day's elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ElementSetUse {
    /// The day (its 00:00 UTC is the propagation target).
    #[schema(value_type = String, format = Date)]
    pub date: NaiveDate,
    /// The element set's epoch (UTC, ISO 8601).
    pub epoch: String,
    /// The set's encoding (`tle`, `omm-kvn`, `omm-xml`, `omm-json`).
    pub format: String,
    /// Who brought the set in.
    pub source: String,
    /// Days from the set's epoch to the day (negative: the epoch is later).
    pub offset_days: f64,
}

/// Osculating Keplerian elements at `t` (UTC) of the SGP4 state propagated from `set`
/// (TEME taken as mean of date; see the [module docs](super)). `None` when SGP4 fails
/// (the orbit has decayed by `t`) or the state is not a bound orbit.
pub fn osculating_at(set: &ElementSet, t: NaiveDateTime) -> Option<OrbitalElementsDeg> {
    let minutes = set.elements.datetime_to_minutes_since_epoch(&t).ok()?.0;
    let (r_km, v_km_s) = teme_state_km(set, minutes)?;
    let m = |x: [f64; 3]| Vector3::new(x[0], x[1], x[2]) * 1e3;
    let k = KeplerElements::from_position_velocity(&m(r_km), &m(v_km_s))?;
    Some(OrbitalElementsDeg::from_kepler(&k))
}

/// The SGP4 TEME position (km) and velocity (km/s) `minutes` after the set's epoch, in
/// SGP4's AFSPC compatibility mode — the mode element sets are fitted in and the
/// published verification vectors are computed with (Vallado et al. 2006). `None` when
/// SGP4 cannot start or fails (decay).
pub fn teme_state_km(set: &ElementSet, minutes: f64) -> Option<([f64; 3], [f64; 3])> {
    let constants = sgp4::Constants::from_elements_afspc_compatibility_mode(&set.elements).ok()?;
    let p = constants
        .propagate_afspc_compatibility_mode(sgp4::MinutesSinceEpoch(minutes))
        .ok()?;
    Some((p.position, p.velocity))
}

/// The set whose epoch is nearest to `t` (the earlier on a tie), if within
/// [`MAX_ELEMENT_SET_DISTANCE_DAYS`].
pub fn nearest(sets: &[ElementSet], t: NaiveDateTime) -> Option<&ElementSet> {
    let distance = |s: &ElementSet| (t - s.epoch).num_milliseconds().unsigned_abs();
    sets.iter()
        .min_by_key(|s| (distance(s), s.epoch))
        .filter(|s| distance(s) as f64 / MS_PER_DAY <= MAX_ELEMENT_SET_DISTANCE_DAYS)
}

/// The records with the elements of every record that has none taken from the nearest
/// element set ([`nearest`], [`osculating_at`] at the record's 00:00 UTC), and which set
/// each such day used. Records with elements of their own keep them; a day no set
/// reaches keeps none (the engine then derives its elements from the satellite's
/// reference elements).
pub fn fill_records(
    records: &[DailyRecord],
    sets: &[ElementSet],
) -> (Vec<DailyRecord>, Vec<ElementSetUse>) {
    let mut uses = Vec::new();
    let filled = records
        .iter()
        .map(|r| {
            if r.elements.is_some() || sets.is_empty() {
                return r.clone();
            }
            let t = r.date.and_time(chrono::NaiveTime::MIN);
            let Some(set) = nearest(sets, t) else {
                return r.clone();
            };
            let Some(elements) = osculating_at(set, t) else {
                return r.clone();
            };
            uses.push(ElementSetUse {
                date: r.date,
                epoch: set.epoch.format("%Y-%m-%dT%H:%M:%S%.6f").to_string(),
                format: set.format.as_str().to_owned(),
                source: set.source.clone(),
                offset_days: (t - set.epoch).num_milliseconds() as f64 / MS_PER_DAY,
            });
            DailyRecord {
                elements: Some(elements),
                ..r.clone()
            }
        })
        .collect();
    (filled, uses)
}
