//! Strict reading of request bodies: duplicate JSON keys are refused, serde's messages
//! are put in the API's words with `field` always set, and the physical bounds of the
//! values the API accepts are named here once (the OpenAPI schemas state the same
//! numbers).

use std::cell::RefCell;
use std::collections::HashSet;
use std::fmt;

use axum::http::StatusCode;
use chrono::NaiveDate;
use serde::de::{DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};

use super::error::{ApiError, FieldError};

/// Fastest spin rate W the API accepts (rpm). Spin-stabilised satellites spin at tens of
/// rpm (SCD1 ~ 35–90 rpm); 1000 rpm is far beyond any structure's centrifugal limit and
/// keeps every derived statistic finite.
pub const MAX_SPIN_RATE_RPM: f64 = 1000.0;
/// Largest principal moment of inertia accepted (kg·m²); the International Space Station
/// is ~1e8, a spin-stabilised satellite 10–1e4.
pub const MAX_INERTIA_KG_M2: f64 = 1e8;
/// Largest mass accepted (kg).
pub const MAX_MASS_KG: f64 = 1e6;
/// Largest component of the static margin vector accepted (m).
pub const MAX_STATIC_MARGIN_M: f64 = 100.0;
/// Largest drag reference cross-section accepted (m²).
pub const MAX_CROSS_SECTION_M2: f64 = 1e4;
/// Largest drag coefficient accepted (free-molecular flow gives 2–4).
pub const MAX_DRAG_COEFFICIENT: f64 = 10.0;
/// Largest eddy-current coefficient P accepted (m⁴/Ω); SCD1's is 217.8 and SCD2's
/// 326.68 (seed 000 Table 01, ERRATA 6).
pub const MAX_EDDY_COEFFICIENT_M4_OHM: f64 = 1e5;
/// Largest semi-major axis accepted (m): a bit past the Moon's distance.
pub const MAX_SEMI_MAJOR_AXIS_M: f64 = 1e9;
/// Largest NORAD catalogue number accepted (nine digits).
pub const MAX_NORAD_ID: u32 = 999_999_999;
/// Largest F10.7 accepted (sfu, exclusive); the record daily value is ~460 sfu.
pub const MAX_F107_SFU: f64 = crate::space_weather::MAX_F107_SFU;
/// Largest planetary index Kp (the scale ends at 9).
pub const MAX_KP: f64 = 9.0;

/// At most this many offending values are listed in an error's `details`; `total_errors`
/// gives how many there were.
pub const MAX_ERROR_DETAILS: usize = 100;

/// One step of a JSON path.
#[derive(Debug, Clone)]
enum Step {
    Key(String),
    Index(usize),
}

/// A JSON path as the API names fields: `reference_elements.a_m`, `inertia_kg_m2[3]`,
/// `[2].date`.
fn format_path(steps: &[Step]) -> String {
    let mut out = String::new();
    for s in steps {
        match s {
            Step::Key(k) => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(k);
            }
            Step::Index(i) => out.push_str(&format!("[{i}]")),
        }
    }
    out
}

#[derive(Default)]
struct Walk {
    path: Vec<Step>,
    duplicate: Option<Vec<Step>>,
}

#[derive(Clone, Copy)]
struct WalkSeed<'a>(&'a RefCell<Walk>);

impl<'de> DeserializeSeed<'de> for WalkSeed<'_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for WalkSeed<'_> {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }
    fn visit_none<E>(self) -> Result<(), E> {
        Ok(())
    }
    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let mut i = 0;
        loop {
            self.0.borrow_mut().path.push(Step::Index(i));
            let more = seq.next_element_seed(self)?;
            self.0.borrow_mut().path.pop();
            if more.is_none() {
                return Ok(());
            }
            i += 1;
        }
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if !seen.insert(key.clone()) {
                let mut w = self.0.borrow_mut();
                let mut at = w.path.clone();
                at.push(Step::Key(key));
                w.duplicate = Some(at);
                return Err(serde::de::Error::custom("duplicate key"));
            }
            self.0.borrow_mut().path.push(Step::Key(key));
            map.next_value_seed(self)?;
            self.0.borrow_mut().path.pop();
        }
        Ok(())
    }
}

/// Refuses a JSON body in which an object has the same key twice (serde would keep the
/// last silently): 422 naming the key's path, with its 1-based `row` when the body is
/// an array. A body that is not valid JSON passes here and fails in the parser.
pub fn check_duplicate_keys(bytes: &[u8]) -> Result<(), ApiError> {
    let walk = RefCell::new(Walk::default());
    let mut de = serde_json::Deserializer::from_slice(bytes);
    if WalkSeed(&walk).deserialize(&mut de).is_ok() {
        return Ok(());
    }
    let Some(steps) = walk.into_inner().duplicate else {
        return Ok(());
    };
    let (row, field_steps) = match steps.first() {
        Some(Step::Index(i)) => (Some(*i as u64 + 1), &steps[1..]),
        _ => (None, &steps[..]),
    };
    let field = format_path(field_steps);
    let message = match row {
        Some(r) => format!("row {r}: key '{field}' appears twice in one object"),
        None => format!("key '{field}' appears twice in one object"),
    };
    let mut err = ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, "duplicate_key", message)
        .with_field(field.clone());
    err.detail.row = row;
    err.detail.details = vec![FieldError {
        row,
        field: Some(field),
        message: "appears twice in one object".into(),
    }];
    Err(err)
}

