//! The data shipped with spinaxis in `data/`, embedded at compile time.
//!
//! A fresh checkout (or a container with no database) can predict from these alone: the
//! CLI reads them directly, and the service loads them into its database on first start.
//! Every file names its source in its header; `data/SOURCES.md` lists them all.
//!
//! - [`satellites`] / [`satellite`]: SCD1 and SCD2 parameters (`data/satellites.json`);
//! - [`records`]: the daily CCS/INPE records of seed 001 Tables 1 and 2
//!   (`data/scd1_records.csv`, `data/scd2_records.csv`);
//! - [`space_weather`]: approximate TD88 inputs for the two record spans
//!   (`data/space_weather.csv`);
//! - [`attitude_preset`]: the initial spin axis and rate of the numerical propagator's
//!   presets (`data/simulation_presets.json`).
//!
//! The parsers ([`parse_satellites_json`], [`parse_records_csv`],
//! [`parse_space_weather_csv`]) are public so that imports of operator files use exactly
//! the same format and checks. CSV files may carry `#` comment lines anywhere.

use crate::domain::{DailyRecord, OrbitalElementsDeg, Satellite, SpaceWeatherPeriod};
use chrono::NaiveDate;
use serde::Deserialize;
use thiserror::Error;

/// `data/satellites.json`.
pub const SATELLITES_JSON: &str = include_str!("../data/satellites.json");
/// `data/scd1_records.csv` (seed 001 Table 1).
pub const SCD1_RECORDS_CSV: &str = include_str!("../data/scd1_records.csv");
/// `data/scd2_records.csv` (seed 001 Table 2, manoeuvre days of ERRATA 17).
pub const SCD2_RECORDS_CSV: &str = include_str!("../data/scd2_records.csv");
/// `data/space_weather.csv`.
pub const SPACE_WEATHER_CSV: &str = include_str!("../data/space_weather.csv");
/// `data/simulation_presets.json` (seed 000 Table 01; ERRATA 7).
pub const SIMULATION_PRESETS_JSON: &str = include_str!("../data/simulation_presets.json");

