//! The jobs' HTTP API on the real server (the same router and `serve` as the binary) on a
//! free 127.0.0.1 port with a temporary database loaded with the bundled SCD1/SCD2 data:
//! POST /jobs/nightly, GET /jobs and /jobs/{id}, alerts and their acknowledgement,
//! accuracy by lead time, the latest AEM/CSV products, and the OpenAPI listing.

use crate::support::server::{TestServer, start_with, temp_db};
use reqwest::{Method, StatusCode};
use serde_json::json;
use spinaxis::config::Settings;
use spinaxis::store::Role;

/// The server on a temporary database loaded with the bundled data, with an operator
/// token and a products directory.
struct Server {
    srv: TestServer,
    operator: String,
    products: std::path::PathBuf,
    _dir: tempfile::TempDir,
}

async fn start() -> Server {
    start_editing(|_| {}).await
}

async fn start_editing(edit: impl FnOnce(&mut Settings)) -> Server {
    let (dir, db) = temp_db();
    let mut settings = Settings::for_db(db);
    let products = dir.path().join("products");
    settings.jobs.config.products_dir = Some(products.clone());
    // POST /jobs/nightly runs the whole job (both satellites' fits) inside the request; on
    // a machine busy with other test binaries that can exceed the 60 s default limit, which
    // these tests do not examine.
    settings.request_timeout_s = 600;
    // and waits for the job that long instead of answering 202 (tests/jobs/server.rs
    // covers the 202 path).
    settings.sync_wait_ms = 600_000;
    edit(&mut settings);
    let srv = start_with(settings).await;
    let operator = srv.token("night-operator", Role::Operator).await;
    Server {
        srv,
        operator,
        products,
        _dir: dir,
    }
}

impl std::ops::Deref for Server {
    type Target = TestServer;
    fn deref(&self) -> &TestServer {
        &self.srv
    }
}

impl Server {
    async fn stop(self) {
        self.srv.stop().await;
    }
}

