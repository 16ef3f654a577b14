//! `ecotwin calibrate --mode forward` from the command line: a car 25 kg heavier, with a 15 %
//! stronger motor and C_rr 0.0035, drives the reference throttle on a straight flat track
//! (`simulate --out`, whose trace is a telemetry file in the schema); the preset `sem-uc` is
//! fitted to that trace, and the fitted car is what `compare`, `simulate` and `optimize` take.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn ecotwin(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ecotwin"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

fn ok_json(dir: &Path, args: &[&str]) -> Value {
    let o = ecotwin(dir, args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn stderr_of_failure(dir: &Path, args: &[&str]) -> String {
    let o = ecotwin(dir, args);
    assert!(!o.status.success(), "{args:?} should fail");
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// The true car (from the preset's file) and a straight flat 5 km track, then the trace.
fn test_day(dir: &Path) {
    let o = ecotwin(dir, &["vehicle", "show", "sem-uc"]);
    let preset = String::from_utf8(o.stdout).unwrap();
    let truth = preset
        .replace("vehicle_mass_kg = 92.0", "vehicle_mass_kg = 117.0")
        .replace(
            "torque_constant_nm_per_a = 0.0934",
            "torque_constant_nm_per_a = 0.10741",
        )
        .replacen("crr = 0.0020", "crr = 0.0035", 1);
    assert_ne!(truth, preset);
    std::fs::write(dir.join("truth.toml"), truth).unwrap();
    let mut csv = String::from("distance_m,elevation_m\n");
    for k in 0..=50 {
        csv.push_str(&format!("{},0.0\n", k * 100));
    }
    std::fs::write(dir.join("straight.csv"), csv).unwrap();
    std::fs::write(
        dir.join("straight.toml"),
        "name = \"straight\"\nprofile_csv = \"straight.csv\"\nclosed_loop = false\nlap_length_m = 5000.0\nlaps = 1\nmin_average_speed_kmh = 5.0\nstanding_start = true\nfinal_stop = false\n",
    )
    .unwrap();
    simulate_truth(dir);
}

/// The truth car's run of the reference strategy on the straight, written as `trace.csv`.
fn simulate_truth(dir: &Path) {
    let o = ecotwin(
        dir,
        &[
            "simulate",
            "--vehicle",
            "truth.toml",
            "--track",
            "straight.toml",
            "--strategy",
            "reference",
            "--out",
            "trace.csv",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `calibrate --mode forward` of `sem-uc` on the trace, fitting `params`, as JSON.
/// `calibrate --mode forward` of `sem-uc` on the trace, writing `cal.toml`; `extra` follows.
fn forward_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "calibrate",
        "--mode",
        "forward",
        "--vehicle",
        "sem-uc",
        "--telemetry",
        "trace.csv",
        "--out",
        "cal.toml",
    ];
    a.extend_from_slice(extra);
    a
}

fn fit_json(d: &Path, params: &str) -> Value {
    ok_json(d, &forward_args(&["--params", params, "--json"]))
}

fn param<'a>(fit: &'a Value, name: &str) -> &'a Value {
    fit["fit"]["params"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == name)
        .unwrap()
}

#[test]
fn a_forward_fit_recovers_the_car_and_the_fitted_file_is_used_everywhere() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    test_day(d);
    let fit = fit_json(d, "mass_kg,torque_constant_nm_per_a,crr");
    for (name, truth) in [
        ("mass_kg", 187.0),
        ("torque_constant_nm_per_a", 0.10741),
        ("crr", 0.0035),
    ] {
        let p = param(&fit, name);
        assert_eq!(p["written"], true, "{p}");
        let v = p["value"].as_f64().unwrap();
        assert!((v / truth - 1.0).abs() < 0.02, "{name}: {v} vs {truth}");
    }
    // the fitted file runs in compare (forward), simulate and optimize
    let cmp = |vehicle: &str| {
        let c = ok_json(
            d,
            &[
                "compare",
                "--vehicle",
                vehicle,
                "--telemetry",
                "trace.csv",
                "--json",
            ],
        );
        c["trips"][0]["speed_rmse_mps"].as_f64().unwrap()
    };
    let (before, after) = (cmp("sem-uc"), cmp("cal.toml"));
    assert!(after < 0.2 * before, "speed RMSE {after} vs {before}");
    assert!(after < 0.05, "speed RMSE {after}");
    let sim = ecotwin(d, &["simulate", "--vehicle", "cal.toml", "--json"]);
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let text = std::fs::read_to_string(d.join("cal.toml")).unwrap();
    assert!(
        text.contains("calibrated in forward mode (mass_kg, torque_constant_nm_per_a, crr)"),
        "{text}"
    );
}

/// A car whose electronics draw 0.15 A: the standby current is identified from the gliding
/// rows (where it is the model's only current) and written, with the other parameters
/// fitted around it; a file without the key keeps 0, so the fit has something to find.
#[test]
fn the_standby_current_is_identified_from_the_gliding_rows() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    test_day(d);
    let truth = std::fs::read_to_string(d.join("truth.toml")).unwrap();
    let with_standby = truth.replacen(
        "[controller]\n",
        "[controller]\nstandby_current_a = 0.15\n",
        1,
    );
    assert_ne!(with_standby, truth);
    std::fs::write(d.join("truth.toml"), with_standby).unwrap();
    simulate_truth(d);
    let fit = fit_json(d, "mass_kg,torque_constant_nm_per_a,crr,standby_current_a");
    let p = param(&fit, "standby_current_a");
    assert_eq!(p["written"], true, "{p}");
    let v = p["value"].as_f64().unwrap();
    assert!((v / 0.15 - 1.0).abs() < 0.01, "standby {v} A");
    assert!(p["sd"].as_f64().unwrap() < 0.01, "{p}");
    for (name, truth) in [("mass_kg", 187.0), ("crr", 0.0035)] {
        let v = param(&fit, name)["value"].as_f64().unwrap();
        assert!((v / truth - 1.0).abs() < 0.02, "{name}: {v} vs {truth}");
    }
    let text = std::fs::read_to_string(d.join("cal.toml")).unwrap();
    let written: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("standby_current_a = "))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no standby_current_a in {text}"));
    assert_eq!(written, v);
}

