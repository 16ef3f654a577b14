//! Lap segmentation against an independent analytic route: a rounded rectangle driven at an
//! analytic speed, sampled with GPS and speed noise. The lap times are solved from the
//! closed-form distance s(t), not from the code under test.

use super::*;
use crate::measure::telemetry::Channel;

/// Straights [m] and corner radius [m] of the rounded rectangle.
const A_M: f64 = 200.0;
const B_M: f64 = 80.0;
const R_M: f64 = 25.0;
/// WGS-84 equatorial radius [m]: not the projection the code uses (6 371 km), on purpose.
const EARTH_M: f64 = 6_378_137.0;
const LAT0: f64 = 51.5;
const LON0: f64 = -0.1;
/// Waiting on the line [s], sample step [s].
const WAIT_S: f64 = 10.0;
const DT_S: f64 = 0.5;

fn lap_m() -> f64 {
    2.0 * A_M + 2.0 * B_M + 2.0 * std::f64::consts::PI * R_M
}

/// Position on the rounded rectangle at arc length `s` from the middle of the bottom straight.
fn xy(s: f64) -> (f64, f64) {
    use std::f64::consts::FRAC_PI_2 as Q;
    let mut u = (s + A_M / 2.0).rem_euclid(lap_m());
    let arc = Q * R_M;
    let corner = |cx: f64, cy: f64, a0: f64, u: f64| {
        let a = a0 + u / R_M;
        (cx + R_M * a.cos(), cy + R_M * a.sin())
    };
    if u < A_M {
        return (u, 0.0);
    }
    u -= A_M;
    if u < arc {
        return corner(A_M, R_M, -Q, u);
    }
    u -= arc;
    if u < B_M {
        return (A_M + R_M, R_M + u);
    }
    u -= B_M;
    if u < arc {
        return corner(A_M, R_M + B_M, 0.0, u);
    }
    u -= arc;
    if u < A_M {
        return (A_M - u, 2.0 * R_M + B_M);
    }
    u -= A_M;
    if u < arc {
        return corner(0.0, R_M + B_M, Q, u);
    }
    u -= arc;
    if u < B_M {
        return (-R_M, R_M + B_M - u);
    }
    corner(0.0, R_M, 2.0 * Q, u - B_M)
}

/// Analytic speed [m/s] and distance [m] at time t.
fn v_of(t: f64) -> f64 {
    let tau = (t - WAIT_S).max(0.0);
    8.0 * (1.0 - (-tau / 5.0).exp()) + 1.5 * (0.05 * tau).sin()
}
fn s_of(t: f64) -> f64 {
    let tau = (t - WAIT_S).max(0.0);
    8.0 * (tau - 5.0 * (1.0 - (-tau / 5.0).exp())) + 30.0 * (1.0 - (0.05 * tau).cos())
}

