//! Unit tests of the engine's machinery (modes, arcs, forecast, flags, errors, serde).

use super::*;
use crate::bundled;
use crate::domain::{DailyRecord, OrbitalElementsDeg, Satellite, SpaceWeatherPeriod};
use crate::model::ModelError;

fn d(s: &str) -> NaiveDate {
    s.parse().unwrap()
}

fn scd2() -> (Satellite, Vec<DailyRecord>, Vec<SpaceWeatherPeriod>) {
    (
        bundled::satellite("SCD2").unwrap(),
        bundled::records("SCD2").unwrap(),
        bundled::space_weather().unwrap(),
    )
}

fn opts(mode: Mode, model: ModelKind) -> PredictOptions {
    PredictOptions {
        model,
        ..PredictOptions::new(mode)
    }
}

#[test]
fn daily_update_has_one_row_per_later_record_then_the_forecast() {
    let (sat, recs, sw) = scd2();
    let run = predict(
        &sat,
        &recs,
        &sw,
        &opts(Mode::DailyUpdate, ModelKind::Seed001),
        &crate::work::Work::new(),
    )
    .unwrap();
    assert_eq!(run.rows.len(), 39 + 7);
    assert_eq!(run.rows[0].date, d("2002-02-02"));
    assert_eq!(run.summary.record_rows, 39);
    assert_eq!(run.summary.forecast_rows, 7);
    let forecast = &run.rows[39..];
    for (k, r) in forecast.iter().enumerate() {
        assert!(r.is_forecast());
        assert_eq!(r.date, d("2002-03-12") + chrono::Days::new(k as u64 + 1));
        assert!(
            r.rec_delta_deg.is_none() && r.d_alpha_deg.is_none() && r.pointing_error_deg.is_none()
        );
        assert!(
            !r.pointing_error_exceeded
                && !r.spin_rate_error_exceeded
                && !r.record_sun_aspect_inconsistent
        );
    }
    // Stats skip the 5 manoeuvre rows and count every other record row.
    assert_eq!(run.summary.manoeuvre_rows_excluded, 5);
    assert_eq!(run.summary.pointing_error_deg.count, 34);
    assert_eq!(run.summary.d_sun_aspect_deg.count, 34);
    assert_eq!(run.metadata.records_with_derived_elements, 40);
    assert!(
        run.metadata
            .notes
            .iter()
            .any(|n| n.contains("J2 secular propagation"))
    );
}

#[test]
fn daily_update_restarts_from_each_previous_record() {
    let (sat, recs, sw) = scd2();
    let run = predict(
        &sat,
        &recs,
        &sw,
        &opts(Mode::DailyUpdate, ModelKind::Seed001AsPublished),
        &crate::work::Work::new(),
    )
    .unwrap();
    // Each prediction is one day of propagation from the previous record: a short run from
    // that record alone (its first forecast day) gives the same numbers.
    for i in [0, 10, 22, 38] {
        let single = PredictOptions {
            from: Some(recs[i].date),
            to: Some(recs[i].date),
            horizon_days: 1,
            ..opts(Mode::DailyUpdate, ModelKind::Seed001AsPublished)
        };
        let one = predict(&sat, &recs, &sw, &single, &crate::work::Work::new()).unwrap();
        assert_eq!(one.rows.len(), 1);
        assert_eq!(one.rows[0].alpha_deg, run.rows[i].alpha_deg);
        assert_eq!(one.rows[0].delta_deg, run.rows[i].delta_deg);
    }
}

