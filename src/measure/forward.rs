//! Forward comparison (as in the published validation of the SEM car): the logged throttle
//! drives the twin along the logged route, and the simulated speed, battery current and
//! energy are compared with the log.
//!
//! The route is built from the log: distance from the integrated speed, curvature from the
//! GPS positions when logged, elevation when logged (else flat). The log is split at time gaps
//! (longer than 5 × the median step); each piece of at least 20 s in which the vehicle moves
//! at least 10 m is simulated from its own first speed. Without a logged voltage, the measured energy is ∫ V_model·I_measured dt,
//! i.e. the comparison is then one of charge (current), reported as energy for convenience.

use std::path::Path;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::measure::lap_compare::{compare_laps, EnergyScore, LapComparison, PieceSeries, Scoring};
use crate::measure::laps::LapSplit;
use crate::measure::telemetry::Telemetry;
use crate::sim::{simulate, SimOptions};
use crate::strategy::{Index, Strategy, StrategyBody};
use crate::track::{parse_meta, Track};
use crate::vehicle::{SemCar, Vehicle};

/// One simulated piece of a log.
#[derive(Debug, Clone, Serialize)]
pub struct ForwardComparison {
    pub file: String,
    pub duration_s: f64,
    pub distance_measured_m: f64,
    pub distance_model_m: f64,
    /// RMSE of speed, model against log [m/s].
    pub speed_rmse_mps: f64,
    /// RMSE of battery current [A] (when logged).
    pub current_rmse_a: Option<f64>,
    pub energy_measured_j: f64,
    pub energy_model_j: f64,
    /// The energy error, scored only when the model stayed on the logged route and the
    /// measured energy is above the floor ([`Scoring`]).
    #[serde(flatten)]
    pub score: EnergyScore,
    /// Whether the measured energy uses the model's voltage (no voltage logged).
    pub voltage_from_model: bool,
    /// The laps of the piece (when a lap split is given).
    pub laps: Vec<LapComparison>,
}

fn interp(x: &[f64], y: &[f64], at: f64) -> f64 {
    crate::track::interp_clamped(x, y, at)
}

/// Simulates every piece of a log with its throttle and compares, with the default
/// [`Scoring`] and no laps.
pub fn forward_compare(car: &SemCar, tel: &Telemetry) -> Result<Vec<ForwardComparison>> {
    forward_compare_with(car, tel, None, &Scoring::default())
}

/// One piece of a log, made ready to be driven by any SEM car: its rows, the route rebuilt
/// from the log (distance from the integrated speed, curvature from the positions, elevation
/// when logged), the throttle as a time table and the run's options. Built once by
/// [`prepare_pieces`]; [`ForwardPiece::simulate`] then drives a car along it (the forward
/// fit drives many cars along the same pieces).
#[derive(Debug, Clone)]
pub struct ForwardPiece {
    /// The piece's name: the log's, with `#2`, `#3`, … after the first.
    pub name: String,
    /// The log's rows of this piece.
    pub rows: std::ops::Range<usize>,
    /// Time from the piece's start [s], one per row.
    pub time_s: Vec<f64>,
    /// Distance integrated from the logged speed [m], one per row.
    pub distance_log_m: Vec<f64>,
    track: Track,
    strategy: Strategy,
    opts: SimOptions,
}

/// The model along one piece, read at the log's rows.
#[derive(Debug, Clone)]
pub struct PieceRun {
    pub speed_mps: Vec<f64>,
    pub battery_current_a: Vec<f64>,
    pub battery_voltage_v: Vec<f64>,
    pub distance_m: Vec<f64>,
    /// Battery terminal energy since the piece's start [J].
    pub energy_j: Vec<f64>,
    /// The run's summary (distance and energy at its end).
    pub summary: crate::sim::Summary,
}

/// Deceleration beyond which a car with its throttle off is braking [m/s²]: about 5 × the
/// coast-down deceleration of an eco-marathon car at 8 m/s (C_rr 0.002–0.01 and C_d·A
/// 0.1–0.3 m² on 150 kg give 0.03–0.12 m/s²).
pub const BRAKING_DECEL_MPS2: f64 = 0.3;

