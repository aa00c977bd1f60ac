//! Benchmark of the sequential estimator: one 40-day filter pass over SCD1's bundled
//! records with fixed hyperparameters plus a 7-day forecast with covariance (target
//! < 0.3 s in release), and the hyperparameter selection (every candidate of the default
//! grid over the same records). Prints the figures besides criterion's report, then times
//! the nightly job with `filter` for both bundled satellites in one process: the first
//! night (every candidate's pass over each satellite's history), the next night (one
//! record more: the kept passes are extended by it) and the same night forced again (the
//! passes are reused; only the predictions are recomputed). Every figure starts without
//! the process's environment tables (`EnvironmentTables::process().clear()`), as a new
//! process would.

use criterion::{Criterion, criterion_group, criterion_main};
use spinaxis::estimate::filter::FilterPredictor;
use spinaxis::estimate::filter::propagation::EnvironmentTables;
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
    EnvironmentTables::process().clear();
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
    let t = Instant::now();
    let again = predictor
        .forecast(&history, &dates, &spinaxis::work::Work::new())
        .expect("forecast");
    println!(
        "the same prediction again (passes kept, no candidate re-run): {:.1} ms; same choice: {}",
        t.elapsed().as_secs_f64() * 1e3,
        again.selection == p.selection
    );
    let mut g = c.benchmark_group("filter");
    g.sample_size(10);
    g.bench_function("pass_40_days_and_forecast_7_days", |b| {
        b.iter(|| {
            EnvironmentTables::process().clear();
            black_box(pass_and_forecast(&model, &records))
        })
    });
    g.finish();
}

/// The nightly job with `filter` on a temporary database with the bundled data.
fn nightly_with_filter() {
    use spinaxis::jobs::runner::{NightlyConfig, NightlyRunner, Trigger};
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .expect("tokio runtime");
    rt.block_on(async {
        let dir = tempfile::tempdir().expect("temporary directory");
        let settings = spinaxis::config::Settings::for_db(dir.path().join("bench.db"));
        let store = spinaxis::api::open_store(&settings).await.expect("store");
        let runner = NightlyRunner::new(
            store,
            NightlyConfig {
                model: spinaxis::model::ModelKind::Filter,
                ..NightlyConfig::default()
            },
        );
        for (label, date, force) in [
            ("first night, passes computed", "2002-03-12", false),
            (
                "next night, passes extended by one record",
                "2002-03-13",
                false,
            ),
            ("same night forced again, passes reused", "2002-03-13", true),
        ] {
            let t = Instant::now();
            let out = runner
                .run(
                    date.parse().expect("date"),
                    Trigger::Cli,
                    force,
                    &spinaxis::work::Work::new(),
                )
                .await
                .expect("nightly job");
            println!(
                "nightly job with filter, SCD1 + SCD2, {date} ({label}): {:.2} s, status {:?}",
                t.elapsed().as_secs_f64(),
                out.job().status
            );
        }
    });
}

fn bench_nightly(_c: &mut Criterion) {
    EnvironmentTables::process().clear();
    nightly_with_filter();
}

criterion_group!(benches, bench, bench_nightly);
criterion_main!(benches);
