//! The records CSV: a header row, then one record per row (`#` starts a comment line).
//! The layout `POST /api/v1/satellites/{name}/records` imports with `text/csv`, the
//! command line's `--records FILE.csv` and the bundled `data/scd*_records.csv`.

use super::check::validate_numbered;
use super::{FieldError, InputError};
use crate::domain::{DailyRecord, OrbitalElementsDeg};
use crate::units::ORBITAL_ELEMENT_FIELDS;

/// The columns a records CSV may have besides the six orbital elements
/// ([`ORBITAL_ELEMENT_FIELDS`], which come all six together or not at all). `date`,
/// `alpha_deg`, `delta_deg` and `w_rpm` are required.
pub const CSV_COLUMNS: &[&str] = &[
    "date",
    "alpha_deg",
    "delta_deg",
    "w_rpm",
    "sun_aspect_deg",
    "attitude_manoeuvre",
];
const CSV_REQUIRED: &[&str] = &["date", "alpha_deg", "delta_deg", "w_rpm"];

/// Parses a records CSV (a header row, then one record per row; `#` starts a comment
/// line). Unknown or missing columns fail the whole file; each bad value is reported
/// with its 1-based data row and column.
pub fn records_from_csv(bytes: &[u8]) -> Result<Vec<DailyRecord>, InputError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        // Every row's length is checked against the header below: the csv reader's own
        // check compares a row with the first row's length, which misleads after a bad row.
        .flexible(true)
        .from_reader(bytes);
    let headers = reader
        .headers()
        .map_err(|e| InputError::CsvHeader(e.to_string()))?
        .clone();
    // A spreadsheet's export in a locale with decimal commas separates its columns with
    // ';': one column whose name holds them all. Said once, rather than as an unknown
    // column and every required one missing.
    if headers.len() == 1 && headers.get(0).is_some_and(|h| h.contains(';')) {
        return Err(InputError::Invalid(vec![FieldError {
            row: None,
            field: None,
            message: "the header separates its columns with ';' (a spreadsheet's export in a locale with decimal commas): export the file with ',' between columns and '.' in numbers".into(),
        }]));
    }
    let mut errors = Vec::new();
    let mut index = std::collections::HashMap::new();
    for (i, h) in headers.iter().enumerate() {
        if h.trim().is_empty() {
            errors.push(FieldError {
                row: None,
                field: Some(format!("column {}", i + 1)),
                message: "a column without a name (a spreadsheet's empty column after the last one): remove it".into(),
            });
        } else if !CSV_COLUMNS.contains(&h) && !ORBITAL_ELEMENT_FIELDS.contains(&h) {
            errors.push(FieldError {
                row: None,
                field: Some(h.to_owned()),
                message: format!(
                    "unknown column '{h}' (known: {}, {})",
                    CSV_COLUMNS.join(", "),
                    ORBITAL_ELEMENT_FIELDS.join(", ")
                ),
            });
        } else if index.insert(h.to_owned(), i).is_some() {
            errors.push(FieldError {
                row: None,
                field: Some(h.to_owned()),
                message: format!("column '{h}' appears twice"),
            });
        }
    }
    for req in CSV_REQUIRED {
        if !index.contains_key(*req) {
            errors.push(FieldError {
                row: None,
                field: Some((*req).to_owned()),
                message: format!("required column '{req}' is missing"),
            });
        }
    }
    let n_elements = ORBITAL_ELEMENT_FIELDS
        .iter()
        .filter(|c| index.contains_key(**c))
        .count();
    if n_elements != 0 && n_elements != ORBITAL_ELEMENT_FIELDS.len() {
        errors.push(FieldError {
            row: None,
            field: Some("a_m".into()),
            message: format!(
                "orbital-element columns come together: {}",
                ORBITAL_ELEMENT_FIELDS.join(", ")
            ),
        });
    }
    if !errors.is_empty() {
        return Err(InputError::Invalid(errors));
    }

    let mut records = Vec::new();
    let mut rows_ok = Vec::new();
    for (i, result) in reader.records().enumerate() {
        let row = i as u64 + 1;
        let rec = match result {
            Ok(r) => r,
            Err(e) => {
                errors.push(FieldError {
                    row: Some(row),
                    field: None,
                    message: format!("unreadable CSV row: {e}"),
                });
                continue;
            }
        };
        if rec.len() != headers.len() {
            errors.push(FieldError {
                row: Some(row),
                field: None,
                message: format!(
                    "{} field{} where the header has {} columns",
                    rec.len(),
                    if rec.len() == 1 { "" } else { "s" },
                    headers.len()
                ),
            });
            continue;
        }
        let get = |col: &str| {
            index
                .get(col)
                .and_then(|&i| rec.get(i))
                .filter(|s| !s.is_empty())
        };
        let mut row_errors = Vec::new();
        let num = |col: &str, errs: &mut Vec<FieldError>| -> Option<f64> {
            let s = get(col)?;
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Some(v),
                // NaN, inf, or a number beyond f64's range (1e400): said as written
                parsed => {
                    let what = if parsed.is_ok() {
                        "a finite number"
                    } else {
                        "a number"
                    };
                    errs.push(FieldError {
                        row: Some(row),
                        field: Some(col.into()),
                        message: format!("'{}' is not {what}", crate::domain::shown(s)),
                    });
                    None
                }
            }
        };
        let date = match get("date") {
            None => {
                row_errors.push(FieldError {
                    row: Some(row),
                    field: Some("date".into()),
                    message: "date is empty".into(),
                });
                None
            }
            Some(s) => match crate::domain::parse_date(s) {
                Ok(d) => Some(d),
                Err(e) => {
                    row_errors.push(FieldError {
                        row: Some(row),
                        field: Some("date".into()),
                        message: e.to_string(),
                    });
                    None
                }
            },
        };
        let required = |col: &str, errs: &mut Vec<FieldError>| -> Option<f64> {
            if get(col).is_none() {
                errs.push(FieldError {
                    row: Some(row),
                    field: Some(col.into()),
                    message: format!("{col} is empty"),
                });
                return None;
            }
            num(col, errs)
        };
        let alpha = required("alpha_deg", &mut row_errors);
        let delta = required("delta_deg", &mut row_errors);
        let w = required("w_rpm", &mut row_errors);
        let sun = num("sun_aspect_deg", &mut row_errors);
        let manoeuvre = match get("attitude_manoeuvre")
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            None | Some("false") | Some("0") | Some("no") => false,
            Some("true") | Some("1") | Some("yes") => true,
            Some(_) => {
                // the value as written, not as lower-cased for the comparison
                let written = get("attitude_manoeuvre").unwrap_or_default();
                row_errors.push(FieldError {
                    row: Some(row),
                    field: Some("attitude_manoeuvre".into()),
                    message: format!(
                        "'{written}' is not a boolean (true, yes or 1; false, no, 0 or empty; any case)"
                    ),
                });
                false
            }
        };
        let parse_errors = row_errors.len();
        let parts = ORBITAL_ELEMENT_FIELDS.map(|c| num(c, &mut row_errors));
        let elements = if row_errors.len() > parse_errors {
            None
        } else {
            OrbitalElementsDeg::from_parts(parts).unwrap_or_else(|e| {
                row_errors.push(FieldError {
                    row: Some(row),
                    field: Some(ORBITAL_ELEMENT_FIELDS[0].into()),
                    message: e.to_string(),
                });
                None
            })
        };
        if let (Some(date), Some(alpha_deg), Some(delta_deg), Some(w_rpm), true) =
            (date, alpha, delta, w, row_errors.is_empty())
        {
            records.push(DailyRecord {
                date,
                alpha_deg,
                delta_deg,
                w_rpm,
                sun_aspect_deg: sun,
                elements,
                attitude_manoeuvre: manoeuvre,
            });
            rows_ok.push(row);
        }
        errors.extend(row_errors);
    }
    // Value checks on the rows that parsed, with their real row numbers.
    let refs: Vec<(u64, &DailyRecord)> = rows_ok.iter().copied().zip(records.iter()).collect();
    errors.extend(validate_numbered(&refs));
    if !errors.is_empty() {
        errors.sort_by_key(|e| e.row);
        return Err(InputError::Invalid(errors));
    }
    Ok(records)
}

