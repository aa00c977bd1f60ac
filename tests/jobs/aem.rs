//! The nightly AEM product against the CCSDS ADM v2 (504.0-B-2) KVN rules, by a checker
//! written here independently of the writer, and by an independent parser: the PyPI
//! `ccsds-ndm` library (3.x), run through `tests/jobs/aem_parse.py`.
//!
//! The parser runs under `$SPINAXIS_PYTHON` (default `python3`). `scripts/test`, the
//! project's test command, installs it and sets `SPINAXIS_REQUIRE_CCSDS_NDM=1`: there a
//! missing Python or `ccsds_ndm` package FAILS these tests. Only outside scripts/test (a
//! plain `cargo test`) do they skip without the parser, and then they say so on the
//! terminal itself (not in the captured test output), with the install command.

use std::collections::HashMap;

use chrono::{NaiveDate, NaiveDateTime};
use spinaxis::products::aem::write_aem;

use crate::independent_parser::IndependentParser;
use spinaxis::products::{ForecastSample, ProductMeta};

/// A seven-day forecast shaped like SCD2's after its last record of 12 Mar 2002 (seed 001
/// Table 2: α 267.84°, δ 56.80°, W 33.51 rpm, θ' 89.86°), drifting as Table 2 does.
fn scd2_like_forecast() -> Vec<ForecastSample> {
    let d0 = NaiveDate::from_ymd_opt(2002, 3, 13).unwrap();
    (0..7)
        .map(|k| ForecastSample {
            date: d0 + chrono::Days::new(k),
            lead_days: k as i64 + 1,
            alpha_deg: 267.3 - 0.55 * k as f64,
            delta_deg: 56.64 - 0.16 * k as f64,
            w_rpm: 33.53 + 0.02 * k as f64,
            sun_aspect_deg: 90.3 + 0.45 * k as f64,
            sun_aspect_out_of_band: false,
            uncertainty: None,
        })
        .collect()
}

fn meta() -> ProductMeta {
    ProductMeta {
        object_name: "SCD2".into(),
        object_id: "25504".into(),
        international_designator: Some("1998-060A".into()),
        originator: "SPINAXIS".into(),
        creation_date: NaiveDate::from_ymd_opt(2002, 3, 13)
            .unwrap()
            .and_hms_opt(2, 0, 0)
            .unwrap(),
        message_id: Some("SCD2-2002-03-13-nightly".into()),
        comments: vec![
            "forecast from the record of 2002-03-12, mode daily-update, model seed001".into(),
        ],
    }
}

// ---------------------------------------------------------------------------------------
// An ADM v2 KVN checker for one-segment SPIN AEMs, written from the standard's rules, not
// from the writer.

/// SPIN_ANGLE_VEL (deg/s) against 6 × W: the six decimals the file writes.
const WRITTEN_RATE_TOL_DEG_S: f64 = 1e-6;
/// SPIN_ALPHA/SPIN_DELTA (deg) against Meeus' precession: the six decimals written plus
/// rounding.
const WRITTEN_ANGLE_TOL_DEG: f64 = 2e-6;
/// SPIN_ANGLE (deg) against the spin phase integrated by the trapezoid rule: the six
/// decimals written of a phase of up to 360°.
const SPIN_PHASE_TOL_DEG: f64 = 1e-5;
/// The independent parser's numbers against ours, read from the same text (deg, deg/s).
const SAME_TEXT_TOL: f64 = 1e-9;

/// What the checker extracts from a valid AEM.
#[derive(Debug)]
struct CheckedAem {
    header: HashMap<String, String>,
    metadata: HashMap<String, String>,
    /// epoch, SPIN_ALPHA, SPIN_DELTA, SPIN_ANGLE, SPIN_ANGLE_VEL
    states: Vec<(NaiveDateTime, [f64; 4])>,
}