/// Shortest braking stretch that ends a piece [s].
pub const BRAKING_MIN_S: f64 = 2.0;

/// Speed below which a braking stretch has brought the car to a stop [m/s].
pub const BRAKING_STOP_MPS: f64 = 1.0;

/// A stretch of the log in which the car slows to a stop faster than it can coast with its
/// throttle off: the driver brakes, which the log does not record, so the throttle cannot
/// drive the twin through it and the model would coast on past the logged route
/// (docs/measurement.md, "Forward mode").
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Braking {
    /// Rows [first, last] of the log.
    pub first_row: usize,
    pub last_row: usize,
    /// Its start and end [s] (log time) and the speeds there [m/s].
    pub start_s: f64,
    pub end_s: f64,
    pub speed_start_mps: f64,
    pub speed_end_mps: f64,
}

impl Braking {
    /// One sentence for the reports, naming the log `name`.
    pub fn note(&self, name: &str) -> String {
        format!(
            "{name}: t = {:.1}–{:.1} s: the speed falls from {:.1} to {:.1} m/s ({:.2} m/s²) with the throttle off: braking, which the log does not record; forward mode leaves these rows out (a piece ends where the braking begins)",
            self.start_s,
            self.end_s,
            self.speed_start_mps,
            self.speed_end_mps,
            (self.speed_start_mps - self.speed_end_mps) / (self.end_s - self.start_s).max(1e-9)
        )
    }
}

/// The braking stops of a log: runs of at least [`BRAKING_MIN_S`] in which the throttle is
/// off (≤ 2 %) and the speed, median-filtered over 5 rows against single-row GPS spikes,
/// falls faster than [`BRAKING_DECEL_MPS2`] over ±0.5 s, and that end below
/// [`BRAKING_STOP_MPS`]. A slowing that does not end in a stop is left to the comparison
/// (it shows as a speed error). None without a throttle channel.
pub fn braking_stretches(tel: &Telemetry) -> Vec<Braking> {
    let Some(h) = tel.throttle.as_ref() else {
        return Vec::new();
    };
    let (t, n) = (&tel.time_s, tel.time_s.len());
    let v: Vec<f64> = (0..n)
        .map(|k| {
            let mut w: Vec<f64> = tel.speed_mps[k.saturating_sub(2)..(k + 3).min(n)].to_vec();
            w.sort_by(f64::total_cmp);
            w[w.len() / 2]
        })
        .collect();
    let braking = |k: usize| -> bool {
        let a = (0..k).rev().find(|&j| t[k] - t[j] >= 0.5).unwrap_or(0);
        let b = (k + 1..n).find(|&j| t[j] - t[k] >= 0.5).unwrap_or(n - 1);
        h[k] <= 0.02 && b > a && (v[a] - v[b]) / (t[b] - t[a]) > BRAKING_DECEL_MPS2
    };
    let mut out = Vec::new();
    let mut k = 0;
    while k < n {
        if !braking(k) {
            k += 1;
            continue;
        }
        let first = k;
        while k + 1 < n && braking(k + 1) {
            k += 1;
        }
        let stopped = (k..(k + 3).min(n)).any(|j| v[j] < BRAKING_STOP_MPS);
        if t[k] - t[first] >= BRAKING_MIN_S && stopped {
            out.push(Braking {
                first_row: first,
                last_row: k,
                start_s: t[first],
                end_s: t[k],
                speed_start_mps: tel.speed_mps[first],
                speed_end_mps: tel.speed_mps[k],
            });
        }
        k += 1;
    }
    out
}

