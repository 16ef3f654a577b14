//! A vehicle file's `[[effect]]` entries are folded by the measurement commands and, for
//! those that are properties of the vehicle, by the backward run of `simulate --cycle`; the
//! forward simulations of a plan or a track do not model them. Each command must say once
//! what it leaves out, naming the effects (docs/measurement.md, "Effects in the
//! simulations"), and a file without effects must get no such warning. The energy checks
//! below pin down what is and is not modelled.

use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_ecotwin");

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// The preset's TOML with one `[[effect]]` appended, in a temporary directory.
fn with_effect(dir: &tempfile::TempDir, preset: &str, effect: &str) -> String {
    let shown = run(&["vehicle", "show", preset]);
    assert!(shown.status.success(), "{}", text(&shown.stderr));
    let mut toml = text(&shown.stdout);
    toml.push_str(effect);
    let p = dir.path().join(format!("{preset}-with-effect.toml"));
    std::fs::write(&p, toml).unwrap();
    p.display().to_string()
}

fn energy_j(json: &[u8]) -> f64 {
    let v: serde_json::Value = serde_json::from_slice(json).unwrap();
    v["energy_j"].as_f64().unwrap()
}

const AUX: &str = "\n[[effect]]\nname = \"aux\"\nparams = { extra_w = 2000.0 }\n";
const HEATER: &str =
    "\n[[effect]]\nname = \"heater\"\nparams = { heat_w_per_k = 100.0, cool_w_per_k = 40.0 }\n";
const PAYLOAD: &str = "\n[[effect]]\nname = \"payload\"\nparams = { extra_mass_kg = 30.0 }\n";

#[test]
fn simulate_cycle_models_the_vehicle_properties_and_names_what_it_leaves_out() {
    let dir = tempfile::tempdir().unwrap();
    let bare = run(&[
        "simulate",
        "--vehicle",
        "compact-bev",
        "--cycle",
        "udds",
        "--json",
    ]);
    assert!(bare.status.success());
    assert!(
        bare.stderr.is_empty(),
        "no warning for a preset: {}",
        text(&bare.stderr)
    );
    // a constant load is modelled: exactly 2 000 W over the cycle's 1 369 s more
    let file = with_effect(&dir, "compact-bev", AUX);
    let with = run(&["simulate", "--vehicle", &file, "--cycle", "udds", "--json"]);
    assert!(with.status.success(), "{}", text(&with.stderr));
    assert!(with.stderr.is_empty(), "{}", text(&with.stderr));
    let added = energy_j(&with.stdout) - energy_j(&bare.stdout);
    assert!((added - 2000.0 * 1369.0).abs() < 1e-3, "{added}");
    let shown = run(&["simulate", "--vehicle", &file, "--cycle", "udds"]);
    assert!(text(&shown.stdout).contains("effects modelled  aux"));
    // a heater needs the ambient temperature: left out without it, with one warning
    let file = with_effect(&dir, "compact-bev", &format!("{AUX}{HEATER}"));
    let untold = run(&["simulate", "--vehicle", &file, "--cycle", "udds", "--json"]);
    let err = text(&untold.stderr);
    assert!(untold.status.success(), "{err}");
    assert_eq!(err.lines().count(), 1, "one warning line: {err}");
    assert!(
        err.starts_with(&format!("warning: {file}: `simulate --cycle` leaves out")),
        "{err}"
    );
    assert!(
        err.contains("heater: ") && err.contains("--ambient-c"),
        "{err}"
    );
    assert_eq!(energy_j(&untold.stdout), energy_j(&with.stdout));
    let told = run(&[
        "simulate",
        "--vehicle",
        &file,
        "--cycle",
        "udds",
        "--ambient-c",
        "-5",
        "--json",
    ]);
    assert!(told.status.success(), "{}", text(&told.stderr));
    assert!(told.stderr.is_empty(), "{}", text(&told.stderr));
    let heater = energy_j(&told.stdout) - energy_j(&with.stdout);
    assert!((heater - 100.0 * 25.0 * 1369.0).abs() < 1e-3, "{heater}");
}

#[test]
fn ambient_c_is_checked_and_only_for_backward_mode() {
    let bad = run(&[
        "simulate",
        "--vehicle",
        "compact-bev",
        "--cycle",
        "udds",
        "--ambient-c",
        "95",
    ]);
    assert!(!bad.status.success());
    let err = text(&bad.stderr);
    assert!(err.contains("ambient_c"), "{err}");
    let forward = run(&["simulate", "--vehicle", "sem-uc", "--ambient-c", "10"]);
    assert!(!forward.status.success());
    assert!(
        text(&forward.stderr).contains("backward mode"),
        "{}",
        text(&forward.stderr)
    );
}

#[test]
fn every_simulating_command_warns_for_a_sem_car_with_effects() {
    let dir = tempfile::tempdir().unwrap();
    let file = with_effect(
        &dir,
        "sem-uc",
        &format!("{AUX}{PAYLOAD}").replace("2000.0", "5.0"),
    );
    let out = dir.path().join("out");
    let out = out.display().to_string();
    let cases: Vec<(&str, Vec<&str>)> = vec![
        ("simulate", vec!["simulate", "--vehicle", &file]),
        (
            "optimize",
            vec![
                "optimize",
                "planner",
                "--vehicle",
                &file,
                "--quiet",
                "--out",
                &out,
            ],
        ),
        (
            "cuesheet",
            vec!["cuesheet", "--vehicle", &file, "--out", &out],
        ),
    ];
    for (command, args) in cases {
        let o = run(&args);
        let err = text(&o.stderr);
        assert!(o.status.success(), "{command}: {err}");
        let warning = format!(
            "warning: {file}: `{command}` does not model the vehicle file's effects (aux, payload)"
        );
        assert_eq!(
            err.matches(&warning).count(),
            1,
            "{command}: one warning naming both effects: {err}"
        );
    }
}

#[test]
fn the_sem_car_preset_gets_no_warning() {
    let o = run(&["simulate", "--vehicle", "sem-uc"]);
    assert!(o.status.success());
    assert!(!text(&o.stderr).contains("warning"), "{}", text(&o.stderr));
}
