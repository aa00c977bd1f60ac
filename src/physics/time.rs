//! Time: epochs as Julian dates and Greenwich mean sidereal time.
//!
//! Time scale. Epochs in the physics core are Julian dates on the UTC scale
//! (`Epoch::jd_utc`). UT1 is taken equal to UTC (|UT1 − UTC| < 0.9 s: < 0.004° of Earth
//! rotation) and TT − UTC (≈ 59–64 s in 1993–2002) is neglected in the low-precision Sun
//! (the Sun moves 0.0007° in 60 s). Both are far below the 0.01° the daily products need.
//! Calendar dates are converted to epochs at the edges (CLI, API, data loading).

/// Julian date of the J2000.0 epoch (2000-01-01 12:00).
pub const JD_J2000: f64 = 2_451_545.0;
/// Seconds in a day.
pub const SECONDS_PER_DAY: f64 = 86_400.0;

/// An instant, as a Julian date on the UTC scale (days).
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
pub struct Epoch {
    jd_utc: f64,
}

impl Epoch {
    /// The epoch of a Julian date (UTC scale, days).
    pub fn from_jd_utc(jd_utc: f64) -> Self {
        Self { jd_utc }
    }

    /// The epoch of a Gregorian calendar date and time of day (UTC).
    ///
    /// Algorithm: Meeus, *Astronomical Algorithms* 2nd ed., eq. (7.1), valid for any
    /// Gregorian date (after 1582-10-15). `second` may carry a fraction.
    pub fn from_gregorian_utc(
        year: i32,
        month: u32,
        day: u32,
        hour: u32,
        minute: u32,
        second: f64,
    ) -> Self {
        let (y, m) = if month <= 2 {
            (year - 1, month + 12)
        } else {
            (year, month)
        };
        let a = (f64::from(y) / 100.0).floor();
        let b = 2.0 - a + (a / 4.0).floor();
        let day_fraction = (f64::from(hour) + f64::from(minute) / 60.0 + second / 3600.0) / 24.0;
        let jd = (365.25 * (f64::from(y) + 4716.0)).floor()
            + (30.6001 * (f64::from(m) + 1.0)).floor()
            + f64::from(day)
            + day_fraction
            + b
            - 1524.5;
        Self { jd_utc: jd }
    }

    /// Julian date, UTC scale (days).
    pub fn jd_utc(self) -> f64 {
        self.jd_utc
    }

    /// Days elapsed since J2000.0 (2000-01-01 12:00 UTC).
    pub fn days_since_j2000(self) -> f64 {
        self.jd_utc - JD_J2000
    }

    /// Julian centuries (36525 days) elapsed since J2000.0.
    pub fn centuries_since_j2000(self) -> f64 {
        self.days_since_j2000() / 36_525.0
    }

    /// This epoch shifted by `dt_s` seconds.
    pub fn plus_seconds(self, dt_s: f64) -> Self {
        Self {
            jd_utc: self.jd_utc + dt_s / SECONDS_PER_DAY,
        }
    }

    /// Seconds from `earlier` to `self` (positive when `self` is later).
    pub fn seconds_since(self, earlier: Epoch) -> f64 {
        (self.jd_utc - earlier.jd_utc) * SECONDS_PER_DAY
    }

    /// Day of the year (1 = 1 January 0 h), with the fraction of the day, for the given
    /// calendar year start. `year_start` is the epoch of 1 January 0 h of that year.
    pub fn day_of_year(self, year_start: Epoch) -> f64 {
        self.jd_utc - year_start.jd_utc + 1.0
    }
}

/// Greenwich mean sidereal time (rad, in [0, 2π)) at an epoch, UT1 ≈ UTC.
///
/// GMST = 280.46061837° + 360.98564736629°·d + 0.000387933°·T² − T³/38710000°,
/// d = JD − 2451545.0, T = d/36525 (Meeus, *Astronomical Algorithms* 2nd ed., eq. 12.4;
/// IAU 1982 expression). Accurate to ~0.1 s of time over 1950–2050.
pub fn gmst_rad(epoch: Epoch) -> f64 {
    let d = epoch.days_since_j2000();
    let t = d / 36_525.0;
    let deg =
        280.460_618_37 + 360.985_647_366_29 * d + 0.000_387_933 * t * t - t * t * t / 38_710_000.0;
    deg.rem_euclid(360.0).to_radians()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn julian_date_of_known_dates() {
        // Meeus, Astronomical Algorithms, Example 7.a: 1957-10-04.81 = JD 2436116.31.
        let e = Epoch::from_gregorian_utc(1957, 10, 4, 19, 26, 24.0);
        assert!((e.jd_utc() - 2_436_116.31).abs() < 1e-6);
        // J2000.0 itself.
        let j2000 = Epoch::from_gregorian_utc(2000, 1, 1, 12, 0, 0.0);
        assert_eq!(j2000.jd_utc(), JD_J2000);
        // A January date (month ≤ 2 branch): 1993-01-01 0h = JD 2448988.5.
        assert_eq!(
            Epoch::from_gregorian_utc(1993, 1, 1, 0, 0, 0.0).jd_utc(),
            2_448_988.5
        );
    }

    #[test]
    fn gmst_matches_meeus_example_12a() {
        // Meeus Example 12.a: 1987-04-10 0h UT, GMST = 13h10m46.3668s = 197.693195°.
        let e = Epoch::from_gregorian_utc(1987, 4, 10, 0, 0, 0.0);
        let gmst_deg = gmst_rad(e).to_degrees();
        assert!((gmst_deg - 197.693_195).abs() < 1e-5, "{gmst_deg}");
    }

    #[test]
    fn seconds_round_trip() {
        let e = Epoch::from_gregorian_utc(2002, 2, 1, 0, 0, 0.0);
        let later = e.plus_seconds(86_400.0 * 3.5);
        assert!((later.seconds_since(e) - 302_400.0).abs() < 1e-4);
    }
}