#[tokio::test]
async fn nightly_job_over_http() {
    let s = start().await;
    let body = Some(json!({"date": "2002-03-13"}));

    // writes need an operator token
    let (st, v) = s
        .send(Method::POST, "/api/v1/jobs/nightly", None, body.clone())
        .await;
    assert_eq!(st, StatusCode::UNAUTHORIZED, "{v}");
    assert!(v["error"]["code"].is_string(), "{v}");
    let (st, v) = s
        .send(
            Method::POST,
            "/api/v1/jobs/nightly",
            Some("spx_wrong"),
            body.clone(),
        )
        .await;
    assert_eq!(st, StatusCode::UNAUTHORIZED, "{v}");
    assert_eq!(s.get("/api/v1/jobs").await.1, json!([]));
    // bad bodies are JSON errors naming the field
    let (st, v) = s
        .send(
            Method::POST,
            "/api/v1/jobs/nightly",
            Some(&s.operator),
            Some(json!({"date": "2002-02-30"})),
        )
        .await;
    assert_eq!(st, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["field"], "date", "{v}");
    // a night after tomorrow is a typo, not a night: refused before anything is stored
    // (it would be every satellite's newest night, turning each real one into a replay)
    let (st, v) = s
        .send(
            Method::POST,
            "/api/v1/jobs/nightly",
            Some(&s.operator),
            Some(json!({"date": "2100-12-31"})),
        )
        .await;
    assert_eq!(st, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["field"], "date", "{v}");
    assert!(
        v["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("after tomorrow")),
        "{v}"
    );
    assert_eq!(s.get("/api/v1/jobs").await.1, json!([]));
    let (st, v) = s
        .send(
            Method::POST,
            "/api/v1/jobs/nightly",
            Some(&s.operator),
            Some(json!({"dat": "2002-03-13"})),
        )
        .await;
    assert_eq!(st, StatusCode::UNPROCESSABLE_ENTITY, "{v}");

    // run: 201 with the job, which Location names
    let (st, headers, job) = s
        .send_with_headers(
            Method::POST,
            "/api/v1/jobs/nightly",
            Some(&s.operator),
            body.clone(),
        )
        .await;
    assert_eq!(st, StatusCode::CREATED, "{job}");
    let location = headers["location"].to_str().unwrap().to_owned();
    assert_eq!(location, format!("/api/v1/jobs/{}", job["id"]));
    let (st, named) = s.get(&location).await;
    assert_eq!((st, &named["id"]), (StatusCode::OK, &job["id"]), "{named}");
    assert_eq!(job["status"], "succeeded");
    assert_eq!(job["for_date"], "2002-03-13");
    assert_eq!(job["trigger"], "api");
    assert_eq!(job["summary"]["satellites"].as_array().unwrap().len(), 2);
    // what the night was asked to run, which a recovery of its attempt runs again
    let asked = &job["request"];
    assert_eq!(asked["satellite"], serde_json::Value::Null, "{job}");
    assert_eq!(
        (
            &asked["horizon_days"],
            &asked["stale_after_days"],
            &asked["history_days"]
        ),
        (&json!(7), &json!(30), &json!(30)),
        "{job}"
    );
    assert_eq!(asked["model_by_track_record"], false, "{job}");
    assert_eq!(asked["model"], "combined", "{job}");
    assert_eq!(asked["originator"], "SPINAXIS", "{job}");
    assert_eq!(
        asked["products_dir"].as_str().map(std::path::PathBuf::from),
        Some(std::path::absolute(&s.products).unwrap()),
        "{job}"
    );
    let id = job["id"].as_i64().unwrap();
    // again: 200, the same job, not re-run
    let (st, again) = s
        .send(
            Method::POST,
            "/api/v1/jobs/nightly",
            Some(&s.operator),
            body.clone(),
        )
        .await;
    assert_eq!(st, StatusCode::OK, "{again}");
    assert_eq!(
        (again["id"].as_i64(), again["attempts"].as_i64()),
        (Some(id), Some(1))
    );
    // forced: re-run in place
    let (st, forced) = s
        .send(
            Method::POST,
            "/api/v1/jobs/nightly",
            Some(&s.operator),
            Some(json!({"date": "2002-03-13", "force": true})),
        )
        .await;
    assert_eq!(st, StatusCode::CREATED, "{forced}");
    // (its attempts count again from 1: the night had ended)
    assert_eq!(
        (forced["id"].as_i64(), forced["attempts"].as_i64()),
        (Some(id), Some(1))
    );

    // listing and one job
    let (st, list) = s.get("/api/v1/jobs").await;
    assert_eq!(st, StatusCode::OK);
    assert_eq!(list.as_array().unwrap().len(), 1);
    let (st, one) = s.get(&format!("/api/v1/jobs/{id}")).await;
    assert_eq!((st, one["id"].as_i64()), (StatusCode::OK, Some(id)));
    assert_eq!(one["request"], job["request"], "{one}");
    assert_eq!(list[0]["request"], job["request"], "{list}");
    let (st, v) = s.get("/api/v1/jobs/99999").await;
    assert_eq!(st, StatusCode::NOT_FOUND, "{v}");
    assert_eq!(v["error"]["code"], "not_found");
    let (st, v) = s.get("/api/v1/jobs?limit=0").await;
    assert_eq!(
        (st, &v["error"]["field"]),
        (StatusCode::UNPROCESSABLE_ENTITY, &json!("limit")),
        "{v}"
    );

    // alerts: SCD1's last record is 1993-09-01, so a job for 2002 finds its records missing
    let (st, alerts) = s.get("/api/v1/alerts?active=true").await;
    assert_eq!(st, StatusCode::OK, "{alerts}");
    let list = alerts.as_array().unwrap();
    let missing = list
        .iter()
        .find(|a| a["satellite"] == "SCD1" && a["kind"] == "missing_record")
        .unwrap();
    assert_eq!(missing["first_date"], "1993-09-02");
    assert_eq!(missing["last_date"], "2002-03-12");
    assert_eq!(missing["active"], true);
    let alert_id = missing["id"].as_i64().unwrap();
    let (st, v) = s
        .send(
            Method::POST,
            &format!("/api/v1/alerts/{alert_id}/ack"),
            None,
            None,
        )
        .await;
    assert_eq!(st, StatusCode::UNAUTHORIZED, "{v}");
    let (st, acked) = s
        .send(
            Method::POST,
            &format!("/api/v1/alerts/{alert_id}/ack"),
            Some(&s.operator),
            None,
        )
        .await;
    assert_eq!(st, StatusCode::OK, "{acked}");
    assert_eq!(acked["acknowledged_by"], "night-operator");
    assert_eq!(acked["active"], false);
    let (_, active) = s.get("/api/v1/alerts?active=true").await;
    assert!(
        active
            .as_array()
            .unwrap()
            .iter()
            .all(|a| a["id"].as_i64() != Some(alert_id))
    );
    let (_, all) = s.get("/api/v1/alerts?satellite=SCD1").await;
    assert!(
        all.as_array()
            .unwrap()
            .iter()
            .any(|a| a["id"].as_i64() == Some(alert_id))
    );
    let (st, _) = s
        .send(
            Method::POST,
            "/api/v1/alerts/99999/ack",
            Some(&s.operator),
            None,
        )
        .await;
    assert_eq!(st, StatusCode::NOT_FOUND);
    let (st, _) = s.get("/api/v1/alerts?satellite=NOPE").await;
    assert_eq!(st, StatusCode::NOT_FOUND);

    // products
    let (st, ct, aem) = s.text("/api/v1/satellites/SCD2/products/latest.aem").await;
    assert_eq!(st, StatusCode::OK);
    assert!(ct.starts_with("text/plain"), "{ct}");
    assert!(
        aem.starts_with("CCSDS_AEM_VERS = 2.0\n") && aem.contains("ATTITUDE_TYPE = SPIN"),
        "{aem}"
    );
    assert_eq!(
        aem,
        std::fs::read_to_string(s.products.join("SCD2/latest.aem")).unwrap()
    );
    let (st, ct, csv) = s.text("/api/v1/satellites/SCD2/products/latest.csv").await;
    assert_eq!(st, StatusCode::OK);
    assert!(ct.starts_with("text/csv"), "{ct}");
    assert!(
        csv.starts_with("satellite,date,epoch_utc,lead_days,alpha_deg"),
        "{csv}"
    );
    let (st, _, body) = s.text("/api/v1/satellites/NOPE/products/latest.aem").await;
    assert_eq!(st, StatusCode::NOT_FOUND, "{body}");

    s.stop().await;
}

/// The nightly job's model changes (by track record, or as configured): the accuracy
/// table says which model each figure is for. Its top level is the model of the latest
/// night's run alone; every model's figures are listed side by side.
#[tokio::test]
async fn accuracy_is_given_by_the_model_that_made_the_forecasts() {
    use spinaxis::jobs::runner::{NightlyConfig, NightlyRunner, RunOutcome, Trigger};
    use spinaxis::model::ModelKind;
    let s = start().await;
    for (model, date) in [
        (ModelKind::Seed001, "1993-08-20"),
        (ModelKind::Persistence, "1993-08-25"),
        (ModelKind::Persistence, "1993-08-30"),
    ] {
        let runner = NightlyRunner::new(
            s.store.clone(),
            NightlyConfig {
                model,
                ..NightlyConfig::default()
            },
        );
        let outcome = runner
            .run(
                date.parse().unwrap(),
                Trigger::Cli,
                false,
                &spinaxis::work::Work::new(),
            )
            .await
            .unwrap();
        assert!(matches!(outcome, RunOutcome::Ran(_)), "{outcome:?}");
    }
    let (st, acc) = s.get("/api/v1/satellites/SCD1/accuracy").await;
    assert_eq!(st, StatusCode::OK, "{acc}");
    assert_eq!(acc["model"], "persistence", "{acc}");
    let models = acc["models"].as_array().unwrap();
    let names: Vec<_> = models.iter().map(|m| m["model"].as_str()).collect();
    assert_eq!(names, [Some("persistence"), Some("seed001")], "{acc}");
    let (persistence, seed001) = (&models[0], &models[1]);
    assert_eq!(
        (
            persistence["latest_night"].as_bool(),
            seed001["latest_night"].as_bool()
        ),
        (Some(true), Some(false))
    );
    // the top level is the persistence model's figures, not both models' mixed
    assert_eq!(acc["by_lead_time"], persistence["by_lead_time"]);
    assert_eq!(acc["scored_days"], persistence["scored_days"]);
    let days = |m: &serde_json::Value| m["scored_days"].as_u64().unwrap();
    assert!(days(persistence) > 0 && days(seed001) > 0, "{acc}");
    let stored = s.store.scores("SCD1").await.unwrap().len() as u64;
    assert_eq!(days(persistence) + days(seed001), stored);
    // a model's count at a lead is its own forecast days only
    let count = |m: &serde_json::Value| -> u64 {
        m["by_lead_time"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l["count"].as_u64().unwrap())
            .sum()
    };
    assert_eq!(count(persistence), days(persistence));
    assert_eq!(count(seed001), days(seed001));

    let (_, doc) = s.get("/api/v1/openapi.json").await;
    let props = &doc["components"]["schemas"]["AccuracyDto"]["properties"];
    for k in ["model", "models", "by_lead_time", "scored_days"] {
        assert!(props[k].is_object(), "AccuracyDto.{k}: {props}");
    }
    s.stop().await;
}

#[tokio::test]
async fn accuracy_by_lead_time_and_openapi() {
    let s = start().await;
    for date in ["1993-08-20", "1993-08-25"] {
        let (st, job) = s
            .send(
                Method::POST,
                "/api/v1/jobs/nightly",
                Some(&s.operator),
                Some(json!({"date": date})),
            )
            .await;
        assert_eq!(st, StatusCode::CREATED, "{job}");
    }
    let (st, acc) = s.get("/api/v1/satellites/SCD1/accuracy").await;
    assert_eq!(st, StatusCode::OK, "{acc}");
    assert_eq!(acc["satellite"], "SCD1");
    assert_eq!(acc["scored_days"], 10);
    let leads = acc["by_lead_time"].as_array().unwrap();
    assert_eq!(leads.len(), 10); // 2 modes × lead 1..5
    let first = &leads[0];
    assert_eq!(
        (
            first["mode"].as_str(),
            first["lead_days"].as_i64(),
            first["count"].as_i64()
        ),
        (Some("daily_update"), Some(1), Some(1))
    );
    for k in [
        "pointing_error_deg",
        "d_alpha_deg",
        "d_delta_deg",
        "d_w_rpm",
    ] {
        assert!(
            first[k]["mean"].is_number() && first[k]["rms"].is_number(),
            "{first}"
        );
    }
    let (st, _) = s.get("/api/v1/satellites/NOPE/accuracy").await;
    assert_eq!(st, StatusCode::NOT_FOUND);

    let (st, doc) = s.get("/api/v1/openapi.json").await;
    assert_eq!(st, StatusCode::OK);
    for p in [
        "/api/v1/jobs/nightly",
        "/api/v1/jobs",
        "/api/v1/jobs/{id}",
        "/api/v1/alerts",
        "/api/v1/alerts/{id}/ack",
        "/api/v1/satellites/{name}/accuracy",
        "/api/v1/satellites/{name}/products/latest.aem",
        "/api/v1/satellites/{name}/products/latest.csv",
    ] {
        assert!(
            doc["paths"][p].is_object(),
            "{p} missing from the OpenAPI document"
        );
    }
    // a stored job says what its night was asked to run
    let request = &doc["components"]["schemas"]["Job"]["properties"]["request"];
    assert!(
        !request.is_null(),
        "{}",
        doc["components"]["schemas"]["Job"]
    );
    let asked = &doc["components"]["schemas"]["NightlyJobRequest"]["properties"];
    for k in [
        "satellite",
        "model",
        "model_by_track_record",
        "horizon_days",
        "stale_after_days",
        "history_days",
        "products_dir",
        "originator",
    ] {
        assert!(asked[k].is_object(), "NightlyJobRequest.{k}: {asked}");
    }
    // beside the body of `POST /jobs/nightly`, a schema of its own
    let body = &doc["components"]["schemas"]["NightlyRequest"]["properties"];
    assert!(
        body["date"].is_object() && body["force"].is_object() && body["model"].is_null(),
        "{body}"
    );
    s.stop().await;
}

/// Longest wait for a job of the runner to end (s).
const WORK_JOB_END_S: f64 = 120.0;

/// A simulation answered as a job (202 at once) is read the same, job and result, from a
/// new server over the same database file; an unknown id's 404 names what is kept.
#[tokio::test]
async fn a_finished_work_job_is_read_the_same_after_a_restart() {
    let (_dir, db) = temp_db();
    let mut settings = Settings::for_db(db.clone());
    settings.sync_wait_ms = 0;
    let srv = start_with(settings.clone()).await;
    let op = srv.token("restart-operator", Role::Operator).await;
    let body = json!({"duration_s": 600.0, "output_step_s": 300.0, "torque": "none"});
    let (s, job) = srv
        .send(
            Method::POST,
            "/api/v1/satellites/SCD1/simulations",
            Some(&op),
            Some(body),
        )
        .await;
    assert_eq!(s, StatusCode::ACCEPTED, "{job}");
    let path = format!("/api/v1/jobs/{}", job["id"].as_str().unwrap());
    let t0 = std::time::Instant::now();
    let before = loop {
        let (s, j) = srv.get(&path).await;
        assert_eq!(s, StatusCode::OK, "{j}");
        if j["state"] == "succeeded" {
            break j;
        }
        assert!(t0.elapsed().as_secs_f64() < WORK_JOB_END_S, "{j}");
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    };
    let (s, result_before) = srv.get(&format!("{path}/result")).await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(result_before["rows"].as_array().map(Vec::len), Some(3));
    srv.stop().await;

    let srv = start_with(settings).await;
    let (s, after) = srv.get(&path).await;
    assert_eq!(s, StatusCode::OK, "{after}");
    assert_eq!(before, after);
    let (s, result_after) = srv.get(&format!("{path}/result")).await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(result_before, result_after);
    // a finished job cannot be cancelled, before or after a restart
    let (s, v) = srv.send(Method::DELETE, &path, Some(&op), None).await;
    assert_eq!(s, StatusCode::CONFLICT, "{v}");
    assert_eq!(v["error"]["code"], "job_finished");

    let (s, v) = srv.get("/api/v1/jobs/00ff-7").await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    let message = v["error"]["message"].as_str().unwrap();
    assert!(!message.contains("memory"), "{message}");
    assert!(message.contains("finished jobs"), "{message}");
    srv.stop().await;
}

/// A night run as a job (202 at once) whose night fails — every satellite stale, their
/// records decades old — ends `failed` with `night_failed` naming the stored night, not
/// `succeeded`: a client polling the job's state sees the failure. Its `/result` is that
/// error, and both read the same from a new server over the same database file.
#[tokio::test]
async fn a_night_run_as_a_job_that_fails_ends_failed_naming_the_stored_night() {
    let (_dir, db) = temp_db();
    let mut settings = Settings::for_db(db.clone());
    settings.sync_wait_ms = 0;
    settings.jobs.config.model = spinaxis::model::ModelKind::Persistence;
    settings.jobs.config.model_by_track_record = false;
    let srv = start_with(settings.clone()).await;
    let op = srv.token("night-operator", Role::Operator).await;
    let yesterday = (chrono::Utc::now().date_naive() - chrono::Days::new(1)).to_string();
    let (s, job) = srv
        .send(
            Method::POST,
            "/api/v1/jobs/nightly",
            Some(&op),
            Some(json!({ "date": yesterday })),
        )
        .await;
    assert_eq!(s, StatusCode::ACCEPTED, "{job}");
    let path = format!("/api/v1/jobs/{}", job["id"].as_str().unwrap());
    let t0 = std::time::Instant::now();
    let ended = loop {
        let (s, j) = srv.get(&path).await;
        assert_eq!(s, StatusCode::OK, "{j}");
        if j["state"] != "queued" && j["state"] != "running" {
            break j;
        }
        assert!(t0.elapsed().as_secs_f64() < WORK_JOB_END_S, "{j}");
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    };
    assert_eq!(ended["state"], "failed", "{ended}");
    assert_eq!(ended["error"]["code"], "night_failed", "{ended}");
    // The stored night it names, failed with its satellites' outcomes.
    let (_, nights) = srv.get("/api/v1/jobs").await;
    let night = &nights[0];
    assert_eq!(night["status"], "failed", "{night}");
    let night_path = format!("/api/v1/jobs/{}", night["id"]);
    let message = ended["error"]["message"].as_str().unwrap();
    assert!(
        message.contains(&night_path) && message.contains("stale"),
        "{message}"
    );
    let (s, result) = srv.get(&format!("{path}/result")).await;
    assert_eq!(s, StatusCode::CONFLICT, "{result}");
    assert_eq!(result["error"], ended["error"]);
    // The stored night has no result apart: its 404 says where it is.
    let (s, v) = srv.get(&format!("{night_path}/result")).await;
    assert_eq!(s, StatusCode::NOT_FOUND, "{v}");
    let said = v["error"]["message"].as_str().unwrap_or("");
    assert!(
        said.contains(&format!("GET {night_path} shows it")),
        "{said}"
    );
    srv.stop().await;

    let srv = start_with(settings).await;
    let (s, after) = srv.get(&path).await;
    assert_eq!(s, StatusCode::OK, "{after}");
    assert_eq!(after, ended);
    let (s, result_after) = srv.get(&format!("{path}/result")).await;
    assert_eq!(s, StatusCode::CONFLICT, "{result_after}");
    assert_eq!(result_after, result);
    srv.stop().await;
}

/// An acknowledgement covers what was acknowledged. SCD1's band is set to 0°–30°, so
/// the night of 1993-09-02 finds its whole forecast (θ' ~ 60°–90°) out of band.
/// Acknowledged, the same night run again leaves it acknowledged; a band narrowed by 10°
/// makes the same forecast deeper out of it, and the alert is active again, showing what
/// was acknowledged and by whom. A gap in the records that goes on stays acknowledged.
#[tokio::test]
async fn an_acknowledged_alert_found_worse_by_a_later_night_is_active_again() {
    let s = start_editing(|settings| {
        // the alerts' mechanics do not depend on the model; seed001 runs fast
        settings.jobs.config.model = spinaxis::model::ModelKind::Seed001;
        settings.jobs.config.model_by_track_record = false;
    })
    .await;
    let admin = s.token("admin", Role::Admin).await;
    let night = |date: &'static str, force: bool| {
        let s = &s;
        async move {
            let (st, job) = s
                .send(
                    Method::POST,
                    "/api/v1/jobs/nightly",
                    Some(&s.operator),
                    Some(json!({"date": date, "force": force})),
                )
                .await;
            assert_eq!(st, StatusCode::CREATED, "{job}");
            assert_eq!(job["status"], "succeeded", "{job}");
        }
    };
    let find = |kind: &'static str| {
        let s = &s;
        async move {
            let (st, alerts) = s.get("/api/v1/alerts?satellite=SCD1").await;
            assert_eq!(st, StatusCode::OK, "{alerts}");
            alerts
                .as_array()
                .unwrap()
                .iter()
                .find(|a| a["kind"] == kind)
                .cloned()
                .unwrap_or_else(|| panic!("no {kind}: {alerts}"))
        }
    };
    let active_ids = || {
        let s = &s;
        async move {
            let (_, active) = s.get("/api/v1/alerts?active=true").await;
            active
                .as_array()
                .unwrap()
                .iter()
                .map(|a| a["id"].as_i64().unwrap())
                .collect::<Vec<_>>()
        }
    };
    let ack = |id: i64| {
        let s = &s;
        async move {
            let (st, acked) = s
                .send(
                    Method::POST,
                    &format!("/api/v1/alerts/{id}/ack"),
                    Some(&s.operator),
                    None,
                )
                .await;
            assert_eq!(st, StatusCode::OK, "{acked}");
            acked
        }
    };
    let band_max = |max_deg: f64| {
        let s = &s;
        let admin = admin.clone();
        async move {
            let (_, mut sat) = s.get("/api/v1/satellites/SCD1").await;
            sat["sun_aspect_min_deg"] = json!(0.0);
            sat["sun_aspect_max_deg"] = json!(max_deg);
            let (st, v) = s
                .send(
                    Method::PUT,
                    "/api/v1/satellites/SCD1",
                    Some(&admin),
                    Some(sat),
                )
                .await;
            assert_eq!(st, StatusCode::OK, "{v}");
        }
    };
    band_max(30.0).await;
    night("1993-09-02", false).await;
    let alert = find("sun_aspect_out_of_band").await;
    let id = alert["id"].as_i64().unwrap();
    let acknowledged_margin = alert["margin_deg"].as_f64().unwrap();
    let acked = ack(id).await;
    assert_eq!(
        acked["acknowledged_measure"].as_f64(),
        Some(acknowledged_margin)
    );
    assert_eq!(acked["acknowledged_first_date"], alert["first_date"]);
    assert_eq!(acked["acknowledged_last_date"], alert["last_date"]);

    // the same night again: the same finding, still acknowledged
    night("1993-09-02", true).await;
    let same = find("sun_aspect_out_of_band").await;
    assert_eq!(same["active"], false, "{same}");
    assert!(same["reopened"].is_null(), "{same}");
    assert!(!active_ids().await.contains(&id));

    // a band 10° narrower: the same forecast 10° deeper out of it, active again
    band_max(20.0).await;
    night("1993-09-02", true).await;
    let worse = find("sun_aspect_out_of_band").await;
    assert_eq!(worse["id"].as_i64(), Some(id));
    let margin = worse["margin_deg"].as_f64().unwrap();
    assert!(margin > acknowledged_margin + 9.0, "{worse}");
    assert_eq!(worse["active"], true, "{worse}");
    assert!(worse["acknowledged_at"].is_null(), "{worse}");
    assert_eq!(
        worse["acknowledged_measure"].as_f64(),
        Some(acknowledged_margin)
    );
    assert_eq!(
        worse["reopened"]["acknowledged_by"], "night-operator",
        "{worse}"
    );
    assert_eq!(
        worse["reopened"]["acknowledged_at"],
        acked["acknowledged_at"]
    );
    assert!(active_ids().await.contains(&id));

    // a gap in the records that goes on (one more day missing each night) is no news
    night("1993-09-04", false).await;
    let gap = find("missing_record").await;
    let gap_id = gap["id"].as_i64().unwrap();
    let gap_acked = ack(gap_id).await;
    assert!(gap_acked["acknowledged_measure"].is_null(), "{gap_acked}");
    night("1993-09-05", false).await;
    let longer = find("missing_record").await;
    assert_eq!(longer["id"].as_i64(), Some(gap_id));
    assert_ne!(longer["last_date"], gap["last_date"], "{longer}");
    assert_eq!(longer["active"], false, "{longer}");
    assert!(!active_ids().await.contains(&gap_id));
    s.stop().await;
}

