//! Strict, clear input at the HTTP API: safe satellite names, exact dates within the
//! accepted span, physical bounds checked before SQL (no CHECK constraint surfaces as
//! 500), duplicate JSON keys refused, content types enforced, `field` always named, and
//! bulk-import error bodies capped.

use reqwest::Method as M;
use reqwest::StatusCode;
use serde_json::{Value, json};
use spinaxis::store::Role;

use crate::support::server::{assert_422_naming, fresh as start};

/// A record body for `date`.
fn record(date: &str) -> Value {
    json!({"date": date, "alpha_deg": 280.0, "delta_deg": -80.0, "w_rpm": 35.0})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unsafe_satellite_names_are_refused_naming_the_field() {
    let srv = start(|_| {}).await;
    let admin = srv.token("admin", Role::Admin).await;
    let (_, scd1) = srv.get("/api/v1/satellites/SCD1").await;
    for name in [
        "..",
        ".",
        "...",
        "-",
        "CON",
        "nul",
        "COM1",
        "a/b",
        "SCD.1",
        "_x",
        &"A".repeat(33),
    ] {
        let mut sat = scd1.clone();
        sat["name"] = json!(name);
        let (s, v) = srv.json(M::POST, "/api/v1/satellites", &admin, &sat).await;
        assert_422_naming(s, &v, "name", name);
        assert!(
            v["error"]["message"]
                .as_str()
                .unwrap()
                .contains("^[A-Za-z0-9][A-Za-z0-9_-]{0,31}$"),
            "{v}"
        );
    }
    // Replacing under a refused name is refused too.
    let mut con = scd1.clone();
    con["name"] = json!("CON");
    let (s, v) = srv
        .json(M::PUT, "/api/v1/satellites/CON", &admin, &con)
        .await;
    assert_422_naming(s, &v, "name", "PUT CON");
    let (_, list) = srv.get("/api/v1/satellites").await;
    assert_eq!(
        list.as_array().unwrap().len(),
        2,
        "nothing was created: {list}"
    );
    let mut ok = scd1.clone();
    ok["name"] = json!("CBERS-4A_x");
    ok["norad_id"] = json!(null);
    ok["international_designator"] = json!(null);
    let (s, v) = srv.json(M::POST, "/api/v1/satellites", &admin, &ok).await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn loose_and_out_of_span_dates_are_422_naming_the_field() {
    let srv = start(|_| {}).await;
    let op = srv.token("ops", Role::Operator).await;
    // JSON bodies (a record PUT whose path date is fine).
    for bad in [
        " 1993-08-05",
        "1993-8-6",
        "+1993-08-07",
        "+10000-01-01",
        "-0001-01-01",
        "0000-01-01",
        "3000-01-01",
        "1993-08",
        "",
    ] {
        let (s, v) = srv
            .json(
                M::PUT,
                "/api/v1/satellites/SCD1/records/1993-08-05",
                &op,
                &record(bad),
            )
            .await;
        assert_422_naming(s, &v, "date", &format!("record body {bad:?}"));
    }
    // Path segments and query strings.
    for bad in [
        "1993-8-6",
        "+1993-08-07",
        "%201993-08-05",
        "0000-01-01",
        "3000-01-01",
        "-0001-01-01",
    ] {
        let (s, v) = srv
            .get(&format!("/api/v1/satellites/SCD1/records/{bad}"))
            .await;
        assert_422_naming(s, &v, "date", &format!("path {bad:?}"));
        let (s, v) = srv
            .get(&format!("/api/v1/satellites/SCD1/records?from={bad}"))
            .await;
        assert_422_naming(s, &v, "from", &format!("query {bad:?}"));
        let (s, v) = srv.get(&format!("/api/v1/space-weather?to={bad}")).await;
        assert_422_naming(s, &v, "to", &format!("space-weather query {bad:?}"));
    }
    // Space weather: +10000-01-01 reached a CHECK constraint as 500; years 0 and 3000
    // were accepted.
    for bad in ["+10000-01-01", "0000-01-01", "3000-01-01", "1993-8-6"] {
        let body = json!([{"date": "1993-08-01", "f107_sfu": 100.0, "f107_81d_sfu": 100.0, "kp": 2.0},
                          {"date": bad, "f107_sfu": 100.0, "f107_81d_sfu": 100.0, "kp": 2.0}]);
        let (s, v) = srv.json(M::POST, "/api/v1/space-weather", &op, &body).await;
        assert_422_naming(s, &v, "date", &format!("space weather {bad:?}"));
        assert_eq!(v["error"]["row"], 2, "{v}");
    }
    // Nightly job dates: -0001-01-01 reached a CHECK constraint as 500; 0000 was run.
    for bad in ["-0001-01-01", "0000-01-01", "3000-01-01", " 1993-08-05"] {
        let (s, v) = srv
            .json(M::POST, "/api/v1/jobs/nightly", &op, &json!({"date": bad}))
            .await;
        assert_422_naming(s, &v, "date", &format!("nightly {bad:?}"));
    }
    let (s, jobs) = srv.get("/api/v1/jobs").await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(jobs, json!([]), "no job was started");
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn out_of_range_numbers_are_422_before_sql() {
    let srv = start(|_| {}).await;
    let admin = srv.token("admin", Role::Admin).await;
    let (_, scd1) = srv.get("/api/v1/satellites/SCD1").await;
    for (field, value) in [
        ("norad_id", json!(0)),
        ("inertia_kg_m2", json!([11.0, 10.0, 1e308])),
        // Below a 1U CubeSat's moments: the eddy torque would make the equations stiff.
        ("inertia_kg_m2", json!([1e-6, 1e-6, 1.5e-6])),
        // No body has these principal moments: I_z > I_x + I_y.
        ("inertia_kg_m2", json!([1.0, 1.0, 5.0])),
        ("mass_kg", json!(1e308)),
        ("drag_coefficient", json!(1e308)),
        ("spin_rate_tolerance_rpm", json!(1e308)),
        ("reference_epoch", json!("3000-01-01T00:00:00")),
        ("reference_epoch", json!("1993-8-31T00:00:00")),
    ] {
        let mut sat = scd1.clone();
        sat["name"] = json!("NEW-1");
        sat[field] = value.clone();
        let (s, v) = srv.json(M::POST, "/api/v1/satellites", &admin, &sat).await;
        assert_eq!(
            s,
            StatusCode::UNPROCESSABLE_ENTITY,
            "{field} = {value}: {v}"
        );
        let named = v["error"]["field"].as_str().unwrap();
        assert!(named.starts_with(field), "{field} = {value}: {v}");
    }
    // Each value in range, but together no spinner: the eddy torque of P = 1e5 m⁴/Ω
    // would de-spin moments of 1e-3 kg·m² within seconds (and no integrator follows it).
    let mut sat = scd1.clone();
    sat["name"] = json!("TINY-1");
    sat["norad_id"] = json!(null);
    sat["international_designator"] = json!(null);
    sat["inertia_kg_m2"] = json!([0.001, 0.001, 0.0011]);
    sat["eddy_coefficient_m4_ohm"] = json!(1e5);
    let (s, v) = srv.json(M::POST, "/api/v1/satellites", &admin, &sat).await;
    assert_422_naming(s, &v, "eddy_coefficient_m4_ohm", "de-spun within seconds");
    sat["eddy_coefficient_m4_ohm"] = json!(1.0);
    let (s, v) = srv.json(M::POST, "/api/v1/satellites", &admin, &sat).await;
    assert_eq!(s, StatusCode::CREATED, "a spin-down time of months: {v}");
    // w_rpm = 1e308 was stored (its run summary then showed std: null).
    for w in [1e308, 0.0, -1.0, 1000.5] {
        let mut body = record("1993-08-05");
        body["w_rpm"] = json!(w);
        let (s, v) = srv
            .json(
                M::PUT,
                "/api/v1/satellites/SCD1/records/1993-08-05",
                &admin,
                &body,
            )
            .await;
        assert_422_naming(s, &v, "w_rpm", &format!("w_rpm = {w}"));
    }
    for (field, value) in [
        ("alpha_deg", 360.0),
        ("delta_deg", -90.5),
        // an axis at the pole: no right ascension, and no prediction can start there
        ("delta_deg", 90.0),
        ("sun_aspect_deg", 180.5),
    ] {
        let mut body = record("1993-08-05");
        body[field] = json!(value);
        let (s, v) = srv
            .json(
                M::PUT,
                "/api/v1/satellites/SCD1/records/1993-08-05",
                &admin,
                &body,
            )
            .await;
        assert_422_naming(s, &v, field, &format!("{field} = {value}"));
    }
    // A number beyond a double in the third row of an import names that row and field,
    // and nothing of the import is stored.
    let n_before = srv.record_count("SCD1").await;
    let rows = format!(
        "[{}, {}, {}]",
        record("1993-09-10"),
        record("1993-09-11"),
        record("1993-09-12")
            .to_string()
            .replace("\"w_rpm\":35.0", "\"w_rpm\":1e400")
    );
    assert!(rows.contains("1e400"), "{rows}");
    let (s, v) = srv
        .raw(
            M::POST,
            "/api/v1/satellites/SCD1/records",
            &admin,
            Some("application/json"),
            rows,
        )
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["row"], 3, "{v}");
    assert_eq!(v["error"]["field"], "w_rpm", "{v}");
    assert_eq!(
        srv.record_count("SCD1").await,
        n_before,
        "nothing was stored"
    );
    // A negative number where a count is expected names the field too.
    let mut sat = scd1.clone();
    sat["name"] = json!("NEW-2");
    sat["norad_id"] = json!(-5);
    let (s, v) = srv.json(M::POST, "/api/v1/satellites", &admin, &sat).await;
    assert_422_naming(s, &v, "norad_id", "norad_id = -5");
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn duplicate_keys_missing_fields_and_long_arrays_name_the_field() {
    let srv = start(|_| {}).await;
    let admin = srv.token("admin", Role::Admin).await;
    let path = "/api/v1/satellites/SCD1/records/1993-08-05";
    let dup =
        r#"{"date":"1993-08-05","alpha_deg":280.0,"delta_deg":-80.0,"w_rpm":35.0,"w_rpm":36.0}"#;
    let (s, v) = srv
        .raw(M::PUT, path, &admin, Some("application/json"), dup)
        .await;
    assert_422_naming(s, &v, "w_rpm", "duplicate key in a record");
    assert_eq!(v["error"]["code"], "duplicate_key", "{v}");
    let bulk = r#"[{"date":"1993-09-05","alpha_deg":280.0,"delta_deg":-80.0,"w_rpm":35.0},
                   {"date":"1993-09-06","date":"1993-09-07","alpha_deg":280.0,"delta_deg":-80.0,"w_rpm":35.0}]"#;
    let (s, v) = srv
        .raw(
            M::POST,
            "/api/v1/satellites/SCD1/records",
            &admin,
            Some("application/json"),
            bulk,
        )
        .await;
    assert_422_naming(s, &v, "date", "duplicate key in an import");
    assert_eq!(v["error"]["row"], 2, "{v}");
    // A missing field is named (field was null).
    let (s, v) = srv
        .json(
            M::PUT,
            path,
            &admin,
            &json!({"date": "1993-08-05", "alpha_deg": 280.0, "delta_deg": -80.0}),
        )
        .await;
    assert_422_naming(s, &v, "w_rpm", "missing w_rpm");
    let (_, scd1) = srv.get("/api/v1/satellites/SCD1").await;
    let mut sat = scd1.clone();
    sat.as_object_mut().unwrap().remove("reference_elements");
    let (s, v) = srv
        .json(M::PUT, "/api/v1/satellites/SCD1", &admin, &sat)
        .await;
    assert_422_naming(s, &v, "reference_elements", "missing reference_elements");
    // A valid-JSON over-long fixed array is a 422 naming the field, not "invalid JSON".
    let mut sat = scd1.clone();
    sat["inertia_kg_m2"] = json!([11.06, 10.67, 13.0, 1.0]);
    let (s, v) = srv
        .json(M::PUT, "/api/v1/satellites/SCD1", &admin, &sat)
        .await;
    assert_422_naming(s, &v, "inertia_kg_m2", "4-element inertia");
    sat["inertia_kg_m2"] = json!([11.06, 10.67]);
    let (s, v) = srv
        .json(M::PUT, "/api/v1/satellites/SCD1", &admin, &sat)
        .await;
    assert_422_naming(s, &v, "inertia_kg_m2", "2-element inertia");
    // A wrong type is said in words, without the parser's position.
    let mut body = record("1993-08-05");
    body["alpha_deg"] = json!("east");
    let (s, v) = srv.json(M::PUT, path, &admin, &body).await;
    assert_422_naming(s, &v, "alpha_deg", "alpha_deg as text");
    let message = v["error"]["message"].as_str().unwrap();
    assert!(
        message.contains("expected a number") && !message.contains(" at line "),
        "{v}"
    );
    // A JSON null body names the body.
    let (s, v) = srv.json(M::PUT, path, &admin, &Value::Null).await;
    assert_422_naming(s, &v, "body", "null body");
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_body_taking_endpoint_enforces_its_content_type() {
    let srv = start(|_| {}).await;
    let admin = srv.token("admin", Role::Admin).await;
    let (_, scd1) = srv.get("/api/v1/satellites/SCD1").await;
    for (method, path, body) in [
        (
            M::POST,
            "/api/v1/jobs/nightly",
            json!({"date": "1993-08-05"}),
        ),
        (M::POST, "/api/v1/satellites", scd1.clone()),
        (M::PUT, "/api/v1/satellites/SCD1", scd1.clone()),
        (
            M::PUT,
            "/api/v1/satellites/SCD1/records/1993-08-05",
            record("1993-08-05"),
        ),
        (
            M::POST,
            "/api/v1/satellites/SCD1/records",
            json!([record("1993-09-05")]),
        ),
        (
            M::POST,
            "/api/v1/satellites/SCD1/predictions",
            json!({"mode": "no_update"}),
        ),
        (
            M::POST,
            "/api/v1/satellites/SCD1/simulations",
            json!({"duration_s": 300.0}),
        ),
        (M::POST, "/api/v1/space-weather", json!([])),
        (
            M::POST,
            "/api/v1/tokens",
            json!({"name": "x", "role": "operator"}),
        ),
    ] {
        for ct in [Some("text/plain"), None] {
            let (s, v) = srv
                .raw(method.clone(), path, &admin, ct, body.to_string())
                .await;
            assert_eq!(
                s,
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "{method} {path} {ct:?}: {v}"
            );
            assert_eq!(v["error"]["code"], "unsupported_media_type", "{v}");
        }
    }
    let (_, jobs) = srv.get("/api/v1/jobs").await;
    assert_eq!(jobs, json!([]), "no job was started");
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bulk_import_of_bad_rows_answers_a_capped_error_body() {
    let srv = start(|s| s.body_limit_bytes = 8 * 1024 * 1024).await;
    let op = srv.token("ops", Role::Operator).await;
    let rows = 100_000;
    let mut csv = String::from("date,alpha_deg,delta_deg,w_rpm\n");
    for i in 0..rows {
        csv.push_str(&format!("1993-08-{:02},400.0,-80.0,35.0\n", i % 28 + 1));
    }
    let r = srv
        .client
        .post(srv.url("/api/v1/satellites/SCD1/records"))
        .bearer_auth(&op)
        .header("content-type", "text/csv")
        .body(csv)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::UNPROCESSABLE_ENTITY);
    let bytes = r.bytes().await.unwrap();
    /// The largest error body a bulk import may answer (bytes).
    const MAX_ERROR_BODY_BYTES: usize = 64 * 1024;
    assert!(bytes.len() < MAX_ERROR_BODY_BYTES, "{} bytes", bytes.len());
    let v: Value = serde_json::from_slice(&bytes).unwrap();
    assert_eq!(v["error"]["details"].as_array().unwrap().len(), 100, "{v}");
    let total = v["error"]["total_errors"].as_u64().unwrap();
    assert!(total >= rows, "every bad value is counted: {total}");
    assert_eq!(v["error"]["row"], 1);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_documented_span_is_1900_to_2100_and_date_errors_say_the_rule() {
    let srv = start(|_| {}).await;
    let op = srv.token("ops", Role::Operator).await;
    // a record's last day is tomorrow (UTC), before the span's end: a determination is
    // dated by an epoch that has passed
    let tomorrow = (chrono::Utc::now().date_naive() + chrono::Days::new(1)).to_string();
    for ok in ["1900-01-01", tomorrow.as_str()] {
        let (s, v) = srv
            .json(
                M::PUT,
                &format!("/api/v1/satellites/SCD1/records/{ok}"),
                &op,
                &record(ok),
            )
            .await;
        assert!(s.is_success(), "{ok}: {s} {v}");
    }
    for (bad, words) in [
        ("1899-12-31", "outside the years 1900–2100"),
        ("2101-01-01", "outside the years 1900–2100"),
        ("1993-8-6", "YYYY-MM-DD"),
        ("+1993-08-07", "YYYY-MM-DD"),
        (" 1993-08-05", "YYYY-MM-DD"),
        ("1993-02-30", "not a calendar day"),
        ("1993-08", "YYYY-MM-DD"),
    ] {
        let (s, v) = srv
            .json(
                M::PUT,
                "/api/v1/satellites/SCD1/records/1993-08-05",
                &op,
                &record(bad),
            )
            .await;
        assert_422_naming(s, &v, "date", bad);
        let message = v["error"]["message"].as_str().unwrap();
        assert!(message.contains(words), "{bad}: {v}");
        let (s, v) = srv
            .json(
                M::POST,
                "/api/v1/space-weather",
                &op,
                &json!([{"date": bad, "f107_sfu": 100.0, "f107_81d_sfu": 100.0, "kp": 2.0}]),
            )
            .await;
        assert_422_naming(s, &v, "date", &format!("space weather {bad:?}"));
        assert!(
            v["error"]["details"][0]["message"]
                .as_str()
                .unwrap()
                .contains(words),
            "{v}"
        );
    }
    // inside the span but after tomorrow: a space-weather day (a forecast) is taken, a
    // record is not
    let (s, v) = srv
        .json(
            M::PUT,
            "/api/v1/satellites/SCD1/records/2100-12-31",
            &op,
            &record("2100-12-31"),
        )
        .await;
    assert_422_naming(s, &v, "date", "2100-12-31");
    assert!(
        v["error"]["message"]
            .as_str()
            .unwrap()
            .contains("(tomorrow, UTC)"),
        "{v}"
    );
    // The document states the span as the date parameters' pattern.
    let (_, doc) = srv.get("/api/v1/openapi.json").await;
    let from = doc["paths"]["/api/v1/satellites/{name}/records"]["get"]["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "from")
        .cloned()
        .unwrap();
    let pattern = from["schema"]["pattern"].as_str().unwrap_or_default();
    assert!(
        pattern.contains("19[0-9]{2}") && pattern.contains("2100"),
        "{from}"
    );
    srv.stop().await;
}

/// A path of the OpenAPI document with its parameters filled in (SCD1, a record date, id 1).
fn concrete(path: &str) -> String {
    path.replace("{name}", "SCD1")
        .replace("{date}", "1993-08-05")
        .replace("{id}", "1")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_operation_with_a_body_in_the_document_refuses_other_content_types() {
    let srv = start(|_| {}).await;
    let admin = srv.token("admin", Role::Admin).await;
    let (_, doc) = srv.get("/api/v1/openapi.json").await;
    let mut checked = 0;
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            if op.get("requestBody").is_none() {
                continue;
            }
            let url = concrete(path);
            let method = M::from_bytes(method.to_uppercase().as_bytes()).unwrap();
            // A type the operation does not document (element sets take text/plain TLEs).
            let documented = &op["requestBody"]["content"];
            let other = ["text/plain", "application/octet-stream"]
                .into_iter()
                .find(|t| documented.get(*t).is_none())
                .expect("an undocumented content type");
            let (s, v) = srv
                .raw(method.clone(), &url, &admin, Some(other), "{}")
                .await;
            assert_eq!(s, StatusCode::UNSUPPORTED_MEDIA_TYPE, "{method} {url}: {v}");
            assert_eq!(v["error"]["code"], "unsupported_media_type", "{v}");
            assert_eq!(v["error"]["field"], "Content-Type", "{method} {url}: {v}");
            assert!(
                op["responses"].get("415").is_some(),
                "{method} {path} documents its 415"
            );
            checked += 1;
        }
    }
    assert!(checked >= 9, "{checked} operations with a body");
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_error_names_a_field_or_the_body() {
    let srv = start(|_| {}).await;
    let op = srv.token("ops", Role::Operator).await;
    let path = "/api/v1/satellites/SCD1/records/1993-08-05";
    for (body, field) in [
        ("{", "body"),
        ("\"text\"", "body"),
        (r#"{"date": "1993-08-05"}"#, "alpha_deg"),
        (
            r#"{"date":"1993-08-05","alpha_deg":280.0,"delta_deg":-80.0,"w_rpm":35.0,"colour":"red"}"#,
            "colour",
        ),
    ] {
        let (s, v) = srv
            .raw(M::PUT, path, &op, Some("application/json"), body)
            .await;
        assert!(s.is_client_error(), "{body}: {s} {v}");
        assert_eq!(v["error"]["field"], field, "{body}: {v}");
        let message = v["error"]["message"].as_str().unwrap();
        assert!(!message.contains(" at line "), "{body}: {v}");
    }
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_with_defaulted_from_or_to_obeys_the_longest_range() {
    let srv = start(|s| s.max_range_days = 10).await;
    let op = srv.token("ops", Role::Operator).await;
    let path = "/api/v1/satellites/SCD1/predictions";
    // The bundled SCD1 records span 1993-07-24 – 1993-09-01 (39 days).
    for (body, field) in [
        (
            json!({"mode": "daily_update", "model": "persistence"}),
            "from",
        ),
        (
            json!({"mode": "daily_update", "model": "persistence", "from": "1993-08-01"}),
            "to",
        ),
        (
            json!({"mode": "daily_update", "model": "persistence", "to": "1993-08-30"}),
            "from",
        ),
    ] {
        let (s, v) = srv.json(M::POST, path, &op, &body).await;
        assert_422_naming(s, &v, field, &body.to_string());
        assert!(
            v["error"]["message"]
                .as_str()
                .unwrap()
                .contains("at most 10"),
            "{v}"
        );
    }
    let (_, runs) = srv.get("/api/v1/satellites/SCD1/runs").await;
    assert_eq!(runs, json!([]), "nothing was run");
    let body = json!({"mode": "daily_update", "model": "persistence", "from": "1993-08-25"});
    let (s, v) = srv.json(M::POST, path, &op, &body).await;
    assert!(s.is_success(), "a defaulted end within the limit: {s} {v}");
    srv.stop().await;
}

/// A refused simulation answers at once (seconds): no integration ran.
const SIMULATION_REFUSAL_S: f64 = 1.0;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn simulations_that_would_make_the_integrator_crawl_are_refused_at_once() {
    let srv = start(|_| {}).await;
    let op = srv.token("ops", Role::Operator).await;
    let path = "/api/v1/satellites/SCD1/simulations";
    for (body, field, limit) in [
        (
            json!({"duration_s": 3000.0, "spin_rate_rpm": 3.5e16, "alpha_deg": 10.0, "delta_deg": 20.0}),
            "spin_rate_rpm",
            "600 rpm",
        ),
        (
            json!({"duration_s": 3000.0, "body_rates_rad_s": [1e10, 1e10, 1e10]}),
            "body_rates_rad_s",
            "600 rpm",
        ),
        (
            json!({"duration_s": 86400.0, "output_step_s": 600.0, "spin_rate_rpm": 500.0,
                   "alpha_deg": 10.0, "delta_deg": 20.0}),
            "spin_rate_rpm",
            "turns",
        ),
        (
            json!({"duration_s": 3000.0, "atol": 1e-300}),
            "atol",
            "1e-18",
        ),
        (
            json!({"duration_s": 3000.0, "rtol": 1e-15}),
            "rtol",
            "1e-14",
        ),
        // Past a satellite's own bound on P the eddy torque leaves DOP853 no first step.
        (
            json!({"duration_s": 10.0, "output_step_s": 1.0, "eddy_coefficient_m4_ohm": 1e300}),
            "eddy_coefficient_m4_ohm",
            "1e5",
        ),
        (
            json!({"duration_s": 10.0, "output_step_s": 1.0, "eddy_coefficient_m4_ohm": 1e12}),
            "eddy_coefficient_m4_ohm",
            "1e5",
        ),
        (
            json!({"duration_s": 10.0, "output_step_s": 1.0, "eddy_coefficient_m4_ohm": -1e12,
                   "allow_negative_eddy": true}),
            "eddy_coefficient_m4_ohm",
            "1e5",
        ),
        (
            json!({"duration_s": 10.0, "output_step_s": 1e300}),
            "output_step_s",
            "limit",
        ),
    ] {
        let started = std::time::Instant::now();
        let (s, v) = srv.json(M::POST, path, &op, &body).await;
        let took = started.elapsed().as_secs_f64();
        assert_422_naming(s, &v, field, &body.to_string());
        assert!(
            v["error"]["message"].as_str().unwrap().contains(limit),
            "{body}: {v}"
        );
        assert!(
            took < SIMULATION_REFUSAL_S,
            "{body}: refused after {took:.2} s"
        );
    }
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn token_names_may_hold_a_dot_but_not_start_with_one() {
    let srv = start(|_| {}).await;
    let admin = srv.token("admin", Role::Admin).await;
    for bad in [".", "..", ".ops", "a b", "a/b", ""] {
        let (s, v) = srv
            .json(
                M::POST,
                "/api/v1/tokens",
                &admin,
                &json!({"name": bad, "role": "operator"}),
            )
            .await;
        assert_422_naming(s, &v, "name", &format!("token name {bad:?}"));
        assert!(
            v["error"]["message"]
                .as_str()
                .unwrap()
                .contains(spinaxis::api::auth::TOKEN_NAME_PATTERN),
            "{v}"
        );
    }
    let (s, v) = srv
        .json(
            M::POST,
            "/api/v1/tokens",
            &admin,
            &json!({"name": "ops.night_shift-2", "role": "operator"}),
        )
        .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    let (_, doc) = srv.get("/api/v1/openapi.json").await;
    assert_eq!(
        doc["components"]["schemas"]["CreateTokenRequest"]["properties"]["name"]["pattern"],
        spinaxis::api::auth::TOKEN_NAME_PATTERN,
        "the document states the pattern"
    );
    srv.stop().await;
}

/// serde's derived `Deserialize` of a struct also takes a JSON array (the fields in
/// order): a record, a space-weather day or a request body given as an array is refused
/// whole, naming the row, and nothing is stored.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn json_arrays_are_refused_as_row_objects_naming_the_row() {
    let srv = start(|_| {}).await;
    let op = srv.token("ops", Role::Operator).await;
    let (_, before) = srv.get("/api/v1/satellites/SCD1/records").await;
    let n_before = before.as_array().unwrap().len();

    // records: the fourth row positional, the others objects
    let rows = json!([
        record("1993-08-01"),
        record("1993-08-02"),
        record("1993-08-03"),
        ["1993-08-04", 280.0, -80.0, 35.0],
        record("1993-08-05"),
    ]);
    let (s, v) = srv
        .json(M::POST, "/api/v1/satellites/SCD1/records", &op, &rows)
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["row"], 4, "{v}");
    assert_eq!(v["error"]["field"], "body", "{v}");
    let detail = &v["error"]["details"][0];
    assert_eq!(detail["row"], 4, "{v}");
    assert!(
        detail["message"]
            .as_str()
            .unwrap()
            .contains("expected an object"),
        "{v}"
    );
    // every row positional
    let (s, v) = srv
        .json(
            M::POST,
            "/api/v1/satellites/SCD1/records",
            &op,
            &json!([["1993-07-24", 1.0, 2.0, 35.0]]),
        )
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["row"], 1, "{v}");
    // an object inside a row given as an array
    let mut with_elements = record("1993-08-06");
    with_elements["elements"] = json!([7_130_000.0, 0.001, 25.0, 10.0, 20.0, 30.0]);
    let (s, v) = srv
        .json(
            M::POST,
            "/api/v1/satellites/SCD1/records",
            &op,
            &json!([record("1993-08-07"), with_elements]),
        )
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["row"], 2, "{v}");
    assert_eq!(v["error"]["field"], "elements", "{v}");
    let (_, after) = srv.get("/api/v1/satellites/SCD1/records").await;
    assert_eq!(
        after.as_array().unwrap().len(),
        n_before,
        "nothing was stored"
    );

    // space weather
    let (s, v) = srv
        .json(
            M::POST,
            "/api/v1/space-weather",
            &op,
            &json!([
                {"date": "2030-01-01", "f107_sfu": 150.0, "f107_81d_sfu": 140.0, "kp": 2.0},
                ["2030-01-02", 150.0, 140.0, 2.0],
            ]),
        )
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["row"], 2, "{v}");
    let (_, weather) = srv
        .get("/api/v1/space-weather?from=2030-01-01&to=2030-01-02")
        .await;
    assert_eq!(weather.as_array().map(Vec::len), Some(0), "{weather}");

    // one record, and a request body, as arrays
    let (s, v) = srv
        .json(
            M::PUT,
            "/api/v1/satellites/SCD1/records/1993-08-05",
            &op,
            &json!(["1993-08-05", 280.0, -80.0, 35.0]),
        )
        .await;
    assert_422_naming(s, &v, "body", "a record as an array");
    let (s, v) = srv
        .json(
            M::POST,
            "/api/v1/satellites/SCD1/simulations",
            &op,
            &json!([600.0, 300.0]),
        )
        .await;
    assert_422_naming(s, &v, "body", "a simulation request as an array");
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_operation_refuses_a_query_parameter_it_does_not_declare() {
    let srv = start(|_| {}).await;
    let admin = srv.token("admin", Role::Admin).await;
    let (_, doc) = srv.get("/api/v1/openapi.json").await;
    let (records_before, (_, satellites_before)) = (
        srv.record_count("SCD1").await,
        srv.get("/api/v1/satellites").await,
    );
    let mut checked = 0;
    for (path, item) in doc["paths"].as_object().unwrap() {
        if !path.starts_with("/api/v1/") {
            continue;
        }
        for (method, op) in item.as_object().unwrap() {
            let declared: Vec<&str> = op["parameters"]
                .as_array()
                .into_iter()
                .flatten()
                .filter(|p| p["in"] == "query")
                .map(|p| p["name"].as_str().unwrap())
                .collect();
            let method = M::from_bytes(method.to_uppercase().as_bytes()).unwrap();
            // Refused before anything runs: a POST or DELETE changes nothing.
            let url = format!("{}?undeclared_parameter=1", concrete(path));
            let (s, v) = srv.raw(method.clone(), &url, &admin, None, "").await;
            assert_eq!(s, StatusCode::BAD_REQUEST, "{method} {url}: {v}");
            assert_eq!(v["error"]["code"], "invalid_query", "{method} {url}: {v}");
            assert_eq!(v["error"]["field"], "undeclared_parameter", "{v}");
            let message = v["error"]["message"].as_str().unwrap();
            for name in &declared {
                assert!(
                    message.contains(name),
                    "{method} {path} lists `{name}`: {v}"
                );
            }
            if declared.is_empty() {
                assert!(message.contains("no query parameters"), "{v}");
            }
            assert!(
                op["responses"].get("400").is_some(),
                "{method} {path} documents its 400"
            );
            checked += 1;
        }
    }
    assert!(checked >= 30, "{checked} operations");
    assert_eq!(
        srv.record_count("SCD1").await,
        records_before,
        "no record touched"
    );
    assert_eq!(srv.get("/api/v1/satellites").await.1, satellites_before);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_query_parameter_is_honoured_or_refused_never_ignored() {
    let srv = start(|_| {}).await;
    // Declared parameters answer as before, also on HEAD (a GET's).
    let (s, v) = srv
        .get("/api/v1/satellites/SCD1/records?from=1993-08-05&to=1993-08-06")
        .await;
    assert_eq!(s, StatusCode::OK, "{v}");
    assert_eq!(v.as_array().map(Vec::len), Some(2), "{v}");
    let head = reqwest::Client::new()
        .head(srv.url("/api/v1/satellites/SCD1/records?from=1993-08-05"))
        .send()
        .await
        .unwrap();
    assert_eq!(head.status(), StatusCode::OK);
    // The accuracy table has no lead parameter: a lead was ignored before, answering all
    // leads as if it had been honoured.
    let (s, v) = srv.get("/api/v1/satellites/SCD1/accuracy?lead=3").await;
    assert_eq!(s, StatusCode::BAD_REQUEST, "{v}");
    assert_eq!(v["error"]["field"], "lead", "{v}");
    // A misspelt declared parameter names what was meant.
    let (s, v) = srv
        .get("/api/v1/satellites/SCD1/records?form=1993-08-05")
        .await;
    assert_eq!(s, StatusCode::BAD_REQUEST, "{v}");
    assert_eq!(v["error"]["field"], "form", "{v}");
    assert!(
        v["error"]["message"].as_str().unwrap().contains("from"),
        "{v}"
    );
    // A declared parameter with a value that does not fit is named too.
    let (s, v) = srv.get("/api/v1/alerts?active=maybe").await;
    assert_eq!(s, StatusCode::BAD_REQUEST, "{v}");
    assert_eq!(v["error"]["field"], "active", "{v}");
    assert!(
        v["error"]["message"].as_str().unwrap().contains("`active`"),
        "{v}"
    );
    // A kilobyte-long name is echoed shortened.
    let long = "x".repeat(2000);
    let (s, v) = srv.get(&format!("/api/v1/satellites?{long}=1")).await;
    assert_eq!(s, StatusCode::BAD_REQUEST, "{v}");
    assert!(v["error"]["message"].as_str().unwrap().len() < 300, "{v}");
    // The probes outside the API ignore a monitor's cache-buster.
    for probe in ["/health?nocache=1", "/metrics?nocache=1"] {
        let r = reqwest::get(srv.url(probe)).await.unwrap();
        assert_eq!(r.status(), StatusCode::OK, "{probe}");
    }
    srv.stop().await;
}

/// A JSON body that is not UTF-8 is refused as such (400 `invalid_json`), naming the
/// byte offset, line and column of its first invalid byte — not as a wrong shape at a
/// field — on every endpoint that reads JSON.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_json_body_that_is_not_utf8_is_refused_naming_the_first_bad_byte() {
    let srv = start(|_| {}).await;
    let op = srv.token("ops", Role::Operator).await;
    // The bad byte in a value, then in a key (second line).
    let in_value =
        b"[{\"date\":\"1993-09-12\xff\",\"alpha_deg\":280.0,\"delta_deg\":-80.0,\"w_rpm\":35.0}]"
            .to_vec();
    let in_key = b"[{\"date\":\"1993-09-12\",\"alpha_deg\":280.0,\"delta_deg\":-80.0,\"w_rpm\":35.0},\n{\"da\xfete\":\"1993-09-13\"}]".to_vec();
    for (path, body, offset, line, column) in [
        (
            "/api/v1/satellites/SCD1/records",
            in_value.clone(),
            20,
            1,
            21,
        ),
        ("/api/v1/satellites/SCD1/records", in_key, 77, 2, 5),
        ("/api/v1/space-weather", in_value, 20, 1, 21),
    ] {
        let r = srv
            .client
            .post(srv.url(path))
            .bearer_auth(&op)
            .header("content-type", "application/json")
            .body(body)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::BAD_REQUEST, "{path}");
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["error"]["code"], "invalid_json", "{v}");
        assert_eq!(v["error"]["field"], "body", "{v}");
        let message = v["error"]["message"].as_str().unwrap_or_default();
        assert!(message.contains("UTF-8"), "{v}");
        assert!(
            message.contains(&format!(
                "byte offset {offset} (line {line}, column {column})"
            )),
            "{v}"
        );
    }
    srv.stop().await;
}

/// Every text body is read as UTF-8: a body whose `Content-Type` declares a charset it
/// cannot be read in as UTF-8 (UTF-16, or Latin-1 with a non-ASCII byte) is 415 naming
/// the header, never read with other characters. UTF-8 (in any spelling) and US-ASCII
/// are accepted, and so is a body declared Latin-1 whose bytes are all ASCII (the same
/// text), as some clients declare by default; a request without a body is not examined.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_body_in_a_charset_other_than_utf8_is_415_naming_the_header() {
    let srv = start(|_| {}).await;
    let op = srv.token("ops", Role::Operator).await;
    // `tail`: bytes after the JSON (0xA0, a no-break space in Latin-1, is not ASCII)
    let put = |content_type: &'static str, date: &'static str, tail: &'static [u8]| {
        let mut bytes = serde_json::to_vec(&record(date)).unwrap();
        bytes.extend_from_slice(tail);
        srv.client
            .put(srv.url(&format!("/api/v1/satellites/SCD1/records/{date}")))
            .bearer_auth(&op)
            .header("content-type", content_type)
            .body(bytes)
            .send()
    };
    for (content_type, tail) in [
        ("application/json; charset=latin1", &[0xA0][..]),
        ("application/json; charset=\"UTF-16\"", &[][..]),
        ("application/json;charset=utf-32", &[][..]),
    ] {
        let r = put(content_type, "1993-10-21", tail).await.unwrap();
        assert_eq!(
            r.status(),
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "{content_type}"
        );
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["error"]["code"], "unsupported_media_type", "{v}");
        assert_eq!(v["error"]["field"], "Content-Type", "{v}");
    }
    let (s, _) = srv.get("/api/v1/satellites/SCD1/records/1993-10-21").await;
    assert_eq!(s, StatusCode::NOT_FOUND, "a refused body wrote nothing");
    for (content_type, date) in [
        ("application/json; charset=UTF-8", "1993-10-21"),
        ("application/json; charset=\"utf8\"", "1993-10-22"),
        ("application/json; charset=us-ascii", "1993-10-23"),
        ("application/json; charset=ISO-8859-1", "1993-10-24"),
    ] {
        let r = put(content_type, date, b" ").await.unwrap();
        assert_eq!(r.status(), StatusCode::CREATED, "{content_type}");
    }
    let r = srv
        .client
        .get(srv.url("/api/v1/satellites/SCD1/records/1993-10-24"))
        .header("content-type", "text/plain; charset=utf-16")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK, "a request without a body");
    srv.stop().await;
}

