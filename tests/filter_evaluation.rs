//! The sequential estimator (`filter`) on the bundled records, beside `combined` and the
//! baselines every evaluation adds (`persistence`, `trend`), every prediction made from
//! `History::strictly_before` its first scored day.
//!
//! Slow in a debug build (the filter runs every hyperparameter candidate over each
//! satellite's records three times, once per mode); run with
//! `cargo test --release --test filter_evaluation -- --ignored --nocapture`.

use chrono::NaiveDate;
use spinaxis::domain::DailyRecord;
use spinaxis::estimate::filter::FilterPredictor;
use spinaxis::estimate::{FitConfig, SatelliteModel};
use spinaxis::evaluate::evaluate;
use spinaxis::evaluate::uncertainty::score_uncertainty;
use spinaxis::model::{Combined, Predictor};
use spinaxis::physics::igrf::{IGRF_MAX_DEGREE, IgrfModel};
use spinaxis::predict::Mode;

fn setup(name: &str) -> (Vec<DailyRecord>, SatelliteModel) {
    let sat = spinaxis::bundled::satellite(name).unwrap();
    let records = spinaxis::bundled::records(name).unwrap();
    let model =
        SatelliteModel::from_satellite(&sat, IgrfModel::bundled().unwrap(), IGRF_MAX_DEGREE)
            .unwrap();
    (records, model)
}

/// The arcs between manoeuvres: (first record, last record) dates.
fn arcs(records: &[DailyRecord]) -> Vec<(NaiveDate, NaiveDate)> {
    let mut out: Vec<(NaiveDate, NaiveDate)> = Vec::new();
    for r in records {
        match out.last_mut() {
            Some(a) if !r.attitude_manoeuvre => a.1 = r.date,
            _ => out.push((r.date, r.date)),
        }
    }
    out
}

/// Daily-update targets (1-day lead): θ̄ (deg) by satellite and mean |ΔW| (rpm).
const DAILY_POINTING_TARGET_DEG: [(&str, f64); 2] = [("SCD1", 0.065), ("SCD2", 0.050)];
const DAILY_D_W_TARGET_RPM: f64 = 0.015;
/// The 90 % regions must hold this fraction of the scored days at leads 1, 3 and 7.
const COVERAGE_90_RANGE: (f64, f64) = (0.80, 0.97);
const COVERAGE_LEADS: [i64; 3] = [1, 3, 7];
/// Forecast comparisons count at leads with at least this many scored days.
const MIN_SCORED_DAYS: usize = 10;
/// No-update arcs are compared with persistence when at least this many earlier record
/// pairs exist.
const MIN_EARLIER_PAIRS: usize = 3;

