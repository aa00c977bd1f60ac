//! Domain types shared by the engine, the store, the API and the jobs.
//!
//! These are the values operators see: angles in degrees, spin rates in rpm, dates as
//! calendar days (UTC). The physics core works in SI; conversion happens once, in the
//! engine, when a record enters a computation.

use chrono::NaiveDate;
use serde::{Deserialize, Serialize};

pub use crate::units::OrbitalElementsDeg;

/// A spin-stabilized satellite's physical and operational parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Satellite {
    /// Unique name, e.g. "SCD1".
    pub name: String,
    /// NORAD catalogue number, when known.
    pub norad_id: Option<u32>,
    /// International designator (COSPAR id, `YYYY-NNNP{PP}`: launch year, launch number of
    /// the year, piece), e.g. "1993-009B" for SCD1, when known. The nightly products name
    /// the satellite by it (the AEM's `OBJECT_ID`, the ACM's `INTERNATIONAL_DESIGNATOR`),
    /// as CCSDS ADM recommends; element sets that carry another are refused.
    #[serde(default)]
    pub international_designator: Option<String>,
    /// Principal moments of inertia I_x, I_y, I_z (kg·m²); z is the spin axis.
    pub inertia_kg_m2: [f64; 3],
    /// Mass (kg), when known.
    pub mass_kg: Option<f64>,
    /// Static margin vector me (m) in the satellite frame: centre of pressure minus centre
    /// of mass (seed 001 §2.2).
    pub static_margin_m: [f64; 3],
    /// Drag reference cross-section S (m²).
    pub cross_section_m2: f64,
    /// Drag coefficient C_D.
    pub drag_coefficient: f64,
    /// Eddy-current (Foucault) coefficient P (m⁴/Ω), seed 000 eq. (09).
    pub eddy_coefficient_m4_ohm: f64,
    /// Lower edge of the allowed solar-aspect band θ' (deg).
    pub sun_aspect_min_deg: f64,
    /// Upper edge of the allowed solar-aspect band θ' (deg).
    pub sun_aspect_max_deg: f64,
    /// Pointing-error tolerance on θ (deg); CCS/INPE requirement 0.5°.
    pub pointing_tolerance_deg: f64,
    /// Spin-rate tolerance on |ΔW| (rpm); CCS/INPE requirement 0.5 rpm.
    pub spin_rate_tolerance_rpm: f64,
    /// Reference orbital elements (used where a record carries none).
    pub reference_elements: OrbitalElementsDeg,
    /// Epoch of the reference elements (UTC, ISO 8601 date-time: "1993-08-31T00:00:00").
    pub reference_epoch: chrono::NaiveDateTime,
    /// Whether nightly jobs predict for this satellite.
    pub active: bool,
}

/// Slack of a tolerance comparison, in the tolerance's unit (deg or rpm): a value exceeds
/// a tolerance only when it is above it by more than this. A difference of two values
/// written to 0.01 (the records' resolution) carries binary rounding of ~1e-14: without
/// the slack, 32.02 − 31.52 = 0.500000000000004 rpm broke a 0.5 rpm tolerance while
/// 33.02 − 32.52 did not. 1e-9 is far below any resolution the records have.
pub const TOLERANCE_SLACK: f64 = 1e-9;

impl Satellite {
    /// Whether a pointing error θ (deg) breaks the pointing tolerance: θ > tolerance
    /// (beyond [`TOLERANCE_SLACK`]).
    pub fn pointing_exceeded(&self, theta_deg: f64) -> bool {
        theta_deg - self.pointing_tolerance_deg > TOLERANCE_SLACK
    }

    /// How far a solar aspect θ' (deg) lies outside the satellite's band
    /// [`Self::sun_aspect_min_deg`, `Self::sun_aspect_max_deg`] (deg; 0 inside it, the
    /// edges included).
    pub fn sun_aspect_outside_band_deg(&self, sun_aspect_deg: f64) -> f64 {
        (self.sun_aspect_min_deg - sun_aspect_deg)
            .max(sun_aspect_deg - self.sun_aspect_max_deg)
            .max(0.0)
    }

