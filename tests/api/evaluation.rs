//! `GET /api/v1/satellites/{name}/evaluation`: the same report as `spinaxis evaluate
//! --db … --format json`, bounded and checked like the other long reads.

use crate::support::bin::json;
use crate::support::server::{start_with, temp_db};
use reqwest::StatusCode;
use spinaxis::config::Settings;

/// Settings whose requests wait for their evaluation however loaded the machine (the
/// 202 path of long work is tested in tests/jobs/server.rs).
fn waiting(db: &std::path::Path) -> Settings {
    let mut settings = Settings::for_db(db.to_path_buf());
    settings.sync_wait_ms = 600_000;
    settings
}

const QUERY: &str = "model=seed001&mode=daily_update&from=2002-02-12&to=2002-02-20";

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn evaluation_over_http_is_what_the_command_line_prints() {
    let (_dir, db) = temp_db();
    let srv = start_with(waiting(&db)).await;
    let (s, api) = srv
        .get(&format!("/api/v1/satellites/SCD2/evaluation?{QUERY}"))
        .await;
    assert_eq!(s, StatusCode::OK, "{api}");
    let db_arg = db.to_str().unwrap().to_owned();
    let cli = tokio::task::spawn_blocking(move || {
        json(&[
            "evaluate",
            "--db",
            &db_arg,
            "--satellite",
            "SCD2",
            "--model",
            "seed001",
            "--mode",
            "daily-update",
            "--from",
            "2002-02-12",
            "--to",
            "2002-02-20",
            "--format",
            "json",
        ])
    })
    .await
    .unwrap();
    assert_eq!(api, cli);
    assert_eq!(api["satellite"], "SCD2");
    assert_eq!(api["mode"], "daily-update");
    for m in ["seed001", "persistence", "trend"] {
        let e = &api["models"][m];
        assert!(e["mean_pointing_error_deg"].is_f64(), "{m}: {e}");
        assert_eq!(e["by_lead_day"][0]["n"], 8, "{m}");
        // a lead's figures are means of absolute differences, named so
        let lead = &e["by_lead_day"][0];
        assert!(
            lead["mean_abs_d_w_rpm"].as_f64().unwrap() >= 0.0,
            "{m}: {lead}"
        );
        assert!(lead.get("d_w_rpm").is_none(), "{m}: {lead}");
    }
    // Without from/to: the whole stored span.
    let (s, all) = srv
        .get("/api/v1/satellites/SCD1/evaluation?model=trend&mode=no_update")
        .await;
    assert_eq!(s, StatusCode::OK, "{all}");
    assert_eq!(all["from"], "1993-07-24");
    assert_eq!(all["to"], "1993-09-01");
    // the report's own spelling of its mode, copied into the query, is read alike
    assert_eq!(all["mode"], "no-update", "{all}");
    let (s, again) = srv
        .get("/api/v1/satellites/SCD1/evaluation?model=trend&mode=no-update")
        .await;
    assert_eq!(s, StatusCode::OK, "{again}");
    for key in ["mode", "from", "to", "models"] {
        assert_eq!(again[key], all[key], "{key}");
    }
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_evaluation_queries_name_the_parameter() {
    let (_dir, db) = temp_db();
    let mut settings = waiting(&db);
    settings.max_range_days = 5;
    let srv = start_with(settings).await;
    let base = "/api/v1/satellites/SCD2/evaluation";
    for (query, status, field) in [
        ("mode=sideways", StatusCode::UNPROCESSABLE_ENTITY, "mode"),
        (
            "mode=daily_update&model=oracle",
            StatusCode::UNPROCESSABLE_ENTITY,
            "model",
        ),
        (
            "mode=daily_update&from=2002-02-14&to=2002-02-12",
            StatusCode::UNPROCESSABLE_ENTITY,
            "to",
        ),
        (
            "mode=daily_update&from=2002-02-01&to=2002-02-20",
            StatusCode::UNPROCESSABLE_ENTITY,
            "to",
        ),
        (
            "mode=daily_update&from=2002-02-31&to=2002-03-02",
            StatusCode::UNPROCESSABLE_ENTITY,
            "from",
        ),
        (
            "mode=daily_update&from=2001-01-01&to=2001-01-03",
            StatusCode::UNPROCESSABLE_ENTITY,
            "from",
        ),
        (
            "mode=forecast&from=2002-02-12&to=2002-02-14&horizon_days=0",
            StatusCode::UNPROCESSABLE_ENTITY,
            "horizon_days",
        ),
    ] {
        let (s, v) = srv.get(&format!("{base}?{query}")).await;
        assert_eq!(s, status, "{query}: {v}");
        assert_eq!(v["error"]["field"], field, "{query}: {v}");
    }
    let (s, v) = srv
        .get(&format!("{base}?mode=daily_update&colour=red"))
        .await;
    assert!(s.is_client_error(), "{v}");
    let (s, _) = srv
        .get("/api/v1/satellites/NOPE/evaluation?mode=daily_update")
        .await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    // The read is open, but a token it carries must be valid.
    let (s, v) = srv
        .send(
            reqwest::Method::GET,
            &format!("{base}?mode=daily_update&from=2002-02-12&to=2002-02-14"),
            Some("spx_revoked_or_never_given"),
            None,
        )
        .await;
    assert_eq!(s, StatusCode::UNAUTHORIZED, "{v}");
    // Documented with every status it returns.
    let (_, doc) = srv.get("/api/v1/openapi.json").await;
    let op = &doc["paths"]["/api/v1/satellites/{name}/evaluation"]["get"];
    for status in ["200", "400", "401", "404", "422", "503"] {
        assert!(op["responses"][status].is_object(), "{status}: {op}");
    }
    srv.stop().await;
}

/// An evaluation refused on its inputs (horizon, range, a `from` that is no record date)
/// is a 422 naming the parameter at once, before it becomes a job: with no sync wait at
/// all, it is never answered 202 with a job queued behind the long computations that
/// fails only once it gets a slot.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_evaluation_refused_on_its_inputs_never_becomes_a_job() {
    let (_dir, db) = temp_db();
    let mut settings = Settings::for_db(db.clone());
    settings.sync_wait_ms = 0;
    let srv = start_with(settings).await;
    let base = "/api/v1/satellites/SCD2/evaluation";
    for (query, field) in [
        (
            "mode=forecast&from=2002-02-12&to=2002-02-14&horizon_days=0",
            "horizon_days",
        ),
        (
            "mode=forecast&from=2002-02-12&to=2002-02-14&horizon_days=99999",
            "horizon_days",
        ),
        ("mode=daily_update&from=2002-02-14&to=2002-02-14", "to"),
        ("mode=daily_update&from=2001-01-01&to=2001-01-03", "from"),
    ] {
        let (s, v) = srv.get(&format!("{base}?{query}")).await;
        assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{query}: {v}");
        assert_eq!(v["error"]["field"], field, "{query}: {v}");
    }
    // a valid one is still a job (202 with no sync wait); one that computes for seconds
    // (combined's fits over the whole record), so that it cannot end before the zero wait
    // is over and be answered 200 at once
    let slow = "model=combined&mode=forecast&horizon_days=7&from=2002-02-01&to=2002-03-12";
    // HEAD is safe: it is refused before anything starts (405, Allow: GET).
    let head = srv
        .client
        .head(srv.url(&format!("{base}?{slow}")))
        .send()
        .await
        .expect("HEAD");
    assert_eq!(head.status(), StatusCode::METHOD_NOT_ALLOWED);
    assert_eq!(head.headers()["allow"], "GET");
    let (s, v) = srv.get(&format!("{base}?{slow}")).await;
    assert_eq!(s, StatusCode::ACCEPTED, "{v}");
    srv.stop().await;
}
