//! Criterion benchmark: `diagnose` on 4 synthetic trips of 1000 s at 1 Hz (target < 1 s), and
//! the full `explain` loop (up to 4 steps: diagnose, add the top effect, calibrate, repeat) on
//! the same trips (target < 2 s), on all cores and on one thread. The trips are made once by
//! `synth` (hidden wind) and imported through the normal path.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use ecotwin::measure::corrections::{apply, Corrections};
use ecotwin::measure::diagnose::{diagnose, DiagnoseSettings};
use ecotwin::measure::explain::explain;
use ecotwin::measure::synth::{default_effect, synthesize, SynthSettings};
use ecotwin::measure::trip::Trip;
use ecotwin::vehicle::{presets, Vehicle};

fn bench(c: &mut Criterion) {
    let Vehicle::SimpleEv(ev) = presets::vehicle("minibus-ev").expect("preset") else {
        unreachable!("minibus-ev is a simple EV")
    };
    let settings = SynthSettings {
        trips: 4,
        duration_s: [1000.0, 1000.0],
        effect: Some(default_effect("wind", &ev).expect("wind")),
        ..SynthSettings::default()
    };
    let model = ecotwin::measure::model::Model::simple(ev.clone()).expect("model");
    let trips: Vec<Trip> = synthesize(&ev, &settings)
        .expect("synth")
        .iter()
        .map(|t| {
            let (fixed, _) = apply(&t.telemetry, &Corrections::default()).expect("corrections");
            Trip::from_telemetry(&fixed, &model, &[]).expect("trip")
        })
        .collect();
    let mut g = c.benchmark_group("diagnose");
    g.sample_size(10);
    g.bench_function("4_trips_1000_s_1_hz", |b| {
        b.iter(|| diagnose(black_box(&model), &trips, &DiagnoseSettings::default()))
    });
    let run_explain = || {
        explain(
            black_box(&model),
            &trips,
            &[],
            &DiagnoseSettings::default(),
            4,
        )
        .expect("explain")
    };
    g.bench_function("explain_4_steps_4_trips_1000_s_1_hz", |b| {
        b.iter(run_explain)
    });
    // the same on one thread: the candidates and the starts of a fit run in parallel, so the
    // ratio of the two is what the cores give (and the single-thread time what a busy
    // machine gives)
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool of one thread");
    g.bench_function("explain_4_steps_4_trips_1000_s_1_hz_1_thread", |b| {
        b.iter(|| one.install(run_explain))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
