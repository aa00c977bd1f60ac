//! `GET /metrics` parses as the Prometheus text format (the `prometheus-parse` crate)
//! and holds the requests by matched route and status, the latency histogram, the jobs
//! by kind and outcome, the latest nightly job and the store's size.

use prometheus_parse::{Scrape, Value};
use reqwest::StatusCode;
use spinaxis::store::jobs::{Claim, JobStatus, Lease};

use crate::support::server::{start, temp_db};

fn sample<'a>(scrape: &'a Scrape, metric: &str, labels: &[(&str, &str)]) -> Option<&'a Value> {
    scrape
        .samples
        .iter()
        .find(|s| s.metric == metric && labels.iter().all(|(k, v)| s.labels.get(k) == Some(*v)))
        .map(|s| &s.value)
}

fn number(v: Option<&Value>) -> f64 {
    match v {
        Some(Value::Counter(x) | Value::Gauge(x) | Value::Untyped(x)) => *x,
        other => panic!("not a number: {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn metrics_parse_and_count_routes_jobs_and_the_store() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    for _ in 0..3 {
        assert_eq!(srv.get("/api/v1/satellites/SCD1").await.0, StatusCode::OK);
    }
    assert_eq!(
        srv.get("/api/v1/satellites/NOPE").await.0,
        StatusCode::NOT_FOUND
    );
    let date = chrono::NaiveDate::from_ymd_opt(1993, 8, 31).unwrap();
    let Claim::Claimed(job) = srv
        .store
        .claim_job(
            "nightly",
            date,
            "test",
            false,
            &Lease {
                owner: "metrics-test:1:1:0".into(),
                lease_s: 600,
            },
            None,
            None,
        )
        .await
        .unwrap()
    else {
        panic!("not claimed");
    };
    srv.store
        .finish_job(
            job.id,
            JobStatus::Succeeded,
            None,
            &serde_json::json!({"satellites": [
                {"satellite": "SCD1", "status": "succeeded"},
                {"satellite": "SCD2", "status": "failed", "error": "no space weather"},
            ]}),
        )
        .await
        .unwrap();

    // methods a client invents are one `other` series, not one series each
    for invented in ["M1", "M2", "M3"] {
        let method = reqwest::Method::from_bytes(invented.as_bytes()).unwrap();
        srv.client
            .request(method, srv.url("/api/v1/alerts"))
            .send()
            .await
            .unwrap();
    }
    // a record dated years ahead is not the latest determination
    let mut ahead = srv
        .store
        .list_records("SCD1", None, None)
        .await
        .unwrap()
        .pop()
        .unwrap();
    ahead.date = chrono::NaiveDate::from_ymd_opt(2099, 1, 1).unwrap();
    srv.store
        .import_records("SCD1", &[ahead], "test", spinaxis::store::OnConflict::Error)
        .await
        .unwrap();

    let (s, content_type, body) = srv.text("/metrics").await;
    assert_eq!(s, StatusCode::OK, "{body}");
    assert!(
        content_type.starts_with("application/openmetrics-text"),
        "{content_type}"
    );
    let scrape =
        Scrape::parse(body.lines().map(|l| Ok(l.to_owned()))).expect("Prometheus text format");

    let route = "/api/v1/satellites/:name";
    let ok = number(sample(
        &scrape,
        "spinaxis_http_requests_total",
        &[("route", route), ("status", "200"), ("method", "GET")],
    ));
    assert_eq!(ok, 3.0, "{body}");
    let missing = number(sample(
        &scrape,
        "spinaxis_http_requests_total",
        &[("route", route), ("status", "404")],
    ));
    assert_eq!(missing, 1.0, "{body}");
    let invented: f64 = scrape
        .samples
        .iter()
        .filter(|s| s.metric == "spinaxis_http_requests_total")
        .filter(|s| s.labels.get("method") == Some("other"))
        .map(|s| number(Some(&s.value)))
        .sum();
    assert_eq!(invented, 3.0, "{body}");
    assert!(
        !scrape
            .samples
            .iter()
            .any(|s| s.labels.get("method").is_some_and(|m| m.starts_with('M'))),
        "{body}"
    );
    match sample(
        &scrape,
        "spinaxis_http_request_duration_seconds",
        &[("route", route)],
    ) {
        Some(Value::Histogram(buckets)) => {
            let total = buckets.iter().map(|b| b.count).fold(0.0, f64::max);
            assert_eq!(total, 4.0, "{body}");
        }
        other => panic!("no latency histogram: {other:?}\n{body}"),
    }
    assert_eq!(
        number(sample(
            &scrape,
            "spinaxis_job_runs",
            &[("kind", "nightly"), ("outcome", "succeeded")]
        )),
        1.0,
        "{body}"
    );
    assert!(
        sample(
            &scrape,
            "spinaxis_job_duration_seconds",
            &[("kind", "nightly"), ("outcome", "succeeded")]
        )
        .is_some(),
        "{body}"
    );
    assert_eq!(
        number(sample(
            &scrape,
            "spinaxis_last_nightly_job",
            &[("status", "succeeded")]
        )),
        1.0,
        "{body}"
    );
    // The job succeeded with one satellite failed: each satellite's status shows it.
    for (satellite, status) in [("SCD1", "succeeded"), ("SCD2", "failed")] {
        assert_eq!(
            number(sample(
                &scrape,
                "spinaxis_last_nightly_satellite",
                &[("satellite", satellite), ("status", status)]
            )),
            1.0,
            "{body}"
        );
    }
    assert!(
        sample(
            &scrape,
            "spinaxis_last_nightly_satellite",
            &[("satellite", "SCD2"), ("status", "succeeded")]
        )
        .is_none(),
        "{body}"
    );
    assert_eq!(
        number(sample(
            &scrape,
            "spinaxis_last_nightly_failed_satellites",
            &[]
        )),
        1.0,
        "{body}"
    );
    let age = number(sample(
        &scrape,
        "spinaxis_last_nightly_job_age_seconds",
        &[],
    ));
    assert!((0.0..600.0).contains(&age), "{body}");
    let size = number(sample(&scrape, "spinaxis_store_size_bytes", &[]));
    assert!(size > 4096.0, "{body}");
    // each active satellite's latest record: SCD1's bundled records end on 1 Sep 1993,
    // SCD2's on 12 Mar 2002 — their ages are the time since 00:00 UTC of those dates
    let now = chrono::Utc::now().naive_utc();
    for (sat, last) in [("SCD1", "1993-09-01"), ("SCD2", "2002-03-12")] {
        let age = number(sample(
            &scrape,
            "spinaxis_satellite_latest_record_age_seconds",
            &[("satellite", sat)],
        ));
        let since = now
            - chrono::NaiveDate::parse_from_str(last, "%Y-%m-%d")
                .unwrap()
                .and_hms_opt(0, 0, 0)
                .unwrap();
        assert!(
            (age - since.as_seconds_f64()).abs() < RECORD_AGE_TOL_S,
            "{sat}: {age} s against {since}"
        );
    }
    srv.stop().await;
}

/// The latest-record age against the test's own clock: the scrape and the test's `now`
/// are within this of each other (s).
const RECORD_AGE_TOL_S: f64 = 120.0;

/// With no nightly job stored there is no age of the last one (not 0, which reads as "just
/// ran"): a monitoring rule alerts on the sample's absence. The exposition stays valid
/// OpenMetrics text ending in `# EOF`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn without_a_nightly_job_its_age_is_left_out() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let (s, _, body) = srv.text("/metrics").await;
    assert_eq!(s, StatusCode::OK, "{body}");
    assert!(body.ends_with("# EOF\n"), "{body}");
    let scrape =
        Scrape::parse(body.lines().map(|l| Ok(l.to_owned()))).expect("Prometheus text format");
    for absent in [
        "spinaxis_last_nightly_job_age_seconds",
        "spinaxis_last_nightly_failed_satellites",
        "spinaxis_last_nightly_job",
        "spinaxis_last_nightly_satellite",
    ] {
        assert!(sample(&scrape, absent, &[]).is_none(), "{absent}: {body}");
    }
    assert!(
        sample(&scrape, "spinaxis_store_size_bytes", &[]).is_some(),
        "{body}"
    );
    srv.stop().await;
}
