//! `spinaxis evaluate` end to end on the bundled records.

use crate::support::bin::{json, spinaxis};

#[test]
fn regress_no_update_scd2_12_to_23_february_json_shape_and_pinned_figures() {
    let v = json(&[
        "evaluate",
        "--satellite",
        "SCD2",
        "--model",
        "combined",
        "--mode",
        "no-update",
        "--from",
        "2002-02-12",
        "--to",
        "2002-02-23",
        "--format",
        "json",
    ]);
    assert_eq!(v["satellite"], "SCD2");
    assert_eq!(v["mode"], "no-update");
    assert_eq!(v["from"], "2002-02-12");
    assert_eq!(v["to"], "2002-02-23");
    for m in ["combined", "seed001", "persistence"] {
        let e = &v["models"][m];
        assert!(
            e["mean_pointing_error_deg"].is_f64() && e["mean_abs_d_w_rpm"].is_f64(),
            "{m}: {e}"
        );
        let leads = e["by_lead_day"].as_array().unwrap();
        assert_eq!(leads.len(), 11, "{m}: leads 1..11");
        for (k, l) in leads.iter().enumerate() {
            assert_eq!(l["lead_days"], k as i64 + 1);
            assert_eq!(l["n"], 1);
            for f in [
                "pointing_error_deg",
                "mean_abs_d_alpha_deg",
                "mean_abs_d_delta_deg",
                "mean_abs_d_w_rpm",
            ] {
                assert!(l[f].as_f64().unwrap() >= 0.0, "{m} {f}");
            }
            // A lead's figures are means of absolute differences and say so; the signed
            // names belong to the arc's days (one day per lead in this one arc).
            let day = &e["arcs"][0]["days"][k];
            assert_eq!(day["lead_days"], l["lead_days"], "{m}: {day}");
            for (mean_abs, signed) in [
                ("mean_abs_d_alpha_deg", "d_alpha_deg"),
                ("mean_abs_d_delta_deg", "d_delta_deg"),
                ("mean_abs_d_w_rpm", "d_w_rpm"),
            ] {
                assert!(l.get(signed).is_none(), "{m}: {l}");
                assert_eq!(
                    l[mean_abs].as_f64(),
                    day[signed].as_f64().map(f64::abs),
                    "{m} lead {}: {mean_abs}",
                    k + 1
                );
            }
        }
        assert!(e["parameters"].is_object());
    }
    // Persistence on day 11 is the angle between the 12 and 23 February records of
    // seed 001 Table 2 (278.71°, 63.47°) and (278.23°, 63.3590°): 0.2418°, recomputed here
    // independently.
    let ang = |a1: f64, d1: f64, a2: f64, d2: f64| {
        let (a1, d1, a2, d2) = (
            a1.to_radians(),
            d1.to_radians(),
            a2.to_radians(),
            d2.to_radians(),
        );
        (d1.sin() * d2.sin() + d1.cos() * d2.cos() * (a1 - a2).cos())
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    };
    let p11 = v["models"]["persistence"]["by_lead_day"][10]["pointing_error_deg"]
        .as_f64()
        .unwrap();
    assert!(
        (p11 - ang(278.71, 63.47, 278.23, 63.3590)).abs() < 1e-6,
        "{p11}"
    );
    // regress: the combined model fitted on 1-11 February (m_z, P) reaches 0.72° on day 11
    // (target 0.15° not met: the spin-rate trend and axis drift change at the
    // 12 February manoeuvre; see docs/torques-estimation.md). Pinned to ±0.02°.
    let c11 = v["models"]["combined"]["by_lead_day"][10]["pointing_error_deg"]
        .as_f64()
        .unwrap();
    assert!((c11 - 0.723).abs() < 0.02, "{c11}");
    let prepared = &v["models"]["combined"]["parameters"]["2002-02-12"];
    assert_eq!(
        prepared["fit"]["last_date"], "2002-02-11",
        "the fit ends before the first scored day (the 12 February manoeuvre pair is never fitted)"
    );
    assert_eq!(prepared["last_date"], "2002-02-12");
    // The arc starts at a manoeuvre: the spin-rate memory is reset, no correction.
    assert_eq!(prepared["spin_rate"]["pairs_used"], 0);
}

