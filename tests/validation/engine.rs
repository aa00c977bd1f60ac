//! Validation of the prediction engine against seed 001's published tables.
//!
//! The `seed001-as-published` model (eq. 42 as printed with the effective ρS of ERRATA 16)
//! exists for these tests: it checks the engine's *machinery* — the day stepping, the
//! per-orbit recomputation, the J2 drift of Ω and ω, daily restarts, arcs, the pointing
//! error and the solar aspect — against the report's Tables 3–6 (daily update) and the
//! no-update period C of Tables 12/14. The tables are transcribed in `data/validation/`
//! (see `data/SOURCES.md`; ERRATA 17: Tables 5, 6, 11–14 are SCD2 and re-dated to 2002).
//!
//! Why the match is not to the printed digits (the tolerances below quote these):
//! - the report propagated from the CCS's daily orbital elements, which it does not print;
//!   we derive them from seed 000 Table 01's single element set by J2 secular propagation
//!   (ERRATA "Facts"), so the daily Ω, ω — and hence the daily increments — differ a little;
//!   the report's own increments also scatter from day to day by more than a smooth
//!   torque can produce (SCD1 α: ±0.2°), i.e. its inputs were not exactly Table 1;
//! - for SCD2 the report computed with two-decimal δ values up to 0.129° away from
//!   Table 2 (ERRATA 17), and daily-update predictions start from the record's δ;
//! - the report's θ' uses Appendix B's Sun, which is the Sun at about 24 h UT of the date
//!   (ERRATA 17); the engine's θ' uses the Sun at 00:00 UTC of the date, one day earlier.
//!   Where θ' is compared digit by digit we evaluate our axis with our Sun at date + 1 day.

use chrono::{Days, NaiveDate};
use serde::Deserialize;
use spinaxis::model::ModelKind;
use spinaxis::physics::geometry::{pointing_error_rad, sun_aspect_angle_rad};
use spinaxis::physics::sun::sun_position;
use spinaxis::physics::time::Epoch;
use spinaxis::predict::{Mode, PredictOptions, PredictionRow, PredictionRun, predict_bundled};
use std::collections::HashMap;

#[derive(Debug, Deserialize)]
struct ValuesRow {
    #[serde(default)]
    period: Option<String>,
    row: String,
    alpha_deg: Option<f64>,
    delta_deg: Option<f64>,
    sun_aspect_deg: Option<f64>,
}

#[derive(Debug, Deserialize)]
struct DiffRow {
    #[serde(default)]
    period: Option<String>,
    row: String,
    d_alpha_deg: Option<f64>,
    d_delta_deg: Option<f64>,
    d_w_rpm: Option<f64>,
    pointing_error_deg: Option<f64>,
}

fn read<T: serde::de::DeserializeOwned>(text: &str) -> Vec<T> {
    csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(text.as_bytes())
        .deserialize()
        .collect::<Result<Vec<T>, _>>()
        .expect("validation table parses")
}

const T3: &str = include_str!("../../data/validation/table03_scd1_daily_update.csv");
const T4: &str = include_str!("../../data/validation/table04_scd1_daily_update_differences.csv");
const T5: &str = include_str!("../../data/validation/table05_scd2_daily_update.csv");
const T6: &str = include_str!("../../data/validation/table06_scd2_daily_update_differences.csv");
const T12: &str = include_str!("../../data/validation/table12_scd2_no_update_short.csv");
const T14: &str =
    include_str!("../../data/validation/table14_scd2_no_update_short_differences.csv");

/// ΔW of the report's tables against ours: both are differences of two-decimal records
/// (ΔW ≡ 0 in the model, ERRATA 13), so they agree to rounding (rpm).
const D_W_ROUNDING_TOL_RPM: f64 = 1e-6;

/// Our θ' of an axis against the report's (Sun of Appendix B's convention), deg; the
/// low-precision Sun alone is good to 0.01°.
const PERIOD_C_SUN_ASPECT_TOL_DEG: f64 = 0.05;