    /// Whether a spin-rate difference ΔW (rpm) breaks the spin-rate tolerance:
    /// |ΔW| > tolerance (beyond [`TOLERANCE_SLACK`]).
    pub fn spin_rate_exceeded(&self, d_w_rpm: f64) -> bool {
        d_w_rpm.abs() - self.spin_rate_tolerance_rpm > TOLERANCE_SLACK
    }
}

/// One daily attitude determination from the control centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DailyRecord {
    /// Day of the determination (UTC); the record's epoch is 00:00 UTC of this day.
    pub date: NaiveDate,
    /// Spin-axis right ascension α (deg, [0, 360)).
    pub alpha_deg: f64,
    /// Spin-axis declination δ (deg, [−90, 90]).
    pub delta_deg: f64,
    /// Spin rate W (rpm, > 0).
    pub w_rpm: f64,
    /// Solar aspect angle θ' as determined by the control centre (deg), when given.
    pub sun_aspect_deg: Option<f64>,
    /// Orbital elements of the day, when the record carries them.
    pub elements: Option<OrbitalElementsDeg>,
    /// The record follows an attitude manoeuvre (a new arc starts here).
    pub attitude_manoeuvre: bool,
}

impl DailyRecord {
    /// A determination of the spin axis (α, δ in deg) and W (rpm) on `date`, without θ',
    /// orbital elements or manoeuvre flag.
    pub fn axis_and_spin(date: NaiveDate, alpha_deg: f64, delta_deg: f64, w_rpm: f64) -> Self {
        Self {
            date,
            alpha_deg,
            delta_deg,
            w_rpm,
            sun_aspect_deg: None,
            elements: None,
            attitude_manoeuvre: false,
        }
    }
}

/// Space-weather inputs of the TD88 density model (seed 001 §2.6, eqs. 44–46), constant
/// over the inclusive date span `from..=to`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpaceWeatherPeriod {
    /// First day the values apply to (UTC).
    pub from: NaiveDate,
    /// Last day the values apply to (UTC, inclusive).
    pub to: NaiveDate,
    /// Daily 10.7 cm solar flux F10.7 (sfu = 10⁻²² W m⁻² Hz⁻¹).
    pub f107_sfu: f64,
    /// 81-day centred mean of F10.7 (sfu).
    pub f107_81d_sfu: f64,
    /// Geomagnetic planetary index Kp (0–9).
    pub kp: f64,
}

// ------------------------------------------------------------------- names and dates

/// The pattern every satellite name matches. A name is a path segment of the API's URLs
/// and of the products directory (`<products-dir>/<name>/`), so it can never be `.`, `..`
/// or hold a separator.
pub const SATELLITE_NAME_PATTERN: &str = "^[A-Za-z0-9][A-Za-z0-9_-]{0,31}$";

/// Longest satellite name (bytes = characters: names are ASCII).
pub const SATELLITE_NAME_MAX_LEN: usize = 32;

/// Device names that Windows reserves in every directory (any case, with or without an
/// extension): a product folder with such a name cannot be copied to a Windows host.
const RESERVED_DEVICE_NAMES: &[&str] = &["CON", "PRN", "AUX", "NUL"];

/// Why a satellite name is refused (the rule in words, for error messages).
pub const SATELLITE_NAME_RULE: &str = "a satellite name is 1–32 ASCII letters, digits, '_' or '-', starting with a letter or digit \
     (pattern ^[A-Za-z0-9][A-Za-z0-9_-]{0,31}$), and not a reserved device name \
     (CON, PRN, AUX, NUL, COM1–COM9, LPT1–LPT9)";

