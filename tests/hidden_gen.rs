//! The independent hidden-effect generator (tools/hidden-gen, pure Python, written without
//! the twin's code): its own self-checks (energy ledger of the truth integration, logged power
//! against the answer keys, determinism per seed) run as part of the test suite. Skips with a
//! message when no `python3` is on the PATH.

mod common;

use std::path::Path;
use std::process::Command;

fn python() -> Option<Command> {
    let ok = Command::new("python3")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!("skipped: no python3 on the PATH (tools/hidden-gen needs Python 3.10+)");
    }
    ok.then(|| Command::new("python3"))
}

#[test]
fn the_independent_generator_passes_its_own_checks() {
    let Some(mut py) = python() else {
        return;
    };
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/hidden-gen/check.py");
    let out = py.arg(&script).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("0 failure(s)"),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// One case of the independent generator (its seed 9, case 14: a hidden constant load of
/// 644 W with a speed-dependent rolling resistance), written by the generator's own
/// `_write_case` into `dir`.
fn write_generator_case(py: &mut Command, dir: &Path, seed: u32, index: u32, label: &str) {
    let tools = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/hidden-gen");
    std::fs::create_dir_all(dir.join("answers")).unwrap();
    // the generator's label is a tuple of effect names, in its answer key joined by `+`
    let names: Vec<String> = label.split('+').map(|n| format!("{n:?}")).collect();
    let code = format!(
        "import sys; sys.path.insert(0, {tools:?}); import generate; \
         generate._write_case(({seed}, {index}, ({},), 4, False, {dir:?}))",
        names.join(", "),
        tools = tools.display().to_string(),
        dir = dir.display().to_string(),
    );
    let out = py.arg("-c").arg(code).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The road load f0 + f1·v + f2·v² fits this case's windows best alone (its f0 takes the
/// load as a constant force), and once it is in, the load no longer earns its place: the
/// greedy loop used to end at `road_load` alone. The diagnosis' one-step look-ahead over
/// pairs (src/measure/lookahead.rs) finds that the rolling term with the load beats the road
/// load with any partner, names the rolling term first, and the loop then adds the load,
/// fitted within 25 % of the generator's answer, and stops.
#[test]
fn the_loop_finds_both_effects_that_a_general_road_load_would_absorb() {
    let Some(mut py) = python() else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    write_generator_case(&mut py, tmp.path(), 9, 14, "aux+crr_speed");
    let case = tmp.path().join("case_014");
    let at = |name: String| case.join(name).display().to_string();
    let trips: Vec<String> = (1..=4).map(|i| at(format!("trip_0{i}.csv"))).collect();
    let (vehicle, out) = (at("vehicle.json".into()), at("explained.toml".into()));
    let mut args = vec!["explain", "--vehicle", &vehicle, "--telemetry"];
    args.extend(trips.iter().map(String::as_str));
    args.extend(["--max-steps", "3", "--json", "--out", &out]);
    let stdout = common::ecotwin_ok(&args);
    let x: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let steps = x["steps"].as_array().unwrap();
    let names: Vec<&str> = steps
        .iter()
        .map(|s| s["effect"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["crr_speed", "aux"], "{}", x["stopped"]);
    assert!(x["stopped"]
        .as_str()
        .unwrap()
        .contains("nothing significant"));
    let answer: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("answers/case_014.json")).unwrap(),
    )
    .unwrap();
    let fitted = |name: &str| {
        steps[1]["fitted"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["parameter"] == name)
            .map(|f| f["value"].as_f64().unwrap())
            .unwrap()
    };
    let load_w = answer["params"]["extra_w"].as_f64().unwrap();
    assert!((fitted("extra_w") / load_w - 1.0).abs() < 0.25);
}
