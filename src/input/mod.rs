//! The operator's input files, read strictly and checked once: the records CSV, the
//! satellite JSON, and the physical bounds of every value.
//!
//! One parser per format, used by every way in: the bundled data loader
//! ([`crate::bundled`]), the HTTP API (`POST …/satellites`, `POST …/records` with
//! `text/csv`) and the command line (`--records FILE.csv`, `--satellite-file FILE.json`).
//! A file one of them accepts is accepted by all; a refusal is an [`InputError`] whose
//! problems name the 1-based data row (the CSV header not counted) and the field.
//!
//! - [`records_csv`]: [`records_from_csv`] (unknown or repeated columns refused, the six
//!   orbital elements all or none, `#` comment lines) and [`records_to_csv`];
//! - [`records_json`]: a JSON array of [`RecordDto`], [`records_from_json`];
//! - [`RecordsFormat`]: which of the two a file of records is, by its content;
//! - [`json`]: strict JSON (a repeated key refused, serde's messages in the operator's
//!   words, the field always named);
//! - [`satellite`]: the satellite's JSON shape ([`SatelliteDto`]) and [`satellite_from_json`];
//! - [`check`]: the value checks of records and satellites ([`validate_records`],
//!   [`validate_satellite`]) against the bounds of [`limits`].

pub mod check;
pub mod json;
pub mod limits;
pub mod records_csv;
pub mod records_json;
pub mod satellite;

pub use check::{
    refuse_future_records, valid_name, validate_numbered, validate_record, validate_records,
    validate_satellite,
};
pub use records_csv::{CSV_COLUMNS, records_from_csv, records_to_csv};
pub use records_json::{RecordDto, records_from_json};
pub use satellite::{ElementsDto, SatelliteDto, satellite_from_json};

use chrono::NaiveDate;
use serde::Serialize;
use utoipa::ToSchema;

use crate::domain::DailyRecord;

/// The two encodings of a file of records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordsFormat {
    /// A records CSV ([`records_from_csv`]).
    Csv,
    /// A JSON array of records ([`records_from_json`]).
    Json,
}

impl RecordsFormat {
    /// Which encoding `bytes` are in, by their content alone (a file's name is not looked
    /// at): JSON when the first character that is not white space (after a UTF-8
    /// byte-order mark) is `[` or `{` (an object is then refused as not an array), else
    /// CSV, whose first line is a header of column names or a `#` comment.
    pub fn of_content(bytes: &[u8]) -> Self {
        let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        match bytes.iter().find(|b| !b.is_ascii_whitespace()) {
            Some(b'[' | b'{') => RecordsFormat::Json,
            _ => RecordsFormat::Csv,
        }
    }

    /// `csv` or `json`.
    pub fn as_str(self) -> &'static str {
        match self {
            RecordsFormat::Csv => "csv",
            RecordsFormat::Json => "json",
        }
    }

    /// Reads records in this encoding.
    pub fn read(self, bytes: &[u8]) -> Result<Vec<DailyRecord>, InputError> {
        match self {
            RecordsFormat::Csv => records_from_csv(bytes),
            RecordsFormat::Json => records_from_json(bytes),
        }
    }
}

/// The rules of a bulk import of records beyond each record's own values (checked by the
/// readers): it has at least one record, and none is dated after tomorrow, UTC
/// ([`refuse_future_records`], each refusal with its 1-based row). `today` is the UTC date.
pub fn check_records_import(records: &[DailyRecord], today: NaiveDate) -> Result<(), InputError> {
    if records.is_empty() {
        return Err(InputError::Invalid(vec![FieldError {
            row: None,
            field: None,
            message: "the import has no records".into(),
        }]));
    }
    let mut errors = Vec::new();
    refuse_future_records(records, true, today, &mut errors);
    if errors.is_empty() {
        Ok(())
    } else {
        Err(InputError::Invalid(errors))
    }
}

/// At most this many offending values of a refused input are listed (the API's
/// `details`, the command line's error line); the total is always given beside them.
pub const MAX_ERROR_DETAILS: usize = 100;

/// One offending value of an input.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, ToSchema)]
pub struct FieldError {
    /// 1-based row of a bulk request, when the error is in one row.
    pub row: Option<u64>,
    /// The field (JSON path or CSV column) at fault, when known.
    pub field: Option<String>,
    /// What is wrong with it.
    pub message: String,
}