/// Whether `name` matches [`SATELLITE_NAME_PATTERN`] and is not a reserved device name.
pub fn is_valid_satellite_name(name: &str) -> bool {
    let bytes = name.as_bytes();
    let pattern_ok = (1..=SATELLITE_NAME_MAX_LEN).contains(&bytes.len())
        && bytes[0].is_ascii_alphanumeric()
        && bytes
            .iter()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-'));
    if !pattern_ok {
        return false;
    }
    let upper = name.to_ascii_uppercase();
    let numbered_device = upper.len() == 4
        && (upper.starts_with("COM") || upper.starts_with("LPT"))
        && matches!(upper.as_bytes()[3], b'1'..=b'9');
    !(RESERVED_DEVICE_NAMES.contains(&upper.as_str()) || numbered_device)
}

/// The pattern every international designator matches: launch year, launch number of the
/// year (001–999), piece (one to three capital letters), as in "1993-009B".
pub const INTERNATIONAL_DESIGNATOR_PATTERN: &str =
    "^(195[7-9]|19[6-9][0-9]|20[0-9]{2}|2100)-(00[1-9]|0[1-9][0-9]|[1-9][0-9]{2})[A-Z]{1,3}$";

/// First year of an international designator: the first launch into orbit (1957-001B).
pub const FIRST_LAUNCH_YEAR: i32 = 1957;

/// Why an international designator is refused (the rule in words, for error messages).
pub const INTERNATIONAL_DESIGNATOR_RULE: &str = "an international designator is YYYY-NNNP{PP}: the launch year (1957–2100), '-', \
     the launch number of the year (001–999) and the piece (1–3 capital letters), e.g. 1993-009B";

/// Whether `text` is an international designator (COSPAR id) in its full form
/// `YYYY-NNNP{PP}` ([`INTERNATIONAL_DESIGNATOR_RULE`]).
pub fn is_valid_international_designator(text: &str) -> bool {
    let b = text.as_bytes();
    if !(9..=11).contains(&b.len()) || b[4] != b'-' {
        return false;
    }
    let digits = |r: std::ops::Range<usize>| b[r].iter().all(u8::is_ascii_digit);
    if !digits(0..4) || !digits(5..8) || !b[8..].iter().all(u8::is_ascii_uppercase) {
        return false;
    }
    let year: i32 = text[0..4].parse().unwrap_or(0);
    let launch: u32 = text[5..8].parse().unwrap_or(0);
    (FIRST_LAUNCH_YEAR..=LAST_YEAR).contains(&year) && launch >= 1
}

/// First year of a date spinaxis accepts (records, space weather, job dates, epochs).
pub const FIRST_YEAR: i32 = 1900;
/// Last year of a date spinaxis accepts.
pub const LAST_YEAR: i32 = 2100;

/// Why a date text was refused; the message names the rule, never the parser.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DateError {
    /// Not exactly `YYYY-MM-DD` (four-digit year, two-digit month and day, no sign, no
    /// spaces).
    #[error("'{text}' is not a date in the form YYYY-MM-DD")]
    Format {
        /// The refused text (at most 40 characters of it).
        text: String,
    },
    /// Not an epoch: neither a date `YYYY-MM-DD` nor a date-time ([`parse_epoch`]).
    #[error(
        "'{text}' is not an epoch: a date YYYY-MM-DD (00:00 UTC), or a date-time YYYY-MM-DDTHH:MM:SS (UTC) or RFC 3339 with Z or an offset ±HH:MM"
    )]
    EpochFormat {
        /// The refused text (at most 40 characters of it).
        text: String,
    },
    /// Not `YYYY-MM-DDTHH:MM:SS[.f]`, optionally with `Z` or an offset `±HH:MM`.
    #[error(
        "'{text}' is not a date-time in the form YYYY-MM-DDTHH:MM:SS (UTC), or RFC 3339 with Z or an offset ±HH:MM"
    )]
    DateTimeFormat {
        /// The refused text (at most 40 characters of it).
        text: String,
    },
    /// The form is right but the calendar has no such day.
    #[error("'{text}' is not a calendar day")]
    NoSuchDay {
        /// The refused text.
        text: String,
    },
    /// A real day outside [`FIRST_YEAR`]–[`LAST_YEAR`].
    #[error("'{text}' is outside the years {FIRST_YEAR}–{LAST_YEAR}")]
    OutOfSpan {
        /// The refused text.
        text: String,
    },
}

