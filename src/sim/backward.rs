//! Backward simulation: a measured speed trace gives the required battery power.
//!
//! Over each sample interval [t_k, t_k+1] (docs/model.md §11): v̄ = (v_k + v_k+1)/2,
//! a = Δv/Δt, Δs = v̄·Δt, and the hill climb is taken from energy, m·g·Δh over the interval
//! (not from an arctan grade), with h the elevation at the travelled distance. Then
//!
//! ```text
//! F = F_roll(v̄) + F_aero(v̄) + m·g·Δh/Δs + m_eff·a,    P_wheel = F·v̄
//! ```
//!
//! and the drivetrain maps P_wheel to battery power: the simple EV and the PMSM EV through
//! their one power function (`Drivetrain::drive`: constant efficiencies, or the PMSM loss map
//! with brake blending), the SEM car through the gear, the DC motor (I = T/k + I_0, V = R·I + k·ω), the
//! controller map and the battery. The SEM car cannot regenerate: negative wheel force is
//! braking, booked as brake loss; its rotors are taken as always following the wheels.
//! Because a·v̄·Δt = ½·Δ(v²) exactly, the kinetic-energy term closes exactly.

use std::path::Path;

use crate::effects::Interval;
use crate::error::{Error, Result};
use crate::io::csv::NumericCsv;
use crate::track::Track;
use crate::vehicle::body::GRAVITY_MPS2;
use crate::vehicle::sem_car::PackPoint;
use crate::vehicle::{Drivetrain, SemCar, Vehicle};

use super::effects::SimEffects;
use super::ledger::{Flow, Ledger};
use super::trace::{Trace, TraceRow};
use super::{km_per_kwh, EndReason, SimOptions, Summary};

/// A measured or prescribed speed trace.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedTrace {
    pub name: String,
    pub time_s: Vec<f64>,
    pub speed_mps: Vec<f64>,
    /// Elevation at each sample [m], if logged.
    pub elevation_m: Option<Vec<f64>>,
}

const CYCLE_SCHEMA: &str = "time_s and one of speed_mps, speed_kmh, speed_mph [, elevation_m]";

/// Default smoothing window of a logged elevation over distance [m] (`--elevation-smoothing-m`).
pub const DEFAULT_ELEVATION_SMOOTHING_M: f64 = 100.0;

/// Highest speed of a drive cycle [m/s] (540 km/h; docs/guide.md, "Limits").
pub const MAX_SPEED_MPS: f64 = 150.0;
/// Longest drive cycle [s] (30 days; docs/guide.md, "Limits").
pub const MAX_DURATION_S: f64 = 30.0 * 86_400.0;

impl SpeedTrace {
    /// Reads a drive-cycle CSV: `time_s` plus `speed_mps`, `speed_kmh` or `speed_mph`, and
    /// optionally `elevation_m`.
    pub fn from_csv(path: &Path) -> Result<Self> {
        let text = crate::io::read_text(path)?;
        Self::from_csv_str(path, &text)
    }