#[test]
fn no_update_arcs_restart_at_manoeuvre_records() {
    let (sat, recs, sw) = scd2();
    let run = predict(
        &sat,
        &recs,
        &sw,
        &opts(Mode::NoUpdate, ModelKind::Seed001AsPublished),
        &crate::work::Work::new(),
    )
    .unwrap();
    let by_date = |s: &str| run.rows.iter().find(|r| r.date == d(s)).unwrap();
    // 02-05 is a manoeuvre record: its row carries the old arc (started 02-01)…
    let m = by_date("2002-02-05");
    assert!(m.manoeuvre);
    assert!(
        m.pointing_error_deg.unwrap() > 0.5,
        "the manoeuvre moved the axis away from the old arc"
    );
    // …and 02-06 is one day from the 02-05 record, as in daily update.
    let daily = predict(
        &sat,
        &recs,
        &sw,
        &opts(Mode::DailyUpdate, ModelKind::Seed001AsPublished),
        &crate::work::Work::new(),
    )
    .unwrap();
    let after = |run: &PredictionRun| {
        run.rows
            .iter()
            .find(|r| r.date == d("2002-02-06"))
            .unwrap()
            .alpha_deg
    };
    assert_eq!(after(&run), after(&daily));
    // Inside an arc the states differ from daily update (no record is used).
    let inside = |run: &PredictionRun| {
        run.rows
            .iter()
            .find(|r| r.date == d("2002-02-09"))
            .unwrap()
            .alpha_deg
    };
    assert!((inside(&run) - inside(&daily)).abs() > 1e-3);
    // The no-update pointing error grows along the first arc (02-02..02-04).
    let th: Vec<f64> = run.rows[..3]
        .iter()
        .map(|r| r.pointing_error_deg.unwrap())
        .collect();
    assert!(th[0] < th[1] && th[1] < th[2], "{th:?}");
}

/// The forecast days of a no-update run continue its last arc: from the last manoeuvre
/// record (SCD2's of 5 Mar 2002 among its records up to 12 Mar), from the first record
/// when there is none, and they are the days the engine predicts from that record.
#[test]
fn the_forecast_of_a_no_update_run_continues_from_its_last_arcs_start() {
    let (sat, recs, sw) = scd2();
    assert_eq!(
        no_update_arc_start(&recs).map(|r| r.date),
        Some(d("2002-03-05"))
    );
    let before_manoeuvres: Vec<DailyRecord> = recs
        .iter()
        .filter(|r| r.date <= d("2002-02-04"))
        .cloned()
        .collect();
    assert_eq!(
        no_update_arc_start(&before_manoeuvres).map(|r| r.date),
        Some(d("2002-02-01"))
    );
    assert!(no_update_arc_start(&[]).is_none());
    // A no-update run from the arc's start alone predicts the forecast days as the run
    // over every record does.
    let forecast = |records: &[DailyRecord]| {
        let run = predict(
            &sat,
            records,
            &sw,
            &PredictOptions {
                horizon_days: 3,
                ..opts(Mode::NoUpdate, ModelKind::Seed001AsPublished)
            },
            &crate::work::Work::new(),
        )
        .unwrap();
        run.rows
            .iter()
            .filter(|r| r.date > d("2002-03-12"))
            .map(|r| (r.date, r.alpha_deg, r.delta_deg))
            .collect::<Vec<_>>()
    };
    let from_arc_start: Vec<DailyRecord> = recs
        .iter()
        .filter(|r| r.date >= d("2002-03-05"))
        .cloned()
        .collect();
    assert_eq!(forecast(&recs), forecast(&from_arc_start));
}

#[test]
fn no_update_refreshes_a_e_i_from_records_that_carry_elements() {
    let (sat, mut recs, sw) = scd2();
    recs.truncate(3);
    let el = OrbitalElementsDeg {
        a_m: 7_133_368.57,
        e: 0.00178,
        i_deg: 24.994,
        raan_deg: 0.0,
        argp_deg: 0.0,
        mean_anomaly_deg: 0.0,
    };
    // A much lower orbit on day 2 changes K (∝ a^{-3/2} p^{1/2} e) and hence day 3.
    recs[1].elements = Some(OrbitalElementsDeg {
        a_m: 6_900_000.0,
        e: 0.01,
        ..el
    });
    let with = predict(
        &sat,
        &recs,
        &sw,
        &PredictOptions {
            horizon_days: 0,
            ..opts(Mode::NoUpdate, ModelKind::Seed001AsPublished)
        },
        &crate::work::Work::new(),
    )
    .unwrap();
    recs[1].elements = None;
    let without = predict(
        &sat,
        &recs,
        &sw,
        &PredictOptions {
            horizon_days: 0,
            ..opts(Mode::NoUpdate, ModelKind::Seed001AsPublished)
        },
        &crate::work::Work::new(),
    )
    .unwrap();
    assert_eq!(
        with.rows[0].alpha_deg, without.rows[0].alpha_deg,
        "day 2's prediction is made before the refresh"
    );
    assert!((with.rows[1].alpha_deg - without.rows[1].alpha_deg).abs() > 1e-4);
    assert_eq!(with.metadata.records_with_elements, 1);
    assert_eq!(with.metadata.records_with_derived_elements, 2);
}