/// At most this many characters of a text a client sent are echoed in an error message.
pub const MAX_ECHOED_CHARS: usize = 64;

/// `text` as an error message echoes a client's text (a value, a key, a name): whole when
/// short, else its first [`MAX_ECHOED_CHARS`] characters and its length — a refused value
/// may be megabytes, and the refusal must not be larger than what it refuses.
pub fn shown(text: &str) -> String {
    let n = text.chars().count();
    if n <= MAX_ECHOED_CHARS {
        return text.to_owned();
    }
    let head: String = text.chars().take(MAX_ECHOED_CHARS).collect();
    format!("{head}… ({n} characters)")
}

/// A number a client sent, as an error message echoes it: as written for everyday
/// magnitudes, in exponent form beyond them (`1e-300`, not 300 zeros and a one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShownNumber(pub f64);

impl std::fmt::Display for ShownNumber {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() || (1e-4..1e9).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

/// Parses a calendar day written exactly `YYYY-MM-DD` with a year in
/// [`FIRST_YEAR`]–[`LAST_YEAR`] (ISO 8601 calendar date, basic four-digit year).
pub fn parse_date(text: &str) -> Result<NaiveDate, DateError> {
    let b = text.as_bytes();
    let digits = |r: std::ops::Range<usize>| b[r].iter().all(u8::is_ascii_digit);
    if b.len() != 10
        || b[4] != b'-'
        || b[7] != b'-'
        || !digits(0..4)
        || !digits(5..7)
        || !digits(8..10)
    {
        return Err(DateError::Format { text: shown(text) });
    }
    let num = |r: std::ops::Range<usize>| {
        b[r].iter()
            .fold(0u32, |acc, d| acc * 10 + u32::from(d - b'0'))
    };
    let year = num(0..4) as i32;
    let date = NaiveDate::from_ymd_opt(year, num(5..7), num(8..10))
        .ok_or_else(|| DateError::NoSuchDay { text: shown(text) })?;
    if !(FIRST_YEAR..=LAST_YEAR).contains(&year) {
        return Err(DateError::OutOfSpan { text: shown(text) });
    }
    Ok(date)
}

/// The latest date that a record or a nightly job may carry on `today` (UTC): tomorrow,
/// the slack of a control centre whose day ends after 00:00 UTC. A later date is a typo:
/// a determination is dated by an epoch that has passed, and a night by its day.
pub fn latest_operational_date(today: NaiveDate) -> NaiveDate {
    today.succ_opt().unwrap_or(today)
}

/// Whether `date` lies in [`FIRST_YEAR`]–[`LAST_YEAR`].
pub fn date_in_span(date: NaiveDate) -> bool {
    use chrono::Datelike;
    (FIRST_YEAR..=LAST_YEAR).contains(&date.year())
}

/// Parses a date-time `YYYY-MM-DDTHH:MM:SS` (optionally with a fraction of a second
/// `.f…`) with its date as [`parse_date`] requires, and returns it in UTC. Without a
/// suffix it is UTC; with one it is RFC 3339's `date-time` (§5.6): `Z` (UTC) or a numeric
/// offset `±HH:MM` (local time = UTC + offset, so `1993-08-31T02:00:00+02:00` is
/// 00:00 UTC). The UTC result's year must lie in [`FIRST_YEAR`]–[`LAST_YEAR`].
pub fn parse_date_time(text: &str) -> Result<chrono::NaiveDateTime, DateError> {
    let format = || DateError::DateTimeFormat { text: shown(text) };
    let (day, time) = text.split_once(['T', 't']).ok_or_else(format)?;
    let date = parse_date(day).map_err(|e| match e {
        DateError::Format { .. }
        | DateError::DateTimeFormat { .. }
        | DateError::EpochFormat { .. } => format(),
        DateError::NoSuchDay { .. } => DateError::NoSuchDay { text: shown(text) },
        DateError::OutOfSpan { .. } => DateError::OutOfSpan { text: shown(text) },
    })?;
    let (time, offset_s) = split_utc_offset(time).ok_or_else(format)?;
    let t = time.as_bytes();
    let (hms, frac) = t.split_at(t.len().min(8));
    let ok = hms.len() == 8
        && hms[2] == b':'
        && hms[5] == b':'
        && [0, 1, 3, 4, 6, 7].iter().all(|&i| hms[i].is_ascii_digit())
        && (frac.is_empty()
            || (frac.len() >= 2 && frac[0] == b'.' && frac[1..].iter().all(u8::is_ascii_digit)));
    if !ok {
        return Err(format());
    }
    let n = |i: usize| u32::from(hms[i] - b'0') * 10 + u32::from(hms[i + 1] - b'0');
    let nanos = if frac.is_empty() {
        0
    } else {
        let digits: String = frac[1..].iter().take(9).map(|&d| d as char).collect();
        format!("{digits:0<9}")
            .parse::<u32>()
            .map_err(|_| format())?
    };
    let time = chrono::NaiveTime::from_hms_nano_opt(n(0), n(3), n(6), nanos)
        .ok_or_else(|| DateError::NoSuchDay { text: shown(text) })?;
    let utc = date
        .and_time(time)
        .checked_sub_signed(chrono::TimeDelta::seconds(offset_s))
        .ok_or_else(|| DateError::OutOfSpan { text: shown(text) })?;
    if !date_in_span(utc.date()) {
        return Err(DateError::OutOfSpan { text: shown(text) });
    }
    Ok(utc)
}

/// Splits RFC 3339's `time-offset` (`Z`, `z` or `±HH:MM`, hours ≤ 23, minutes ≤ 59) off
/// the end of a time: (the time, the offset in seconds east of UTC); no suffix is UTC.
/// `None` when a suffix is there but malformed.
fn split_utc_offset(time: &str) -> Option<(&str, i64)> {
    if let Some(t) = time.strip_suffix(['Z', 'z']) {
        return Some((t, 0));
    }
    let b = time.as_bytes();
    if b.len() >= 6 && matches!(b[b.len() - 6], b'+' | b'-') {
        let o = &b[b.len() - 6..];
        let two = |i: usize| {
            (o[i].is_ascii_digit() && o[i + 1].is_ascii_digit())
                .then(|| i64::from(o[i] - b'0') * 10 + i64::from(o[i + 1] - b'0'))
        };
        let (hours, minutes) = (two(1)?, two(4)?);
        if o[3] != b':' || hours > 23 || minutes > 59 {
            return None;
        }
        let sign = if o[0] == b'-' { -1 } else { 1 };
        return Some((
            &time[..time.len() - 6],
            sign * (hours * 3600 + minutes * 60),
        ));
    }
    Some((time, 0))
}

/// Parses an epoch as operators write it: a day `YYYY-MM-DD` (its 00:00 UTC) or a
/// date-time as [`parse_date_time`] reads it (UTC, or RFC 3339 with `Z` or an offset).
/// The one epoch parser of the command line and the API.
pub fn parse_epoch(text: &str) -> Result<chrono::NaiveDateTime, DateError> {
    let as_epoch = |e: DateError| match e {
        DateError::Format { text } | DateError::DateTimeFormat { text } => {
            DateError::EpochFormat { text }
        }
        other => other,
    };
    if text.len() == 10 {
        return parse_date(text)
            .map(|d| d.and_time(chrono::NaiveTime::MIN))
            .map_err(as_epoch);
    }
    parse_date_time(text).map_err(as_epoch)
}

/// Serde helpers for the strict forms above (the API's JSON bodies use them).
pub mod strict_serde {
    use serde::{Deserialize, Deserializer, de::Error};

