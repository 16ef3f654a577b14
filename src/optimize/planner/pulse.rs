//! The planned speed profile as a pulse-and-glide throttle plan the twin drives.
//!
//! A band controller follows the planned speed v_p(s), scaled by σ: below σ·v_p − δ it
//! pulses, above σ·v_p + δ it coasts, and in between it keeps doing what it did. A pulse
//! holds the motor current at I*: its throttle at each speed is the one at which
//! [`SemCar::engaged`] draws I* per motor (tabulated once per I*), so that the launch from
//! rest is as gentle as the pulses later on. It is run through the twin's stage model ([`crate::optimize::dp::Plant::step`], the
//! same components as `simulate`) every 0.5 m, and the switches become a distance-indexed
//! throttle table. For each (h, δ) of a small grid, σ is bisected until the re-simulated
//! run (`simulate`'s forward twin) just meets the time limit, and the feasible plan of least
//! re-simulated energy is kept.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::optimize::dp::{BatteryState, Control, Plant};
use crate::sim::forward::simulate_plan;
use crate::sim::{SimOptions, Summary};
use crate::strategy::{Index, Strategy, StrategyBody};
use crate::track::{interp_clamped, Track};
use crate::vehicle::SemCar;

use super::SpeedPlan;

/// The search of [`pulse_plan`].
#[derive(Debug, Clone, PartialEq)]
pub struct PulseSettings {
    /// Pulse motor currents I* tried [A per motor] (default 4 to 25 A).
    pub currents_a: Vec<f64>,
    /// Half-widths δ of the band tried [m/s] (default 0.25, 0.5, 1, 1.5, 2).
    pub bands_mps: Vec<f64>,
    /// Step of the band controller [m] (default 0.5 m).
    pub step_m: f64,
    /// Bisection steps on the speed scale σ (default 12).
    pub scale_iterations: usize,
}

impl Default for PulseSettings {
    fn default() -> Self {
        PulseSettings {
            currents_a: vec![4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0, 25.0],
            bands_mps: vec![0.25, 0.5, 1.0, 1.5, 2.0],
            step_m: 0.5,
            scale_iterations: 12,
        }
    }
}

/// The chosen pulse-and-glide plan.
#[derive(Debug, Clone)]
pub struct PulsePlan {
    pub strategy: Strategy,
    /// The strategy re-simulated by the twin.
    pub resim: Summary,
    /// Motor current of the pulses [A].
    pub current_a: f64,
    /// Half-width δ of the band around the planned speed [m/s].
    pub band_mps: f64,
    pub speed_scale: f64,
    /// Pulses of the plan.
    pub pulses: usize,
    /// Candidate plans re-simulated.
    pub evaluations: usize,
}

/// Speed spacing of the throttle-for-current table [m/s].
const H_TABLE_DV: f64 = 0.05;