/// The server decodes no `Content-Encoding`: a body sent with one other than `identity`
/// is 415 naming the header, never read as plain text; `identity` is accepted.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_body_with_an_unsupported_content_encoding_is_415_naming_the_header() {
    let srv = start(|_| {}).await;
    let op = srv.token("ops", Role::Operator).await;
    let body = serde_json::to_vec(&record("1993-10-20")).unwrap();
    for coding in ["gzip", "br", "identity, deflate"] {
        let r = srv
            .client
            .put(srv.url("/api/v1/satellites/SCD1/records/1993-10-20"))
            .bearer_auth(&op)
            .header("content-type", "application/json")
            .header("content-encoding", coding)
            .body(body.clone())
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::UNSUPPORTED_MEDIA_TYPE, "{coding}");
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["error"]["code"], "unsupported_media_type", "{v}");
        assert_eq!(v["error"]["field"], "Content-Encoding", "{v}");
    }
    let (s, _) = srv.get("/api/v1/satellites/SCD1/records/1993-10-20").await;
    assert_eq!(s, StatusCode::NOT_FOUND, "a refused body wrote nothing");
    let r = srv
        .client
        .put(srv.url("/api/v1/satellites/SCD1/records/1993-10-20"))
        .bearer_auth(&op)
        .header("content-type", "application/json")
        .header("content-encoding", "identity")
        .body(body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::CREATED);
    srv.stop().await;
}

