//! A speed the logger writes when it has no GPS fix (RAKATA's SEM logger writes exactly
//! 10.0 km/h) is a placeholder, not a measurement: the import flags it, and neither the
//! backward diagnosis of the SEM car nor the forward comparison scores those rows.
//!
//! The log is made here in the RAKATA logger's format (columns, units, 0.207 s step, `lat =
//! lng = 0.0` for no fix): 60 s of pulse-and-glide driving with a 12 s stretch without a fix.

use std::fmt::Write as _;
use std::process::Command;

use ecotwin::measure::telemetry::{IssueKind, Mapping, Telemetry};

mod common;

const DT_MS: f64 = 207.0;
const ROWS: usize = 300;
/// Rows without a fix (and with the placeholder speed).
const NO_FIX: std::ops::Range<usize> = 120..178;

fn rakata_log() -> String {
    let mut csv = String::from(
        "KalmanPitch,KalmanYaw,LinearAccelMag,TotalAccelMag,GyroMag,lat,lng,kecepatan,sat,throttle,arus,millis\n",
    );
    let (mut lat, mut lon) = (-6.910292, 107.675446);
    for k in 0..ROWS {
        let t = k as f64 * DT_MS / 1000.0;
        // pulse 8 s, glide 8 s: 18–28 km/h with a little noise
        let pulse = (t / 8.0).floor() as i64 % 2 == 0;
        let v_kmh =
            23.0 + 5.0 * (t * std::f64::consts::PI / 8.0).sin() + 0.03 * ((k * 7) % 5) as f64;
        lat += v_kmh / 3.6 * DT_MS / 1000.0 / 111_000.0;
        lon += 0.2 * v_kmh / 3.6 * DT_MS / 1000.0 / 111_000.0;
        let (la, lo, v) = if NO_FIX.contains(&k) {
            (0.0, 0.0, 10.0)
        } else {
            (lat, lon, v_kmh)
        };
        let (throttle, ma) = if pulse { (99, 9000.0) } else { (0, 90.0) };
        let _ = writeln!(
            csv,
            "6.7,-9.8,0.6,9.9,0.6,{la:.6},{lo:.6},{v:.2},{},{throttle},{ma:.2},{}",
            if NO_FIX.contains(&k) { 0 } else { 11 },
            639_009 + (k as f64 * DT_MS) as u64
        );
    }
    csv
}

#[test]
fn a_placeholder_speed_is_flagged_and_never_scored() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("datalog.csv");
    std::fs::write(&path, rakata_log()).unwrap();
    let mapping = Mapping::builtin("rakata-sem").unwrap();
    let (tel, report) = Telemetry::from_csv(&path, Some(&mapping)).unwrap();
    assert_eq!(report.count(IssueKind::PlaceholderSpeed), 1, "{report}");
    let issue = report
        .issues_of(IssueKind::PlaceholderSpeed)
        .next()
        .unwrap();
    assert_eq!(issue.row, NO_FIX.start);
    assert!(issue.message.contains("10.00 km/h"), "{}", issue.message);
    let marked: Vec<usize> = (0..tel.len())
        .filter(|&k| tel.speed_unmeasured(k))
        .collect();
    assert_eq!(marked, NO_FIX.collect::<Vec<_>>());
    // the pieces that are scored hold no placeholder row
    let pieces = tel.measured_pieces(&[]);
    assert_eq!(pieces.len(), 2);
    let rows: usize = pieces.iter().map(|p| p.len()).sum();
    assert_eq!(rows, ROWS - NO_FIX.len());
    assert!(pieces
        .iter()
        .all(|p| p.speed_mps.iter().all(|&v| (v - 10.0 / 3.6).abs() > 1e-9)));

    // the SEM car in the measurement loop (backward mode, from the logged speed): the
    // placeholder is listed and the trips are the two measured pieces
    let p = path.to_str().unwrap();
    let run = common::ecotwin_ok;
    let text = run(&[
        "compare",
        "--vehicle",
        "sem-uc",
        "--mapping",
        "rakata-sem",
        "--telemetry",
        p,
    ]);
    assert!(text.contains("placeholder, not a measurement"), "{text}");
    let d: serde_json::Value = serde_json::from_str(&run(&[
        "diagnose",
        "--vehicle",
        "sem-uc",
        "--mapping",
        "rakata-sem",
        "--telemetry",
        p,
        "--json",
    ]))
    .unwrap();
    assert!(
        d["data_issues"]
            .as_array()
            .unwrap()
            .iter()
            .any(|i| i.as_str().unwrap().contains("placeholder")),
        "{d}"
    );
    // forward mode: no scored piece covers the placeholder stretch
    let f: serde_json::Value = serde_json::from_str(&run(&[
        "compare",
        "--vehicle",
        "sem-uc",
        "--mapping",
        "rakata-sem",
        "--telemetry",
        p,
        "--json",
    ]))
    .unwrap();
    assert_eq!(f["trips"].as_array().unwrap().len(), 2, "{f}");
    let scored_s: f64 = f["trips"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["duration_s"].as_f64().unwrap())
        .sum();
    let total_s = (ROWS - 1) as f64 * DT_MS / 1000.0;
    let placeholder_s = NO_FIX.len() as f64 * DT_MS / 1000.0;
    assert!(
        scored_s <= total_s - placeholder_s + 1e-6,
        "scored {scored_s} s of {total_s} s with {placeholder_s} s of placeholder: {f}"
    );
}

#[test]
fn forward_compare_says_it_leaves_out_the_files_effects() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("datalog.csv");
    std::fs::write(&log, rakata_log()).unwrap();
    let bin = env!("CARGO_BIN_EXE_ecotwin");
    let shown = Command::new(bin)
        .args(["vehicle", "show", "sem-uc"])
        .output()
        .unwrap();
    assert!(shown.status.success());
    let car = format!(
        "{}\n[[effect]]\nname = \"aux\"\n[effect.params]\nextra_w = 5.0\n",
        String::from_utf8_lossy(&shown.stdout)
    );
    let path = dir.path().join("car.toml");
    std::fs::write(&path, car).unwrap();
    let out = Command::new(bin)
        .args(["compare", "--vehicle", path.to_str().unwrap()])
        .args([
            "--mapping",
            "rakata-sem",
            "--telemetry",
            log.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("does not model the file's effects (aux)"),
        "{text}"
    );
}

/// Forward mode draws each piece with `--plot`: the logged speed and current against the
/// model's, as SVG and PNG, beside the run record that `ecotwin report` reads (it used to
/// refuse `--plot`, and before that wrote a figure directory without figures).
#[test]
fn forward_compare_plots_each_piece() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("datalog.csv");
    std::fs::write(&log, rakata_log()).unwrap();
    let figs = dir.path().join("figs");
    let out = Command::new(env!("CARGO_BIN_EXE_ecotwin"))
        .args(["compare", "--vehicle", "sem-uc", "--mapping", "rakata-sem"])
        .args(["--telemetry", log.to_str().unwrap()])
        .args(["--plot", figs.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("figure: ") && text.contains("forward-datalog-1.png"),
        "{text}"
    );
    let svg = std::fs::read_to_string(figs.join("forward-datalog-1.svg")).unwrap();
    for label in ["Speed", "Battery current", "log", "model"] {
        assert!(svg.contains(label), "{label} missing from the figure");
    }
    assert!(figs.join("forward-datalog-1.png").exists());
    assert!(figs.join("run.json").exists() && figs.join("summary.json").exists());
}
