//! Integration tests of `spinaxis serve`'s HTTP API: each test
//! starts the real server (the same router and `serve` function as the binary) on a free
//! 127.0.0.1 port with a temporary SQLite database and talks to it with reqwest.

use crate::support::server::{start, start_with, start_with_limits, temp_db};
use reqwest::StatusCode;
use serde_json::{Value, json};
use spinaxis::config::Settings;
use spinaxis::predict::{Mode, PredictOptions, predict_bundled};
use spinaxis::store::Role;

/// The same number computed twice, or passed through JSON, by the same code (deg).
const SAME_COMPUTATION_TOL_DEG: f64 = 1e-12;
/// |ω| of a torque-free run against its start (relative): DOP853 at the simulation's
/// default tolerances conserves it to ~1e-12 over the run.
const FREE_SPIN_CONSERVATION_REL: f64 = 1e-9;

fn assert_error(v: &Value, code: &str) {
    assert_eq!(v["error"]["code"], code, "{v}");
    assert!(
        v["error"]["message"]
            .as_str()
            .is_some_and(|m| !m.is_empty()),
        "{v}"
    );
    assert!(
        v["error"].get("field").is_some() && v["error"].get("row").is_some(),
        "{v}"
    );
}

/// Asserts the API's rows equal the engine's (JSON round trip: relative 1e-12).
fn assert_rows_equal(api_rows: &Value, engine_rows: &Value) {
    let a = api_rows.as_array().expect("api rows");
    let e = engine_rows.as_array().expect("engine rows");
    assert_eq!(a.len(), e.len(), "row count");
    for (ra, re) in a.iter().zip(e) {
        let re = re.as_object().expect("engine row");
        for (k, ve) in re {
            let va = &ra[k];
            match (va.as_f64(), ve.as_f64()) {
                (Some(x), Some(y)) => {
                    assert!(
                        (x - y).abs() <= 1e-12 * y.abs().max(1.0),
                        "{} {k}: api {x} engine {y}",
                        re["date"]
                    )
                }
                _ => assert_eq!(va, ve, "{} {k}", re["date"]),
            }
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_openapi_docs_and_unknown_paths() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let (s, v) = srv.get("/health").await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(v["database"], "ok");

    let (s, doc) = srv.get("/api/v1/openapi.json").await;
    assert_eq!(s, StatusCode::OK);
    let paths = doc["paths"].as_object().expect("paths");
    for (p, methods) in [
        ("/api/v1/satellites", &["get", "post"][..]),
        ("/api/v1/satellites/{name}", &["get", "put", "delete"][..]),
        ("/api/v1/satellites/{name}/records", &["get", "post"][..]),
        (
            "/api/v1/satellites/{name}/records/{date}",
            &["get", "put", "delete"][..],
        ),
        (
            "/api/v1/satellites/{name}/predictions",
            &["get", "post"][..],
        ),
        ("/api/v1/satellites/{name}/runs", &["get"][..]),
        ("/api/v1/runs/{id}", &["get"][..]),
        ("/api/v1/satellites/{name}/simulations", &["post"][..]),
        ("/api/v1/jobs/{id}", &["get", "delete"][..]),
        ("/api/v1/jobs/{id}/result", &["get"][..]),
        ("/api/v1/tokens", &["get", "post"][..]),
        ("/api/v1/space-weather", &["get", "post"][..]),
        ("/api/v1/satellites/{name}/elements", &["get", "post"][..]),
        (
            "/api/v1/satellites/{name}/elements/{epoch}",
            &["delete"][..],
        ),
        ("/health", &["get"][..]),
    ] {
        for m in methods {
            assert!(
                paths.get(p).and_then(|x| x.get(*m)).is_some(),
                "openapi lacks {m} {p}"
            );
        }
    }
    assert!(doc["components"]["securitySchemes"]["bearer"].is_object());

    let r = srv
        .client
        .get(srv.url("/api/v1/docs"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let html = r.text().await.unwrap();
    assert!(html.contains("/api/v1/openapi.json"));
    // Offline: no external script, style or font.
    assert!(
        !html.contains("<script src") && !html.contains("http://") && !html.contains("https://"),
        "docs page loads from outside"
    );

    let (s, v) = srv.get("/api/v1/nothing-here").await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    assert_error(&v, "not_found");
    let (s, v) = srv
        .send(reqwest::Method::PATCH, "/api/v1/satellites", None, None)
        .await;
    assert_eq!(s, StatusCode::METHOD_NOT_ALLOWED);
    assert_error(&v, "method_not_allowed");
    // Every response carries a request id: the client's when it is a plain id, else
    // one of the server's (a client's text with spaces, `token=` or 8000 characters
    // would otherwise be written into the log line as if the server had).
    let r = srv.client.get(srv.url("/health")).send().await.unwrap();
    assert!(r.headers().get("x-request-id").is_some());
    let id_of = async |sent: &str| {
        let r = srv
            .client
            .get(srv.url("/health"))
            .header("x-request-id", sent)
            .send()
            .await
            .unwrap();
        r.headers()["x-request-id"].to_str().unwrap().to_owned()
    };
    for kept in [
        "0f8fad5b-d9cb-469f-a165-70867728950e",
        "ops-host/AbCdEf-000001",
        "Zy8vXW1@XgkAAC0TVZgAAAAB",
        "0f8fad5b#17",
    ] {
        assert_eq!(id_of(kept).await, kept);
    }
    for forged in ["x token=adm", &"a".repeat(8000), "a\tb"] {
        let got = id_of(forged).await;
        assert_ne!(got, forged);
        assert!(spinaxis::api::is_safe_request_id(&got), "{got}");
    }
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn satellites_crud_and_admin_only_writes() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let admin = srv.token("admin", Role::Admin).await;
    let operator = srv.token("ops", Role::Operator).await;
    let (s, list) = srv.get("/api/v1/satellites").await;
    assert_eq!(s, StatusCode::OK);
    let names: Vec<&str> = list
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["SCD1", "SCD2"], "bundled satellites on first start");

    let mut new_sat = list[0].clone();
    new_sat["name"] = json!("TEST-1");
    new_sat["norad_id"] = json!(99_001);
    new_sat["international_designator"] = json!("2099-001A");
    use reqwest::Method as M;
    // No token, wrong token, operator token: 401, 401, 403, and nothing changes.
    for (token, status, code) in [
        (None, StatusCode::UNAUTHORIZED, "unauthorized"),
        (Some("spx_wrong"), StatusCode::UNAUTHORIZED, "unauthorized"),
        (Some(operator.as_str()), StatusCode::FORBIDDEN, "forbidden"),
    ] {
        let (s, v) = srv
            .send(M::POST, "/api/v1/satellites", token, Some(new_sat.clone()))
            .await;
        assert_eq!(s, status, "POST {v}");
        assert_error(&v, code);
        let (s, _) = srv
            .send(
                M::PUT,
                "/api/v1/satellites/SCD1",
                token,
                Some(list[0].clone()),
            )
            .await;
        assert_eq!(s, status, "PUT");
        let (s, _) = srv
            .send(
                M::DELETE,
                "/api/v1/satellites/SCD2?cascade=true",
                token,
                None,
            )
            .await;
        assert_eq!(s, status, "DELETE");
        let (s, _) = srv
            .send(
                M::POST,
                "/api/v1/tokens",
                token,
                Some(json!({"name": "x", "role": "admin"})),
            )
            .await;
        assert_eq!(s, status, "POST token");
    }
    let (_, after) = srv.get("/api/v1/satellites").await;
    assert_eq!(after, list, "rejected writes changed nothing");
    let (_, tokens) = srv.send(M::GET, "/api/v1/tokens", Some(&admin), None).await;
    assert_eq!(tokens.as_array().unwrap().len(), 2);

    // Admin: create, duplicate, invalid, unknown field, read, replace, delete.
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/satellites",
            Some(&admin),
            Some(new_sat.clone()),
        )
        .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    assert_eq!(v, new_sat);
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/satellites",
            Some(&admin),
            Some(new_sat.clone()),
        )
        .await;
    assert_eq!(s, StatusCode::CONFLICT);
    assert_error(&v, "conflict");
    // A name that differs only in case is the same satellite's (one products folder on
    // a case-insensitive file system): 409 naming the stored one.
    let mut other_case = new_sat.clone();
    other_case["name"] = json!("test-1");
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/satellites",
            Some(&admin),
            Some(other_case),
        )
        .await;
    assert_eq!(s, StatusCode::CONFLICT, "{v}");
    assert!(
        v["error"]["message"].as_str().unwrap().contains("'TEST-1'"),
        "{v}"
    );
    // SCD1's NORAD id under another name: the products' OBJECT_ID and the element
    // sets would not tell the two apart, so it is refused naming the field and SCD1.
    let mut same_norad = new_sat.clone();
    same_norad["name"] = json!("TEST-3");
    same_norad["norad_id"] = list[0]["norad_id"].clone();
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/satellites",
            Some(&admin),
            Some(same_norad.clone()),
        )
        .await;
    assert_eq!(s, StatusCode::CONFLICT, "{v}");
    assert_error(&v, "conflict");
    assert_eq!(v["error"]["field"], "norad_id", "{v}");
    assert!(
        v["error"]["message"].as_str().unwrap().contains("'SCD1'"),
        "{v}"
    );
    let mut bad = new_sat.clone();
    bad["name"] = json!("TEST-2");
    bad["cross_section_m2"] = json!(-1.0);
    bad["sun_aspect_min_deg"] = json!(95.0);
    let (s, v) = srv
        .send(M::POST, "/api/v1/satellites", Some(&admin), Some(bad))
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(v["error"]["field"], "cross_section_m2", "{v}");
    assert_eq!(v["error"]["details"].as_array().unwrap().len(), 2, "{v}");
    let band_said = |v: &serde_json::Value, min: &str, max: &str| {
        v["error"]["details"].as_array().unwrap().iter().any(|d| {
            d["field"] == "sun_aspect_min_deg"
                && d["message"].as_str().unwrap().contains(&format!(
                    "sun_aspect_min_deg {min} deg must be less than sun_aspect_max_deg {max} deg"
                ))
        })
    };
    assert!(
        band_said(
            &v,
            "95",
            &new_sat["sun_aspect_max_deg"].as_f64().unwrap().to_string()
        ),
        "{v}"
    );
    let mut unknown = new_sat.clone();
    unknown["colour"] = json!("blue");
    let (s, v) = srv
        .send(M::POST, "/api/v1/satellites", Some(&admin), Some(unknown))
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(v["error"]["field"], "colour", "{v}");
    let r = srv
        .client
        .post(srv.url("/api/v1/satellites"))
        .bearer_auth(&admin)
        .body("{}")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::UNSUPPORTED_MEDIA_TYPE);

    let (s, v) = srv.get("/api/v1/satellites/TEST-1").await;
    assert_eq!((s, &v), (StatusCode::OK, &new_sat));
    let mut changed = new_sat.clone();
    changed["drag_coefficient"] = json!(2.0);
    let (s, v) = srv
        .send(
            M::PUT,
            "/api/v1/satellites/TEST-1",
            Some(&admin),
            Some(changed.clone()),
        )
        .await;
    assert_eq!(s, StatusCode::OK, "{v}");
    assert_eq!(
        srv.get("/api/v1/satellites/TEST-1").await.1["drag_coefficient"],
        2.0
    );
    let (s, v) = srv
        .send(
            M::PUT,
            "/api/v1/satellites/TEST-9",
            Some(&admin),
            Some(changed.clone()),
        )
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "name mismatch {v}");
    // a minimum raised above the maximum is named on the minimum, with both values, as
    // on a creation
    let mut inverted = changed.clone();
    inverted["sun_aspect_min_deg"] = json!(150.0);
    inverted["sun_aspect_max_deg"] = json!(140.0);
    let (s, v) = srv
        .send(
            M::PUT,
            "/api/v1/satellites/TEST-1",
            Some(&admin),
            Some(inverted),
        )
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["field"], "sun_aspect_min_deg", "{v}");
    assert!(band_said(&v, "150", "140"), "{v}");
    let mut to_scd2 = changed.clone();
    to_scd2["norad_id"] = list[1]["norad_id"].clone();
    let (s, v) = srv
        .send(
            M::PUT,
            "/api/v1/satellites/TEST-1",
            Some(&admin),
            Some(to_scd2),
        )
        .await;
    assert_eq!(s, StatusCode::CONFLICT, "{v}");
    assert_eq!(v["error"]["field"], "norad_id", "{v}");
    assert_eq!(
        srv.get("/api/v1/satellites/TEST-1").await.1,
        changed,
        "a refused replacement changes nothing"
    );
    let (s, _) = srv
        .send(M::DELETE, "/api/v1/satellites/SCD2", Some(&admin), None)
        .await;
    assert_eq!(s, StatusCode::CONFLICT, "SCD2 has records");
    let (s, _) = srv
        .send(M::DELETE, "/api/v1/satellites/TEST-1", Some(&admin), None)
        .await;
    assert_eq!(s, StatusCode::NO_CONTENT);
    let (s, v) = srv.get("/api/v1/satellites/TEST-1").await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    assert_error(&v, "not_found");

    // Tokens over the API: create (secret once, kept by no cache), use, revoke.
    let (s, headers, v) = srv
        .send_with_headers(
            M::POST,
            "/api/v1/tokens",
            Some(&admin),
            Some(json!({"name": "night", "role": "operator"})),
        )
        .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    assert_eq!(headers["cache-control"], "no-store");
    let night = v["token"].as_str().unwrap().to_owned();
    let (s, _) = srv
        .send(
            M::DELETE,
            "/api/v1/satellites/SCD1/records/1993-07-24",
            Some(&night),
            None,
        )
        .await;
    assert_eq!(s, StatusCode::NO_CONTENT);
    let (s, _) = srv
        .send(M::DELETE, "/api/v1/tokens/night", Some(&admin), None)
        .await;
    assert_eq!(s, StatusCode::NO_CONTENT);
    let (s, _) = srv
        .send(
            M::DELETE,
            "/api/v1/satellites/SCD1/records/1993-07-25",
            Some(&night),
            None,
        )
        .await;
    assert_eq!(s, StatusCode::UNAUTHORIZED, "revoked token");
    // The last admin token in force is not revoked over the API (no one could manage
    // tokens afterwards): 409 saying what to do, and it still works.
    let (s, v) = srv
        .send(M::DELETE, "/api/v1/tokens/admin", Some(&admin), None)
        .await;
    assert_eq!(s, StatusCode::CONFLICT, "{v}");
    assert_error(&v, "last_admin_token");
    assert!(
        v["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("create another admin token first")),
        "{v}"
    );
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/tokens",
            Some(&admin),
            Some(json!({"name": "admin-2", "role": "admin"})),
        )
        .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    let admin_2 = v["token"].as_str().unwrap().to_owned();
    let (s, _) = srv
        .send(M::DELETE, "/api/v1/tokens/admin", Some(&admin_2), None)
        .await;
    assert_eq!(
        s,
        StatusCode::NO_CONTENT,
        "with another admin token in force"
    );
    srv.stop().await;
}

