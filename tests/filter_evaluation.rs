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
use spinaxis::units::rpm_from_rad_s;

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
            // Every model predicts every bundled day: the scores below are on all of them.
            assert!(e.left_out.is_empty(), "{name} {label}: {:?}", e.left_out);
            println!("{name} {label}: mean θ (deg) / mean |ΔW| (rpm) by lead");
            for (m, ev) in &e.models {
                let cells: Vec<String> = ev
                    .by_lead_day
                    .iter()
                    .map(|l| {
                        format!(
                            "L{} n{} {:.3}/{:.3}",
                            l.lead_days, l.n, l.pointing_error_deg, l.mean_abs_d_w_rpm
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
                            if l.mean_abs_d_w_rpm > o.mean_abs_d_w_rpm {
                                unmet.push(format!(
                                    "{name} forecast lead {}: filter |ΔW| {:.3} rpm above {other} {:.3}",
                                    l.lead_days, l.mean_abs_d_w_rpm, o.mean_abs_d_w_rpm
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
                &Default::default(),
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
                if mode == Mode::Forecast && COVERAGE_LEADS.contains(&l.lead_days) {
                    // Both 90 % regions of a row: the axis cone and the W interval.
                    for (region, inside) in
                        [("cone", l.axis_inside_90), ("W interval", l.w_inside_90)]
                    {
                        if !(COVERAGE_90_RANGE.0..=COVERAGE_90_RANGE.1).contains(&inside) {
                            unmet.push(format!(
                                "{name} lead {}: 90 % {region} holds {inside:.2} of {} days",
                                l.lead_days, l.n
                            ));
                        }
                    }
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

/// Which restart a manoeuvre record gets in [`pass_with_restart`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Restart {
    /// `Filter::process` as it is.
    AsFilter,
    /// As the filter, but the unmodelled torques keep their means and covariance.
    KeepTorques,
    /// As the filter, but only m_z's variance is widened (a coil can magnetise the body;
    /// the eddy coefficient and the centre of pressure are fixed by the structure).
    WidenDipoleOnly,
    /// Both of the above.
    KeepTorquesWidenDipoleOnly,
    /// As the filter, but the axial level keeps its mean and variance (the transverse
    /// torques restart): the spin-down the records showed before the manoeuvre goes on.
    KeepAxialLevel,
    /// As the filter, but the axial level is set from the spin rate's change across the
    /// manoeuvre: the level before it plus the step that explains the record's W
    /// innovation over the gap (the spin-down the manoeuvre's record already shows).
    AxialStepAtManoeuvre,
    /// A fresh start: parameters at their prior (what a new satellite would get).
    Prior,
}

/// One candidate's pass over `records` (the state after each) with the restart `restart`
/// at manoeuvre records.
fn pass_with_restart(
    f: &spinaxis::estimate::filter::Filter<'_>,
    records: &[DailyRecord],
    restart: Restart,
) -> Vec<spinaxis::estimate::filter::FilterState> {
    let mut s = f.initial(&records[0]);
    let mut out = vec![s.clone()];
    for (i, r) in records.iter().enumerate().skip(1) {
        let predicted = f.predict_to(&s, r.date).unwrap();
        let (mut next, _) = f.process(predicted.clone(), r);
        if r.attitude_manoeuvre {
            let keep_torques = matches!(
                restart,
                Restart::KeepTorques | Restart::KeepTorquesWidenDipoleOnly
            );
            let dipole_only = matches!(
                restart,
                Restart::WidenDipoleOnly | Restart::KeepTorquesWidenDipoleOnly
            );
            if keep_torques {
                for j in 0..3 {
                    next.parameters[3 + j] = predicted.parameters[3 + j];
                    for k in 0..3 {
                        next.covariance[(6 + j, 6 + k)] = predicted.covariance[(6 + j, 6 + k)];
                    }
                }
            }
            if restart == Restart::AxialStepAtManoeuvre {
                let gap_s = (r.date - records[i - 1].date).num_days().max(1) as f64
                    * spinaxis::physics::time::SECONDS_PER_DAY;
                // ∂W/∂b_z over the gap: a constant axial torque changes W by N Δt / I_z.
                let w_rad_s_per_level =
                    spinaxis::estimate::filter::propagation::PARAMETER_SCALES[5] * gap_s
                        / f.model.inertia_kg_m2[2];
                let recorded_w_rad_s = r.w_rpm * spinaxis::units::RAD_S_PER_RPM;
                let innovation_w_rad_s = recorded_w_rad_s - predicted.spin.spin_rate_rad_s;
                let step_level_scaled = innovation_w_rad_s / w_rad_s_per_level;
                next.parameters[5] = predicted.parameters[5] + step_level_scaled;
                // The step's variance is its maximum-likelihood value from the one
                // innovation (the square of the step), as the filter's gated steps take it.
                next.covariance[(8, 8)] =
                    predicted.covariance[(8, 8)] + step_level_scaled * step_level_scaled;
            }
            if restart == Restart::KeepAxialLevel {
                next.parameters[5] = predicted.parameters[5];
                next.covariance[(8, 8)] = predicted.covariance[(8, 8)];
            }
            if dipole_only {
                // P and κ keep their pre-manoeuvre variance (their widening undone).
                for i in [4, 5] {
                    next.covariance[(i, i)] = predicted.covariance[(i, i)];
                }
            }
            if restart == Restart::Prior {
                let fresh = f.initial(r);
                next.parameters = fresh.parameters;
                next.covariance = fresh.covariance;
            }
        }
        s = next.clone();
        out.push(next);
    }
    out
}

/// Mean pointing error θ (deg) of a forecast over the records of an arc, day by day.
fn arc_mean_theta_deg(
    forecast: &[spinaxis::estimate::filter::ForecastState],
    arc: &[DailyRecord],
) -> f64 {
    forecast
        .iter()
        .zip(arc)
        .map(|(s, r)| theta_deg(s.alpha_rad, s.delta_rad, r))
        .sum::<f64>()
        / arc.len() as f64
}

fn theta_deg(alpha_rad: f64, delta_rad: f64, r: &DailyRecord) -> f64 {
    spinaxis::physics::frames::angle_between_rad(
        &spinaxis::physics::frames::unit_vector_from_ra_dec(alpha_rad, delta_rad),
        &spinaxis::physics::frames::unit_vector_from_ra_dec(
            r.alpha_deg.to_radians(),
            r.delta_deg.to_radians(),
        ),
    )
    .to_degrees()
}

#[test]
#[ignore = "diagnoses the SCD2 no-update arcs (release build, a few minutes): `cargo test --release --test filter_evaluation measure_no_update_arcs_after_manoeuvres -- --ignored --nocapture`"]
fn measure_no_update_arcs_after_manoeuvres() {
    use spinaxis::estimate::History;
    use spinaxis::estimate::filter::{Filter, FilterState, parameter_estimates};
    let (records, model) = setup("SCD2");
    let filter = FilterPredictor::new(model.clone());
    let work = spinaxis::work::Work::new();
    let day = chrono::Duration::days(1);
    let fmt_est = |s: &FilterState| {
        parameter_estimates(s)
            .iter()
            .map(|e| format!("{} {:.3e} ± {:.1e}", e.name, e.value, e.standard_error))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for (a, b) in arcs(&records) {
        if a == b {
            continue;
        }
        let i0 = records.iter().position(|r| r.date == a).unwrap();
        let i1 = records.iter().position(|r| r.date == b).unwrap();
        let arc = &records[i0 + 1..=i1];
        let dates: Vec<NaiveDate> = arc.iter().map(|r| r.date).collect();
        let p = filter
            .forecast(&History::strictly_before(&records, a + day), &dates, &work)
            .unwrap();
        let h = p.selection.hyperparameters;
        println!(
            "arc {a} → {b}: start τ {} d σ⊥ {} σ_z {} noise × {}; {}",
            h.correlation_time_days,
            h.transverse_sigma_deg_per_day,
            h.axial_sigma_rpm_per_day,
            h.measurement_noise_scale,
            fmt_est(&p.start)
        );
        if i0 > 0 {
            // The state after the record before the manoeuvre (its torques are what the
            // restart sets to zero).
            let q = filter
                .forecast(&History::strictly_before(&records, a), &[a], &work)
                .unwrap();
            println!(
                "  before the manoeuvre ({}): {}",
                q.start.date,
                fmt_est(&q.start)
            );
        }
        let r0 = &records[i0];
        let mut sum = (0.0, 0.0);
        for (s, r) in p.states.iter().zip(arc) {
            let days = (r.date - a).num_days() as f64;
            let cd = r0.delta_deg.to_radians().cos();
            let th = theta_deg(s.alpha_rad, s.delta_rad, r);
            let tp = theta_deg(r0.alpha_deg.to_radians(), r0.delta_deg.to_radians(), r);
            sum.0 += th;
            sum.1 += tp;
            println!(
                "  {}: drift per day predicted (Δα cos δ, Δδ) = ({:+.3}, {:+.3})°, recorded ({:+.3}, {:+.3})°; θ filter {th:.3}°, persistence {tp:.3}°",
                r.date,
                (s.alpha_rad.to_degrees() - r0.alpha_deg) * cd / days,
                (s.delta_rad.to_degrees() - r0.delta_deg) / days,
                (r.alpha_deg - r0.alpha_deg) * cd / days,
                (r.delta_deg - r0.delta_deg) / days,
            );
        }
        let n = arc.len() as f64;
        println!(
            "  arc mean θ: filter {:.3}°, persistence {:.3}°",
            sum.0 / n,
            sum.1 / n
        );
        // Evidence only (never scored): the filter's estimate at the arc's end, i.e.
        // parameters knowing the arc's own records, re-predicting the arc from its first
        // record — with the torques at zero and with the end's torques.
        let e = filter
            .forecast(
                &History::strictly_before(&records, b + day),
                &[b + day],
                &work,
            )
            .unwrap();
        let f = Filter {
            model: &model,
            prior: filter.prior,
            hyper: e.selection.hyperparameters,
        };
        println!("  at the arc's end ({b}): {}", fmt_est(&e.start));
        for (label, keep) in [("torques 0", false), ("torques of the end", true)] {
            let mut s0 = f.initial(r0);
            for k in 0..6 {
                if k < 3 || keep {
                    s0.parameters[k] = e.start.parameters[k];
                }
            }
            let fc = f.forecast(&s0, &dates).unwrap();
            let m = arc_mean_theta_deg(&fc, arc);
            println!("  the arc re-predicted with the end's parameters, {label}: mean θ {m:.3}°");
        }
        // And the best the model does with constant torques: the filter from the prior at
        // the arc's first record with constant unknown unmodelled torques (τ = 1e5 d, σ
        // 0.1°/day and 0.1 rpm/day a priori: a recursive least-squares fit of m_z, P, κ, b
        // to the arc's own records), re-predicting the arc from its first record.
        let constant = Filter {
            model: &model,
            prior: filter.prior,
            hyper: spinaxis::estimate::filter::Hyperparameters {
                correlation_time_days: 1e5,
                transverse_sigma_deg_per_day: 0.1,
                axial_sigma_rpm_per_day: 0.1,
                measurement_noise_scale: 1.0,
            },
        };
        let s0 = constant.initial(r0);
        let fit = constant.run_from(s0.clone(), arc, &|| Ok(())).unwrap();
        let end = &fit.last().unwrap().0;
        let mut s1 = s0.clone();
        s1.parameters = end.parameters;
        let fc = constant.forecast(&s1, &dates).unwrap();
        let m = arc_mean_theta_deg(&fc, arc);
        println!(
            "  constant m_z, P, κ, b fitted to the arc's records ({}), re-predicting the arc: mean θ {m:.3}°",
            fmt_est(end)
        );
    }
}

#[test]
#[ignore = "the SCD2 no-update arcs under other manoeuvre restarts (release build, a few minutes): `cargo test --release --test filter_evaluation measure_manoeuvre_restart_variants -- --ignored --nocapture`"]
fn measure_manoeuvre_restart_variants() {
    use spinaxis::estimate::filter::{Filter, FilterState, HyperparameterGrid};
    let (records, model) = setup("SCD2");
    let filter = FilterPredictor::new(model.clone());
    // Every candidate's pass with each restart, the candidate of the best likelihood of
    // the records up to each arc's first record, its no-update arc.
    let candidates = HyperparameterGrid::default().candidates();
    let grid = HyperparameterGrid::default();
    for restart in [
        Restart::AsFilter,
        Restart::KeepTorques,
        Restart::WidenDipoleOnly,
        Restart::KeepTorquesWidenDipoleOnly,
        Restart::KeepAxialLevel,
        Restart::AxialStepAtManoeuvre,
        Restart::Prior,
    ] {
        let passes: Vec<Vec<FilterState>> = candidates
            .iter()
            .map(|h| {
                let f = Filter {
                    model: &model,
                    prior: filter.prior,
                    hyper: *h,
                };
                pass_with_restart(&f, &records, restart)
            })
            .collect();
        let mut cells = Vec::new();
        let mut first_day_d_w = Vec::new();
        for (a, b) in arcs(&records) {
            if a == b {
                continue;
            }
            let i0 = records.iter().position(|r| r.date == a).unwrap();
            let i1 = records.iter().position(|r| r.date == b).unwrap();
            let best = if passes[0][i0].scored_updates < grid.min_scored_updates {
                0
            } else {
                (0..candidates.len())
                    .max_by(|&x, &y| {
                        passes[x][i0]
                            .log_likelihood
                            .total_cmp(&passes[y][i0].log_likelihood)
                    })
                    .unwrap()
            };
            let f = Filter {
                model: &model,
                prior: filter.prior,
                hyper: candidates[best],
            };
            let arc = &records[i0 + 1..=i1];
            let dates: Vec<NaiveDate> = arc.iter().map(|r| r.date).collect();
            let fc = f.forecast(&passes[best][i0], &dates).unwrap();
            let m = arc_mean_theta_deg(&fc, arc);
            // The first day after the arc's first record: its daily-update W error
            // (predicted − recorded).
            let d_w_rpm = rpm_from_rad_s(fc[0].w_rad_s) - arc[0].w_rpm;
            cells.push(format!("{a}: {m:.3}"));
            first_day_d_w.push(format!("{}: {d_w_rpm:+.3}", arc[0].date));
        }
        println!("restart {restart:?}: arc mean θ (deg) {}", cells.join(", "));
        println!(
            "restart {restart:?}: ΔW of the first day (rpm) {}",
            first_day_d_w.join(", ")
        );
    }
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
