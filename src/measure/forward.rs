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
    let throttle = tel.throttle.as_ref().ok_or_else(|| {
        Error::Simulation(format!(
            "`{}` has no throttle channel: forward comparison needs the logged throttle (use a simple EV and backward mode otherwise)",
            tel.name
        ))
    })?;
    let n = tel.time_s.len();
    let dt_med = tel.median_dt_s().max(1e-3);
    let mut pieces = Vec::new();
    let mut start = 0;
    // a piece ends at a gap and at a row whose speed is not measured (a placeholder): such
    // rows are never scored
    for k in 1..=n {
        if k == n || tel.time_s[k] - tel.time_s[k - 1] > 5.0 * dt_med || tel.speed_unmeasured(k) {
            while start < k && tel.speed_unmeasured(start) {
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
    let vehicle = Vehicle::SemCar(Box::new(car.clone()));
    let mut out = Vec::new();
    for (p, range) in pieces.into_iter().enumerate() {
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
        let mut csv = String::from("distance_m,elevation_m");
        let latlon = tel.lat_deg.as_ref().zip(tel.lon_deg.as_ref());
        if latlon.is_some() {
            csv.push_str(",lat_deg,lon_deg");
        }
        csv.push('\n');
        let mut last = -1.0;
        for k in 0..t.len() {
            if d[k] <= last + 0.5 {
                continue;
            }
            last = d[k];
            let z = tel.elevation_m.as_ref().map_or(0.0, |e| e[range.start + k]);
            csv.push_str(&format!("{:.3},{z:.3}", d[k]));
            if let Some((lat, lon)) = latlon {
                csv.push_str(&format!(
                    ",{:.8},{:.8}",
                    lat[range.start + k],
                    lon[range.start + k]
                ));
            }
            csv.push('\n');
        }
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
        let strategy = Strategy {
            name: format!("{} throttle", tel.name),
            description: String::new(),
            index: Index::Time,
            body: StrategyBody::Table(t.clone(), h),
        };
        crate::table::check_axis(&tel.name, "time_s", &t)?;
        let duration = t.last().copied().unwrap_or(0.0);
        let opts = SimOptions {
            record_trace: true,
            initial_speed_mps: v[0],
            max_time_s: Some(duration),
            ..SimOptions::default()
        };
        let (sum, trace) = simulate(&vehicle, &track, &strategy, &opts)?;
        let tt: Vec<f64> = trace.rows.iter().map(|r| r.time_s).collect();
        let at = |f: &dyn Fn(&crate::sim::TraceRow) -> f64| -> Vec<f64> {
            let y: Vec<f64> = trace.rows.iter().map(f).collect();
            t.iter().map(|&x| interp(&tt, &y, x)).collect()
        };
        // the model at the log's rows
        let mv = at(&|r| r.speed_mps);
        let mi = at(&|r| r.battery_current_a);
        let mu = at(&|r| r.battery_voltage_v);
        let md = at(&|r| r.distance_m);
        let me = at(&|r| r.energy.get(crate::sim::Flow::BatteryTerminal));
        let current = tel.battery_current_a.as_ref().map(|c| &c[range.clone()]);
        let voltage = tel.battery_voltage_v.as_ref().map(|c| &c[range.clone()]);
        let (mut se_v, mut se_i) = (0.0, 0.0);
        let mut e_meas = vec![0.0; t.len()];
        for k in 0..t.len() {
            se_v += (mv[k] - v[k]).powi(2);
            if let Some(c) = current {
                se_i += (mi[k] - c[k]).powi(2);
                if k > 0 {
                    let dtk = t[k] - t[k - 1];
                    let vk = |j: usize| voltage.map_or(mu[j], |u| u[j]);
                    e_meas[k] = e_meas[k - 1] + 0.5 * (vk(k) * c[k] + vk(k - 1) * c[k - 1]) * dtk;
                }
            }
        }
        let m = t.len() as f64;
        let name = if p == 0 {
            tel.name.clone()
        } else {
            format!("{}#{}", tel.name, p + 1)
        };
        let measured = e_meas.last().copied().unwrap_or(0.0);
        let lap_rows = match laps {
            Some(split) => compare_laps(
                split,
                &PieceSeries {
                    piece: &name,
                    time_s: &tel.time_s[range.clone()],
                    distance_log_m: &d,
                    distance_model_m: Some(&md),
                    energy_measured_j: &e_meas,
                    energy_model_j: &me,
                    speed_log_mps: v,
                    speed_model_mps: Some(&mv),
                },
                scoring,
            ),
            None => Vec::new(),
        };
        out.push(ForwardComparison {
            file: name,
            duration_s: duration,
            distance_measured_m: total,
            distance_model_m: sum.distance_m,
            speed_rmse_mps: (se_v / m).sqrt(),
            current_rmse_a: current.map(|_| (se_i / m).sqrt()),
            energy_measured_j: measured,
            energy_model_j: sum.energy_j,
            score: scoring.score(measured, sum.energy_j, Some(sum.distance_m - total), total),
            voltage_from_model: voltage.is_none(),
            laps: lap_rows,
        });
    }
    if out.is_empty() {
        return Err(Error::Simulation(format!(
            "`{}` has no piece of at least 20 s and 10 m between time gaps",
            tel.name
        )));
    }
    Ok(out)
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
