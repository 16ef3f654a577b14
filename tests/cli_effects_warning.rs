//! A vehicle file's `[[effect]]` entries are folded by the measurement commands only; the
//! simulations of a plan, a cycle or a track do not model them. Each simulating command must
//! say so once, naming the effects (docs/measurement.md, "Effects in the simulations"), and
//! a file without effects must get no such warning. The results are those of the vehicle
//! without its effects, which the energy checks below pin down.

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
const PAYLOAD: &str = "\n[[effect]]\nname = \"payload\"\nparams = { extra_mass_kg = 30.0 }\n";

#[test]
fn simulate_names_the_effects_it_leaves_out_for_a_simple_ev() {
    let dir = tempfile::tempdir().unwrap();
    let file = with_effect(&dir, "compact-bev", AUX);
    let with = run(&["simulate", "--vehicle", &file, "--cycle", "udds", "--json"]);
    assert!(with.status.success(), "{}", text(&with.stderr));
    let err = text(&with.stderr);
    assert_eq!(err.lines().count(), 1, "one warning line: {err}");
    assert!(
        err.starts_with(&format!("warning: {file}: `simulate`")),
        "{err}"
    );
    assert!(err.contains("(aux)"), "{err}");
    // the results are the vehicle's without the effect (the warning is true)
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
    assert_eq!(energy_j(&with.stdout), energy_j(&bare.stdout));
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