/// The time at which s(t) = target, by bisection.
fn t_at(target: f64) -> f64 {
    let (mut lo, mut hi) = (WAIT_S, WAIT_S + 10_000.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if s_of(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// A deterministic noise source in [−1, 1].
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// Rows of the log: time, speed, lat, lon; `laps` laps driven, GPS noise ±`gps_m`.
fn rows(laps: f64, gps_m: f64) -> Vec<[f64; 4]> {
    let mut rng = Lcg(7);
    let end = t_at(laps * lap_m());
    let n = (end / DT_S) as usize;
    (0..=n)
        .map(|i| {
            let t = i as f64 * DT_S;
            let (x, y) = xy(s_of(t));
            let (x, y) = (x - A_M / 2.0 + gps_m * rng.next(), y + gps_m * rng.next());
            let lat = LAT0 + (y / EARTH_M).to_degrees();
            let lon = LON0 + (x / (EARTH_M * LAT0.to_radians().cos())).to_degrees();
            let v = (v_of(t) + 0.1 * rng.next()).max(0.0);
            [t, v, lat, lon]
        })
        .collect()
}

fn telemetry(rows: &[[f64; 4]], with_positions: bool) -> Telemetry {
    let col = |j: usize| rows.iter().map(|r| r[j]).collect::<Vec<f64>>();
    let tel = Telemetry::new("circuit", col(0), col(1)).unwrap();
    if !with_positions {
        return tel;
    }
    tel.with_channel(Channel::LatDeg, col(2))
        .unwrap()
        .with_channel(Channel::LonDeg, col(3))
        .unwrap()
}

/// Every complete lap ends within `tol_s` of its analytic time, and is one lap long.
fn check_laps(split: &LapSplit, expect_complete: &[usize], tol_s: f64) {
    let complete: Vec<&Lap> = split.laps.iter().filter(|l| l.complete()).collect();
    let numbers: Vec<usize> = split
        .laps
        .iter()
        .enumerate()
        .filter(|(_, l)| l.complete())
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(numbers, expect_complete, "{split:#?}");
    for l in complete {
        let k = split.laps.iter().position(|x| x == l).unwrap() + 1;
        let (t0, t1) = (t_at((k - 1) as f64 * lap_m()), t_at(k as f64 * lap_m()));
        let t0 = if k == 1 { WAIT_S } else { t0 };
        assert!(
            (l.start_s - t0).abs() <= tol_s && (l.end_s - t1).abs() <= tol_s,
            "lap {k}: {:.2}–{:.2} s, analytic {t0:.2}–{t1:.2} s",
            l.start_s,
            l.end_s
        );
        assert!(
            (l.distance_m - lap_m()).abs() < 0.015 * lap_m(),
            "lap {k}: {} m, analytic {} m",
            l.distance_m,
            lap_m()
        );
    }
}

#[test]
fn positions_find_the_analytic_laps() {
    let tel = telemetry(&rows(3.4, 2.0), true);
    let split = split_laps(&tel, &LapSettings::default()).unwrap();
    assert_eq!(split.method, "positions");
    assert_eq!(split.laps.len(), 4, "{split:#?}");
    check_laps(&split, &[1, 2, 3], 1.0);
    assert_eq!(split.complete, 3);
    let last = split.laps.last().unwrap();
    assert!(
        last.partial.as_deref().unwrap().contains("ends before"),
        "{last:?}"
    );
    // the 10 s on the line are not lap time (GPS noise there makes no lap)
    assert!(split.notes[0].contains("standstill"), "{:?}", split.notes);
}

#[test]
fn the_length_method_finds_the_same_laps() {
    let tel = telemetry(&rows(3.4, 2.0), false);
    let split = split_laps(&tel, &LapSettings::by_length(lap_m()).unwrap()).unwrap();
    assert_eq!(split.method, "length");
    check_laps(&split, &[1, 2, 3], 1.0);
}

/// A lap length 10 % short is not the circuit: the test of the boundaries fails on it (the
/// check can fail, and does when the lap is wrong).
#[test]
fn a_wrong_lap_length_misses_the_analytic_laps() {
    let tel = telemetry(&rows(3.4, 2.0), false);
    let split = split_laps(&tel, &LapSettings::by_length(0.9 * lap_m()).unwrap()).unwrap();
    let r = std::panic::catch_unwind(|| check_laps(&split, &[1, 2, 3], 1.0));
    assert!(r.is_err(), "a 10 % short lap passed the analytic check");
}

#[test]
fn a_dropout_away_from_the_start_changes_nothing() {
    let mut r = rows(3.4, 2.0);
    let t_mid = t_at(1.5 * lap_m());
    for row in r.iter_mut().filter(|x| (x[0] - t_mid).abs() < 10.0) {
        row[2] = 0.0;
        row[3] = 0.0;
    }
    let split = split_laps(&telemetry(&r, true), &LapSettings::default()).unwrap();
    check_laps(&split, &[1, 2, 3], 1.0);
}

#[test]
fn a_dropout_over_the_start_is_bridged_and_flagged() {
    let mut r = rows(3.4, 2.0);
    let t_pass = t_at(2.0 * lap_m());
    // 60 m before to 60 m after the second pass of the line: no fix
    for row in r.iter_mut().filter(|x| (x[0] - t_pass).abs() < 60.0 / 8.0) {
        row[2] = 0.0;
        row[3] = 0.0;
    }
    let split = split_laps(&telemetry(&r, true), &LapSettings::default()).unwrap();
    assert_eq!(split.laps.len(), 4, "{split:#?}");
    check_laps(&split, &[1], 1.0);
    let lap2 = &split.laps[1];
    assert!(
        lap2.partial.as_deref().unwrap().contains("GPS dropout"),
        "{lap2:?}"
    );
    // the bridged boundary is still near the analytic pass
    assert!((lap2.end_s - t_pass).abs() < 1.5, "{lap2:?} vs {t_pass}");
}

#[test]
fn a_time_gap_makes_its_lap_partial() {
    let mut r = rows(3.4, 2.0);
    let t_mid = t_at(1.5 * lap_m());
    r.retain(|x| (x[0] - t_mid).abs() > 5.0);
    let split = split_laps(&telemetry(&r, true), &LapSettings::default()).unwrap();
    check_laps(&split, &[1, 3], 1.0);
    assert!(split.laps[1]
        .partial
        .as_deref()
        .unwrap()
        .contains("time gap"));
    // by length, the position on the lap is lost after a gap while moving
    let split = split_laps(
        &telemetry(&r, false),
        &LapSettings::by_length(lap_m()).unwrap(),
    )
    .unwrap();
    assert_eq!(split.complete, 1, "{split:#?}");
    assert!(split
        .notes
        .iter()
        .any(|n| n.contains("position on the lap is lost")));
}

#[test]
fn no_positions_and_no_length_is_said() {
    let tel = telemetry(&rows(1.2, 2.0), false);
    let split = split_laps(&tel, &LapSettings::default()).unwrap();
    assert_eq!(split.method, "none");
    assert_eq!(split.complete, 0);
    assert_eq!(split.laps.len(), 1);
    assert!(
        split.notes.iter().any(|n| n.contains("--lap-m")),
        "{split:?}"
    );
}

#[test]
fn a_single_partial_lap_is_said_and_not_numbered() {
    let tel = telemetry(&rows(0.8, 2.0), true);
    let split = split_laps(&tel, &LapSettings::default()).unwrap();
    assert_eq!(split.complete, 0);
    assert_eq!(split.laps[0].number, None);
    assert!(
        split
            .notes
            .iter()
            .any(|n| n.contains("only 0 complete lap")),
        "{:?}",
        split.notes
    );
}

#[test]
fn bad_settings_are_refused() {
    let tel = telemetry(&rows(1.2, 2.0), true);
    let bad = LapSettings {
        method: LapMethod::Positions {
            gate_radius_m: 0.0,
            start: None,
        },
        ..LapSettings::default()
    };
    let e = split_laps(&tel, &bad).unwrap_err().to_string();
    assert!(e.contains("gate radius 0 m"), "{e}");
    let e = LapSettings::by_length(-5.0).unwrap_err().to_string();
    assert!(e.contains("lap length -5 m"), "{e}");
}