/// The pieces of a log that forward mode simulates: split at time gaps (longer than 5 × the
/// median step), at rows whose speed is not measured and at braking ([`braking_stretches`]:
/// its rows belong to no piece); each piece of at least 20 s in which the vehicle moves at
/// least 10 m.
fn piece_ranges(tel: &Telemetry) -> Vec<std::ops::Range<usize>> {
    let n = tel.time_s.len();
    let dt_med = tel.median_dt_s().max(1e-3);
    let mut excluded: Vec<bool> = (0..n).map(|k| tel.speed_unmeasured(k)).collect();
    for b in braking_stretches(tel) {
        excluded[b.first_row..=b.last_row].fill(true);
    }
    let mut pieces = Vec::new();
    let mut start = 0;
    // a piece ends at a gap, at a row whose speed is not measured (a placeholder) and at
    // braking: such rows are never scored
    for k in 1..=n {
        if k == n || tel.time_s[k] - tel.time_s[k - 1] > 5.0 * dt_med || excluded[k] {
            while start < k && excluded[start] {
                start += 1;
            }
            if start >= k {
                start = k;
                continue;
            }
            let moved: f64 = (start + 1..k)
                .map(|j| {
                    0.5 * (tel.speed_mps[j] + tel.speed_mps[j - 1])
                        * (tel.time_s[j] - tel.time_s[j - 1])
                })
                .sum();
            if tel.time_s[k - 1] - tel.time_s[start] >= 20.0 && moved >= 10.0 {
                pieces.push(start..k);
            }
            start = k;
        }
    }
    pieces
}

/// The log's pieces ([`ForwardPiece`]), each with its route and throttle; an error when the
/// log has no throttle or no piece long enough.
pub fn prepare_pieces(tel: &Telemetry) -> Result<Vec<ForwardPiece>> {
    let throttle = tel.throttle.as_ref().ok_or_else(|| {
        Error::Simulation(format!(
            "`{}` has no throttle channel: forward comparison needs the logged throttle (use a simple EV and backward mode otherwise)",
            tel.name
        ))
    })?;
    let pieces: Vec<ForwardPiece> = piece_ranges(tel)
        .into_iter()
        .enumerate()
        .map(|(p, range)| prepare_piece(tel, throttle, p, range))
        .collect::<Result<_>>()?;
    if pieces.is_empty() {
        return Err(Error::Simulation(format!(
            "`{}` has no piece of at least 20 s and 10 m between time gaps",
            tel.name
        )));
    }
    Ok(pieces)
}

/// The route of one piece as a track profile (CSV text): distance, elevation and, when
/// logged, positions, one point per 0.5 m or more of travel; and the last distance written.
fn route_csv(tel: &Telemetry, range: &std::ops::Range<usize>, d: &[f64]) -> (String, f64) {
    let mut csv = String::from("distance_m,elevation_m");
    let latlon = tel.lat_deg.as_ref().zip(tel.lon_deg.as_ref());
    if latlon.is_some() {
        csv.push_str(",lat_deg,lon_deg");
    }
    csv.push('\n');
    let mut last = -1.0;
    for (k, &dk) in d.iter().enumerate() {
        if dk <= last + 0.5 {
            continue;
        }
        last = dk;
        let z = tel.elevation_m.as_ref().map_or(0.0, |e| e[range.start + k]);
        csv.push_str(&format!("{dk:.3},{z:.3}"));
        if let Some((lat, lon)) = latlon {
            csv.push_str(&format!(
                ",{:.8},{:.8}",
                lat[range.start + k],
                lon[range.start + k]
            ));
        }
        csv.push('\n');
    }
    (csv, last)
}

