//! A records import keeps a record its satellite's dynamics cannot explain (an axis or
//! spin-rate step beyond the tolerances, not marked as a manoeuvre) but says so at once
//! in the response's `warnings`, by the rule of the nightly `unmarked_jump` alert.

use reqwest::StatusCode;
use serde_json::Value;
use spinaxis::store::Role;

use crate::support::server::{start, temp_db};

/// SCD1's bundled records.
const SCD1_BUNDLED_RECORDS: u64 = 40;

/// SCD1 after its bundled records (which end on 1993-09-01), its drift continued: about
/// 0.24°/day of axis and 0.06 rpm/day, inside the 0.5° and 0.5 rpm tolerances.
const SCD1_SEPTEMBER: [(&str, f64, f64, f64); 4] = [
    ("1993-09-02", 276.38, 77.56, 85.25),
    ("1993-09-03", 275.40, 77.45, 85.19),
    ("1993-09-04", 274.42, 77.34, 85.13),
    ("1993-09-05", 273.44, 77.23, 85.07),
];

fn csv(rows: &[(&str, f64, f64, f64)]) -> String {
    let mut out = String::from("date,alpha_deg,delta_deg,w_rpm\n");
    for (date, alpha, delta, w) in rows {
        out.push_str(&format!("{date},{alpha},{delta},{w}\n"));
    }
    out
}

fn warnings(v: &Value) -> &Vec<Value> {
    v["warnings"].as_array().expect("warnings is a list")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn records_in_radians_are_stored_with_a_warning_naming_their_date() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let op = srv.token("ops", Role::Operator).await;

    // The drift continued: no warning.
    let (s, v) = srv
        .post_csv(
            "/api/v1/satellites/SCD1/records",
            &op,
            &csv(&SCD1_SEPTEMBER[..2]),
        )
        .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    assert_eq!(warnings(&v), &Vec::<Value>::new(), "{v}");

    // 1993-09-04 with α and δ in radians, between a stored day and an imported one.
    let mut rows = SCD1_SEPTEMBER[2..].to_vec();
    rows[0].1 = rows[0].1.to_radians();
    rows[0].2 = rows[0].2.to_radians();
    let (s, v) = srv
        .post_csv("/api/v1/satellites/SCD1/records", &op, &csv(&rows))
        .await;
    assert_eq!(s, StatusCode::CREATED, "kept: {v}");
    assert_eq!(v["record_count"], SCD1_BUNDLED_RECORDS + 4, "{v}");
    let w = warnings(&v);
    let first = &w[0];
    assert_eq!(first["date"], "1993-09-04", "{v}");
    assert_eq!(first["neighbour"], "1993-09-03", "{v}");
    assert_eq!(first["axis_jumped"], true, "{v}");
    assert_eq!(first["spin_rate_jumped"], false, "{v}");
    assert_eq!(first["pointing_tolerance_deg"], 0.5, "{v}");
    assert!(
        first["axis_change_deg_per_day"].as_f64().unwrap() > 10.0,
        "{v}"
    );
    let hint = first["hint"].as_str().unwrap();
    assert!(
        hint.contains("attitude_manoeuvre") && hint.contains("radians"),
        "{hint}"
    );
    // The step back to the drift, 1993-09-04 → 05, is named too.
    assert_eq!(w.len(), 2, "{v}");
    assert_eq!(
        (&w[1]["date"], &w[1]["neighbour"]),
        (&Value::from("1993-09-05"), &Value::from("1993-09-04")),
        "{v}"
    );

    // Marked as a manoeuvre, the same step into 1993-09-04 says nothing.
    let (s, v) = srv
        .post_csv(
            "/api/v1/satellites/SCD1/records?on_conflict=replace",
            &op,
            &format!(
                "date,alpha_deg,delta_deg,w_rpm,attitude_manoeuvre\n1993-09-04,{},{},85.13,true\n",
                rows[0].1, rows[0].2
            ),
        )
        .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    let w = warnings(&v);
    assert_eq!(w.len(), 1, "only the unmarked step after it: {v}");
    assert_eq!(w[0]["date"], "1993-09-04", "{v}");
    assert_eq!(w[0]["neighbour"], "1993-09-05", "{v}");

    // The document describes the warnings.
    let (_, doc) = srv.get("/api/v1/openapi.json").await;
    let schemas = &doc["components"]["schemas"];
    assert!(
        schemas["ImportResponse"]["properties"]["warnings"].is_object(),
        "{}",
        schemas["ImportResponse"]
    );
    for field in ["date", "neighbour", "axis_change_deg_per_day", "hint"] {
        assert!(
            schemas["RecordJumpWarning"]["properties"][field].is_object(),
            "{field}: {}",
            schemas["RecordJumpWarning"]
        );
    }
    srv.stop().await;
}

/// A file whose every record jumps (here 150 days alternating 10° of δ apart) answers
/// the first 100 warnings and how many there were, as a refused import's errors are cut:
/// not one warning per record of a long file.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_file_whose_every_record_jumps_answers_the_first_hundred_warnings_and_their_total() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let op = srv.token("ops", Role::Operator).await;
    let start_day = chrono::NaiveDate::from_ymd_opt(1993, 9, 2).unwrap();
    let rows: Vec<(String, f64, f64, f64)> = (0..150u64)
        .map(|k| {
            let date = (start_day + chrono::Days::new(k)).to_string();
            let delta = if k % 2 == 0 { 77.0 } else { 67.0 };
            (date, 276.0, delta, 85.0)
        })
        .collect();
    let borrowed: Vec<(&str, f64, f64, f64)> = rows
        .iter()
        .map(|(d, a, dl, w)| (d.as_str(), *a, *dl, *w))
        .collect();
    let (s, v) = srv
        .post_csv("/api/v1/satellites/SCD1/records", &op, &csv(&borrowed))
        .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    assert_eq!(warnings(&v).len(), 100, "{v}");
    let total = v["total_warnings"].as_u64().expect("total_warnings");
    assert!(total > 100, "{total}");
    assert_eq!(warnings(&v)[0]["date"], "1993-09-02", "{v}");
}