/// ADM v2 AEM header keys in their order (after the version line and COMMENTs).
const HEADER_KEYS: [&str; 4] = [
    "CLASSIFICATION",
    "CREATION_DATE",
    "ORIGINATOR",
    "MESSAGE_ID",
];
const HEADER_REQUIRED: [&str; 2] = ["CREATION_DATE", "ORIGINATOR"];
/// ADM v2 AEM metadata keys in their order.
const META_KEYS: [&str; 15] = [
    "OBJECT_NAME",
    "OBJECT_ID",
    "CENTER_NAME",
    "REF_FRAME_A",
    "REF_FRAME_B",
    "TIME_SYSTEM",
    "START_TIME",
    "USEABLE_START_TIME",
    "USEABLE_STOP_TIME",
    "STOP_TIME",
    "ATTITUDE_TYPE",
    "EULER_ROT_SEQ",
    "ANGVEL_FRAME",
    "INTERPOLATION_METHOD",
    "INTERPOLATION_DEGREE",
];
const META_REQUIRED: [&str; 8] = [
    "OBJECT_NAME",
    "OBJECT_ID",
    "REF_FRAME_A",
    "REF_FRAME_B",
    "TIME_SYSTEM",
    "START_TIME",
    "STOP_TIME",
    "ATTITUDE_TYPE",
];
/// ADM v2 attitude types (v1's QUATERNION/RATE etc. are not valid in v2).
const ATTITUDE_TYPES_V2: [&str; 9] = [
    "QUATERNION",
    "QUATERNION/DERIVATIVE",
    "QUATERNION/ANGVEL",
    "EULER_ANGLE",
    "EULER_ANGLE/DERIVATIVE",
    "EULER_ANGLE/ANGVEL",
    "SPIN",
    "SPIN/NUTATION",
    "SPIN/NUTATION_MOM",
];

fn parse_epoch(s: &str) -> Result<NaiveDateTime, String> {
    // CCSDS ASCII time code A: YYYY-MM-DDThh:mm:ss[.d…]
    NaiveDateTime::parse_from_str(s, "%Y-%m-%dT%H:%M:%S%.f")
        .map_err(|e| format!("bad epoch {s:?}: {e}"))
}

fn key_value(line: &str) -> Option<(&str, &str)> {
    let (k, v) = line.split_once('=')?;
    let k = k.trim();
    if k.is_empty()
        || !k
            .chars()
            .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
    {
        return None;
    }
    Some((k, v.trim()))
}

/// Keys of a section must be known and appear in the standard's order, each once.
fn check_order(section: &str, keys: &[&str], order: &[&str]) -> Result<(), String> {
    let mut last = None;
    for k in keys {
        let pos = order
            .iter()
            .position(|o| o == k)
            .ok_or(format!("{section}: unknown key {k}"))?;
        if let Some(l) = last
            && pos <= l
        {
            return Err(format!("{section}: key {k} out of order or repeated"));
        }
        last = Some(pos);
    }
    Ok(())
}

