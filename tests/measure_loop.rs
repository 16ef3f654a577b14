//! The measurement loop can be repeated: `diagnose` and `calibrate` start from the effects a
//! vehicle file already carries, so that after one effect is added the next one can be found,
//! and the error falls each round. And the protocol does not leak: `calibrate`'s default effect
//! choice sees the training trips only.
//!
//! Everything goes through the command line, as a user runs it. The synthetic cases are made
//! by `ecotwin synth`; the two-effect case is `shared/data/hidden-effects-dev-v2/case_08`,
//! which lives outside the repository (the test skips with a message when it is absent; its
//! answer key is read only to check).

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn ecotwin(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ecotwin"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(args: &[&str]) -> Value {
    let (ok, stdout, stderr) = ecotwin(args);
    assert!(ok, "ecotwin {args:?} failed: {stderr}");
    serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{e}: {stdout}"))
}

/// `ecotwin synth` of `trips` trips of 600–800 s with one hidden effect into `dir`.
fn synth(dir: &Path, effect: &str, params: &[&str], trips: usize, seed: u64) -> Vec<String> {
    let (trips_s, seed_s) = (trips.to_string(), seed.to_string());
    let mut args = vec![
        "synth",
        "--vehicle",
        "minibus-ev",
        "--effect",
        effect,
        "--trips",
        &trips_s,
        "--seed",
        &seed_s,
        "--duration-s",
        "600",
        "800",
        "--out",
        dir.to_str().unwrap(),
    ];
    for p in params {
        args.extend(["--param", p]);
    }
    let (ok, _, err) = ecotwin(&args);
    assert!(ok, "synth: {err}");
    (1..=trips)
        .map(|k| dir.join(format!("trip_{k:02}.csv")).display().to_string())
        .collect()
}

fn with_trips<'a>(head: &[&'a str], trips: &'a [String], tail: &[&'a str]) -> Vec<&'a str> {
    let mut v = head.to_vec();
    v.push("--telemetry");
    v.extend(trips.iter().map(String::as_str));
    v.extend_from_slice(tail);
    v
}

fn top(d: &Value) -> Option<String> {
    d["top"].as_str().map(str::to_string)
}

/// One step of the loop: diagnose `vehicle`, then calibrate its top effect (default choice)
/// into `out`. Returns (named effect, mean |trip error| before, after).
fn step(vehicle: &str, trips: &[String], out: &Path) -> (Option<String>, f64, f64) {
    let d = json(&with_trips(
        &["diagnose", "--vehicle", vehicle],
        trips,
        &["--json"],
    ));
    let Some(name) = top(&d) else {
        return (
            None,
            d["baseline_mean_abs_trip_error_pct"].as_f64().unwrap(),
            f64::NAN,
        );
    };
    let c = json(&with_trips(
        &["calibrate", "--vehicle", vehicle],
        trips,
        &["--out", out.to_str().unwrap(), "--json"],
    ));
    (
        Some(name),
        c["before"]["mean_abs_trip_error_pct"].as_f64().unwrap(),
        c["after"]["mean_abs_trip_error_pct"].as_f64().unwrap(),
    )
}

#[test]
fn a_calibrated_vehicle_file_carries_its_effect_into_the_next_diagnosis() {
    let dir = tempfile::tempdir().unwrap();
    let trips = synth(dir.path(), "aux", &["extra_w=1500"], 3, 11);
    let bare = dir.path().join("vehicle.json");
    let cal = dir.path().join("calibrated.toml");
    let (first, before, after) = step(bare.to_str().unwrap(), &trips, &cal);
    assert_eq!(first.as_deref(), Some("aux"));
    assert!(after < 0.5 * before, "{before} % → {after} %");
    // the calibrated file is read with its effect: nothing is missing any more, and its
    // nominal error is the calibrated one, not the bare model's
    let d = json(&with_trips(
        &["diagnose", "--vehicle", cal.to_str().unwrap()],
        &trips,
        &["--json"],
    ));
    assert_eq!(top(&d), None, "{}", d["verdict"]);
    let base = d["baseline_mean_abs_trip_error_pct"].as_f64().unwrap();
    assert!(
        (base - after).abs() < 1e-6 * after.max(1.0),
        "{base} vs {after}"
    );
    let text = std::fs::read_to_string(&cal).unwrap();
    assert!(text.contains("name = \"aux\""), "{text}");
}

