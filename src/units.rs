//! The conversions between the units operators use (degrees, rpm, calendar dates) and the
//! SI values of the physics core (rad, rad/s, [`Epoch`]), each written once. Every layer
//! converts at its edge through these functions.

use crate::physics::orbit::KeplerElements;
use crate::physics::time::Epoch;
use chrono::{Datelike, NaiveDate, NaiveDateTime, Timelike};
use serde::{Deserialize, Serialize};

/// rad/s per rpm: 1 rpm = 2π rad / 60 s.
pub const RAD_S_PER_RPM: f64 = std::f64::consts::TAU / 60.0;

/// deg/s per rpm: 1 rpm = 360° / 60 s (the CCSDS AEM spin-rate unit).
pub const DEG_S_PER_RPM: f64 = 6.0;

/// Spin rate W: rpm → rad/s (W_rad_s = W_rpm · 2π/60).
pub fn rad_s_from_rpm(w_rpm: f64) -> f64 {
    w_rpm * RAD_S_PER_RPM
}

/// Spin rate W: rad/s → rpm (W_rpm = W_rad_s · 60/2π).
pub fn rpm_from_rad_s(w_rad_s: f64) -> f64 {
    w_rad_s / RAD_S_PER_RPM
}

/// A right ascension (deg) wrapped into [0°, 360°): `rem_euclid(360)`, whose result rounds
/// to 360° itself for a tiny negative angle, with that 360° taken as 0°.
pub fn wrap_360_deg(angle_deg: f64) -> f64 {
    let wrapped = angle_deg.rem_euclid(360.0);
    if wrapped >= 360.0 { 0.0 } else { wrapped }
}

/// The epoch of a UTC calendar date-time (seconds with their fraction).
pub fn epoch_of_datetime(t: &NaiveDateTime) -> Epoch {
    Epoch::from_gregorian_utc(
        t.year(),
        t.month(),
        t.day(),
        t.hour(),
        t.minute(),
        f64::from(t.second()) + f64::from(t.nanosecond()) * 1e-9,
    )
}

/// The epoch of 00:00 UTC of a calendar day.
pub fn epoch_of_date(date: NaiveDate) -> Epoch {
    Epoch::from_gregorian_utc(date.year(), date.month(), date.day(), 0, 0, 0.0)
}

/// Orbital elements as a control centre publishes them (degrees, metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrbitalElementsDeg {
    /// Semi-major axis a (m).
    pub a_m: f64,
    /// Eccentricity e.
    pub e: f64,
    /// Inclination I (deg).
    pub i_deg: f64,
    /// Right ascension of the ascending node Ω (deg).
    pub raan_deg: f64,
    /// Argument of perigee ω (deg).
    pub argp_deg: f64,
    /// Mean anomaly M (deg).
    pub mean_anomaly_deg: f64,
}

/// The names of the six elements, in the order of [`OrbitalElementsDeg::from_parts`].
pub const ORBITAL_ELEMENT_FIELDS: [&str; 6] = [
    "a_m",
    "e",
    "i_deg",
    "raan_deg",
    "argp_deg",
    "mean_anomaly_deg",
];

/// A record gave some of the six orbital elements but not all: an orbit needs all six, and
/// a record without elements takes them from the satellite's reference elements, so a
/// partial set is neither.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("give all six orbital elements or none")]
pub struct PartialElements;

impl OrbitalElementsDeg {
    /// The elements from their six optional parts in the order of
    /// [`ORBITAL_ELEMENT_FIELDS`]: all six give the elements, none gives `None`, and any
    /// other mix is refused (the one all-or-none rule of the records, wherever they are
    /// read from).
    pub fn from_parts(parts: [Option<f64>; 6]) -> Result<Option<Self>, PartialElements> {
        match parts {
            [None, None, None, None, None, None] => Ok(None),
            [
                Some(a_m),
                Some(e),
                Some(i_deg),
                Some(raan_deg),
                Some(argp_deg),
                Some(mean_anomaly_deg),
            ] => Ok(Some(Self {
                a_m,
                e,
                i_deg,
                raan_deg,
                argp_deg,
                mean_anomaly_deg,
            })),
            _ => Err(PartialElements),
        }
    }

