//! Laps in `compare` and `calibrate`: a multi-lap log made by the twin on the flat oval
//! (positions computed here from the oval's own geometry, not by the code under test), and
//! the real RAKATA log in `../shared` (skipped with a message when it is absent).

use std::path::{Path, PathBuf};
use std::process::Command;

/// Straights [m] and bend radius [m] of `tracks/flat-oval` (its description).
const STRAIGHT_M: f64 = 374.336;
const BEND_M: f64 = 40.0;

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

mod common;
use common::ecotwin_ok as run;

fn json(args: &[&str]) -> serde_json::Value {
    let mut a = args.to_vec();
    a.push("--json");
    serde_json::from_str(&run(&a)).unwrap()
}

/// Position on the oval [m] at distance `s` from the start (bottom straight, heading +x,
/// anticlockwise).
fn oval_xy(s: f64) -> (f64, f64) {
    let lap = 2.0 * STRAIGHT_M + 2.0 * std::f64::consts::PI * BEND_M;
    let bend = std::f64::consts::PI * BEND_M;
    let u = s.rem_euclid(lap);
    if u < STRAIGHT_M {
        (u, 0.0)
    } else if u < STRAIGHT_M + bend {
        let a = -std::f64::consts::FRAC_PI_2 + (u - STRAIGHT_M) / BEND_M;
        (STRAIGHT_M + BEND_M * a.cos(), BEND_M + BEND_M * a.sin())
    } else if u < 2.0 * STRAIGHT_M + bend {
        (STRAIGHT_M - (u - STRAIGHT_M - bend), 2.0 * BEND_M)
    } else {
        let a = std::f64::consts::FRAC_PI_2 + (u - 2.0 * STRAIGHT_M - bend) / BEND_M;
        (BEND_M * a.cos(), BEND_M + BEND_M * a.sin())
    }
}

