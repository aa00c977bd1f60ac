//! The lists read a page at a time, newest first, on the real server: a satellite's runs,
//! the alerts and the jobs, each page naming the next in its `Link` header.

use crate::support::runs::header_only_run;
use chrono::NaiveDate;
use reqwest::StatusCode;
use serde_json::Value;
use spinaxis::predict::Mode;
use spinaxis::rules::alerts::{AlertCandidate, AlertKind};
use spinaxis::store::jobs::{Claim, Lease, NightlyOutputs};

use crate::support::server::{TestServer, assert_422_naming, fresh};

/// A page: status, body and the `Link` header's next target, if any.
async fn page(srv: &TestServer, path: &str) -> (StatusCode, Value, Option<String>) {
    let r = srv.client.get(srv.url(path)).send().await.expect("GET");
    let status = r.status();
    let next = r.headers().get("link").map(|l| {
        let l = l.to_str().expect("ASCII Link");
        assert!(l.ends_with(">; rel=\"next\""), "{l}");
        l[1..l.find('>').expect("<target>")].to_owned()
    });
    (status, r.json().await.unwrap_or(Value::Null), next)
}

/// Every page from `first` on, following the `Link` headers: the items' ids in the order
/// read, and the pages' sizes.
async fn follow(srv: &TestServer, first: &str) -> (Vec<i64>, Vec<usize>) {
    let (mut ids, mut sizes, mut path) = (Vec::new(), Vec::new(), Some(first.to_owned()));
    while let Some(p) = path {
        let (status, items, next) = page(srv, &p).await;
        assert_eq!(status, StatusCode::OK, "{p}: {items}");
        let items = items.as_array().expect("a bare JSON array");
        sizes.push(items.len());
        ids.extend(items.iter().map(|i| i["id"].as_i64().expect("id")));
        path = next;
    }
    (ids, sizes)
}

fn august(day: u32) -> NaiveDate {
    NaiveDate::from_ymd_opt(1993, 8, day).unwrap()
}

/// The nightly job of `day` (August 1993), claimed in the store.
async fn claimed_night(srv: &TestServer, day: u32) -> i64 {
    let lease = Lease {
        owner: "test".into(),
        lease_s: 60,
    };
    match srv
        .store
        .claim_job("nightly", august(day), "cli", false, &lease, None, None)
        .await
        .expect("claim")
    {
        Claim::Claimed(job) => job.id,
        other => panic!("{other:?}"),
    }
}

/// A satellite's runs read page by page are every run once, newest first; every page
/// but the last is full and names the next; the last has no `Link`. The pages of one
/// mode keep the mode.
#[tokio::test]
async fn a_satellites_runs_page_by_page_are_every_run_once_newest_first() {
    const RUNS: usize = 7;
    const PER_PAGE: usize = 3;
    let srv = fresh(|_| {}).await;
    let mut stored = Vec::new();
    for k in 0..RUNS {
        let mode = if k % 2 == 0 {
            Mode::DailyUpdate
        } else {
            Mode::NoUpdate
        };
        stored.push(srv.store.insert_run(&header_only_run(mode)).await.unwrap());
    }
    stored.reverse();
    let first = format!("/api/v1/satellites/SCD1/runs?limit={PER_PAGE}");
    let (ids, sizes) = follow(&srv, &first).await;
    assert_eq!(ids, stored, "every run once, newest first");
    assert_eq!(sizes, [3, 3, 1]);
    let (_, _, next) = page(&srv, &first).await;
    assert_eq!(
        next.as_deref(),
        Some(
            format!(
                "/api/v1/satellites/SCD1/runs?limit={PER_PAGE}&before={}",
                stored[2]
            )
            .as_str()
        )
    );
    // One mode's runs, page by page: the next link keeps the mode.
    let no_update: Vec<i64> = stored
        .iter()
        .copied()
        .filter(|id| (id - stored[RUNS - 1]) % 2 == 1)
        .collect();
    let first_no_update = "/api/v1/satellites/SCD1/runs?mode=no_update&limit=2";
    let (_, _, next) = page(&srv, first_no_update).await;
    assert_eq!(
        next.as_deref(),
        Some(
            format!(
                "/api/v1/satellites/SCD1/runs?limit=2&before={}&mode=no_update",
                no_update[1]
            )
            .as_str()
        )
    );
    let (ids, sizes) = follow(&srv, first_no_update).await;
    assert_eq!((ids, sizes), (no_update, vec![2, 1]));
    // A page that ends on the last run exactly names no next page.
    let (_, items, next) = page(&srv, &format!("/api/v1/satellites/SCD1/runs?limit={RUNS}")).await;
    assert_eq!((items.as_array().unwrap().len(), next), (RUNS, None));
    // Without `limit`: the default page, here every run.
    let (status, items, next) = page(&srv, "/api/v1/satellites/SCD1/runs").await;
    assert_eq!(
        (status, items.as_array().unwrap().len(), next),
        (StatusCode::OK, RUNS, None)
    );
    // Another satellite's list has none of them.
    let (_, items, _) = page(&srv, "/api/v1/satellites/SCD2/runs?limit=1").await;
    assert_eq!(items, serde_json::json!([]));
    srv.stop().await;
}