fn check_aem(text: &str) -> Result<CheckedAem, String> {
    if !text.is_ascii() || text.contains('\t') {
        return Err("KVN must be ASCII without tabs".into());
    }
    #[derive(PartialEq, Clone, Copy)]
    enum Section {
        Header,
        Meta,
        BetweenMetaAndData,
        Data,
        AfterData,
    }
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    match lines.next().and_then(key_value) {
        Some(("CCSDS_AEM_VERS", "2.0")) => {}
        other => {
            return Err(format!(
                "first line must be CCSDS_AEM_VERS = 2.0, got {other:?}"
            ));
        }
    }
    let mut section = Section::Header;
    let (mut header, mut metadata) = (HashMap::new(), HashMap::new());
    let (mut header_order, mut meta_order) = (Vec::new(), Vec::new());
    let mut states: Vec<(NaiveDateTime, [f64; 4])> = Vec::new();
    let mut seen_non_comment = false;
    for raw in lines {
        let line = raw.trim();
        let is_comment = line == "COMMENT" || line.starts_with("COMMENT ");
        match (section, line) {
            (Section::Header, "META_START") => {
                section = Section::Meta;
                seen_non_comment = false;
            }
            (Section::Meta, "META_STOP") => section = Section::BetweenMetaAndData,
            (Section::BetweenMetaAndData, "DATA_START") => {
                section = Section::Data;
                seen_non_comment = false;
            }
            (Section::Data, "DATA_STOP") => section = Section::AfterData,
            (Section::AfterData, _) => return Err(format!("content after DATA_STOP: {line}")),
            (Section::BetweenMetaAndData, _) => {
                return Err(format!("line between META_STOP and DATA_START: {line}"));
            }
            (_, _) if is_comment => {
                // COMMENTs are allowed only at the start of the header, metadata and data.
                if seen_non_comment {
                    return Err(format!(
                        "COMMENT after the first keyword of its section: {line}"
                    ));
                }
            }
            (Section::Header, _) => {
                let (k, v) =
                    key_value(line).ok_or(format!("header line is not KEY = value: {line}"))?;
                header_order.push(k.to_string());
                header.insert(k.to_string(), v.to_string());
                seen_non_comment = true;
            }
            (Section::Meta, _) => {
                let (k, v) =
                    key_value(line).ok_or(format!("metadata line is not KEY = value: {line}"))?;
                if v.is_empty() {
                    return Err(format!("empty value for {k}"));
                }
                meta_order.push(k.to_string());
                metadata.insert(k.to_string(), v.to_string());
                seen_non_comment = true;
            }
            (Section::Data, _) => {
                seen_non_comment = true;
                let f: Vec<&str> = line.split_whitespace().collect();
                if f.len() != 5 {
                    return Err(format!(
                        "a SPIN data line has epoch + 4 values, got {}: {line}",
                        f.len()
                    ));
                }
                let epoch = parse_epoch(f[0])?;
                let mut v = [0.0; 4];
                for (i, x) in f[1..].iter().enumerate() {
                    v[i] = x.parse::<f64>().map_err(|_| format!("not a number: {x}"))?;
                    if !v[i].is_finite() {
                        return Err(format!("not finite: {x}"));
                    }
                }
                states.push((epoch, v));
            }
        }
    }
    if section != Section::AfterData {
        return Err("missing META_START/META_STOP/DATA_START/DATA_STOP".into());
    }
    let header_refs: Vec<&str> = header_order.iter().map(String::as_str).collect();
    check_order("header", &header_refs, &HEADER_KEYS)?;
    for k in HEADER_REQUIRED {
        if !header.contains_key(k) {
            return Err(format!("header: {k} missing"));
        }
    }
    parse_epoch(&header["CREATION_DATE"])?;
    let meta_refs: Vec<&str> = meta_order.iter().map(String::as_str).collect();
    check_order("metadata", &meta_refs, &META_KEYS)?;
    for k in META_REQUIRED {
        if !metadata.contains_key(k) {
            return Err(format!("metadata: {k} missing"));
        }
    }
    if !ATTITUDE_TYPES_V2.contains(&metadata["ATTITUDE_TYPE"].as_str()) {
        return Err(format!(
            "ATTITUDE_TYPE {} is not an ADM v2 type",
            metadata["ATTITUDE_TYPE"]
        ));
    }
    let start = parse_epoch(&metadata["START_TIME"])?;
    let stop = parse_epoch(&metadata["STOP_TIME"])?;
    if states.is_empty() {
        return Err("no data lines".into());
    }
    for w in states.windows(2) {
        if w[1].0 <= w[0].0 {
            return Err(format!("epochs not increasing: {} then {}", w[0].0, w[1].0));
        }
    }
    if start > states[0].0 || stop < states[states.len() - 1].0 || start > stop {
        return Err("START_TIME/STOP_TIME do not cover the data".into());
    }
    for (epoch, v) in &states {
        // units: SPIN_ALPHA/SPIN_DELTA/SPIN_ANGLE in degrees, SPIN_ANGLE_VEL in deg/s
        if !(0.0..360.0).contains(&v[0])
            || !(-90.0..=90.0).contains(&v[1])
            || !(0.0..360.0).contains(&v[2])
        {
            return Err(format!("{epoch}: angle out of its degree range: {v:?}"));
        }
    }
    Ok(CheckedAem {
        header,
        metadata,
        states,
    })
}

