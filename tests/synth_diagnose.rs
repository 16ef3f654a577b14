//! Acceptance tests of the diagnosis: for every effect of the registry (and for none), four
//! synthetic trips with that effect hidden at its default size
//! ([`ecotwin::measure::synth::default_effect`]) and the development set's sensor trouble go
//! through the normal path — CSV files in a temporary folder read by the CLI's campaign chain
//! ([`ecotwin::measure::campaign::read_campaign`]: import, measured pieces, the corrections
//! with elevation smoothed over σ = 30 m, the trips) — and then:
//!
//! * the diagnosis names the hidden effect first (and nothing for `none`);
//! * calibrating that effect cuts the mean |trip energy error| by at least 60 % (battery
//!   resistance, which does not change the energy: the terminal-voltage residual falls by
//!   60 % instead);
//! * the fitted main parameter is within ±25 % of the truth (wind: speed within 25 % and
//!   direction within 25°; drive efficiency: the loss 1 − factor; road load: the extra force
//!   at 15 m/s).
//!
//! Every failure message carries the ranking table (name, explained fraction, ΔBIC,
//! significance, fitted parameters).

use std::fmt::Write as _;
use std::process::Command;

use ecotwin::effects::{self, EffectSpec, REGISTRY};
use ecotwin::measure::calibrate::{calibrate, Calibration};
use ecotwin::measure::campaign::{read_campaign, CampaignSettings};
use ecotwin::measure::corrections::Corrections;
use ecotwin::measure::diagnose::{diagnose, DiagnoseSettings, Diagnosis};
use ecotwin::measure::model::Model;
use ecotwin::measure::synth::{default_effect, synthesize, write_dataset, SynthSettings};
use ecotwin::measure::telemetry::Telemetry;
use ecotwin::measure::trip::Trip;
use ecotwin::vehicle::body::GRAVITY_MPS2;
use ecotwin::vehicle::{presets, SimpleEv, Vehicle};

const TRIPS: usize = 4;
/// Every acceptance test runs on the trips of each of these seeds (the first three, not
/// chosen); `seed_sweep` shows the pass rate over more.
const SEEDS: [u64; 3] = [1, 2, 3];

fn minibus() -> SimpleEv {
    match presets::vehicle("minibus-ev").unwrap() {
        Vehicle::SimpleEv(ev) => ev,
        _ => unreachable!("minibus-ev is a simple EV"),
    }
}

/// The default corrections with elevation smoothed over σ = 30 m (σ = 100 m flattens the hills
/// and leaves a payload-like residual).
fn corrections() -> Corrections {
    let mut c = Corrections::default();
    c.elevation_smoothing.sigma_m = 30.0;
    c
}

struct Case {
    ev: SimpleEv,
    model: Model,
    truth: Option<EffectSpec>,
    trips: Vec<Trip>,
    diagnosis: Diagnosis,
}

/// Synthesizes, writes, imports, corrects and diagnoses one case.
fn run_case(effect: Option<&str>, seed: u64) -> Case {
    let ev = minibus();
    let truth = effect.map(|name| default_effect(name, &ev).unwrap());
    let settings = SynthSettings {
        trips: TRIPS,
        seed,
        effect: truth.clone(),
        ..SynthSettings::default()
    };
    let synth = synthesize(&ev, &settings).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let files = write_dataset(dir.path(), &ev, &settings, &synth).unwrap();
    let model = Model::simple(ev.clone()).unwrap();
    let settings = CampaignSettings {
        corrections: corrections(),
        ..CampaignSettings::default()
    };
    let trips = read_campaign(&files[..TRIPS], &model, &settings)
        .unwrap()
        .trips;
    let diagnosis = diagnose(&model, &trips, &DiagnoseSettings::default());
    Case {
        ev,
        model,
        truth,
        trips,
        diagnosis,
    }
}

