//! CCSDS Orbit Mean-Elements Messages (CCSDS 502.0-B-3, "Orbit Data Messages", §4) with
//! SGP4 mean elements: KVN (`KEYWORD = value [units]`), XML (`<omm>` or an `<ndm>` of
//! several; the leaf elements read by name) and JSON (one object or an array, as
//! catalogues serve them). Every encoding becomes the same keyword map, checked keyword
//! by keyword so an error names the field.

use std::collections::BTreeMap;

use chrono::{Datelike, NaiveDate, NaiveDateTime};
use serde_json::{Map, Value};

use super::{EPOCH_YEARS, ElementFormat, ElementSet, ElementsError, check_sgp4};

/// One message's keywords and their text values.
type Keywords = BTreeMap<String, String>;

fn omm_error(index: usize, field: &str, message: impl Into<String>) -> ElementsError {
    ElementsError::Omm {
        index,
        field: field.to_owned(),
        message: message.into(),
    }
}

/// Keywords every message must carry for SGP4.
const REQUIRED: &[&str] = &[
    "EPOCH",
    "MEAN_MOTION",
    "ECCENTRICITY",
    "INCLINATION",
    "RA_OF_ASC_NODE",
    "ARG_OF_PERICENTER",
    "MEAN_ANOMALY",
    "NORAD_CAT_ID",
    "BSTAR",
];

/// Optional TLE-parameter keywords and the value taken when absent (CCSDS 502.0-B-3
/// Table 4-3).
const OPTIONAL: &[(&str, &str)] = &[
    ("CLASSIFICATION_TYPE", "U"),
    ("EPHEMERIS_TYPE", "0"),
    ("ELEMENT_SET_NO", "999"),
    ("REV_AT_EPOCH", "0"),
    ("MEAN_MOTION_DOT", "0"),
    ("MEAN_MOTION_DDOT", "0"),
];

/// The keywords of an OMM (CCSDS 502.0-B-3 Tables 4-1 to 4-3: header, metadata, mean
/// elements, spacecraft and TLE-related parameters, covariance); `USER_DEFINED_…`
/// keywords are also read. Any other keyword is refused: a misspelt optional keyword
/// (`MEAN_MOTION_DOTT`) would otherwise leave its value at the default unnoticed.
const KEYWORDS: &[&str] = &[
    "CCSDS_OMM_VERS",
    "CLASSIFICATION",
    "CREATION_DATE",
    "ORIGINATOR",
    "MESSAGE_ID",
    "OBJECT_NAME",
    "OBJECT_ID",
    "CENTER_NAME",
    "REF_FRAME",
    "REF_FRAME_EPOCH",
    "TIME_SYSTEM",
    "MEAN_ELEMENT_THEORY",
    "EPOCH",
    "SEMI_MAJOR_AXIS",
    "MEAN_MOTION",
    "ECCENTRICITY",
    "INCLINATION",
    "RA_OF_ASC_NODE",
    "ARG_OF_PERICENTER",
    "MEAN_ANOMALY",
    "GM",
    "MASS",
    "SOLAR_RAD_AREA",
    "SOLAR_RAD_COEFF",
    "DRAG_AREA",
    "DRAG_COEFF",
    "EPHEMERIS_TYPE",
    "CLASSIFICATION_TYPE",
    "NORAD_CAT_ID",
    "ELEMENT_SET_NO",
    "REV_AT_EPOCH",
    "BSTAR",
    "BTERM",
    "MEAN_MOTION_DOT",
    "MEAN_MOTION_DDOT",
    "AGOM",
    "COV_REF_FRAME",
    "CX_X",
    "CY_X",
    "CY_Y",
    "CZ_X",
    "CZ_Y",
    "CZ_Z",
    "CX_DOT_X",
    "CX_DOT_Y",
    "CX_DOT_Z",
    "CX_DOT_X_DOT",
    "CY_DOT_X",
    "CY_DOT_Y",
    "CY_DOT_Z",
    "CY_DOT_X_DOT",
    "CY_DOT_Y_DOT",
    "CZ_DOT_X",
    "CZ_DOT_Y",
    "CZ_DOT_Z",
    "CZ_DOT_X_DOT",
    "CZ_DOT_Y_DOT",
    "CZ_DOT_Z_DOT",
];

