//! Contention is not an error: SQLite has one writer, and a write that cannot get the
//! lock within the store's busy timeout answers 503 with `Retry-After` and a JSON error
//! saying the store is busy — never 500 — and writes nothing.

use std::time::Duration;

use reqwest::StatusCode;
use serde_json::{Value, json};
use spinaxis::store::Role;
use sqlx::Connection;

use crate::support::server::{fresh as start, fresh_with_busy_timeout as start_busy_timeout};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_held_write_lock_answers_503_with_retry_after_and_writes_nothing() {
    let srv = start_busy_timeout(|_| {}, Some(Duration::from_millis(300))).await;
    let op = srv.token("ops", Role::Operator).await;
    let mut holder = srv.hold_write_lock().await;
    let record =
        json!({"date": "1993-09-10", "alpha_deg": 280.0, "delta_deg": -80.0, "w_rpm": 35.0});
    let r = srv
        .client
        .put(srv.url("/api/v1/satellites/SCD1/records/1993-09-10"))
        .bearer_auth(&op)
        .json(&record)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::SERVICE_UNAVAILABLE);
    assert_eq!(
        r.headers().get("retry-after").and_then(|v| v.to_str().ok()),
        Some("2")
    );
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["error"]["code"], "store_busy", "{v}");
    assert!(
        v["error"]["message"].as_str().unwrap().contains("busy"),
        "{v}"
    );
    let csv = "date,alpha_deg,delta_deg,w_rpm\n1993-09-11,280.0,-80.0,35.0\n";
    let (s, v) = srv
        .raw(
            reqwest::Method::POST,
            "/api/v1/satellites/SCD1/records",
            &op,
            Some("text/csv"),
            csv,
        )
        .await;
    assert_eq!(s, StatusCode::SERVICE_UNAVAILABLE, "{v}");
    sqlx::query("ROLLBACK").execute(&mut holder).await.unwrap();
    holder.close().await.unwrap();
    let (s, _) = srv.get("/api/v1/satellites/SCD1/records/1993-09-10").await;
    assert_eq!(s, StatusCode::NOT_FOUND, "the refused write wrote nothing");
    let (s, v) = srv
        .json(
            reqwest::Method::PUT,
            "/api/v1/satellites/SCD1/records/1993-09-10",
            &op,
            &record,
        )
        .await;
    assert_eq!(s, StatusCode::CREATED, "once the lock is free: {v}");
    srv.stop().await;
}

/// Days in each parallel import.
const ROWS_PER_IMPORT: usize = 20_000;
/// Parallel imports.
const IMPORTS: usize = 8;

