//! The bus on the WLTC class 3 low phase under the built-in policies: energy, lateness,
//! capacity loss and service life, as one JSON object per policy; with `--plot DIR`, the
//! figure of docs/validation.md §8 (speed and battery current of each policy against the
//! cycle). With `--time N`, the mean time of N evaluations of the policy problem, and the wall
//! time of N evaluations spread over a grid of the bounds on all threads (rayon), as an
//! optimiser would run them (docs/benchmarks.md (e)).
//!
//! `cargo run --release --example bus_policies -- [--plot DIR] [--time N]`

use std::time::Instant;

use ecotwin::driver::Policy;
use ecotwin::plot::{Axis, Figure, Line, Panel};
use ecotwin::sim::policy_problem::BusPolicyProblem;

fn main() -> Result<(), ecotwin::Error> {
    let args: Vec<String> = std::env::args().collect();
    let arg = |k: &str| {
        args.iter()
            .position(|a| a == k)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let problem = BusPolicyProblem::default_bus()?;
    let mut runs = Vec::new();
    for name in ["nominal", "gentle", "aggressive"] {
        let policy = Policy::builtin(name)?;
        let out = problem.evaluate_policy(&policy);
        println!("{}", serde_json::json!({ "policy": name, "outcome": out }));
        runs.push((name, problem.run(&policy, true)?));
    }
    if let Some(n) = arg("--time").and_then(|s| s.parse::<usize>().ok()) {
        let x = [300.0, 200.0, 1.0, 0.8, 150.0];
        let t0 = Instant::now();
        for _ in 0..n {
            std::hint::black_box(problem.evaluate(&x)?);
        }
        let per = t0.elapsed().as_secs_f64() / n as f64;
        // n policies spread over the bounds (a deterministic low-discrepancy walk), in parallel
        let vars = problem.variables().to_vec();
        let xs: Vec<Vec<f64>> = (0..n)
            .map(|k| {
                vars.iter()
                    .enumerate()
                    .map(|(j, v)| {
                        let u = ((k as f64 + 0.5) * (0.618_033_988_75 + 0.1 * j as f64)).fract();
                        v.lower + u * (v.upper - v.lower)
                    })
                    .collect()
            })
            .collect();
        use rayon::prelude::*;
        let t1 = Instant::now();
        let feasible = xs
            .par_iter()
            .map(|x| problem.evaluate(x).map(|o| usize::from(o.feasible)))
            .collect::<Result<Vec<_>, _>>()?
            .iter()
            .sum::<usize>();
        let wall = t1.elapsed().as_secs_f64();
        println!(
            "{}",
            serde_json::json!({
                "evaluations": n,
                "mean_s_per_evaluation": per,
                "parallel_threads": rayon::current_num_threads(),
                "parallel_wall_s": wall,
                "parallel_feasible": feasible,
            })
        );
    }
    if let Some(dir) = arg("--plot") {
        let cycle = &runs[0].1.trace.rows;
        let t_ref: Vec<f64> = cycle.iter().map(|r| r.time_s).collect();
        let vref: Vec<f64> = cycle.iter().map(|r| r.reference_speed_mps * 3.6).collect();
        let mut speed = Vec::new();
        let mut current = Vec::new();
        for (name, run) in &runs[1..] {
            let t: Vec<f64> = run.trace.rows.iter().map(|r| r.time_s).collect();
            let v: Vec<f64> = run.trace.rows.iter().map(|r| r.speed_mps * 3.6).collect();
            let i: Vec<f64> = run.trace.rows.iter().map(|r| r.battery_current_a).collect();
            speed.push(Line::new(*name, &t, &v));
            current.push(Line::new(*name, &t, &i));
        }
        speed.push(Line::new("WLTC class 3 low", &t_ref, &vref));
        let fig = Figure::new("ebus-12m on WLTC class 3 low: gentle and aggressive policies")
            .with_panel(Panel::lines(
                Axis::new("time", "s"),
                Axis::new("speed", "km/h"),
                speed,
            ))
            .with_panel(Panel::lines(
                Axis::new("time", "s"),
                Axis::new("battery current", "A"),
                current,
            ));
        let dir = std::path::Path::new(&dir);
        fig.write_svg(&dir.join("bus-policies.svg"))?;
        fig.to_png(&dir.join("bus-policies.png"))?;
    }
    Ok(())
}
