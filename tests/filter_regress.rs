//! Pinned outputs of the sequential estimator (`filter`) on the first records of the
//! bundled SCD1 and SCD2 data: the hyperparameters chosen over the 54 candidates, the
//! forecasts with their covariance, the state they start from, and the cumulative
//! predictive log-likelihood of every ninth candidate's pass. The pins are the filter's
//! own outputs (`regress_*`), kept so that a change of the numerical core (propagation,
//! caching, pass bookkeeping) that is meant to compute the same thing is shown to do so.
//!
//! The pinned file is `tests/filter_regress.json`. After a change that is meant to alter
//! what the filter computes (its model, prior or grid), write it again with
//! `SPINAXIS_REGRESS_WRITE=1 cargo test --release --test filter_regress` and say in the
//! commit why the numbers moved.

use chrono::{Duration, NaiveDate};
use serde::{Deserialize, Serialize};
use spinaxis::domain::DailyRecord;
use spinaxis::estimate::filter::{Filter, FilterPredictor, FilterPrior, HyperparameterGrid};
use spinaxis::estimate::{History, SatelliteModel};
use spinaxis::physics::igrf::{IGRF_MAX_DEGREE, IgrfModel};
use spinaxis::work::Work;
use std::path::PathBuf;

/// Agreement of α, δ with the pins (deg).
const REGRESS_ANGLE_TOL_DEG: f64 = 1e-9;
/// Agreement of W with the pins (rpm).
const REGRESS_W_TOL_RPM: f64 = 1e-9;
/// Agreement of a covariance entry with the pins, relative to the σ² scale of its block.
const REGRESS_COV_REL_TOL: f64 = 1e-9;
/// Agreement of a cumulative log-likelihood with the pins (nats).
const REGRESS_LOG_LIKELIHOOD_TOL_NATS: f64 = 1e-6;
/// Records of each satellite the pins cover (SCD2's include the 02-05 and 02-12
/// manoeuvres).
const RECORDS: usize = 14;
/// Histories the predictions start from: the first 9 records and all [`RECORDS`].
const HISTORIES: [usize; 2] = [9, RECORDS];
/// Forecast days after each history's last record.
const HORIZON_DAYS: i64 = 7;

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct PinnedState {
    date: NaiveDate,
    alpha_deg: f64,
    delta_deg: f64,
    w_rpm: f64,
    axis_cov_rad2: [[f64; 2]; 2],
    w_var_rpm2: f64,
}

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct PinnedPrediction {
    satellite: String,
    history_records: usize,
    hyperparameters: [f64; 4],
    log_likelihood: f64,
    scored_updates: usize,
    start_parameters: [f64; 6],
    forecast: Vec<PinnedState>,
}

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct PinnedPass {
    satellite: String,
    candidate: usize,
    log_likelihood: f64,
    end_alpha_deg: f64,
    end_delta_deg: f64,
    end_w_rpm: f64,
}

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct Pins {
    predictions: Vec<PinnedPrediction>,
    passes: Vec<PinnedPass>,
}

fn setup(name: &str) -> (Vec<DailyRecord>, SatelliteModel) {
    let sat = spinaxis::bundled::satellite(name).expect("bundled satellite");
    let mut records = spinaxis::bundled::records(name).expect("bundled records");
    records.truncate(RECORDS);
    let model = SatelliteModel::from_satellite(
        &sat,
        IgrfModel::bundled().expect("IGRF table"),
        IGRF_MAX_DEGREE,
    )
    .expect("model");
    (records, model)
}

fn rpm(w_rad_s: f64) -> f64 {
    spinaxis::units::rpm_from_rad_s(w_rad_s)
}

fn compute() -> Pins {
    let mut predictions = Vec::new();
    let mut passes = Vec::new();
    for name in ["SCD1", "SCD2"] {
        let (records, model) = setup(name);
        let predictor = FilterPredictor::new(model.clone());
        for n in HISTORIES {
            let last = records[n - 1].date;
            let history = History::strictly_before(&records, last + Duration::days(1));
            let dates: Vec<NaiveDate> = (1..=HORIZON_DAYS)
                .map(|d| last + Duration::days(d))
                .collect();
            let p = predictor
                .forecast(&history, &dates, &Work::new())
                .expect("forecast");
            let h = p.selection.hyperparameters;
            predictions.push(PinnedPrediction {
                satellite: name.into(),
                history_records: n,
                hyperparameters: [
                    h.correlation_time_days,
                    h.transverse_sigma_deg_per_day,
                    h.axial_sigma_rpm_per_day,
                    h.measurement_noise_scale,
                ],
                log_likelihood: p.selection.log_likelihood,
                scored_updates: p.selection.scored_updates,
                start_parameters: p.start.parameters,
                forecast: p
                    .states
                    .iter()
                    .map(|s| PinnedState {
                        date: s.date,
                        alpha_deg: s.alpha_rad.to_degrees(),
                        delta_deg: s.delta_rad.to_degrees(),
                        w_rpm: rpm(s.w_rad_s),
                        axis_cov_rad2: s.axis_cov_rad2,
                        w_var_rpm2: s.w_var_rpm2,
                    })
                    .collect(),
            });
        }
        let candidates = HyperparameterGrid::default().candidates();
        for (c, hyper) in candidates.iter().enumerate().step_by(9) {
            let f = Filter {
                model: &model,
                prior: FilterPrior::for_model(&model),
                hyper: *hyper,
            };
            let pass = f.run(&records).expect("pass");
            let end = &pass.last().expect("states").0;
            passes.push(PinnedPass {
                satellite: name.into(),
                candidate: c,
                log_likelihood: end.log_likelihood,
                end_alpha_deg: end.spin.alpha_rad.to_degrees(),
                end_delta_deg: end.spin.delta_rad.to_degrees(),
                end_w_rpm: rpm(end.spin.spin_rate_rad_s),
            });
        }
    }
    Pins {
        predictions,
        passes,
    }
}

