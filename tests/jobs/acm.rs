//! The nightly ACM product (the forecast's axis covariance, CCSDS 504.0-B-2 §5) read by an
//! independent parser: the PyPI `ccsds-ndm-py` library (0.0.9), run through
//! `tests/jobs/acm_parse.py`. (PyPI `ccsds-ndm` 3.1.1, the AEM's parser, reads no ACM in
//! KVN — see that script.)
//!
//! The parser runs under `$SPINAXIS_ACM_PYTHON` (default `python3`). `scripts/test`
//! installs it into its own virtual environment and sets `SPINAXIS_REQUIRE_CCSDS_NDM_PY=1`:
//! there a missing parser FAILS this test. Only outside scripts/test does it skip without
//! the parser, and then it says so on the terminal itself, with the install command.

use chrono::{NaiveDate, NaiveDateTime};

use crate::independent_parser::IndependentParser;
use spinaxis::products::ProductMeta;
use spinaxis::products::acm::{
    CovarianceSample, SPIN_PHASE_VARIANCE_DEG2, transverse_variance_deg2, write_acm,
};

/// Relative agreement of a variance read back from the six-digit KVN text.
const VARIANCE_TOL_REL: f64 = 1e-6;

/// Seven days of a growing, correlated axis covariance (σ_east 0.04° … 0.28°).
fn samples() -> Vec<CovarianceSample> {
    let d0 = NaiveDate::from_ymd_opt(2002, 3, 13).unwrap();
    (0..7)
        .map(|k| {
            let s = (0.04 * (k + 1) as f64).to_radians();
            CovarianceSample {
                date: d0 + chrono::Days::new(k),
                axis_cov_rad2: [[s * s, 0.3 * s * s], [0.3 * s * s, 0.6 * s * s]],
            }
        })
        .collect()
}

fn meta() -> ProductMeta {
    ProductMeta {
        object_name: "SCD2".into(),
        object_id: "25504".into(),
        international_designator: Some("1998-060A".into()),
        originator: "SPINAXIS".into(),
        creation_date: NaiveDateTime::parse_from_str("2002-03-13T02:00:00", "%Y-%m-%dT%H:%M:%S")
            .unwrap(),
        message_id: Some("SCD2-2002-03-13-nightly".into()),
        comments: vec!["spinaxis nightly forecast: mode daily-update, model filter".into()],
    }
}

/// The PyPI `ccsds-ndm-py` library through `tests/jobs/acm_parse.py`.
const ACM_PARSER: IndependentParser = IndependentParser {
    product: "ACM",
    script: "acm_parse.py",
    python_env: "SPINAXIS_ACM_PYTHON",
    require_env: "SPINAXIS_REQUIRE_CCSDS_NDM_PY",
    install: "`pip install ccsds-ndm-py==0.0.9` in a Python of its own (its module is also \
              named ccsds_ndm) and SPINAXIS_ACM_PYTHON set to it",
};

/// Runs the Python checker on `text`. `None`: the parser is absent (skip).
fn run_parser(text: &str) -> Option<Result<serde_json::Value, String>> {
    ACM_PARSER.parse(text, "acm")
}

// Source: the independent parser of the PyPI package ccsds-ndm-py 0.0.9.
#[test]
fn val_acm_is_read_by_the_ccsds_ndm_py_library() {
    let samples = samples();
    let text = write_acm(&meta(), &samples).unwrap();
    let Some(parsed) = run_parser(&text) else {
        return;
    };
    let json = parsed.unwrap_or_else(|e| panic!("ccsds-ndm-py rejected our ACM: {e}\n{text}"));
    assert_eq!(json["header"]["originator"], "SPINAXIS");
    assert_eq!(json["header"]["message_id"], "SCD2-2002-03-13-nightly-ACM");
    let m = &json["metadata"];
    assert_eq!(m["object_name"], "SCD2");
    assert_eq!(m["international_designator"], "1998-060A");
    assert_eq!(m["catalog_name"], "SATCAT");
    assert_eq!(m["object_designator"], "25504");
    assert_eq!(m["time_system"], "UTC");
    assert_eq!(m["acm_data_elements"], "COV");
    assert!(
        m["epoch_tzero"]
            .as_str()
            .unwrap()
            .starts_with("2002-03-13T00:00:00")
    );
    assert!(
        m["stop_time"]
            .as_str()
            .unwrap()
            .starts_with("2002-03-19T00:00:00")
    );
    let cov = json["covariances"].as_array().unwrap();
    assert_eq!(cov.len(), 1);
    assert!(cov[0]["cov_basis"].as_str().unwrap().contains("PREDICTED"));
    assert!(
        cov[0]["cov_ref_frame"]
            .as_str()
            .unwrap()
            .contains("SC_BODY_1")
    );
    assert!(cov[0]["cov_type"].as_str().unwrap().contains("ANGLE"));
    let lines = cov[0]["lines"].as_array().unwrap();
    assert_eq!(lines.len(), samples.len());
    for (k, (line, s)) in lines.iter().zip(&samples).enumerate() {
        let v: Vec<f64> = line
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(v.len(), 4, "time + three ANGLE variances: {v:?}");
        assert_eq!(v[0], 86_400.0 * k as f64);
        // (σ_e² + σ_n²)/2 with σ_e = 0.04 (k + 1) deg, σ_n² = 0.6 σ_e².
        let expect = 0.5 * 1.6 * (0.04 * (k + 1) as f64).powi(2);
        assert!((transverse_variance_deg2(s) - expect).abs() <= 1e-12 * expect);
        for x in &v[1..3] {
            assert!(
                (x - expect).abs() <= VARIANCE_TOL_REL * expect,
                "{x} vs {expect}"
            );
        }
        assert_eq!(v[3], SPIN_PHASE_VARIANCE_DEG2);
    }
}
