//! Benchmark of the sequential estimator: one 40-day filter pass over SCD1's bundled
//! records with fixed hyperparameters plus a 7-day forecast with covariance (target
//! < 0.3 s in release), and the hyperparameter selection (every candidate of the default
//! grid over the same records). Prints the figures besides criterion's report.

use criterion::{Criterion, criterion_group, criterion_main};
use spinaxis::estimate::filter::FilterPredictor;
use spinaxis::estimate::filter::{Filter, FilterPrior, HyperparameterGrid};
use spinaxis::estimate::{History, SatelliteModel};
use spinaxis::physics::igrf::IgrfModel;
use std::hint::black_box;
use std::time::Instant;

fn setup() -> (SatelliteModel, Vec<spinaxis::domain::DailyRecord>) {
    let sat = spinaxis::bundled::satellite("SCD1").expect("bundled SCD1");
    let records = spinaxis::bundled::records("SCD1").expect("bundled records");
    let model = SatelliteModel::from_satellite(&sat, IgrfModel::bundled().expect("IGRF table"), 13)
        .expect("model");
    (model, records)
}

fn pass_and_forecast(model: &SatelliteModel, records: &[spinaxis::domain::DailyRecord]) -> f64 {
    let grid = HyperparameterGrid::default();
    let f = Filter {
        model,
        prior: FilterPrior::for_model(model),
        hyper: grid.default,
    };
    let pass = f.run(records).expect("pass");
    let end = &pass.last().expect("states").0;
    let dates: Vec<_> = (1..=7)
        .map(|d| end.date + chrono::Duration::days(d))
        .collect();
    let fc = f.forecast(end, &dates).expect("forecast");
    fc[6].axis_cov_rad2[0][0]
}

fn bench(c: &mut Criterion) {
    let (model, records) = setup();
    let t = Instant::now();
    pass_and_forecast(&model, &records);
    println!(
        "40-day filter pass ({} records) + 7-day forecast with covariance: {:.1} ms (target < 300 ms)",
        records.len(),
        t.elapsed().as_secs_f64() * 1e3
    );
    let predictor = FilterPredictor::new(model.clone());
    let history = History::strictly_before(
        &records,
        records[records.len() - 1].date + chrono::Duration::days(1),
    );
    let dates: Vec<_> = (1..=7)
        .map(|d| records[records.len() - 1].date + chrono::Duration::days(d))
        .collect();
    let t = Instant::now();
    let p = predictor
        .forecast(&history, &dates, &spinaxis::work::Work::new())
        .expect("forecast");
    println!(
        "hyperparameter selection over {} candidates (one 40-day pass each) + forecast: {:.2} s; chose {:?}",
        p.selection.candidates,
        t.elapsed().as_secs_f64(),
        p.selection.hyperparameters
    );
    let mut g = c.benchmark_group("filter");
    g.sample_size(10);
    g.bench_function("pass_40_days_and_forecast_7_days", |b| {
        b.iter(|| black_box(pass_and_forecast(&model, &records)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