    /// A `YYYY-MM-DD` date (see [`super::parse_date`]).
    pub fn date<'de, D: Deserializer<'de>>(d: D) -> Result<chrono::NaiveDate, D::Error> {
        let s = <std::borrow::Cow<'de, str>>::deserialize(d)?;
        super::parse_date(&s).map_err(D::Error::custom)
    }

    /// An optional `YYYY-MM-DD` date; `null` is `None`.
    pub fn opt_date<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<chrono::NaiveDate>, D::Error> {
        let s = <Option<std::borrow::Cow<'de, str>>>::deserialize(d)?;
        s.map(|s| super::parse_date(&s).map_err(D::Error::custom))
            .transpose()
    }

    /// An epoch ([`super::parse_epoch`]): a date-time, or a date `YYYY-MM-DD` for its
    /// 00:00 UTC.
    pub fn epoch<'de, D: Deserializer<'de>>(d: D) -> Result<chrono::NaiveDateTime, D::Error> {
        let s = <std::borrow::Cow<'de, str>>::deserialize(d)?;
        super::parse_epoch(&s).map_err(D::Error::custom)
    }
}

#[cfg(test)]
mod names_and_dates_tests {
    use super::*;

    /// Everyday numbers are echoed as written; huge and tiny ones in exponent form, so
    /// that a refusal of 1e-300 is not 300 characters long.
    #[test]
    fn a_refused_number_is_echoed_short() {
        assert_eq!(ShownNumber(35.1).to_string(), "35.1");
        assert_eq!(ShownNumber(-0.5).to_string(), "-0.5");
        assert_eq!(ShownNumber(0.0).to_string(), "0");
        assert_eq!(ShownNumber(1e-300).to_string(), "1e-300");
        assert_eq!(ShownNumber(-2.5e300).to_string(), "-2.5e300");
        assert_eq!(ShownNumber(f64::NAN).to_string(), "NaN");
    }