    /// Parses drive-cycle CSV text; `path` names it in errors.
    pub fn from_csv_str(path: &Path, text: &str) -> Result<Self> {
        // only the speed column that is used is parsed: the first of speed_mps, _kmh, _mph
        let header = NumericCsv::header_names(text, ',');
        let speed_column = ["speed_mps", "speed_kmh", "speed_mph"]
            .into_iter()
            .find(|c| header.iter().any(|h| h == c));
        let optional: Vec<&str> = speed_column.into_iter().chain(["elevation_m"]).collect();
        let mut csv = NumericCsv::parse(path, text, ',', &["time_s"], &optional, CYCLE_SCHEMA)?;
        csv.check_increasing("time_s")?;
        csv.check_range("time_s", -1e11, 1e11, "a time [s]")?;
        csv.check_range(
            "elevation_m",
            -500.0,
            9000.0,
            "an elevation above sea level [m]",
        )?;
        let (column, factor) = if csv.column("speed_mps").is_some() {
            ("speed_mps", 1.0)
        } else if csv.column("speed_kmh").is_some() {
            ("speed_kmh", 1.0 / 3.6)
        } else if csv.column("speed_mph").is_some() {
            ("speed_mph", 0.44704)
        } else {
            return Err(Error::MissingColumn {
                path: path.into(),
                column: "speed_mps".into(),
                expected: CYCLE_SCHEMA.into(),
            });
        };
        csv.check_range(
            column,
            0.0,
            MAX_SPEED_MPS / factor,
            &format!("a speed (at most {MAX_SPEED_MPS} m/s) in the column's unit"),
        )?;
        // the columns are moved out of the table, the speeds converted in place
        let mut speed = csv.take_column(column).unwrap_or_default();
        for x in &mut speed {
            *x *= factor;
        }
        let time_s = csv.take_column("time_s").unwrap_or_default();
        if time_s.len() < 2 {
            return Err(Error::BadValue {
                path: path.into(),
                line: csv.lines[0],
                column: "time_s".into(),
                message: "a speed trace needs at least 2 rows".into(),
            });
        }
        let duration = time_s[time_s.len() - 1] - time_s[0];
        if duration > MAX_DURATION_S {
            return Err(Error::BadValue {
                path: path.into(),
                line: csv.lines[csv.len() - 1],
                column: "time_s".into(),
                message: format!(
                    "the cycle lasts {} s, above the limit of {MAX_DURATION_S} s (30 days; \
                     docs/guide.md, \"Limits\")",
                    crate::error::short_number(duration)
                ),
            });
        }
        Ok(SpeedTrace {
            name: path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            time_s,
            speed_mps: speed,
            elevation_m: csv.take_column("elevation_m"),
        })
    }

    /// Duration [s].
    pub fn duration_s(&self) -> f64 {
        match (self.time_s.first(), self.time_s.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Cumulative distance at each sample (trapezoid) [m].
    pub fn distance_m(&self) -> Vec<f64> {
        self.distances_m().collect()
    }

    /// Distance at the last sample (the last of [`SpeedTrace::distance_m`]) [m].
    pub fn total_distance_m(&self) -> Option<f64> {
        self.distances_m().last()
    }

    /// The cumulative distance at each sample, in order (trapezoid) [m].
    fn distances_m(&self) -> impl Iterator<Item = f64> + '_ {
        let mut s = 0.0;
        (0..self.time_s.len()).map(move |i| {
            if i > 0 {
                s += 0.5
                    * (self.speed_mps[i] + self.speed_mps[i - 1])
                    * (self.time_s[i] - self.time_s[i - 1]);
            }
            s
        })
    }

    /// The road implied by the logged elevation, smoothed over `smoothing_m` of distance
    /// (None without an elevation). A road longer than [`crate::track::MAX_GRID_POINTS`]
    /// metres is an error.
    pub fn road(&self, smoothing_m: f64) -> Result<Option<Track>> {
        let Some(elev) = self.elevation_m.as_ref() else {
            return Ok(None);
        };
        let d = self.distance_m();
        // one elevation per distance: average the samples logged while standing still
        let (mut dd, mut zz): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
        let (mut acc, mut n) = (0.0, 0.0);
        for i in 0..d.len() {
            acc += elev[i];
            n += 1.0;
            let next_moves = i + 1 == d.len() || d[i + 1] > d[i] + 1e-6;
            if next_moves {
                if dd.last().is_none_or(|&last| d[i] > last + 1e-6) {
                    dd.push(d[i]);
                    zz.push(acc / n);
                }
                acc = 0.0;
                n = 0.0;
            }
        }
        if dd.len() < 2 {
            return Ok(None);
        }
        Track::from_elevation(&self.name, &dd, &zz, smoothing_m).map(Some)
    }

    /// Speed smoothed by a Gaussian kernel of `sigma_s` seconds (±3σ), for noisy logs.
    pub fn smoothed(&self, sigma_s: f64) -> SpeedTrace {
        if !self.smooths(sigma_s) {
            return self.clone();
        }
        let n = self.time_s.len();
        let mut out = self.clone();
        for i in 0..n {
            let (mut w_sum, mut v_sum) = (0.0, 0.0);
            let t = self.time_s[i];
            let mut j = i;
            while j > 0 && t - self.time_s[j - 1] <= 3.0 * sigma_s {
                j -= 1;
            }
            while j < n && self.time_s[j] - t <= 3.0 * sigma_s {
                let u = (self.time_s[j] - t) / sigma_s;
                let w = (-0.5 * u * u).exp();
                w_sum += w;
                v_sum += w * self.speed_mps[j];
                j += 1;
            }
            out.speed_mps[i] = v_sum / w_sum;
        }
        out
    }

    /// [`SpeedTrace::smoothed`], taking the trace: no copy when nothing is smoothed.
    pub fn into_smoothed(self, sigma_s: f64) -> SpeedTrace {
        if self.smooths(sigma_s) {
            self.smoothed(sigma_s)
        } else {
            self
        }
    }

    /// Whether a smoothing of `sigma_s` changes the trace at all.
    fn smooths(&self, sigma_s: f64) -> bool {
        sigma_s > 0.0 && self.time_s.len() >= 3
    }
}

/// Runs a speed trace backward. Grades come from `road` (a track, followed from its start)
/// when given, otherwise the road is flat.
pub fn simulate_backward(
    vehicle: &Vehicle,
    trace: &SpeedTrace,
    road: Option<&Track>,
    opts: &SimOptions,
) -> Result<(Summary, Trace)> {
    opts.validate()?;
    if trace.time_s.len() < 2 || trace.speed_mps.len() != trace.time_s.len() {
        return Err(Error::Simulation(format!(
            "speed trace `{}` needs at least 2 samples, one speed per time",
            trace.name
        )));
    }
    opts.check_size(
        &format!("speed trace `{}`", trace.name),
        trace.time_s.len() as f64,
    )?;
    let effects = SimEffects::of(vehicle, opts.ambient_c, road)?;
    let road = match road {
        Some(r) => Road::Track(r),
        None => Road::Flat,
    };
    let (mut summary, trace) = match vehicle {
        Vehicle::SimpleEv(ev) if !effects.folds_none() => {
            super::backward_effects::backward_simple(ev, trace, road, opts, &effects)
        }
        Vehicle::SimpleEv(ev) => backward_drivetrain(ev, trace, road, opts),
        Vehicle::PmsmEv(bus) => backward_drivetrain(bus.as_ref(), trace, road, opts),
        Vehicle::SemCar(car) => backward_sem(effects.car(car), trace, road, opts, &effects),
    };
    summary.effects_modelled = effects.modelled().iter().map(|n| n.to_string()).collect();
    summary.effects_left_out = effects
        .left_out()
        .iter()
        .map(|l| format!("{}: {}", l.name, l.reason))
        .collect();
    Ok((summary, trace))
}

/// The road of a backward run: a track followed from its start, or a flat straight road
/// (elevation and curvature 0 everywhere: nothing to look up).
#[derive(Clone, Copy)]
pub(super) enum Road<'a> {
    Track(&'a Track),
    Flat,
}

impl Road<'_> {
    /// (elevation [m], curvature [1/m]) at distance `s_m`.
    #[inline(always)]
    fn at(self, s_m: f64) -> (f64, f64) {
        match self {
            Road::Track(t) => {
                let p = t.at(s_m);
                (p.elevation_m, p.curvature_1pm)
            }
            Road::Flat => (0.0, 0.0),
        }
    }