/// A satellite's international designator (COSPAR id): the bundled SCD1 and SCD2 have
/// theirs; one in the full form `YYYY-NNNP{PP}` is stored and read back, changed and
/// cleared; any other form is 422 naming the field; one another satellite holds is 409
/// naming the field and the holder; leaving it out means not known.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn satellites_international_designator_is_checked_stored_and_read_back() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let admin = srv.token("admin", Role::Admin).await;
    use reqwest::Method as M;
    let (_, scd1) = srv.get("/api/v1/satellites/SCD1").await;
    assert_eq!(scd1["international_designator"], "1993-009B", "{scd1}");
    let (_, scd2) = srv.get("/api/v1/satellites/SCD2").await;
    assert_eq!(scd2["international_designator"], "1998-060A", "{scd2}");

    let mut sat = scd1.clone();
    sat["name"] = json!("DESIG-1");
    sat["norad_id"] = json!(null);
    for bad in [
        json!("93009B"),
        json!("1993-9B"),
        json!("1993-009b"),
        json!("1993-000A"),
        json!("1956-001A"),
        json!("1993-009ABCD"),
        json!(" 1993-009C"),
        json!(""),
        json!(1993),
    ] {
        sat["international_designator"] = bad.clone();
        let (s, v) = srv
            .send(
                M::POST,
                "/api/v1/satellites",
                Some(&admin),
                Some(sat.clone()),
            )
            .await;
        assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{bad}: {v}");
        assert_eq!(
            v["error"]["field"], "international_designator",
            "{bad}: {v}"
        );
    }
    let (s, _) = srv.get("/api/v1/satellites/DESIG-1").await;
    assert_eq!(s, StatusCode::NOT_FOUND, "nothing was created");

    sat["international_designator"] = json!("1993-009B");
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/satellites",
            Some(&admin),
            Some(sat.clone()),
        )
        .await;
    assert_eq!(s, StatusCode::CONFLICT, "{v}");
    assert_eq!(v["error"]["field"], "international_designator", "{v}");
    assert!(
        v["error"]["message"].as_str().unwrap().contains("'SCD1'"),
        "{v}"
    );

    sat["international_designator"] = json!("2024-123ABC");
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/satellites",
            Some(&admin),
            Some(sat.clone()),
        )
        .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    assert_eq!(v, sat);
    assert_eq!(srv.get("/api/v1/satellites/DESIG-1").await.1, sat);

    let mut to_scd2 = sat.clone();
    to_scd2["international_designator"] = json!("1998-060A");
    let (s, v) = srv
        .send(
            M::PUT,
            "/api/v1/satellites/DESIG-1",
            Some(&admin),
            Some(to_scd2),
        )
        .await;
    assert_eq!(s, StatusCode::CONFLICT, "{v}");
    assert_eq!(v["error"]["field"], "international_designator", "{v}");
    assert_eq!(srv.get("/api/v1/satellites/DESIG-1").await.1, sat);

    sat["international_designator"] = json!(null);
    let (s, v) = srv
        .send(
            M::PUT,
            "/api/v1/satellites/DESIG-1",
            Some(&admin),
            Some(sat.clone()),
        )
        .await;
    assert_eq!(s, StatusCode::OK, "{v}");
    assert_eq!(srv.get("/api/v1/satellites/DESIG-1").await.1, sat);

    let mut unstated = sat.clone();
    unstated["name"] = json!("DESIG-2");
    unstated
        .as_object_mut()
        .unwrap()
        .remove("international_designator");
    let (s, v) = srv
        .send(M::POST, "/api/v1/satellites", Some(&admin), Some(unstated))
        .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    assert_eq!(v["international_designator"], json!(null), "{v}");

    // The OpenAPI document states the field with the rule the server applies.
    let (_, doc) = srv.get("/api/v1/openapi.json").await;
    let field =
        &doc["components"]["schemas"]["SatelliteDto"]["properties"]["international_designator"];
    assert_eq!(
        field["pattern"],
        spinaxis::domain::INTERNATIONAL_DESIGNATOR_PATTERN,
        "{field}"
    );
    assert!(
        doc["components"]["schemas"]["SatelliteDto"]["required"]
            .as_array()
            .is_some_and(|r| !r.contains(&json!("international_designator"))),
        "optional"
    );
    assert!(
        doc["components"]["schemas"]["ElementSetDto"]["properties"]
            .get("international_designator")
            .is_some(),
        "element sets show theirs"
    );
    srv.stop().await;
}

