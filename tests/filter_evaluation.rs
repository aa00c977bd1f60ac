//! The sequential estimator (`filter`) on the bundled records, beside `combined`,
//! `persistence` and a two-record kinematic extrapolation (`trend`: the axis keeps turning
//! about the axis of the rotation from the arc's previous record to the last one by the
//! same angle per day, W changes by the same amount per day; persistence on an arc's first
//! record), every prediction made from `History::strictly_before` its first scored day.
//!
//! Slow in a debug build (the filter runs every hyperparameter candidate over each
//! satellite's records three times, once per mode); run with
//! `cargo test --release --test filter_evaluation -- --ignored --nocapture`.

use chrono::NaiveDate;
use spinaxis::domain::DailyRecord;
use spinaxis::estimate::evaluate::{
    Combined, EvalMode, ModelPrediction, Persistence, PredictedState, Predictor, evaluate,
};
use spinaxis::estimate::filter::FilterPredictor;
use spinaxis::estimate::filter::predictor::score_uncertainty;
use spinaxis::estimate::{EstimateError, FitConfig, History, SatelliteModel};
use spinaxis::physics::frames::{ra_dec_from_vector, unit_vector_from_ra_dec};
use spinaxis::physics::igrf::{IGRF_MAX_DEGREE, IgrfModel};

/// The two-record kinematic extrapolation (a diagnostic baseline, not a product model).
struct Trend;

impl Predictor for Trend {
    fn name(&self) -> &str {
        "trend"
    }
    fn predict(
        &self,
        history: &History,
        dates: &[NaiveDate],
    ) -> Result<ModelPrediction, EstimateError> {
        let recs = history.records();
        let last = recs.last().ok_or(EstimateError::TooFewObservations {
            pairs: 0,
            needed: 1,
            parameters: 0,
        })?;
        let prev = if last.attitude_manoeuvre || recs.len() < 2 {
            None
        } else {
            Some(&recs[recs.len() - 2])
        };
        let k1 = unit_vector_from_ra_dec(last.alpha_deg.to_radians(), last.delta_deg.to_radians());
        let states = dates
            .iter()
            .map(|d| {
                let lead = (*d - last.date).num_days() as f64;
                let (axis, w) = match prev {
                    Some(p) => {
                        let gap = (last.date - p.date).num_days().max(1) as f64;
                        let k0 = unit_vector_from_ra_dec(
                            p.alpha_deg.to_radians(),
                            p.delta_deg.to_radians(),
                        );
                        let c = k0.cross(&k1);
                        let angle = c.norm().atan2(k0.dot(&k1));
                        let axis = if c.norm() > 0.0 {
                            let u = c.normalize();
                            let a = angle / gap * lead;
                            k1 * a.cos() + u.cross(&k1) * a.sin() + u * u.dot(&k1) * (1.0 - a.cos())
                        } else {
                            k1
                        };
                        (axis, last.w_rpm + (last.w_rpm - p.w_rpm) / gap * lead)
                    }
                    None => (k1, last.w_rpm),
                };
                let (a, dl) = ra_dec_from_vector(&axis);
                PredictedState {
                    date: *d,
                    alpha_deg: a.to_degrees(),
                    delta_deg: dl.to_degrees(),
                    w_rpm: w,
                }
            })
            .collect();
        Ok(ModelPrediction { states, fit: None })
    }
}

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

#[test]
#[ignore = "release build: ~1–2 min; `cargo test --release --test filter_evaluation -- --ignored --nocapture`"]
fn filter_on_the_bundled_records() {
    for name in ["SCD1", "SCD2"] {
        let (records, model) = setup(name);
        let (from, to) = (records[0].date, records[records.len() - 1].date);
        let combined = Combined {
            model: model.clone(),
            config: FitConfig::default(),
        };
        let t0 = std::time::Instant::now();
        for (mode, label) in [
            (EvalMode::Forecast { horizon_days: 7 }, "forecast 7"),
            (EvalMode::DailyUpdate, "daily-update"),
        ] {
            let filter = FilterPredictor::new(model.clone());
            let predictors: Vec<&dyn Predictor> = vec![&filter, &combined, &Trend, &Persistence];
            let e = evaluate(name, &predictors, &records, mode, from, to).unwrap();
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
            let u = score_uncertainty(&filter, &records, mode, from, to).unwrap();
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
            }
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
            let filter = FilterPredictor::new(model.clone());
            let predictors: Vec<&dyn Predictor> = vec![&filter, &combined, &Trend, &Persistence];
            let e = evaluate(name, &predictors, &records, EvalMode::NoUpdate, a, b).unwrap();
            let m = |k: &str| e.models[k].mean_pointing_error_deg;
            println!(
                "  {a} → {b} ({pairs_before} earlier pairs): {:.3} / {:.3} / {:.3} / {:.3}",
                m("filter"),
                m("combined"),
                m("trend"),
                m("persistence")
            );
        }
        println!("{name}: {:.1} s", t0.elapsed().as_secs_f64());
    }
}