    /// Elevation at distance `s_m` [m].
    pub(super) fn elevation_m(self, s_m: f64) -> f64 {
        self.at(s_m).0
    }

    /// The name a summary gives the road.
    fn name(self) -> String {
        match self {
            Road::Track(t) => t.meta.name.clone(),
            Road::Flat => "flat".into(),
        }
    }
}

/// The intervals of a trace on a road, for a vehicle of mass `mass_kg` (docs/model.md §11),
/// with the index of each interval's first sample.
pub(super) struct Intervals<'a> {
    time_s: &'a [f64],
    speed_mps: &'a [f64],
    road: Road<'a>,
    mass_kg: f64,
    k: usize,
    /// Distance travelled at sample k [m].
    s_m: f64,
    /// The road at sample k: where the previous interval ended (one lookup each).
    at_s: (f64, f64),
}

pub(super) fn intervals<'a>(trace: &'a SpeedTrace, road: Road<'a>, mass_kg: f64) -> Intervals<'a> {
    let n = trace.time_s.len().min(trace.speed_mps.len());
    Intervals {
        time_s: &trace.time_s[..n],
        speed_mps: &trace.speed_mps[..n],
        road,
        mass_kg,
        k: 0,
        s_m: 0.0,
        at_s: road.at(0.0),
    }
}