/// A prediction run's mode refused as unknown lists the modes a run is computed in, not
/// `forecast` (an evaluation mode, which the run endpoints refuse with its reason); the
/// evaluation, which takes it, lists it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_unknown_mode_lists_the_modes_the_endpoint_takes() {
    let srv = start(|_| {}).await;
    for path in [
        "/api/v1/satellites/SCD1/runs?mode=bogus",
        "/api/v1/satellites/SCD1/predictions?mode=bogus",
    ] {
        let (s, v) = srv.get(path).await;
        assert!(s.is_client_error(), "{path}: {s} {v}");
        let message = v["error"]["message"].as_str().unwrap();
        assert!(
            message.contains("daily_update")
                && message.contains("no_update")
                && !message.contains("forecast"),
            "{path}: {message}"
        );
    }
    let (s, v) = srv
        .get("/api/v1/satellites/SCD1/evaluation?mode=bogus")
        .await;
    assert!(s.is_client_error(), "{s} {v}");
    assert!(
        v["error"]["message"].as_str().unwrap().contains("forecast"),
        "{v}"
    );
    srv.stop().await;
}

/// A write guarded by `If-Match` with an entity tag is refused 412 and does nothing:
/// the server sends no `ETag`, so no tag is the record's current one (RFC 9110 §13.1.1),
/// and ignoring the guard would let a stale client overwrite a record that changed.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_write_guarded_by_an_entity_tag_is_412_and_writes_nothing() {
    let srv = start(|_| {}).await;
    let op = srv.token("ops", Role::Operator).await;
    let path = "/api/v1/satellites/SCD2/records/2002-03-01";
    let (_, before) = srv.get(path).await;
    let record = json!({"date": "2002-03-01", "alpha_deg": 1.0, "delta_deg": 2.0, "w_rpm": 30.0});
    // a stale tag; "only if it exists" on a record that does not; "only if it does not
    // exist" on one that does
    let missing = "/api/v1/satellites/SCD2/records/2002-04-20";
    for (method, at, header, value) in [
        (M::PUT, path, "if-match", "\"stale\""),
        (M::DELETE, path, "if-match", "\"stale\""),
        (M::PUT, missing, "if-match", "*"),
        (M::PUT, path, "if-none-match", "*"),
    ] {
        let r = srv
            .client
            .request(method.clone(), srv.url(at))
            .bearer_auth(&op)
            .header(header, value)
            .json(&record)
            .send()
            .await
            .unwrap();
        assert_eq!(
            r.status(),
            StatusCode::PRECONDITION_FAILED,
            "{method} {at} {header}"
        );
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["error"]["code"], "precondition_failed", "{v}");
        let named = if header == "if-match" {
            "If-Match"
        } else {
            "If-None-Match"
        };
        assert_eq!(v["error"]["field"], named, "{v}");
    }
    let (_, after) = srv.get(path).await;
    assert_eq!(before, after, "the guarded writes changed the record");
    let (status, _) = srv.get(missing).await;
    assert_eq!(
        status,
        StatusCode::NOT_FOUND,
        "a guarded write created the record"
    );
    // a read's If-None-Match never matches (no ETag): answered in full
    let r = srv
        .client
        .get(srv.url(path))
        .header("if-none-match", "\"any\"")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    srv.stop().await;
}
