//! `POST /api/v1/space-weather` with `text/csv` in the CelesTrak space-weather layout:
//! F10.7 observed, its centred 81-day mean and the daily mean Kp stored; the first bad
//! value refused naming its row and column, nothing written.

use reqwest::StatusCode;
use serde_json::Value;
use spinaxis::store::Role;

use crate::support::server::{TestServer, start, temp_db};

const HEADER: &str = "DATE,BSRT,ND,KP1,KP2,KP3,KP4,KP5,KP6,KP7,KP8,KP_SUM,AP1,AP2,AP3,AP4,AP5,AP6,AP7,AP8,AP_AVG,CP,C9,ISN,F10.7_OBS,F10.7_ADJ,F10.7_DATA_TYPE,F10.7_OBS_CENTER81,F10.7_OBS_LAST81,F10.7_ADJ_CENTER81,F10.7_ADJ_LAST81";
const ROW_1: &str = "2003-10-28,2317,3,40,53,57,63,67,73,80,90,523,27,56,67,94,111,154,207,300,127,2.1,8,167,279.8,274.3,OBS,149.9,141.7,147.1,139.0";
const ROW_2: &str = "2003-10-29,2317,4,90,90,87,83,80,87,90,90,697,300,300,236,179,154,236,300,300,251,2.5,9,185,268.1,262.8,OBS,150.1,142.4,147.3,139.7";
const PREDICTED: &str = "2031-01-01,,,,,,,,,,,,,,,,,,,,,,,,160.0,160.0,PRM,160.0,160.0,160.0,160.0";

/// Kp stored as a float from tenths.
const KP_TOL: f64 = 1e-9;

async fn post_csv(srv: &TestServer, token: &str, csv: &str) -> (StatusCode, Value) {
    srv.post_csv("/api/v1/space-weather", token, csv).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn celestrak_csv_is_imported_all_or_nothing() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let op = srv.token("ops", Role::Operator).await;
    let range = "/api/v1/space-weather?from=2003-10-28&to=2003-10-29";
    let (_, before) = srv.get(range).await;
    assert_eq!(before, Value::Array(vec![]), "{before}");

    // A bad Kp on the second data row: 422 naming row 2 and KP3; the first row is not
    // stored either.
    let bad = ROW_2.replace(",90,90,87,", ",90,90,x,");
    let (s, v) = post_csv(&srv, &op, &format!("{HEADER}\n{ROW_1}\n{bad}\n")).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["row"], 2, "{v}");
    assert_eq!(v["error"]["field"], "KP3", "{v}");
    let (_, after_bad) = srv.get(range).await;
    assert_eq!(after_bad, Value::Array(vec![]), "{after_bad}");
    // A missing column.
    let (s, v) = post_csv(
        &srv,
        &op,
        &format!("{}\n{ROW_1}\n", HEADER.replace("F10.7_OBS,", "F107,")),
    )
    .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["field"], "F10.7_OBS", "{v}");

    let (s, v) = post_csv(
        &srv,
        &op,
        &format!("{HEADER}\n{ROW_1}\n{ROW_2}\n{PREDICTED}\n"),
    )
    .await;
    assert_eq!(s, StatusCode::OK, "{v}");
    assert_eq!(
        (v["written"].as_u64(), v["skipped_predicted"].as_u64()),
        (Some(2), Some(1)),
        "{v}"
    );
    let (_, days) = srv.get(range).await;
    let d = &days[0];
    assert_eq!(d["date"], "2003-10-28");
    assert_eq!(d["f107_sfu"], 279.8, "observed, not adjusted: {d}");
    assert_eq!(d["f107_81d_sfu"], 149.9, "observed, centred: {d}");
    assert!(
        (d["kp"].as_f64().unwrap() - 523.0 / 80.0).abs() < KP_TOL,
        "{d}"
    );
    assert!(
        (days[1]["kp"].as_f64().unwrap() - 697.0 / 80.0).abs() < KP_TOL,
        "{days}"
    );
    srv.stop().await;
}
