//! Strict JSON: a repeated key is refused, serde's messages are put in the operator's
//! words with the field always named, and a syntax error says where (1-based line and
//! column). The API's request bodies and the command line's JSON files are read here.

use std::cell::RefCell;
use std::collections::HashSet;
use std::fmt;

use serde::de::{DeserializeOwned, DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};

use super::InputError;
use crate::domain::shown;

/// Parses a JSON document into `T`, naming the failing field: a syntax error (or more
/// after the value) → [`InputError::JsonSyntax`]; a repeated key →
/// [`InputError::DuplicateKey`]; a wrong type, a missing or unknown field →
/// [`InputError::JsonField`]; an over-long fixed array → [`InputError::JsonShape`].
pub fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, InputError> {
    let bytes = without_bom(bytes);
    // serde_json reports a bad byte inside a string as a syntax error that the skipping
    // pass below does not see (it does not check UTF-8): refused as what it is first.
    if let Err(e) = std::str::from_utf8(bytes) {
        return Err(InputError::JsonSyntax(not_utf8_message(
            bytes,
            e.valid_up_to(),
        )));
    }
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| json_error(&e, bytes))?;
    de.end()
        .map_err(|e| InputError::JsonSyntax(syntax_message(&e)))?;
    check_duplicate_keys(bytes)?;
    Ok(value)
}

/// The UTF-8 byte-order mark that Windows editors and PowerShell write before a text.
const UTF8_BOM: &[u8] = b"\xEF\xBB\xBF";

/// `bytes` without a leading UTF-8 byte-order mark, which a JSON reader may ignore
/// (RFC 8259 §8.1) and a CSV's reader ignores too.
pub fn without_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(UTF8_BOM).unwrap_or(bytes)
}

fn json_error(e: &serde_path_to_error::Error<serde_json::Error>, bytes: &[u8]) -> InputError {
    let inner = e.inner();
    let path = e.path().to_string();
    match inner.classify() {
        serde_json::error::Category::Data => {
            // A document with a repeated key is named for that first.
            if let Err(dup) = check_duplicate_keys(bytes) {
                return dup;
            }
            let (field, message) = describe_data_error(&path, &inner.to_string());
            InputError::JsonField { field, message }
        }
        // A number beyond a double (`1e400`) is a syntax-class error of serde_json that
        // a skipping pass accepts: named as what it is, not as an over-long array.
        serde_json::error::Category::Syntax
            if inner.to_string().starts_with(NUMBER_OUT_OF_RANGE) =>
        {
            const OUT_OF_RANGE: &str =
                "the number is out of range (a finite number, |x| < 1.8e308, is expected)";
            // In an array of rows (a records or space-weather import), the row is named
            // as every other refused value of a row is.
            if let Some((row, field)) = row_of_path(&path) {
                return InputError::Invalid(vec![super::FieldError {
                    row: Some(row),
                    field,
                    message: OUT_OF_RANGE.into(),
                }]);
            }
            let field = if path == "." {
                "body".to_owned()
            } else {
                path.clone()
            };
            let message = format!("{field}: {OUT_OF_RANGE}");
            InputError::JsonField { field, message }
        }
        serde_json::error::Category::Syntax
            if serde_json::from_slice::<serde::de::IgnoredAny>(bytes).is_ok() =>
        {
            match strip_position(&inner.to_string()) {
                // a fixed-length array given more values than it holds
                "trailing characters" => shape_error(&path),
                "recursion limit exceeded" => InputError::JsonSyntax(syntax_message(inner)),
                // a value of the wrong JSON type where one of a set of names is expected
                // (serde_json reports it as a syntax-class error: `"role": 7`)
                _ => {
                    let doc = serde_json::from_slice::<serde_json::Value>(bytes);
                    if let Err(e) = &doc {
                        // deeper than a JSON value is read: said so
                        return InputError::JsonSyntax(syntax_message(e));
                    }
                    let field = if path == "." {
                        "body".to_owned()
                    } else {
                        shown(&path)
                    };
                    let got = doc
                        .ok()
                        .and_then(|v| value_at(&v, &path).map(json_kind))
                        .unwrap_or("another kind of value");
                    let message = format!("{field}: {EXPECTED_A_NAME}, got {got}");
                    InputError::JsonField { field, message }
                }
            }
        }
        _ => InputError::JsonSyntax(syntax_message(inner)),
    }
}