/// The fields a catalogue's OMM JSON carries besides the OMM keywords (Space-Track's
/// general-perturbations records: the catalogue's own data and the element set as two
/// lines), read and left unused.
const CATALOGUE_JSON_FIELDS: &[&str] = &[
    "COMMENT",
    "SEMIMAJOR_AXIS",
    "PERIOD",
    "APOAPSIS",
    "PERIAPSIS",
    "OBJECT_TYPE",
    "RCS_SIZE",
    "COUNTRY_CODE",
    "LAUNCH_DATE",
    "SITE",
    "DECAY_DATE",
    "FILE",
    "GP_ID",
    "TLE_LINE0",
    "TLE_LINE1",
    "TLE_LINE2",
];

/// Adds `key = value` to a message's keywords: a keyword given twice in one message, or
/// one the OMM does not have, is refused naming it (the message's `index`, 1-based).
fn add_keyword(
    index: usize,
    kw: &mut Keywords,
    key: String,
    value: String,
    also_known: &[&str],
) -> Result<(), ElementsError> {
    if !(KEYWORDS.contains(&key.as_str())
        || also_known.contains(&key.as_str())
        || key.starts_with("USER_DEFINED_"))
    {
        return Err(omm_error(
            index,
            &key,
            "is not a keyword of an OMM (CCSDS 502.0-B-3 §4)",
        ));
    }
    if kw.contains_key(&key) {
        return Err(omm_error(index, &key, "is given twice in one message"));
    }
    kw.insert(key, value);
    Ok(())
}

/// The values SGP4 mean elements are defined in, where a message states its own: a
/// message in another frame, time system or about another centre is refused rather than
/// read as SGP4's (CCSDS 502.0-B-3 §4.2.3: SGP4 elements are TEME, UTC, about the Earth).
const SGP4_METADATA: &[(&str, &str)] = &[
    ("CENTER_NAME", "EARTH"),
    ("REF_FRAME", "TEME"),
    ("TIME_SYSTEM", "UTC"),
];

/// An OMM epoch: `YYYY-MM-DDThh:mm:ss[.d…][Z]` or `YYYY-DDDThh:mm:ss[.d…][Z]`.
fn parse_epoch(text: &str) -> Option<NaiveDateTime> {
    let t = text.trim().trim_end_matches('Z');
    let (day, time) = t.split_once('T')?;
    let date = match day.len() {
        10 => NaiveDate::parse_from_str(day, "%Y-%m-%d").ok()?,
        8 => {
            let (y, d) = day.split_once('-')?;
            NaiveDate::from_yo_opt(y.parse().ok()?, d.parse().ok()?)?
        }
        _ => return None,
    };
    let time = chrono::NaiveTime::parse_from_str(time, "%H:%M:%S%.f").ok()?;
    Some(date.and_time(time))
}

