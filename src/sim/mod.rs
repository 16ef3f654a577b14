//! Simulation: forward (throttle → motion) and backward (speed trace → battery power).
//!
//! Both produce a [`Trace`] (every signal at every step, optional) and a [`Summary`]
//! (energy, km/kWh, constraints and the loss breakdown). The forward integrator is Heun's
//! method (explicit trapezoid, second order) with a fixed step, shortened so that events —
//! throttle breakpoints, freewheel engagement and release, the car stopping, a distance
//! trigger, the time limit and the finish line — fall on step boundaries (docs/model.md §10).

pub mod backward;
mod backward_effects;
pub mod closed_loop;
pub mod driven;
pub mod effects;
pub mod forward;
pub mod ledger;
pub mod policy_problem;
pub mod rating;
pub mod trace;

use std::collections::BTreeMap;

use serde::Serialize;

use crate::error::{check_range, Error, Result};

pub use backward::{simulate_backward, SpeedTrace};
pub use closed_loop::{simulate_closed_loop, Observation, ThrottleSource};
pub use driven::{simulate_driven, DrivenOptions, DrivenRun};
pub use forward::simulate;
pub use ledger::{Flow, Ledger};
pub use trace::{Trace, TraceRow};

/// Default integration step [s]. Chosen for accuracy: halving it changes the reference lap
/// energy by well under 0.1 % (tests/sim_physics.rs).
pub const DEFAULT_STEP_S: f64 = 0.2;

/// Simulation settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    /// Integration step [s] (default [`DEFAULT_STEP_S`]).
    pub step_s: f64,
    /// Keep every step in the trace.
    pub record_trace: bool,
    /// Stop at the track's time limit instead of running on to the line.
    pub stop_at_time_limit: bool,
    /// Hard stop [s] when the run neither finishes nor stalls (default: 3 × the time limit,
    /// or 3600 s).
    pub max_time_s: Option<f64>,
    /// Battery current limit [A] checked as a constraint (default: the pack's pulse
    /// rating). For a rated pack it applies to the mean over the rating's pulse duration.
    pub current_limit_a: Option<f64>,
    /// Initial speed [m/s] when the track has no standing start.
    pub initial_speed_mps: f64,
    /// A stop once per lap (the urban-concept rule), if any.
    pub lap_stop: Option<LapStop>,
    /// Ambient temperature [°C] that the vehicle file's temperature-dependent effects (a
    /// heater, a climate machine, an ambient road load) are modelled at in a backward run;
    /// None: those effects are left out, and so named ([`effects::SimEffects`]).
    pub ambient_c: Option<f64>,
}

/// The urban-concept stop: once in every lap the car brakes to rest at `position_m` from
/// the lap start, waits `dwell_s`, and starts again from rest (docs/model.md §10).
///
/// The braking is at a constant deceleration a_b, placed at the stop: the kinetic energy
/// left at the stop (car, wheels and engaged rotors) is booked as brake loss, and the
/// braking costs the time it takes beyond passing at the arrival speed v, v/(2·a_b) (braking
/// over v²/(2·a_b) takes v/a_b, passing it v/(2·a_b)). The battery rests during the dwell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LapStop {
    /// Position of the stop within the lap [m] (0: at the start/finish line).
    pub position_m: f64,
    /// Standstill time [s].
    pub dwell_s: f64,
    /// Braking deceleration a_b [m/s²].
    pub decel_mps2: f64,
}

impl Default for LapStop {
    /// A stop on the line, no dwell, braking at 1.5 m/s² (a moderate service braking).
    fn default() -> Self {
        LapStop {
            position_m: 0.0,
            dwell_s: 0.0,
            decel_mps2: 1.5,
        }
    }
}

impl LapStop {
    /// The stops of a run of `laps` laps of `lap_m`, in order: one per lap, none at the
    /// start of the run or at its finish (the finish has its own stop).
    pub fn positions(&self, lap_m: f64, laps: u32) -> Vec<f64> {
        let run = lap_m * laps as f64;
        (0..=laps)
            .map(|j| j as f64 * lap_m + self.position_m)
            .filter(|&s| s > 1e-6 && s < run - 1e-6)
            .collect()
    }

