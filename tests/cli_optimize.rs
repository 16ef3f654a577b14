//! The optimiser through the real binary: outputs, re-simulation, interruption and resume.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn ecotwin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ecotwin"))
}

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Every reported plan is feasible when re-simulated by `simulate`, with the same energy.
#[test]
fn optimized_plan_is_feasible_when_resimulated() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("ga");
    let out = ecotwin()
        .args([
            "optimize",
            "--population",
            "24",
            "--generations",
            "6",
            "--seed",
            "3",
            "--quiet",
            "--json",
            "--out",
        ])
        .arg(&out_dir)
        .output()
        .unwrap();
    let s = json(&out);
    for key in [
        "energy_j",
        "km_per_kwh",
        "reference_energy_j",
        "improvement_pct",
        "feasible",
        "max_battery_current_a",
        "distance_m",
        "time_s",
        "evaluations",
        "wall_s",
        "strategy_file",
    ] {
        assert!(!s[key].is_null(), "missing `{key}` in {s}");
    }
    assert_eq!(s["evaluations"].as_u64(), Some(24 + 6 * 22)); // elites are not re-evaluated
    let strategy = s["strategy_file"].as_str().unwrap();
    assert!(Path::new(strategy).exists());
    let sim = json(
        &ecotwin()
            .args(["simulate", "--strategy", strategy, "--json"])
            .output()
            .unwrap(),
    );
    assert_eq!(sim["feasible"], s["feasible"]);
    assert!((sim["energy_j"].as_f64().unwrap() - s["energy_j"].as_f64().unwrap()).abs() < 1e-6);
    if s["feasible"] == true {
        assert!(s["max_battery_current_a"].as_f64().unwrap() <= 52.0);
        assert!(s["time_s"].as_f64().unwrap() <= s["time_limit_s"].as_f64().unwrap());
    }
    for f in [
        "history.csv",
        "checkpoint.json",
        "best-trace.csv",
        "summary.json",
    ] {
        assert!(out_dir.join(f).exists(), "{f}");
    }
    let history = std::fs::read_to_string(out_dir.join("history.csv")).unwrap();
    assert_eq!(history.lines().count(), 1 + 7, "header + generations 0..=6");
}

/// Ctrl-C keeps the best so far; `--resume` continues from the checkpoint to the end.
#[cfg(unix)]
#[test]
fn interrupt_keeps_the_best_and_resume_continues() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("ga");
    let child = ecotwin()
        .args([
            "optimize",
            "--population",
            "40",
            "--generations",
            "100000",
            "--quiet",
            "--json",
            "--out",
        ])
        .arg(&out_dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // wait for the first checkpoint, then interrupt
    let start = Instant::now();
    while !out_dir.join("checkpoint.json").exists() && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    let s = json(&out);
    assert!(String::from_utf8_lossy(&out.stderr).contains("interrupted"));
    assert_eq!(s["termination"], "stopped");
    let generations = s["generations"].as_u64().unwrap();
    assert!((1..100000).contains(&generations));
    assert!(Path::new(s["strategy_file"].as_str().unwrap()).exists());
    // resume to a few generations more
    let target = generations + 3;
    let r = json(
        &ecotwin()
            .args([
                "optimize",
                "--population",
                "40",
                "--quiet",
                "--json",
                "--resume",
                "--generations",
                &target.to_string(),
                "--out",
            ])
            .arg(&out_dir)
            .output()
            .unwrap(),
    );
    assert_eq!(r["generations"].as_u64(), Some(target));
    assert!(r["energy_j"].as_f64().unwrap() > 0.0);
}

/// Same seed, same plan, whatever the thread count.
#[test]
fn same_seed_same_plan_on_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let mut plans = Vec::new();
    for threads in ["1", "2"] {
        let out_dir = dir.path().join(threads);
        let s = json(
            &ecotwin()
                .args([
                    "optimize",
                    "--population",
                    "16",
                    "--generations",
                    "3",
                    "--seed",
                    "7",
                    "--quiet",
                    "--json",
                    "--threads",
                    threads,
                    "--out",
                ])
                .arg(&out_dir)
                .output()
                .unwrap(),
        );
        assert_eq!(s["threads"].as_u64().unwrap().to_string(), threads);
        plans.push((
            s["energy_j"].as_f64().unwrap(),
            std::fs::read_to_string(out_dir.join("best-strategy.toml")).unwrap(),
        ));
    }
    assert_eq!(plans[0], plans[1]);
}
