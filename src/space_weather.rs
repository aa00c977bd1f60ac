//! The daily space-weather file in CelesTrak's `SW-All.csv` layout (Vallado & Kelso,
//! "Earth Orientation Parameter and Space Weather Data for Flight Operations", AAS
//! 13-518, 2013) read into the TD88 inputs of seed 001 §2.6 (eqs. 44–46): the daily F10.7,
//! its 81-day mean and Kp.
//!
//! Columns: `DATE, BSRT, ND, KP1..KP8, KP_SUM, AP1..AP8, AP_AVG, CP, C9, ISN, F10.7_OBS,
//! F10.7_ADJ, F10.7_DATA_TYPE, F10.7_OBS_CENTER81, F10.7_OBS_LAST81, F10.7_ADJ_CENTER81,
//! F10.7_ADJ_LAST81`. Which are used, and why:
//! - **F10.7 = `F10.7_OBS`**, the flux observed at the Earth, not `F10.7_ADJ` (scaled
//!   to 1 AU): the thermosphere heats with the flux it receives, and the thermosphere
//!   models of this family (Jacchia 1971, TD88, MSIS) are fitted to the observed flux.
//! - **81-day mean = `F10.7_OBS_CENTER81`**, the centred mean of the observed flux
//!   (seed 001's F̄10.7 is the 81-day mean centred on the day, as Jacchia's).
//! - **Kp = (KP1 + … + KP8)/80**: the file gives the eight 3-hourly Kp in tenths
//!   (33 = 3⅓ = 3+); TD88 takes one daily Kp, the mean of the day's eight values.
//!
//! The file's last rows are predictions (`F10.7_DATA_TYPE` `PRD` daily, `PRM` monthly)
//! without Kp: a predicted row lacking a value is skipped, not refused. Every other row
//! must be complete; the first fault names its row (1-based, the header not counted) and
//! column.

use chrono::NaiveDate;

use crate::domain::SpaceWeatherPeriod;

/// Largest F10.7 accepted (sfu, exclusive); the highest ever observed is ≈ 460 sfu.
pub const MAX_F107_SFU: f64 = 1000.0;
/// Largest planetary index Kp (the scale ends at 9).
pub const MAX_KP: f64 = 9.0;

/// The check of one F10.7 value (sfu): finite, in (0, [`MAX_F107_SFU`]).
pub fn check_f107_sfu(x: f64) -> Result<(), String> {
    if x.is_finite() && x > 0.0 && x < MAX_F107_SFU {
        Ok(())
    } else {
        Err(format!("{x} is outside (0, {MAX_F107_SFU}) sfu"))
    }
}

/// The checks of one day's TD88 inputs — the daily F10.7 and its 81-day mean (sfu) and the
/// daily Kp in [0, [`MAX_KP`]] — as (field, reason) for each value refused, named as in the
/// API's space-weather JSON. Every place that takes a day's values (the API's import and
/// override, the bundled file) checks them here.
pub fn check_day(f107_sfu: f64, f107_81d_sfu: f64, kp: f64) -> Vec<(&'static str, String)> {
    let mut refused: Vec<(&'static str, String)> =
        [("f107_sfu", f107_sfu), ("f107_81d_sfu", f107_81d_sfu)]
            .into_iter()
            .filter_map(|(field, x)| check_f107_sfu(x).err().map(|why| (field, why)))
            .collect();
    if !(kp.is_finite() && (0.0..=MAX_KP).contains(&kp)) {
        refused.push(("kp", format!("{kp} is outside [0, {MAX_KP}]")));
    }
    refused
}

/// Columns the import reads.
const DATE: &str = "DATE";
const KP: [&str; 8] = ["KP1", "KP2", "KP3", "KP4", "KP5", "KP6", "KP7", "KP8"];
const F107_OBS: &str = "F10.7_OBS";
const F107_OBS_CENTER81: &str = "F10.7_OBS_CENTER81";
const F107_DATA_TYPE: &str = "F10.7_DATA_TYPE";

/// Why a space-weather file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpaceWeatherCsvError {
    /// A column the import needs is not in the header.
    #[error("the header has no column {column}")]
    MissingColumn {
        /// The column.
        column: &'static str,
    },
    /// A value is missing, malformed or out of range.
    #[error("row {row}, column {column}: {message}")]
    Value {
        /// 1-based data row (the header not counted).
        row: usize,
        /// The column.
        column: String,
        /// What is wrong.
        message: String,
    },
    /// The text is not CSV.
    #[error("row {row}: {message}")]
    Csv {
        /// 1-based data row.
        row: usize,
        /// The reader's complaint.
        message: String,
    },
    /// The file holds no usable day.
    #[error("the file holds no day with observed space weather")]
    Empty,
}