/// `limit` outside [1, 1000] and a `before` that is not a positive id are refused naming
/// the parameter (422 when out of range, 400 when not an integer), on every paged list; a
/// `before` naming no job is a 404.
#[tokio::test]
async fn a_page_out_of_range_is_refused_naming_its_parameter() {
    let srv = fresh(|_| {}).await;
    for list in [
        "/api/v1/satellites/SCD1/runs",
        "/api/v1/alerts",
        "/api/v1/jobs",
    ] {
        for (query, field) in [
            ("limit=0", "limit"),
            ("limit=1001", "limit"),
            ("limit=-1", "limit"),
            ("before=0", "before"),
            ("before=-7", "before"),
        ] {
            let (status, v) = srv.get(&format!("{list}?{query}")).await;
            assert_422_naming(status, &v, field, &format!("{list}?{query}"));
        }
        for (query, field) in [
            ("limit=ten", "limit"),
            ("limit=2.5", "limit"),
            ("before=abc", "before"),
            ("before=99999999999999999999", "before"),
        ] {
            let (status, v) = srv.get(&format!("{list}?{query}")).await;
            assert_eq!(
                (status, &v["error"]["field"]),
                (StatusCode::BAD_REQUEST, &Value::from(field)),
                "{list}?{query}: {v}"
            );
        }
        let (status, v) = srv.get(&format!("{list}?limit=1000")).await;
        assert_eq!(status, StatusCode::OK, "{list}: the largest page: {v}");
    }
    for list in ["/api/v1/satellites/SCD1/runs", "/api/v1/alerts"] {
        for before in [1, i64::MAX] {
            let (status, v) = srv.get(&format!("{list}?before={before}")).await;
            assert_eq!(status, StatusCode::OK, "{list}?before={before}: {v}");
        }
    }
    let (status, v) = srv.get("/api/v1/satellites/SCD1/runs?mode=forecast").await;
    assert_422_naming(status, &v, "mode", "a run's list of an evaluation mode");
    // the latest run of that mode is refused alike, not "none yet"
    let (status, v) = srv
        .get("/api/v1/satellites/SCD1/predictions?mode=forecast")
        .await;
    assert_422_naming(status, &v, "mode", "the latest run of an evaluation mode");
    assert!(
        v["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("daily_update or no_update")),
        "{v}"
    );
    let (status, v) = srv.get("/api/v1/jobs?before=4242").await;
    assert_eq!(
        (status, &v["error"]["field"]),
        (StatusCode::NOT_FOUND, &Value::from("before")),
        "{v}"
    );
    srv.stop().await;
}

/// The next page of the active alerts of one satellite keeps both filters: following the
/// links reads that satellite's active alerts only, each once, newest first.
#[tokio::test]
async fn the_alerts_next_link_keeps_the_filters() {
    let srv = fresh(|_| {}).await;
    let night = claimed_night(&srv, 1).await;
    let band = |day: u32| AlertCandidate {
        kind: AlertKind::SunAspectOutOfBand,
        key: august(day).to_string(),
        first_date: august(day),
        last_date: august(day),
        constraint: "sun_aspect_deg in [60, 90]".into(),
        margin_deg: Some(1.0),
        margin_rpm: None,
        value: Some(91.0),
        message: "θ' leaves its band".into(),
        worse_beyond: None,
    };
    for (satellite, days) in [("SCD1", 2..7), ("SCD2", 2..4)] {
        let alerts: Vec<AlertCandidate> = days.map(band).collect();
        let satellite_row = srv.store.satellite_row_id(satellite).await.unwrap();
        srv.store
            .store_nightly_outputs(&NightlyOutputs {
                job_id: night,
                for_date: august(1),
                satellite,
                satellite_row,
                runs: &[],
                forecast_points: &[],
                scores: &[],
                scored_targets: None,
                alerts: &alerts,
                evaluated_alerts: &AlertKind::ALL,
                data_window_start: august(1),
                products: &[],
                stale: false,
            })
            .await
            .unwrap();
    }
    let scd1: Vec<i64> = srv
        .store
        .list_alerts(true, Some("SCD1"))
        .await
        .unwrap()
        .iter()
        .map(|a| a.id)
        .collect();
    assert_eq!(scd1.len(), 5);
    srv.store
        .acknowledge_alert(scd1[1], "night-operator")
        .await
        .unwrap();
    let active: Vec<i64> = scd1.iter().copied().filter(|&id| id != scd1[1]).collect();

    let first = "/api/v1/alerts?active=true&satellite=SCD1&limit=3";
    let (_, _, next) = page(&srv, first).await;
    assert_eq!(
        next.as_deref(),
        Some(
            format!(
                "/api/v1/alerts?limit=3&before={}&active=true&satellite=SCD1",
                active[2]
            )
            .as_str()
        )
    );
    let (ids, sizes) = follow(&srv, first).await;
    assert_eq!((ids, sizes), (active, vec![3, 1]));
    // Without the filters the pages hold both satellites' alerts, acknowledged or not.
    let (all, _) = follow(&srv, "/api/v1/alerts?limit=3").await;
    assert_eq!(all.len(), 5 + 2);
    srv.stop().await;
}

/// The jobs read page by page are every job once, by date newest first.
#[tokio::test]
async fn the_jobs_page_by_page_are_every_job_once_by_date() {
    let srv = fresh(|_| {}).await;
    let mut by_date = Vec::new();
    for day in [3, 1, 2] {
        by_date.push((day, claimed_night(&srv, day).await));
    }
    by_date.sort();
    let newest_first: Vec<i64> = by_date.iter().rev().map(|&(_, id)| id).collect();
    let (ids, sizes) = follow(&srv, "/api/v1/jobs?limit=2").await;
    assert_eq!((ids, sizes), (newest_first, vec![2, 1]));
    srv.stop().await;
}