/// Checks one message's keywords and builds its element set.
fn element_set(
    index: usize,
    kw: &Keywords,
    format: ElementFormat,
    source: &str,
) -> Result<ElementSet, ElementsError> {
    for key in REQUIRED {
        if kw.get(*key).is_none_or(|v| v.trim().is_empty()) {
            return Err(omm_error(index, key, "missing"));
        }
    }
    for (key, sgp4) in SGP4_METADATA {
        if let Some(value) = kw.get(*key)
            && !value.trim().eq_ignore_ascii_case(sgp4)
        {
            return Err(omm_error(
                index,
                key,
                format!("'{}': SGP4 mean elements are {sgp4}", value.trim()),
            ));
        }
    }
    if let Some(theory) = kw.get("MEAN_ELEMENT_THEORY")
        && !matches!(theory.trim(), "SGP4" | "SGP/SGP4")
    {
        return Err(omm_error(
            index,
            "MEAN_ELEMENT_THEORY",
            format!("'{theory}': only SGP4 mean elements can be propagated"),
        ));
    }
    let epoch_text = &kw["EPOCH"];
    let epoch = parse_epoch(epoch_text).ok_or_else(|| {
        omm_error(
            index,
            "EPOCH",
            format!("'{epoch_text}' is not YYYY-MM-DDThh:mm:ss[.d] or YYYY-DDDThh:mm:ss[.d] (UTC)"),
        )
    })?;
    if !EPOCH_YEARS.contains(&epoch.year()) {
        return Err(omm_error(
            index,
            "EPOCH",
            format!("year {} is outside {EPOCH_YEARS:?}", epoch.year()),
        ));
    }
    let number = |key: &str| -> Result<f64, ElementsError> {
        let text = kw
            .get(key)
            .map(String::as_str)
            .or_else(|| OPTIONAL.iter().find(|(k, _)| *k == key).map(|(_, d)| *d))
            .unwrap_or_default()
            .trim();
        text.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| omm_error(index, key, format!("'{text}' is not a number")))
    };
    let in_range = |key: &str, ok: fn(f64) -> bool, rule: &str| -> Result<f64, ElementsError> {
        let x = number(key)?;
        if ok(x) {
            Ok(x)
        } else {
            Err(omm_error(
                index,
                key,
                format!("{} is outside {rule}", crate::domain::ShownNumber(x)),
            ))
        }
    };
    let mean_motion = in_range("MEAN_MOTION", |x| x > 0.0 && x < 20.0, "(0, 20) rev/day")?;
    let eccentricity = in_range("ECCENTRICITY", |x| (0.0..1.0).contains(&x), "[0, 1)")?;
    let inclination = in_range(
        "INCLINATION",
        |x| (0.0..=180.0).contains(&x),
        "[0, 180] deg",
    )?;
    let angle = |x: f64| (-360.0..=360.0).contains(&x);
    let raan = in_range("RA_OF_ASC_NODE", angle, "[-360, 360] deg")?;
    let argp = in_range("ARG_OF_PERICENTER", angle, "[-360, 360] deg")?;
    let mean_anomaly = in_range("MEAN_ANOMALY", angle, "[-360, 360] deg")?;
    let integer = |key: &str| -> Result<u64, ElementsError> {
        let x = number(key)?;
        if x >= 0.0 && x.fract() == 0.0 && x < 1e12 {
            Ok(x as u64)
        } else {
            Err(omm_error(
                index,
                key,
                format!("{x} is not a non-negative integer"),
            ))
        }
    };
    let norad_id = integer("NORAD_CAT_ID")?;
    if norad_id == 0 {
        return Err(omm_error(
            index,
            "NORAD_CAT_ID",
            "0 is not a catalogue number",
        ));
    }
    let classification = kw
        .get("CLASSIFICATION_TYPE")
        .map(|s| s.trim().to_owned())
        .unwrap_or_else(|| "U".into());
    if !matches!(classification.as_str(), "U" | "C" | "S") {
        return Err(omm_error(
            index,
            "CLASSIFICATION_TYPE",
            format!("'{classification}' is not U, C or S"),
        ));
    }
    let mut object = Map::new();
    let mut put = |key: &str, v: Value| {
        object.insert(key.to_owned(), v);
    };
    if let Some(name) = kw.get("OBJECT_NAME") {
        put("OBJECT_NAME", Value::String(name.trim().to_owned()));
    }
    if let Some(id) = kw.get("OBJECT_ID") {
        put("OBJECT_ID", Value::String(id.trim().to_owned()));
    }
    put(
        "EPOCH",
        Value::String(epoch.format("%Y-%m-%dT%H:%M:%S%.f").to_string()),
    );
    for (key, x) in [
        ("MEAN_MOTION", mean_motion),
        ("ECCENTRICITY", eccentricity),
        ("INCLINATION", inclination),
        ("RA_OF_ASC_NODE", raan),
        ("ARG_OF_PERICENTER", argp),
        ("MEAN_ANOMALY", mean_anomaly),
        ("BSTAR", number("BSTAR")?),
        ("MEAN_MOTION_DOT", number("MEAN_MOTION_DOT")?),
        ("MEAN_MOTION_DDOT", number("MEAN_MOTION_DDOT")?),
    ] {
        put(key, Value::from(x));
    }
    put("NORAD_CAT_ID", Value::from(norad_id));
    put(
        "EPHEMERIS_TYPE",
        Value::from(integer("EPHEMERIS_TYPE")?.min(9)),
    );
    put("ELEMENT_SET_NO", Value::from(integer("ELEMENT_SET_NO")?));
    put("REV_AT_EPOCH", Value::from(integer("REV_AT_EPOCH")?));
    put("CLASSIFICATION_TYPE", Value::String(classification));
    let elements: sgp4::Elements = serde_json::from_value(Value::Object(object))
        .map_err(|e| omm_error(index, "document", e.to_string()))?;
    check_sgp4(&elements).map_err(|m| omm_error(index, "MEAN_MOTION", m))?;
    Ok(ElementSet::new(elements, format, source))
}

