//! The one records CSV parser (`spinaxis::input`, used by the API, the command line and
//! the bundled data) never panics; what it accepts passes the value checks and survives a
//! write-and-read-again round trip unchanged.
//!
//! Shared by the cargo-fuzz target `fuzz/fuzz_targets/records_csv.rs` (libFuzzer) and the
//! stable-toolchain smoke run `tests/fuzz/` (scripts/test).

use spinaxis::input::{records_from_csv, validate_records};

/// Checks one input; panics when a property fails. Returns whether the parser accepted
/// it (the stable smoke run mutates accepted inputs more often).
pub fn check(data: &[u8]) -> bool {
    let Ok(records) = records_from_csv(data) else {
        return false;
    };
    assert!(
        validate_records(&records).is_empty(),
        "accepted rows fail validation"
    );
    let mut csv = String::from(
        "date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg,attitude_manoeuvre,a_m,e,i_deg,raan_deg,argp_deg,mean_anomaly_deg\n",
    );
    for r in &records {
        let opt = |x: Option<f64>| x.map(|v| v.to_string()).unwrap_or_default();
        let el = r.elements;
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.date,
            r.alpha_deg,
            r.delta_deg,
            r.w_rpm,
            opt(r.sun_aspect_deg),
            r.attitude_manoeuvre,
            opt(el.map(|e| e.a_m)),
            opt(el.map(|e| e.e)),
            opt(el.map(|e| e.i_deg)),
            opt(el.map(|e| e.raan_deg)),
            opt(el.map(|e| e.argp_deg)),
            opt(el.map(|e| e.mean_anomaly_deg)),
        ));
    }
    let again = records_from_csv(csv.as_bytes()).expect("a written CSV parses again");
    assert_eq!(again, records, "CSV round trip changed the records");
    true
}
