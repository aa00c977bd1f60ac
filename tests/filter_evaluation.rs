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
            (Mode::Forecast, "forecast 7"),
            (Mode::DailyUpdate, "daily-update"),
        ] {
            let filter = FilterPredictor::new(model.clone());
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
        }
        println!("{name}: {:.1} s", t0.elapsed().as_secs_f64());
    }
}