    #[test]
    fn international_designators_are_launch_year_number_and_piece() {
        for ok in [
            "1993-009B",
            "1998-060A",
            "1957-001B",
            "1998-067ABC",
            "2100-999Z",
        ] {
            assert!(is_valid_international_designator(ok), "{ok}");
        }
        for bad in [
            "",
            "93009B",
            "93009B  ",
            "1993-009",
            "1993-09B",
            "1993-0090B",
            "1993-009b",
            "1993-000A",
            "1956-001A",
            "2101-001A",
            "1993-009ABCD",
            "1993_009B",
            " 1993-009B",
            "1993-009B ",
            "１993-009B",
        ] {
            assert!(!is_valid_international_designator(bad), "{bad}");
        }
    }

    #[test]
    fn satellite_names_follow_the_pattern() {
        for ok in [
            "SCD1",
            "SCD2",
            "a",
            "CBERS-4A",
            "x_1",
            "COM0",
            "CONSAT",
            "A2345678901234567890123456789012",
        ] {
            assert!(is_valid_satellite_name(ok), "{ok}");
        }
        for bad in [
            "",
            ".",
            "..",
            "...",
            "-",
            "_x",
            "a/b",
            "a\\b",
            "a.b",
            "CON",
            "con",
            "Nul",
            "COM1",
            "lpt9",
            "A23456789012345678901234567890123",
            "SCD 1",
            "é",
        ] {
            assert!(!is_valid_satellite_name(bad), "{bad}");
        }
    }