    /// The same elements with the angles in radians (the physics core's
    /// [`KeplerElements`]); not validated.
    pub fn to_kepler(&self) -> KeplerElements {
        KeplerElements {
            a_m: self.a_m,
            e: self.e,
            i_rad: self.i_deg.to_radians(),
            raan_rad: self.raan_deg.to_radians(),
            argp_rad: self.argp_deg.to_radians(),
            mean_anomaly_rad: self.mean_anomaly_deg.to_radians(),
        }
    }

    /// The physics core's [`KeplerElements`] with the angles in degrees (inverse of
    /// [`Self::to_kepler`]).
    pub fn from_kepler(k: &KeplerElements) -> Self {
        OrbitalElementsDeg {
            a_m: k.a_m,
            e: k.e,
            i_deg: k.i_rad.to_degrees(),
            raan_deg: k.raan_rad.to_degrees(),
            argp_deg: k.argp_rad.to_degrees(),
            mean_anomaly_deg: k.mean_anomaly_rad.to_degrees(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_right_ascension_wraps_into_zero_to_360_degrees_never_reaching_360() {
        assert_eq!(wrap_360_deg(281.72), 281.72);
        assert_eq!(wrap_360_deg(360.0), 0.0);
        assert_eq!(wrap_360_deg(-90.0), 270.0);
        assert_eq!(wrap_360_deg(725.0), 5.0);
        // rem_euclid alone gives 360 here.
        assert_eq!((-1e-15_f64).rem_euclid(360.0), 360.0);
        assert_eq!(wrap_360_deg(-1e-15), 0.0);
    }

    #[test]
    fn orbital_elements_come_all_six_or_none() {
        let all = [
            Some(7.1e6),
            Some(0.001),
            Some(25.0),
            Some(10.0),
            Some(20.0),
            Some(30.0),
        ];
        let elements = OrbitalElementsDeg::from_parts(all)
            .expect("six parts")
            .expect("elements");
        assert_eq!(elements.a_m, 7.1e6);
        assert_eq!(elements.mean_anomaly_deg, 30.0);
        assert_eq!(OrbitalElementsDeg::from_parts([None; 6]), Ok(None));
        for missing in 0..6 {
            let mut some = all;
            some[missing] = None;
            assert_eq!(
                OrbitalElementsDeg::from_parts(some),
                Err(PartialElements),
                "without {}",
                ORBITAL_ELEMENT_FIELDS[missing]
            );
        }
    }

    #[test]
    fn rpm_round_trip_and_one_turn_per_minute() {
        assert!((rad_s_from_rpm(1.0) - std::f64::consts::TAU / 60.0).abs() < 1e-15);
        assert!((rpm_from_rad_s(rad_s_from_rpm(85.4)) - 85.4).abs() < 1e-12);
        assert_eq!(DEG_S_PER_RPM, 360.0 / 60.0);
    }

    /// Resolution of an epoch held as one f64 Julian date near 2.45e6 days (≈ 4e-5 s).
    const JD_RESOLUTION_S: f64 = 1e-4;

    #[test]
    fn date_and_datetime_epochs_agree_at_midnight() {
        let d = NaiveDate::from_ymd_opt(1993, 8, 31).unwrap();
        let t = d.and_hms_milli_opt(0, 0, 0, 0).unwrap();
        assert_eq!(epoch_of_date(d).jd_utc(), epoch_of_datetime(&t).jd_utc());
        let t = d.and_hms_milli_opt(6, 0, 0, 500).unwrap();
        let dt_s = epoch_of_datetime(&t).seconds_since(epoch_of_date(d));
        assert!((dt_s - 21_600.5).abs() < JD_RESOLUTION_S, "{dt_s}");
    }
}