fn dev_v2() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/hidden-effects-dev-v2");
    if d.exists() {
        Some(d)
    } else {
        eprintln!(
            "skipped: {} not found (the development data live outside the repository)",
            d.display()
        );
        None
    }
}

/// The answer key's effect names in this tool's names.
fn answer_names(dir: &Path, case: &str) -> Vec<String> {
    let a: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join(format!("answers/{case}.json"))).unwrap(),
    )
    .unwrap();
    a["effect"]
        .as_str()
        .unwrap()
        .split('+')
        .map(|n| match n {
            "battery_r" => "battery_resistance".to_string(),
            n => n.to_string(),
        })
        .collect()
}

#[test]
fn two_hidden_effects_are_found_one_after_the_other_and_the_error_falls() {
    let Some(dev) = dev_v2() else { return };
    let case = dev.join("case_08");
    let trips: Vec<String> = (1..=4)
        .map(|k| case.join(format!("trip_{k:02}.csv")).display().to_string())
        .collect();
    let tmp = tempfile::tempdir().unwrap();
    let v0 = case.join("vehicle.json");
    let (v1, v2) = (tmp.path().join("step1.toml"), tmp.path().join("step2.toml"));
    let (n1, e0, e1) = step(v0.to_str().unwrap(), &trips, &v1);
    let (n2, e1b, e2) = step(v1.to_str().unwrap(), &trips, &v2);
    let (n3, e2b, _) = step(v2.to_str().unwrap(), &trips, &tmp.path().join("step3.toml"));
    let report = format!(
        "step 1: {n1:?} {e0:.2} % → {e1:.2} %; step 2: {n2:?} {e1b:.2} % → {e2:.2} %; step 3: {n3:?} at {e2b:.2} %"
    );
    let mut named: Vec<String> = [n1, n2].into_iter().flatten().collect();
    named.sort();
    let mut truth = answer_names(&dev, "case_08");
    truth.sort();
    assert_eq!(named, truth, "{report}");
    assert_eq!(n3, None, "{report}");
    // each step starts where the last ended, and lowers the error
    assert!((e1b - e1).abs() < 1e-6 * e1.max(1.0), "{report}");
    assert!(e1 < e0 && e2 < e1, "{report}");
}