impl std::fmt::Display for FieldError {
    /// `row R, field F: message` (the parts that are known).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(r) = self.row {
            write!(f, "row {r}, ")?;
        }
        if let Some(field) = &self.field {
            write!(f, "field {field}: ")?;
        }
        f.write_str(&self.message)
    }
}

/// Why an input was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InputError {
    /// The CSV header row could not be read.
    #[error("unreadable CSV header: {0}")]
    CsvHeader(String),
    /// Not JSON (a syntax error, or more after the value), said in words with the place.
    #[error("{0}")]
    JsonSyntax(String),
    /// An object holds the same key twice (serde would keep the last silently).
    #[error("{message}")]
    DuplicateKey {
        /// 1-based row when the document is an array.
        row: Option<u64>,
        /// The key's path.
        field: String,
        /// What is wrong, with the row when there is one.
        message: String,
    },
    /// A JSON value of the wrong type, a missing or unknown field.
    #[error("{message}")]
    JsonField {
        /// The field's path (`body` for the document itself).
        field: String,
        /// What is wrong, starting with the field.
        message: String,
    },
    /// A JSON array longer than the field's fixed length.
    #[error("{field}: {message}")]
    JsonShape {
        /// The field's path.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// Values refused, each named by its row and field (sorted by row).
    #[error("{}", describe(.0))]
    Invalid(Vec<FieldError>),
}

impl InputError {
    /// Every offending value, each with its row and field when known.
    pub fn problems(&self) -> Vec<FieldError> {
        match self {
            InputError::Invalid(v) => v.clone(),
            InputError::DuplicateKey { row, field, .. } => vec![FieldError {
                row: *row,
                field: Some(field.clone()),
                message: "appears twice in one object".into(),
            }],
            InputError::JsonField { field, message } => vec![FieldError {
                row: None,
                field: Some(field.clone()),
                message: message.clone(),
            }],
            InputError::JsonShape { field, message } => vec![FieldError {
                row: None,
                field: Some(field.clone()),
                message: message.clone(),
            }],
            InputError::CsvHeader(_) | InputError::JsonSyntax(_) => vec![FieldError {
                row: None,
                field: None,
                message: self.to_string(),
            }],
        }
    }
}

/// At most this many offending values are named in one line.
pub const MAX_PROBLEMS_SHOWN: usize = 5;

/// One line naming the row and field of each offending value (the first
/// [`MAX_PROBLEMS_SHOWN`], then how many more).
pub fn describe(errors: &[FieldError]) -> String {
    if errors.is_empty() {
        return "invalid input".into();
    }
    let mut parts: Vec<String> = errors
        .iter()
        .take(MAX_PROBLEMS_SHOWN)
        .map(ToString::to_string)
        .collect();
    if errors.len() > MAX_PROBLEMS_SHOWN {
        parts.push(format!("and {} more", errors.len() - MAX_PROBLEMS_SHOWN));
    }
    parts.join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_records_file_is_json_when_it_starts_with_a_bracket() {
        for (text, format) in [
            ("[{\"date\": \"1993-09-02\"}]", RecordsFormat::Json),
            ("\u{feff}\n  [\n]", RecordsFormat::Json),
            ("{\"date\": \"1993-09-02\"}", RecordsFormat::Json),
            ("date,alpha_deg,delta_deg,w_rpm\n", RecordsFormat::Csv),
            (
                "# SCD1 records\ndate,alpha_deg,delta_deg,w_rpm\n",
                RecordsFormat::Csv,
            ),
            ("", RecordsFormat::Csv),
        ] {
            assert_eq!(
                RecordsFormat::of_content(text.as_bytes()),
                format,
                "{text:?}"
            );
        }
    }

    #[test]
    fn an_import_needs_records_dated_at_most_tomorrow() {
        let today = NaiveDate::from_ymd_opt(2002, 3, 12).unwrap();
        let day = |d: u32| {
            DailyRecord::axis_and_spin(
                NaiveDate::from_ymd_opt(2002, 3, d).unwrap(),
                281.7,
                62.7,
                34.6,
            )
        };
        assert!(check_records_import(&[day(12), day(13)], today).is_ok());
        let empty = check_records_import(&[], today).unwrap_err();
        assert!(empty.to_string().contains("no records"), "{empty}");
        let problems = check_records_import(&[day(12), day(14)], today)
            .unwrap_err()
            .problems();
        assert_eq!(problems.len(), 1);
        assert_eq!(
            (problems[0].row, problems[0].field.as_deref()),
            (Some(2), Some("date"))
        );
    }
}