fn prepare_piece(
    tel: &Telemetry,
    throttle: &[f64],
    p: usize,
    range: std::ops::Range<usize>,
) -> Result<ForwardPiece> {
    let t0 = tel.time_s[range.start];
    let t: Vec<f64> = tel.time_s[range.clone()].iter().map(|x| x - t0).collect();
    let v = &tel.speed_mps[range.clone()];
    let h: Vec<f64> = throttle[range.clone()]
        .iter()
        .map(|x| x.clamp(0.0, 1.0))
        .collect();
    // route by distance
    let mut d = vec![0.0; t.len()];
    for k in 1..t.len() {
        d[k] = d[k - 1] + 0.5 * (v[k] + v[k - 1]) * (t[k] - t[k - 1]);
    }
    let total = d.last().copied().unwrap_or(0.0);
    let (csv, last) = route_csv(tel, &range, &d);
    let lap = (1.5 * total + 100.0).max(10.0);
    let meta = parse_meta(
        Path::new(&tel.name),
        &format!(
            "name = \"{}\"\nprofile_csv = \"\"\nclosed_loop = false\nlap_length_m = {lap}\nstanding_start = {}\nfinal_stop = false\ncurvature_smoothing_m = 20.0\n",
            tel.name,
            v[0] < 0.3
        ),
    )?;
    let track = if last > 1.0 {
        Track::from_parts(meta, Path::new(&tel.name), &csv)?
    } else {
        Track::flat(&tel.name, lap)
    };
    crate::table::check_axis(&tel.name, "time_s", &t)?;
    let duration = t.last().copied().unwrap_or(0.0);
    let strategy = Strategy {
        name: format!("{} throttle", tel.name),
        description: String::new(),
        index: Index::Time,
        body: StrategyBody::Table(t.clone(), h),
    };
    let opts = SimOptions {
        record_trace: true,
        initial_speed_mps: v[0],
        max_time_s: Some(duration),
        ..SimOptions::default()
    };
    let name = if p == 0 {
        tel.name.clone()
    } else {
        format!("{}#{}", tel.name, p + 1)
    };
    Ok(ForwardPiece {
        name,
        rows: range,
        time_s: t,
        distance_log_m: d,
        track,
        strategy,
        opts,
    })
}

impl ForwardPiece {
    /// Duration of the piece [s].
    pub fn duration_s(&self) -> f64 {
        self.time_s.last().copied().unwrap_or(0.0)
    }

    /// Length of the logged route [m].
    pub fn distance_measured_m(&self) -> f64 {
        self.distance_log_m.last().copied().unwrap_or(0.0)
    }

    /// Drives `car` along the piece from the logged first speed with the logged throttle
    /// (the forward simulation, [`crate::sim::simulate`]) and reads the model at the log's rows.
    pub fn simulate(&self, car: &SemCar) -> Result<PieceRun> {
        let vehicle = Vehicle::SemCar(Box::new(car.clone()));
        let (summary, trace) = simulate(&vehicle, &self.track, &self.strategy, &self.opts)?;
        let tt: Vec<f64> = trace.rows.iter().map(|r| r.time_s).collect();
        let at = |f: &dyn Fn(&crate::sim::TraceRow) -> f64| -> Vec<f64> {
            let y: Vec<f64> = trace.rows.iter().map(f).collect();
            self.time_s.iter().map(|&x| interp(&tt, &y, x)).collect()
        };
        Ok(PieceRun {
            speed_mps: at(&|r| r.speed_mps),
            battery_current_a: at(&|r| r.battery_current_a),
            battery_voltage_v: at(&|r| r.battery_voltage_v),
            distance_m: at(&|r| r.distance_m),
            energy_j: at(&|r| r.energy.get(crate::sim::Flow::BatteryTerminal)),
            summary,
        })
    }
}

/// Simulates every piece of a log with its throttle and compares, piece by piece and, with
/// a lap split of the same log, lap by lap.
pub fn forward_compare_with(
    car: &SemCar,
    tel: &Telemetry,
    laps: Option<&LapSplit>,
    scoring: &Scoring,
) -> Result<Vec<ForwardComparison>> {
    if tel.battery_current_a.is_none() {
        // a score needs a measured energy: without a current there is none
        return Err(Error::Simulation(format!(
            "{}: no measured energy: the log has no battery_current_a, so the model's energy \
             cannot be scored (map the current column with --mapping)",
            tel.context()
        )));
    }
    prepare_pieces(tel)?
        .iter()
        .map(|piece| compare_piece(car, tel, piece, laps, scoring))
        .collect()
}

