//! Element-set uploads (TLE, CCSDS OMM) over HTTP: every refusal is a 422 naming the
//! line or keyword and writes nothing; a run uses the nearest set for the days whose
//! records carry no elements and says which.

use reqwest::{Method, StatusCode};
use serde_json::{Value, json};
use spinaxis::store::Role;

use crate::support::server::{TestServer, start, temp_db};

/// A TLE line with its checksum (modulo 10 of the digits, '-' counting 1) appended.
fn with_checksum(line68: &str) -> String {
    assert_eq!(line68.len(), 68, "{line68}");
    let sum: u32 = line68
        .bytes()
        .map(|c| match c {
            b'0'..=b'9' => u32::from(c - b'0'),
            b'-' => 1,
            _ => 0,
        })
        .sum();
    format!("{line68}{}", sum % 10)
}

/// An SCD1-like element set (NORAD 22490) at day `doy` of 1993, 00:00 UTC.
fn scd1_tle(doy: u32) -> String {
    format!(
        "SCD 1\n{}\n{}\n",
        with_checksum(&format!(
            "1 22490U 93009B   93{doy:03}.00000000  .00000000  00000-0  10000-4 0  999"
        )),
        with_checksum("2 22490  24.9700 100.0000 0045000 300.0000  60.0000 14.39000000 1234")
    )
}

async fn post(
    srv: &TestServer,
    token: &str,
    content_type: &str,
    body: &str,
) -> (StatusCode, Value) {
    let r = srv
        .client
        .post(srv.url("/api/v1/satellites/SCD1/elements"))
        .bearer_auth(token)
        .header("content-type", content_type)
        .body(body.to_owned())
        .send()
        .await
        .expect("POST elements");
    let status = r.status();
    (status, r.json().await.unwrap_or(Value::Null))
}

async fn stored(srv: &TestServer) -> usize {
    let (s, v) = srv.get("/api/v1/satellites/SCD1/elements").await;
    assert_eq!(s, StatusCode::OK, "{v}");
    v.as_array().expect("array").len()
}