/// A record dated after tomorrow (UTC) is a typo, not a determination: refused whole,
/// naming the row and the field, by the bulk import and by the one-day PUT; tomorrow's
/// (a control centre whose day ends after 00:00 UTC) is taken.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn records_dated_after_tomorrow_are_refused_naming_the_row() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let op = srv.token("ops", Role::Operator).await;
    use reqwest::Method as M;
    let today = chrono::Utc::now().date_naive();
    let day = |n: u64| (today + chrono::Days::new(n)).to_string();
    let record =
        |date: String| json!({"date": date, "alpha_deg": 10.0, "delta_deg": 20.0, "w_rpm": 30.0});
    let n0 = srv.record_count("SCD2").await;
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/satellites/SCD2/records",
            Some(&op),
            Some(json!([record(day(0)), record(day(2))])),
        )
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    let details = v["error"]["details"].as_array().unwrap();
    assert_eq!(details.len(), 1, "{v}");
    assert_eq!(
        (&details[0]["row"], &details[0]["field"]),
        (&json!(2), &json!("date")),
        "{v}"
    );
    assert_eq!(srv.record_count("SCD2").await, n0, "nothing written");
    let (s, v) = srv
        .send(
            M::PUT,
            &format!("/api/v1/satellites/SCD2/records/{}", day(2)),
            Some(&op),
            Some(record(day(2))),
        )
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["field"], "date", "{v}");
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/satellites/SCD2/records",
            Some(&op),
            Some(json!([record(day(1))])),
        )
        .await;
    assert_eq!(s, StatusCode::CREATED, "tomorrow's record: {v}");
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn records_query_put_delete_and_bad_input() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let op = srv.token("ops", Role::Operator).await;
    use reqwest::Method as M;
    let (s, v) = srv
        .get("/api/v1/satellites/SCD2/records?from=2002-02-05&to=2002-02-07")
        .await;
    assert_eq!(s, StatusCode::OK);
    let dates: Vec<&str> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["date"].as_str().unwrap())
        .collect();
    assert_eq!(dates, ["2002-02-05", "2002-02-06", "2002-02-07"]);
    for (q, status) in [
        ("from=2002-02-30", StatusCode::UNPROCESSABLE_ENTITY),
        (
            "from=2002-03-01&to=2002-02-01",
            StatusCode::UNPROCESSABLE_ENTITY,
        ),
        (
            "from=1900-01-01&to=2099-01-01",
            StatusCode::UNPROCESSABLE_ENTITY,
        ),
        ("colour=red", StatusCode::BAD_REQUEST),
    ] {
        let (s, v) = srv
            .get(&format!("/api/v1/satellites/SCD2/records?{q}"))
            .await;
        assert_eq!(s, status, "{q}: {v}");
        assert!(v["error"]["code"].is_string());
    }
    let (s, _) = srv.get("/api/v1/satellites/NOPE/records").await;
    assert_eq!(s, StatusCode::NOT_FOUND);

    let n0 = srv.record_count("SCD2").await;
    let (s, one) = srv.get("/api/v1/satellites/SCD2/records/2002-02-05").await;
    assert_eq!(s, StatusCode::OK);
    let mut edited = one.clone();
    edited["w_rpm"] = json!(34.0);
    edited["elements"] = json!({"a_m": 7_136_635.0, "e": 0.0017, "i_deg": 24.99, "raan_deg": 120.0, "argp_deg": 90.0, "mean_anomaly_deg": 10.0});
    let (s, v) = srv
        .send(
            M::PUT,
            "/api/v1/satellites/SCD2/records/2002-02-05",
            Some(&op),
            Some(edited.clone()),
        )
        .await;
    assert_eq!(s, StatusCode::OK, "{v}");
    assert_eq!(
        srv.get("/api/v1/satellites/SCD2/records/2002-02-05")
            .await
            .1,
        edited
    );
    let mut bad = edited.clone();
    bad["delta_deg"] = json!(91.0);
    let (s, v) = srv
        .send(
            M::PUT,
            "/api/v1/satellites/SCD2/records/2002-02-05",
            Some(&op),
            Some(bad),
        )
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(v["error"]["field"], "delta_deg", "{v}");
    let mut new_day = edited.clone();
    new_day["date"] = json!("2002-04-01");
    let (s, _) = srv
        .send(
            M::PUT,
            "/api/v1/satellites/SCD2/records/2002-04-01",
            Some(&op),
            Some(new_day),
        )
        .await;
    assert_eq!(s, StatusCode::CREATED);
    let (s, _) = srv
        .send(
            M::PUT,
            "/api/v1/satellites/SCD2/records/2002-04-02",
            Some(&op),
            Some(edited.clone()),
        )
        .await;
    assert_eq!(
        s,
        StatusCode::UNPROCESSABLE_ENTITY,
        "body date differs from path"
    );
    let (s, _) = srv
        .send(
            M::DELETE,
            "/api/v1/satellites/SCD2/records/2002-04-01",
            Some(&op),
            None,
        )
        .await;
    assert_eq!(s, StatusCode::NO_CONTENT);
    let (s, _) = srv
        .send(
            M::DELETE,
            "/api/v1/satellites/SCD2/records/2002-04-01",
            Some(&op),
            None,
        )
        .await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    let (s, _) = srv
        .send(
            M::DELETE,
            "/api/v1/satellites/SCD2/records/2002-02-06",
            None,
            None,
        )
        .await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);
    assert_eq!(srv.record_count("SCD2").await, n0);

    // JSON import: every bad row named, nothing written.
    let rows = json!([
        {"date": "2002-05-01", "alpha_deg": 10.0, "delta_deg": 20.0, "w_rpm": 30.0},
        {"date": "2002-05-02", "alpha_deg": 360.0, "delta_deg": 20.0, "w_rpm": 30.0},
        {"date": "2002-05-03", "alpha_deg": 10.0, "delta_deg": 20.0, "w_rpm": "fast"},
        {"date": "2002-05-04", "alpha_deg": 10.0, "delta_deg": 20.0, "w_rpm": 30.0, "colour": 1},
        {"date": "2002-05-05", "alpha_deg": 10.0, "delta_deg": 20.0, "w_rpm": 0.0},
    ]);
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/satellites/SCD2/records",
            Some(&op),
            Some(rows),
        )
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    let bad_rows: Vec<u64> = v["error"]["details"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["row"].as_u64().unwrap())
        .collect();
    assert_eq!(bad_rows, [2, 3, 4, 5], "{v}");
    assert_eq!(v["error"]["details"][1]["field"], "w_rpm");
    assert_eq!(srv.record_count("SCD2").await, n0);

    // Malformed syntax → 400; wrong media type → 415; over the limit → 413.
    let r = srv
        .client
        .post(srv.url("/api/v1/satellites/SCD2/records"))
        .bearer_auth(&op)
        .header("content-type", "application/json")
        .body("[{")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::BAD_REQUEST);
    let r = srv
        .client
        .post(srv.url("/api/v1/satellites/SCD2/records"))
        .bearer_auth(&op)
        .header("content-type", "application/xml")
        .body("<r/>")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::UNSUPPORTED_MEDIA_TYPE);
    assert_eq!(srv.record_count("SCD2").await, n0);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_body_over_the_limit_is_refused_whole() {
    // A small limit and a body of twice its size: the whole request fits in the loopback
    // socket buffers, so the client has finished writing when the 413 comes back (with a
    // body of megabytes the server may answer and close while the client still writes,
    // and the client sees a broken pipe instead of the answer).
    let (_dir, db) = temp_db();
    let mut settings = Settings::for_db(db.clone());
    settings.body_limit_bytes = 8192;
    let srv = start_with(settings).await;
    let op = srv.token("ops", Role::Operator).await;
    let n0 = srv.record_count("SCD2").await;
    let big = format!(
        "date,alpha_deg,delta_deg,w_rpm\n{}",
        "2002-06-01,1,1,1\n".repeat(1_000)
    );
    assert!(big.len() > 2 * 8192);
    let (s, v) = srv
        .post_csv("/api/v1/satellites/SCD2/records", &op, &big)
        .await;
    assert_eq!(s, StatusCode::PAYLOAD_TOO_LARGE, "{v}");
    assert_error(&v, "payload_too_large");
    assert_eq!(srv.record_count("SCD2").await, n0);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn csv_import_of_scd1_and_both_modes_match_the_engine() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let admin = srv.token("admin", Role::Admin).await;
    let op = srv.token("ops", Role::Operator).await;
    use reqwest::Method as M;
    // Replace the bundled SCD1 by one created over the API with records imported as CSV.
    let (_, scd1) = srv.get("/api/v1/satellites/SCD1").await;
    let (s, _) = srv
        .send(
            M::DELETE,
            "/api/v1/satellites/SCD1?cascade=true",
            Some(&admin),
            None,
        )
        .await;
    assert_eq!(s, StatusCode::NO_CONTENT);
    let (s, _) = srv
        .send(M::POST, "/api/v1/satellites", Some(&admin), Some(scd1))
        .await;
    assert_eq!(s, StatusCode::CREATED);
    assert_eq!(srv.record_count("SCD1").await, 0);
    let csv = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/scd1_records.csv"
    ))
    .unwrap();

    // A bad row first: 422 naming it, nothing written.
    let mut lines: Vec<String> = csv.lines().map(str::to_owned).collect();
    let header_at = lines.iter().position(|l| l.starts_with("date,")).unwrap();
    let bad_line = header_at + 5; // data row 5
    let mut cols: Vec<String> = lines[bad_line].split(',').map(str::to_owned).collect();
    cols[2] = "95.0".into(); // delta_deg out of [-90, 90]
    lines[bad_line] = cols.join(",");
    let (s, v) = srv
        .post_csv("/api/v1/satellites/SCD1/records", &op, &lines.join("\n"))
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["row"], 5, "{v}");
    assert_eq!(v["error"]["field"], "delta_deg", "{v}");
    assert_eq!(srv.record_count("SCD1").await, 0, "nothing written");

    let (s, v) = srv
        .post_csv("/api/v1/satellites/SCD1/records", &op, &csv)
        .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    assert_eq!(v["inserted"], 40);
    // The same file again: 409 and nothing changed; with replace: all replaced.
    let (s, v) = srv
        .post_csv("/api/v1/satellites/SCD1/records", &op, &csv)
        .await;
    assert_eq!(s, StatusCode::CONFLICT);
    assert_error(&v, "conflict");
    assert_eq!(v["error"]["row"], 1, "{v}");
    assert_eq!(v["error"]["details"].as_array().map(Vec::len), Some(40));
    // Stored dates among new ones: the 409 names each colliding row as the 422s number
    // them (data rows from 1; the header and comment lines do not count).
    let mixed = "date,alpha_deg,delta_deg,w_rpm\n\
                 # two new days and two stored ones\n\
                 1993-09-02,280.0,-80.0,35.0\n\
                 1993-07-25,280.0,-80.0,35.0\n\
                 1993-09-03,280.0,-80.0,35.0\n\
                 1993-07-27,280.0,-80.0,35.0\n";
    let (s, v) = srv
        .post_csv("/api/v1/satellites/SCD1/records", &op, mixed)
        .await;
    assert_eq!(s, StatusCode::CONFLICT, "{v}");
    assert_eq!(v["error"]["field"], "date", "{v}");
    assert_eq!(v["error"]["row"], 2, "{v}");
    let rows: Vec<(u64, &str)> = v["error"]["details"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| (d["row"].as_u64().unwrap(), d["message"].as_str().unwrap()))
        .collect();
    assert_eq!(
        rows,
        [
            (2, "1993-07-25 already stored"),
            (4, "1993-07-27 already stored")
        ],
        "{v}"
    );
    assert_eq!(srv.record_count("SCD1").await, 40, "nothing written");
    let (s, v) = srv
        .post_csv(
            "/api/v1/satellites/SCD1/records?on_conflict=replace",
            &op,
            &csv,
        )
        .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    assert_eq!(
        (
            v["inserted"].as_u64(),
            v["replaced"].as_u64(),
            v["record_count"].as_u64()
        ),
        (Some(0), Some(40), Some(40))
    );

    for (api_mode, mode) in [
        ("daily_update", Mode::DailyUpdate),
        ("no_update", Mode::NoUpdate),
    ] {
        let (s, v) = srv
            .get(&format!(
                "/api/v1/satellites/SCD1/predictions?mode={api_mode}"
            ))
            .await;
        assert_eq!(s, StatusCode::NOT_FOUND, "no run yet: {v}");
        let (s, headers, run) = srv
            .send_with_headers(
                M::POST,
                "/api/v1/satellites/SCD1/predictions",
                Some(&op),
                Some(json!({"mode": api_mode})),
            )
            .await;
        assert_eq!(s, StatusCode::CREATED, "{run}");
        // Location names the stored run
        assert_eq!(
            headers["location"].to_str().unwrap(),
            format!("/api/v1/runs/{}", run["id"])
        );
        let engine = predict_bundled(
            "SCD1",
            &PredictOptions::new(mode),
            &spinaxis::work::Work::new(),
        )
        .expect("engine");
        let engine_json = serde_json::to_value(&engine).unwrap();
        assert_rows_equal(&run["rows"], &engine_json["rows"]);
        assert_eq!(
            run["summary"]["record_rows"],
            engine_json["summary"]["record_rows"]
        );
        let d = run["summary"]["pointing_error_deg"]["mean"]
            .as_f64()
            .unwrap();
        let e = engine_json["summary"]["pointing_error_deg"]["mean"]
            .as_f64()
            .unwrap();
        assert!((d - e).abs() < SAME_COMPUTATION_TOL_DEG);
        // Read back: latest predictions (twice: the second from the cache), run by id, run list.
        for _ in 0..2 {
            let (s, latest) = srv
                .get(&format!(
                    "/api/v1/satellites/SCD1/predictions?mode={api_mode}"
                ))
                .await;
            assert_eq!(s, StatusCode::OK);
            assert_eq!(latest["id"], run["id"]);
            assert_rows_equal(&latest["rows"], &engine_json["rows"]);
        }
        // the CLI's and the evaluation report's spelling reads the same run, which the
        // API still names its own way
        let (s, latest) = srv
            .get(&format!(
                "/api/v1/satellites/SCD1/predictions?mode={}",
                mode.as_str()
            ))
            .await;
        assert_eq!(s, StatusCode::OK, "{latest}");
        assert_eq!(latest["id"], run["id"]);
        assert_eq!(latest["mode"], api_mode);
        let (s, listed) = srv
            .get(&format!(
                "/api/v1/satellites/SCD1/runs?mode={}",
                mode.as_str()
            ))
            .await;
        assert_eq!(s, StatusCode::OK, "{listed}");
        assert_eq!(listed[0]["id"], run["id"], "{listed}");
        let (s, by_id) = srv.get(&format!("/api/v1/runs/{}", run["id"])).await;
        assert_eq!(s, StatusCode::OK);
        assert_eq!(by_id, run);
    }
    let (s, runs) = srv.get("/api/v1/satellites/SCD1/runs").await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(runs.as_array().unwrap().len(), 2);
    assert_eq!(runs[0]["mode"], "no_update", "newest first");

    // Bad run requests.
    for (body, field) in [
        (json!({"mode": "sideways"}), "mode"),
        (json!({"mode": "daily_update", "model": "magic"}), "model"),
        (
            json!({"mode": "daily_update", "horizon_days": 9999}),
            "horizon_days",
        ),
        (
            json!({"mode": "daily_update", "from": "1993-09-01", "to": "1993-08-01"}),
            "to",
        ),
        (
            json!({"mode": "daily_update", "from": "2001-01-01"}),
            "from",
        ),
        (json!({"mode": "daily_update", "extra": 1}), "extra"),
    ] {
        let (s, v) = srv
            .send(
                M::POST,
                "/api/v1/satellites/SCD1/predictions",
                Some(&op),
                Some(body.clone()),
            )
            .await;
        assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{body}: {v}");
        assert_eq!(v["error"]["field"], field, "{body}: {v}");
    }
    let (s, _) = srv
        .send(
            M::POST,
            "/api/v1/satellites/SCD1/predictions",
            None,
            Some(json!({"mode": "no_update"})),
        )
        .await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);
    let (s, _) = srv.get("/api/v1/runs/999999").await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    let (s, v) = srv.get("/api/v1/runs/abc").await;
    assert_eq!(s, StatusCode::BAD_REQUEST);
    assert_eq!(v["error"]["field"], "id", "{v}");
    assert_eq!(
        srv.get("/api/v1/satellites/SCD1/runs")
            .await
            .1
            .as_array()
            .unwrap()
            .len(),
        2
    );
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn restart_on_the_same_database_keeps_everything() {
    let (dir, db) = temp_db();
    // A token made by the CLI (`spinaxis token create`) before the first start.
    let token = spinaxis::cli::token::run_async(spinaxis::cli::token::TokenArgs {
        action: spinaxis::cli::token::TokenAction::Create {
            name: "ops".into(),
            role: spinaxis::cli::token::RoleArg::Operator,
        },
        db: db.clone(),
    })
    .await
    .expect("token create");
    assert!(token.starts_with("spx_"));
    let srv = start(&db).await;
    use reqwest::Method as M;
    let (s, _) = srv
        .send(
            M::DELETE,
            "/api/v1/satellites/SCD2/records/2002-02-03",
            Some(&token),
            None,
        )
        .await;
    assert_eq!(s, StatusCode::NO_CONTENT);
    let (s, run) = srv
        .send(
            M::POST,
            "/api/v1/satellites/SCD2/predictions",
            Some(&token),
            Some(json!({"mode": "no_update"})),
        )
        .await;
    assert_eq!(s, StatusCode::CREATED, "{run}");
    let (_, sats) = srv.get("/api/v1/satellites").await;
    let (_, records) = srv.get("/api/v1/satellites/SCD2/records").await;
    srv.stop().await;

    let srv = start(&db).await;
    assert_eq!(srv.get("/api/v1/satellites").await.1, sats);
    assert_eq!(
        srv.get("/api/v1/satellites/SCD2/records").await.1,
        records,
        "bundled load did not run again"
    );
    assert_eq!(srv.get(&format!("/api/v1/runs/{}", run["id"])).await.1, run);
    let (s, latest) = srv
        .get("/api/v1/satellites/SCD2/predictions?mode=no_update")
        .await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(latest["rows"], run["rows"]);
    let (s, _) = srv
        .send(
            M::DELETE,
            "/api/v1/satellites/SCD2/records/2002-02-04",
            Some(&token),
            None,
        )
        .await;
    assert_eq!(s, StatusCode::NO_CONTENT, "the token survives a restart");
    srv.stop().await;

    // `spinaxis token revoke` takes effect on the next request.
    spinaxis::cli::token::run_async(spinaxis::cli::token::TokenArgs {
        action: spinaxis::cli::token::TokenAction::Revoke { name: "ops".into() },
        db: db.clone(),
    })
    .await
    .expect("token revoke");
    let srv = start(&db).await;
    let (s, _) = srv
        .send(
            M::DELETE,
            "/api/v1/satellites/SCD2/records/2002-02-05",
            Some(&token),
            None,
        )
        .await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);
    srv.stop().await;
    drop(dir);
}

