//! One 40-day prediction run (SCD1's bundled records, 1993-07-24..09-01) in each mode and
//! model. Target: under 1 ms per run. The data is parsed once outside the timed loop: the
//! engine itself is what is measured.

use criterion::{Criterion, criterion_group, criterion_main};
use spinaxis::model::ModelKind;
use spinaxis::predict::{Mode, PredictOptions, predict};
use std::hint::black_box;

fn bench_predict(c: &mut Criterion) {
    let satellite = spinaxis::bundled::satellite("SCD1").expect("bundled SCD1");
    let records = spinaxis::bundled::records("SCD1").expect("bundled records");
    let weather = spinaxis::bundled::space_weather().expect("bundled space weather");
    assert_eq!(records.len(), 40);
    let mut group = c.benchmark_group("predict_40_days_scd1");
    for model in [ModelKind::Seed001, ModelKind::Seed001AsPublished] {
        for mode in [Mode::DailyUpdate, Mode::NoUpdate] {
            let options = PredictOptions {
                model,
                horizon_days: 0,
                ..PredictOptions::new(mode)
            };
            group.bench_function(format!("{mode}/{model}"), |b| {
                b.iter(|| {
                    predict(
                        black_box(&satellite),
                        black_box(&records),
                        black_box(&weather),
                        black_box(&options),
                        &spinaxis::work::Work::new(),
                    )
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_predict);
criterion_main!(benches);