/// The field name and message of a serde data error at `path` (serde_path_to_error's
/// path: `.` for the top level), in the API's words: a missing, unknown or repeated field
/// is named in `field`, a top-level error names `body`, and the parser's position suffix
/// is dropped.
pub fn describe_data_error(path: &str, raw: &str) -> (String, String) {
    let raw = strip_position(raw);
    let parent = if path == "." { "" } else { path };
    let join = |name: &str| {
        if parent.is_empty() {
            name.to_owned()
        } else {
            format!("{parent}.{name}")
        }
    };
    if let Some(name) = between(raw, "missing field `", "`") {
        let field = join(name);
        return (field.clone(), format!("{field} is required"));
    }
    if let Some(name) = between(raw, "duplicate field `", "`") {
        let field = join(name);
        return (field.clone(), format!("{field} appears twice"));
    }
    let field = if parent.is_empty() {
        "body".to_owned()
    } else {
        parent.to_owned()
    };
    let message = if let Some(name) = between(raw, "unknown field `", "`") {
        let known = raw
            .split_once("expected ")
            .map(|(_, k)| format!(" (known: {})", k.replace('`', "")))
            .unwrap_or_default();
        format!("unknown field '{name}'{known}")
    } else if let Some(name) = between(raw, "unknown variant `", "`") {
        let known = raw
            .split_once("expected ")
            .map(|(_, k)| format!(" (expected {})", k.replace('`', "")))
            .unwrap_or_default();
        format!("'{name}' is not an accepted value{known}")
    } else if let Some(rest) = raw
        .strip_prefix("invalid type: ")
        .or_else(|| raw.strip_prefix("invalid value: "))
    {
        match rest.split_once(", expected ") {
            Some((got, expected)) => {
                format!(
                    "expected {}, got {}",
                    expected_words(expected),
                    got.replace('`', "")
                )
            }
            None => rest.to_owned(),
        }
    } else if let Some(rest) = raw.strip_prefix("invalid length ") {
        match rest.split_once(", expected ") {
            Some((n, expected)) => format!("{n} value(s) given, expected {expected}"),
            None => raw.to_owned(),
        }
    } else {
        raw.to_owned()
    };
    (field.clone(), format!("{field}: {message}"))
}

/// Serde's names of primitive types in words.
fn expected_words(expected: &str) -> String {
    match expected {
        "f64" | "f32" => "a number".into(),
        "u8" | "u16" | "u32" | "u64" | "usize" => "a whole number ≥ 0".into(),
        "i8" | "i16" | "i32" | "i64" | "isize" => "a whole number".into(),
        other => other
            .replace('`', "")
            .replace("a sequence", "an array")
            .replace("a map", "an object"),
    }
}

fn between<'a>(s: &'a str, start: &str, end: &str) -> Option<&'a str> {
    let rest = &s[s.find(start)? + start.len()..];
    Some(&rest[..rest.find(end)?])
}

/// A body that is not JSON, in the API's words with the place (1-based line and column).
pub fn syntax_message(e: &serde_json::Error) -> String {
    let what = match e.classify() {
        serde_json::error::Category::Eof => "it ends before its value is complete",
        serde_json::error::Category::Io => "it could not be read",
        _ => match strip_position(&e.to_string()) {
            "trailing characters" => "more follows its value",
            "expected value" => "a value is missing or malformed",
            "key must be a string" => "an object key is not a string",
            "control character (\\u0000-\\u001F) found while parsing a string" => {
                "a string holds a raw control character"
            }
            _ => "it is malformed",
        },
    };
    format!(
        "the body is not valid JSON: {what} (line {}, column {})",
        e.line(),
        e.column()
    )
}

/// Drops serde_json's " at line L column C" suffix.
fn strip_position(raw: &str) -> &str {
    match raw.rfind(" at line ") {
        Some(i) if raw[i..].contains(" column ") => &raw[..i],
        _ => raw,
    }
}

/// A JSON body that parses as JSON but not as the operation's shape, where serde_json
/// reports a syntax-class error (an over-long fixed-length array: `"inertia_kg_m2":
/// [1, 2, 3, 4]`): 422 naming the field at `path`.
pub fn shape_error(path: &str) -> ApiError {
    let field = if path == "." {
        "body".to_owned()
    } else {
        path.to_owned()
    };
    ApiError::invalid_field(
        field,
        "more values than the field's fixed length (see maxItems in the OpenAPI document)",
    )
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
    for (field, x) in [
        ("space_weather_override.f107_sfu", o.f107_sfu),
        ("space_weather_override.f107_81d_sfu", o.f107_81d_sfu),
    ] {
        if !(x.is_finite() && x > 0.0 && x < MAX_F107_SFU) {
            return Err(ApiError::invalid_field(
                field,
                format!("{x} is outside (0, {MAX_F107_SFU}) sfu"),
            ));
        }
    }
    if !(o.kp.is_finite() && (0.0..=MAX_KP).contains(&o.kp)) {
        return Err(ApiError::invalid_field(
            "space_weather_override.kp",
            format!("{} is outside [0, {MAX_KP}]", o.kp),
        ));
    }
    Ok(())
}

/// Keeps the first [`MAX_ERROR_DETAILS`] offending values; returns how many there were.
pub fn cap_details(errors: &mut Vec<FieldError>) -> usize {
    let total = errors.len();
    errors.truncate(MAX_ERROR_DETAILS);
    total
}

#[cfg(test)]
mod tests {
    use super::*;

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