#[test]
fn record_gaps_are_bridged_day_by_day() {
    let (sat, recs, sw) = scd2();
    // Records on 02-01 and 02-03 only: the 02-03 prediction is two days from 02-01, the
    // same as the second forecast day of a run on 02-01 alone.
    let gap = vec![recs[0].clone(), recs[2].clone()];
    let o = PredictOptions {
        horizon_days: 0,
        ..opts(Mode::DailyUpdate, ModelKind::Seed001AsPublished)
    };
    let run = predict(&sat, &gap, &sw, &o, &crate::work::Work::new()).unwrap();
    let alone = predict(
        &sat,
        &recs[..1],
        &sw,
        &PredictOptions {
            horizon_days: 2,
            ..o.clone()
        },
        &crate::work::Work::new(),
    )
    .unwrap();
    assert_eq!(run.rows.len(), 1);
    assert_eq!(run.rows[0].alpha_deg, alone.rows[1].alpha_deg);
    assert_eq!(run.rows[0].delta_deg, alone.rows[1].delta_deg);
}

/// A spin-rate change of exactly the tolerance is within it: 32.02 → 31.52 rpm, whose
/// difference is 0.500000000000004 in binary, is no more flagged than 33.02 → 32.52.
#[test]
fn a_spin_rate_error_of_exactly_the_tolerance_is_not_flagged() {
    let (sat, recs, sw) = scd2();
    assert_eq!(sat.spin_rate_tolerance_rpm, 0.5);
    let mut two = recs[..2].to_vec();
    two[1].attitude_manoeuvre = false;
    for (w0, w1) in [(32.02, 31.52), (33.02, 32.52)] {
        two[0].w_rpm = w0;
        two[1].w_rpm = w1;
        let run = predict(
            &sat,
            &two,
            &sw,
            &opts(Mode::DailyUpdate, ModelKind::Persistence),
            &crate::work::Work::new(),
        )
        .unwrap();
        let row = run.rows.iter().find(|r| r.d_w_rpm.is_some()).unwrap();
        assert!((row.d_w_rpm.unwrap().abs() - 0.5).abs() < 1e-12, "{row:?}");
        assert!(!row.spin_rate_error_exceeded, "{w0} → {w1}: {row:?}");
    }
}

#[test]
fn flags_follow_the_satellite_limits_and_summary_counts_them() {
    let (mut sat, recs, sw) = scd2();
    sat.sun_aspect_min_deg = 85.0; // SCD2's predicted θ' runs 83.9..89.9°
    sat.pointing_tolerance_deg = 0.3;
    sat.spin_rate_tolerance_rpm = 0.05;
    let run = predict(
        &sat,
        &recs,
        &sw,
        &opts(Mode::DailyUpdate, ModelKind::Seed001),
        &crate::work::Work::new(),
    )
    .unwrap();
    for r in &run.rows {
        assert_eq!(
            r.sun_aspect_out_of_band,
            r.sun_aspect_deg < 85.0 || r.sun_aspect_deg > 100.0
        );
        if let Some(th) = r.pointing_error_deg {
            let slack = crate::domain::TOLERANCE_SLACK;
            assert_eq!(r.pointing_error_exceeded, th > 0.3 + slack);
            assert_eq!(
                r.spin_rate_error_exceeded,
                r.d_w_rpm.unwrap().abs() > 0.05 + slack
            );
            let gap = (r.rec_sun_aspect_deg.unwrap() - r.rec_axis_sun_aspect_deg.unwrap()).abs();
            assert_eq!(
                r.record_sun_aspect_inconsistent,
                gap > RECORD_SUN_ASPECT_CONSISTENCY_DEG
            );
        }
    }
    let counted =
        |f: fn(&PredictionRow) -> bool| run.rows.iter().filter(|r| !r.manoeuvre && f(r)).count();
    let f = &run.summary.flags;
    assert_eq!(
        f.sun_aspect_out_of_band.count,
        counted(|r| r.sun_aspect_out_of_band)
    );
    assert!(f.sun_aspect_out_of_band.count > 0);
    assert_eq!(f.sun_aspect_out_of_band.first_date, Some(d("2002-02-02")));
    assert_eq!(
        f.pointing_error_exceeded.count,
        counted(|r| r.pointing_error_exceeded)
    );
    assert!(f.pointing_error_exceeded.count > 0);
    assert_eq!(
        f.spin_rate_error_exceeded.count,
        counted(|r| r.spin_rate_error_exceeded)
    );
    assert!(f.spin_rate_error_exceeded.count > 0);
    let first = run
        .rows
        .iter()
        .find(|r| !r.manoeuvre && r.pointing_error_exceeded)
        .unwrap()
        .date;
    assert_eq!(f.pointing_error_exceeded.first_date, Some(first));
}

