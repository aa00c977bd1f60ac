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
//! The records files are read by the one records-CSV parser of [`crate::input`] (the
//! layout the API and the command line read) and the satellites are checked by its
//! satellite checks; [`parse_satellites_json`] and [`parse_space_weather_csv`] read the
//! bundled files' own layouts. CSV files may carry `#` comment lines anywhere.

use crate::domain::{DailyRecord, Satellite, SpaceWeatherPeriod};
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
    #[error(
        "no initial-attitude preset {preset:?} for satellite {satellite:?} (known: {known}); give the initial state instead (--alpha-deg, --delta-deg and --spin-rate-rpm on the command line; alpha_deg, delta_deg and spin_rate_rpm over the API)"
    )]
    UnknownPreset {
        /// The satellite asked for.
        satellite: String,
        /// The preset asked for.
        preset: String,
        /// Comma-separated satellites that have this preset.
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
    /// A records CSV or a satellite was refused by [`crate::input`]; the error names each
    /// offending row and field.
    #[error("{file}: {source}")]
    Input {
        /// The file being read.
        file: String,
        /// The refusal.
        #[source]
        source: crate::input::InputError,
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
/// and checks every satellite with the API's and the command line's checks
/// ([`crate::input::validate_satellite`]).
pub fn parse_satellites_json(file: &str, text: &str) -> Result<Vec<Satellite>, DataError> {
    let parsed: SatellitesFile = serde_json::from_str(text).map_err(|source| DataError::Json {
        file: file.to_string(),
        source,
    })?;
    for s in &parsed.satellites {
        let errors = crate::input::validate_satellite(s);
        if !errors.is_empty() {
            return Err(DataError::Input {
                file: file.to_string(),
                source: crate::input::InputError::Invalid(errors),
            });
        }
    }
    Ok(parsed.satellites)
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

/// Reads a bundled records CSV with the one records-CSV parser
/// ([`crate::input::records_from_csv`], the layout the API and the command line read) and
/// checks that its dates are strictly increasing (the bundled files are chronological).
fn bundled_records_csv(file: &str, text: &str) -> Result<Vec<DailyRecord>, DataError> {
    let records =
        crate::input::records_from_csv(text.as_bytes()).map_err(|source| DataError::Input {
            file: file.to_string(),
            source,
        })?;
    for (i, pair) in records.windows(2).enumerate() {
        if pair[1].date <= pair[0].date {
            return Err(DataError::Invalid {
                file: file.to_string(),
                line: 0,
                reason: format!(
                    "row {}: date {} not after the previous record's {}",
                    i + 2,
                    pair[1].date,
                    pair[0].date
                ),
            });
        }
    }
    Ok(records)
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
        if let Some((field, why)) =
            crate::space_weather::check_day(p.f107_sfu, p.f107_81d_sfu, p.kp)
                .into_iter()
                .next()
        {
            return Err(invalid(format!("{field} {why}")));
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
        "SCD1" => bundled_records_csv("data/scd1_records.csv", SCD1_RECORDS_CSV),
        "SCD2" => bundled_records_csv("data/scd2_records.csv", SCD2_RECORDS_CSV),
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
                .filter(|p| p.preset == preset)
                .map(|p| p.satellite.as_str())
                .collect();
            known.sort_unstable();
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
    use chrono::NaiveDate;

    #[test]
    fn bundled_satellites_match_seed000_table01() {
        let sats = satellites().unwrap();
        assert_eq!(sats.len(), 2);
        let scd1 = satellite("scd1").unwrap();
        assert_eq!(scd1.inertia_kg_m2, [11.06, 10.67, 13.0]);
        assert_eq!(scd1.norad_id, Some(22490));
        assert_eq!(scd1.international_designator.as_deref(), Some("1993-009B"));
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
        assert_eq!(scd2.international_designator.as_deref(), Some("1998-060A"));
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
