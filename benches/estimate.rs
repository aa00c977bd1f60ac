//! Benchmarks of the estimated-torque model (`combined`): a 40-day spin-averaged
//! propagation with all torques in IGRF-14 to degree 13 (target < 0.2 s) and one 14-day
//! estimation of m_z and P (target < 5 s), SCD1 from the bundled data. Prints the figures
//! (time, RHS evaluations) besides criterion's report.

use criterion::{Criterion, criterion_group, criterion_main};
use spinaxis::estimate::{FitConfig, History, SatelliteModel, TorqueParameters, fit, record_state};
use spinaxis::physics::igrf::IgrfModel;
use spinaxis::units::epoch_of_date;
use std::hint::black_box;
use std::time::Instant;

fn setup() -> (SatelliteModel, Vec<spinaxis::domain::DailyRecord>) {
    let sat = spinaxis::bundled::satellite("SCD1").expect("bundled SCD1");
    let records = spinaxis::bundled::records("SCD1").expect("bundled records");
    let model = SatelliteModel::from_satellite(&sat, IgrfModel::bundled().expect("IGRF table"), 13)
        .expect("model");
    (model, records)
}

fn bench(c: &mut Criterion) {
    let (model, records) = setup();
    let params = TorqueParameters {
        dipole_z_a_m2: -0.95,
        eddy_m4_ohm: 600.0,
        bias_sat_n_m: [1e-7, -1e-7, 1e-8],
        solar_radiation_n_m: 8.9e-7,
    };
    let start = records[0].date;
    let t0 = epoch_of_date(start);
    let prop = model.propagator(&params, t0).expect("propagator");
    let offsets: Vec<f64> = (1..=40).map(|d| d as f64 * 86_400.0).collect();
    let t = Instant::now();
    let out = prop
        .propagate(t0, record_state(&records[0]), &offsets)
        .expect("propagation");
    println!(
        "40-day spin-averaged propagation (m_z, eddy, gravity gradient, solar radiation, bias; IGRF-14 degree 13): {:.1} ms, {} RHS evaluations (target < 200 ms)",
        t.elapsed().as_secs_f64() * 1e3,
        out.rhs_evaluations
    );
    let cutoff = records[20].date;
    let history = History::strictly_before(&records, cutoff);
    let config = FitConfig::default();
    let t = Instant::now();
    let f = fit(&model, &history, &config, &spinaxis::work::Work::new()).expect("fit");
    println!(
        "14-day estimation (m_z, P; {} pairs, {} LM iterations): {:.2} s (target < 5 s): m_z = {:.4} ± {:.4} A·m², P = {:.0} ± {:.0} m⁴/Ω",
        f.pairs,
        f.iterations,
        t.elapsed().as_secs_f64(),
        f.estimates[0].value,
        f.estimates[0].standard_error,
        f.estimates[1].value,
        f.estimates[1].standard_error
    );

    let mut g = c.benchmark_group("estimate");
    g.sample_size(10);
    g.bench_function("propagate_40_days_all_torques_igrf13", |b| {
        b.iter(|| {
            black_box(
                prop.propagate(t0, record_state(&records[0]), &offsets)
                    .expect("propagation"),
            )
        })
    });
    g.bench_function("fit_14_day_window_scd1", |b| {
        b.iter(|| {
            black_box(fit(&model, &history, &config, &spinaxis::work::Work::new()).expect("fit"))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
