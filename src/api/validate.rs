//! Strict reading of request bodies, in the API's errors: the strict JSON and the
//! physical bounds of [`crate::input`] (one reading for the API and the command line),
//! the range rules of prediction runs, and the cap on listed errors.

use chrono::NaiveDate;

use super::error::ApiError;

pub use crate::input::limits::{
    MAX_CROSS_SECTION_M2, MAX_DRAG_COEFFICIENT, MAX_EDDY_COEFFICIENT_M4_OHM, MAX_F107_SFU,
    MAX_INERTIA_KG_M2, MAX_KP, MAX_MASS_KG, MAX_NORAD_ID, MAX_SEMI_MAJOR_AXIS_M, MAX_SPIN_RATE_RPM,
    MAX_STATIC_MARGIN_M,
};

/// At most this many offending values are listed in an error's `details`; `total_errors`
/// gives how many there were.
pub use crate::input::MAX_ERROR_DETAILS;

pub use crate::input::json::{describe_data_error, syntax_message};

/// Refuses a JSON body in which an object has the same key twice (serde would keep the
/// last silently): 422 naming the key's path, with its 1-based `row` when the body is
/// an array (see [`crate::input::json::check_duplicate_keys`]).
pub fn check_duplicate_keys(bytes: &[u8]) -> Result<(), ApiError> {
    crate::input::json::check_duplicate_keys(bytes).map_err(ApiError::from)
}

/// The span of a prediction run whose `from` or `to` is left out (they default to the
/// first and last stored record, `first` and `last`) obeys the same `max_days` as an
/// explicit range (checked by `records::check_range`): 422 naming the defaulted end.
pub fn check_defaulted_range(
    from: Option<NaiveDate>,
    to: Option<NaiveDate>,
    first: Option<NaiveDate>,
    last: Option<NaiveDate>,
    max_days: u32,
) -> Result<(), ApiError> {
    if from.is_some() && to.is_some() {
        return Ok(());
    }
    let (Some(f), Some(t)) = (from.or(first), to.or(last)) else {
        return Ok(());
    };
    let days = (t - f).num_days();
    if days <= i64::from(max_days) {
        return Ok(());
    }
    let field = if from.is_none() { "from" } else { "to" };
    Err(ApiError::invalid_field(
        field,
        format!(
            "{field} left out: the run would span the stored records {f} – {t}, {days} days; \
             at most {max_days} (the server's --max-range-days): give from and to"
        ),
    ))
}

/// A prediction's `space_weather_override` has the bounds of the stored space weather:
/// F10.7 and its 81-day mean in (0, [`MAX_F107_SFU`]) sfu, Kp in [0, 9] (422 naming the
/// field).
pub fn check_space_weather_override(
    o: Option<&crate::predict::SpaceWeatherOverride>,
) -> Result<(), ApiError> {
    let Some(o) = o else {
        return Ok(());
    };
    match crate::space_weather::check_day(o.f107_sfu, o.f107_81d_sfu, o.kp)
        .into_iter()
        .next()
    {
        Some((field, why)) => Err(ApiError::invalid_field(
            format!("space_weather_override.{field}"),
            why,
        )),
        None => Ok(()),
    }
}

/// Keeps the first [`MAX_ERROR_DETAILS`] items (offending values, import warnings);
/// returns how many there were.
pub fn cap_details<T>(items: &mut Vec<T>) -> usize {
    let total = items.len();
    items.truncate(MAX_ERROR_DETAILS);
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::StatusCode;

    #[test]
    fn duplicate_keys_are_found_with_their_path_and_row() {
        assert!(check_duplicate_keys(br#"{"a":1,"b":{"c":1,"d":2}}"#).is_ok());
        assert!(
            check_duplicate_keys(b"[{").is_ok(),
            "syntax errors are the parser's"
        );
        let e = check_duplicate_keys(br#"{"a":1,"b":{"c":1,"c":2}}"#).unwrap_err();
        assert_eq!(e.status, StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(e.detail.field.as_deref(), Some("b.c"));
        let e = check_duplicate_keys(br#"[{"date":"x"},{"w_rpm":1,"w_rpm":2}]"#).unwrap_err();
        assert_eq!(e.detail.field.as_deref(), Some("w_rpm"));
        assert_eq!(e.detail.row, Some(2));
    }

    #[test]
    fn json_syntax_errors_are_said_in_words_with_the_place() {
        let e = serde_json::from_slice::<serde_json::Value>(b"{").unwrap_err();
        assert_eq!(
            syntax_message(&e),
            "the body is not valid JSON: it ends before its value is complete (line 1, column 1)"
        );
        let e = serde_json::from_slice::<serde_json::Value>(b"[1] x").unwrap_err();
        assert!(syntax_message(&e).contains("more follows its value"));
    }

    #[test]
    fn a_defaulted_range_obeys_the_longest_range() {
        let d = |s: &str| crate::domain::parse_date(s).ok();
        let (first, last) = (d("1993-07-24"), d("1993-09-01"));
        assert!(check_defaulted_range(None, None, first, last, 40).is_ok());
        let e = check_defaulted_range(None, None, first, last, 10).unwrap_err();
        assert_eq!(e.detail.field.as_deref(), Some("from"));
        assert!(
            e.detail.message.contains("at most 10"),
            "{}",
            e.detail.message
        );
        let e = check_defaulted_range(d("1993-08-01"), None, first, last, 10).unwrap_err();
        assert_eq!(e.detail.field.as_deref(), Some("to"));
        assert!(check_defaulted_range(None, d("1993-07-30"), first, last, 10).is_ok());
        assert!(check_defaulted_range(d("1993-07-01"), d("1993-09-01"), first, last, 1).is_ok());
        assert!(check_defaulted_range(None, None, None, None, 1).is_ok());
    }

    #[test]
    fn serde_messages_are_reworded_and_always_name_a_field() {
        let (f, m) = describe_data_error(".", "missing field `w_rpm` at line 1 column 40");
        assert_eq!((f.as_str(), m.as_str()), ("w_rpm", "w_rpm is required"));
        let (f, _) = describe_data_error("reference_elements", "missing field `e`");
        assert_eq!(f, "reference_elements.e");
        let (f, m) = describe_data_error(
            "alpha_deg",
            "invalid type: string \"x\", expected f64 at line 1 column 5",
        );
        assert_eq!(f, "alpha_deg");
        assert_eq!(m, "alpha_deg: expected a number, got string \"x\"");
        let (f, _) = describe_data_error(".", "invalid type: null, expected struct SatelliteDto");
        assert_eq!(f, "body");
    }
}
