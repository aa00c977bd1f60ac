//! Orbital element sets as catalogues publish them — two-line element sets (TLE) and
//! CCSDS Orbit Mean-Elements Messages (OMM, CCSDS 502.0-B-3, in KVN, XML or the JSON
//! that catalogues serve) — and their SGP4 propagation to the daily elements the
//! engine uses.
//!
//! Parsing and propagation are pure (text in, values out); the store keeps the parsed
//! sets per satellite, the API and the command line bring them in. SGP4 is the `sgp4`
//! crate (Vallado et al. 2006 revision, WGS-72 constants, as TLEs and OMMs require).
//!
//! # The elements the engine gets
//! For a day without elements of its own, [`fill_records`] takes the element set nearest
//! in time to the day's 00:00 UTC (within [`MAX_ELEMENT_SET_DISTANCE_DAYS`]), propagates
//! it with SGP4 (AFSPC compatibility mode, [`teme_state_km`]) to 00:00 UTC and converts the TEME position and velocity into
//! **osculating** Keplerian elements ([`crate::physics::orbit::KeplerElements::from_position_velocity`]).
//! TEME is taken as the engine's mean equator and equinox of date: the two differ by the
//! nutation in right ascension and obliquity (< 20″), far below the attitude's
//! 0.1° scale. Osculating rather than mean: the short-period J2 terms (a within
//! ≈ ±10 km, e within ≈ ±0.001 for SCD1/SCD2) stay in the day's elements, as they do in
//! a control centre's daily orbit determination; the engine's own J2 drift then runs
//! from them. Records carrying their own elements keep them.

mod omm;
mod propagate;
mod tle;

pub use omm::{parse_omm_json, parse_omm_kvn, parse_omm_xml};
pub use propagate::{
    ElementSetUse, MAX_ELEMENT_SET_DISTANCE_DAYS, fill_records, nearest, osculating_at,
    teme_state_km,
};
pub use tle::parse_tle;

use chrono::NaiveDateTime;
use serde::{Deserialize, Serialize};

/// The encodings of an element set that spinaxis reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum ElementFormat {
    /// Two-line element sets, with or without name lines (2LE / 3LE).
    Tle,
    /// CCSDS OMM in keyword = value notation.
    OmmKvn,
    /// CCSDS OMM in XML (one `<omm>` or an `<ndm>` of several).
    OmmXml,
    /// OMM keywords as a JSON object or array of objects (as catalogues serve them).
    OmmJson,
}

impl ElementFormat {
    /// The stored name (`tle`, `omm-kvn`, `omm-xml`, `omm-json`).
    pub fn as_str(self) -> &'static str {
        match self {
            ElementFormat::Tle => "tle",
            ElementFormat::OmmKvn => "omm-kvn",
            ElementFormat::OmmXml => "omm-xml",
            ElementFormat::OmmJson => "omm-json",
        }
    }

    /// The format of a stored name.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Tle, Self::OmmKvn, Self::OmmXml, Self::OmmJson]
            .into_iter()
            .find(|f| f.as_str() == name)
    }

    /// The format a text is written in, from its first characters: `{`/`[` JSON, `<` XML,
    /// a `CCSDS_OMM_VERS` keyword KVN, anything else TLE.
    pub fn sniff(text: &str) -> Self {
        let t = text.trim_start_matches('\u{feff}').trim_start();
        if t.starts_with('{') || t.starts_with('[') {
            ElementFormat::OmmJson
        } else if t.starts_with('<') {
            ElementFormat::OmmXml
        } else if t
            .lines()
            .any(|l| l.trim_start().starts_with("CCSDS_OMM_VERS"))
        {
            ElementFormat::OmmKvn
        } else {
            ElementFormat::Tle
        }
    }
}

/// One element set: SGP4 mean elements (Kozai mean motion, TEME) at an epoch.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementSet {
    /// Epoch (UTC).
    pub epoch: NaiveDateTime,
    /// NORAD catalogue number.
    pub norad_id: u64,
    /// Object name, when the set carries one.
    pub object_name: Option<String>,
    /// The encoding it came in.
    pub format: ElementFormat,
    /// Who brought it in (`api:<token name>`, `cli:<file>`).
    pub source: String,
    /// The elements as SGP4 takes them.
    pub elements: sgp4::Elements,
}

