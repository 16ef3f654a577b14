//! The optimiser through the real binary: outputs, re-simulation, interruption and resume.

use std::path::Path;
use std::process::Command;

mod common;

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
            "ga",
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
    let out = common::interrupt_after_first_checkpoint("optimize ga", "40", &out_dir);
    assert_eq!(out.status.code(), Some(130), "Ctrl-C exits 130");
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("interrupted"));
    assert_eq!(s["termination"], "stopped");
    let generations = s["generations"].as_u64().unwrap();
    assert!((1..100000).contains(&generations));
    assert!(Path::new(s["strategy_file"].as_str().unwrap()).exists());
    // the checkpoint was written before the exit, and says the run was stopped
    let ck: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("checkpoint.json")).unwrap())
            .unwrap();
    assert_eq!(ck["termination"], "stopped");
    assert_eq!(ck["generation"].as_u64(), Some(generations));
    // a conflicting seed or population is refused, naming the checkpoint's
    for (flag, value, saved) in [("--seed", "9", "1"), ("--population", "30", "40")] {
        let refused = ecotwin()
            .args([
                "optimize", "ga", "--quiet", "--resume", flag, value, "--out",
            ])
            .arg(&out_dir)
            .output()
            .unwrap();
        assert!(!refused.status.success());
        let err = String::from_utf8_lossy(&refused.stderr);
        assert!(
            err.contains(&format!("{flag} {value} conflicts with the checkpoint"))
                && err.contains(&format!("({flag} {saved})")),
            "{err}"
        );
    }
    // resume to a few generations more
    let target = generations + 3;
    let r = json(
        &ecotwin()
            .args([
                "optimize",
                "ga",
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
    // the resumed run reports its own seed and population
    assert_eq!(
        (r["seed"].as_u64(), r["population"].as_u64()),
        (Some(1), Some(40))
    );
}

/// A new run over an unfinished checkpoint keeps it as `.bak`; over a finished one it does
/// not.
#[test]
fn a_new_run_keeps_an_unfinished_checkpoint_as_bak() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("ga");
    let run = |extra: &[&str]| {
        ecotwin()
            .args([
                "optimize",
                "ga",
                "--population",
                "12",
                "--generations",
                "2",
                "--quiet",
                "--json",
            ])
            .args(extra)
            .arg("--out")
            .arg(&out_dir)
            .output()
            .unwrap()
    };
    json(&run(&[]));
    let ck = out_dir.join("checkpoint.json");
    let bak = out_dir.join("checkpoint.json.bak");
    json(&run(&[]));
    assert!(!bak.exists(), "a finished run is simply replaced");
    // make the checkpoint look like a run killed at generation 1
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&ck).unwrap()).unwrap();
    v["termination"] = serde_json::Value::Null;
    let unfinished = serde_json::to_string_pretty(&v).unwrap();
    std::fs::write(&ck, &unfinished).unwrap();
    let out = run(&["--seed", "4"]);
    json(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("holds an unfinished run (generation 2, not finished)"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&bak).unwrap(), unfinished);
    let new: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&ck).unwrap()).unwrap();
    assert_eq!(new["data"]["settings"]["seed"], 4);
}

/// Generation 0 depends on the seed (Owen-scrambled Sobol points) unless the published
/// unscrambled start is asked for.
#[test]
fn generation_0_depends_on_the_seed() {
    let dir = tempfile::tempdir().unwrap();
    let population = |seed: &str, extra: &[&str]| {
        let out_dir = dir.path().join(format!("s{seed}{}", extra.len()));
        json(
            &ecotwin()
                .args([
                    "optimize",
                    "ga",
                    "--population",
                    "8",
                    "--generations",
                    "0",
                    "--quiet",
                    "--json",
                    "--seed",
                    seed,
                ])
                .args(extra)
                .arg("--out")
                .arg(&out_dir)
                .output()
                .unwrap(),
        );
        let ck: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out_dir.join("checkpoint.json")).unwrap(),
        )
        .unwrap();
        ck["data"]["population"].clone()
    };
    assert_ne!(population("1", &[]), population("7", &[]));
    let published = ["--unscrambled-start"];
    assert_eq!(population("1", &published), population("7", &published));
}

/// A run that cannot write its outputs fails with the path and leaves no stray file (the
/// results are staged and moved into place together, `ecotwin::io::staged`, whose unit
/// tests cover a failure part-way).
#[test]
fn a_failed_write_leaves_no_partial_results() {
    let dir = tempfile::tempdir().unwrap();
    let file_out = dir.path().join("plain-file");
    std::fs::write(&file_out, "not a directory").unwrap();
    let out = ecotwin()
        .args([
            "optimize",
            "ga",
            "--population",
            "8",
            "--generations",
            "1",
            "--quiet",
            "--out",
        ])
        .arg(&file_out)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(&file_out.display().to_string()), "{err}");
    assert_eq!(
        std::fs::read_to_string(&file_out).unwrap(),
        "not a directory"
    );
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["plain-file"], "nothing else written");
}