/// An alert resolved before anyone acknowledged it is not acknowledged (409
/// `alert_resolved`, naming when it was resolved): the finding no longer holds. One
/// acknowledged before it was resolved answers as before (idempotent).
#[tokio::test]
async fn a_resolved_alert_is_not_acknowledged() {
    let s = start_editing(|settings| {
        settings.jobs.config.model = spinaxis::model::ModelKind::Seed001;
        settings.jobs.config.model_by_track_record = false;
    })
    .await;
    let (st, job) = s
        .send(
            Method::POST,
            "/api/v1/jobs/nightly",
            Some(&s.operator),
            Some(json!({"date": "1993-09-05"})),
        )
        .await;
    assert_eq!(st, StatusCode::CREATED, "{job}");
    let (_, open) = s.get("/api/v1/alerts?active=true").await;
    let open: Vec<i64> = open
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|a| a["id"].as_i64())
        .collect();
    assert!(open.len() >= 2, "{open:?}");
    let ack = |id: i64| {
        let s = &s;
        async move {
            s.send(
                Method::POST,
                &format!("/api/v1/alerts/{id}/ack"),
                Some(&s.operator),
                None,
            )
            .await
        }
    };
    let (st, v) = ack(open[0]).await;
    assert_eq!(st, StatusCode::OK, "{v}");
    // taking both satellites out of service resolves their open alerts
    for name in ["SCD1", "SCD2"] {
        let mut sat = s.store.get_satellite(name).await.unwrap();
        sat.active = false;
        s.store.update_satellite(name, &sat).await.unwrap();
    }
    let (st, v) = ack(open[0]).await;
    assert_eq!(st, StatusCode::OK, "{v}");
    let (st, v) = ack(open[1]).await;
    assert_eq!(st, StatusCode::CONFLICT, "{v}");
    assert_eq!(v["error"]["code"], "alert_resolved", "{v}");
    assert!(
        v["error"]["message"]
            .as_str()
            .unwrap()
            .contains("resolved at"),
        "{v}"
    );
    let alert = s.store.get_alert(open[1]).await.unwrap();
    assert!(alert.acknowledged_at.is_none(), "{alert:?}");
    s.stop().await;
}