/// The throttle at which one motor draws `current_a` with the freewheel engaged, at speeds
/// 0, 0.05, … m/s up to `top` (1 where even full throttle draws less), by bisection on
/// [`SemCar::engaged`], which draws more current at a higher throttle.
fn throttle_for_current(car: &SemCar, current_a: f64, top: f64) -> Vec<f64> {
    let b = car.battery.initial_soc;
    let n = (top / H_TABLE_DV).ceil() as usize + 2;
    (0..n)
        .map(|j| {
            let v = j as f64 * H_TABLE_DV;
            if car.engaged(1.0, v, b, 0.0).motor_current_a <= current_a {
                return 1.0;
            }
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..30 {
                let mid = 0.5 * (lo + hi);
                if car.engaged(mid, v, b, 0.0).motor_current_a > current_a {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            // to 0.01, so that the plan's table stays short
            (hi * 100.0).ceil() / 100.0
        })
        .collect()
}

/// How the band controller's run is stepped: its step [m], the start speed [m/s] and the
/// positions of the stops [m].
#[derive(Clone, Copy)]
struct BandRun<'a> {
    step_m: f64,
    v0: f64,
    stops_m: &'a [f64],
}

/// The band controller's throttle along the run, one value per step.
fn band_throttle(
    car: &SemCar,
    track: &Track,
    plan: &SpeedPlan,
    h_of_v: &[f64],
    (band, scale): (f64, f64),
    run: &BandRun,
) -> Option<Vec<(f64, f64)>> {
    let BandRun {
        step_m,
        v0,
        stops_m,
    } = *run;
    let plant = Plant::Sem(car);
    let length = track.run_distance_m();
    let n = (length / step_m).ceil() as usize;
    let ds = length / n as f64;
    let mut v = v0;
    let mut b: BatteryState = plant.initial_battery();
    let mut driving = true;
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(n);
    let mut next_stop = 0;
    for k in 0..n {
        let mut s = k as f64 * ds;
        if next_stop < stops_m.len() && stops_m[next_stop] <= s + 1e-9 {
            // the car stops here, as the forward twin does, and leaves from rest: the launch
            // is put at the stop itself, so that the twin, at rest there, drives it
            v = 0.0;
            driving = true;
            // (a step that began within 4 cm before the stop is moved back, so that the
            // table's switches stay 2 cm apart)
            let at = stops_m[next_stop] - 0.01;
            if let Some(last) = out.last_mut() {
                last.0 = last.0.min(at - 0.04);
            }
            s = at;
            next_stop += 1;
        }
        let target = scale * interp_clamped(&plan.distance_m, &plan.speed_mps, s);
        if driving && v > target + band {
            driving = false;
        } else if !driving && v < target - band {
            driving = true;
        }
        let level = h_of_v[((v / H_TABLE_DV).round() as usize).min(h_of_v.len() - 1)];
        let u = if driving {
            Control::Throttle(level)
        } else {
            Control::Coast
        };
        // a throttle that cannot drive at this speed coasts instead
        let s_step = k as f64 * ds;
        let st = plant
            .step(track, s_step, ds, v, u, b, f64::INFINITY)
            .or_else(|| plant.step(track, s_step, ds, v, Control::Coast, b, f64::INFINITY))?;
        let h = if st.energy_j > 0.0 { level } else { 0.0 };
        out.push((s, h));
        v = st.v1_mps;
        b = plant.battery_after(b, &st);
    }
    Some(out)
}

/// A per-step throttle as a distance table: constant runs, ±1 cm changes at switches.
fn table_strategy(steps: &[(f64, f64)], length_m: f64, name: &str) -> Strategy {
    let mut x = Vec::new();
    let mut h = Vec::new();
    let mut prev: Option<f64> = None;
    for &(s, level) in steps {
        match prev {
            None => {
                x.push(s);
                h.push(level);
            }
            Some(p) if p != level => {
                x.push(s - 0.01);
                h.push(p);
                x.push(s + 0.01);
                h.push(level);
            }
            _ => {}
        }
        prev = Some(level);
    }
    if x.last().is_none_or(|&l| length_m > l) {
        x.push(length_m);
        h.push(prev.unwrap_or(0.0));
    }
    Strategy {
        name: name.into(),
        description: String::new(),
        index: Index::Distance,
        body: StrategyBody::Table(x, h),
    }
}

fn pulses_of(steps: &[(f64, f64)]) -> usize {
    let mut n = 0;
    let mut on = false;
    for &(_, h) in steps {
        if h > 0.0 && !on {
            n += 1;
        }
        on = h > 0.0;
    }
    n
}

/// The best band plan for (I*, δ): σ bisected to the time limit.
fn best_for(
    car: &SemCar,
    track: &Track,
    plan: &SpeedPlan,
    (current_a, band): (f64, f64),
    settings: &PulseSettings,
    opts: &SimOptions,
    v0: f64,
) -> Option<(PulsePlan, usize)> {
    let limit = track.time_limit_s();
    let top = plan.speed_mps.iter().copied().fold(0.0, f64::max) * 1.5 + 2.0;
    let h_of_v = throttle_for_current(car, current_a, top);
    let stops_m = opts.lap_stop.map_or_else(Vec::new, |l| {
        l.positions(track.meta.lap_length_m, track.meta.laps)
    });
    let run = |scale: f64| -> Option<(Strategy, Summary, usize)> {
        let steps = band_throttle(
            car,
            track,
            plan,
            &h_of_v,
            (band, scale),
            &BandRun {
                step_m: settings.step_m,
                v0,
                stops_m: &stops_m,
            },
        )?;
        let s = table_strategy(&steps, track.run_distance_m(), "planner-pulse");
        let (sum, _) = simulate_plan(car, track, &s.plan(), &s.name, opts);
        Some((s, sum, pulses_of(&steps)))
    };
    let mut evals = 0;
    let (mut lo, mut hi) = (0.8, 1.3);
    let mut best: Option<(Strategy, Summary, usize, f64)> = None;
    for _ in 0..settings.scale_iterations {
        let mid = 0.5 * (lo + hi);
        evals += 1;
        match run(mid) {
            Some((s, sum, p)) if sum.feasible => {
                if best.as_ref().is_none_or(|b| sum.energy_j < b.1.energy_j) {
                    best = Some((s, sum, p, mid));
                }
                hi = mid;
            }
            Some((_, sum, _)) if limit.is_some_and(|t| sum.time_s <= t) => {
                // in time but infeasible otherwise (current): a slower plan will not help
                hi = mid;
            }
            _ => lo = mid,
        }
    }
    best.map(|(strategy, resim, pulses, speed_scale)| {
        (
            PulsePlan {
                strategy,
                resim,
                current_a,
                band_mps: band,
                speed_scale,
                pulses,
                evaluations: 0,
            },
            evals,
        )
    })
}

/// The pulse-and-glide plan of least re-simulated energy that follows `plan` (see the
/// module docs).
pub fn pulse_plan(
    car: &SemCar,
    track: &Track,
    plan: &SpeedPlan,
    settings: &PulseSettings,
    opts: &SimOptions,
) -> Result<PulsePlan> {
    let v0 = plan.speed_mps.first().copied().unwrap_or(0.0);
    let combos: Vec<(f64, f64)> = settings
        .currents_a
        .iter()
        .flat_map(|&i| settings.bands_mps.iter().map(move |&d| (i, d)))
        .collect();
    let results: Vec<Option<(PulsePlan, usize)>> = combos
        .par_iter()
        .map(|&c| best_for(car, track, plan, c, settings, opts, v0))
        .collect();
    let evaluations: usize = results.iter().flatten().map(|r| r.1).sum();
    let mut best = results
        .into_iter()
        .flatten()
        .map(|r| r.0)
        .min_by(|a, b| a.resim.energy_j.total_cmp(&b.resim.energy_j))
        .ok_or_else(|| {
            Error::Optimizer(
                "planner: no pulse-and-glide plan of the band search is feasible".into(),
            )
        })?;
    best.evaluations = evaluations;
    best.strategy.description = format!(
        "pulse-and-glide around the convex planner's speed (pulses at {:.1} A per motor, band ±{:.2} m/s, speed ×{:.4}): {:.1} J",
        best.current_a, best.band_mps, best.speed_scale, best.resim.energy_j
    );
    Ok(best)
}