const OMM_XML: &str = r#"<?xml version="1.0"?>
<omm id="CCSDS_OMM_VERS" version="2.0"><body><segment><metadata><OBJECT_NAME>SCD 1</OBJECT_NAME><OBJECT_ID>1993-009B</OBJECT_ID><MEAN_ELEMENT_THEORY>SGP4</MEAN_ELEMENT_THEORY></metadata>
<data><meanElements><EPOCH>1993-08-20T00:00:00</EPOCH><MEAN_MOTION>14.39</MEAN_MOTION><ECCENTRICITY>0.0045</ECCENTRICITY><INCLINATION>24.97</INCLINATION><RA_OF_ASC_NODE>100</RA_OF_ASC_NODE><ARG_OF_PERICENTER>300</ARG_OF_PERICENTER><MEAN_ANOMALY>60</MEAN_ANOMALY></meanElements>
<tleParameters><NORAD_CAT_ID>22490</NORAD_CAT_ID>BSTAR_SLOT</tleParameters></data></segment></body></omm>"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_element_sets_are_refused_naming_the_line_or_field_and_nothing_is_written() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let op = srv.token("ops", Role::Operator).await;
    let good = scd1_tle(220);

    // No token → 401; an unknown content type → 415.
    let r = srv
        .client
        .post(srv.url("/api/v1/satellites/SCD1/elements"))
        .header("content-type", "text/plain")
        .body(good.clone())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::UNAUTHORIZED);
    let (s, _) = post(&srv, &op, "text/csv", &good).await;
    assert_eq!(s, StatusCode::UNSUPPORTED_MEDIA_TYPE);

    // A good set followed by one with a wrong checksum on its line 2 (line 6 of the
    // upload): 422 naming line 6, and the good one is not stored either.
    let mut bad_sum = scd1_tle(230);
    let last = bad_sum.trim_end().len() - 1;
    let wrong = if &bad_sum[last..=last] == "0" {
        "1"
    } else {
        "0"
    };
    bad_sum.replace_range(last..=last, wrong);
    let (s, v) = post(&srv, &op, "text/plain", &format!("{good}{bad_sum}")).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["row"], 6, "{v}");
    assert_eq!(v["error"]["field"], "checksum", "{v}");
    assert_eq!(stored(&srv).await, 0);

    // Day of year 367 of 1993 (checksum right): the epoch is refused on line 2.
    let (s, v) = post(&srv, &op, "text/plain", &scd1_tle(367)).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(
        (v["error"]["row"].clone(), v["error"]["field"].clone()),
        (json!(2), json!("epoch")),
        "{v}"
    );

    // OMM XML without BSTAR, and OMM JSON with a malformed epoch: 422 naming the keyword.
    let (s, v) = post(
        &srv,
        &op,
        "application/xml",
        &OMM_XML.replace("BSTAR_SLOT", ""),
    )
    .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["field"], "BSTAR", "{v}");
    let omm_json = json!([{"OBJECT_NAME": "SCD 1", "EPOCH": "1993-08-20 00:00", "MEAN_MOTION": 14.39,
        "ECCENTRICITY": 0.0045, "INCLINATION": 24.97, "RA_OF_ASC_NODE": 100, "ARG_OF_PERICENTER": 300,
        "MEAN_ANOMALY": 60, "NORAD_CAT_ID": 22490, "BSTAR": 1e-5}]);
    let (s, v) = post(&srv, &op, "application/json", &omm_json.to_string()).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["field"], "EPOCH", "{v}");
    let (s, v) = post(
        &srv,
        &op,
        "text/x-ccsds-omm-kvn",
        "CCSDS_OMM_VERS = 2.0\nEPOCH = 1993-08-20T00:00:00\n",
    )
    .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["field"], "MEAN_MOTION", "{v}");
    assert_eq!(stored(&srv).await, 0);

    // SCD1 (NORAD 22490) with a set of SCD2 (25504) second in the upload: another
    // object's orbit is refused naming the set and the field, and nothing is written.
    let other_object = scd1_tle(240)
        .replace("1 22490U 93009B ", "1 25504U 98060A ")
        .replace("2 22490 ", "2 25504 ");
    let other_object: String = other_object
        .lines()
        .map(|l| {
            if l.starts_with("1 ") || l.starts_with("2 ") {
                with_checksum(&l[..68])
            } else {
                l.to_owned()
            }
        })
        .map(|l| l + "\n")
        .collect();
    let (s, v) = post(&srv, &op, "text/plain", &format!("{good}{other_object}")).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(
        (v["error"]["row"].clone(), v["error"]["field"].clone()),
        (json!(2), json!("norad_id")),
        "{v}"
    );
    assert!(
        v["error"]["message"]
            .as_str()
            .unwrap()
            .contains("element set 2 is of NORAD id 25504, not the satellite's 22490"),
        "{v}"
    );
    assert_eq!(stored(&srv).await, 0);

    // SCD1's NORAD id but another international designator (1993-010A in TLE columns
    // 10–17, then as an OMM's OBJECT_ID): the set contradicts the satellite's 1993-009B,
    // refused naming the set and the field, nothing written.
    let other_designator: String = scd1_tle(240)
        .replace("1 22490U 93009B ", "1 22490U 93010A ")
        .lines()
        .map(|l| {
            if l.starts_with("1 ") {
                with_checksum(&l[..68])
            } else {
                l.to_owned()
            }
        })
        .map(|l| l + "\n")
        .collect();
    let (s, v) = post(
        &srv,
        &op,
        "text/plain",
        &format!("{good}{other_designator}"),
    )
    .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(
        (v["error"]["row"].clone(), v["error"]["field"].clone()),
        (json!(2), json!("international_designator")),
        "{v}"
    );
    assert!(
        v["error"]["message"].as_str().unwrap().contains(
            "element set 2 is of international designator 1993-010A, not the satellite's 1993-009B"
        ),
        "{v}"
    );
    let xml = OMM_XML
        .replace("BSTAR_SLOT", "<BSTAR>1.0E-5</BSTAR>")
        .replace("1993-009B", "1993-010A");
    let (s, v) = post(&srv, &op, "application/xml", &xml).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["field"], "international_designator", "{v}");
    assert_eq!(stored(&srv).await, 0);

    // The good ones: TLE (two sets) and the OMM XML with BSTAR.
    let (s, v) = post(&srv, &op, "text/plain", &format!("{good}{}", scd1_tle(235))).await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    assert_eq!(
        (v["inserted"].clone(), v["element_set_count"].clone()),
        (json!(2), json!(2)),
        "{v}"
    );
    // An archive that repeats a set as it is: taken once, and the answer says so.
    let (s, v) = post(&srv, &op, "text/plain", &format!("{good}{good}")).await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    assert_eq!(
        (
            v["inserted"].clone(),
            v["replaced"].clone(),
            v["repeated"].clone(),
            v["element_set_count"].clone()
        ),
        (json!(0), json!(1), json!(1), json!(2)),
        "{v}"
    );
    let xml = OMM_XML.replace("BSTAR_SLOT", "<BSTAR>1.0E-5</BSTAR>");
    let (s, v) = post(&srv, &op, "application/xml", &xml).await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    assert_eq!(v["element_set_count"], 3, "{v}");
    let (_, list) = srv.get("/api/v1/satellites/SCD1/elements").await;
    assert_eq!(list[0]["epoch"], "1993-08-08T00:00:00.000000", "{list}");
    assert_eq!(list[1]["format"], "omm-xml", "{list}");
    assert_eq!(list[0]["source"], "api:ops", "{list}");
    // Both encodings carry SCD1's designator: the TLE's "93009B", the OMM's OBJECT_ID.
    for set in list.as_array().unwrap() {
        assert_eq!(set["international_designator"], "1993-009B", "{set}");
    }

    // A run: the bundled SCD1 records carry no elements, so every day takes the nearest
    // set, and the metadata says which.
    let (s, run) = srv
        .send(
            Method::POST,
            "/api/v1/satellites/SCD1/predictions",
            Some(&op),
            Some(json!({"mode": "daily_update", "model": "seed001"})),
        )
        .await;
    assert_eq!(s, StatusCode::CREATED, "{run}");
    let meta = &run["metadata"];
    let uses = meta["element_sets"].as_array().expect("element_sets");
    assert!(!uses.is_empty(), "{meta}");
    let day = |d: &str| {
        uses.iter()
            .find(|u| u["date"] == d)
            .cloned()
            .unwrap_or(Value::Null)
    };
    assert_eq!(
        day("1993-08-10")["epoch"],
        "1993-08-08T00:00:00.000000",
        "{meta}"
    );
    assert_eq!(
        day("1993-08-19")["epoch"],
        "1993-08-20T00:00:00.000000",
        "{meta}"
    );
    assert_eq!(day("1993-08-19")["format"], "omm-xml", "{meta}");
    assert_eq!(
        day("1993-08-31")["epoch"],
        "1993-08-23T00:00:00.000000",
        "{meta}"
    );
    assert_eq!(meta["records_with_derived_elements"], 0, "{meta}");
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_satellite_keeps_its_identity_while_element_sets_of_it_are_stored_and_a_set_is_deleted_by_its_epoch()
 {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let op = srv.token("ops", Role::Operator).await;
    let admin = srv.token("chief", Role::Admin).await;
    // Two SCD1 sets (NORAD 22490, 1993-009B), days 220 and 235 of 1993.
    let (s, v) = post(
        &srv,
        &op,
        "text/plain",
        &format!("{}{}", scd1_tle(220), scd1_tle(235)),
    )
    .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    let (_, scd1) = srv.get("/api/v1/satellites/SCD1").await;
    let put = |body: Value| {
        srv.send(
            Method::PUT,
            "/api/v1/satellites/SCD1",
            Some(&admin),
            Some(body),
        )
    };

    // Another NORAD id, then another designator: the stored sets are not of that object,
    // so the runs would take another object's orbit: 409 naming the field and the sets.
    let mut other_id = scd1.clone();
    other_id["norad_id"] = json!(99_999);
    let (s, v) = put(other_id.clone()).await;
    assert_eq!(s, StatusCode::CONFLICT, "{v}");
    assert_eq!(v["error"]["field"], "norad_id", "{v}");
    let message = v["error"]["message"].as_str().unwrap();
    for needle in [
        "2 stored element set(s) of satellite 'SCD1' are of another object than norad_id 99999",
        "the first of epoch 1993-08-08T00:00:00.000000: NORAD id 22490, designator 1993-009B",
        "nothing was written",
    ] {
        assert!(message.contains(needle), "{needle}: {v}");
    }
    let mut other_designator = scd1.clone();
    other_designator["international_designator"] = json!("1993-010A");
    let (s, v) = put(other_designator).await;
    assert_eq!(s, StatusCode::CONFLICT, "{v}");
    assert_eq!(v["error"]["field"], "international_designator", "{v}");
    let (_, now) = srv.get("/api/v1/satellites/SCD1").await;
    assert_eq!(now, scd1, "nothing was written");

    // Its other parameters change as before while the sets are stored.
    let mut band = scd1.clone();
    band["sun_aspect_max_deg"] = json!(89.0);
    let (s, v) = put(band).await;
    assert_eq!(s, StatusCode::OK, "{v}");

    // A set is deleted by its epoch as listed, by an operator (no token: 401); an epoch
    // not stored is 404, one that is no epoch 422 naming it.
    let first = "/api/v1/satellites/SCD1/elements/1993-08-08T00:00:00.000000";
    let (s, _) = srv.send(Method::DELETE, first, None, None).await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);
    let (s, v) = srv
        .send(
            Method::DELETE,
            "/api/v1/satellites/SCD1/elements/1993-08-09T00:00:00",
            Some(&op),
            None,
        )
        .await;
    assert_eq!(s, StatusCode::NOT_FOUND, "{v}");
    let (s, v) = srv
        .send(
            Method::DELETE,
            "/api/v1/satellites/SCD1/elements/93220.0",
            Some(&op),
            None,
        )
        .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["error"]["field"], "epoch", "{v}");
    let (s, v) = srv.send(Method::DELETE, first, Some(&op), None).await;
    assert_eq!(s, StatusCode::NO_CONTENT, "{v}");
    assert_eq!(stored(&srv).await, 1);
    // Fewer decimals name the same epoch.
    let (s, v) = srv
        .send(
            Method::DELETE,
            "/api/v1/satellites/SCD1/elements/1993-08-23T00:00:00",
            Some(&op),
            None,
        )
        .await;
    assert_eq!(s, StatusCode::NO_CONTENT, "{v}");
    assert_eq!(stored(&srv).await, 0);

    // With no set of another object left, the NORAD id changes.
    let (s, v) = put(other_id).await;
    assert_eq!(s, StatusCode::OK, "{v}");
    assert_eq!(v["norad_id"], 99_999, "{v}");
    srv.stop().await;
}
