//! The `persistence` and `combined` models inside the daily engine (`spinaxis predict
//! --model …`, the API and the nightly jobs all go through it) agree with the evaluation
//! harness (`spinaxis evaluate`) and never fit on a day they predict.

use crate::support::dates::date;
use spinaxis::estimate::{FitConfig, SatelliteModel};
use spinaxis::evaluate::evaluate;
use spinaxis::model::{Combined, ModelKind, Persistence};
use spinaxis::physics::igrf::IgrfModel;
use spinaxis::predict::{Mode, PredictOptions, predict};

/// One state or error computed by the engine and by the evaluation harness through the
/// same model code (deg or rpm, as compared): equal up to floating-point rounding.
const SAME_COMPUTATION_TOL: f64 = 1e-9;

#[test]
fn persistence_repeats_the_start_record() {
    let sat = spinaxis::bundled::satellite("SCD2").unwrap();
    let recs = spinaxis::bundled::records("SCD2").unwrap();
    let weather = spinaxis::bundled::space_weather().unwrap();
    let mut o = PredictOptions::new(Mode::DailyUpdate);
    o.model = ModelKind::Persistence;
    o.horizon_days = 2;
    let run = predict(&sat, &recs, &weather, &o, &spinaxis::work::Work::new()).unwrap();
    for (row, prev) in run.rows.iter().zip(recs.iter()) {
        if row.rec_alpha_deg.is_some() {
            // Equal up to the deg → rad → deg round trip of the engine's state.
            for (a, b) in [
                (row.alpha_deg, prev.alpha_deg),
                (row.delta_deg, prev.delta_deg),
                (row.w_rpm, prev.w_rpm),
            ] {
                assert!(
                    (a - b).abs() < SAME_COMPUTATION_TOL,
                    "{}: {a} vs {b}",
                    row.date
                );
            }
        }
    }
    // Forecast rows repeat the last record.
    let last = recs.last().unwrap();
    assert!(run.rows.iter().filter(|r| r.is_forecast()).all(
        |r| (r.alpha_deg - last.alpha_deg).abs() < SAME_COMPUTATION_TOL
            && (r.w_rpm - last.w_rpm).abs() < SAME_COMPUTATION_TOL
    ));
    assert_eq!(
        "persistence".parse::<ModelKind>().unwrap(),
        ModelKind::Persistence
    );
    assert_eq!(
        "combined".parse::<ModelKind>().unwrap(),
        ModelKind::Combined
    );
}

#[test]
fn combined_in_the_engine_matches_the_evaluation_and_reports_its_fits() {
    // A short daily-update range keeps the test quick (4 fits).
    let sat = spinaxis::bundled::satellite("SCD1").unwrap();
    let recs = spinaxis::bundled::records("SCD1").unwrap();
    let weather = spinaxis::bundled::space_weather().unwrap();
    let (from, to) = (date("1993-07-31"), date("1993-08-03"));
    let mut o = PredictOptions::new(Mode::DailyUpdate);
    o.model = ModelKind::Combined;
    o.from = Some(from);
    o.to = Some(to);
    o.horizon_days = 0;
    let run = predict(&sat, &recs, &weather, &o, &spinaxis::work::Work::new()).unwrap();
    let model = SatelliteModel::from_satellite(&sat, IgrfModel::bundled().unwrap(), 13).unwrap();
    let c = Combined {
        model,
        config: FitConfig::default(),
    };
    let e = evaluate(
        "SCD1",
        &[&c, &Persistence],
        &recs,
        Mode::DailyUpdate,
        0,
        from,
        to,
        &spinaxis::work::Work::new(),
    )
    .unwrap();
    let days: Vec<_> = e.models["combined"]
        .arcs
        .iter()
        .flat_map(|a| a.days.clone())
        .collect();
    assert_eq!(days.len(), 3);
    for d in &days {
        let row = run.rows.iter().find(|r| r.date == d.date).unwrap();
        assert!(
            (row.pointing_error_deg.unwrap() - d.pointing_error_deg).abs() < SAME_COMPUTATION_TOL,
            "{}",
            d.date
        );
    }
    // Each fit note names a cutoff that is the predicted day itself ("before <date>").
    let fits: Vec<&String> = run
        .metadata
        .notes
        .iter()
        .filter(|n| n.starts_with("combined parameters before"))
        .collect();
    assert_eq!(fits.len(), 3, "{:?}", run.metadata.notes);
    for (note, d) in fits.iter().zip(&days) {
        assert!(note.contains(&format!("before {}", d.date)), "{note}");
    }
    // The same fits, machine-readable: cutoff = the predicted day, m_z and P with σ, and
    // the evaluation's parameters for that day are the engine's.
    let est = &run.metadata.parameter_estimates;
    assert_eq!(est.len(), 3, "{est:?}");
    for (pe, d) in est.iter().zip(&days) {
        assert_eq!(pe.cutoff, d.date);
        assert!(pe.pairs >= 6 && pe.refused.is_none(), "{pe:?}");
        let names: Vec<&str> = pe.estimates.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["dipole_z_a_m2", "eddy_m4_ohm"]);
        // SCD1's residual dipole, −0.91 A·m², determined to better than 2 %.
        let mz = &pe.estimates[0];
        assert!(
            (mz.value + 0.91).abs() < 0.05 && mz.standard_error < 0.02,
            "{mz:?}"
        );
        assert_eq!(pe.dipole_z_a_m2, mz.value);
        let start = (d.date - chrono::Duration::days(1)).to_string();
        let eval = &e.models["combined"].parameters[&start];
        assert_eq!(
            eval["fit"]["estimates"][0]["value"].as_f64(),
            Some(mz.value)
        );
    }
    // On these quiet days the fitted model is an order of magnitude better than
    // persistence (0.01° vs 0.4°).
    let p = &e.models["persistence"];
    assert!(e.models["combined"].mean_pointing_error_deg < 0.1 * p.mean_pointing_error_deg);
}