fn csv_days(month: u32, first_day: u32, last_day: u32, alpha_deg: f64) -> String {
    let mut s = String::from("date,alpha_deg,delta_deg,w_rpm\n");
    for d in first_day..=last_day {
        s.push_str(&format!("2020-{month:02}-{d:02},{alpha_deg},10.0,30.0\n"));
    }
    s
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn concurrent_overlapping_imports_stay_consistent() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let admin = srv.token("admin", Role::Admin).await;
    let (_, mut sat) = srv.get("/api/v1/satellites/SCD1").await;
    use reqwest::Method as M;
    for round in 0..4 {
        let name = format!("CONC-{round}");
        sat["name"] = json!(name);
        sat["norad_id"] = json!(null);
        sat["international_designator"] = json!(null);
        let (s, _) = srv
            .send(
                M::POST,
                "/api/v1/satellites",
                Some(&admin),
                Some(sat.clone()),
            )
            .await;
        assert_eq!(s, StatusCode::CREATED);
        let path = format!("/api/v1/satellites/{name}/records?on_conflict=replace");
        let a = csv_days(1, 1, 20, 100.0);
        let b = csv_days(1, 10, 30, 200.0);
        let (ra, rb) = tokio::join!(
            srv.post_csv(&path, &admin, &a),
            srv.post_csv(&path, &admin, &b)
        );
        assert_eq!(
            (ra.0, rb.0),
            (StatusCode::CREATED, StatusCode::CREATED),
            "{ra:?} {rb:?}"
        );
        let (_, recs) = srv.get(&format!("/api/v1/satellites/{name}/records")).await;
        let recs = recs.as_array().unwrap();
        assert_eq!(recs.len(), 30);
        let alpha = |day: usize| recs[day - 1]["alpha_deg"].as_f64().unwrap();
        assert!((1..10).all(|d| alpha(d) == 100.0));
        assert!((21..=30).all(|d| alpha(d) == 200.0));
        // The overlap comes wholly from whichever import committed last.
        let overlap: Vec<f64> = (10..=20).map(alpha).collect();
        assert!(overlap.iter().all(|&x| x == overlap[0]), "{overlap:?}");

        // Without replace: exactly one wins, the other is 409 and writes nothing.
        let path = format!("/api/v1/satellites/{name}/records");
        let c = csv_days(2, 1, 10, 300.0);
        let d = csv_days(2, 5, 15, 350.0);
        let (rc, rd) = tokio::join!(
            srv.post_csv(&path, &admin, &c),
            srv.post_csv(&path, &admin, &d)
        );
        let mut statuses = [rc.0, rd.0];
        statuses.sort();
        assert_eq!(
            statuses,
            [StatusCode::CREATED, StatusCode::CONFLICT],
            "{rc:?} {rd:?}"
        );
        let (_, recs) = srv.get(&format!("/api/v1/satellites/{name}/records")).await;
        let recs = recs.as_array().unwrap();
        let (winner_len, winner_alpha) = if rc.0 == StatusCode::CREATED {
            (10, 300.0)
        } else {
            (11, 350.0)
        };
        assert_eq!(recs.len(), 30 + winner_len);
        assert!(
            recs[30..]
                .iter()
                .all(|r| r["alpha_deg"].as_f64() == Some(winner_alpha))
        );
    }
    srv.stop().await;
}