    /// Time the stop costs on arrival at `speed_mps` [s]: the dwell and v/(2·a_b).
    pub fn time_cost_s(&self, speed_mps: f64) -> f64 {
        self.dwell_s + speed_mps.max(0.0) / (2.0 * self.decel_mps2)
    }
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            step_s: DEFAULT_STEP_S,
            record_trace: false,
            stop_at_time_limit: false,
            max_time_s: None,
            current_limit_a: None,
            initial_speed_mps: 0.0,
            lap_stop: None,
            ambient_c: None,
        }
    }
}

/// Coldest and hottest ambient temperature of a simulation [°C] (docs/guide.md, "Limits").
pub const MIN_AMBIENT_C: f64 = -50.0;
pub const MAX_AMBIENT_C: f64 = 60.0;

/// Shortest integration step [s] (docs/guide.md, "Limits").
pub const MIN_STEP_S: f64 = 1e-4;
/// Longest integration step [s].
pub const MAX_STEP_S: f64 = 1.0;
/// Most integration steps of one forward run (docs/guide.md, "Limits").
pub const MAX_STEPS: usize = 10_000_000;
/// Most rows of one recorded trace, about 150 MB in memory (docs/guide.md, "Limits").
pub const MAX_TRACE_ROWS: usize = 500_000;
/// Highest battery current limit [A] a run may set.
pub const MAX_CURRENT_LIMIT_A: f64 = 10_000.0;
/// Longest hard time cap [s] (30 days).
pub const MAX_TIME_S: f64 = 30.0 * 86_400.0;

/// A forward run ends (with a violation) after this many times its nominal step count
/// (hard time cap ÷ `step_s`), however much the events shorten the steps.
pub const STEP_CAP_FACTOR: usize = 20;

/// The most steps a forward run may take: [`STEP_CAP_FACTOR`] × the nominal count, at least
/// 10 000, at most [`MAX_STEPS`].
pub fn step_cap(t_max_s: f64, step_s: f64) -> usize {
    let nominal = (t_max_s / step_s).ceil();
    if nominal.is_finite() && nominal >= 0.0 {
        ((nominal as usize).saturating_mul(STEP_CAP_FACTOR)).clamp(10_000, MAX_STEPS)
    } else {
        MAX_STEPS
    }
}

impl SimOptions {
    /// Checks every setting's range, naming the option: the one place where simulation
    /// options are validated (both runs call it on entry).
    pub fn validate(&self) -> Result<()> {
        let c = "simulation options";
        check_range(c, "step_s", self.step_s, MIN_STEP_S, MAX_STEP_S)?;
        if let Some(t) = self.max_time_s {
            check_range(c, "max_time_s", t, self.step_s, MAX_TIME_S)?;
        }
        if let Some(i) = self.current_limit_a {
            if !(i.is_finite() && i > 0.0 && i <= MAX_CURRENT_LIMIT_A) {
                return Err(Error::param(
                    c,
                    "current_limit_a",
                    i,
                    format!("expected a battery current limit in (0, {MAX_CURRENT_LIMIT_A}] A"),
                ));
            }
        }
        if let Some(t) = self.ambient_c {
            check_range(c, "ambient_c", t, MIN_AMBIENT_C, MAX_AMBIENT_C)?;
        }
        check_range(c, "initial_speed_mps", self.initial_speed_mps, 0.0, 150.0)
    }

    /// The hard stop of a forward run [s]: `max_time_s`, else 3 × the time limit, else 3600 s.
    pub fn max_time_for(&self, time_limit_s: Option<f64>) -> f64 {
        self.max_time_s
            .unwrap_or_else(|| time_limit_s.map_or(3600.0, |t| 3.0 * t))
    }