/// A deleted satellite's product files leave the products folder with it: created again
/// under the name, the satellite has no products over HTTP (404) and none in its folder
/// either (no `latest.*` of the deleted one's forecast, no dated history of its nights),
/// while a file the operators put in the folder and the other satellites' files stay. The
/// files of a night written to another products folder go too.
#[tokio::test]
async fn a_deleted_satellites_product_files_are_removed_with_it() {
    let s = start_editing(|settings| {
        // the files' fate does not depend on the model; seed001 runs fast
        settings.jobs.config.model = spinaxis::model::ModelKind::Seed001;
        settings.jobs.config.model_by_track_record = false;
    })
    .await;
    let admin = s.token("admin", Role::Admin).await;
    let (st, job) = s
        .send(
            Method::POST,
            "/api/v1/jobs/nightly",
            Some(&s.operator),
            Some(json!({"date": "1993-09-02"})),
        )
        .await;
    assert_eq!(st, StatusCode::CREATED, "{job}");
    let folder = s.products.join("SCD1");
    assert!(folder.join("latest.aem").is_file());
    assert!(folder.join("SCD1_1993-09-02.aem").is_file());
    std::fs::write(folder.join("notes.txt"), "kept").unwrap();
    // an earlier night run by `spinaxis nightly --products-dir` of its own, on the same store
    let own = s._dir.path().join("own-products");
    let runner = spinaxis::jobs::runner::NightlyRunner::new(
        s.store.clone(),
        spinaxis::jobs::runner::NightlyConfig {
            products_dir: Some(own.clone()),
            model: spinaxis::model::ModelKind::Seed001,
            model_by_track_record: false,
            ..Default::default()
        },
    );
    runner
        .run_one(
            chrono::NaiveDate::from_ymd_opt(1993, 9, 1).unwrap(),
            "SCD1",
            spinaxis::jobs::runner::Trigger::Cli,
            &spinaxis::work::Work::new(),
        )
        .await
        .unwrap();
    let own_folder = own.join("SCD1");
    assert!(own_folder.join("SCD1_1993-09-01.aem").is_file());
    let names_in = |dir: &std::path::Path| {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .map(|d| {
                d.map(|f| f.unwrap().file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        names.sort();
        names
    };
    let others = names_in(&s.products.join("SCD2"));

    let (st, sat) = s.get("/api/v1/satellites/SCD1").await;
    assert_eq!(st, StatusCode::OK, "{sat}");
    let (st, v) = s
        .send(
            Method::DELETE,
            "/api/v1/satellites/SCD1?cascade=true",
            Some(&admin),
            None,
        )
        .await;
    assert_eq!(st, StatusCode::NO_CONTENT, "{v}");
    assert_eq!(names_in(&folder), ["notes.txt"]);
    assert_eq!(names_in(&own_folder), Vec::<String>::new());
    assert_eq!(names_in(&s.products.join("SCD2")), others);

    let (st, v) = s
        .send(Method::POST, "/api/v1/satellites", Some(&admin), Some(sat))
        .await;
    assert_eq!(st, StatusCode::CREATED, "{v}");
    let (st, _, _) = s.text("/api/v1/satellites/SCD1/products/latest.aem").await;
    assert_eq!(st, StatusCode::NOT_FOUND);
    assert_eq!(names_in(&folder), ["notes.txt"]);
    s.stop().await;
}