#[test]
fn the_default_choice_never_sees_the_test_trips() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("aux"), dir.path().join("payload"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    let mut trips = synth(&a, "aux", &["extra_w=1500"], 2, 21);
    trips.extend(synth(&b, "payload", &["extra_mass_kg=1500"], 4, 22));
    let vehicle = a.join("vehicle.json");
    let vehicle = vehicle.to_str().unwrap();
    // on all six trips the payload trips dominate: a choice that saw them would differ
    let all = json(&with_trips(
        &["diagnose", "--vehicle", vehicle],
        &trips,
        &["--json"],
    ));
    assert_ne!(top(&all).as_deref(), Some("aux"), "{}", all["verdict"]);
    let out = dir.path().join("cal.toml");
    let c = json(&with_trips(
        &["calibrate", "--vehicle", vehicle],
        &trips,
        &[
            "--test",
            "3,4,5,6",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
    ));
    let fitted: Vec<&str> = c["fitted"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["effect"].as_str().unwrap())
        .collect();
    assert_eq!(fitted, vec!["aux"], "{c}");
}

/// `ecotwin explain` runs the same loop in one command and stops when nothing is significant.
fn explain_steps(vehicle: &str, trips: &[String], out: &Path) -> (Vec<String>, Vec<f64>, String) {
    let e = json(&with_trips(
        &["explain", "--vehicle", vehicle],
        trips,
        &["--out", out.to_str().unwrap(), "--json"],
    ));
    let steps = e["steps"].as_array().unwrap();
    let names = steps
        .iter()
        .map(|s| s["effect"].as_str().unwrap().to_string())
        .collect();
    let mut errors = vec![e["start_train"]["mean_abs_trip_error_pct"]
        .as_f64()
        .unwrap()];
    errors.extend(
        steps
            .iter()
            .map(|s| s["train"]["mean_abs_trip_error_pct"].as_f64().unwrap()),
    );
    (names, errors, e["stopped"].as_str().unwrap().to_string())
}

#[test]
fn explain_names_the_hidden_effect_and_stops() {
    let dir = tempfile::tempdir().unwrap();
    let trips = synth(dir.path(), "aux", &["extra_w=1500"], 3, 11);
    let v = dir.path().join("vehicle.json");
    let (names, errors, stopped) =
        explain_steps(v.to_str().unwrap(), &trips, &dir.path().join("x.toml"));
    assert_eq!(names, vec!["aux"], "{stopped}");
    assert!(errors[1] < 0.5 * errors[0], "{errors:?}");
    assert!(stopped.starts_with("nothing significant"), "{stopped}");
    let Some(dev) = dev_v2() else { return };
    let case = dev.join("case_08");
    let trips: Vec<String> = (1..=4)
        .map(|k| case.join(format!("trip_{k:02}.csv")).display().to_string())
        .collect();
    let v = case.join("vehicle.json");
    let (mut names, errors, stopped) =
        explain_steps(v.to_str().unwrap(), &trips, &dir.path().join("y.toml"));
    names.sort();
    let mut truth = answer_names(&dev, "case_08");
    truth.sort();
    assert_eq!(names, truth, "{errors:?} {stopped}");
    assert!(errors.windows(2).all(|w| w[1] < w[0]), "{errors:?}");
    assert!(stopped.starts_with("nothing significant"), "{stopped}");
}

/// `explain --plot DIR` draws the table as a figure: a bar per step for the training trips
/// and one for the held-out trips, labelled with the effect added, and the fitted sizes
/// under the bars.
#[test]
fn explain_draws_its_steps() {
    let dir = tempfile::tempdir().unwrap();
    let trips = synth(dir.path(), "aux", &["extra_w=1500"], 3, 11);
    let v = dir.path().join("vehicle.json");
    let plot = dir.path().join("fig");
    let out = dir.path().join("x.toml");
    let (ok, stdout, stderr) = ecotwin(&with_trips(
        &["explain", "--vehicle", v.to_str().unwrap()],
        &trips,
        &[
            "--test",
            "3",
            "--out",
            out.to_str().unwrap(),
            "--plot",
            plot.to_str().unwrap(),
        ],
    ));
    assert!(ok, "{stderr}");
    assert!(stdout.contains("figure: "), "{stdout}");
    let svg = std::fs::read_to_string(plot.join("explain-steps.svg")).unwrap();
    assert!(plot.join("explain-steps.png").is_file());
    for label in [
        "0: as given",
        "1: + aux",
        "training trips",
        "held-out trips",
    ] {
        assert!(svg.contains(label), "`{label}` missing from the figure");
    }
    let note = svg
        .lines()
        .find(|l| l.contains("class=\"note\""))
        .expect("a note line");
    assert!(
        note.contains("step 1: aux fitted") && note.contains("extra_w = "),
        "{note}"
    );
    // two steps (as given, + aux): two bars in each group, the error falling
    for group in ["training trips", "held-out trips"] {
        let path = svg
            .lines()
            .find(|l| l.contains(&format!("data-series=\"{group}")))
            .unwrap_or_else(|| panic!("no {group} bars"));
        assert_eq!(path.matches('Z').count(), 2, "{path}");
    }
}

/// `calibrate --cv loo`: every trip is held out in turn, the effect is chosen and fitted on the
/// others, and the held-out errors and their mean are reported; it refuses `--test`.
#[test]
fn leave_one_trip_out_scores_every_trip_on_a_fit_it_never_saw() {
    let dir = tempfile::tempdir().unwrap();
    let trips = synth(dir.path(), "aux", &["extra_w=1500"], 3, 31);
    let vehicle = dir.path().join("vehicle.json");
    let vehicle = vehicle.to_str().unwrap();
    let out = dir.path().join("cal.toml");
    let c = json(&with_trips(
        &["calibrate", "--vehicle", vehicle],
        &trips,
        &["--cv", "loo", "--out", out.to_str().unwrap(), "--json"],
    ));
    let cv = &c["cross_validation"];
    let folds = cv["folds"].as_array().unwrap();
    assert_eq!(folds.len(), 3, "{cv}");
    for f in folds {
        assert_eq!(f["effects"], serde_json::json!(["aux"]), "{cv}");
        let (nominal, held) = (
            f["nominal_error_pct"].as_f64().unwrap(),
            f["error_pct"].as_f64().unwrap(),
        );
        assert!(held.abs() < 0.4 * nominal.abs(), "{cv}");
    }
    let mean = cv["mean_abs_error_pct"].as_f64().unwrap();
    assert!(
        mean < 0.4 * cv["mean_abs_nominal_pct"].as_f64().unwrap(),
        "{cv}"
    );
    // the text output has the table
    let (ok, text, _) = ecotwin(&with_trips(
        &["calibrate", "--vehicle", vehicle],
        &trips,
        &["--cv", "loo", "--out", out.to_str().unwrap()],
    ));
    assert!(ok && text.contains("mean |held-out error|"), "{text}");
    let (ok, _, err) = ecotwin(&with_trips(
        &["calibrate", "--vehicle", vehicle],
        &trips,
        &["--cv", "loo", "--test", "2", "--out", out.to_str().unwrap()],
    ));
    assert!(
        !ok && err.contains("--cv loo holds out every trip in turn"),
        "{err}"
    );
}

/// `explain --cv loo`: the whole loop runs on all trips but one, for every trip, and chooses,
/// fits and stops on those trips alone; each held-out trip is scored with what its loop
/// added. The steps of the loop on every trip stay at the top of the JSON; it refuses
/// `--test`.
#[test]
fn explain_cross_validates_the_whole_loop() {
    let dir = tempfile::tempdir().unwrap();
    let trips = synth(dir.path(), "aux", &["extra_w=1500"], 3, 37);
    let vehicle = dir.path().join("vehicle.json");
    let vehicle = vehicle.to_str().unwrap();
    let out = dir.path().join("explained.toml");
    let out = out.to_str().unwrap();
    let e = json(&with_trips(
        &["explain", "--vehicle", vehicle],
        &trips,
        &["--cv", "loo", "--out", out, "--json"],
    ));
    assert_eq!(e["steps"][0]["effect"], "aux", "{e}");
    let cv = &e["cross_validation"];
    let folds = cv["folds"].as_array().unwrap();
    assert_eq!(folds.len(), 3, "{cv}");
    for f in folds {
        assert_eq!(f["effects"][0], "aux", "{cv}");
        let (nominal, held) = (
            f["nominal_error_pct"].as_f64().unwrap(),
            f["error_pct"].as_f64().unwrap(),
        );
        assert!(held.abs() < 0.4 * nominal.abs(), "{cv}");
    }
    let (ok, text, _) = ecotwin(&with_trips(
        &["explain", "--vehicle", vehicle],
        &trips,
        &["--cv", "loo", "--out", out],
    ));
    assert!(
        ok && text.contains("effects that the loop added on the others")
            && text.contains("mean |held-out error|"),
        "{text}"
    );
    // without --cv the JSON has no cross-validation
    let e = json(&with_trips(
        &["explain", "--vehicle", vehicle],
        &trips,
        &["--out", out, "--json"],
    ));
    assert!(e.get("cross_validation").is_none(), "{e}");
    let (ok, _, err) = ecotwin(&with_trips(
        &["explain", "--vehicle", vehicle],
        &trips,
        &["--cv", "loo", "--test", "2", "--out", out],
    ));
    assert!(
        !ok && err.contains("--cv loo holds out every trip in turn"),
        "{err}"
    );
}
