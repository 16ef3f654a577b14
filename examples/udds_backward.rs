//! Times backward mode over the UDDS cycle on the `compact-bev` preset and prints one JSON
//! object; `benches/fastsim_udds.sh` runs it next to FASTSim and prints the ratio.
//!
//! `cargo run --release --example udds_backward -- [--json] [--runs N]`

use std::path::Path;
use std::time::Instant;

use ecotwin::sim::{simulate_backward, SimOptions, SpeedTrace};
use ecotwin::vehicle::presets;

fn main() -> Result<(), ecotwin::Error> {
    let args: Vec<String> = std::env::args().collect();
    let runs: usize = args
        .iter()
        .position(|a| a == "--runs")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/data/udds.csv");
    let trace = SpeedTrace::from_csv(&path)?;
    let vehicle = presets::vehicle("compact-bev")?;
    let opts = SimOptions::default();
    // warm-up
    let (summary, _) = simulate_backward(&vehicle, &trace, None, &opts)?;
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t0 = Instant::now();
        let r = simulate_backward(&vehicle, &trace, None, &opts)?;
        times.push(t0.elapsed().as_secs_f64());
        std::hint::black_box(r);
    }
    let mean = times.iter().sum::<f64>() / runs as f64;
    times.sort_by(f64::total_cmp);
    let median = times[runs / 2];
    let out = serde_json::json!({
        "runs": runs,
        "mean_s_per_run": mean,
        "median_s_per_run": median,
        "simulated_s": trace.duration_s(),
        "energy_j": summary.energy_j,
        "distance_m": summary.distance_m,
        "vehicle": "compact-bev",
    });
    println!("{out}");
    Ok(())
}