/// The 1-based row and the field within it of a serde_path_to_error path into an array of
/// rows (`[2].alpha_deg` → row 3, `alpha_deg`; `[2]` → row 3, no field); `None` for a path
/// that does not start in an array.
fn row_of_path(path: &str) -> Option<(u64, Option<String>)> {
    let (index, rest) = path.strip_prefix('[')?.split_once(']')?;
    let row = index.parse::<u64>().ok()? + 1;
    let field = rest.strip_prefix('.').unwrap_or(rest);
    Some((row, (!field.is_empty()).then(|| field.to_owned())))
}

/// What a field that takes one of a set of names expects, in an error message.
const EXPECTED_A_NAME: &str =
    "expected one of the accepted names (a string; the OpenAPI document lists them)";

/// The value at a serde_path_to_error `path` (`a.b[2].c`, `[0].role`; `.` the document)
/// of `doc`, if the path can be followed.
fn value_at<'a>(doc: &'a serde_json::Value, path: &str) -> Option<&'a serde_json::Value> {
    if path == "." {
        return Some(doc);
    }
    let mut at = doc;
    for segment in path.split('.') {
        let (key, indexes) = segment
            .split_once('[')
            .map_or((segment, ""), |(k, rest)| (k, rest));
        if !key.is_empty() {
            at = at.get(key)?;
        }
        for index in indexes.split('[').filter(|i| !i.is_empty()) {
            at = at.get(index.strip_suffix(']')?.parse::<usize>().ok()?)?;
        }
    }
    Some(at)
}

/// How serde_json's error for a number beyond the range of a double begins.
const NUMBER_OUT_OF_RANGE: &str = "number out of range";

/// A JSON document that parses as JSON but not as the expected shape, where serde_json
/// reports a syntax-class error (an over-long fixed-length array: `"inertia_kg_m2":
/// [1, 2, 3, 4]`), naming the field at `path`.
pub fn shape_error(path: &str) -> InputError {
    let field = if path == "." {
        "body".to_owned()
    } else {
        path.to_owned()
    };
    InputError::JsonShape {
        field,
        message: "more values than the field's fixed length (see maxItems in the OpenAPI document)"
            .into(),
    }
}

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

/// Refuses a JSON document in which an object has the same key twice (serde would keep
/// the last silently), naming the key's path, with its 1-based `row` when the document is
/// an array. A document that is not valid JSON passes here and fails in the parser.
pub fn check_duplicate_keys(bytes: &[u8]) -> Result<(), InputError> {
    let bytes = without_bom(bytes);
    let walk = RefCell::new(Walk::default());
    let mut de = serde_json::Deserializer::from_slice(bytes);
    if WalkSeed(&walk).deserialize(&mut de).is_ok() {
        return Ok(());
    }
    let Some(steps) = walk.into_inner().duplicate else {
        return Ok(());
    };
    let path = format_path(&steps);
    let (row, field) = match row_of_path(&path) {
        Some((row, field)) => (Some(row), field.unwrap_or_default()),
        None => (None, path),
    };
    let message = match row {
        Some(r) => format!("row {r}: key '{field}' appears twice in one object"),
        None => format!("key '{field}' appears twice in one object"),
    };
    Err(InputError::DuplicateKey {
        row,
        field,
        message,
    })
}

/// The field name and message of a serde data error at `path` (serde_path_to_error's
/// path: `.` for the top level), in the operator's words: a missing, unknown or repeated field
/// is named in `field`, a top-level error names `body`, and the parser's position suffix
/// is dropped.
pub fn describe_data_error(path: &str, raw: &str) -> (String, String) {
    describe_data_error_in_full(path, raw)
}