#[test]
fn the_current_limit_the_trace_never_reaches_is_not_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    test_day(d);
    // the reference throttle peaks at 90 % on a rolling car: the 25 A limit holds only for
    // the first instants of the launch, which do not determine it
    let fit = fit_json(d, "mass_kg,max_current_a");
    let lim = param(&fit, "max_current_a");
    if lim["written"] == true {
        let v = lim["value"].as_f64().unwrap();
        let sd = lim["sd"].as_f64().unwrap();
        assert!((v - 25.0).abs() <= 3.0 * sd, "{lim}");
    } else {
        assert!(lim["reason"].as_str().unwrap().len() > 10, "{lim}");
        let text = std::fs::read_to_string(d.join("cal.toml")).unwrap();
        assert!(text.contains("max_current_a = 25.0"), "{text}");
    }
}

/// `--plot DIR` draws each piece: the logged speed and current with those of the car as
/// given and of the fitted car, as SVG and PNG, and names the figure in the text output.
#[test]
fn plot_draws_the_log_against_both_cars() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    test_day(d);
    let o = ecotwin(d, &forward_args(&["--plot", "figs"]));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("figure: figs/forward-trace-1.png"),
        "{stdout}"
    );
    let svg = std::fs::read_to_string(d.join("figs/forward-trace-1.svg")).unwrap();
    for text in [
        "Speed",
        "Battery current",
        "log",
        "car as given",
        "fitted car",
    ] {
        assert!(svg.contains(text), "{text} missing from the figure");
    }
    let png = std::fs::read(d.join("figs/forward-trace-1.png")).unwrap();
    assert!(
        png.starts_with(b"\x89PNG") && png.len() > 10_000,
        "{}",
        png.len()
    );
    assert!(d.join("cal.toml").exists());
    // the run record that `ecotwin report figs` reads
    assert!(d.join("figs/run.json").exists() && d.join("figs/summary.json").exists());
}

/// A second log of the true car: the first 60 % of `trace.csv`, as `short.csv`.
fn short_session(d: &Path) {
    let trace = std::fs::read_to_string(d.join("trace.csv")).unwrap();
    let lines: Vec<&str> = trace.lines().collect();
    let short = lines[..lines.len() * 6 / 10].join("\n") + "\n";
    std::fs::write(d.join("short.csv"), short).unwrap();
}

/// [`forward_args`] with `short.csv` as a second log.
fn two_log_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = forward_args(extra);
    a.extend(["--telemetry", "short.csv"]);
    a
}

/// `--test 2` holds the second log out: the car is fitted on the first alone (one piece),
/// and the held-out log, driven through it, follows its speed far better than through the
/// preset. `--test` with `--cv` and a log number out of range are refused.
#[test]
fn test_logs_are_not_fitted_on_and_are_scored_through_the_fitted_car() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    test_day(d);
    short_session(d);
    let o = ok_json(d, &two_log_args(&["--test", "2", "--json"]));
    assert_eq!(o["fit"]["pieces"], 1, "{}", o["fit"]);
    assert_eq!(o["before"].as_array().unwrap().len(), 1);
    let rmse = |k: &str| o[k][0]["speed_rmse_mps"].as_f64().unwrap();
    assert_eq!(o["test_after"][0]["file"], "short", "{o}");
    assert!(rmse("test_after") < 0.5 * rmse("test_before"), "{o}");
    for (extra, want) in [
        (
            ["--test", "2", "--cv", "loo"].as_slice(),
            "does not take --test",
        ),
        (
            ["--test", "3"].as_slice(),
            "--test 3: expected a trip number from 1 to 2",
        ),
    ] {
        let e = stderr_of_failure(d, &two_log_args(extra));
        assert!(e.contains(want), "{e}");
    }
}