#[test]
#[ignore = "release build: a few minutes; `cargo test --release --test filter_evaluation -- --ignored --nocapture`"]
fn filter_on_the_bundled_records() {
    let mut unmet: Vec<String> = Vec::new();
    for name in ["SCD1", "SCD2"] {
        let (records, model) = setup(name);
        let (from, to) = (records[0].date, records[records.len() - 1].date);
        let combined = Combined {
            model: model.clone(),
            config: FitConfig::default(),
        };
        let t0 = std::time::Instant::now();
        // One filter for every mode and arc: its passes are causal and are extended or
        // read back for each history, so the figures equal those of a fresh filter per run.
        let filter = FilterPredictor::new(model.clone());
        for (mode, label) in [
            (Mode::Forecast, "forecast 7"),
            (Mode::DailyUpdate, "daily-update"),
        ] {
            let predictors: Vec<&dyn Predictor> = vec![&filter, &combined];
            let e = evaluate(
                name,
                &predictors,
                &records,
                mode,
                7,
                from,
                to,
                &spinaxis::work::Work::new(),
            )
            .unwrap();
            println!("{name} {label}: mean θ (deg) / mean |ΔW| (rpm) by lead");
            for (m, ev) in &e.models {
                let cells: Vec<String> = ev
                    .by_lead_day
                    .iter()
                    .map(|l| {
                        format!(
                            "L{} n{} {:.3}/{:.3}",
                            l.lead_days, l.n, l.pointing_error_deg, l.d_w_rpm
                        )
                    })
                    .collect();
                println!("  {m:<12} {}", cells.join("  "));
            }
            let f = &e.models["filter"];
            match mode {
                Mode::Forecast => {
                    for l in f.by_lead_day.iter().filter(|l| l.n >= MIN_SCORED_DAYS) {
                        for other in ["trend", "combined"] {
                            let Some(o) = e.models[other]
                                .by_lead_day
                                .iter()
                                .find(|x| x.lead_days == l.lead_days)
                            else {
                                continue;
                            };
                            if l.pointing_error_deg >= o.pointing_error_deg {
                                unmet.push(format!(
                                    "{name} forecast lead {}: filter θ̄ {:.3}° not below {other} {:.3}°",
                                    l.lead_days, l.pointing_error_deg, o.pointing_error_deg
                                ));
                            }
                            if l.d_w_rpm > o.d_w_rpm {
                                unmet.push(format!(
                                    "{name} forecast lead {}: filter |ΔW| {:.3} rpm above {other} {:.3}",
                                    l.lead_days, l.d_w_rpm, o.d_w_rpm
                                ));
                            }
                        }
                    }
                }
                _ => {
                    let target = DAILY_POINTING_TARGET_DEG
                        .iter()
                        .find(|(n, _)| *n == name)
                        .map(|(_, t)| *t)
                        .unwrap();
                    if f.mean_pointing_error_deg > target {
                        unmet.push(format!(
                            "{name} daily-update θ̄ {:.3}° above {target}°",
                            f.mean_pointing_error_deg
                        ));
                    }
                    if f.mean_abs_d_w_rpm > DAILY_D_W_TARGET_RPM {
                        unmet.push(format!(
                            "{name} daily-update |ΔW| {:.3} rpm above {DAILY_D_W_TARGET_RPM}",
                            f.mean_abs_d_w_rpm
                        ));
                    }
                }
            }
            let u = score_uncertainty(
                &filter,
                &records,
                mode,
                7,
                from,
                to,
                &spinaxis::work::Work::new(),
            )
            .unwrap();
            println!("  filter uncertainty: lead n axis68 axis90 W68 W90 cone90° σW lpd");
            for l in &u {
                println!(
                    "    {} {} {:.2} {:.2} {:.2} {:.2} {:.3} {:.4} {:.2}",
                    l.lead_days,
                    l.n,
                    l.axis_inside_68,
                    l.axis_inside_90,
                    l.w_inside_68,
                    l.w_inside_90,
                    l.mean_cone_90_deg,
                    l.mean_sigma_w_rpm,
                    l.mean_log_density
                );
                if mode == Mode::Forecast
                    && COVERAGE_LEADS.contains(&l.lead_days)
                    && !(COVERAGE_90_RANGE.0..=COVERAGE_90_RANGE.1).contains(&l.axis_inside_90)
                {
                    unmet.push(format!(
                        "{name} lead {}: 90 % cone holds {:.2} of {} days",
                        l.lead_days, l.axis_inside_90, l.n
                    ));
                }
            }
        }
        // What the filter chose, from a few starts (the run's metadata carries it).
        for i in (2..records.len()).step_by(8) {
            let history = spinaxis::estimate::History::strictly_before(&records, records[i].date);
            let p = filter
                .forecast(&history, &[records[i].date], &spinaxis::work::Work::new())
                .unwrap();
            let (h, c) = (p.selection.hyperparameters, &p.selection.calibration);
            println!(
                "  from {}: τ {} d, σ⊥ {}°/d, σ_z {} rpm/d per √d, noise × {}; axis + σ² with σ = {:.4?}°, W + σ² with σ = {:.4?} rpm ({} samples)",
                p.start.date,
                h.correlation_time_days,
                h.transverse_sigma_deg_per_day,
                h.axial_sigma_rpm_per_day,
                h.measurement_noise_scale,
                c.axis
                    .by_lead
                    .iter()
                    .map(|v| v.sqrt().to_degrees())
                    .collect::<Vec<_>>(),
                c.spin_rate
                    .by_lead
                    .iter()
                    .map(|v| v.sqrt())
                    .collect::<Vec<_>>(),
                c.axis.samples
            );
        }
        println!(
            "{name} no-update arcs: mean θ over the arc (deg): filter / combined / trend / persistence"
        );
        for (a, b) in arcs(&records) {
            if a == b {
                continue;
            }
            let pairs_before = records
                .windows(2)
                .filter(|w| w[1].date < a && !w[1].attitude_manoeuvre)
                .count();
            let predictors: Vec<&dyn Predictor> = vec![&filter, &combined];
            let e = evaluate(
                name,
                &predictors,
                &records,
                Mode::NoUpdate,
                7,
                a,
                b,
                &spinaxis::work::Work::new(),
            )
            .unwrap();
            let m = |k: &str| e.models[k].mean_pointing_error_deg;
            println!(
                "  {a} → {b} ({pairs_before} earlier pairs): {:.3} / {:.3} / {:.3} / {:.3}",
                m("filter"),
                m("combined"),
                m("trend"),
                m("persistence")
            );
            if pairs_before >= MIN_EARLIER_PAIRS && m("filter") >= m("persistence") {
                unmet.push(format!(
                    "{name} no-update {a} → {b}: filter {:.3}° not below persistence {:.3}°",
                    m("filter"),
                    m("persistence")
                ));
            }
        }
        println!("{name}: {:.1} s", t0.elapsed().as_secs_f64());
    }
    println!("targets not met: {}", unmet.len());
    for u in &unmet {
        println!("  ✘ {u}");
    }
    assert!(unmet.is_empty(), "targets not met:\n{}", unmet.join("\n"));
}