/// The shutdown grace of the server whose in-flight simulation a shutdown lets finish.
const IN_FLIGHT_GRACE: std::time::Duration = std::time::Duration::from_secs(300);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn simulations_run_bounded_and_off_the_async_threads() {
    let (_dir, db) = temp_db();
    let mut settings = Settings::for_db(db.clone());
    settings.max_simulation_s = 50_000.0;
    // The requests wait for their simulations (the 202 path: tests/jobs/server.rs).
    settings.sync_wait_ms = 600_000;
    // A shutdown grace longer than the long simulation below takes on a loaded machine
    // (the service's, 8 s, closes a request still running then).
    let srv = start_with_limits(
        settings,
        None,
        spinaxis::api::ConnectionLimits {
            shutdown_grace: IN_FLIGHT_GRACE,
            ..Default::default()
        },
    )
    .await;
    let op = srv.token("ops", Role::Operator).await;
    use reqwest::Method as M;
    let body =
        json!({"duration_s": 600.0, "output_step_s": 300.0, "torque": "both", "rtol": 1e-10});
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/satellites/SCD1/simulations",
            Some(&op),
            Some(body.clone()),
        )
        .await;
    assert_eq!(s, StatusCode::OK, "{v}");
    let rows = v["rows"].as_array().expect("rows");
    let t: Vec<f64> = rows.iter().map(|r| r["t_s"].as_f64().unwrap()).collect();
    assert_eq!(t, [0.0, 300.0, 600.0]);
    let last = rows.last().unwrap();
    // Seed 000: the eddy-current torque slows the spin; the torque-free run keeps it.
    let w_free = last["free"]["w_rad_s"].as_f64().unwrap();
    let w_eddy = last["eddy"]["w_rad_s"].as_f64().unwrap();
    let w0 = rows[0]["free"]["w_rad_s"].as_f64().unwrap();
    assert!(w_eddy < w_free, "eddy {w_eddy} free {w_free}");
    assert!(
        (w_free - w0).abs() < FREE_SPIN_CONSERVATION_REL * w0,
        "torque-free |ω| conserved"
    );
    assert!(last["diff"]["w_rad_s"].as_f64().unwrap() < 0.0);

    // Bounds and bad input.
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/satellites/SCD1/simulations",
            Some(&op),
            Some(json!({"duration_s": 90_000.0})),
        )
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    assert_error(&v, "simulation_too_long");
    assert_eq!(v["error"]["field"], "duration_s");
    for (b, field) in [
        (json!({"output_step_s": 0.0}), "output_step_s"),
        (json!({"rtol": 1.0}), "rtol"),
        (json!({"spin_rate_rpm": -3.0}), "spin_rate_rpm"),
        (json!({"torque": "magnetic"}), "torque"),
        (json!({"durationS": 10}), "durationS"),
    ] {
        let (s, v) = srv
            .send(
                M::POST,
                "/api/v1/satellites/SCD1/simulations",
                Some(&op),
                Some(b.clone()),
            )
            .await;
        assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{b}: {v}");
        assert_eq!(v["error"]["field"], field, "{b}: {v}");
    }
    let (s, _) = srv
        .send(
            M::POST,
            "/api/v1/satellites/SCD1/simulations",
            None,
            Some(body.clone()),
        )
        .await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);
    let (s, _) = srv
        .send(
            M::POST,
            "/api/v1/satellites/NOPE/simulations",
            Some(&op),
            Some(body.clone()),
        )
        .await;
    assert_eq!(s, StatusCode::NOT_FOUND);

    // A long simulation does not block reads: /health answers while it runs, and a
    // graceful shutdown lets it finish.
    let long =
        json!({"duration_s": 40_000.0, "output_step_s": 4000.0, "torque": "both", "rtol": 1e-12});
    let client = srv.client.clone();
    let url = srv.url("/api/v1/satellites/SCD1/simulations");
    let op2 = op.clone();
    let sim = tokio::spawn(async move {
        client
            .post(url)
            .bearer_auth(op2)
            .json(&long)
            .send()
            .await
            .map(|r| r.status())
    });
    tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    let started = std::time::Instant::now();
    for _ in 0..5 {
        assert_eq!(srv.get("/health").await.0, StatusCode::OK);
    }
    let health_s = started.elapsed().as_secs_f64();
    let sim_was_running = !sim.is_finished();
    assert!(
        health_s < 2.0,
        "health took {health_s} s during a simulation"
    );
    srv.stop().await; // graceful: waits for the in-flight simulation, within the grace
    assert_eq!(
        sim.await.unwrap().unwrap(),
        StatusCode::OK,
        "in-flight request finished (was running: {sim_was_running})"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn space_weather_and_no_internal_detail_leaks() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let op = srv.token("ops", Role::Operator).await;
    use reqwest::Method as M;
    let (s, v) = srv
        .get("/api/v1/space-weather?from=1993-08-01&to=1993-08-02")
        .await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(
        v,
        json!([
            {"date": "1993-08-01", "f107_sfu": 110.0, "f107_81d_sfu": 110.0, "kp": 3.0},
            {"date": "1993-08-02", "f107_sfu": 110.0, "f107_81d_sfu": 110.0, "kp": 3.0},
        ]),
        "bundled spans stored one row per day"
    );
    let days = json!([
        {"date": "1993-08-01", "f107_sfu": 120.5, "f107_81d_sfu": 111.0, "kp": 2.7},
        {"date": "1993-08-02", "f107_sfu": -1.0, "f107_81d_sfu": 111.0, "kp": 2.7},
        {"date": "1993-08-03", "f107_sfu": 120.0, "f107_81d_sfu": 111.0, "kp": 12.0},
    ]);
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/space-weather",
            Some(&op),
            Some(days.clone()),
        )
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    let rows: Vec<u64> = v["error"]["details"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["row"].as_u64().unwrap())
        .collect();
    assert_eq!(rows, [2, 3], "{v}");
    assert_eq!(
        srv.get("/api/v1/space-weather?from=1993-08-01&to=1993-08-01")
            .await
            .1[0]["f107_sfu"],
        110.0
    );
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/space-weather",
            Some(&op),
            Some(json!([days[0]])),
        )
        .await;
    assert_eq!(s, StatusCode::OK, "{v}");
    assert_eq!(v["written"], 1);
    assert_eq!(
        srv.get("/api/v1/space-weather?from=1993-08-01&to=1993-08-01")
            .await
            .1[0]["f107_sfu"],
        120.5
    );
    let (s, _) = srv
        .send(
            M::POST,
            "/api/v1/space-weather",
            None,
            Some(json!([days[0]])),
        )
        .await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);

    // A database failure behind the server's back is a generic 500: no SQL, no sqlx text.
    let (s, run) = srv
        .send(
            M::POST,
            "/api/v1/satellites/SCD1/predictions",
            Some(&op),
            Some(json!({"mode": "daily_update"})),
        )
        .await;
    assert_eq!(s, StatusCode::CREATED);
    let opts = sqlx::sqlite::SqliteConnectOptions::new().filename(&db);
    let mut conn = <sqlx::SqliteConnection as sqlx::Connection>::connect_with(&opts)
        .await
        .unwrap();
    sqlx::query("DROP TABLE prediction_rows")
        .execute(&mut conn)
        .await
        .unwrap();
    let r = srv
        .client
        .get(srv.url(&format!("/api/v1/runs/{}", run["id"])))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::INTERNAL_SERVER_ERROR);
    let text = r.text().await.unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_error(&v, "internal");
    assert_eq!(v["error"]["message"], "internal server error");
    for leak in ["prediction_rows", "sqlite", "SELECT", "no such table"] {
        assert!(
            !text.to_lowercase().contains(&leak.to_lowercase()),
            "{leak} leaked: {text}"
        );
    }
    assert_eq!(srv.get("/health").await.0, StatusCode::OK);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn simulation_of_a_stored_satellite_uses_its_parameters_and_latest_record() {
    let (_dir, db) = temp_db();
    let srv = start_with(Settings::for_db(db.clone())).await;
    let admin = srv.token("adm", Role::Admin).await;
    use reqwest::Method as M;
    let (s, scd1) = srv.get("/api/v1/satellites/SCD1").await;
    assert_eq!(s, StatusCode::OK);
    let mut sat = scd1.clone();
    sat["name"] = json!("TEST-1");
    sat["norad_id"] = json!(null);
    sat["international_designator"] = json!(null);
    sat["eddy_coefficient_m4_ohm"] = json!(100.0);
    let (s, v) = srv
        .send(M::POST, "/api/v1/satellites", Some(&admin), Some(sat))
        .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    let url = "/api/v1/satellites/TEST-1/simulations";
    let body = json!({"duration_s": 300.0, "output_step_s": 300.0, "torque": "both"});

    // No seed 000 preset and no stored record: the request must give the attitude.
    let (s, v) = srv
        .send(M::POST, url, Some(&admin), Some(body.clone()))
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["field"], "alpha_deg", "{v}");

    // With a record, the simulation starts from its axis and rate, with the stored
    // satellite's eddy coefficient.
    let rec = json!([{"date": "1993-08-01", "alpha_deg": 250.0, "delta_deg": 70.0, "w_rpm": 60.0}]);
    let (s, v) = srv
        .send(
            M::POST,
            "/api/v1/satellites/TEST-1/records",
            Some(&admin),
            Some(rec),
        )
        .await;
    assert!(s.is_success(), "{s}: {v}");
    let (s, v) = srv
        .send(M::POST, url, Some(&admin), Some(body.clone()))
        .await;
    assert_eq!(s, StatusCode::OK, "{v}");
    let inputs = &v["inputs"];
    assert_eq!(inputs["satellite"], "TEST-1");
    assert!(
        (inputs["alpha_deg"].as_f64().unwrap() - 250.0).abs() < 1e-9,
        "{inputs}"
    );
    assert!(
        (inputs["delta_deg"].as_f64().unwrap() - 70.0).abs() < 1e-9,
        "{inputs}"
    );
    let w_rad_s = 60.0 * std::f64::consts::TAU / 60.0;
    assert!(
        (inputs["spin_rate_rad_s"].as_f64().unwrap() - w_rad_s).abs() < 1e-12,
        "{inputs}"
    );
    assert_eq!(inputs["eddy_coefficient_m4_ohm"], 100.0);
    // ... at the record's epoch (00:00 UTC of its date), not the reference epoch: the
    // axis belongs to that date's field, orbit and Sun.
    assert_eq!(inputs["epoch_utc"], "1993-08-01T00:00:00.000", "{inputs}");
    // A preset named for a satellite without it is refused, naming the field.
    let mut named = body.clone();
    named["initial"] = json!("table01");
    let (s, v) = srv.send(M::POST, url, Some(&admin), Some(named)).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["field"], "initial", "{v}");

    // An explicit attitude in the request wins.
    let explicit = json!({"duration_s": 300.0, "output_step_s": 300.0, "torque": "none",
        "alpha_deg": 10.0, "delta_deg": 20.0, "spin_rate_rpm": 30.0});
    let (s, v) = srv.send(M::POST, url, Some(&admin), Some(explicit)).await;
    assert_eq!(s, StatusCode::OK, "{v}");
    assert!((v["inputs"]["alpha_deg"].as_f64().unwrap() - 10.0).abs() < SAME_COMPUTATION_TOL_DEG);
    srv.stop().await;
}

