//! The AEM writer never panics, and every message it writes reads back under the ADM v2
//! KVN rules (CCSDS 504.0-B-2 §4: `KEY = value` header and metadata lines in their
//! sections, one data line per sample with the sample's epoch, angles in range, the spin
//! rate as 6 × W deg/s) with the object name it was given.
//!
//! Shared by the cargo-fuzz target `fuzz/fuzz_targets/aem_writer.rs` (libFuzzer) and the
//! stable-toolchain smoke run `tests/fuzz/` (scripts/test).

use arbitrary::{Result, Unstructured};
use spinaxis::products::aem::{DEG_S_PER_RPM, ccsds_epoch, write_aem};
use spinaxis::products::{ForecastSample, ProductMeta};

fn build(u: &mut Unstructured) -> Result<(ProductMeta, Vec<ForecastSample>)> {
    // Mostly the characters of names and comments, now and then one that cannot stand on
    // a KVN line (or any byte), which the writer must refuse.
    let text = |u: &mut Unstructured| -> Result<String> {
        const PLAIN: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_ .";
        const ODD: [&str; 10] = [
            "=", "\n", "\r", "\t", "#", "\u{e9}", "\0", "/", ":", "\u{7f}",
        ];
        let n = u.int_in_range(0..=24)?;
        let mut out = String::with_capacity(n);
        for _ in 0..n {
            let b: u8 = u.arbitrary()?;
            if b < 240 {
                out.push(char::from(PLAIN[usize::from(b) % PLAIN.len()]));
            } else if b < 250 {
                out.push_str(ODD[usize::from(b - 240)]);
            } else {
                out.push_str(&String::from_utf8_lossy(&[u.arbitrary::<u8>()?]));
            }
        }
        Ok(out)
    };
    let meta = ProductMeta {
        object_name: text(u)?,
        object_id: text(u)?,
        international_designator: if u.arbitrary()? { Some(text(u)?) } else { None },
        originator: text(u)?,
        creation_date: chrono::NaiveDate::from_ymd_opt(2026, 1, 1)
            .and_then(|d| d.and_hms_opt(0, 0, 0))
            .expect("a real time"),
        message_id: if u.arbitrary()? { Some(text(u)?) } else { None },
        comments: vec![text(u)?],
    };
    let n = u.int_in_range(0..=30)?;
    let mut date = chrono::NaiveDate::from_ymd_opt(1990, 1, 1).expect("a real day")
        + chrono::Days::new(u.int_in_range(0..=40_000)?);
    let mut samples = Vec::with_capacity(n);
    for k in 0..n {
        let pick = |u: &mut Unstructured, lo: f64, hi: f64| -> Result<f64> {
            Ok(if u.arbitrary::<u8>()? == 0 {
                u.arbitrary::<f64>()? // anything, NaN and infinities included
            } else {
                lo + (hi - lo) * f64::from(u.arbitrary::<u32>()?) / f64::from(u32::MAX)
            })
        };
        samples.push(ForecastSample {
            date,
            lead_days: k as i64 + 1,
            alpha_deg: pick(u, 0.0, 359.999_999)?,
            delta_deg: pick(u, -90.0, 90.0)?,
            w_rpm: pick(u, 0.001, 1000.0)?,
            sun_aspect_deg: pick(u, 0.0, 180.0)?,
            sun_aspect_out_of_band: u.arbitrary()?,
            uncertainty: if u.arbitrary()? {
                Some(spinaxis::products::SampleUncertainty {
                    axis_cone_90_deg: pick(u, 0.0, 180.0)?,
                    w_sigma_rpm: pick(u, 0.0, 10.0)?,
                    sun_aspect_sigma_deg: pick(u, 0.0, 90.0)?,
                    sun_aspect_out_of_band_probability: pick(u, 0.0, 1.0)?,
                })
            } else {
                None
            },
        });
        date = date + chrono::Days::new(u.int_in_range(0..=3)?);
    }
    Ok((meta, samples))
}

fn value<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    text.lines()
        .filter_map(|l| l.split_once(" = "))
        .find(|(k, _)| k.trim() == key)
        .map(|(_, v)| v)
}

/// Checks one input; panics when a property fails. Returns the message written and its
/// samples (for a round trip through an independent parser), `None` when the input
/// built no message or the writer refused it.
pub fn check(data: &[u8]) -> Option<(String, Vec<ForecastSample>)> {
    let mut u = Unstructured::new(data);
    let Ok((meta, samples)) = build(&mut u) else {
        return None;
    };
    let Ok(text) = write_aem(&meta, &samples) else {
        return None;
    };
    // Sections in order, each opened and closed once.
    let lines: Vec<&str> = text.lines().collect();
    let at = |marker: &str| {
        let found: Vec<usize> = (0..lines.len()).filter(|&i| lines[i] == marker).collect();
        assert_eq!(found.len(), 1, "{marker} appears {} times", found.len());
        found[0]
    };
    let (meta_start, meta_stop) = (at("META_START"), at("META_STOP"));
    let (data_start, data_stop) = (at("DATA_START"), at("DATA_STOP"));
    assert!(meta_start < meta_stop && meta_stop < data_start && data_start < data_stop);
    assert_eq!(lines[0], "CCSDS_AEM_VERS = 2.0");
    for l in lines[1..meta_start]
        .iter()
        .chain(&lines[meta_start + 1..meta_stop])
    {
        assert!(
            l.is_empty() || l.starts_with("COMMENT ") || l.contains(" = "),
            "not a KVN line: {l:?}"
        );
    }
    assert_eq!(value(&text, "OBJECT_NAME"), Some(meta.object_name.as_str()));
    assert_eq!(
        value(&text, "OBJECT_ID"),
        Some(
            meta.international_designator
                .as_deref()
                .unwrap_or(meta.object_id.as_str())
        )
    );
    assert_eq!(value(&text, "ATTITUDE_TYPE"), Some("SPIN"));
    let data: Vec<&str> = lines[data_start + 1..data_stop]
        .iter()
        .copied()
        .filter(|l| !l.starts_with("COMMENT"))
        .collect();
    assert_eq!(data.len(), samples.len());
    assert_eq!(
        value(&text, "START_TIME"),
        Some(ccsds_epoch(samples[0].date).as_str())
    );
    for (line, s) in data.iter().zip(&samples) {
        let f: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(f.len(), 5, "{line}");
        assert_eq!(f[0], ccsds_epoch(s.date));
        let n: Vec<f64> = f[1..]
            .iter()
            .map(|x| x.parse().expect("a number"))
            .collect();
        assert!(
            (0.0..=360.0).contains(&n[0]) && (-90.0..=90.0).contains(&n[1]),
            "{line}"
        );
        assert!((0.0..=360.0).contains(&n[2]), "{line}");
        let vel = s.w_rpm * DEG_S_PER_RPM;
        assert!(
            (n[3] - vel).abs() <= 5e-7 * vel.abs().max(1.0),
            "{line} vs {vel}"
        );
    }
    Some((text, samples))
}