#[test]
fn scd1_recorded_sun_aspect_is_flagged_inconsistent_as_errata_17_says() {
    // ERRATA 17: Table 1's θ' drifts from its own axis–Sun angle, up to ≈ 4° by the end of
    // August 1993; Table 2's agrees to ≈ 0.1°.
    let run = predict_bundled(
        "SCD1",
        &PredictOptions::new(Mode::DailyUpdate),
        &crate::work::Work::new(),
    )
    .unwrap();
    let gaps: Vec<f64> = run
        .rows
        .iter()
        .filter_map(|r| Some((r.rec_sun_aspect_deg? - r.rec_axis_sun_aspect_deg?).abs()))
        .collect();
    let max = gaps.iter().cloned().fold(0.0, f64::max);
    assert!((3.0..5.0).contains(&max), "{max}");
    assert!(run.summary.flags.record_sun_aspect_inconsistent.count > 20);
    let run2 = predict_bundled(
        "SCD2",
        &PredictOptions::new(Mode::DailyUpdate),
        &crate::work::Work::new(),
    )
    .unwrap();
    assert_eq!(run2.summary.flags.record_sun_aspect_inconsistent.count, 0);
}

#[test]
fn typed_errors() {
    let (sat, recs, sw) = scd2();
    let o = |from: &str, to: &str| PredictOptions {
        from: Some(d(from)),
        to: Some(d(to)),
        ..PredictOptions::new(Mode::DailyUpdate)
    };
    assert!(matches!(
        predict(
            &sat,
            &recs,
            &sw,
            &o("2002-03-01", "2002-02-01"),
            &crate::work::Work::new()
        ),
        Err(PredictError::InvalidRange { .. })
    ));
    assert!(matches!(
        predict(
            &sat,
            &recs,
            &sw,
            &o("1990-01-01", "1990-02-01"),
            &crate::work::Work::new()
        ),
        Err(PredictError::EmptyRange { .. })
    ));
    assert!(matches!(
        predict(
            &sat,
            &[],
            &sw,
            &PredictOptions::new(Mode::NoUpdate),
            &crate::work::Work::new()
        ),
        Err(PredictError::EmptyRange { .. })
    ));
    let mut shuffled = recs.clone();
    shuffled.swap(3, 4);
    assert!(matches!(
        predict(
            &sat,
            &shuffled,
            &sw,
            &PredictOptions::new(Mode::NoUpdate),
            &crate::work::Work::new()
        ),
        Err(PredictError::NotChronological { .. })
    ));
    assert!(matches!(
        predict(
            &sat,
            &recs,
            &[],
            &PredictOptions::new(Mode::NoUpdate),
            &crate::work::Work::new()
        ),
        Err(PredictError::Model {
            error: ModelError::MissingSpaceWeather { .. },
            ..
        })
    ));
    let overridden = PredictOptions {
        space_weather_override: Some(SpaceWeatherOverride {
            f107_sfu: 150.0,
            f107_81d_sfu: 150.0,
            kp: 2.0,
        }),
        ..PredictOptions::new(Mode::NoUpdate)
    };
    assert_eq!(
        predict(&sat, &recs, &[], &overridden, &crate::work::Work::new())
            .unwrap()
            .metadata
            .space_weather_source,
        "override"
    );
    let bad_kp = PredictOptions {
        space_weather_override: Some(SpaceWeatherOverride {
            f107_sfu: 150.0,
            f107_81d_sfu: 150.0,
            kp: 12.0,
        }),
        ..PredictOptions::new(Mode::NoUpdate)
    };
    assert!(matches!(
        predict(&sat, &recs, &[], &bad_kp, &crate::work::Work::new()),
        Err(PredictError::InvalidOption { .. })
    ));
    let other = Satellite {
        name: "SCD9".into(),
        ..sat.clone()
    };
    assert!(matches!(
        predict(
            &other,
            &recs,
            &sw,
            &opts(Mode::DailyUpdate, ModelKind::Seed001AsPublished),
            &crate::work::Work::new()
        ),
        Err(PredictError::Model {
            error: ModelError::NoPublishedCalibration { .. },
            ..
        })
    ));
    let long = PredictOptions {
        horizon_days: MAX_HORIZON_DAYS + 1,
        ..PredictOptions::new(Mode::NoUpdate)
    };
    assert!(matches!(
        predict(&sat, &recs, &sw, &long, &crate::work::Work::new()),
        Err(PredictError::InvalidOption { .. })
    ));
    let mut polar = recs.clone();
    polar[2].delta_deg = 90.0;
    assert!(matches!(
        predict(
            &sat,
            &polar,
            &sw,
            &PredictOptions::new(Mode::NoUpdate),
            &crate::work::Work::new()
        ),
        Err(PredictError::InvalidRecord { .. })
    ));
    assert!(matches!(
        predict_bundled(
            "SCD3",
            &PredictOptions::new(Mode::NoUpdate),
            &crate::work::Work::new()
        ),
        Err(PredictError::UnknownSatellite { .. })
    ));
}