    #[test]
    fn dates_are_exactly_yyyy_mm_dd_within_the_span() {
        assert_eq!(
            parse_date("1993-08-05"),
            Ok(NaiveDate::from_ymd_opt(1993, 8, 5).unwrap())
        );
        assert!(parse_date("1900-01-01").is_ok());
        assert!(parse_date("2100-12-31").is_ok());
        for bad in [
            " 1993-08-05",
            "1993-08-05 ",
            "1993-8-6",
            "+1993-08-07",
            "+10000-01-01",
            "-0001-01-01",
            "19930805",
            "1993/08/05",
            "",
            "１９９３-08-05",
        ] {
            assert!(
                matches!(parse_date(bad), Err(DateError::Format { .. })),
                "{bad}"
            );
        }
        assert!(matches!(
            parse_date("1993-02-30"),
            Err(DateError::NoSuchDay { .. })
        ));
        for out in ["0000-01-01", "1899-12-31", "2101-01-01", "3000-01-01"] {
            assert!(
                matches!(parse_date(out), Err(DateError::OutOfSpan { .. })),
                "{out}"
            );
        }
        let msg = parse_date("1993-8-6").unwrap_err().to_string();
        assert!(
            msg.contains("YYYY-MM-DD") && !msg.contains("premature"),
            "{msg}"
        );
    }

    #[test]
    fn date_times_are_strict_too() {
        assert!(parse_date_time("1993-08-31T00:00:00").is_ok());
        assert!(parse_date_time("1993-08-31T12:34:56.5").is_ok());
        for bad in [
            "1993-08-31",
            "1993-08-31T0:00:00",
            "1993-08-31 00:00:00",
            "+1993-08-31T00:00:00",
            "1993-08-31T24:00:00",
            "3000-01-01T00:00:00",
        ] {
            assert!(parse_date_time(bad).is_err(), "{bad}");
        }
    }

    fn utc(text: &str) -> chrono::NaiveDateTime {
        chrono::NaiveDateTime::parse_from_str(text, "%Y-%m-%dT%H:%M:%S%.f").unwrap()
    }

    /// RFC 3339 §5.6 `date-time`: `Z` is UTC, a numeric offset is local time − UTC.
    #[test]
    fn rfc3339_epochs_are_converted_to_utc() {
        for (text, expected) in [
            ("1993-08-31T00:00:00Z", "1993-08-31T00:00:00"),
            ("1993-08-31t00:00:00z", "1993-08-31T00:00:00"),
            ("1993-08-31T02:00:00+02:00", "1993-08-31T00:00:00"),
            ("1993-08-30T21:00:00-03:00", "1993-08-31T00:00:00"),
            ("1993-08-31T00:00:00.25+00:00", "1993-08-31T00:00:00.25"),
            ("1993-08-31T00:00:00-00:00", "1993-08-31T00:00:00"),
            ("2002-03-12T06:30:00+05:45", "2002-03-12T00:45:00"),
            ("2001-01-01T01:00:00+02:00", "2000-12-31T23:00:00"),
        ] {
            assert_eq!(parse_date_time(text), Ok(utc(expected)), "{text}");
            assert_eq!(parse_epoch(text), Ok(utc(expected)), "{text}");
        }
    }

    #[test]
    fn epochs_accept_a_day_and_refuse_junk() {
        assert_eq!(parse_epoch("1993-08-31"), Ok(utc("1993-08-31T00:00:00")));
        assert_eq!(
            parse_epoch("1993-08-31T06:00:00"),
            Ok(utc("1993-08-31T06:00:00"))
        );
        for bad in [
            "",
            "yesterday",
            "1993-08-31T00:00:00+2:00",
            "1993-08-31T00:00:00+02",
            "1993-08-31T00:00:00+0200",
            "1993-08-31T00:00:00+24:00",
            "1993-08-31T00:00:00+02:60",
            "1993-08-31T00:00:00ZZ",
            "1993-08-31T00:00:00 Z",
            "1993-08-31T00:00Z",
            "1993-08-31Z",
            "1993-08-31T00:00:00.Z",
            "2100-12-31T23:00:00-02:00", // 2101-01-01 in UTC
            "1900-01-01T00:30:00+01:00", // 1899-12-31 in UTC
            "1993-02-30T00:00:00Z",
        ] {
            assert!(parse_epoch(bad).is_err(), "{bad:?}");
        }
    }
}