/// The days of a file and how many predicted rows were skipped.
#[derive(Debug, Clone, PartialEq)]
pub struct SpaceWeatherFile {
    /// One period per day (`from == to`), by date as in the file.
    pub days: Vec<SpaceWeatherPeriod>,
    /// Predicted rows (`PRD`, `PRM`) skipped for a missing value.
    pub skipped_predicted: usize,
}

/// Reads a file in the layout above.
pub fn parse_celestrak_csv(text: &str) -> Result<SpaceWeatherFile, SpaceWeatherCsvError> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| SpaceWeatherCsvError::Csv {
            row: 0,
            message: e.to_string(),
        })?
        .clone();
    let col = |name: &'static str| {
        header
            .iter()
            .position(|h| h.trim_start_matches('\u{feff}') == name)
            .ok_or(SpaceWeatherCsvError::MissingColumn { column: name })
    };
    let date_col = col(DATE)?;
    let kp_cols = KP.map(col);
    let kp_cols: Vec<usize> = kp_cols.into_iter().collect::<Result<_, _>>()?;
    let f107_col = col(F107_OBS)?;
    let mean_col = col(F107_OBS_CENTER81)?;
    let type_col = header.iter().position(|h| h == F107_DATA_TYPE);
    let mut days = Vec::new();
    let mut skipped_predicted = 0;
    let mut seen = std::collections::HashMap::new();
    for (i, rec) in reader.records().enumerate() {
        let row = i + 1;
        let rec = rec.map_err(|e| SpaceWeatherCsvError::Csv {
            row,
            message: e.to_string(),
        })?;
        let field = |c: usize| rec.get(c).unwrap_or("");
        let bad = |column: &str, message: String| SpaceWeatherCsvError::Value {
            row,
            column: column.to_owned(),
            message,
        };
        let predicted = type_col.is_some_and(|c| matches!(field(c), "PRD" | "PRM"));
        let needed = std::iter::once(f107_col)
            .chain(std::iter::once(mean_col))
            .chain(kp_cols.iter().copied());
        if predicted && needed.clone().any(|c| field(c).is_empty()) {
            skipped_predicted += 1;
            continue;
        }
        let date_text = field(date_col);
        let date: NaiveDate =
            crate::domain::parse_date(date_text).map_err(|e| bad(DATE, e.to_string()))?;
        if let Some(first) = seen.insert(date, row) {
            return Err(bad(
                DATE,
                format!("{date} appears twice (also row {first})"),
            ));
        }
        let number = |c: usize, name: &str| -> Result<f64, SpaceWeatherCsvError> {
            let t = field(c);
            if t.is_empty() {
                return Err(bad(name, "missing".into()));
            }
            t.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(name, format!("'{t}' is not a number")))
        };
        let flux = |c: usize, name: &str| -> Result<f64, SpaceWeatherCsvError> {
            let x = number(c, name)?;
            check_f107_sfu(x).map(|()| x).map_err(|why| bad(name, why))
        };
        let f107_sfu = flux(f107_col, F107_OBS)?;
        let f107_81d_sfu = flux(mean_col, F107_OBS_CENTER81)?;
        let mut kp_tenths = 0.0;
        for (&c, name) in kp_cols.iter().zip(KP) {
            let x = number(c, name)?;
            if !(0.0..=90.0).contains(&x) {
                return Err(bad(name, format!("{x} is outside 0–90 (tenths of Kp)")));
            }
            kp_tenths += x;
        }
        days.push(SpaceWeatherPeriod {
            from: date,
            to: date,
            f107_sfu,
            f107_81d_sfu,
            kp: kp_tenths / 80.0,
        });
    }
    if days.is_empty() {
        return Err(SpaceWeatherCsvError::Empty);
    }
    Ok(SpaceWeatherFile {
        days,
        skipped_predicted,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "DATE,BSRT,ND,KP1,KP2,KP3,KP4,KP5,KP6,KP7,KP8,KP_SUM,AP1,AP2,AP3,AP4,AP5,AP6,AP7,AP8,AP_AVG,CP,C9,ISN,F10.7_OBS,F10.7_ADJ,F10.7_DATA_TYPE,F10.7_OBS_CENTER81,F10.7_OBS_LAST81,F10.7_ADJ_CENTER81,F10.7_ADJ_LAST81";

    /// Kp agreement (the file's tenths are exact).
    const KP_TOL: f64 = 1e-12;

    #[test]
    fn a_days_values_are_refused_each_by_its_field_at_the_bounds() {
        assert!(check_day(70.0, 75.0, 0.0).is_empty());
        assert!(check_day(999.9, 0.1, MAX_KP).is_empty());
        let fields =
            |r: Vec<(&'static str, String)>| r.into_iter().map(|(f, _)| f).collect::<Vec<_>>();
        assert_eq!(fields(check_day(0.0, 75.0, 3.0)), ["f107_sfu"]);
        assert_eq!(fields(check_day(70.0, MAX_F107_SFU, 3.0)), ["f107_81d_sfu"]);
        assert_eq!(fields(check_day(70.0, 75.0, 9.01)), ["kp"]);
        assert_eq!(
            fields(check_day(f64::NAN, f64::INFINITY, -0.1)),
            ["f107_sfu", "f107_81d_sfu", "kp"]
        );
        assert_eq!(
            check_day(1200.0, 75.0, 1.0)[0].1,
            "1200 is outside (0, 1000) sfu"
        );
    }

    #[test]
    fn observed_flux_centred_mean_and_the_daily_mean_kp() {
        let csv = format!(
            "{HEADER}\n\
             1993-08-01,2179,1,27,30,23,20,17,20,23,30,190,12,15,9,7,6,7,9,15,10,0.5,2,40,95.2,92.1,OBS,101.3,103.0,98.0,99.7\n\
             1993-08-02,2179,2,10,10,10,10,10,10,10,10,80,4,4,4,4,4,4,4,4,4,0.1,0,35,94.0,90.9,OBS,101.0,102.8,97.7,99.5\n\
             2030-01-01,,,,,,,,,,,,,,,,,,,,,,,,150.0,150.0,PRM,150.0,150.0,150.0,150.0\n"
        );
        let f = parse_celestrak_csv(&csv).unwrap();
        assert_eq!(f.days.len(), 2);
        assert_eq!(f.skipped_predicted, 1);
        let d = f.days[0];
        assert_eq!((d.f107_sfu, d.f107_81d_sfu), (95.2, 101.3));
        assert!((d.kp - 190.0 / 80.0).abs() < KP_TOL);
        assert!((f.days[1].kp - 1.0).abs() < KP_TOL);
    }

    #[test]
    fn errors_name_the_row_and_column() {
        let row = "1993-08-01,2179,1,27,30,23,20,17,20,23,30,190,12,15,9,7,6,7,9,15,10,0.5,2,40,95.2,92.1,OBS,101.3,103.0,98.0,99.7";
        let e = parse_celestrak_csv(&format!(
            "{HEADER}\n{row}\n{}\n",
            row.replace("1993-08-01", "1993-08-02")
                .replace(",95.2,", ",x,")
        ))
        .unwrap_err();
        assert_eq!(
            e,
            SpaceWeatherCsvError::Value {
                row: 2,
                column: "F10.7_OBS".into(),
                message: "'x' is not a number".into()
            }
        );
        let e = parse_celestrak_csv(&format!("{HEADER}\n{}\n", row.replace(",27,30,", ",27,,")))
            .unwrap_err();
        assert!(
            matches!(&e, SpaceWeatherCsvError::Value { row: 1, column, .. } if column == "KP2"),
            "{e}"
        );
        let e = parse_celestrak_csv(&format!("{HEADER}\n{row}\n{row}\n")).unwrap_err();
        assert!(
            matches!(&e, SpaceWeatherCsvError::Value { row: 2, column, .. } if column == "DATE"),
            "{e}"
        );
        let e = parse_celestrak_csv(&format!(
            "{}\n{row}\n",
            HEADER.replace("F10.7_OBS_CENTER81", "X")
        ))
        .unwrap_err();
        assert_eq!(
            e,
            SpaceWeatherCsvError::MissingColumn {
                column: "F10.7_OBS_CENTER81"
            }
        );
        assert_eq!(
            parse_celestrak_csv(HEADER).unwrap_err(),
            SpaceWeatherCsvError::Empty
        );
    }
}