#[test]
fn daily_update_fits_never_see_the_scored_day_and_beat_persistence_on_scd1() {
    let v = json(&[
        "evaluate",
        "--satellite",
        "SCD1",
        "--mode",
        "daily-update",
        "--from",
        "1993-08-10",
        "--to",
        "1993-08-14",
        "--format",
        "json",
    ]);
    let c = &v["models"]["combined"];
    let p = &v["models"]["persistence"];
    assert_eq!(c["by_lead_day"][0]["n"], 4);
    for (start, fit) in c["parameters"].as_object().unwrap() {
        let start = chrono::NaiveDate::parse_from_str(start, "%Y-%m-%d").unwrap();
        let last =
            chrono::NaiveDate::parse_from_str(fit["last_date"].as_str().unwrap(), "%Y-%m-%d")
                .unwrap();
        assert!(
            last <= start,
            "fit for the day after {start} used data up to {last}"
        );
    }
    let (cm, pm) = (
        c["mean_pointing_error_deg"].as_f64().unwrap(),
        p["mean_pointing_error_deg"].as_f64().unwrap(),
    );
    assert!(cm < 0.5 * pm, "combined {cm} vs persistence {pm}");
    // The table format prints every model.
    let out = spinaxis(&[
        "evaluate",
        "--satellite",
        "SCD1",
        "--mode",
        "daily-update",
        "--from",
        "1993-08-12",
        "--to",
        "1993-08-13",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for m in ["combined", "seed001", "persistence"] {
        assert!(text.contains(m), "{text}");
    }
}

#[test]
fn bad_arguments_fail_with_one_line() {
    for args in [
        &[
            "evaluate",
            "--satellite",
            "SCD9",
            "--mode",
            "daily-update",
            "--from",
            "2002-02-12",
            "--to",
            "2002-02-23",
        ][..],
        &[
            "evaluate",
            "--satellite",
            "SCD2",
            "--mode",
            "daily-update",
            "--from",
            "2002-02-23",
            "--to",
            "2002-02-12",
        ][..],
        &[
            "evaluate",
            "--satellite",
            "SCD2",
            "--mode",
            "no-update",
            "--from",
            "2001-01-01",
            "--to",
            "2001-02-01",
        ][..],
        &[
            "evaluate",
            "--satellite",
            "SCD2",
            "--mode",
            "sideways",
            "--from",
            "2002-02-12",
            "--to",
            "2002-02-23",
        ][..],
    ] {
        let out = spinaxis(args);
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
}

#[test]
fn a_table_with_nothing_scored_prints_a_dash_not_nan() {
    // Five SCD2 records, each following a manoeuvre: every record starts its own arc, so
    // a forecast scores no day at all.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("manoeuvres.csv");
    std::fs::write(
        &csv,
        "date,alpha_deg,delta_deg,w_rpm,attitude_manoeuvre\n\
         2002-02-01,281.70,62.70,34.57,true\n\
         2002-02-02,281.55,62.90,34.58,true\n\
         2002-02-03,281.40,63.10,34.59,true\n\
         2002-02-04,281.25,63.30,34.60,true\n\
         2002-02-05,281.10,63.50,34.61,true\n",
    )
    .unwrap();
    let out = spinaxis(&[
        "evaluate",
        "--satellite",
        "SCD2",
        "--records",
        csv.to_str().unwrap(),
        "--model",
        "persistence",
        "--mode",
        "forecast",
        "--from",
        "2002-02-01",
        "--to",
        "2002-02-05",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!text.contains("NaN"), "{text}");
    let all = text
        .lines()
        .find(|l| l.starts_with("persistence") && l.contains(" all "))
        .unwrap_or_else(|| panic!("no summary row: {text}"));
    let cells: Vec<&str> = all.split_whitespace().collect();
    assert_eq!(cells, ["persistence", "all", "0", "-", "-"], "{all}");
}

/// A prediction one model cannot make is left out of every model's scores and listed:
/// here SCD2's records with the spin rate of 9 Feb 20 rpm low, so that `trend`'s forecast
/// from it runs W down through zero on its first day.
#[test]
fn a_forecast_trend_cannot_make_is_left_out_of_every_models_scores_and_listed() {
    let dir = tempfile::tempdir().unwrap();
    let bundled = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scd2_records.csv"),
    )
    .unwrap();
    let edited: String = bundled
        .lines()
        .map(
            |l| match l.strip_prefix("2002-02-09,280.1800,63.6780,34.6100,") {
                Some(rest) => format!("2002-02-09,280.1800,63.6780,14.6100,{rest}\n"),
                None => format!("{l}\n"),
            },
        )
        .collect();
    assert_ne!(edited, bundled, "the 9 Feb record is in the bundled file");
    let records = dir.path().join("scd2.csv");
    std::fs::write(&records, edited).unwrap();
    let args = |format: &str| {
        vec![
            "evaluate".to_owned(),
            "--satellite".into(),
            "SCD2".into(),
            "--model".into(),
            "seed001".into(),
            "--mode".into(),
            "forecast".into(),
            "--from".into(),
            "2002-02-01".into(),
            "--to".into(),
            "2002-02-11".into(),
            "--records".into(),
            records.to_str().unwrap().into(),
            "--format".into(),
            format.into(),
        ]
    };
    let json_args = args("json");
    let v = json(&json_args.iter().map(String::as_str).collect::<Vec<_>>());
    let left_out = v["left_out"].as_array().unwrap();
    assert_eq!(left_out.len(), 1, "{left_out:?}");
    let l = &left_out[0];
    assert_eq!(
        (&l["model"], &l["start"], &l["first_day"], &l["days"]),
        (
            &serde_json::json!("trend"),
            &serde_json::json!("2002-02-09"),
            &serde_json::json!("2002-02-10"),
            &serde_json::json!(2)
        ),
        "{l}"
    );
    assert!(
        l["reason"].as_str().unwrap().contains("stopped spinning"),
        "{l}"
    );
    for m in ["seed001", "persistence", "trend"] {
        let arcs = v["models"][m]["arcs"].as_array().unwrap();
        assert!(!arcs.is_empty(), "{m}");
        assert!(arcs.iter().all(|a| a["start"] != "2002-02-09"), "{m}");
    }
    let table_args = args("table");
    let out = spinaxis(&table_args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(out.status.success());
    let table = crate::support::bin::stdout(&out);
    assert!(
        table.contains("left out of every model's scores")
            && table.contains("  trend from 2002-02-09: 2 days from 2002-02-10: "),
        "{table}"
    );
}

/// A model that can predict none of the days is not scored and takes no day from the
/// others: SCD2's records moved to 2026, where the bundled space weather does not reach,
/// so `seed001` (which needs it) predicts nothing while `trend` and the baselines are
/// scored on every day. Asked for itself, `seed001`'s failure is the evaluation's.
#[test]
fn a_model_without_the_space_weather_it_needs_is_unscored_and_the_others_are_scored() {
    let dir = tempfile::tempdir().unwrap();
    let bundled = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scd2_records.csv"),
    )
    .unwrap();
    let moved: String = bundled
        .lines()
        .map(|l| match l.strip_prefix("2002-") {
            Some(rest) => format!("2026-{rest}\n"),
            None => format!("{l}\n"),
        })
        .collect();
    let records = dir.path().join("scd2-2026.csv");
    std::fs::write(&records, moved).unwrap();
    let args = |model: &str| {
        [
            "evaluate",
            "--satellite",
            "SCD2",
            "--model",
            model,
            "--mode",
            "daily-update",
            "--from",
            "2026-02-01",
            "--to",
            "2026-02-11",
            "--records",
            records.to_str().unwrap(),
            "--format",
            "json",
        ]
        .map(str::to_owned)
    };
    let trend_args = args("trend");
    let v = json(&trend_args.iter().map(String::as_str).collect::<Vec<_>>());
    let unscored = v["unscored"].as_array().unwrap();
    assert_eq!(unscored.len(), 1, "{unscored:?}");
    assert_eq!(unscored[0]["model"], "seed001");
    assert!(
        unscored[0]["reason"]
            .as_str()
            .unwrap()
            .contains("no space weather"),
        "{unscored:?}"
    );
    assert!(v["models"].get("seed001").is_none());
    assert!(v["left_out"].as_array().unwrap().is_empty());
    for m in ["trend", "persistence"] {
        // 1–11 Feb: ten days, none a manoeuvre (the 5th is one: nine).
        let n = v["models"][m]["by_lead_day"][0]["n"].as_u64().unwrap();
        assert!(n >= 9, "{m}: {n}");
        assert!(v["models"][m]["mean_pointing_error_deg"].is_f64(), "{m}");
    }
    let seed_args = args("seed001");
    let out = spinaxis(&seed_args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no space weather"), "{err}");
    // With the space weather of those days from a CelesTrak file (the example file of
    // Feb–Mar 2002 moved to 2026), seed001 is scored.
    let example = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/examples/sw-2002-feb-mar.csv"),
    )
    .unwrap();
    let weather = dir.path().join("sw-2026.csv");
    std::fs::write(&weather, example.replace("2002-", "2026-")).unwrap();
    let mut with_weather = args("seed001").to_vec();
    with_weather.extend([
        "--space-weather".to_owned(),
        weather.to_str().unwrap().to_owned(),
    ]);
    let v = json(&with_weather.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(
        v["unscored"].as_array().unwrap().is_empty(),
        "{}",
        v["unscored"]
    );
    let n = v["models"]["seed001"]["by_lead_day"][0]["n"]
        .as_u64()
        .unwrap();
    assert!(n >= 9, "seed001: {n}");
}
