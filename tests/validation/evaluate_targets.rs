//! The accuracy targets of the `combined` model, daily-update part: on the bundled CCS
//! records (seed 001 Tables 1 and 2), with every fit made strictly from earlier records,
//! `combined` meets its 1-day-lead targets (SCD1 mean θ ≤ 0.20° and mean |ΔW| ≤ 0.03 rpm,
//! SCD2 mean θ ≤ 0.10°; the README's evaluation table). The figures are also pinned (±10 %) so that a change that
//! keeps the target but moves the result is seen; README and docs/torques-estimation.md
//! tabulate them.

use crate::support::dates::date;
use chrono::NaiveDate;
use spinaxis::estimate::{FitConfig, SatelliteModel};
use spinaxis::evaluate::{Evaluation, evaluate};
use spinaxis::model::{Combined, Persistence};
use spinaxis::physics::igrf::{IGRF_MAX_DEGREE, IgrfModel};
use spinaxis::predict::Mode;

fn daily_update(name: &str, from: &str, to: &str) -> Evaluation {
    let sat = spinaxis::bundled::satellite(name).unwrap();
    let recs = spinaxis::bundled::records(name).unwrap();
    let model =
        SatelliteModel::from_satellite(&sat, IgrfModel::bundled().unwrap(), IGRF_MAX_DEGREE)
            .unwrap();
    let combined = Combined {
        model,
        config: FitConfig::default(),
    };
    evaluate(
        name,
        &[&combined, &Persistence],
        &recs,
        Mode::DailyUpdate,
        0,
        date(from),
        date(to),
        &spinaxis::work::Work::new(),
    )
    .unwrap()
}

/// Relative band of the pinned figures (a change that keeps the target but moves the
/// result shows).
const PINNED_REL_TOL: f64 = 0.1;
/// SCD1 daily-update targets: mean pointing error and mean |ΔW|.
const SCD1_POINTING_TARGET_DEG: f64 = 0.20;
const SCD1_SPIN_RATE_TARGET_RPM: f64 = 0.03;
/// SCD2 daily-update target: mean pointing error over the non-manoeuvre days.
const SCD2_POINTING_TARGET_DEG: f64 = 0.10;

fn pinned(what: &str, value: f64, expected: f64) {
    assert!(
        (value - expected).abs() <= PINNED_REL_TOL * expected,
        "{what} = {value}, pinned at {expected} ± 10 %"
    );
}

#[test]
fn regress_scd1_daily_update_meets_the_pointing_and_spin_rate_targets() {
    let e = daily_update("SCD1", "1993-07-24", "1993-09-01");
    let c = &e.models["combined"];
    let p = &e.models["persistence"];
    assert_eq!(c.by_lead_day[0].n, 39);
    // Targets: θ̄ ≤ 0.20° (persistence 0.377°, seed 001's model 0.40°), mean |ΔW| ≤ 0.03 rpm.
    assert!(
        c.mean_pointing_error_deg <= SCD1_POINTING_TARGET_DEG,
        "{}",
        c.mean_pointing_error_deg
    );
    assert!(
        c.mean_abs_d_w_rpm <= SCD1_SPIN_RATE_TARGET_RPM,
        "{}",
        c.mean_abs_d_w_rpm
    );
    assert!(c.mean_pointing_error_deg < p.mean_pointing_error_deg);
    pinned("SCD1 θ̄ (deg)", c.mean_pointing_error_deg, 0.0868);
    pinned("SCD1 |ΔW| (rpm)", c.mean_abs_d_w_rpm, 0.0201);
    pinned(
        "SCD1 persistence θ̄ (deg)",
        p.mean_pointing_error_deg,
        0.3767,
    );
}

#[test]
fn regress_scd2_daily_update_meets_the_pointing_target() {
    let e = daily_update("SCD2", "2002-02-01", "2002-03-12");
    let c = &e.models["combined"];
    let p = &e.models["persistence"];
    // 39 record days after the first, minus the 5 manoeuvre days (never scored).
    assert_eq!(c.by_lead_day[0].n, 34);
    // Target: θ̄ ≤ 0.10° over the days that are not manoeuvre days (persistence 0.179°).
    assert!(
        c.mean_pointing_error_deg <= SCD2_POINTING_TARGET_DEG,
        "{}",
        c.mean_pointing_error_deg
    );
    assert!(c.mean_abs_d_w_rpm < p.mean_abs_d_w_rpm);
    pinned("SCD2 θ̄ (deg)", c.mean_pointing_error_deg, 0.0939);
    pinned("SCD2 |ΔW| (rpm)", c.mean_abs_d_w_rpm, 0.0187);
}

/// The bundled records of a satellite and their full date range.
fn bundled_range(name: &str) -> (Vec<spinaxis::domain::DailyRecord>, NaiveDate, NaiveDate) {
    let recs = spinaxis::bundled::records(name).unwrap();
    let (from, to) = (recs[0].date, recs[recs.len() - 1].date);
    (recs, from, to)
}

#[test]
fn regress_trend_is_scored_beside_persistence_in_every_evaluation() {
    // Pinned own outputs of `spinaxis evaluate` (README table): the trend baseline, one
    // day ahead and in the forecast from every record, 1–7 days ahead.
    for (name, theta_deg, dw_rpm, n, leads_deg) in [
        ("SCD1", 0.0726, 0.0200, 39, [0.0726, 0.2845, 1.1095]),
        ("SCD2", 0.0592, 0.0144, 34, [0.0592, 0.2660, 0.7129]),
    ] {
        let (recs, from, to) = bundled_range(name);
        // No model asked for: the two baselines are still there.
        let e = evaluate(
            name,
            &[],
            &recs,
            Mode::DailyUpdate,
            0,
            from,
            to,
            &spinaxis::work::Work::new(),
        )
        .unwrap();
        assert_eq!(
            e.models.keys().map(String::as_str).collect::<Vec<_>>(),
            ["persistence", "trend"]
        );
        let t = &e.models["trend"];
        assert_eq!(t.by_lead_day[0].n, n);
        assert_eq!(t.by_lead_day[0].n, e.models["persistence"].by_lead_day[0].n);
        pinned(
            &format!("{name} trend θ̄ (deg)"),
            t.mean_pointing_error_deg,
            theta_deg,
        );
        pinned(
            &format!("{name} trend |ΔW| (rpm)"),
            t.mean_abs_d_w_rpm,
            dw_rpm,
        );
        let f = evaluate(
            name,
            &[],
            &recs,
            Mode::Forecast,
            7,
            from,
            to,
            &spinaxis::work::Work::new(),
        )
        .unwrap();
        let by_lead = &f.models["trend"].by_lead_day;
        assert_eq!(
            by_lead.iter().map(|l| l.lead_days).collect::<Vec<_>>(),
            (1..=7).collect::<Vec<_>>()
        );
        for (lead, expected) in [1, 3, 7].into_iter().zip(leads_deg) {
            pinned(
                &format!("{name} trend θ̄ at lead {lead} (deg)"),
                by_lead[lead - 1].pointing_error_deg,
                expected,
            );
        }
    }
}