impl Iterator for Intervals<'_> {
    type Item = (usize, Interval);

    #[inline(always)]
    fn next(&mut self) -> Option<(usize, Interval)> {
        let k = self.k;
        let (&[t0, t1], &[v0, v1]) = (self.time_s.get(k..k + 2)?, self.speed_mps.get(k..k + 2)?)
        else {
            return None;
        };
        self.k += 1;
        let dt = t1 - t0;
        let ds = 0.5 * (v0 + v1) * dt;
        self.s_m += ds;
        let (h0, curvature_1pm) = self.at_s;
        self.at_s = self.road.at(self.s_m);
        let iv = Interval {
            curvature_1pm,
            trip_time_s: t0 + 0.5 * dt - self.time_s[0],
            ..Interval::from_speeds(dt, v0, v1, self.at_s.0 - h0, self.mass_kg)
        };
        Some((k, iv))
    }
}

/// Events that repeat over many intervals become one violation: how many, and the first.
#[derive(Default)]
pub(super) struct Occurrences {
    count: usize,
    first_t: f64,
    first_value: f64,
}

impl Occurrences {
    pub(super) fn note(&mut self, t: f64, value: f64) {
        if self.count == 0 {
            self.first_t = t;
            self.first_value = value;
        }
        self.count += 1;
    }

    pub(super) fn report(
        &self,
        violations: &mut Vec<String>,
        text: impl Fn(usize, f64, f64) -> String,
    ) {
        if self.count > 0 {
            violations.push(text(self.count, self.first_t, self.first_value));
        }
    }
}

/// What an EV backward run counted, for its violations.
pub(super) struct EvCounts {
    /// Intervals whose power the pack cannot deliver, and those beyond the drive's traction.
    pub(super) undeliverable: usize,
    pub(super) over: usize,
    /// Time of the first such interval [s].
    pub(super) first_bad_t: f64,
    pub(super) empty: Occurrences,
    pub(super) final_soc: f64,
    /// Largest battery current and its limit [A].
    pub(super) max_ib: f64,
    pub(super) limit: f64,
}

impl EvCounts {
    /// The violations, each once with its count and first time.
    pub(super) fn violations(&self) -> Vec<String> {
        let mut violations = Vec::new();
        let (first_bad, final_soc) = (self.first_bad_t, self.final_soc);
        if self.undeliverable > 0 {
            violations.push(format!(
                "the pack cannot deliver the power asked in {} intervals (first at t = {first_bad:.1} s)",
                self.undeliverable
            ));
        }
        if self.over > 0 {
            violations.push(format!(
                "the trace asks for more tractive force than the drive can give in {} intervals (first at t = {first_bad:.1} s)",
                self.over
            ));
        }
        self.empty.report(&mut violations, |n, t, _| {
            format!("battery empty: the state of charge falls below 0 at t = {t:.1} s and stays below for {n} intervals (final SoC {final_soc:.3})")
        });
        if self.max_ib > self.limit {
            violations.push(format!(
                "battery current {:.1} A above the {:.1} A limit",
                self.max_ib, self.limit
            ));
        }
        violations
    }
}

/// Run totals that, with the ledger, make a [`Summary`].
pub(super) struct Totals {
    pub(super) distance_m: f64,
    pub(super) time_s: f64,
    pub(super) max_ib: f64,
    pub(super) current_limit: f64,
    pub(super) min_cell_v: Option<f64>,
    pub(super) final_soc: f64,
    pub(super) dke: f64,
    pub(super) dpe: f64,
}

pub(super) fn finish(
    vehicle: &str,
    road: Road,
    trace_name: &str,
    ledger: Ledger,
    t: Totals,
    violations: Vec<String>,
) -> Summary {
    let energy = ledger.get(Flow::BatteryTerminal);
    let chem = ledger.get(Flow::BatteryChemical);
    Summary {
        vehicle: vehicle.into(),
        track: road.name(),
        strategy: trace_name.into(),
        energy_j: energy,
        battery_chemical_energy_j: chem,
        distance_m: t.distance_m,
        time_s: t.time_s,
        km_per_kwh: km_per_kwh(t.distance_m, energy),
        max_battery_current_a: t.max_ib,
        current_limit_a: t.current_limit,
        current_window_s: None,
        peak_battery_current_a: t.max_ib,
        max_rms_battery_current_a: None,
        continuous_current_limit_a: None,
        min_cell_voltage_v: t.min_cell_v,
        final_soc: t.final_soc,
        feasible: violations.is_empty(),
        violations,
        end_reason: EndReason::EndOfTrace,
        time_limit_s: None,
        distance_at_time_limit_m: t.distance_m,
        run_distance_m: t.distance_m,
        finish_speed_mps: 0.0,
        losses_j: ledger.losses(),
        delta_kinetic_j: t.dke,
        delta_potential_j: t.dpe,
        balance_error_j: chem - (t.dke + t.dpe + ledger.total_loss_j()),
        steps: 0,
        effects_modelled: Vec::new(),
        effects_left_out: Vec::new(),
    }
}