#[tokio::test]
async fn a_filter_run_carries_its_uncertainty_and_estimates_and_the_openapi_document_says_so() {
    let (_dir, db) = temp_db();
    let mut settings = Settings::for_db(db.clone());
    // The request waits for its run however loaded the machine (the 202 path:
    // tests/jobs/server.rs).
    settings.sync_wait_ms = 600_000;
    let srv = start_with(settings).await;
    let op = srv.token("ops", Role::Operator).await;
    // A short SCD2 span: a small history for the filter's hyperparameter selection.
    let body = json!({"mode": "daily_update", "model": "filter", "from": "2002-02-01",
                      "to": "2002-02-04", "horizon_days": 2});
    let (s, v) = srv
        .send(
            reqwest::Method::POST,
            "/api/v1/satellites/SCD2/predictions",
            Some(&op),
            Some(body),
        )
        .await;
    assert!(s.is_success(), "{s} {v}");
    let rows = v["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 3 + 2);
    for r in rows {
        for f in [
            "axis_cone_90_deg",
            "w_sigma_rpm",
            "sun_aspect_sigma_deg",
            "axis_cov_east_rad2",
            "axis_cov_north_rad2",
        ] {
            assert!(r[f].as_f64().is_some_and(|x| x > 0.0), "{f}: {r}");
        }
        let p = r["sun_aspect_out_of_band_probability"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&p), "{r}");
    }
    // Each day's prediction lists the parameters it started from, as `combined`'s fits
    // do: m_z, P, κ and the unmodelled torques, each with its standard error, estimated
    // from the records strictly before the day.
    let fits = v["metadata"]["parameter_estimates"]
        .as_array()
        .expect("parameter_estimates");
    // One prediction per record day, and the forecast from the last record.
    let (recorded, forecast): (Vec<&Value>, Vec<&Value>) =
        rows.iter().partition(|r| r["rec_alpha_deg"].is_number());
    let first_days: Vec<&str> = recorded
        .iter()
        .chain(forecast.first())
        .map(|r| r["date"].as_str().unwrap())
        .collect();
    assert_eq!(first_days.len(), 4, "{rows:?}");
    assert_eq!(fits.len(), first_days.len(), "{fits:?}");
    for (fit, date) in fits.iter().zip(&first_days) {
        assert_eq!(fit["cutoff"], *date, "{fit}");
        let names: Vec<&str> = fit["estimates"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["name"].as_str().unwrap())
            .collect();
        for n in ["dipole_z_a_m2", "eddy_m4_ohm", "solar_radiation_n_m"] {
            assert!(names.contains(&n), "{n} missing: {fit}");
        }
        for e in fit["estimates"].as_array().unwrap() {
            assert!(e["value"].as_f64().is_some_and(f64::is_finite), "{e}");
            assert!(e["standard_error"].as_f64().is_some_and(|s| s > 0.0), "{e}");
        }
        assert_eq!(
            fit["dipole_z_a_m2"], fit["estimates"][0]["value"],
            "the m_z used is the estimate: {fit}"
        );
    }
    // Stored as computed: the run read back has the same rows.
    let (_, latest) = srv
        .get("/api/v1/satellites/SCD2/predictions?mode=daily_update")
        .await;
    assert_eq!(latest["rows"], v["rows"]);
    // The document: nullable numbers with their units.
    let (_, doc) = srv.get("/api/v1/openapi.json").await;
    let props = &doc["components"]["schemas"]["PredictionRow"]["properties"];
    for (f, unit) in [
        ("axis_cone_90_deg", "(deg)"),
        ("w_sigma_rpm", "(rpm)"),
        ("sun_aspect_sigma_deg", "(deg)"),
        ("sun_aspect_out_of_band_probability", "(0–1)"),
        ("axis_cov_east_rad2", "rad²"),
        ("axis_cov_east_north_rad2", "rad²"),
        ("axis_cov_north_rad2", "rad²"),
    ] {
        let p = &props[f];
        assert!(
            p.to_string().contains("null"),
            "{f} is not nullable in the document: {p}"
        );
        assert!(
            p["description"].as_str().is_some_and(|d| d.contains(unit)),
            "{f}: {p}"
        );
    }
}