/// The twin's own run of three laps on the oval, logged at 1 Hz with positions; `speed_scale`
/// scales the logged speed (1 = as driven). Returns the log and the trace's (time, distance,
/// battery energy of the twin's own ledger).
fn oval_log(dir: &Path, speed_scale: f64) -> (PathBuf, Vec<(f64, f64, f64)>) {
    std::fs::copy(repo("tracks/flat-oval.csv"), dir.join("flat-oval.csv")).unwrap();
    let toml = std::fs::read_to_string(repo("tracks/flat-oval.toml"))
        .unwrap()
        .replace("laps = 1", "laps = 3");
    std::fs::write(dir.join("oval3.toml"), toml).unwrap();
    let trace = dir.join("trace.csv");
    run(&[
        "simulate",
        "--vehicle",
        "sem-uc",
        "--track",
        dir.join("oval3.toml").to_str().unwrap(),
        "--out",
        trace.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&trace).unwrap();
    let mut log = String::from(
        "time_s,speed_mps,lat_deg,lon_deg,throttle,battery_current_a,battery_voltage_v\n",
    );
    let mut td = Vec::new();
    for (i, line) in text.lines().skip(1).enumerate() {
        let c: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        td.push((c[0], c[1], c[21]));
        if i % 5 != 0 {
            continue;
        }
        let (x, y) = oval_xy(c[1]);
        let lat = 52.0 + (y / 6_378_137.0).to_degrees();
        let lon = (x / (6_378_137.0 * 52f64.to_radians().cos())).to_degrees();
        log.push_str(&format!(
            "{:.3},{:.5},{lat:.8},{lon:.8},{:.4},{:.4},{:.3}\n",
            c[0],
            speed_scale * c[2],
            c[5],
            c[12],
            c[13]
        ));
    }
    let path = dir.join("oval-log.csv");
    std::fs::write(&path, log).unwrap();
    (path, td)
}

/// The trace's time at distance `s` [s].
fn time_at(td: &[(f64, f64, f64)], s: f64) -> f64 {
    let k = td.iter().position(|&(_, d, _)| d >= s).unwrap();
    let ((t0, d0, _), (t1, d1, _)) = (td[k - 1], td[k]);
    t0 + (t1 - t0) * (s - d0) / (d1 - d0).max(1e-9)
}

/// The twin's own battery energy at time `t` [J] (its ledger, not the logged current).
fn energy_at(td: &[(f64, f64, f64)], t: f64) -> f64 {
    let k = td
        .iter()
        .position(|&(x, _, _)| x >= t)
        .unwrap_or(td.len() - 1)
        .max(1);
    let ((t0, _, e0), (t1, _, e1)) = (td[k - 1], td[k]);
    e0 + (e1 - e0) * ((t - t0) / (t1 - t0).max(1e-9)).clamp(0.0, 1.0)
}

#[test]
fn the_twins_own_laps_are_found_and_scored() {
    let dir = tempfile::tempdir().unwrap();
    let (log, td) = oval_log(dir.path(), 1.0);
    let total_m = td.last().unwrap().1;
    // like with like: the model's lap energy against the twin's own ledger over the same
    // time window (the trace's current column is a snapshot per step and its trapezoid
    // differs from the ledger by about 4 % on this run, so the "measured" figure is not the
    // reference here)
    let expect = (total_m / 1000.0).floor() as usize;
    assert!(expect >= 2, "the run covers {total_m} m");
    let p = log.to_str().unwrap();
    let by_pos = json(&["compare", "--vehicle", "sem-uc", "--telemetry", p]);
    let by_len = json(&[
        "compare",
        "--vehicle",
        "sem-uc",
        "--telemetry",
        p,
        "--track",
        "flat-oval",
    ]);
    for (how, f) in [("positions", &by_pos), ("length", &by_len)] {
        let laps = &f["laps"];
        assert_eq!(laps["splits"][0]["method"], how, "{laps}");
        assert_eq!(laps["splits"][0]["complete"], expect, "{how}: {laps}");
        assert_eq!(laps["summary"]["scored_laps"], expect, "{how}: {laps}");
        let rows = laps["rows"].as_array().unwrap();
        for r in rows.iter().filter(|r| !r["lap"].is_null()) {
            let n = r["lap"].as_u64().unwrap() as f64;
            let end = r["start_s"].as_f64().unwrap() + r["duration_s"].as_f64().unwrap();
            let t = time_at(&td, 1000.0 * n);
            assert!(
                (end - t).abs() < 1.5,
                "{how}: lap {n} ends at {end} s, trace {t} s"
            );
            assert!(r["energy_error_pct"].as_f64().is_some(), "{r}");
            let start = r["start_s"].as_f64().unwrap();
            let own = energy_at(&td, end) - energy_at(&td, start);
            let model = r["energy_model_j"].as_f64().unwrap();
            assert!(
                (model - own).abs() < 0.02 * own,
                "{how}: lap {n}: model {model} J, the twin's own {own} J: {r}"
            );
            assert!(r["speed_rmse_mps"].as_f64().unwrap() < 0.3, "{r}");
            assert!(r["warnings"].as_array().unwrap().is_empty(), "{r}");
        }
        // the rest of the run is a partial stretch, reported and not scored as a lap
        assert!(rows
            .iter()
            .any(|r| r["lap"].is_null() && !r["partial"].is_null()));
    }
    let text = run(&["compare", "--vehicle", "sem-uc", "--telemetry", p]);
    assert!(text.contains(&format!("{expect} complete")), "{text}");
    assert!(text.contains("mean |lap energy error|"), "{text}");
}

/// A log 30 % slower than the car the throttle drives: the model runs past the end of the
/// logged route, and neither the piece nor a lap is scored.
#[test]
fn a_model_past_the_end_of_the_route_is_flagged_not_scored() {
    let dir = tempfile::tempdir().unwrap();
    let (log, _) = oval_log(dir.path(), 0.7);
    let f = json(&[
        "compare",
        "--vehicle",
        "sem-uc",
        "--telemetry",
        log.to_str().unwrap(),
        "--lap-m",
        "700",
    ]);
    let piece = &f["trips"][0];
    assert!(piece["energy_error_pct"].is_null(), "{piece}");
    assert!(
        piece["warnings"][0]
            .as_str()
            .unwrap()
            .contains("past the end of the logged route"),
        "{piece}"
    );
    assert!(f["overall"].is_null(), "{f}");
    let rows = f["laps"]["rows"].as_array().unwrap();
    assert!(rows.len() >= 3, "{}", f["laps"]);
    for r in rows {
        let late = r["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("past the end"));
        assert!(late == r["energy_error_pct"].is_null(), "{r}");
    }
    // the last complete lap ends with the model past the logged route: not scored
    let complete = f["laps"]["splits"][0]["complete"].as_u64().unwrap();
    let scored = f["laps"]["summary"]["scored_laps"].as_u64().unwrap();
    assert!(complete >= 2 && scored < complete, "{}", f["laps"]);
}

#[test]
fn bad_lap_options_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (log, _) = oval_log(dir.path(), 1.0);
    for (flag, v, msg) in [
        ("--lap-m", "-3", "--lap-m"),
        ("--lap-gate-m", "0", "--lap-gate-m"),
        ("--min-scored-energy-j", "nan", "--min-scored-energy-j"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_ecotwin"))
            .args(["compare", "--vehicle", "sem-uc", "--telemetry"])
            .arg(&log)
            .args([flag, v])
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && e.contains(msg), "{flag} {v}: {e}");
    }
}

fn rakata() -> Option<PathBuf> {
    let p = repo("../shared/data/real/rakata-sem-urban/datalog22nov.csv");
    if p.exists() {
        Some(p)
    } else {
        eprintln!(
            "skipped: {} not found (the RAKATA log lives outside the repository)",
            p.display()
        );
        None
    }
}

/// The RAKATA session: one drive that never returns to its start, so no complete lap; the
/// reference car runs past the logged route; the standstill piece is below the energy floor.
#[test]
fn rakata_has_no_complete_lap_and_says_so() {
    let Some(log) = rakata() else { return };
    let p = log.to_str().unwrap();
    let base = [
        "--vehicle",
        "sem-uc",
        "--mapping",
        "rakata-sem",
        "--telemetry",
        p,
    ];
    let f = json(&[&["compare"][..], &base].concat());
    assert_eq!(f["laps"]["splits"][0]["complete"], 0, "{}", f["laps"]);
    assert_eq!(f["laps"]["summary"]["scored_laps"], 0);
    let notes = f["laps"]["splits"][0]["notes"].to_string();
    assert!(notes.contains("only 0 complete lap"), "{notes}");
    assert!(
        f["trips"][0]["energy_error_pct"].is_null(),
        "{}",
        f["trips"]
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cal.toml");
    let figs = dir.path().join("figs");
    let c = json(
        &[
            &[
                "calibrate",
                "--effects",
                "aux",
                "--out",
                out.to_str().unwrap(),
                "--plot",
                figs.to_str().unwrap(),
            ][..],
            &base,
        ]
        .concat(),
    );
    // the figure draws the scored drive only, not the standstill below the energy floor
    let svg = std::fs::read_to_string(figs.join("before-after.svg")).unwrap();
    assert!(svg.contains("917–1104 s"), "the drive is drawn");
    assert!(!svg.contains("0–67 s"), "the standstill piece is not drawn");
    let before = c["laps"]["before"].as_array().unwrap();
    assert_eq!(before.len(), 1, "{}", c["laps"]);
    assert!(before[0]["lap"].is_null() && !before[0]["partial"].is_null());
    assert!(c["laps"]["summary_after"]["mean_abs_lap_error_pct"].is_null());
    // the 67 s at a standstill before the pause are below the energy floor: of the two
    // pieces only the drive is scored
    assert_eq!(c["before"]["scored_trips"], 1, "{c}");
    // the floor given on the command line is the one calibrate scores with (the standstill
    // piece measures a few tens of joules)
    let low = json(
        &[
            &[
                "calibrate",
                "--effects",
                "aux",
                "--out",
                out.to_str().unwrap(),
                "--min-scored-energy-j",
                "1",
            ][..],
            &base,
        ]
        .concat(),
    );
    assert_eq!(low["before"]["scored_trips"], 2, "{}", low["before"]);
    assert_eq!(low["after"]["scored_trips"], 2, "{}", low["after"]);
    // the one drive has a wind's signature, but only at the top of the wind's range: not
    // a verdict (a storm on a test track), said as such
    let d = json(&[&["diagnose"][..], &base].concat());
    assert!(d["top"].is_null(), "{}", d["verdict"]);
    let verdict = d["verdict"].as_str().unwrap();
    assert!(
        verdict.starts_with("nothing physical found: wind"),
        "{verdict}"
    );
    let wind = d["effects"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["name"] == "wind")
        .unwrap();
    assert_eq!(wind["only_implausible"], true, "{wind}");
}
