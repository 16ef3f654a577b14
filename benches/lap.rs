//! Criterion benchmarks: (a) one full default lap, forward; (b) backward mode over UDDS.
//! Results and commands: docs/benchmarks.md.

use std::path::Path;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use ecotwin::sim::forward::simulate_plan;
use ecotwin::sim::{simulate_backward, SimOptions, SpeedTrace};
use ecotwin::vehicle::presets;

fn lap(c: &mut Criterion) {
    let car = presets::sem_car();
    let track = presets::track(presets::DEFAULT_TRACK).unwrap();
    let strategy = presets::strategy(presets::DEFAULT_STRATEGY).unwrap();
    let plan = strategy.plan();
    let opts = SimOptions::default();
    c.bench_function("default_lap_forward", |b| {
        b.iter(|| simulate_plan(black_box(&car), &track, &plan, "reference", &opts))
    });
    let ga_opts = SimOptions {
        stop_at_time_limit: true,
        ..SimOptions::default()
    };
    c.bench_function("default_lap_forward_ga_settings", |b| {
        b.iter(|| simulate_plan(black_box(&car), &track, &plan, "reference", &ga_opts))
    });
}

fn udds(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/data/udds.csv");
    let trace = SpeedTrace::from_csv(&path).unwrap();
    let bev = presets::vehicle("compact-bev").unwrap();
    let opts = SimOptions::default();
    c.bench_function("udds_backward_compact_bev", |b| {
        b.iter(|| simulate_backward(black_box(&bev), &trace, None, &opts).unwrap())
    });
}

criterion_group!(benches, lap, udds);
criterion_main!(benches);