/// Errors reading bundled or imported data.
#[derive(Debug, Error)]
pub enum DataError {
    /// No bundled data for this satellite name.
    #[error("unknown satellite {name:?} (bundled: {known})")]
    UnknownSatellite {
        /// The name asked for.
        name: String,
        /// Comma-separated bundled names.
        known: String,
    },
    /// No bundled initial-attitude preset of this name for this satellite.
    #[error("no initial-attitude preset {preset:?} for satellite {satellite:?} (known: {known})")]
    UnknownPreset {
        /// The satellite asked for.
        satellite: String,
        /// The preset asked for.
        preset: String,
        /// Comma-separated satellites that have presets.
        known: String,
    },
    /// A CSV file could not be read (syntax, a missing column, a value of the wrong type).
    #[error("{file}: {source}")]
    Csv {
        /// The file (or "input") being read.
        file: String,
        /// The csv error (it carries the line number).
        #[source]
        source: csv::Error,
    },
    /// A JSON file could not be parsed.
    #[error("{file}: {source}")]
    Json {
        /// The file (or "input") being read.
        file: String,
        /// The serde_json error (it carries line and column).
        #[source]
        source: serde_json::Error,
    },
    /// A row parsed but its values are not acceptable.
    #[error("{file} line {line}: {reason}")]
    Invalid {
        /// The file (or "input") being read.
        file: String,
        /// 1-based line number in the file (0 when not known).
        line: u64,
        /// What is wrong, with the offending value and its unit.
        reason: String,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SatellitesFile {
    #[allow(dead_code)]
    source: String,
    #[allow(dead_code)]
    #[serde(default)]
    notes: Vec<String>,
    satellites: Vec<Satellite>,
}

/// Parses a satellites file: `{"source": "...", "notes": [...], "satellites": [Satellite...]}`
/// and checks every satellite with [`validate_satellite`].
pub fn parse_satellites_json(file: &str, text: &str) -> Result<Vec<Satellite>, DataError> {
    let parsed: SatellitesFile = serde_json::from_str(text).map_err(|source| DataError::Json {
        file: file.to_string(),
        source,
    })?;
    for s in &parsed.satellites {
        validate_satellite(s).map_err(|reason| DataError::Invalid {
            file: file.to_string(),
            line: 0,
            reason,
        })?;
    }
    Ok(parsed.satellites)
}

/// Checks a satellite's parameters are physically meaningful; the error names the field,
/// the value and its unit.
pub fn validate_satellite(s: &Satellite) -> Result<(), String> {
    let name = &s.name;
    if name.trim().is_empty() {
        return Err("satellite name is empty".into());
    }
    if s.inertia_kg_m2.iter().any(|&i| !(i.is_finite() && i > 0.0)) {
        return Err(format!(
            "{name}: inertia_kg_m2 {:?} must be positive kg·m²",
            s.inertia_kg_m2
        ));
    }
    if s.static_margin_m.iter().any(|m| !m.is_finite()) {
        return Err(format!(
            "{name}: static_margin_m {:?} not finite",
            s.static_margin_m
        ));
    }
    if !(s.cross_section_m2.is_finite() && s.cross_section_m2 > 0.0) {
        return Err(format!(
            "{name}: cross_section_m2 {} must be > 0 m²",
            s.cross_section_m2
        ));
    }
    if !(s.drag_coefficient.is_finite() && s.drag_coefficient > 0.0) {
        return Err(format!(
            "{name}: drag_coefficient {} must be > 0",
            s.drag_coefficient
        ));
    }
    if !(s.sun_aspect_min_deg.is_finite()
        && s.sun_aspect_max_deg.is_finite()
        && 0.0 <= s.sun_aspect_min_deg
        && s.sun_aspect_min_deg < s.sun_aspect_max_deg
        && s.sun_aspect_max_deg <= 180.0)
    {
        return Err(format!(
            "{name}: sun-aspect band {}..{} deg must satisfy 0 <= min < max <= 180",
            s.sun_aspect_min_deg, s.sun_aspect_max_deg
        ));
    }
    if !(s.pointing_tolerance_deg.is_finite() && s.pointing_tolerance_deg > 0.0) {
        return Err(format!(
            "{name}: pointing_tolerance_deg {} must be > 0 deg",
            s.pointing_tolerance_deg
        ));
    }
    if !(s.spin_rate_tolerance_rpm.is_finite() && s.spin_rate_tolerance_rpm > 0.0) {
        return Err(format!(
            "{name}: spin_rate_tolerance_rpm {} must be > 0 rpm",
            s.spin_rate_tolerance_rpm
        ));
    }
    validate_elements(&s.reference_elements).map_err(|r| format!("{name}: reference_elements: {r}"))
}

fn validate_elements(el: &OrbitalElementsDeg) -> Result<(), String> {
    let all = [
        el.a_m,
        el.e,
        el.i_deg,
        el.raan_deg,
        el.argp_deg,
        el.mean_anomaly_deg,
    ];
    if all.iter().any(|x| !x.is_finite()) {
        return Err("non-finite orbital element".into());
    }
    if !(0.0..1.0).contains(&el.e) {
        return Err(format!("eccentricity {} outside [0, 1)", el.e));
    }
    if el.a_m * (1.0 - el.e) <= crate::physics::orbit::R_EARTH_M {
        return Err(format!(
            "perigee radius {} m inside the Earth",
            el.a_m * (1.0 - el.e)
        ));
    }
    if !(0.0..=180.0).contains(&el.i_deg) {
        return Err(format!("inclination {} deg outside [0, 180]", el.i_deg));
    }
    Ok(())
}

/// One CSV row of a records file: `date, alpha_deg, delta_deg, w_rpm, sun_aspect_deg,
/// a_m, e, i_deg, raan_deg, argp_deg, mean_anomaly_deg, attitude_manoeuvre`. The element
/// columns are either all empty or all present; `sun_aspect_deg` may be empty.
#[derive(Deserialize)]
struct RecordRow {
    date: NaiveDate,
    alpha_deg: f64,
    delta_deg: f64,
    w_rpm: f64,
    sun_aspect_deg: Option<f64>,
    a_m: Option<f64>,
    e: Option<f64>,
    i_deg: Option<f64>,
    raan_deg: Option<f64>,
    argp_deg: Option<f64>,
    mean_anomaly_deg: Option<f64>,
    attitude_manoeuvre: bool,
}

/// Reads `#`-commented CSV with a header row into `T`s, each with its 1-based line number.
fn read_csv<T: serde::de::DeserializeOwned>(
    file: &str,
    text: &str,
) -> Result<Vec<(u64, T)>, DataError> {
    let csv_err = |source| DataError::Csv {
        file: file.to_string(),
        source,
    };
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let headers = reader.headers().map_err(csv_err)?.clone();
    let mut out = Vec::new();
    for record in reader.records() {
        let record = record.map_err(csv_err)?;
        let line = record.position().map_or(0, csv::Position::line);
        out.push((line, record.deserialize(Some(&headers)).map_err(csv_err)?));
    }
    Ok(out)
}

/// Parses a records CSV (format of `data/scd1_records.csv`) into chronological records.
///
/// Checks: α in [0, 360) deg, δ in [−90, 90] deg, W > 0 rpm, θ' in [0, 180] deg when
/// present, element columns all-or-none and valid, dates strictly increasing.
pub fn parse_records_csv(file: &str, text: &str) -> Result<Vec<DailyRecord>, DataError> {
    let mut out: Vec<DailyRecord> = Vec::new();
    for (line, row) in read_csv::<RecordRow>(file, text)? {
        let invalid = |reason: String| DataError::Invalid {
            file: file.to_string(),
            line,
            reason,
        };
        let record = record_from_row(row).map_err(invalid)?;
        if let Some(prev) = out.last()
            && record.date <= prev.date
        {
            return Err(invalid(format!(
                "date {} not after the previous record's {}",
                record.date, prev.date
            )));
        }
        out.push(record);
    }
    Ok(out)
}

fn record_from_row(row: RecordRow) -> Result<DailyRecord, String> {
    if !(row.alpha_deg.is_finite() && (0.0..360.0).contains(&row.alpha_deg)) {
        return Err(format!("alpha_deg {} outside [0, 360) deg", row.alpha_deg));
    }
    if !(row.delta_deg.is_finite() && (-90.0..=90.0).contains(&row.delta_deg)) {
        return Err(format!("delta_deg {} outside [-90, 90] deg", row.delta_deg));
    }
    if !(row.w_rpm.is_finite() && row.w_rpm > 0.0) {
        return Err(format!("w_rpm {} must be > 0 rpm", row.w_rpm));
    }
    if let Some(t) = row.sun_aspect_deg
        && !(t.is_finite() && (0.0..=180.0).contains(&t))
    {
        return Err(format!("sun_aspect_deg {t} outside [0, 180] deg"));
    }
    let parts = [
        row.a_m,
        row.e,
        row.i_deg,
        row.raan_deg,
        row.argp_deg,
        row.mean_anomaly_deg,
    ];
    let elements = match parts {
        [
            Some(a_m),
            Some(e),
            Some(i_deg),
            Some(raan_deg),
            Some(argp_deg),
            Some(mean_anomaly_deg),
        ] => {
            let el = OrbitalElementsDeg {
                a_m,
                e,
                i_deg,
                raan_deg,
                argp_deg,
                mean_anomaly_deg,
            };
            validate_elements(&el)?;
            Some(el)
        }
        [None, None, None, None, None, None] => None,
        _ => return Err("orbital element columns must be all present or all empty".into()),
    };
    Ok(DailyRecord {
        date: row.date,
        alpha_deg: row.alpha_deg,
        delta_deg: row.delta_deg,
        w_rpm: row.w_rpm,
        sun_aspect_deg: row.sun_aspect_deg,
        elements,
        attitude_manoeuvre: row.attitude_manoeuvre,
    })
}

/// Parses a space-weather CSV (`from, to, f107_sfu, f107_81d_sfu, kp`). Checks: from ≤ to,
/// fluxes in (0, 1000) sfu, Kp in [0, 9], spans in order and not overlapping.
pub fn parse_space_weather_csv(
    file: &str,
    text: &str,
) -> Result<Vec<SpaceWeatherPeriod>, DataError> {
    let mut out: Vec<SpaceWeatherPeriod> = Vec::new();
    for (line, p) in read_csv::<SpaceWeatherPeriod>(file, text)? {
        let invalid = |reason: String| DataError::Invalid {
            file: file.to_string(),
            line,
            reason,
        };
        if p.from > p.to {
            return Err(invalid(format!(
                "span {}..{} ends before it starts",
                p.from, p.to
            )));
        }
        for (name, v) in [("f107_sfu", p.f107_sfu), ("f107_81d_sfu", p.f107_81d_sfu)] {
            if !(v.is_finite() && v > 0.0 && v < 1000.0) {
                return Err(invalid(format!("{name} {v} outside (0, 1000) sfu")));
            }
        }
        if !(p.kp.is_finite() && (0.0..=9.0).contains(&p.kp)) {
            return Err(invalid(format!("kp {} outside [0, 9]", p.kp)));
        }
        if let Some(prev) = out.last()
            && p.from <= prev.to
        {
            return Err(invalid(format!(
                "span starting {} overlaps the previous one ending {}",
                p.from, prev.to
            )));
        }
        out.push(p);
    }
    Ok(out)
}

/// The bundled satellites (SCD1, SCD2), from `data/satellites.json`.
pub fn satellites() -> Result<Vec<Satellite>, DataError> {
    parse_satellites_json("data/satellites.json", SATELLITES_JSON)
}

/// One bundled satellite by name (case-insensitive).
pub fn satellite(name: &str) -> Result<Satellite, DataError> {
    let all = satellites()?;
    let known = all
        .iter()
        .map(|s| s.name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    all.iter()
        .find(|s| s.name.eq_ignore_ascii_case(name))
        .cloned()
        .ok_or_else(|| DataError::UnknownSatellite {
            name: name.to_string(),
            known,
        })
}

/// The bundled daily records of a satellite (case-insensitive name), chronological.
pub fn records(satellite_name: &str) -> Result<Vec<DailyRecord>, DataError> {
    match satellite_name.to_ascii_uppercase().as_str() {
        "SCD1" => parse_records_csv("data/scd1_records.csv", SCD1_RECORDS_CSV),
        "SCD2" => parse_records_csv("data/scd2_records.csv", SCD2_RECORDS_CSV),
        _ => Err(DataError::UnknownSatellite {
            name: satellite_name.to_string(),
            known: "SCD1, SCD2".into(),
        }),
    }
}

/// The bundled space-weather spans (approximate; see `data/space_weather.csv`).
pub fn space_weather() -> Result<Vec<SpaceWeatherPeriod>, DataError> {
    parse_space_weather_csv("data/space_weather.csv", SPACE_WEATHER_CSV)
}

/// An initial spin axis and rate of the numerical propagator, as its source prints it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudePreset {
    /// Spin-axis right ascension α (deg).
    pub alpha_deg: f64,
    /// Spin-axis declination δ (deg).
    pub delta_deg: f64,
    /// Spin rate (rpm), when the source prints it in rpm.
    pub spin_rate_rpm: Option<f64>,
    /// Spin rate (rad/s), when the source prints it in rad/s.
    pub spin_rate_rad_s: Option<f64>,
}

impl AttitudePreset {
    /// The spin rate (rad/s), converted once from rpm where the source gives rpm.
    pub fn spin_rate_rad_s(&self) -> f64 {
        match (self.spin_rate_rad_s, self.spin_rate_rpm) {
            (Some(w), _) => w,
            (None, Some(rpm)) => crate::units::rad_s_from_rpm(rpm),
            (None, None) => f64::NAN,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PresetEntry {
    satellite: String,
    preset: String,
    alpha_deg: f64,
    delta_deg: f64,
    #[serde(default)]
    spin_rate_rpm: Option<f64>,
    #[serde(default)]
    spin_rate_rad_s: Option<f64>,
}

impl PresetEntry {
    fn attitude(&self) -> AttitudePreset {
        AttitudePreset {
            alpha_deg: self.alpha_deg,
            delta_deg: self.delta_deg,
            spin_rate_rpm: self.spin_rate_rpm,
            spin_rate_rad_s: self.spin_rate_rad_s,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PresetsFile {
    #[allow(dead_code)]
    source: String,
    presets: Vec<PresetEntry>,
}

/// The bundled initial attitude `preset` (`table01`, `seed_tables`) of a satellite
/// (case-insensitive name), from `data/simulation_presets.json`.
pub fn attitude_preset(satellite: &str, preset: &str) -> Result<AttitudePreset, DataError> {
    let file = "data/simulation_presets.json";
    let parsed: PresetsFile =
        serde_json::from_str(SIMULATION_PRESETS_JSON).map_err(|source| DataError::Json {
            file: file.to_string(),
            source,
        })?;
    let found = parsed
        .presets
        .iter()
        .find(|p| p.satellite.eq_ignore_ascii_case(satellite) && p.preset == preset);
    match found {
        Some(p) if p.spin_rate_rpm.is_some() != p.spin_rate_rad_s.is_some() => Ok(p.attitude()),
        Some(_) => Err(DataError::Invalid {
            file: file.to_string(),
            line: 0,
            reason: format!(
                "preset {preset:?} of {satellite:?} needs exactly one of spin_rate_rpm, spin_rate_rad_s"
            ),
        }),
        None => {
            let mut known: Vec<&str> = parsed
                .presets
                .iter()
                .map(|p| p.satellite.as_str())
                .collect();
            known.dedup();
            Err(DataError::UnknownPreset {
                satellite: satellite.to_string(),
                preset: preset.to_string(),
                known: known.join(", "),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_satellites_match_seed000_table01() {
        let sats = satellites().unwrap();
        assert_eq!(sats.len(), 2);
        let scd1 = satellite("scd1").unwrap();
        assert_eq!(scd1.inertia_kg_m2, [11.06, 10.67, 13.0]);
        assert_eq!(scd1.norad_id, Some(22490));
        assert_eq!(scd1.reference_elements.a_m, 7_139_606.13);
        assert_eq!(scd1.reference_epoch.to_string(), "1993-08-31 00:00:00");
        let scd2 = satellite("SCD2").unwrap();
        // ERRATA 6: |P| for SCD2.
        assert_eq!(scd2.eddy_coefficient_m4_ohm, 326.68);
        assert_eq!(
            (scd2.sun_aspect_min_deg, scd2.sun_aspect_max_deg),
            (80.0, 100.0)
        );
        assert_eq!(scd2.norad_id, Some(25504));
        assert!(matches!(
            satellite("SCD3"),
            Err(DataError::UnknownSatellite { .. })
        ));
    }

    #[test]
    fn bundled_records_are_seed001_tables_1_and_2() {
        let r1 = records("SCD1").unwrap();
        assert_eq!(r1.len(), 40);
        assert_eq!(r1[0].date, NaiveDate::from_ymd_opt(1993, 7, 24).unwrap());
        assert_eq!(
            (r1[0].alpha_deg, r1[0].delta_deg, r1[0].w_rpm),
            (234.1, 77.3, 90.81)
        );
        assert_eq!(r1[39].date, NaiveDate::from_ymd_opt(1993, 9, 1).unwrap());
        assert!(
            r1.iter()
                .all(|r| !r.attitude_manoeuvre && r.elements.is_none())
        );
        let r2 = records("scd2").unwrap();
        assert_eq!(r2.len(), 40);
        assert_eq!(r2[39].sun_aspect_deg, Some(89.8643));
        let manoeuvres: Vec<String> = r2
            .iter()
            .filter(|r| r.attitude_manoeuvre)
            .map(|r| r.date.to_string())
            .collect();
        assert_eq!(
            manoeuvres,
            [
                "2002-02-05",
                "2002-02-12",
                "2002-02-24",
                "2002-03-01",
                "2002-03-05"
            ]
        );
    }

    #[test]
    fn bundled_space_weather_covers_both_record_spans() {
        let sw = space_weather().unwrap();
        for d in ["1993-07-24", "1993-09-08", "2002-02-01", "2002-03-19"] {
            let d: NaiveDate = d.parse().unwrap();
            assert!(sw.iter().any(|p| p.from <= d && d <= p.to), "{d}");
        }
    }

    const HEADER: &str = "date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg,a_m,e,i_deg,raan_deg,argp_deg,mean_anomaly_deg,attitude_manoeuvre\n";

    #[test]
    fn records_parser_rejects_bad_rows_with_line_numbers() {
        let ok = format!(
            "# c\n{HEADER}2002-02-01,281.72,62.74,34.57,,7133368.57,0.00178,24.994,209.0,339.8,0,true\n"
        );
        let r = parse_records_csv("t", &ok).unwrap();
        assert!(
            r[0].elements.is_some() && r[0].sun_aspect_deg.is_none() && r[0].attitude_manoeuvre
        );

        let cases = [
            ("2002-02-01,361,62.74,34.57,,,,,,,,false\n", "alpha_deg"),
            ("2002-02-01,281,92,34.57,,,,,,,,false\n", "delta_deg"),
            ("2002-02-01,281,62,0,,,,,,,,false\n", "w_rpm"),
            (
                "2002-02-01,281,62,34,,7133368.57,,,,,,false\n",
                "all present",
            ),
            (
                "2002-02-02,281,62,34,,,,,,,,false\n2002-02-02,281,62,34,,,,,,,,false\n",
                "not after",
            ),
        ];
        for (rows, needle) in cases {
            let err = parse_records_csv("t", &format!("{HEADER}{rows}")).unwrap_err();
            assert!(
                matches!(err, DataError::Invalid { line, .. } if line >= 2),
                "{err}"
            );
            assert!(err.to_string().contains(needle), "{err}");
        }
        let bad_date =
            parse_records_csv("t", &format!("{HEADER}2002-13-01,281,62,34,,,,,,,,false\n"));
        assert!(matches!(bad_date, Err(DataError::Csv { .. })));
    }

    #[test]
    fn space_weather_parser_rejects_overlaps_and_ranges() {
        let h = "from,to,f107_sfu,f107_81d_sfu,kp\n";
        let overlap =
            format!("{h}2002-02-01,2002-02-28,200,200,2\n2002-02-15,2002-03-01,200,200,2\n");
        assert!(
            parse_space_weather_csv("t", &overlap)
                .unwrap_err()
                .to_string()
                .contains("overlaps")
        );
        let kp = format!("{h}2002-02-01,2002-02-28,200,200,11\n");
        assert!(
            parse_space_weather_csv("t", &kp)
                .unwrap_err()
                .to_string()
                .contains("kp")
        );
    }
}