/// `--cv loo` leaves one log out: with two logs of the true car (the whole run, and its
/// first 60 % as a shorter session), each is driven through the car fitted on the other and
/// follows its speed far better than the preset, which runs past each route's end (so its
/// energy is not scored) where the fitted car stays on it and is scored. One log is refused,
/// with the flag named, before anything is fitted or written.
#[test]
fn cv_loo_fits_on_the_other_logs_and_scores_the_held_out_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    test_day(d);
    short_session(d);
    let cv = &ok_json(d, &two_log_args(&["--cv", "loo", "--json"]))["cross_validation"];
    let logs = cv["logs"].as_array().unwrap();
    assert_eq!(logs.len(), 2, "{cv}");
    for l in logs {
        assert!(!l["written"].as_array().unwrap().is_empty(), "{l}");
        let (b, a) = (&l["before"][0], &l["after"][0]);
        let rmse = |r: &Value| r["speed_rmse_mps"].as_f64().unwrap();
        assert!(
            rmse(a) < 0.5 * rmse(b),
            "{}: {} vs {}",
            l["log"],
            rmse(a),
            rmse(b)
        );
    }
    let f = |k: &str| cv[k].as_f64().unwrap();
    assert!(
        f("mean_speed_rmse_after_mps") < 0.5 * f("mean_speed_rmse_before_mps"),
        "{cv}"
    );
    // the preset runs past the end of each held-out route, so its energy is never scored;
    // the car fitted on the other log stays on it and is scored
    assert!(cv["mean_abs_energy_error_before_pct"].is_null(), "{cv}");
    assert!(f("mean_abs_energy_error_after_pct") < 10.0, "{cv}");
    std::fs::remove_file(d.join("cal.toml")).unwrap();
    let e = stderr_of_failure(d, &forward_args(&["--cv", "loo"]));
    assert!(
        e.contains("--cv loo") && e.contains("at least two logs"),
        "{e}"
    );
    assert!(!d.join("cal.toml").exists());
}

#[test]
fn bad_input_names_the_flag_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    test_day(d);
    let base = ["calibrate", "--telemetry", "trace.csv", "--out", "cal.toml"];
    let run = |extra: &[&str]| {
        let mut a: Vec<&str> = base.to_vec();
        a.extend_from_slice(extra);
        stderr_of_failure(d, &a)
    };
    let e = run(&[
        "--vehicle",
        "sem-uc",
        "--mode",
        "forward",
        "--params",
        "mass",
    ]);
    assert!(e.contains("--params mass") && e.contains("mass_kg"), "{e}");
    let e = run(&[
        "--vehicle",
        "sem-uc",
        "--mode",
        "forward",
        "--effects",
        "aux",
    ]);
    assert!(e.contains("--effects with --mode forward"), "{e}");
    let e = run(&["--vehicle", "compact-bev", "--mode", "forward"]);
    assert!(
        e.contains("--mode forward needs a throttle-driven car"),
        "{e}"
    );
    let e = run(&["--vehicle", "sem-uc", "--params", "crr"]);
    assert!(e.contains("add --mode forward"), "{e}");
    let e = run(&[
        "--vehicle",
        "sem-uc",
        "--mode",
        "forward",
        "--params",
        "crr,crr",
    ]);
    assert!(e.contains("`crr` is named twice"), "{e}");
    assert!(!d.join("cal.toml").exists());
}

/// On the RAKATA log the fitted car stays on the logged route, so its piece is scored, and
/// its speed and current follow the log more closely than the reference car's.
#[test]
fn rakata_forward_fit_is_scored() {
    let log = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/real/rakata-sem-urban/datalog22nov.csv");
    if !log.exists() {
        eprintln!(
            "skipped: {} not found (the RAKATA log lives outside the repository)",
            log.display()
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let log = log.to_str().unwrap();
    let fit = ok_json(
        dir.path(),
        &[
            "calibrate",
            "--mode",
            "forward",
            "--vehicle",
            "sem-uc",
            "--mapping",
            "rakata-sem",
            "--telemetry",
            log,
            "--out",
            "cal.toml",
            "--json",
        ],
    );
    let (b, a) = (&fit["before"][0], &fit["after"][0]);
    assert!(b["energy_error_pct"].is_null(), "{b}");
    assert!(a["energy_error_pct"].is_number(), "{a}");
    for key in ["speed_rmse_mps", "current_rmse_a"] {
        assert!(a[key].as_f64() < b[key].as_f64(), "{key}: {a} vs {b}");
    }
}