/// Parses KVN messages: a `CCSDS_OMM_VERS` line starts each; `COMMENT` lines and blank
/// lines are skipped; a trailing `[units]` is dropped from a value.
pub fn parse_omm_kvn(text: &str, source: &str) -> Result<Vec<ElementSet>, ElementsError> {
    let mut messages: Vec<Keywords> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with("COMMENT") {
            continue;
        }
        let Some((key, value)) = line.split_once('=') else {
            return Err(omm_error(
                messages.len().max(1),
                "document",
                format!("line {}: expected KEYWORD = value", i + 1),
            ));
        };
        let key = key.trim().to_owned();
        let value = match value.trim().rsplit_once('[') {
            Some((v, units)) if units.ends_with(']') => v.trim(),
            _ => value.trim(),
        };
        if key == "CCSDS_OMM_VERS" {
            messages.push(Keywords::new());
        }
        let index = messages.len();
        let Some(current) = messages.last_mut() else {
            return Err(omm_error(
                1,
                "CCSDS_OMM_VERS",
                format!("line {}: the message must start with CCSDS_OMM_VERS", i + 1),
            ));
        };
        add_keyword(index, current, key, value.to_owned(), &[])?;
    }
    messages
        .iter()
        .enumerate()
        .map(|(i, kw)| element_set(i + 1, kw, ElementFormat::OmmKvn, source))
        .collect()
}

/// Replaces the five predefined XML entities.
fn xml_unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// The value of the attribute `name` in a start tag's text (`KEY a="x" b='y'`).
fn xml_attribute(tag: &str, name: &str) -> Option<String> {
    let mut rest = tag;
    while let Some(at) = rest.find(name) {
        let after = rest[at + name.len()..].trim_start();
        let before_ok = rest[..at].ends_with(char::is_whitespace);
        if before_ok && let Some(value) = after.strip_prefix('=') {
            let value = value.trim_start();
            let quote = value.chars().next().filter(|c| *c == '"' || *c == '\'')?;
            let end = value[1..].find(quote)?;
            return Some(xml_unescape(&value[1..=end]));
        }
        rest = &rest[at + name.len()..];
    }
    None
}