#[test]
fn options_and_runs_serialise_with_wire_names() {
    let o: PredictOptions =
        serde_json::from_str(r#"{"mode": "no-update", "model": "seed001-as-published"}"#).unwrap();
    assert_eq!(o.mode, Mode::NoUpdate);
    assert_eq!(o.model, ModelKind::Seed001AsPublished);
    assert_eq!(o.horizon_days, DEFAULT_HORIZON_DAYS);
    let o: PredictOptions =
        serde_json::from_str(r#"{"mode": "daily-update", "from": "2002-02-01"}"#).unwrap();
    assert_eq!(
        (o.model, o.from),
        (ModelKind::Seed001, Some(d("2002-02-01")))
    );
    assert!(serde_json::from_str::<PredictOptions>(r#"{"mode": "weekly"}"#).is_err());
    assert_eq!("no-update".parse::<Mode>(), Ok(Mode::NoUpdate));
    assert_eq!(
        "seed001-as-published".parse::<ModelKind>(),
        Ok(ModelKind::Seed001AsPublished)
    );
    assert!("seed002".parse::<ModelKind>().is_err());

    let run = predict_bundled(
        "SCD1",
        &PredictOptions {
            horizon_days: 1,
            ..PredictOptions::new(Mode::NoUpdate)
        },
        &crate::work::Work::new(),
    )
    .unwrap();
    let json = serde_json::to_value(&run).unwrap();
    for key in ["satellite", "mode", "model", "rows", "summary"] {
        assert!(json.get(key).is_some(), "{key}");
    }
    assert_eq!(json["mode"], "no-update");
    assert!(json["rows"][39]["rec_alpha_deg"].is_null(), "forecast row");
    let back: PredictionRun = serde_json::from_value(json).unwrap();
    assert_eq!(back, run);
}

#[test]
fn density_once_per_day_matches_per_orbit() {
    for (sat, recs, sw) in [
        (
            bundled::satellite("SCD1").unwrap(),
            bundled::records("SCD1").unwrap(),
            bundled::space_weather().unwrap(),
        ),
        scd2(),
    ] {
        for mode in [Mode::DailyUpdate, Mode::NoUpdate] {
            let o = opts(mode, ModelKind::Seed001);
            let fast = engine::predict_with(&sat, &recs, &sw, &o, false, &crate::work::Work::new())
                .unwrap();
            let exact = engine::predict_with(&sat, &recs, &sw, &o, true, &crate::work::Work::new())
                .unwrap();
            let mut worst: f64 = 0.0;
            for (a, b) in fast.rows.iter().zip(&exact.rows) {
                worst = worst
                    .max((a.alpha_deg - b.alpha_deg).abs())
                    .max((a.delta_deg - b.delta_deg).abs());
            }
            // Per-day density changes the drift (~1e-4 °/day) by a few per cent at most:
            // < 2e-6 ° per day, < 1e-5 ° accumulated over SCD2's no-update arcs (≤ 12 days)
            // — three orders below the records' 0.01° resolution.
            assert!(worst < 1e-5, "{} {mode}: {worst} deg", sat.name);
            assert!(
                worst > 0.0,
                "the two density schedules are really different"
            );
            assert_eq!(fast.metadata.notes, exact.metadata.notes);
        }
    }
}

#[test]
fn a_cancelled_run_returns_cancelled_for_every_model() {
    let (sat, recs, sw) = scd2();
    let work = crate::work::Work::new();
    work.cancel();
    for model in [ModelKind::Seed001, ModelKind::Combined, ModelKind::Filter] {
        let r = predict(&sat, &recs, &sw, &opts(Mode::DailyUpdate, model), &work);
        assert!(
            matches!(r, Err(PredictError::Cancelled(_))),
            "{model}: {r:?}"
        );
    }
}

#[test]
fn a_run_reports_its_predictions_as_progress() {
    let (sat, recs, sw) = scd2();
    let work = crate::work::Work::new();
    predict(
        &sat,
        &recs,
        &sw,
        &opts(Mode::DailyUpdate, ModelKind::Seed001),
        &work,
    )
    .unwrap();
    let p = work.progress();
    assert!((p.fraction - 1.0).abs() < 1e-12, "{p:?}");
    // The last prediction is the forecast from the last record.
    assert_eq!(
        p.stage,
        format!("predicting from {}", recs[recs.len() - 1].date)
    );
}

#[test]
fn a_combined_run_cancelled_from_another_thread_stops_inside_its_fits() {
    // A daily-update `combined` run over SCD2's 40 records is 40 fits (seconds of CPU in
    // a debug build); cancelled after its first report it must stop within one fit.
    let (sat, recs, sw) = scd2();
    let work = crate::work::Work::new();
    let canceller = work.clone();
    let worker = std::thread::spawn(move || {
        predict(
            &sat,
            &recs,
            &sw,
            &opts(Mode::DailyUpdate, ModelKind::Combined),
            &work,
        )
    });
    while canceller.progress().stage.is_empty() {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    canceller.cancel();
    let r = worker.join().unwrap();
    assert!(matches!(r, Err(PredictError::Cancelled(_))), "{r:?}");
    assert!(canceller.progress().fraction < 1.0);
}

#[test]
fn filter_rows_carry_their_uncertainty_and_persistence_rows_none() {
    let (sat, recs, sw) = scd2();
    let short = |model| PredictOptions {
        from: Some(d("2002-02-01")),
        to: Some(d("2002-02-04")),
        horizon_days: 3,
        ..opts(Mode::DailyUpdate, model)
    };
    let run = predict(
        &sat,
        &recs,
        &sw,
        &short(ModelKind::Filter),
        &crate::work::Work::new(),
    )
    .unwrap();
    assert_eq!(run.rows.len(), 3 + 3);
    for r in &run.rows {
        let cone = r.axis_cone_90_deg.expect("cone");
        let p = r.sun_aspect_out_of_band_probability.expect("probability");
        assert!(cone > 0.0 && cone.is_finite(), "{r:?}");
        assert!(r.w_sigma_rpm.expect("σ_W") > 0.0);
        assert!(r.sun_aspect_sigma_deg.expect("σ_θ'") > 0.0);
        assert!((0.0..=1.0).contains(&p));
        let cov = r.axis_cov_rad2().expect("covariance");
        // The cone is the one of the stored covariance.
        let again = crate::estimate::filter::uncertainty::cone_half_angle_rad(&cov, 0.9);
        assert!((again.to_degrees() - cone).abs() < 1e-9 * cone);
    }
    // The forecast's cone widens with the lead.
    let f: Vec<f64> = run
        .rows
        .iter()
        .filter(|r| r.is_forecast())
        .map(|r| r.axis_cone_90_deg.unwrap())
        .collect();
    assert!(f.windows(2).all(|w| w[1] > w[0]), "{f:?}");
    let run = predict(
        &sat,
        &recs,
        &sw,
        &short(ModelKind::Persistence),
        &crate::work::Work::new(),
    )
    .unwrap();
    assert!(run.rows.iter().all(|r| r.axis_cone_90_deg.is_none()
        && r.w_sigma_rpm.is_none()
        && r.sun_aspect_sigma_deg.is_none()
        && r.sun_aspect_out_of_band_probability.is_none()
        && r.axis_cov_rad2().is_none()));
}
