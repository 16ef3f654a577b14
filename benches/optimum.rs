//! Benchmark of the optimum (issue "The optimum of the twin"): the DP at its default grid on
//! 1 and 2 threads (with its peak memory), the convex planner's solve on the default
//! 1.66 km lap at 2 m, and `optimize compare` end to end through the binary. Targets: DP
//! < 5 s on 2 cores and < 1 GiB; planner < 0.5 s; compare < 30 s. `cargo bench --bench
//! optimum`; results in docs/benchmarks.md (g). The grid convergence (and the memory of
//! finer grids) is `bash benches/dp_grid.sh`.

use std::process::Command;
use std::time::Instant;

use ecotwin::optimize::dp::{optimize_run, DpSettings, Plant};
use ecotwin::optimize::planner::{plan_speed, PlannerSettings};
use ecotwin::presets;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Peak resident memory of this process so far [MiB] (Linux; None elsewhere).
fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn dp_run(threads: usize) -> (f64, f64) {
    let car = presets::sem_car();
    let track = presets::track(presets::DEFAULT_TRACK).expect("default track");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    let t0 = Instant::now();
    let r = pool
        .install(|| optimize_run(&car, &track, &DpSettings::default(), &mut |_| {}))
        .expect("DP run");
    (t0.elapsed().as_secs_f64(), r.resim.energy_j)
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let reps = if quick { 1 } else { 3 };
    let mut dp = Vec::new();
    for threads in [1, 2] {
        let runs: Vec<(f64, f64)> = (0..reps).map(|_| dp_run(threads)).collect();
        let energy = runs[0].1;
        assert!(
            runs.iter().all(|r| r.1 == energy),
            "the DP must be deterministic"
        );
        let t = median(runs.iter().map(|r| r.0).collect());
        println!("dp_default_grid threads={threads}: median {t:.3} s over {reps} runs ({energy:.1} J re-simulated)");
        dp.push((t, energy));
    }
    assert_eq!(dp[0].1, dp[1].1, "thread count changed the DP's result");
    let mem = peak_rss_mib();
    println!(
        "dp speed-up 2 threads vs 1: {:.2}x; 2-thread run {:.3} s (target < 5 s); peak memory {} (target < 1024 MiB)",
        dp[0].0 / dp[1].0,
        dp[1].0,
        mem.map_or("n/a".into(), |m| format!("{m:.0} MiB"))
    );

    let car = presets::sem_car();
    let track = presets::track(presets::DEFAULT_TRACK).expect("default track");
    let plans: Vec<_> = (0..reps.max(3))
        .map(|_| plan_speed(Plant::Sem(&car), &track, &PlannerSettings::default()).expect("plan"))
        .collect();
    let solve = median(plans.iter().map(|p| p.solve_s).collect());
    let wall = median(plans.iter().map(|p| p.wall_s).collect());
    println!(
        "planner on {} ({:.0} m at 2 m): Clarabel solve median {solve:.3} s, with building {wall:.3} s (target < 0.5 s), bound {:.1} J, {} iterations",
        presets::DEFAULT_TRACK,
        track.meta.lap_length_m,
        plans[0].bound_j,
        plans[0].iterations
    );

    if quick {
        return;
    }
    let bin = concat!(env!("CARGO_MANIFEST_DIR"), "/target/release/ecotwin");
    if !std::path::Path::new(bin).exists() {
        println!("optimize compare: skipped ({bin} not built; run `cargo build --release`)");
        return;
    }
    let dir = std::env::temp_dir().join(format!("ecotwin-bench-compare-{}", std::process::id()));
    let t0 = Instant::now();
    let out = Command::new(bin)
        .args(["optimize", "compare", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .expect("running optimize compare");
    let t = t0.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    println!(
        "optimize compare end to end (default lap, default GA budgets): {t:.2} s (target < 30 s)"
    );
}
