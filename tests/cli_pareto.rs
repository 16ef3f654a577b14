//! `ecotwin pareto` through the real binary: the JSON and files, the policies re-simulated
//! by `simulate`, three objectives, interruption, and refused input.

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

/// A short NSGA-II run on the SEM car's lap.
fn pareto(out_dir: &Path, extra: &[&str]) -> std::process::Output {
    ecotwin()
        .args([
            "pareto",
            "--vehicle",
            "sem-uc",
            "--population",
            "24",
            "--generations",
            "8",
            "--seed",
            "2",
            "--quiet",
            "--json",
        ])
        .args(extra)
        .arg("--out")
        .arg(out_dir)
        .output()
        .unwrap()
}

/// Every front point's policy re-simulates to its objectives, and the knee is one of them.
#[test]
fn front_policies_resimulate_to_their_objectives() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("p");
    let s = json(&pareto(&out_dir, &[]));
    assert_eq!(
        s["objective_names"],
        serde_json::json!(["energy_j", "lap_time_s"])
    );
    assert_eq!(s["evaluations"].as_u64(), Some(24 * 9));
    assert!(s["wall_s"].as_f64().unwrap() > 0.0);
    let front = s["front"].as_array().unwrap();
    assert!(front.len() >= 3, "{} points", front.len());
    let mut last_energy = 0.0;
    for p in front {
        assert_eq!(p["feasible"], true, "{p}");
        assert_eq!(p["variables"].as_object().unwrap().len(), 48);
        let e = p["objectives"]["energy_j"].as_f64().unwrap();
        assert!(e >= last_energy, "sorted by energy");
        last_energy = e;
    }
    // the front trades energy against time: the cheapest lap is the slowest
    let t = |p: &serde_json::Value| p["objectives"]["lap_time_s"].as_f64().unwrap();
    assert!(t(&front[0]) > t(&front[front.len() - 1]));
    let knee = &s["knee"];
    assert!(front.iter().any(|p| p["point"] == knee["point"]));
    assert!(s["knee_method"].as_str().unwrap().contains("Das 1999"));
    for p in [&front[0], knee] {
        let file = p["policy_file"].as_str().unwrap();
        let sim = json(
            &ecotwin()
                .args(["simulate", "--strategy", file, "--json"])
                .output()
                .unwrap(),
        );
        assert_eq!(sim["feasible"], true);
        assert!(
            (sim["energy_j"].as_f64().unwrap() - p["objectives"]["energy_j"].as_f64().unwrap())
                .abs()
                < 1e-6
        );
        assert!((sim["time_s"].as_f64().unwrap() - t(p)).abs() < 1e-9);
    }
    for f in [
        "front.csv",
        "front.svg",
        "front.png",
        "knee.json",
        "summary.json",
        "history.csv",
        "checkpoint.json",
    ] {
        assert!(out_dir.join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(out_dir.join("front.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("point,feasible,violation,energy_j,lap_time_s,p1_delay_s,p1_ramp_s"));
    assert_eq!(lines.count(), front.len());
    let policies = std::fs::read_dir(out_dir.join("policies")).unwrap().count();
    assert_eq!(policies, front.len());
    // a resumed run with another seed is refused
    let refused = ecotwin()
        .args([
            "pareto",
            "--vehicle",
            "sem-uc",
            "--quiet",
            "--resume",
            "--seed",
            "3",
            "--out",
        ])
        .arg(&out_dir)
        .output()
        .unwrap();
    assert!(!refused.status.success());
    assert!(
        String::from_utf8_lossy(&refused.stderr).contains("--seed 3 conflicts with the checkpoint")
    );
}

/// Three objectives: energy, lap time and peak current, plotted as pairwise projections.
#[test]
fn three_objectives_give_three_projections() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("p3");
    let s = json(&pareto(
        &out_dir,
        &["--objectives", "energy,lap_time,peak_current"],
    ));
    assert_eq!(s["objective_names"].as_array().unwrap().len(), 3);
    let svg = std::fs::read_to_string(out_dir.join("front.svg")).unwrap();
    for title in [
        "lap time against lap energy",
        "peak battery current against lap energy",
        "peak battery current against lap time",
    ] {
        assert!(svg.contains(title), "{title}");
    }
    // energy vs peak current alone
    let s = json(&pareto(
        &dir.path().join("p2"),
        &["--objectives", "energy,peak_current"],
    ));
    assert_eq!(
        s["objective_names"],
        serde_json::json!(["energy_j", "peak_current_a"])
    );
}

#[test]
fn bad_objectives_and_vehicles_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let err = |extra: &[&str]| {
        let o = pareto(&dir.path().join("x"), extra);
        assert!(!o.status.success());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let e = err(&["--objectives", "energy,qloss"]);
    assert!(
        e.contains("unknown objective `qloss` for the lap (known: energy, lap_time, peak_current)"),
        "{e}"
    );
    let e = err(&["--objectives", "energy"]);
    assert!(e.contains("1 objectives: expected two or three"), "{e}");
    let o = ecotwin()
        .args(["pareto", "--vehicle", "compact-bev", "--quiet", "--out"])
        .arg(dir.path().join("y"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        e.contains(
            "problems for a PMSM bus (e.g. ebus-12m) and for throttle-driven cars (e.g. sem-uc)"
        ),
        "{e}"
    );
}

/// Ctrl-C writes the front so far and exits 130.
#[cfg(unix)]
#[test]
fn interrupt_writes_the_front_and_exits_130() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("p");
    let out = common::interrupt_after_first_checkpoint("pareto", "20", &out_dir);
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(s["termination"], "stopped");
    assert!(!s["front"].as_array().unwrap().is_empty());
    assert!(out_dir.join("front.csv").exists());
}

/// A bare `pareto` is the bus on WLTC class 3 low: every front point's policy file drives
/// `simulate` to its capacity loss, SoC use and lateness, and the knee is set against the
/// aggressive policy (which ages the battery more).
#[test]
fn the_bus_front_policies_resimulate_and_the_knee_is_set_against_the_aggressive_policy() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("bus");
    let s = json(
        &ecotwin()
            .args([
                "pareto",
                "--population",
                "12",
                "--generations",
                "3",
                "--quiet",
                "--json",
                "--out",
            ])
            .arg(&out_dir)
            .output()
            .unwrap(),
    );
    assert_eq!(s["vehicle"], "ebus-12m");
    assert_eq!(s["track"], "wltc3-low");
    assert_eq!(
        s["objective_names"],
        serde_json::json!(["q_loss_pct", "delta_soc", "lateness_s"])
    );
    let front = s["front"].as_array().unwrap();
    assert!(!front.is_empty());
    for p in front.iter().take(3) {
        let policy = p["policy_file"].as_str().unwrap();
        let sim = json(
            &ecotwin()
                .args([
                    "simulate",
                    "--vehicle",
                    "ebus-12m",
                    "--cycle",
                    "wltc3-low",
                    "--json",
                    "--policy",
                    policy,
                ])
                .output()
                .unwrap(),
        );
        let o = &p["objectives"];
        let q = sim["ageing"]["models"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["model"] == "suri-onori-2016")
            .unwrap()["q_loss_pct"]
            .as_f64()
            .unwrap();
        assert!((q - o["q_loss_pct"].as_f64().unwrap()).abs() < 1e-12, "{p}");
        let dsoc = sim["delta_soc"].as_f64().unwrap();
        assert!((dsoc - o["delta_soc"].as_f64().unwrap()).abs() < 1e-12);
        let late = sim["tracking"]["lateness_max_s"].as_f64().unwrap();
        assert!((late - o["lateness_s"].as_f64().unwrap()).abs() < 1e-9);
    }
    let v = &s["versus_aggressive"];
    assert_eq!(v["aggressive"]["feasible"], true, "{v}");
    let (qk, qa) = (
        v["knee"]["q_loss_pct"].as_f64().unwrap(),
        v["aggressive"]["q_loss_pct"].as_f64().unwrap(),
    );
    assert!(qk < qa, "{v}");
    let red = v["q_loss_reduction_pct"].as_f64().unwrap();
    assert!((red - 100.0 * (1.0 - qk / qa)).abs() < 1e-9);
    assert!(v["life_extension_years"].as_f64().unwrap() > 0.0, "{v}");
    assert!(out_dir.join("front.png").exists() && out_dir.join("knee.json").exists());
}
