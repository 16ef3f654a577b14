//! Prints the summary of one lap and its run time: `cargo run --release --example quick -- [track] [strategy] [step_s]`.
use ecotwin::sim::{simulate, SimOptions};
use ecotwin::vehicle::presets;
fn main() -> Result<(), ecotwin::Error> {
    let args: Vec<String> = std::env::args().collect();
    let track = args.get(1).map(|s| s.as_str()).unwrap_or("sem-london-2017");
    let strat = args.get(2).map(|s| s.as_str()).unwrap_or("reference");
    let step_s: f64 = args
        .get(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(ecotwin::sim::DEFAULT_STEP_S);
    let car = presets::vehicle("sem-uc")?;
    let t = presets::track(track)?;
    let s = presets::strategy(strat)?;
    let o = SimOptions {
        step_s,
        ..SimOptions::default()
    };
    let n = 200;
    let start = std::time::Instant::now();
    let mut sum = None;
    for _ in 0..n {
        sum = Some(simulate(&car, &t, &s, &o)?.0);
    }
    println!(
        "{:.1} µs per lap",
        start.elapsed().as_secs_f64() / n as f64 * 1e6
    );
    println!("{}", serde_json::to_string_pretty(&sum).unwrap_or_default());
    Ok(())
}