fn pins_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/filter_regress.json")
}

fn close(what: &str, got: f64, pinned: f64, tol: f64) {
    assert!(
        (got - pinned).abs() <= tol,
        "{what}: {got:e} against the pinned {pinned:e} (tolerance {tol:e})"
    );
}

#[test]
fn regress_filter_outputs_match_the_pins() {
    let got = compute();
    if std::env::var_os("SPINAXIS_REGRESS_WRITE").is_some() {
        let text = serde_json::to_string_pretty(&got).expect("serialise") + "\n";
        std::fs::write(pins_path(), text).expect("write the pins");
        println!("wrote {}", pins_path().display());
        return;
    }
    let text = std::fs::read_to_string(pins_path())
        .unwrap_or_else(|e| panic!("{}: {e}", pins_path().display()));
    let pinned: Pins = serde_json::from_str(&text).expect("pins parse");
    assert_eq!(got.predictions.len(), pinned.predictions.len());
    for (g, p) in got.predictions.iter().zip(&pinned.predictions) {
        let at = format!("{} after {} records", p.satellite, p.history_records);
        assert_eq!(
            (&g.satellite, g.history_records),
            (&p.satellite, p.history_records)
        );
        assert_eq!(
            g.hyperparameters, p.hyperparameters,
            "{at}: chosen candidate"
        );
        assert_eq!(g.scored_updates, p.scored_updates, "{at}: scored updates");
        close(
            &format!("{at}: log-likelihood"),
            g.log_likelihood,
            p.log_likelihood,
            REGRESS_LOG_LIKELIHOOD_TOL_NATS,
        );
        for (i, (a, b)) in g
            .start_parameters
            .iter()
            .zip(&p.start_parameters)
            .enumerate()
        {
            close(
                &format!("{at}: scaled parameter {i}"),
                *a,
                *b,
                1e-9 * b.abs().max(1.0),
            );
        }
        assert_eq!(g.forecast.len(), p.forecast.len());
        for (a, b) in g.forecast.iter().zip(&p.forecast) {
            let day = format!("{at}, {}", b.date);
            assert_eq!(a.date, b.date);
            close(
                &format!("{day}: α"),
                a.alpha_deg,
                b.alpha_deg,
                REGRESS_ANGLE_TOL_DEG,
            );
            close(
                &format!("{day}: δ"),
                a.delta_deg,
                b.delta_deg,
                REGRESS_ANGLE_TOL_DEG,
            );
            close(&format!("{day}: W"), a.w_rpm, b.w_rpm, REGRESS_W_TOL_RPM);
            let scale = (b.axis_cov_rad2[0][0] * b.axis_cov_rad2[1][1]).sqrt();
            for i in 0..2 {
                for j in 0..2 {
                    close(
                        &format!("{day}: axis covariance [{i}][{j}]"),
                        a.axis_cov_rad2[i][j],
                        b.axis_cov_rad2[i][j],
                        REGRESS_COV_REL_TOL * scale,
                    );
                }
            }
            close(
                &format!("{day}: var W"),
                a.w_var_rpm2,
                b.w_var_rpm2,
                REGRESS_COV_REL_TOL * b.w_var_rpm2,
            );
        }
    }
    assert_eq!(got.passes.len(), pinned.passes.len());
    for (g, p) in got.passes.iter().zip(&pinned.passes) {
        let at = format!("{} candidate {}", p.satellite, p.candidate);
        assert_eq!((&g.satellite, g.candidate), (&p.satellite, p.candidate));
        close(
            &format!("{at}: log-likelihood"),
            g.log_likelihood,
            p.log_likelihood,
            REGRESS_LOG_LIKELIHOOD_TOL_NATS,
        );
        close(
            &format!("{at}: α"),
            g.end_alpha_deg,
            p.end_alpha_deg,
            REGRESS_ANGLE_TOL_DEG,
        );
        close(
            &format!("{at}: δ"),
            g.end_delta_deg,
            p.end_delta_deg,
            REGRESS_ANGLE_TOL_DEG,
        );
        close(
            &format!("{at}: W"),
            g.end_w_rpm,
            p.end_w_rpm,
            REGRESS_W_TOL_RPM,
        );
    }
}