/// Long work refused on its inputs — a simulation's configuration (an epoch outside the
/// IGRF table of 1900–2030), a prediction run in an evaluation mode or over a range
/// without records — is a 422 naming the field at once, before it becomes a job: with no
/// sync wait at all it is never answered 202 with a job that fails once it gets a slot.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn long_work_refused_on_its_inputs_never_becomes_a_job() {
    let (_dir, db) = temp_db();
    let mut settings = Settings::for_db(db.clone());
    settings.sync_wait_ms = 0;
    let srv = start_with(settings).await;
    let op = srv.token("ops", Role::Operator).await;
    let (s, v) = srv
        .send(
            reqwest::Method::POST,
            "/api/v1/satellites/SCD1/simulations",
            Some(&op),
            Some(json!({"duration_s": 100.0, "output_step_s": 10.0,
                        "epoch": "2100-12-31T00:00:00Z"})),
        )
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["field"], "epoch", "{v}");
    // a valid one is still a job (202 with no sync wait)
    let (s, v) = srv
        .send(
            reqwest::Method::POST,
            "/api/v1/satellites/SCD1/simulations",
            Some(&op),
            Some(json!({"duration_s": 100.0, "output_step_s": 10.0})),
        )
        .await;
    assert_eq!(s, StatusCode::ACCEPTED, "{v}");
    // a prediction run: an evaluation mode, a range without records
    for (body, field) in [
        (json!({"mode": "forecast", "model": "combined"}), "mode"),
        (
            json!({"mode": "daily_update", "model": "combined",
                   "from": "2001-01-01", "to": "2001-01-03"}),
            "from",
        ),
    ] {
        let (s, v) = srv
            .send(
                reqwest::Method::POST,
                "/api/v1/satellites/SCD2/predictions",
                Some(&op),
                Some(body.clone()),
            )
            .await;
        assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{body}: {v}");
        assert_eq!(v["error"]["field"], field, "{body}: {v}");
    }
    srv.stop().await;
}