/// The ranking as a table, for failure messages.
fn table(d: &Diagnosis) -> String {
    let mut s = format!(
        "top = {:?}; nominal mean |trip error| {:.2} %, {} windows\n{:<20} {:>9} {:>10} {:>4} {:>8}  fitted\n",
        d.top, d.baseline_mean_abs_trip_error_pct, d.windows, "effect", "explained", "ΔBIC", "sig", "|err| %"
    );
    for c in &d.effects {
        let params: Vec<String> = c
            .parameters
            .iter()
            .map(|(k, v)| format!("{k} = {v:.4e}"))
            .collect();
        let _ = writeln!(
            s,
            "{:<20} {:>9.3} {:>10.1} {:>4} {:>8.2}  {}",
            c.name,
            c.explained_fraction,
            c.delta_bic,
            if c.significant { "yes" } else { "no" },
            c.mean_abs_trip_error_pct,
            params.join(", ")
        );
    }
    s
}

fn fitted(cal: &Calibration, parameter: &str) -> f64 {
    cal.fitted
        .iter()
        .find(|f| f.parameter == parameter)
        .map(|f| f.value)
        .unwrap_or_else(|| panic!("no fitted `{parameter}` in {:?}", cal.fitted))
}

/// Ok when `got` is within `rel` of `truth`.
fn within(what: &str, got: f64, truth: f64, rel: f64, context: &str) -> Result<(), String> {
    if (got - truth).abs() <= rel * truth.abs() {
        return Ok(());
    }
    Err(format!(
        "{what}: fitted {got:.5e}, truth {truth:.5e} (off by {:+.1} %, allowed ±{:.0} %)\n{context}",
        100.0 * (got / truth - 1.0),
        100.0 * rel
    ))
}

