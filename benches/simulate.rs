//! Benchmark of the numerical attitude propagator (seed 000): one orbit (6000 s) of SCD1
//! with the eddy-current torque at rtol 1e-12 (target: < 0.25 s on one core; a plain
//! scipy DOP853 of the same model needs about 24 s). Prints wall time and RHS evaluations.
//!
//! Run with `cargo bench --bench simulate`.

use criterion::{Criterion, criterion_group, criterion_main};
use spinaxis::physics::rigid_body::{TorqueSelection, simulate};
use spinaxis::simulation::{InitialPreset, SimulationSpec, build_config_bundled};
use std::hint::black_box;
use std::time::{Duration, Instant};

fn config(torque: TorqueSelection) -> spinaxis::physics::rigid_body::SimulationConfig {
    let spec = SimulationSpec {
        duration_s: 6000.0,
        output_step_s: 300.0,
        torque,
        rtol: 1e-12,
        initial: InitialPreset::SeedTables,
        ..SimulationSpec::default()
    };
    build_config_bundled("SCD1", &spec)
        .expect("SCD1 configuration")
        .0
}

fn bench_simulate(c: &mut Criterion) {
    for (name, torque) in [
        ("eddy", TorqueSelection::Eddy),
        ("free", TorqueSelection::None),
    ] {
        let cfg = config(torque);
        // One timed run up front so the figures are printed whatever criterion reports.
        let start = Instant::now();
        let result = simulate(&cfg, &spinaxis::work::Work::new()).expect("simulation");
        let wall = start.elapsed();
        let stats = result.eddy_stats.or(result.free_stats).expect("stats");
        let last = result
            .rows
            .last()
            .and_then(|r| r.eddy.or(r.free))
            .expect("last row");
        println!(
            "simulate SCD1 {name}, 6000 s, rtol 1e-12: wall {:.3} s, {} RHS evaluations, {} accepted / {} rejected steps, ΔW = {:.4e} rad/s",
            wall.as_secs_f64(),
            stats.rhs_evaluations,
            stats.accepted_steps,
            stats.rejected_steps,
            last.spin_rate_rad_s - cfg.initial.omega_body_rad_s.norm()
        );
        c.bench_function(&format!("simulate_scd1_{name}_6000s_rtol1e-12"), |b| {
            b.iter(|| {
                black_box(
                    simulate(black_box(&cfg), &spinaxis::work::Work::new()).expect("simulation"),
                )
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(8)).warm_up_time(Duration::from_secs(1));
    targets = bench_simulate
}
criterion_main!(benches);