/// The leaf elements `<KEY …>value</KEY>` whose names are upper-case keywords, in a
/// message's XML text.
fn xml_keywords(index: usize, xml: &str) -> Result<Keywords, ElementsError> {
    let mut kw = Keywords::new();
    let mut rest = xml;
    while let Some(open) = rest.find('<') {
        rest = &rest[open + 1..];
        let name_len = rest
            .find(|c: char| !(c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_'))
            .unwrap_or(rest.len());
        if name_len == 0 {
            continue;
        }
        let name = &rest[..name_len];
        let Some(gt) = rest.find('>') else {
            return Err(omm_error(index, name, "unterminated start tag"));
        };
        if rest[..gt].ends_with('/') {
            rest = &rest[gt + 1..];
            continue;
        }
        let body = &rest[gt + 1..];
        let close = format!("</{name}>");
        let Some(end) = body.find(&close) else {
            return Err(omm_error(index, name, format!("no closing {close}")));
        };
        let value = &body[..end];
        if value.contains('<') {
            return Err(omm_error(
                index,
                name,
                "a keyword element holds other elements",
            ));
        }
        // A user-defined parameter is `<USER_DEFINED parameter="X">` in XML (CCSDS
        // 505.0-B NDM/XML; Space-Track's OMM carries SEMIMAJOR_AXIS, PERIOD, … so), the
        // keyword `USER_DEFINED_X` of the KVN.
        let key = if name == "USER_DEFINED" {
            let parameter = xml_attribute(&rest[..gt], "parameter").ok_or_else(|| {
                omm_error(index, name, "a USER_DEFINED element names no parameter")
            })?;
            Some(format!("USER_DEFINED_{parameter}"))
        } else {
            (name != "COMMENT").then(|| name.to_owned())
        };
        if let Some(key) = key {
            add_keyword(index, &mut kw, key, xml_unescape(value.trim()), &[])?;
        }
        rest = &body[end + close.len()..];
    }
    Ok(kw)
}

/// Parses XML: every `<omm>` element (alone or inside an `<ndm>`).
pub fn parse_omm_xml(text: &str, source: &str) -> Result<Vec<ElementSet>, ElementsError> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(start) = rest.find("<omm").filter(|&s| {
        rest[s + 4..]
            .chars()
            .next()
            .is_some_and(|c| c == '>' || c.is_whitespace())
    }) {
        let index = out.len() + 1;
        let Some(end) = rest[start..].find("</omm>") else {
            return Err(omm_error(index, "document", "no closing </omm>"));
        };
        let kw = xml_keywords(index, &rest[start..start + end])?;
        out.push(element_set(index, &kw, ElementFormat::OmmXml, source)?);
        rest = &rest[start + end + 6..];
    }
    if out.is_empty() {
        return Err(omm_error(1, "document", "no <omm> element"));
    }
    Ok(out)
}

/// Parses JSON: one object of OMM keywords or an array of them; numbers may be JSON
/// numbers or strings.
pub fn parse_omm_json(text: &str, source: &str) -> Result<Vec<ElementSet>, ElementsError> {
    // serde_json keeps the last of a repeated key: a repeated keyword is refused first
    if let Err(crate::input::InputError::DuplicateKey { row, field, .. }) =
        crate::input::json::check_duplicate_keys(text.as_bytes())
    {
        let keyword = field.rsplit('.').next().unwrap_or(&field);
        return Err(omm_error(
            row.map_or(1, |r| r as usize),
            keyword,
            "is given twice in one message",
        ));
    }
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let value: Value = serde_json::from_str(text)
        .map_err(|e| omm_error(1, "document", format!("not JSON: {e}")))?;
    let objects = match value {
        Value::Array(items) => items,
        object @ Value::Object(_) => vec![object],
        _ => return Err(omm_error(1, "document", "expected an object or an array")),
    };
    objects
        .into_iter()
        .enumerate()
        .map(|(i, v)| {
            let Value::Object(map) = v else {
                return Err(omm_error(i + 1, "document", "expected an object"));
            };
            let mut kw = Keywords::new();
            for (k, v) in map {
                let text = match v {
                    Value::String(s) => s,
                    Value::Number(n) => n.to_string(),
                    Value::Null => continue,
                    other => {
                        return Err(omm_error(
                            i + 1,
                            &k,
                            format!("{other} is not a string or number"),
                        ));
                    }
                };
                add_keyword(i + 1, &mut kw, k, text, CATALOGUE_JSON_FIELDS)?;
            }
            element_set(i + 1, &kw, ElementFormat::OmmJson, source)
        })
        .collect()
}