/// The daily-update spin-rate errors day by day: the filter beside `trend` and `combined`,
/// with the hyperparameters the filter chose for that day and its estimates of P and of
/// the axial unmodelled torque b_z (as the spin-rate change it causes, rpm/day).
#[test]
#[ignore = "release build; `cargo test --release --test filter_evaluation filter_spin_rate_by_day -- --ignored --nocapture`"]
fn filter_spin_rate_by_day() {
    for name in ["SCD1", "SCD2"] {
        let (records, model) = setup(name);
        let (from, to) = (records[0].date, records[records.len() - 1].date);
        let combined = Combined {
            model: model.clone(),
            config: FitConfig::default(),
        };
        let filter = FilterPredictor::new(model.clone());
        let predictors: Vec<&dyn Predictor> = vec![&filter, &combined];
        let e = evaluate(
            name,
            &predictors,
            &records,
            Mode::DailyUpdate,
            7,
            from,
            to,
            &spinaxis::work::Work::new(),
        )
        .unwrap();
        let days = |m: &str| -> Vec<(NaiveDate, f64)> {
            e.models[m]
                .arcs
                .iter()
                .flat_map(|a| a.days.iter().map(|d| (d.date, d.d_w_rpm)))
                .collect()
        };
        let (f, t, c) = (days("filter"), days("trend"), days("combined"));
        let rpm_per_day = 86_400.0 / model.inertia_kg_m2[2] / spinaxis::units::RAD_S_PER_RPM;
        println!(
            "{name} daily-update ΔW (rpm): date filter trend combined | τ σ⊥ σ_z s | P b_z(rpm/d) σ_W"
        );
        for (i, (d, fw)) in f.iter().enumerate() {
            let tw = t.iter().find(|x| x.0 == *d).map_or(f64::NAN, |x| x.1);
            let cw = c.iter().find(|x| x.0 == *d).map_or(f64::NAN, |x| x.1);
            let history = spinaxis::estimate::History::strictly_before(&records, *d);
            let p = filter
                .forecast(&history, &[*d], &spinaxis::work::Work::new())
                .unwrap();
            let h = p.selection.hyperparameters;
            let est = spinaxis::estimate::filter::parameter_estimates(&p.start);
            println!(
                "  {i:2} {d} {fw:+.3} {tw:+.3} {cw:+.3} | {} {} {} {} | {:.1} {:+.3} {:.3}",
                h.correlation_time_days,
                h.transverse_sigma_deg_per_day,
                h.axial_sigma_rpm_per_day,
                h.measurement_noise_scale,
                est[1].value,
                est[5].value * rpm_per_day,
                p.states[0].w_var_rpm2.sqrt()
            );
        }
        let mean =
            |v: &[(NaiveDate, f64)]| v.iter().map(|x| x.1.abs()).sum::<f64>() / v.len() as f64;
        println!(
            "  mean |ΔW|: filter {:.4} trend {:.4} combined {:.4}",
            mean(&f),
            mean(&t),
            mean(&c)
        );
    }
}