/// EME2000 α₀, δ₀ (deg) of a mean-of-date direction: Meeus, *Astronomical Algorithms* 2nd
/// ed., eqs. (21.3)–(21.4) run backwards (rotate by −z, −θ, −ζ), written here with the
/// scalar formulas, independently of the library's matrix code.
fn meeus_to_j2000_deg(alpha_deg: f64, delta_deg: f64, jd: f64) -> (f64, f64) {
    let t = (jd - 2_451_545.0) / 36_525.0;
    let arcsec = |x: f64| (x / 3600.0_f64).to_radians();
    let zeta = arcsec((2306.2181 + (0.30188 + 0.017998 * t) * t) * t);
    let z = arcsec((2306.2181 + (1.09468 + 0.018203 * t) * t) * t);
    let theta = arcsec((2004.3109 - (0.42665 + 0.041833 * t) * t) * t);
    let (a, d) = (alpha_deg.to_radians() - z, delta_deg.to_radians());
    let aa = d.cos() * a.sin();
    let bb = theta.cos() * d.cos() * a.cos() + theta.sin() * d.sin();
    let cc = -theta.sin() * d.cos() * a.cos() + theta.cos() * d.sin();
    let alpha0 = (aa.atan2(bb) - zeta).to_degrees().rem_euclid(360.0);
    (alpha0, cc.asin().to_degrees())
}

fn jd_of(date: NaiveDate) -> f64 {
    // 1970-01-01 00:00 UTC = JD 2440587.5
    2_440_587.5 + (date - NaiveDate::from_ymd_opt(1970, 1, 1).unwrap()).num_days() as f64
}