impl ElementSet {
    /// The international designator the set carries (a TLE's line 1 columns 10–17, an
    /// OMM's `OBJECT_ID`) in its full form `YYYY-NNNP{PP}`: "93009B" and "1993-009B" are
    /// both 1993-009B (a two-digit year below 57 is 20YY, as for TLE epochs). `None` when
    /// the set carries none or something that is no designator.
    pub fn international_designator(&self) -> Option<String> {
        full_international_designator(self.elements.international_designator.as_deref()?)
    }

    fn new(elements: sgp4::Elements, format: ElementFormat, source: &str) -> Self {
        ElementSet {
            epoch: elements.datetime,
            norad_id: elements.norad_id,
            object_name: elements.object_name.clone(),
            format,
            source: source.to_owned(),
            elements,
        }
    }
}

/// `text` as a full international designator `YYYY-NNNP{PP}`: already full, or the TLE's
/// short `YYNNNP{PP}` (a year below 57 is 20YY); surrounding blanks and the letters' case
/// do not matter. `None` when it is neither.
pub fn full_international_designator(text: &str) -> Option<String> {
    let t = text.trim().to_ascii_uppercase();
    let full = if t.len() >= 6 && t.as_bytes().get(4) != Some(&b'-') && t.is_ascii() {
        let yy: u16 = t.get(0..2)?.parse().ok()?;
        let year = if yy < 57 { 2000 + yy } else { 1900 + yy };
        format!("{year}-{}", &t[2..])
    } else {
        t
    };
    crate::domain::is_valid_international_designator(&full).then_some(full)
}

/// Why an upload of element sets was refused; each names the line (TLE) or the field
/// (OMM) at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ElementsError {
    /// A TLE line is wrong: `what` is `checksum`, `epoch`, `format` or `elements`.
    #[error("line {line}: {message}")]
    Tle {
        /// 1-based line of the upload.
        line: usize,
        /// Which check failed.
        what: &'static str,
        /// What is wrong.
        message: String,
    },
    /// An OMM keyword is missing, malformed or out of range.
    #[error("OMM {index}, {field}: {message}")]
    Omm {
        /// 1-based message number in the upload.
        index: usize,
        /// The OMM keyword (`EPOCH`, `MEAN_MOTION`, …) or `document`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The upload holds no element set.
    #[error("the upload holds no element set")]
    Empty,
}

impl ElementsError {
    /// The row (TLE line or OMM number) the error is about.
    pub fn row(&self) -> Option<u64> {
        match self {
            ElementsError::Tle { line, .. } => Some(*line as u64),
            ElementsError::Omm { index, .. } => Some(*index as u64),
            ElementsError::Empty => None,
        }
    }

    /// The field the error is about (`checksum`, `epoch`, an OMM keyword, …).
    pub fn field(&self) -> Option<String> {
        match self {
            ElementsError::Tle { what, .. } => Some((*what).to_owned()),
            ElementsError::Omm { field, .. } => Some(field.clone()),
            ElementsError::Empty => None,
        }
    }
}

/// Parses an upload in `format`; every set is checked, the first error is returned. A
/// leading UTF-8 byte-order mark (Windows Notepad writes one) is not part of the text.
pub fn parse(
    text: &str,
    format: ElementFormat,
    source: &str,
) -> Result<Vec<ElementSet>, ElementsError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let sets = match format {
        ElementFormat::Tle => parse_tle(text, source)?,
        ElementFormat::OmmKvn => parse_omm_kvn(text, source)?,
        ElementFormat::OmmXml => parse_omm_xml(text, source)?,
        ElementFormat::OmmJson => parse_omm_json(text, source)?,
    };
    if sets.is_empty() {
        return Err(ElementsError::Empty);
    }
    Ok(sets)
}

/// Whether SGP4 can start from the elements (a decayed or hyperbolic set cannot).
fn check_sgp4(elements: &sgp4::Elements) -> Result<(), String> {
    sgp4::Constants::from_elements_afspc_compatibility_mode(elements)
        .map(|_| ())
        .map_err(|e| format!("SGP4 cannot start from these elements: {e}"))
}

/// Epoch years an element set may have (the first artificial satellite … the last year
/// spinaxis accepts).
const EPOCH_YEARS: std::ops::RangeInclusive<i32> = 1957..=crate::domain::LAST_YEAR;

#[cfg(test)]
mod tests;