/// RMS of the terminal-voltage residual over every logged interval [V].
fn voltage_rms(case: &Case, set: &[(&'static dyn effects::Effect, Vec<f64>)]) -> f64 {
    let with = case.model.with(set).unwrap();
    let (mut se, mut n) = (0.0, 0usize);
    for t in &case.trips {
        let (Some(v), Some(m)) = (&t.voltage_v, t.model_voltage_v(&with)) else {
            continue;
        };
        for (a, b) in v.iter().zip(&m) {
            se += (a - b) * (a - b);
            n += 1;
        }
    }
    (se / n.max(1) as f64).sqrt()
}

/// Runs the acceptance checks of one effect on the trips of `seed`: Ok(report) or Err(why).
fn evaluate(name: &str, seed: u64) -> Result<String, String> {
    let case = run_case(Some(name), seed);
    let truth = case.truth.clone().unwrap();
    let tbl = table(&case.diagnosis);
    if case.diagnosis.top.as_deref() != Some(name) {
        return Err(format!(
            "hidden `{name}` ({:?}, seed {seed}) but the diagnosis ranks first {:?}\n{tbl}",
            truth.params, case.diagnosis.top
        ));
    }
    let effect = effects::by_name(name).unwrap();
    let cal = calibrate(&case.model, &[effect], &case.trips, &[], 60.0).unwrap();
    let fit_report = format!(
        "calibration of `{name}`: {:?}; mean |trip error| {:.3} % → {:.3} %; warnings {:?}\n{tbl}",
        cal.fitted
            .iter()
            .map(|f| (f.parameter.clone(), f.value))
            .collect::<Vec<_>>(),
        cal.before.mean_abs_trip_error_pct,
        cal.after.mean_abs_trip_error_pct,
        cal.warnings
    );
    let p = |k: &str| truth.params[k];
    let report = &fit_report;
    match name {
        "wind" => {
            within(
                "wind speed_mps",
                fitted(&cal, "speed_mps"),
                p("speed_mps"),
                0.25,
                report,
            )?;
            let from = fitted(&cal, "from_deg");
            let off = ((from - p("from_deg")).rem_euclid(360.0) + 180.0).rem_euclid(360.0) - 180.0;
            if off.abs() > 25.0 {
                return Err(format!(
                    "wind from_deg: fitted {from:.1}°, truth {:.1}° (off by {off:.1}°, allowed ±25°)\n{report}",
                    p("from_deg")
                ));
            }
        }
        "heater" => within(
            "heater heat_w_per_k",
            fitted(&cal, "heat_w_per_k"),
            p("heat_w_per_k"),
            0.25,
            report,
        )?,
        "drive_efficiency" => within(
            "drive_efficiency loss 1 − factor",
            1.0 - fitted(&cal, "factor"),
            1.0 - p("factor"),
            0.25,
            report,
        )?,
        "road_load" => {
            // the extra force at 15 m/s over the nominal rolling + aero drag
            let v = 15.0;
            let ev = &case.ev;
            let nominal =
                ev.mass_kg * GRAVITY_MPS2 * ev.crr + 0.5 * ev.air_density_kg_m3 * ev.cda_m2 * v * v;
            let force = |f0: f64, f1: f64, f2: f64| f0 + f1 * v + f2 * v * v - nominal;
            let got = force(
                fitted(&cal, "f0_n"),
                fitted(&cal, "f1_n_s_per_m"),
                fitted(&cal, "f2_n_s2_per_m2"),
            );
            let want = force(p("f0_n"), p("f1_n_s_per_m"), p("f2_n_s2_per_m2"));
            within(
                "road_load extra force at 15 m/s [N]",
                got,
                want,
                0.25,
                report,
            )?;
        }
        _ => {
            let main = effect.params()[0].name;
            within(
                &format!("{name} {main}"),
                fitted(&cal, main),
                p(main),
                0.25,
                report,
            )?;
        }
    }
    if name == "battery_resistance" {
        let none: Vec<(&'static dyn effects::Effect, Vec<f64>)> = Vec::new();
        let set = vec![(effect, vec![fitted(&cal, "extra_ohm")])];
        let (before, after) = (voltage_rms(&case, &none), voltage_rms(&case, &set));
        if after > 0.4 * before {
            return Err(format!(
                "battery_resistance: terminal-voltage residual RMS {before:.4} V → {after:.4} V (expected a cut of ≥ 60 %)\n{report}"
            ));
        }
    } else {
        let (before, after) = (
            cal.before.mean_abs_trip_error_pct,
            cal.after.mean_abs_trip_error_pct,
        );
        if after > 0.4 * before {
            return Err(format!(
                "{name}: mean |trip energy error| {before:.3} % → {after:.3} % (expected a cut of ≥ 60 %)\n{report}"
            ));
        }
    }
    Ok(fit_report)
}

fn check_effect(name: &str) {
    let mut failures = Vec::new();
    for seed in SEEDS {
        match evaluate(name, seed) {
            Ok(report) => eprintln!("seed {seed}: {report}"),
            Err(why) => failures.push(format!("seed {seed}: {why}")),
        }
    }
    assert!(
        failures.is_empty(),
        "`{name}` fails on {} of {} seeds:\n{}",
        failures.len(),
        SEEDS.len(),
        failures.join("\n")
    );
}

macro_rules! effect_tests {
    ($($test:ident => $name:literal),* $(,)?) => {
        $(
            #[test]
            fn $test() {
                check_effect($name);
            }
        )*
        const TESTED: &[&str] = &[$($name),*];
    };
}

effect_tests! {
    wind_is_diagnosed_and_calibrated => "wind",
    aux_is_diagnosed_and_calibrated => "aux",
    heater_is_diagnosed_and_calibrated => "heater",
    payload_is_diagnosed_and_calibrated => "payload",
    cornering_is_diagnosed_and_calibrated => "cornering",
    crr_speed_is_diagnosed_and_calibrated => "crr_speed",
    regen_decel_is_diagnosed_and_calibrated => "regen_decel",
    regen_limit_is_diagnosed_and_calibrated => "regen_limit",
    drive_efficiency_is_diagnosed_and_calibrated => "drive_efficiency",
    battery_resistance_is_diagnosed_and_calibrated => "battery_resistance",
    road_load_is_diagnosed_and_calibrated => "road_load",
    ambient_road_load_is_diagnosed_and_calibrated => "ambient_road_load",
}

#[test]
fn every_registered_effect_has_an_acceptance_test() {
    // the synthetic data here are a simple EV's; the SEM car's own effects are not tested here
    for e in REGISTRY
        .iter()
        .filter(|e| e.candidate() && e.applies_to(effects::ModelKind::SimpleEv))
    {
        assert!(
            TESTED.contains(&e.name()),
            "effect `{}` is in the registry but has no acceptance test here (add it to effect_tests!)",
            e.name()
        );
    }
}

#[test]
fn nothing_hidden_nothing_found() {
    let mut failures = Vec::new();
    for seed in SEEDS {
        let case = run_case(None, seed);
        let tbl = table(&case.diagnosis);
        eprintln!("seed {seed}: hidden none\n{tbl}");
        if let Some(top) = &case.diagnosis.top {
            failures.push(format!(
                "seed {seed}: no effect is hidden, but the diagnosis names `{top}`\n{tbl}"
            ));
        }
        if case.diagnosis.baseline_mean_abs_trip_error_pct >= 1.0 {
            failures.push(format!(
                "seed {seed}: the nominal model misses the nominal data by {:.2} % per trip\n{tbl}",
                case.diagnosis.baseline_mean_abs_trip_error_pct
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "`none` fails on {} of {} seeds:\n{}",
        failures.len(),
        SEEDS.len(),
        failures.join("\n")
    );
}

#[test]
fn cli_writes_the_data_set() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ecotwin"))
        .args([
            "synth",
            "--vehicle",
            "minibus-ev",
            "--effect",
            "wind",
            "--param",
            "speed_mps=5",
            "--param",
            "from_deg=200",
            "--trips",
            "2",
            "--seed",
            "1",
            "--duration-s",
            "300",
            "400",
            "--json",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(printed["effect"], "wind");
    assert_eq!(printed["params"]["from_deg"], 200.0);
    assert_eq!(printed["files"].as_array().unwrap().len(), 4);
    let answers: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("answers.json")).unwrap())
            .unwrap();
    assert_eq!(answers["trips"].as_array().unwrap().len(), 2);
    assert_eq!(answers["params"]["speed_mps"], 5.0);
    let vehicle = Vehicle::from_file(&dir.path().join("vehicle.json")).unwrap();
    assert_eq!(vehicle.name(), "minibus-ev");
    let (tel, report) = Telemetry::from_csv(&dir.path().join("trip_02.csv"), None).unwrap();
    assert_eq!(
        tel.len() as f64,
        answers["trips"][1]["duration_s"].as_f64().unwrap(),
        "{report}"
    );
    // bad input
    let out = Command::new(env!("CARGO_BIN_EXE_ecotwin"))
        .args(["synth", "--effect", "wind", "--param", "speed=5", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown parameter `speed`"), "{err}");
    let out = Command::new(env!("CARGO_BIN_EXE_ecotwin"))
        .args(["synth", "--effect", "none", "--param", "extra_w=5", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--effect none has no parameters"), "{err}");
}

/// Not a test: the acceptance checks over many seeds (`cargo test --release --test
/// synth_diagnose seed_sweep -- --ignored --nocapture`), to see how robust they are.
#[test]
#[ignore]
fn seed_sweep() {
    let seeds: u64 = std::env::var("SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let mut failures = Vec::new();
    // the simple EV's effects, as in every_registered_effect_has_an_acceptance_test
    for e in REGISTRY
        .iter()
        .filter(|e| e.candidate() && e.applies_to(effects::ModelKind::SimpleEv))
    {
        let mut ok = 0;
        for seed in 1..=seeds {
            match evaluate(e.name(), seed) {
                Ok(_) => ok += 1,
                Err(why) => {
                    failures.push(format!("seed {seed}: {}", why.lines().next().unwrap_or("")))
                }
            }
        }
        println!("{:<20} {ok}/{seeds}", e.name());
    }
    let mut none_ok = 0;
    for seed in 1..=seeds {
        let case = run_case(None, seed);
        match &case.diagnosis.top {
            None => none_ok += 1,
            Some(t) => failures.push(format!(
                "seed {seed}: none → {t}\n{}",
                table(&case.diagnosis)
            )),
        }
    }
    println!("{:<20} {none_ok}/{seeds}", "none");
    for f in failures {
        println!("{f}");
    }
}