/// `/health` looks at the file, not only at a connection: a database file deleted under
/// the running server (writes would go to an unlinked file, lost at restart) or
/// overwritten in place is 503 `file_changed`, with a reason.
#[tokio::test]
async fn health_is_503_when_the_database_file_is_deleted_or_overwritten() {
    let (dir, db) = temp_db();
    let srv = start(&db).await;
    assert_eq!(srv.get("/health").await.0, StatusCode::OK);

    let kept = dir.path().join("kept.db");
    std::fs::rename(&db, &kept).expect("move the database away");
    let (s, v) = srv.get("/health").await;
    assert_eq!(s, StatusCode::SERVICE_UNAVAILABLE, "{v}");
    assert_eq!(v["status"], "degraded", "{v}");
    assert_eq!(v["database"], "file_changed", "{v}");
    assert!(
        v["reason"].as_str().is_some_and(|r| r.contains("deleted")),
        "{v}"
    );

    // Another file at the path (a copy: another inode) is not the database the server
    // writes to either.
    std::fs::copy(&kept, &db).expect("copy back");
    let (s, v) = srv.get("/health").await;
    assert_eq!(s, StatusCode::SERVICE_UNAVAILABLE, "{v}");
    assert_eq!(v["database"], "file_changed", "{v}");

    // The very file back in place is healthy again; overwritten in place it is not.
    std::fs::rename(&kept, &db).expect("move the database back");
    assert_eq!(srv.get("/health").await.0, StatusCode::OK);
    {
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .open(&db)
            .expect("open the database file");
        f.write_all(&[0x5a; 4096]).expect("overwrite");
    }
    let (s, v) = srv.get("/health").await;
    assert_eq!(s, StatusCode::SERVICE_UNAVAILABLE, "{v}");
    assert_eq!(v["database"], "file_changed", "{v}");
    srv.stop().await;
}

/// The latest predictions are those computed from the satellite's latest record: a run
/// with a long horizon from an older record does not stand over a later 7-day run from
/// newer records, however far it reaches; among runs from the same latest record, the
/// one reaching furthest (then the last stored) is the latest.
#[tokio::test]
async fn the_latest_predictions_are_those_from_the_latest_record() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let op = srv.token("ops", Role::Operator).await;
    let run = |body: Value| {
        let (srv, op) = (&srv, &op);
        async move {
            let (s, v) = srv
                .send(
                    reqwest::Method::POST,
                    "/api/v1/satellites/SCD1/predictions",
                    Some(op),
                    Some(body),
                )
                .await;
            assert_eq!(s, StatusCode::CREATED, "{v}");
            v["id"].as_i64().unwrap()
        }
    };
    let latest = || async {
        let (s, v) = srv
            .get("/api/v1/satellites/SCD1/predictions?mode=daily_update")
            .await;
        assert_eq!(s, StatusCode::OK, "{v}");
        v["id"].as_i64().unwrap()
    };
    let persistence = |from: &str, to: &str, horizon_days: u32| {
        json!({"mode": "daily_update", "model": "persistence", "from": from, "to": to,
               "horizon_days": horizon_days})
    };
    // 30 days ahead from the record of 25 Aug (to 24 Sep)
    let long = run(persistence("1993-08-20", "1993-08-25", 30)).await;
    assert_eq!(latest().await, long);
    // then 7 days ahead from the record of 31 Aug (to 7 Sep): the latest
    let newer = run(persistence("1993-08-26", "1993-08-31", 7)).await;
    assert_eq!(latest().await, newer);
    // an analysis run over an old span stored after it is not
    run(persistence("1993-07-25", "1993-08-01", 7)).await;
    assert_eq!(latest().await, newer);
    // from the same latest record, the run reaching further is
    let further = run(persistence("1993-08-30", "1993-08-31", 14)).await;
    assert_eq!(latest().await, further);
    srv.stop().await;
}
