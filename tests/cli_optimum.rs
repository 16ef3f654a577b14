//! The optimum through the real binary: the default `optimize` (the DP), `compare`, races,
//! and the GA's flags refused where no GA runs.

use std::process::Command;

fn ecotwin(dir: &std::path::Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ecotwin"));
    c.current_dir(dir);
    c
}

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn f(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` missing in {v}"))
}

/// A bare `optimize` is the DP: feasible, in time, re-simulated within 0.5 % of its own
/// value, and its strategy file drives `simulate` to the same energy.
#[test]
fn bare_optimize_is_the_dp_and_its_plan_simulates_to_the_same_energy() {
    let dir = tempfile::tempdir().unwrap();
    let s = json(
        &ecotwin(dir.path())
            .args(["optimize", "--json", "--quiet"])
            .output()
            .unwrap(),
    );
    assert_eq!(s["method"], "dp");
    assert_eq!(s["feasible"], true, "{s}");
    assert!(f(&s, "time_s") <= f(&s, "time_limit_s"));
    let own = f(&s["details"], "dp_energy_j");
    assert!(
        (f(&s, "energy_j") / own - 1.0).abs() < 0.005,
        "re-simulated {} J against the DP's {own} J",
        f(&s, "energy_j")
    );
    let strategy = dir.path().join(s["strategy_file"].as_str().unwrap());
    let sim = json(
        &ecotwin(dir.path())
            .args(["simulate", "--json", "--strategy"])
            .arg(&strategy)
            .output()
            .unwrap(),
    );
    assert_eq!(sim["feasible"], true);
    assert!((f(&sim, "energy_j") - f(&s, "energy_j")).abs() < 1e-6);
}

/// The table: the bound below the DP, the DP at or below every feasible plan, and the gaps
/// computed against the DP's re-simulated energy.
#[test]
fn compare_orders_bound_dp_and_every_feasible_plan() {
    let dir = tempfile::tempdir().unwrap();
    let s = json(
        &ecotwin(dir.path())
            .args([
                "optimize",
                "compare",
                "--population",
                "20",
                "--generations",
                "4",
                "--json",
                "--quiet",
                "--out",
                "cmp",
            ])
            .output()
            .unwrap(),
    );
    let rows = s["rows"].as_array().unwrap();
    let methods: Vec<&str> = rows.iter().map(|r| r["method"].as_str().unwrap()).collect();
    assert_eq!(
        methods,
        ["reference", "ga", "planner", "bound", "dp", "hybrid"]
    );
    let energy = |m: &str| f(rows.iter().find(|r| r["method"] == m).unwrap(), "energy_j");
    let dp = energy("dp");
    assert!(energy("bound") <= dp, "bound {} > dp {dp}", energy("bound"));
    for r in rows {
        for key in ["energy_j", "km_per_kwh", "gap_to_dp_pct", "wall_s"] {
            assert!(r[key].is_number(), "`{key}` in {r}");
        }
        let gap = 100.0 * (f(r, "energy_j") / dp - 1.0);
        assert!((f(r, "gap_to_dp_pct") - gap).abs() < 1e-6, "{r}");
        if r["feasible"] == true {
            assert!(f(r, "energy_j") >= dp - 1e-6, "{r} below the DP's {dp} J");
        }
    }
    for file in ["compare.csv", "summary.json", "lap-comparison.png"] {
        assert!(dir.path().join("cmp").join(file).exists(), "{file}");
    }
}

/// A race of two laps with a stop in mid-lap: feasible, both stops driven through, and the
/// laps' energies add up to the run's.
#[test]
fn a_race_with_a_mid_lap_stop_is_feasible_and_books_each_lap() {
    let dir = tempfile::tempdir().unwrap();
    let s = json(
        &ecotwin(dir.path())
            .args([
                "optimize",
                "--laps",
                "2",
                "--lap-stop",
                "--stop-position-m",
                "800",
                "--stop-dwell-s",
                "5",
                "--json",
                "--quiet",
            ])
            .output()
            .unwrap(),
    );
    assert_eq!(s["feasible"], true, "{s}");
    assert_eq!(
        s["reference_feasible"], false,
        "a one-lap reference cannot race"
    );
    let laps: Vec<f64> = s["lap_energy_j"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(laps.len(), 2);
    assert!(laps.iter().all(|&e| e > 5000.0), "{laps:?}");
    assert!((laps.iter().sum::<f64>() - f(&s, "energy_j")).abs() < 1.0);
    let own = f(&s["details"], "dp_energy_j");
    assert!((f(&s, "energy_j") / own - 1.0).abs() < 0.005);
}

/// Methods without a population refuse the GA's flags instead of ignoring them.
#[test]
fn the_dp_refuses_the_genetic_algorithms_flags() {
    let dir = tempfile::tempdir().unwrap();
    let out = ecotwin(dir.path())
        .args(["optimize", "--population", "4", "--seed", "2"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        err.trim(),
        "error: `optimize dp` does not take --population, --seed: they are for the genetic algorithm (`optimize ga` or `optimize hybrid`)"
    );
    let out = ecotwin(dir.path())
        .args(["optimize", "bound", "--resume"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("`optimize bound` does not take --resume")
    );
}

/// The GA's table says so too when the one-lap reference cannot drive the race.
#[test]
fn the_ga_claims_no_improvement_over_an_infeasible_reference() {
    let dir = tempfile::tempdir().unwrap();
    let s = json(
        &ecotwin(dir.path())
            .args([
                "optimize",
                "ga",
                "--laps",
                "2",
                "--population",
                "8",
                "--generations",
                "1",
                "--json",
                "--quiet",
            ])
            .output()
            .unwrap(),
    );
    assert_eq!(s["reference_feasible"], false, "{s}");
    let out = ecotwin(dir.path())
        .args([
            "optimize",
            "ga",
            "--laps",
            "2",
            "--population",
            "8",
            "--generations",
            "1",
            "--quiet",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("the reference is infeasible on this run"),
        "{text}"
    );
}