    /// Checks that a run of `steps` steps (and, with `record_trace`, as many trace rows)
    /// stays within [`MAX_STEPS`] and [`MAX_TRACE_ROWS`]; `context` names the run.
    pub fn check_size(&self, context: &str, steps: f64) -> Result<()> {
        // NaN counts as too large
        if !(0.0..=MAX_STEPS as f64).contains(&steps) {
            return Err(Error::TooLarge {
                context: context.into(),
                what: "integration steps".into(),
                size: steps.ceil(),
                limit: MAX_STEPS,
                hint: "a longer step (--step-s) or a shorter run".into(),
            });
        }
        if self.record_trace && !(0.0..=MAX_TRACE_ROWS as f64).contains(&steps) {
            return Err(Error::TooLarge {
                context: context.into(),
                what: "trace rows".into(),
                size: steps.ceil(),
                limit: MAX_TRACE_ROWS,
                hint: "a longer step (--step-s), a shorter run, or no --out trace".into(),
            });
        }
        Ok(())
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// Run distance reached.
    Finished,
    /// Time limit reached before the line (with `stop_at_time_limit`).
    TimeLimit,
    /// Stopped before the line with no throttle to come.
    Stalled,
    /// Battery cell voltage fell below the cut-off.
    Cutoff,
    /// Hard time cap.
    MaxTime,
    /// End of the speed trace (backward mode).
    EndOfTrace,
}

/// Result summary of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub vehicle: String,
    pub track: String,
    pub strategy: String,
    /// Battery terminal energy ∫V·I dt [J].
    pub energy_j: f64,
    /// Battery chemical energy ∫OCV·I dt [J].
    pub battery_chemical_energy_j: f64,
    pub distance_m: f64,
    pub time_s: f64,
    /// Distance per energy [km/kWh]; infinite when the run used no net energy, written as
    /// `null` in JSON (undefined, not a number).
    #[serde(serialize_with = "crate::io::finite::null_if_not_finite")]
    pub km_per_kwh: f64,
    /// The judged battery current [A]: for a rated pack (the SEM car) the largest mean over
    /// any window of `current_window_s` (the pulse rating's duration, [`rating`]); without a
    /// window (backward mode), the largest instantaneous current.
    pub max_battery_current_a: f64,
    /// Limit on `max_battery_current_a` [A]; infinite when none is set, written as `null`
    /// in JSON.
    #[serde(serialize_with = "crate::io::finite::null_if_not_finite")]
    pub current_limit_a: f64,
    /// Window of the pulse rating [s] (None: instantaneous).
    pub current_window_s: Option<f64>,
    /// Largest instantaneous battery current [A] (a rotor spun up from rest draws up to the
    /// controller's limit for milliseconds): reported, judged only through the window mean.
    pub peak_battery_current_a: f64,
    /// Largest RMS battery current over the continuous rating's window [A].
    pub max_rms_battery_current_a: Option<f64>,
    /// Continuous (RMS) current rating of the pack [A], when rated.
    pub continuous_current_limit_a: Option<f64>,
    /// Lowest cell terminal voltage [V] (None for a pack without cell data).
    pub min_cell_voltage_v: Option<f64>,
    pub final_soc: f64,
    pub feasible: bool,
    pub violations: Vec<String>,
    pub end_reason: EndReason,
    pub time_limit_s: Option<f64>,
    /// Distance covered by the time limit [m] (the whole run when it ends earlier).
    pub distance_at_time_limit_m: f64,
    /// Required run distance [m].
    pub run_distance_m: f64,
    pub finish_speed_mps: f64,
    /// Losses by name [J].
    pub losses_j: BTreeMap<String, f64>,
    pub delta_kinetic_j: f64,
    pub delta_potential_j: f64,
    /// E_chemical − (ΔKE + ΔPE + Σ losses) [J].
    pub balance_error_j: f64,
    /// Integration steps taken.
    pub steps: usize,
    /// The vehicle file's `[[effect]]`s this run models ([`effects::SimEffects`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub effects_modelled: Vec<String>,
    /// The file's effects this run leaves out, each as "name: why".
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub effects_left_out: Vec<String>,
}

impl Summary {
    /// Relative energy-balance error |balance_error| / E_chemical.
    pub fn balance_error_rel(&self) -> f64 {
        self.balance_error_j.abs() / self.battery_chemical_energy_j.abs().max(1e-9)
    }
}

/// km/kWh from distance [m] and energy [J].
#[inline]
pub fn km_per_kwh(distance_m: f64, energy_j: f64) -> f64 {
    if energy_j > 0.0 {
        (distance_m / 1000.0) / (energy_j / 3.6e6)
    } else {
        f64::INFINITY
    }
}