/// [`describe_data_error`]: the path and every client text the message echoes are
/// shortened once ([`shown`]).
fn describe_data_error_in_full(path: &str, raw: &str) -> (String, String) {
    let path = &shown(path);
    let raw = strip_position(raw);
    // An object where one of a set of names is expected (`"role": {"admin": true}`):
    // serde reads its key as the name and then wants nothing with it.
    if raw.ends_with(", expected unit") {
        let field = match path.rsplit_once('.') {
            Some((parent, _)) => parent.to_owned(),
            None => "body".to_owned(),
        };
        return (
            field.clone(),
            format!("{field}: {EXPECTED_A_NAME}, got an object"),
        );
    }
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
        format!("unknown field '{}'{known}", shown(name))
    } else if let Some(name) = between(raw, "unknown variant `", "`") {
        let known = raw
            .split_once("expected ")
            .map(|(_, k)| format!(" (expected {})", k.replace('`', "")))
            .unwrap_or_default();
        format!("'{}' is not an accepted value{known}", shown(name))
    } else if let Some(rest) = raw
        .strip_prefix("invalid type: ")
        .or_else(|| raw.strip_prefix("invalid value: "))
    {
        match rest.split_once(", expected ") {
            Some((got, expected)) => {
                format!(
                    "expected {}, got {}",
                    expected_words(expected),
                    shown(&got.replace('`', ""))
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

/// A body that is not JSON, in the operator's words with the place (1-based line and column).
pub fn syntax_message(e: &serde_json::Error) -> String {
    let what = match e.classify() {
        serde_json::error::Category::Eof => "it ends before its value is complete",
        serde_json::error::Category::Io => "it could not be read",
        _ => match strip_position(&e.to_string()) {
            "trailing characters" => "more follows its value",
            "expected value" => "a value is missing or malformed",
            "key must be a string" => "an object key is not a string",
            "recursion limit exceeded" => "its arrays and objects nest deeper than 127 levels",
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

/// A body that is not UTF-8 text, naming its first invalid byte: its 0-based byte
/// offset and its 1-based line and column (the column counted in characters).
fn not_utf8_message(bytes: &[u8], offset: usize) -> String {
    let before = String::from_utf8_lossy(&bytes[..offset]);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    format!(
        "the body is not valid JSON: it is not UTF-8 text, its first invalid byte (0x{:02x}) is at byte offset {offset} (line {line}, column {column})",
        bytes.get(offset).copied().unwrap_or(0)
    )
}

/// Drops serde_json's " at line L column C" suffix.
fn strip_position(raw: &str) -> &str {
    match raw.rfind(" at line ") {
        Some(i) if raw[i..].contains(" column ") => &raw[..i],
        _ => raw,
    }
}

/// What a JSON value is, in an error message.
fn json_kind(v: &serde_json::Value) -> &'static str {
    match v {
        serde_json::Value::Null => "null",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Array(_) => "an array",
        serde_json::Value::Object(_) => "an object",
    }
}

/// The first place in a row where an object is required but something else is given:
/// the row itself when it is not an object, else the first field (dotted path) holding
/// an array. serde's derived `Deserialize` of a struct also takes a JSON array (the
/// fields by position), so `["1993-07-24", 280.0, …]` would otherwise be read as a record;
/// the rows read here (records, space-weather days) have no array-valued field.
fn not_an_object(value: &serde_json::Value) -> Option<(String, String)> {
    fn inside(
        map: &serde_json::Map<String, serde_json::Value>,
        prefix: &str,
    ) -> Option<(String, String)> {
        for (k, v) in map {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                serde_json::Value::Array(_) => {
                    return Some((
                        path,
                        "expected an object or a single value, found an array".into(),
                    ));
                }
                serde_json::Value::Object(inner) => {
                    if let Some(found) = inside(inner, &path) {
                        return Some(found);
                    }
                }
                _ => {}
            }
        }
        None
    }
    match value {
        serde_json::Value::Object(map) => inside(map, ""),
        other => Some((
            "body".into(),
            format!(
                "expected an object (named fields), found {}",
                json_kind(other)
            ),
        )),
    }
}

/// Deserializes one row of a JSON array of row objects (records, space-weather days):
/// a row that is not a JSON object, or holds an array, is refused naming where
/// (`not_an_object`); otherwise as [`from_value`].
pub fn row_from_value<T: DeserializeOwned>(
    value: serde_json::Value,
) -> Result<T, (Option<String>, String)> {
    if let Some((field, message)) = not_an_object(&value) {
        return Err((Some(field), message));
    }
    from_value(value)
}

/// Deserializes an already-parsed JSON value, naming the failing field.
pub fn from_value<T: DeserializeOwned>(
    value: serde_json::Value,
) -> Result<T, (Option<String>, String)> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let (field, message) = describe_data_error(&path, &e.into_inner().to_string());
        (Some(field), message)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    struct Body {
        w_rpm: f64,
        inertia_kg_m2: [f64; 3],
    }

    /// A number beyond a double is named as out of range at its field, not as more
    /// values than a fixed-length array holds (which it was called before).
    #[test]
    fn a_number_beyond_a_double_is_out_of_range_at_its_field() {
        let e = parse_json::<Body>(br#"{"w_rpm": 1e400, "inertia_kg_m2": [1, 2, 3]}"#).unwrap_err();
        match e {
            InputError::JsonField { field, message } => {
                assert_eq!(field, "w_rpm");
                assert!(message.contains("out of range"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        // in an array of rows, the row is named (1-based) beside the field
        let e = parse_json::<Vec<serde_json::Value>>(
            br#"[{"alpha_deg": 1}, {"alpha_deg": 2}, {"alpha_deg": -1e999}]"#,
        )
        .unwrap_err();
        let problems = e.problems();
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert_eq!(problems[0].row, Some(3));
        assert_eq!(problems[0].field.as_deref(), Some("alpha_deg"));
        assert!(problems[0].message.contains("out of range"), "{e}");
        assert!(e.to_string().starts_with("row 3, field alpha_deg: "), "{e}");
        // an over-long fixed array is still named so
        let e = parse_json::<Body>(br#"{"w_rpm": 1, "inertia_kg_m2": [1, 2, 3, 4]}"#).unwrap_err();
        assert!(matches!(e, InputError::JsonShape { .. }), "{e:?}");
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(rename_all = "lowercase")]
    #[allow(dead_code)]
    enum Role {
        Operator,
        Admin,
    }

    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    struct Token {
        role: Role,
    }

    /// A field that takes one of a set of names, given a number, a boolean or an object,
    /// says what it expects and what it got, at the field (not as an over-long array, nor
    /// at a path inside the object).
    #[test]
    fn a_name_field_given_another_kind_of_value_says_what_it_expects() {
        // a byte-order mark before the document is no part of it
        let bom = b"\xEF\xBB\xBF{\"role\": \"admin\"}";
        assert!(parse_json::<Token>(bom).is_ok());
        for (body, got) in [
            (r#"{"role": 7}"#, "got a number"),
            (r#"{"role": true}"#, "got a boolean"),
            (r#"{"role": ["admin"]}"#, "got an array"),
            (r#"{"role": {"admin": true}}"#, "got an object"),
        ] {
            match parse_json::<Token>(body.as_bytes()).unwrap_err() {
                InputError::JsonField { field, message } => {
                    assert_eq!(field, "role", "{body}: {message}");
                    assert!(
                        message.contains("expected one of the accepted names")
                            && message.contains(got),
                        "{body}: {message}"
                    );
                }
                other => panic!("{body}: {other:?}"),
            }
        }
        // nested deeper than serde_json reads: said so
        let deep = format!("{}{}", "[".repeat(200), "]".repeat(200));
        let e = parse_json::<Token>(deep.as_bytes()).unwrap_err();
        assert!(e.to_string().contains("nest deeper than 127 levels"), "{e}");
    }

    /// A refusal never echoes more of the client's text than a short head of it: an
    /// unknown key of 100 000 characters is named by its first characters and its length.
    #[test]
    fn a_refusal_echoes_a_long_key_or_value_shortened() {
        /// The most an error message may carry for a huge key: its head, the words
        /// around it and the known fields (bytes).
        const MAX_MESSAGE_BYTES: usize = 600;
        #[derive(Debug, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct Named {
            name: String,
        }
        let key = "k".repeat(100_000);
        let body = format!(r#"{{"name": "x", "{key}": 1}}"#);
        let e = parse_json::<Named>(body.as_bytes()).unwrap_err();
        let text = e.to_string();
        assert!(text.len() < MAX_MESSAGE_BYTES, "{} bytes", text.len());
        assert!(text.contains("(100000 characters)"), "{text}");
        let value = format!(r#"{{"name": {}}}"#, "9".repeat(100_000));
        let e = parse_json::<Named>(value.as_bytes()).unwrap_err();
        assert!(e.to_string().len() < MAX_MESSAGE_BYTES, "{e}");
    }
}
