//! Two-line element sets (NORAD/Space Force format; Vallado et al. 2006, App. A): one
//! or many, each optionally preceded by a name line (3LE, with or without the `0 `
//! prefix). Checksums (modulo 10 of the digits, `-` counting 1) and epochs (year and
//! day of year) are checked here, naming the line; the fields are read by `sgp4`.

use chrono::Datelike;

use super::{EPOCH_YEARS, ElementFormat, ElementSet, ElementsError, check_sgp4};

/// The TLE checksum of the first 68 characters of a line: the sum of its digits plus
/// one for every `-`, modulo 10.
fn checksum(line: &[u8]) -> u32 {
    line.iter()
        .take(68)
        .map(|&c| match c {
            b'0'..=b'9' => u32::from(c - b'0'),
            b'-' => 1,
            _ => 0,
        })
        .sum::<u32>()
        % 10
}

fn tle_error(line: usize, what: &'static str, message: String) -> ElementsError {
    ElementsError::Tle {
        line,
        what,
        message,
    }
}

/// Checks one data line's length, its checksum and (line 1) its epoch.
fn check_line(n: usize, text: &str, first: bool) -> Result<(), ElementsError> {
    let b = text.as_bytes();
    if b.len() != 69 || !text.is_ascii() {
        return Err(tle_error(
            n,
            "format",
            format!(
                "a TLE line has 69 ASCII characters, this one {}",
                text.chars().count()
            ),
        ));
    }
    let expected = checksum(b);
    match b[68] {
        d @ b'0'..=b'9' if u32::from(d - b'0') == expected => {}
        d => {
            return Err(tle_error(
                n,
                "checksum",
                format!(
                    "checksum is '{}', the line's digits give {expected}",
                    d as char
                ),
            ));
        }
    }
    if first {
        let epoch = &text[18..32];
        let bad = |why: String| Err(tle_error(n, "epoch", format!("epoch '{epoch}': {why}")));
        let (Ok(yy), Ok(day)) = (epoch[..2].parse::<i32>(), epoch[2..].trim().parse::<f64>())
        else {
            return bad("not YYDDD.DDDDDDDD".into());
        };
        let year = if yy < 57 { 2000 + yy } else { 1900 + yy };
        let days_in_year = if chrono::NaiveDate::from_ymd_opt(year, 2, 29).is_some() {
            366.0
        } else {
            365.0
        };
        if !(day.is_finite() && (1.0..days_in_year + 1.0).contains(&day)) {
            return bad(format!(
                "day of year {day} is outside 1–{days_in_year} of {year}"
            ));
        }
        if !EPOCH_YEARS.contains(&year) {
            return bad(format!("year {year} is outside {EPOCH_YEARS:?}"));
        }
    }
    Ok(())
}

/// Parses every element set in `text` (blank lines ignored), the first bad line failing
/// the whole text.
pub fn parse_tle(text: &str, source: &str) -> Result<Vec<ElementSet>, ElementsError> {
    let lines: Vec<(usize, &str)> = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches(['\r', ' ', '\t'])))
        .filter(|(_, l)| !l.trim().is_empty())
        .collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let (n, l) = lines[i];
        let name = if l.starts_with("1 ") {
            None
        } else if l.starts_with("2 ") {
            return Err(tle_error(
                n,
                "format",
                "line 2 of an element set without its line 1".into(),
            ));
        } else {
            i += 1;
            Some(l.strip_prefix("0 ").unwrap_or(l).trim().to_owned())
        };
        let Some(&(n1, l1)) = lines.get(i) else {
            return Err(tle_error(
                n,
                "format",
                "a name line without an element set after it".into(),
            ));
        };
        if !l1.starts_with("1 ") {
            return Err(tle_error(n1, "format", "expected line 1 ('1 …')".into()));
        }
        let Some(&(n2, l2)) = lines.get(i + 1).filter(|(_, l)| l.starts_with("2 ")) else {
            return Err(tle_error(
                n1,
                "format",
                "line 1 without a line 2 ('2 …') after it".into(),
            ));
        };
        check_line(n1, l1, true)?;
        check_line(n2, l2, false)?;
        let elements = sgp4::Elements::from_tle(name, l1.as_bytes(), l2.as_bytes())
            .map_err(|e| tle_error(n1, "elements", format!("lines {n1}–{n2}: {e}")))?;
        check_sgp4(&elements).map_err(|m| tle_error(n1, "elements", m))?;
        debug_assert!(EPOCH_YEARS.contains(&elements.datetime.year()));
        out.push(ElementSet::new(elements, ElementFormat::Tle, source));
        i += 2;
    }
    Ok(out)
}