/// The records as a records CSV that [`records_from_csv`] reads back unchanged: the
/// bundled layout's header (every column, the elements after `sun_aspect_deg`), one row
/// per record, each number in the shortest text that parses to the same `f64`, an absent
/// θ' or absent elements as empty cells.
pub fn records_to_csv(records: &[DailyRecord]) -> String {
    let mut out = String::from("date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg,");
    out.push_str(&ORBITAL_ELEMENT_FIELDS.join(","));
    out.push_str(",attitude_manoeuvre\n");
    for r in records {
        let sun = r.sun_aspect_deg.map(|x| x.to_string()).unwrap_or_default();
        let elements = match &r.elements {
            Some(e) => [
                e.a_m,
                e.e,
                e.i_deg,
                e.raan_deg,
                e.argp_deg,
                e.mean_anomaly_deg,
            ]
            .map(|x| x.to_string())
            .join(","),
            None => ",".repeat(ORBITAL_ELEMENT_FIELDS.len() - 1),
        };
        out.push_str(&format!(
            "{},{},{},{},{sun},{elements},{}\n",
            r.date, r.alpha_deg, r.delta_deg, r.w_rpm, r.attitude_manoeuvre
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A spreadsheet's export with ';' separators, or with an empty column after the last,
    /// is refused saying so once, not as unknown and missing columns.
    #[test]
    fn a_spreadsheets_separators_and_empty_columns_are_named() {
        let semicolons = b"date;alpha_deg;delta_deg;w_rpm\n1993-08-01;276,4;77,5;86,0\n";
        let Err(InputError::Invalid(errors)) = records_from_csv(semicolons) else {
            panic!("refused");
        };
        assert_eq!(errors.len(), 1, "{errors:?}");
        assert!(
            errors[0].message.contains("separates its columns with ';'"),
            "{errors:?}"
        );
        let trailing = b"date,alpha_deg,delta_deg,w_rpm,,\n1993-08-01,276.4,77.5,86.0,,\n";
        let Err(InputError::Invalid(errors)) = records_from_csv(trailing) else {
            panic!("refused");
        };
        let fields: Vec<Option<&str>> = errors.iter().map(|e| e.field.as_deref()).collect();
        assert_eq!(fields, [Some("column 5"), Some("column 6")], "{errors:?}");
        assert!(
            errors[0].message.contains("a column without a name"),
            "{errors:?}"
        );
    }

    /// A refused value is said as the operator wrote it.
    #[test]
    fn a_refused_value_is_quoted_as_written() {
        let csv = b"date,alpha_deg,delta_deg,w_rpm,attitude_manoeuvre\n\
            1993-08-01,1e400,77.0,86.0,Y\n";
        let Err(InputError::Invalid(errors)) = records_from_csv(csv) else {
            panic!("the row is refused");
        };
        let said: Vec<&str> = errors.iter().map(|e| e.message.as_str()).collect();
        assert!(said.contains(&"'1e400' is not a finite number"), "{said:?}");
        assert!(
            said.iter().any(|m| m.starts_with("'Y' is not a boolean")),
            "{said:?}"
        );
    }

    /// A row's field count is measured against the header, not against the row before
    /// it (a short row after a long one was reported as shorter than the long one).
    #[test]
    fn a_row_of_the_wrong_length_is_measured_against_the_header() {
        let csv = b"date,alpha_deg,delta_deg,w_rpm\n\
            1993-08-01,280.0,77.0,86.0,1\n\
            1993-08-02,280.0,77.0\n\
            1993-08-03,280.0,77.0,86.0\n\
            1993-08-04\n";
        let Err(InputError::Invalid(errors)) = records_from_csv(csv) else {
            panic!("the three bad rows are refused");
        };
        let said: Vec<(Option<u64>, &str)> =
            errors.iter().map(|e| (e.row, e.message.as_str())).collect();
        assert_eq!(
            said,
            [
                (Some(1), "5 fields where the header has 4 columns"),
                (Some(2), "3 fields where the header has 4 columns"),
                (Some(4), "1 field where the header has 4 columns"),
            ]
        );
    }

    #[test]
    fn csv_with_optional_columns_absent_parses() {
        let csv = "date,alpha_deg,delta_deg,w_rpm\n1993-07-24,289.5,-80.1,35.0\n";
        let r = records_from_csv(csv.as_bytes()).unwrap();
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].sun_aspect_deg, None);
        assert!(!r[0].attitude_manoeuvre);
    }

    #[test]
    fn csv_names_every_bad_row_and_field() {
        let csv = "date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg\n\
                   1993-07-24,289.5,-80.1,35.0,\n\
                   1993-02-30,289.5,-80.1,35.0,\n\
                   1993-07-26,360.0,-80.1,35.0,\n\
                   1993-07-27,289.5,-80.1,abc,\n";
        let err = records_from_csv(csv.as_bytes()).unwrap_err();
        let problems = err.problems();
        assert!(matches!(err, InputError::Invalid(_)), "{err:?}");
        let rows: Vec<(Option<u64>, Option<&str>)> = problems
            .iter()
            .map(|e| (e.row, e.field.as_deref()))
            .collect();
        assert_eq!(
            rows,
            vec![
                (Some(2), Some("date")),
                (Some(3), Some("alpha_deg")),
                (Some(4), Some("w_rpm"))
            ]
        );
        assert_eq!(problems[0].row, Some(2));
    }

    #[test]
    fn csv_unknown_column_is_rejected() {
        let err = records_from_csv(b"date,alpha_deg,delta_deg,w_rpm,colour\n").unwrap_err();
        assert_eq!(err.problems()[0].field.as_deref(), Some("colour"));
    }

    const HEADER: &str = "date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg,a_m,e,i_deg,raan_deg,argp_deg,mean_anomaly_deg,attitude_manoeuvre\n";

    #[test]
    fn the_bundled_layout_parses_and_bad_rows_name_row_and_field() {
        let ok = format!(
            "# c\n{HEADER}2002-02-01,281.72,62.74,34.57,,7133368.57,0.00178,24.994,209.0,339.8,0,true\n"
        );
        let r = records_from_csv(ok.as_bytes()).unwrap();
        assert!(
            r[0].elements.is_some() && r[0].sun_aspect_deg.is_none() && r[0].attitude_manoeuvre
        );

        let cases = [
            ("2002-02-01,361,62.74,34.57,,,,,,,,false\n", 1, "alpha_deg"),
            ("2002-02-01,281,92,34.57,,,,,,,,false\n", 1, "delta_deg"),
            ("2002-02-01,281,62,0,,,,,,,,false\n", 1, "w_rpm"),
            ("2002-02-01,281,62,34,,7133368.57,,,,,,false\n", 1, "a_m"),
            (
                "2002-02-02,281,62,34,,,,,,,,false\n2002-02-02,281,62,34,,,,,,,,false\n",
                2,
                "date",
            ),
            ("2002-13-01,281,62,34,,,,,,,,false\n", 1, "date"),
        ];
        for (rows, row, field) in cases {
            let err = records_from_csv(format!("{HEADER}{rows}").as_bytes()).unwrap_err();
            let first = &err.problems()[0];
            assert_eq!(
                (first.row, first.field.as_deref()),
                (Some(row), Some(field)),
                "{err}"
            );
            assert!(
                err.to_string()
                    .contains(&format!("row {row}, field {field}")),
                "{err}"
            );
        }
    }

    #[test]
    fn written_records_read_back_unchanged() {
        let day = |d: u32| chrono::NaiveDate::from_ymd_opt(2002, 2, d).unwrap();
        let plain = DailyRecord::axis_and_spin(day(1), 281.72, 62.74, 34.57);
        let full = DailyRecord {
            sun_aspect_deg: Some(83.2),
            elements: Some(OrbitalElementsDeg {
                a_m: 7_133_368.57,
                e: 0.00178,
                i_deg: 24.994,
                raan_deg: 209.015,
                argp_deg: 339.798,
                mean_anomaly_deg: 0.1 + 0.2,
            }),
            attitude_manoeuvre: true,
            ..DailyRecord::axis_and_spin(day(2), 1.0 / 3.0, -0.000_001, 34.5)
        };
        let records = vec![plain, full];
        let text = records_to_csv(&records);
        assert_eq!(
            records_from_csv(text.as_bytes()).unwrap(),
            records,
            "{text}"
        );
        assert!(text.starts_with(HEADER), "{text}");
    }
}