fn import_csv(rows: usize) -> String {
    let first = chrono::NaiveDate::from_ymd_opt(1950, 1, 1).unwrap();
    let mut csv = String::with_capacity(rows * 32);
    csv.push_str("date,alpha_deg,delta_deg,w_rpm\n");
    for (i, d) in first.iter_days().take(rows).enumerate() {
        csv.push_str(&format!("{d},{:.3},-80.0,35.0\n", (i % 360) as f64 * 0.999));
    }
    csv
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn parallel_bulk_imports_and_writes_get_only_2xx_409_or_503_and_nothing_partial() {
    let srv = start(|s| s.body_limit_bytes = 4 * 1024 * 1024).await;
    let admin = srv.token("admin", Role::Admin).await;
    let (_, scd1) = srv.get("/api/v1/satellites/SCD1").await;
    for i in 0..IMPORTS {
        let mut sat = scd1.clone();
        sat["name"] = json!(format!("LOAD-{i}"));
        sat["norad_id"] = json!(null);
        sat["international_designator"] = json!(null);
        let (s, v) = srv
            .json(reqwest::Method::POST, "/api/v1/satellites", &admin, &sat)
            .await;
        assert_eq!(s, StatusCode::CREATED, "{v}");
    }
    let csv = import_csv(ROWS_PER_IMPORT);
    let started = std::time::Instant::now();
    let mut imports = Vec::new();
    for i in 0..IMPORTS {
        let client = srv.client.clone();
        let url = srv.url(&format!("/api/v1/satellites/LOAD-{i}/records"));
        let (token, body) = (admin.clone(), csv.clone());
        imports.push(tokio::spawn(async move {
            let r = client
                .post(url)
                .bearer_auth(token)
                .header("content-type", "text/csv")
                .body(body)
                .send()
                .await
                .expect("import");
            let retry = r.headers().get("retry-after").is_some();
            (
                r.status(),
                retry,
                r.json::<Value>().await.unwrap_or(Value::Null),
            )
        }));
    }
    // Single-day writes while the imports run.
    let mut writes = Vec::new();
    for k in 0..12u32 {
        let date = format!("1993-10-{:02}", k + 1);
        let body = json!({"date": date, "alpha_deg": 280.0, "delta_deg": -80.0, "w_rpm": 35.0});
        let (s, v) = srv
            .json(
                reqwest::Method::PUT,
                &format!("/api/v1/satellites/SCD1/records/{date}"),
                &admin,
                &body,
            )
            .await;
        writes.push((date, s, v));
        let sw = json!([{"date": format!("1993-10-{:02}", k + 1), "f107_sfu": 90.0, "f107_81d_sfu": 95.0, "kp": 2.0}]);
        let (s, v) = srv
            .json(reqwest::Method::POST, "/api/v1/space-weather", &admin, &sw)
            .await;
        assert!(
            s.is_success() || s == StatusCode::SERVICE_UNAVAILABLE,
            "space weather during imports: {s} {v}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let mut statuses = Vec::new();
    for (i, h) in imports.into_iter().enumerate() {
        let (s, retry, v) = h.await.expect("join");
        assert!(
            s == StatusCode::CREATED
                || s == StatusCode::CONFLICT
                || s == StatusCode::SERVICE_UNAVAILABLE,
            "import {i}: {s} {v}"
        );
        if s == StatusCode::SERVICE_UNAVAILABLE {
            assert!(retry, "503 carries Retry-After");
            assert_eq!(v["error"]["code"], "store_busy", "{v}");
        }
        // All or nothing.
        let n = srv
            .store
            .count_records(&format!("LOAD-{i}"))
            .await
            .expect("count");
        let expected = if s == StatusCode::CREATED {
            ROWS_PER_IMPORT as i64
        } else {
            0
        };
        assert_eq!(n, expected, "import {i} answered {s}");
        statuses.push(s.as_u16());
    }
    for (date, s, v) in writes {
        assert!(
            s.is_success() || s == StatusCode::SERVICE_UNAVAILABLE,
            "PUT {date} during imports: {s} {v}"
        );
        let (g, _) = srv
            .get(&format!("/api/v1/satellites/SCD1/records/{date}"))
            .await;
        let stored = g == StatusCode::OK;
        assert_eq!(stored, s.is_success(), "PUT {date} answered {s}");
    }
    eprintln!(
        "{IMPORTS} parallel {ROWS_PER_IMPORT}-row imports: statuses {statuses:?} in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    srv.stop().await;
}

/// Writers started while another connection holds SQLite's write lock: more than the
/// store's pool has connections.
const WAITING_WRITERS: usize = 12;
/// The store's busy timeout in the test of waiting writers (ms): long enough for the
/// writers to be waiting when the reads are made.
const WRITERS_BUSY_TIMEOUT_MS: u64 = 4_000;
/// How long a read or `/health` may take behind the waiting writers (ms): far below the
/// busy timeout they wait for.
const READ_BEHIND_WRITERS_MS: u128 = 1_000;

/// A burst of writers waiting for a write lock held elsewhere does not take every pooled
/// connection: a read and `/health` still answer at once, and the writers answer 503
/// (never 500) once they have waited the busy timeout.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn writers_waiting_for_the_write_lock_leave_reads_and_health_a_connection() {
    let srv =
        start_busy_timeout(|_| {}, Some(Duration::from_millis(WRITERS_BUSY_TIMEOUT_MS))).await;
    let op = srv.token("ops", Role::Operator).await;
    let mut holder = srv.hold_write_lock().await;
    let mut writers = tokio::task::JoinSet::new();
    for day in 0..WAITING_WRITERS {
        let client = srv.client.clone();
        let date = format!("1993-10-{:02}", day + 1);
        let url = srv.url(&format!("/api/v1/satellites/SCD1/records/{date}"));
        let op = op.clone();
        writers.spawn(async move {
            let record =
                json!({"date": date, "alpha_deg": 280.0, "delta_deg": -80.0, "w_rpm": 35.0});
            client
                .put(url)
                .bearer_auth(op)
                .json(&record)
                .send()
                .await
                .map(|r| r.status())
        });
    }
    // Let every writer reach the store.
    tokio::time::sleep(Duration::from_millis(500)).await;

    let started = std::time::Instant::now();
    let (s, v) = srv
        .get("/api/v1/satellites/SCD1/records?from=1993-09-01&to=1993-09-30")
        .await;
    let read_ms = started.elapsed().as_millis();
    assert_eq!(s, StatusCode::OK, "{v}");
    assert!(
        read_ms < READ_BEHIND_WRITERS_MS,
        "a read took {read_ms} ms behind waiting writers"
    );
    let started = std::time::Instant::now();
    let (s, v) = srv.get("/health").await;
    let health_ms = started.elapsed().as_millis();
    assert_eq!(s, StatusCode::OK, "{v}");
    assert!(
        health_ms < READ_BEHIND_WRITERS_MS,
        "/health took {health_ms} ms behind waiting writers"
    );

    while let Some(done) = writers.join_next().await {
        let status = done.expect("writer task").expect("writer answered");
        assert_eq!(
            status,
            StatusCode::SERVICE_UNAVAILABLE,
            "a writer behind the held lock"
        );
    }
    sqlx::query("ROLLBACK").execute(&mut holder).await.unwrap();
    holder.close().await.unwrap();
    srv.stop().await;
}