fn date(s: &str) -> Option<NaiveDate> {
    s.parse().ok()
}

fn run(
    satellite: &str,
    mode: Mode,
    model: ModelKind,
    from: Option<&str>,
    to: Option<&str>,
) -> PredictionRun {
    let options = PredictOptions {
        model,
        from: from.and_then(date),
        to: to.and_then(date),
        horizon_days: 0,
        ..PredictOptions::new(mode)
    };
    predict_bundled(satellite, &options, &spinaxis::work::Work::new())
        .expect("bundled run succeeds")
}

/// θ' of a predicted axis with our Sun at 00:00 UTC of `date` + 1 day: the Sun the
/// report's Appendix B gives for `date` (ERRATA 17).
fn sun_aspect_appendix_b_convention_deg(row: &PredictionRow) -> f64 {
    let next = row.date.checked_add_days(Days::new(1)).unwrap();
    let sun = sun_position(Epoch::from_gregorian_utc(
        chrono::Datelike::year(&next),
        chrono::Datelike::month(&next),
        chrono::Datelike::day(&next),
        0,
        0,
        0.0,
    ));
    sun_aspect_angle_rad(
        row.alpha_deg.to_radians(),
        row.delta_deg.to_radians(),
        sun.ra_rad,
        sun.dec_rad,
    )
    .to_degrees()
}