/// Backward run of any EV drivetrain (the simple EV, the PMSM EV): the interval's wheel force
/// goes through the vehicle's one power function, [`Drivetrain::drive`], with no current limit
/// on regeneration but the pack's own; braking beyond it goes to the friction brake.
fn backward_drivetrain<D: Drivetrain + ?Sized>(
    d: &D,
    trace: &SpeedTrace,
    road: Road,
    opts: &SimOptions,
) -> (Summary, Trace) {
    // one loop with the trace rows and one without (the choice made once, not per interval)
    if opts.record_trace {
        backward_drivetrain_recording::<D, true>(d, trace, road, opts)
    } else {
        backward_drivetrain_recording::<D, false>(d, trace, road, opts)
    }
}

/// [`backward_drivetrain`], recording the trace rows when `RECORD` (= `opts.record_trace`).
fn backward_drivetrain_recording<D: Drivetrain + ?Sized, const RECORD: bool>(
    d: &D,
    trace: &SpeedTrace,
    road: Road,
    opts: &SimOptions,
) -> (Summary, Trace) {
    let m = d.mass_kg();
    let m_eff = d.inertial_mass_kg();
    let mut l = Ledger::default();
    let mut out = Trace::default();
    let (mut s, mut dpe) = (0.0, 0.0);
    let mut pack = d.initial_pack();
    let mut max_ib: f64 = 0.0;
    let mut min_cell_v = f64::INFINITY;
    let (mut undeliverable, mut over, mut first_bad) = (0usize, 0usize, f64::NAN);
    let mut empty = Occurrences::default();
    for (k, iv) in intervals(trace, road, m) {
        let road_load = d.road_load(iv.speed_mps, 0.0, iv.cos_grade());
        let grade_work = m * GRAVITY_MPS2 * iv.dh_m;
        let grade_n = if iv.ds_m > 0.0 {
            grade_work / iv.ds_m
        } else {
            0.0
        };
        let f_wheel = road_load.rolling_n + road_load.aero_n + grade_n + m_eff * iv.accel_mps2;
        let th = d.thevenin(&pack);
        let cap = d.capability(iv.speed_mps, &th, d.pack_limits());
        let o = d.drive(f_wheel, iv.speed_mps, &th, &cap);
        if (o.undeliverable || o.over_capability) && first_bad.is_nan() {
            first_bad = trace.time_s[k];
        }
        undeliverable += usize::from(o.undeliverable);
        over += usize::from(o.over_capability);
        let ib = o.battery_current_a;
        let dt = iv.dt_s;
        let mut rates = o.rates;
        rates.set(Flow::BatteryChemical, th.ocv_v * ib);
        rates.set(Flow::BatteryInternal, th.ocv_v * ib - o.battery_power_w);
        for i in 0..l.0.len() {
            l.0[i] += rates.0[i] * dt;
        }
        l.add(Flow::Rolling, road_load.rolling_n * iv.ds_m);
        l.add(Flow::Aero, road_load.aero_n * iv.ds_m);
        l.add(Flow::GradeWork, grade_work);
        max_ib = max_ib.max(ib);
        let vb = th.source_v - th.resistance_ohm * ib;
        min_cell_v = min_cell_v.min(vb / d.series_cells());
        pack = d.step_pack(&pack, ib, dt);
        s += iv.ds_m;
        dpe += grade_work;
        if pack.soc < 0.0 {
            empty.note(trace.time_s[k + 1], pack.soc);
        }
        if RECORD {
            let wheel_w = o.motor_force_n * iv.speed_mps;
            let dc_w = o.battery_power_w - o.rates.get(Flow::Aux);
            out.rows.push(TraceRow {
                time_s: trace.time_s[k + 1],
                distance_m: s,
                speed_mps: trace.speed_mps[k + 1],
                accel_mps2: iv.accel_mps2,
                elevation_m: road.elevation_m(s),
                motor_speed_rad_s: o.motor_speed_rad_s,
                motor_torque_nm: o.motor_torque_nm,
                engaged: f_wheel * iv.speed_mps > 0.0,
                controller_efficiency: drivetrain_efficiency(wheel_w, dc_w),
                battery_current_a: ib,
                battery_voltage_v: vb,
                battery_power_w: o.battery_power_w,
                soc: pack.soc,
                drive_force_n: if iv.speed_mps > 0.0 { f_wheel } else { 0.0 },
                rolling_force_n: road_load.rolling_n,
                aero_force_n: road_load.aero_n,
                grade_force_n: grade_n,
                energy: l,
                ..TraceRow::default()
            });
        }
    }
    let limit = opts.current_limit_a.unwrap_or(d.pack_limits().max_a);
    let counts = EvCounts {
        undeliverable,
        over,
        first_bad_t: first_bad,
        empty,
        final_soc: pack.soc,
        max_ib,
        limit,
    };
    let mut violations = counts.violations();
    let n = trace.speed_mps.len();
    let dke = 0.5 * m_eff * (trace.speed_mps[n - 1].powi(2) - trace.speed_mps[0].powi(2));
    if let Some((lo, _)) = d.cell_voltage_limits_v() {
        if min_cell_v < lo {
            violations.push(format!(
                "battery cut-off: cell voltage {min_cell_v:.3} V below {lo:.2} V"
            ));
        }
    }
    let totals = Totals {
        distance_m: s,
        time_s: trace.duration_s(),
        max_ib,
        current_limit: limit,
        min_cell_v: d
            .cell_voltage_limits_v()
            .and(min_cell_v.is_finite().then_some(min_cell_v)),
        final_soc: pack.soc,
        dke,
        dpe,
    };
    let sum = finish(d.name(), road, &trace.name, l, totals, violations);
    (sum, out)
}

