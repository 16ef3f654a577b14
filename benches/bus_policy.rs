//! One evaluation of the bus policy problem: `ebus-12m` on the WLTC class 3 low phase under
//! a gentle and an aggressive policy (docs/benchmarks.md (f)). Target: well under 1–2 ms, so
//! that 10⁴ evaluations of an NSGA-II run take under 30 s on 2 cores.
//!
//! `cargo bench --bench bus_policy`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use ecotwin::sim::policy_problem::BusPolicyProblem;

fn bench(c: &mut Criterion) {
    let problem = BusPolicyProblem::default_bus().expect("default bus problem");
    let gentle = [300.0, 200.0, 1.0, 0.8, 150.0];
    let aggressive: Vec<f64> = problem.variables().iter().map(|v| v.upper).collect();
    c.bench_function("bus_policy_trip_gentle", |b| {
        b.iter(|| problem.evaluate(black_box(&gentle)).expect("evaluate"))
    });
    c.bench_function("bus_policy_trip_aggressive", |b| {
        b.iter(|| problem.evaluate(black_box(&aggressive)).expect("evaluate"))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