// Source: CCSDS 504.0-B-2 (ADM v2) KVN rules, encoded in `check_aem` independently of the
// writer; the EME2000 axis from Meeus' precession formulas (Astronomical Algorithms ch. 21).
#[test]
fn val_aem_follows_the_adm_v2_kvn_rules() {
    let samples = scd2_like_forecast();
    let text = write_aem(&meta(), &samples).unwrap();
    let aem = check_aem(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(aem.header["ORIGINATOR"], "SPINAXIS");
    assert_eq!(aem.metadata["ATTITUDE_TYPE"], "SPIN");
    assert_eq!(aem.metadata["TIME_SYSTEM"], "UTC");
    assert_eq!(aem.metadata["REF_FRAME_A"], "EME2000");
    assert_eq!(aem.metadata["REF_FRAME_B"], "SC_BODY_1");
    assert_eq!(aem.metadata["OBJECT_NAME"], "SCD2");
    assert_eq!(aem.metadata["START_TIME"], "2002-03-13T00:00:00.000");
    assert_eq!(aem.metadata["STOP_TIME"], "2002-03-19T00:00:00.000");
    assert_eq!(aem.states.len(), samples.len());
    for ((epoch, v), s) in aem.states.iter().zip(&samples) {
        assert_eq!(epoch.date(), s.date);
        // SPIN_ANGLE_VEL in deg/s: W (rpm) × 6, to the 6 decimals written
        assert!(
            (v[3] - s.w_rpm * 6.0).abs() < WRITTEN_RATE_TOL_DEG_S,
            "{v:?}"
        );
        // SPIN_ALPHA/SPIN_DELTA are the axis in EME2000 (Meeus' scalar precession formulas);
        let (a0, d0) = meeus_to_j2000_deg(s.alpha_deg, s.delta_deg, jd_of(s.date));
        assert!(
            (v[0] - a0).abs() < WRITTEN_ANGLE_TOL_DEG && (v[1] - d0).abs() < WRITTEN_ANGLE_TOL_DEG,
            "{v:?} vs {a0} {d0}"
        );
        // and the precession is really applied (2002: ≈ 0.03° of general precession)
        assert!((v[0] - s.alpha_deg).abs() > 1e-3);
    }
    // SPIN_ANGLE: phase from 0 at START_TIME, advancing by the integrated spin rate
    assert_eq!(aem.states[0].1[2], 0.0);
    let revs = 0.5 * (samples[0].w_rpm + samples[1].w_rpm) * 1440.0;
    assert!((aem.states[1].1[2] - revs.fract() * 360.0).abs() < SPIN_PHASE_TOL_DEG);
}

#[test]
fn checker_rejects_broken_messages() {
    // so the checker above can fail: each edit breaks one ADM v2 rule
    let good = write_aem(&meta(), &scd2_like_forecast()).unwrap();
    let cases: [(&str, String); 7] = [
        (
            "v1 version",
            good.replace("CCSDS_AEM_VERS = 2.0", "CCSDS_AEM_VERS = 1.0"),
        ),
        (
            "v1 attitude type",
            good.replace("ATTITUDE_TYPE = SPIN", "ATTITUDE_TYPE = QUATERNION/RATE"),
        ),
        (
            "missing OBJECT_ID",
            good.replace("OBJECT_ID = 1998-060A\n", ""),
        ),
        (
            "metadata order",
            good.replace(
                "OBJECT_NAME = SCD2\nOBJECT_ID = 1998-060A",
                "OBJECT_ID = 1998-060A\nOBJECT_NAME = SCD2",
            ),
        ),
        (
            "epochs not increasing",
            good.replace("2002-03-19T00:00:00.000 ", "2002-03-14T00:00:00.000 "),
        ),
        ("missing DATA_STOP", good.replace("DATA_STOP\n", "")),
        (
            "a data line short of a value",
            good.replacen(" 0.000000 ", " ", 1),
        ),
    ];
    for (what, text) in cases {
        assert!(check_aem(&text).is_err(), "checker accepted: {what}");
    }
}

// ---------------------------------------------------------------------------------------
// The independent parser.

/// The PyPI `ccsds-ndm` library through `tests/jobs/aem_parse.py`.
const AEM_PARSER: IndependentParser = IndependentParser {
    product: "AEM",
    script: "aem_parse.py",
    python_env: "SPINAXIS_PYTHON",
    require_env: "SPINAXIS_REQUIRE_CCSDS_NDM",
    install: "`pip install ccsds-ndm==3.1.1`",
};

/// Runs the Python checker on `text`. `None`: the parser is absent (skip). `Some(Err)`:
/// the parser rejected the file.
fn run_ccsds_ndm(text: &str) -> Option<Result<serde_json::Value, String>> {
    AEM_PARSER.parse(text, "aem")
}

// Source: the independent parser of the PyPI package ccsds-ndm 3.1.1.
#[test]
fn val_aem_is_read_by_the_ccsds_ndm_library() {
    let samples = scd2_like_forecast();
    let text = write_aem(&meta(), &samples).unwrap();
    let Some(parsed) = run_ccsds_ndm(&text) else {
        return;
    };
    let json = parsed.unwrap_or_else(|e| panic!("ccsds-ndm rejected our AEM: {e}\n{text}"));
    assert_eq!(json["version"], "2.0");
    assert_eq!(json["header"]["originator"], "SPINAXIS");
    assert_eq!(json["header"]["message_id"], "SCD2-2002-03-13-nightly-AEM");
    let m = &json["metadata"];
    assert_eq!(m["object_name"], "SCD2");
    assert_eq!(m["object_id"], "1998-060A");
    assert_eq!(m["center_name"], "EARTH");
    assert_eq!(m["ref_frame_a"], "EME2000");
    assert_eq!(m["ref_frame_b"], "SC_BODY_1");
    assert_eq!(m["time_system"], "UTC");
    assert_eq!(m["attitude_type"], "SPIN");
    assert_eq!(m["start_time"], "2002-03-13T00:00:00.000");
    assert_eq!(m["stop_time"], "2002-03-19T00:00:00.000");
    let states = json["states"].as_array().unwrap();
    assert_eq!(states.len(), samples.len());
    // the library reads the same numbers our checker reads
    let ours = check_aem(&text).unwrap();
    for (st, (epoch, v)) in states.iter().zip(&ours.states) {
        assert_eq!(parse_epoch(st[0].as_str().unwrap()).unwrap(), *epoch);
        for i in 0..4 {
            assert!((st[i + 1].as_f64().unwrap() - v[i]).abs() < SAME_TEXT_TOL);
        }
    }
}

// Source: the independent parser of the PyPI package ccsds-ndm 3.1.1.
#[test]
fn val_ccsds_ndm_rejects_a_broken_aem() {
    // the independent parser can fail: an attitude type that ADM v2 does not define
    let text = write_aem(&meta(), &scd2_like_forecast())
        .unwrap()
        .replace("ATTITUDE_TYPE = SPIN", "ATTITUDE_TYPE = SPINNING");
    let Some(parsed) = run_ccsds_ndm(&text) else {
        return;
    };
    assert!(
        parsed.is_err(),
        "ccsds-ndm accepted ATTITUDE_TYPE = SPINNING"
    );
}

// ---------------------------------------------------------------------------------------
// The product the nightly job really writes, from the bundled data.

async fn nightly_aem(satellite: &str, date: &str) -> String {
    use spinaxis::jobs::runner::{NightlyConfig, NightlyRunner, Trigger};
    let dir = tempfile::tempdir().unwrap();
    let settings = spinaxis::config::Settings::for_db(dir.path().join("aem.db"));
    let store = spinaxis::api::open_store(&settings).await.unwrap();
    let runner = NightlyRunner::new(store.clone(), NightlyConfig::default());
    runner
        .run(
            date.parse().unwrap(),
            Trigger::Cli,
            false,
            &spinaxis::work::Work::new(),
        )
        .await
        .unwrap();
    let product = store
        .latest_product(satellite, "aem")
        .await
        .unwrap()
        .unwrap();
    store.close().await;
    product.content
}

// Source: CCSDS 504.0-B-2 KVN rules (`check_aem`) and the ccsds-ndm 3.1.1 parser.
#[tokio::test]
async fn val_the_nightly_aem_passes_both_checks() {
    // SCD2's forecast after its last record (seed 001 Table 2, 12 Mar 2002)
    let text = nightly_aem("SCD2", "2002-03-13").await;
    let aem = check_aem(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(aem.states.len(), 7);
    // CCSDS 504.0-B-2's OBJECT_ID: SCD2's international designator, its NORAD id in a
    // comment.
    assert_eq!(aem.metadata["OBJECT_ID"], "1998-060A");
    assert!(
        text.contains(
            "\nCOMMENT OBJECT_ID: international designator; NORAD catalogue number 25504\n"
        ),
        "{text}"
    );
    assert_eq!(aem.metadata["START_TIME"], "2002-03-13T00:00:00.000");
    // SCD2 spins at about 33.5 rpm = 201 deg/s; the 7-day forecast (default model
    // `combined`, which carries the last arc's spin-up on) stays within 0.5 rpm of it.
    assert!(
        aem.states.iter().all(|(_, v)| (v[3] - 201.0).abs() < 3.0),
        "{:?}",
        aem.states
    );
    if let Some(parsed) = run_ccsds_ndm(&text) {
        let json =
            parsed.unwrap_or_else(|e| panic!("ccsds-ndm rejected the nightly AEM: {e}\n{text}"));
        assert_eq!(json["states"].as_array().unwrap().len(), 7);
        assert_eq!(json["metadata"]["object_name"], "SCD2");
    }
}