/// Wheel power over DC power while driving, DC power over wheel power while braking (the
/// drive's efficiency in the trace); 0 when no power flows.
pub(super) fn drivetrain_efficiency(wheel_w: f64, dc_w: f64) -> f64 {
    if wheel_w > 0.0 && dc_w > 0.0 {
        wheel_w / dc_w
    } else if wheel_w < 0.0 && dc_w < 0.0 {
        dc_w / wheel_w
    } else {
        0.0
    }
}

/// Backward run of the SEM car through its one power function, [`SemCar::interval_power`],
/// with the changes of the vehicle file's effects folded into every interval.
fn backward_sem(
    car: &SemCar,
    trace: &SpeedTrace,
    road: Road,
    opts: &SimOptions,
    effects: &SimEffects,
) -> (Summary, Trace) {
    let m = car.body.mass_kg();
    let m_eff = car.engaged_mass_kg();
    let b = &car.battery;
    let mut l = Ledger::default();
    let mut out = Trace::default();
    let (mut s, mut dpe, mut soc, mut v_rc) = (0.0, 0.0, b.initial_soc, 0.0);
    let mut max_ib: f64 = 0.0;
    let mut min_cell_v = f64::INFINITY;
    let mut violations: Vec<String> = Vec::new();
    let mut over_throttle = 0usize;
    let mut undeliverable = 0usize;
    let mut empty = Occurrences::default();
    let mut first_over = 0.0;
    let mut ib_prev = 0.0;
    // the kinetic energy of an effect's extra mass, Σ Δm·a·Δs (= ½·Δm·Δ(v²) for a constant Δm)
    let mut extra_dke = 0.0;
    for (k, mut iv) in intervals(trace, road, m) {
        let pack = PackPoint {
            soc,
            v_rc_v: v_rc,
            previous_current_a: ib_prev,
        };
        let adj = effects.adjust(&mut iv);
        let p = car.interval_power(&iv, &adj, &pack);
        l.add(Flow::Effects, adj.force_n * iv.ds_m);
        extra_dke += adj.mass_kg * iv.accel_mps2 * iv.ds_m;
        let dt = iv.dt_s;
        if p.over_throttle {
            if over_throttle == 0 {
                first_over = trace.time_s[k];
            }
            over_throttle += 1;
        }
        undeliverable += usize::from(p.undeliverable);
        l.add(Flow::MotorCopper, p.copper_w * dt);
        l.add(Flow::MotorNoLoad, p.no_load_w * dt);
        l.add(Flow::Drivetrain, p.gear_w * dt);
        l.add(Flow::Controller, p.controller_w * dt);
        l.add(Flow::Brake, p.brake_w * dt);
        l.add(Flow::Aux, p.aux_w * dt); // the standby draw (docs/model.md §4)
        let (p_batt, ib, vb) = (p.battery_w, p.battery_current_a, p.battery_voltage_v);
        let grade_work = p.climb_w * dt;
        let road_load = p.road;
        let th = b.thevenin(soc, v_rc, ib);
        l.add(Flow::BatteryTerminal, p_batt * dt);
        l.add(Flow::BatteryChemical, th.ocv_v * ib * dt);
        l.add(Flow::BatteryInternal, (th.ocv_v * ib - p_batt) * dt);
        l.add(Flow::Rolling, road_load.rolling_n * iv.ds_m);
        l.add(Flow::Aero, road_load.aero_n * iv.ds_m);
        l.add(Flow::Cornering, road_load.cornering_n * iv.ds_m);
        l.add(Flow::GradeWork, grade_work);
        max_ib = max_ib.max(ib);
        min_cell_v = min_cell_v.min(vb / b.series_cells);
        soc += b.soc_rate_per_s(ib) * dt;
        if soc < 0.0 {
            empty.note(trace.time_s[k + 1], soc);
        }
        v_rc += b.v_rc_rate_v_per_s(ib, v_rc) * dt;
        ib_prev = ib;
        s += iv.ds_m;
        dpe += grade_work;
        if opts.record_trace {
            out.rows.push(TraceRow {
                time_s: trace.time_s[k + 1],
                distance_m: s,
                speed_mps: trace.speed_mps[k + 1],
                accel_mps2: iv.accel_mps2,
                elevation_m: road.elevation_m(s),
                throttle: p.throttle,
                duty: p.duty,
                motor_speed_rad_s: p.motor_speed_rad_s,
                motor_current_a: p.motor_current_a,
                motor_torque_nm: p.motor_torque_nm,
                engaged: p.motor_current_a > 0.0,
                controller_efficiency: p.controller_efficiency,
                battery_current_a: ib,
                battery_voltage_v: vb,
                battery_power_w: p_batt,
                soc,
                drive_force_n: if p.motor_current_a > 0.0 {
                    p.wheel_force_n
                } else {
                    0.0
                },
                rolling_force_n: road_load.rolling_n,
                aero_force_n: road_load.aero_n,
                grade_force_n: if iv.ds_m > 0.0 {
                    grade_work / iv.ds_m
                } else {
                    0.0
                },
                cornering_force_n: road_load.cornering_n,
                energy: l,
            });
        }
    }
    if over_throttle > 0 {
        violations.push(format!(
            "the trace needs more than full throttle in {over_throttle} intervals (first at t = {first_over:.1} s)"
        ));
    }
    if undeliverable > 0 {
        violations.push(format!(
            "the pack cannot deliver the power asked in {undeliverable} intervals"
        ));
    }
    empty.report(&mut violations, |n, t, _| {
        format!("battery empty: the state of charge falls below 0 at t = {t:.1} s and stays below for {n} intervals (final SoC {soc:.3})")
    });
    if min_cell_v < b.cutoff_cell_v {
        violations.push(format!(
            "battery cut-off: cell voltage {min_cell_v:.3} V below {:.2} V",
            b.cutoff_cell_v
        ));
    }
    let limit = opts
        .current_limit_a
        .unwrap_or_else(|| b.max_pack_current_a());
    if max_ib > limit {
        violations.push(format!(
            "battery current {max_ib:.2} A above the {limit:.1} A limit"
        ));
    }
    let nt = trace.speed_mps.len();
    let dke =
        0.5 * m_eff * (trace.speed_mps[nt - 1].powi(2) - trace.speed_mps[0].powi(2)) + extra_dke;
    let totals = Totals {
        distance_m: s,
        time_s: trace.duration_s(),
        max_ib,
        current_limit: limit,
        min_cell_v: min_cell_v.is_finite().then_some(min_cell_v),
        final_soc: soc,
        dke,
        dpe,
    };
    let sum = finish(&car.params.name, road, &trace.name, l, totals, violations);
    (sum, out)
}
