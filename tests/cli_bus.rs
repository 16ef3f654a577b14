//! The electric bus through the binary: `simulate --policy` in driven mode (table and JSON),
//! built-in cycles and routes, `vehicle show ebus-12m` round-tripping, and one clear error per
//! bad input (file and key named, no output file written).

use std::path::PathBuf;
use std::process::{Command, Output};

use ecotwin::vehicle::{presets, Vehicle};

fn ecotwin(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ecotwin"))
        .args(args)
        .output()
        .unwrap()
}

fn stdout(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs `simulate` expecting one error line and no output file; returns the line.
fn fails(dir: &tempfile::TempDir, args: &[&str]) -> String {
    let out = dir.path().join("trace.csv");
    let mut all: Vec<&str> = vec!["simulate"];
    all.extend_from_slice(args);
    let out_s = out.to_str().unwrap().to_string();
    all.push("--out");
    all.push(&out_s);
    let o = ecotwin(&all);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        !o.status.success(),
        "expected failure: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one error line: {err}");
    assert!(!out.exists(), "no partial output");
    err
}

fn file(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn driven_bus_json_reports_energy_ledger_lateness_and_ageing() {
    let policy = concat!(env!("CARGO_MANIFEST_DIR"), "/strategies/policy-gentle.toml");
    let o = ecotwin(&[
        "simulate",
        "--vehicle",
        "ebus-12m",
        "--cycle",
        "wltc3-low",
        "--policy",
        policy,
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let s = &v["summary"];
    assert_eq!(s["vehicle"], "ebus-12m");
    assert_eq!(s["strategy"], "gentle");
    let chem = s["battery_chemical_energy_j"].as_f64().unwrap();
    assert!(s["balance_error_j"].as_f64().unwrap().abs() < 1e-9 * chem);
    assert!(v["kwh_per_km"].as_f64().unwrap() > 1.0);
    assert!(v["tracking"]["lateness_max_s"].as_f64().unwrap() > 0.0);
    assert!(v["tracking"]["finished"].as_bool().unwrap());
    assert_eq!(v["ageing"]["models"][0]["model"], "suri-onori-2016");
    assert!(v["service_life"][0]["years"].as_f64().unwrap() > 1.0);
    assert_eq!(v["daily_duty"]["trips_per_day"], 40.0);
}

#[test]
fn driven_bus_table_and_trace() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("bus.csv");
    let o = ecotwin(&[
        "simulate",
        "--vehicle",
        "ebus-12m",
        "--cycle",
        "wltc3-low",
        "--policy",
        "nominal",
        "--out",
        trace.to_str().unwrap(),
    ]);
    let text = stdout(&o);
    for want in [
        "energy per km",
        "late at the end",
        "balance error",
        "years to 80 %",
    ] {
        assert!(text.contains(want), "{want}: {text}");
    }
    let csv = std::fs::read_to_string(&trace).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("time_s,distance_m,speed_mps,reference_speed_mps"));
    assert!(header.contains("brake_loss_j") && header.contains("cell_temperature_c"));
    assert!(csv.lines().count() > 2000);
}

#[test]
fn a_route_file_drives_the_bus() {
    let route = concat!(env!("CARGO_MANIFEST_DIR"), "/tracks/routes/city-line.toml");
    let o = ecotwin(&[
        "simulate",
        "--vehicle",
        "ebus-12m",
        "--route",
        route,
        "--policy",
        "nominal",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["tracking"]["stops"].as_array().unwrap().len(), 6);
    assert!(
        v["summary"]["feasible"].as_bool().unwrap(),
        "{}",
        v["summary"]["violations"]
    );
}

/// Without a policy, a cycle runs backward, for the bus as for the simple EVs.
#[test]
fn the_bus_runs_backward_on_a_built_in_cycle() {
    let o = ecotwin(&[
        "simulate",
        "--vehicle",
        "ebus-12m",
        "--cycle",
        "udds",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["end_reason"], "end_of_trace");
    assert!((v["distance_m"].as_f64().unwrap() - 11_990.0).abs() < 20.0);
}

/// `vehicle show ebus-12m` prints a file that loads back as the same bus, and whose
/// re-serialised form loads back as the same bus again.
#[test]
fn vehicle_show_round_trips() {
    let shown = stdout(&ecotwin(&["vehicle", "show", "ebus-12m"]));
    let dir = tempfile::tempdir().unwrap();
    let path = file(&dir, "bus.toml", &shown);
    let back = Vehicle::from_file(&path).unwrap();
    let preset = presets::vehicle("ebus-12m").unwrap();
    let (Vehicle::PmsmEv(a), Vehicle::PmsmEv(b)) = (&back, &preset) else {
        panic!("not a PMSM EV");
    };
    assert_eq!(a, b);
    let again = Vehicle::from_toml_str(&path, &back.to_toml().unwrap()).unwrap();
    let Vehicle::PmsmEv(c) = again else {
        panic!("not a PMSM EV");
    };
    assert_eq!(c.params, b.params);
    let listed = stdout(&ecotwin(&["presets"]));
    assert!(
        listed.contains("ebus-12m") && listed.contains("19000 kg"),
        "{listed}"
    );
}

/// The error of `simulate` with a policy file holding `text`.
fn policy_error(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = file(&dir, "p.toml", text);
    fails(
        &dir,
        &["--vehicle", "ebus-12m", "--policy", p.to_str().unwrap()],
    )
}

#[test]
fn policy_value_out_of_range_names_the_file_and_key() {
    let e = policy_error("name = \"p\"\nmax_decel_mps2 = -1.0\n");
    assert!(e.contains("p.toml") && e.contains("max_decel_mps2"), "{e}");
}

#[test]
fn unknown_policy_key_names_the_line() {
    let e = policy_error("name = \"p\"\n\ncoasting_m = 10.0\n");
    assert!(
        e.contains("p.toml") && e.contains("line 3") && e.contains("coasting_m"),
        "{e}"
    );
}

#[test]
fn empty_policy_file_says_what_was_expected() {
    let e = policy_error("\n");
    assert!(
        e.contains("p.toml") && e.contains("empty") && e.contains("a policy"),
        "{e}"
    );
}

#[test]
fn unknown_cycle_lists_the_built_in_ones() {
    let dir = tempfile::tempdir().unwrap();
    let e = fails(
        &dir,
        &[
            "--vehicle",
            "ebus-12m",
            "--cycle",
            "wltp-low",
            "--policy",
            "nominal",
        ],
    );
    assert!(
        e.contains("unknown cycle preset `wltp-low`") && e.contains("wltc3-low"),
        "{e}"
    );
}

#[test]
fn unknown_policy_lists_the_built_in_ones() {
    let dir = tempfile::tempdir().unwrap();
    let e = fails(&dir, &["--vehicle", "ebus-12m", "--policy", "calm"]);
    assert!(
        e.contains("unknown policy preset `calm`") && e.contains("gentle"),
        "{e}"
    );
}

#[test]
fn cycle_and_route_exclude_each_other() {
    let dir = tempfile::tempdir().unwrap();
    let route = concat!(env!("CARGO_MANIFEST_DIR"), "/tracks/routes/city-line.toml");
    let e = fails(
        &dir,
        &["--vehicle", "ebus-12m", "--cycle", "udds", "--route", route],
    );
    assert!(e.contains("--cycle and --route exclude each other"), "{e}");
}

#[test]
fn the_sem_car_refuses_a_policy() {
    let dir = tempfile::tempdir().unwrap();
    let e = fails(
        &dir,
        &[
            "--vehicle",
            "sem-uc",
            "--cycle",
            "wltc3-low",
            "--policy",
            "nominal",
        ],
    );
    assert!(e.contains("throttle strategy"), "{e}");
}

#[test]
fn bad_bus_file_names_the_table_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let text = presets::vehicle_toml("ebus-12m")
        .unwrap()
        .replace("gear_ratio = 5.5", "gear_ratio = 0.0");
    let p = file(&dir, "bus.toml", &text);
    let e = fails(
        &dir,
        &["--vehicle", p.to_str().unwrap(), "--cycle", "wltc3-low"],
    );
    assert!(
        e.contains("bus.toml [driveline]") && e.contains("gear_ratio"),
        "{e}"
    );
}