/// The measured energy along a piece [J], cumulative per row: ∫ V·I dt with the logged
/// voltage, or with the model's `model_voltage_v` when none is logged.
fn measured_energy_j(
    tel: &Telemetry,
    piece: &ForwardPiece,
    current_a: &[f64],
    model_voltage_v: &[f64],
) -> Vec<f64> {
    let t = &piece.time_s;
    let voltage = tel
        .battery_voltage_v
        .as_ref()
        .map(|c| &c[piece.rows.clone()]);
    let vk = |j: usize| voltage.map_or(model_voltage_v[j], |u| u[j]);
    let mut e_meas = vec![0.0; t.len()];
    for k in 1..t.len() {
        let dtk = t[k] - t[k - 1];
        e_meas[k] =
            e_meas[k - 1] + 0.5 * (vk(k) * current_a[k] + vk(k - 1) * current_a[k - 1]) * dtk;
    }
    e_meas
}

/// Root mean square of `model − log` over the rows.
pub(crate) fn rmse(model: &[f64], log: &[f64]) -> f64 {
    let se: f64 = model.iter().zip(log).map(|(m, l)| (m - l).powi(2)).sum();
    (se / log.len().max(1) as f64).sqrt()
}

fn compare_piece(
    car: &SemCar,
    tel: &Telemetry,
    piece: &ForwardPiece,
    laps: Option<&LapSplit>,
    scoring: &Scoring,
) -> Result<ForwardComparison> {
    let run = piece.simulate(car)?;
    let range = piece.rows.clone();
    let v = &tel.speed_mps[range.clone()];
    let current = tel.battery_current_a.as_ref().map(|c| &c[range.clone()]);
    let e_meas = match current {
        Some(c) => measured_energy_j(tel, piece, c, &run.battery_voltage_v),
        None => vec![0.0; v.len()],
    };
    let total = piece.distance_measured_m();
    let measured = e_meas.last().copied().unwrap_or(0.0);
    let sum = &run.summary;
    let lap_rows = match laps {
        Some(split) => compare_laps(
            split,
            &PieceSeries {
                piece: &piece.name,
                time_s: &tel.time_s[range],
                distance_log_m: &piece.distance_log_m,
                distance_model_m: Some(&run.distance_m),
                energy_measured_j: &e_meas,
                energy_model_j: &run.energy_j,
                speed_log_mps: v,
                speed_model_mps: Some(&run.speed_mps),
            },
            scoring,
        ),
        None => Vec::new(),
    };
    Ok(ForwardComparison {
        file: piece.name.clone(),
        duration_s: piece.duration_s(),
        distance_measured_m: total,
        distance_model_m: sum.distance_m,
        speed_rmse_mps: rmse(&run.speed_mps, v),
        current_rmse_a: current.map(|c| rmse(&run.battery_current_a, c)),
        energy_measured_j: measured,
        energy_model_j: sum.energy_j,
        score: scoring.score(measured, sum.energy_j, Some(sum.distance_m - total), total),
        voltage_from_model: tel.battery_voltage_v.is_none(),
        laps: lap_rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::telemetry::Channel;
    use crate::vehicle::presets;

    /// A log made by the twin itself is reproduced: the simulated speed and energy follow
    /// the "measured" ones (the route is rebuilt from the logged speed, so small differences
    /// remain from the flat, straight route and the resampling).
    #[test]
    fn the_twins_own_log_is_reproduced() {
        let car = presets::sem_car();
        let vehicle = Vehicle::SemCar(Box::new(car.clone()));
        let track = Track::flat("flat", 3000.0);
        let strategy = presets::strategy("reference").unwrap();
        let opts = SimOptions {
            record_trace: true,
            max_time_s: Some(200.0),
            ..SimOptions::default()
        };
        let (sum, trace) = simulate(&vehicle, &track, &strategy, &opts).unwrap();
        // log every fifth step
        let rows: Vec<_> = trace.rows.iter().step_by(5).collect();
        let col = |f: &dyn Fn(&crate::sim::TraceRow) -> f64| {
            rows.iter().map(|r| f(r)).collect::<Vec<f64>>()
        };
        let tel = Telemetry::new("own", col(&|r| r.time_s), col(&|r| r.speed_mps))
            .unwrap()
            .with_channel(Channel::Throttle, col(&|r| r.throttle))
            .unwrap()
            .with_channel(Channel::BatteryCurrentA, col(&|r| r.battery_current_a))
            .unwrap()
            .with_channel(Channel::BatteryVoltageV, col(&|r| r.battery_voltage_v))
            .unwrap();
        let c = forward_compare(&car, &tel).unwrap();
        assert_eq!(c.len(), 1);
        let c = &c[0];
        assert!(c.speed_rmse_mps < 0.05, "{c:?}");
        // the model energy against the twin's own (the throttle is re-sampled at 1 s)
        let rel = (c.energy_model_j - sum.energy_j) / sum.energy_j;
        assert!(
            rel.abs() < 0.02,
            "{} J vs {} J: {c:?}",
            c.energy_model_j,
            sum.energy_j
        );
        assert!(
            (c.distance_model_m - sum.distance_m).abs() < 0.01 * sum.distance_m,
            "{c:?}"
        );
    }

    /// A log that cruises, then slows at 0.5 m/s² with the throttle off: a stop is braking
    /// (found, and the piece ends where it begins); the same slowing that ends at 2.5 m/s is
    /// not a stop and stays in the piece.
    #[test]
    fn braking_to_a_stop_ends_the_piece() {
        let t: Vec<f64> = (0..=120).map(|k| k as f64 * 0.5).collect();
        let log = |v_end: f64| {
            let v: Vec<f64> = t
                .iter()
                .map(|&t| {
                    if t < 40.0 {
                        5.0
                    } else {
                        (5.0 - 0.5 * (t - 40.0)).max(v_end)
                    }
                })
                .collect();
            let h: Vec<f64> = t
                .iter()
                .map(|&t| if t < 40.0 { 0.3 } else { 0.0 })
                .collect();
            Telemetry::new("b", t.clone(), v)
                .unwrap()
                .with_channel(Channel::Throttle, h)
                .unwrap()
                .with_channel(Channel::BatteryCurrentA, vec![1.0; t.len()])
                .unwrap()
        };
        let stop = log(0.0);
        let b = braking_stretches(&stop);
        assert_eq!(b.len(), 1, "{b:?}");
        assert!(
            (b[0].start_s - 40.0).abs() <= 1.0 && (b[0].end_s - 50.0).abs() <= 1.0,
            "{b:?}"
        );
        let pieces = prepare_pieces(&stop).unwrap();
        assert_eq!(pieces.len(), 1);
        assert!(pieces[0].rows.end <= b[0].first_row, "{:?}", pieces[0].rows);
        assert!(b[0]
            .note("b")
            .contains("braking, which the log does not record"));
        let glide = log(2.5);
        assert!(braking_stretches(&glide).is_empty());
        assert_eq!(prepare_pieces(&glide).unwrap()[0].rows, 0..t.len());
    }

    #[test]
    fn a_log_without_throttle_is_refused() {
        let tel = Telemetry::new("x", vec![0.0, 1.0, 2.0], vec![0.0, 1.0, 2.0])
            .unwrap()
            .with_channel(Channel::BatteryCurrentA, vec![1.0; 3])
            .unwrap();
        let e = forward_compare(&presets::sem_car(), &tel)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no throttle channel"), "{e}");
    }

    #[test]
    fn a_log_without_current_is_not_scored() {
        let tel = Telemetry::new("x", vec![0.0, 1.0, 2.0], vec![0.0, 1.0, 2.0])
            .unwrap()
            .with_channel(Channel::Throttle, vec![0.5; 3])
            .unwrap();
        let e = forward_compare(&presets::sem_car(), &tel)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("telemetry `x`: no measured energy: the log has no battery_current_a"),
            "{e}"
        );
    }
}