/// Mean and sample standard deviation the report's way (ERRATA 17): restart rows (the
/// first day and manoeuvre days) count as zeros.
fn report_style_stats(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// Largest |a − b| over pairs, with the date where it occurs.
fn worst(pairs: &[(NaiveDate, f64, f64)]) -> (f64, NaiveDate) {
    pairs
        .iter()
        .map(|&(d, a, b)| ((a - b).abs(), d))
        .fold((0.0, NaiveDate::MIN), |m, x| if x.0 > m.0 { x } else { m })
}

/// Physics invariants every run must satisfy, whatever the model.
fn check_invariants(run: &PredictionRun) {
    for r in &run.rows {
        assert!(
            (0.0..360.0).contains(&r.alpha_deg) && r.delta_deg.abs() < 90.0,
            "{r:?}"
        );
        assert!((0.0..=180.0).contains(&r.sun_aspect_deg));
        if let (Some(ra), Some(rd), Some(theta)) =
            (r.rec_alpha_deg, r.rec_delta_deg, r.pointing_error_deg)
        {
            let direct = pointing_error_rad(
                r.alpha_deg.to_radians(),
                r.delta_deg.to_radians(),
                ra.to_radians(),
                rd.to_radians(),
            )
            .to_degrees();
            assert!((theta - direct).abs() < 1e-12 && theta >= 0.0);
            // θ bounds the declination difference: |Δδ| ≤ θ (both are arcs on the sphere).
            assert!(r.d_delta_deg.unwrap().abs() <= theta + 1e-12, "{r:?}");
        }
    }
}

/// Seed 001 Tables 3 and 4 (SCD1, daily update, 1993-07-25..09-01).
#[test]
fn val_seed001_as_published_scd1_daily_update_matches_tables_3_and_4() {
    let run = run(
        "SCD1",
        Mode::DailyUpdate,
        ModelKind::Seed001AsPublished,
        None,
        None,
    );
    check_invariants(&run);
    let t3: HashMap<NaiveDate, ValuesRow> = read::<ValuesRow>(T3)
        .into_iter()
        .filter_map(|r| Some((date(&r.row)?, r)))
        .collect();
    let t4: HashMap<NaiveDate, DiffRow> = read::<DiffRow>(T4)
        .into_iter()
        .filter_map(|r| Some((date(&r.row)?, r)))
        .collect();
    assert_eq!(run.rows.len(), 39, "one row per record after the start");

    let (mut alpha, mut delta, mut theta, mut sun_b, mut sun_0h) =
        (vec![], vec![], vec![], vec![], vec![]);
    for r in &run.rows {
        let (v, d) = (&t3[&r.date], &t4[&r.date]);
        alpha.push((r.date, r.alpha_deg, v.alpha_deg.unwrap()));
        delta.push((r.date, r.delta_deg, v.delta_deg.unwrap()));
        if let (Some(ours), Some(theirs)) = (r.pointing_error_deg, d.pointing_error_deg) {
            theta.push((r.date, ours, theirs));
        }
        if let Some(theirs) = v.sun_aspect_deg {
            sun_b.push((r.date, sun_aspect_appendix_b_convention_deg(r), theirs));
            sun_0h.push((r.date, r.sun_aspect_deg, theirs));
        }
        // ΔW ≡ 0 with me along the spin axis (ERRATA 13): W is the previous record's W and
        // ΔW matches Table 4 (model W − CCS W, two-decimal data) to rounding.
        assert!(
            (r.d_w_rpm.unwrap() - d.d_w_rpm.unwrap()).abs() < D_W_ROUNDING_TOL_RPM,
            "{}",
            r.date
        );
    }
    // α: 0.25° — the report's daily increments scatter by ±0.2° around ours (its inputs
    // were not exactly Table 1 and its daily elements are not printed; see module docs).
    const ALPHA_TOL_DEG: f64 = 0.25;
    let (e, d) = worst(&alpha);
    assert!(e < ALPHA_TOL_DEG, "α differs from Table 3 by {e}° on {d}");
    // δ: 0.03° — the same input differences, scaled by the smaller δ rates.
    const DELTA_TOL_DEG: f64 = 0.03;
    let (e, d) = worst(&delta);
    assert!(e < DELTA_TOL_DEG, "δ differs from Table 3 by {e}° on {d}");
    // θ: 0.03° — the pointing error is dominated by the record-to-record motion, which we
    // reproduce; the α scatter enters only through cos δ ≈ 0.15–0.2.
    const POINTING_TOL_DEG: f64 = 0.03;
    let (e, d) = worst(&theta);
    assert!(
        e < POINTING_TOL_DEG,
        "θ differs from Table 4 by {e}° on {d}"
    );
    // θ' with the Sun of Appendix B's convention (date + 1 day): 0.06° (our axis differs
    // by up to 0.05° on the sky; the low-precision Sun is good to 0.01°).
    const SUN_ASPECT_TOL_DEG: f64 = 0.06;
    let (e, d) = worst(&sun_b);
    assert!(
        e < SUN_ASPECT_TOL_DEG,
        "θ' (Sun at date + 1 d) differs from Table 3 by {e}° on {d}"
    );
    // The engine's θ' (Sun at 00:00 UTC of the date) is one day of solar motion away from
    // Table 3: up to ~0.25° for SCD1's geometry. Pinned, so a change of convention shows.
    const SUN_ASPECT_ONE_DAY_GAP_DEG: std::ops::Range<f64> = 0.15..0.3;
    let (e, d) = worst(&sun_0h);
    assert!(
        SUN_ASPECT_ONE_DAY_GAP_DEG.contains(&e),
        "engine θ' vs Table 3: worst {e}° on {d}"
    );

    // The report's statistics of θ (Table 4: 0.396485 ± 0.125633°). Recomputing them
    // from Table 4's own column shows they are over the 38 days 25/07..31/08 *without*
    // the first-day zero (with it: 0.3863 ± 0.1393), unlike Table 4's Δα, Δδ, ΔW and Table
    // 6's θ, which count the restart zeros (ERRATA 17). Ours over the same 38 days: 0.01°
    // (the θ match above, averaged).
    const STATS_TOL_DEG: f64 = 0.01;
    let values: Vec<f64> = theta.iter().map(|&(_, ours, _)| ours).collect();
    assert_eq!(values.len(), 38);
    let (mean, std) = report_style_stats(&values);
    assert!(
        (mean - 0.396485).abs() < STATS_TOL_DEG && (std - 0.125633).abs() < STATS_TOL_DEG,
        "θ = {mean} ± {std}"
    );
}

/// Seed 001 Tables 5 and 6 (SCD2, daily update, 2002-02-02..03-12; ERRATA 17 re-dating).
#[test]
fn val_seed001_as_published_scd2_daily_update_matches_tables_5_and_6() {
    let run = run(
        "SCD2",
        Mode::DailyUpdate,
        ModelKind::Seed001AsPublished,
        None,
        None,
    );
    check_invariants(&run);
    let t5: HashMap<NaiveDate, ValuesRow> = read::<ValuesRow>(T5)
        .into_iter()
        .filter_map(|r| Some((date(&r.row)?, r)))
        .collect();
    let t6: HashMap<NaiveDate, DiffRow> = read::<DiffRow>(T6)
        .into_iter()
        .filter_map(|r| Some((date(&r.row)?, r)))
        .collect();

    // Restart rows: the report prints the record itself (zeros in Table 6) on manoeuvre
    // days; we keep the prediction carried from the day before and leave it out of the
    // statistics. So those five rows are compared only for being flagged and excluded.
    let manoeuvres: Vec<NaiveDate> = run
        .rows
        .iter()
        .filter(|r| r.manoeuvre)
        .map(|r| r.date)
        .collect();
    assert_eq!(manoeuvres.len(), 5);
    assert_eq!(run.summary.manoeuvre_rows_excluded, 5);
    for d in &manoeuvres {
        let t = &t6[d];
        assert_eq!(
            (t.d_alpha_deg, t.d_delta_deg),
            (Some(0.0), Some(0.0)),
            "Table 6 zero restart row on {d}"
        );
    }

    let (mut alpha, mut delta, mut theta_vs_t6, mut sun_b) = (vec![], vec![], vec![], vec![]);
    for r in run.rows.iter().filter(|r| !r.manoeuvre) {
        let (v, d) = (&t5[&r.date], &t6[&r.date]);
        alpha.push((r.date, r.alpha_deg, v.alpha_deg.unwrap()));
        delta.push((r.date, r.delta_deg, v.delta_deg.unwrap()));
        if let Some(theirs) = d.pointing_error_deg {
            theta_vs_t6.push((r.date, r.pointing_error_deg.unwrap(), theirs));
        }
        if let Some(theirs) = v.sun_aspect_deg {
            sun_b.push((r.date, sun_aspect_appendix_b_convention_deg(r), theirs));
        }
    }
    // α: 0.04° (daily increments of SCD2 are ~10× smaller than SCD1's; element
    // differences only).
    const ALPHA_TOL_DEG: f64 = 0.04;
    let (e, d) = worst(&alpha);
    assert!(e < ALPHA_TOL_DEG, "α differs from Table 5 by {e}° on {d}");
    // δ: 0.13° — ERRATA 17: the report started each day from two-decimal δ up to 0.129°
    // away from Table 2, and daily update starts from the record.
    const DELTA_TOL_DEG: f64 = 0.13;
    let (e, d) = worst(&delta);
    assert!(e < DELTA_TOL_DEG, "δ differs from Table 5 by {e}° on {d}");
    // θ against Table 6: 0.12° — the same δ inputs: Table 6's θ is between the report's
    // prediction and its own two-decimal record δ (e.g. 2002-02-26: θ(Table 5 axis, Table 2
    // record) = 0.16° but Table 6 prints 0.2425°).
    const POINTING_TOL_DEG: f64 = 0.12;
    let (e, d) = worst(&theta_vs_t6);
    assert!(
        e < POINTING_TOL_DEG,
        "θ differs from Table 6 by {e}° on {d}"
    );
    // θ' with the Sun of Appendix B's convention: 0.15° (δ inputs again).
    const SUN_ASPECT_TOL_DEG: f64 = 0.15;
    let (e, d) = worst(&sun_b);
    assert!(
        e < SUN_ASPECT_TOL_DEG,
        "θ' (Sun at date + 1 d) differs from Table 5 by {e}° on {d}"
    );

    // Table 6's θ statistics 0.1462833 ± 0.1469357°, recomputed the report's way (first
    // day and manoeuvre days as zeros, 02-01..03-11) from our θ: 0.02° (the δ-input
    // differences above, averaged over 39 rows).
    let mut values = vec![0.0];
    for r in &run.rows {
        if t6[&r.date].pointing_error_deg.is_some() {
            values.push(if r.manoeuvre {
                0.0
            } else {
                r.pointing_error_deg.unwrap()
            });
        }
    }
    const STATS_TOL_DEG: f64 = 0.02;
    assert_eq!(values.len(), 39);
    let (mean, std) = report_style_stats(&values);
    assert!(
        (mean - 0.1462833).abs() < STATS_TOL_DEG && (std - 0.1469357).abs() < STATS_TOL_DEG,
        "θ = {mean} ± {std}"
    );

    // ΔW: W is the previous record's (ΔW ≡ 0, ERRATA 13), so ΔW is the record-to-record
    // change, as in Table 6 (off restart rows).
    for r in run.rows.iter().filter(|r| !r.manoeuvre) {
        let theirs = t6[&r.date].d_w_rpm.unwrap();
        assert!(
            (r.d_w_rpm.unwrap() - theirs).abs() < D_W_ROUNDING_TOL_RPM,
            "ΔW on {}: {:?} vs {theirs}",
            r.date,
            r.d_w_rpm
        );
    }
}

/// Seed 001 Tables 12 and 14, period C: a no-update arc over SCD2 2002-02-01..03
/// (printed as 24–26/07/1993, ERRATA 17).
#[test]
fn val_no_update_arc_scd2_period_c_matches_tables_12_and_14() {
    let t12: Vec<ValuesRow> = read::<ValuesRow>(T12)
        .into_iter()
        .filter(|r| r.period.as_deref() == Some("C"))
        .collect();
    let t14: Vec<DiffRow> = read::<DiffRow>(T14)
        .into_iter()
        .filter(|r| r.period.as_deref() == Some("C"))
        .collect();
    for model in [ModelKind::Seed001AsPublished, ModelKind::Seed001] {
        let run = run(
            "SCD2",
            Mode::NoUpdate,
            model,
            Some("2002-02-01"),
            Some("2002-02-03"),
        );
        check_invariants(&run);
        assert_eq!(run.rows.len(), 2);
        let mut ours_theta = vec![0.0]; // the report's zero row for the arc's first day
        for r in &run.rows {
            let v = t12.iter().find(|t| date(&t.row) == Some(r.date)).unwrap();
            let d = t14.iter().find(|t| date(&t.row) == Some(r.date)).unwrap();
            // α, δ against Table 12: 0.05° and 0.03°. As-published: SCD2's daily increments
            // are only ~0.02 °/day and their sign follows cos ω and Ω − α, so our
            // J2-derived daily elements (propagated back 39 days from seed 000's 2002-03-12
            // set) shift them by up to ~0.02 °/day (day 1: −0.013° printed, +0.015° ours).
            // seed001: the report's aerodynamic drift itself, ≤ 0.02° over period C.
            const ALPHA_TOL_DEG: f64 = 0.05;
            const DELTA_TOL_DEG: f64 = 0.03;
            assert!(
                (r.alpha_deg - v.alpha_deg.unwrap()).abs() < ALPHA_TOL_DEG,
                "{model} α {} {:?}",
                r.date,
                r.alpha_deg
            );
            assert!(
                (r.delta_deg - v.delta_deg.unwrap()).abs() < DELTA_TOL_DEG,
                "{model} δ {} {:?}",
                r.date,
                r.delta_deg
            );
            // Δα, Δδ, θ against Table 14: 0.05° + 0.03° — Table 14 differences the report's
            // prediction with its two-decimal δ records (62.98 for Table 2's 62.9499 on
            // 02-02: ERRATA 17), not with Table 2.
            const DIFF_TOL_DEG: f64 = 0.08; // α's 0.05° + δ's 0.03°
            let tol = DIFF_TOL_DEG;
            assert!(
                (r.d_alpha_deg.unwrap() - d.d_alpha_deg.unwrap()).abs() < tol,
                "{model} Δα {}",
                r.date
            );
            assert!(
                (r.d_delta_deg.unwrap() - d.d_delta_deg.unwrap()).abs() < tol,
                "{model} Δδ {}",
                r.date
            );
            assert!(
                (r.pointing_error_deg.unwrap() - d.pointing_error_deg.unwrap()).abs() < tol,
                "{model} θ {}",
                r.date
            );
            // θ' (Sun of Appendix B's convention): 0.05° (our axis within 0.03°, Sun 0.01°).
            let sun = sun_aspect_appendix_b_convention_deg(r);
            assert!(
                (sun - v.sun_aspect_deg.unwrap()).abs() < PERIOD_C_SUN_ASPECT_TOL_DEG,
                "{model} θ' {} {sun}",
                r.date
            );
            ours_theta.push(r.pointing_error_deg.unwrap());
        }
        // Period C's statistics (Table 14: θ = 0.2477476 ± 0.2457376°), the report's way
        // (first-day zero included: 3 rows): 0.04° (the θ tolerance above, averaged).
        const STATS_TOL_DEG: f64 = 0.04;
        let (mean, std) = report_style_stats(&ours_theta);
        assert!(
            (mean - 0.2477476).abs() < STATS_TOL_DEG && (std - 0.2457376).abs() < STATS_TOL_DEG,
            "{model} θ = {mean} ± {std}"
        );
        // No-update: the arc never restarts from a record, so the second day's prediction
        // is not the first day's record propagated (daily update would be).
        assert_ne!(run.rows[1].alpha_deg, run.rows[0].rec_alpha_deg.unwrap());
    }
}

/// The corrected model: with real drag strengths (ERRATA 16) the aerodynamic torque moves
/// the axis by ~10⁻⁴ °/day, so a daily-update prediction stays within 0.005° of the
/// previous record, and W does not change (me along the spin axis).
#[test]
fn val_seed001_corrected_drift_is_tiny() {
    // ~10⁻⁴ °/day: below 0.005° a day, but not zero (the torque acts).
    const MAX_DAILY_MOTION_DEG: f64 = 0.005;
    const MIN_DAILY_MOTION_DEG: f64 = 1e-7;
    // me along the spin axis: no spin-rate change beyond round-off.
    const W_UNCHANGED_TOL_RPM: f64 = 1e-9;
    for sat in ["SCD1", "SCD2"] {
        let run = run(sat, Mode::DailyUpdate, ModelKind::Seed001, None, None);
        check_invariants(&run);
        let records = spinaxis::bundled::records(sat).unwrap();
        let mut max_motion: f64 = 0.0;
        for (r, prev) in run.rows.iter().zip(&records) {
            let moved = pointing_error_rad(
                r.alpha_deg.to_radians(),
                r.delta_deg.to_radians(),
                prev.alpha_deg.to_radians(),
                prev.delta_deg.to_radians(),
            )
            .to_degrees();
            max_motion = max_motion.max(moved);
            assert!((r.w_rpm - prev.w_rpm).abs() < W_UNCHANGED_TOL_RPM);
        }
        assert!(
            max_motion < MAX_DAILY_MOTION_DEG && max_motion > MIN_DAILY_MOTION_DEG,
            "{sat}: max daily motion {max_motion}°"
        );
        assert!(
            run.metadata
                .notes
                .iter()
                .any(|n| n.contains("extrapolated")),
            "SCD orbits reach above 750 km"
        );
    }
}

const T7: &str = include_str!("../../data/validation/table07_scd1_no_update_jul.csv");
const T9: &str = include_str!("../../data/validation/table09_scd1_no_update_aug.csv");

/// Seed 001 Tables 7 and 9: SCD1 no-update arcs 1993-07-24..26 and 08-24..27.
///
/// Only the first day of each arc is reproduced to the daily-update tolerance (it is the
/// same computation as Table 3's row). From the second day on the report's increments
/// stay close to the first day's (07-26: +0.028° in α, +0.013° in δ after +0.023°,
/// +0.014°; 08-25..27: −0.47°, −0.41°, −0.32°), whereas ours follow the J2 drift of Ω
/// and ω through the arc (07-26: −0.031°, −0.013°; 08-25..27: −0.39°, −0.30°, −0.19°),
/// as the report's own daily-update rows for the same days do (Table 3: −0.47°, −0.33°,
/// −0.18°). Freezing Ω, ω at the arc start (a one-off Python check of eq. 42 as printed)
/// gives α = 283.07°, 282.65°, 282.22° for 08-25..27 — close to the report's 283.03°,
/// 282.61°, 282.29° — but not its δ (79.207° falling, where the report's rises back to
/// 79.213°): the report's no-update runs treated Ω, ω in a way its text does not state.
/// We keep the physics of §3.7.3 (Ω, ω propagated by J2) and pin our values instead.
#[test]
fn val_no_update_scd1_arcs_against_tables_7_and_9_first_day_then_pinned() {
    for (table, from, to, pinned) in [
        (T7, "1993-07-24", "1993-07-26", [(234.0756, 77.2914)]),
        (T9, "1993-08-24", "1993-08-27", [(282.6217, 79.2139)]),
    ] {
        let run = run(
            "SCD1",
            Mode::NoUpdate,
            ModelKind::Seed001AsPublished,
            Some(from),
            Some(to),
        );
        check_invariants(&run);
        let t: Vec<ValuesRow> = read(table);
        let first = &run.rows[0];
        let t_first = t.iter().find(|r| date(&r.row) == Some(first.date)).unwrap();
        // Day 1: the daily-update tolerances of Table 3 (α 0.25°, δ 0.03°).
        const DAY1_ALPHA_TOL_DEG: f64 = 0.25;
        const DAY1_DELTA_TOL_DEG: f64 = 0.03;
        assert!(
            (first.alpha_deg - t_first.alpha_deg.unwrap()).abs() < DAY1_ALPHA_TOL_DEG,
            "{from}: α {}",
            first.alpha_deg
        );
        assert!(
            (first.delta_deg - t_first.delta_deg.unwrap()).abs() < DAY1_DELTA_TOL_DEG,
            "{from}: δ {}",
            first.delta_deg
        );
        // The arc's last day: our value, pinned to 1e-3° (regression), and the documented
        // gap to the report (below 0.35° in α, 0.04° in δ).
        let last = run.rows.last().unwrap();
        let t_last = t.iter().find(|r| date(&r.row) == Some(last.date)).unwrap();
        const PINNED_TOL_DEG: f64 = 1e-3;
        const LAST_DAY_ALPHA_GAP_DEG: f64 = 0.35;
        const LAST_DAY_DELTA_GAP_DEG: f64 = 0.04;
        let (alpha, delta) = pinned[0];
        assert!(
            (last.alpha_deg - alpha).abs() < PINNED_TOL_DEG
                && (last.delta_deg - delta).abs() < PINNED_TOL_DEG,
            "{from}: {last:?}"
        );
        assert!((last.alpha_deg - t_last.alpha_deg.unwrap()).abs() < LAST_DAY_ALPHA_GAP_DEG);
        assert!((last.delta_deg - t_last.delta_deg.unwrap()).abs() < LAST_DAY_DELTA_GAP_DEG);
        // Both the report's and our pointing error grow along the arc.
        let th: Vec<f64> = run
            .rows
            .iter()
            .map(|r| r.pointing_error_deg.unwrap())
            .collect();
        assert!(th.windows(2).all(|w| w[1] > w[0]), "{th:?}");
    }
}
