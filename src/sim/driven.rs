//! Driven (forward) simulation of an EV drivetrain: a [`Driver`] follows a timetable within a
//! [`Policy`], and the drivetrain delivers what its limits allow (docs/model.md §13.5).
//!
//! Each step of length Δt (shortened to land on the end of a dwell or on the moment of rest):
//!
//! 1. The driver asks for an acceleration a_d (and whether traction is allowed).
//! 2. The battery-current window of the step: I ≤ min(I_policy, I_pack), I ≥ −I_pack,charge,
//!    and, with a slew limit S, the drawn (discharge) current may rise by at most S·Δt from
//!    the last step: I ≤ max(I_prev, 0) + S·Δt. A falling current is never limited, and
//!    neither is regeneration (the brake pedal is not a current command).
//! 3. **Kinematics first.** The acceleration is the closest to a_d that the drivetrain can
//!    deliver at the step's mean speed v̄ = v + a·Δt/2: a = min(a_d, (F_max(v̄) − R(v̄))/m_eff),
//!    solved by fixed-point iteration (three passes; the speed dependence of F_max is weak).
//!    Braking is always deliverable (friction brakes).
//! 4. v ← v + a·Δt, s ← s + v̄·Δt, and the wheel force F = m_eff·a + R(v̄) goes to the
//!    drivetrain's one power function ([`Drivetrain::drive`]) at v̄: the split into
//!    regeneration and friction brake, every loss, the battery power and current.
//! 5. The pack advances at that constant current (exactly, `TractionPack::step`); the energy
//!    ledger books every flow as rate × Δt, with the chemical energy Ns·OCV·I·Δt and the
//!    battery's internal loss as chemical − terminal.
//!
//! Because F·Δs = m_eff·a·v̄·Δt + R·Δs = ΔE_kinetic + R·Δs exactly, the ledger closes to
//! rounding on a flat road: E_chemical = ΔE_kinetic + ΔE_potential + Σ losses. The forces
//! are evaluated at the mean speed of each step (midpoint rule), so the physics is second
//! order in Δt; the tests check step-size independence and an analytic cruise.

use serde::Serialize;

use crate::degradation::life::TripSummary;
use crate::degradation::{
    cycle_models, project_life, DailyDuty, LifeProjection, TripAgeing, TripAgeingMeter,
};
use crate::driver::{
    CycleFollower, Driver, Observation, Policy, Reference, Tracking, TrackingMeter,
};
use crate::error::{Error, Result};
use crate::track::Track;
use crate::vehicle::body::{RoadLoad, GRAVITY_MPS2};
use crate::vehicle::drivetrain::{CurrentWindow, Drivetrain};
use crate::vehicle::Vehicle;

use super::ledger::{Flow, Ledger};
use super::{km_per_kwh, EndReason, Summary};

/// Default step of driven runs [s]: halving it changes the WLTC class 3 low energy of the bus
/// by well under 0.1 % (tests/driven.rs). A binary fraction, so that the time of a run adds
/// up exactly and steps land on the cycle's whole seconds.
pub const DEFAULT_DRIVEN_STEP_S: f64 = 0.25;

/// Shortest step [s].
const MIN_STEP_S: f64 = 1e-6;

/// Settings of a driven run.
#[derive(Debug, Clone, PartialEq)]
pub struct DrivenOptions {
    /// Step [s] (default [`DEFAULT_DRIVEN_STEP_S`]).
    pub step_s: f64,
    /// Keep every step in the trace.
    pub record_trace: bool,
    /// How long after the end of the timetable the run may go on before it is stopped [s]
    /// (default 600).
    pub max_overtime_s: f64,
}

impl Default for DrivenOptions {
    fn default() -> Self {
        DrivenOptions {
            step_s: DEFAULT_DRIVEN_STEP_S,
            record_trace: false,
            max_overtime_s: 600.0,
        }
    }
}

/// One step of a driven run (values at its end; forces and powers over it).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct DrivenRow {
    pub time_s: f64,
    pub distance_m: f64,
    pub speed_mps: f64,
    pub reference_speed_mps: f64,
    pub reference_distance_m: f64,
    pub accel_mps2: f64,
    pub wheel_force_n: f64,
    pub motor_force_n: f64,
    pub brake_force_n: f64,
    pub motor_torque_nm: f64,
    pub motor_speed_rad_s: f64,
    pub battery_current_a: f64,
    pub battery_voltage_v: f64,
    pub battery_power_w: f64,
    pub soc: f64,
    pub cell_temperature_c: f64,
    /// Cumulative energies [J].
    #[serde(skip)]
    pub energy: Ledger,
}

/// The steps of a driven run and their CSV form.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DrivenTrace {
    pub rows: Vec<DrivenRow>,
}

impl DrivenTrace {
    /// CSV text: one header row with units, one row per step.
    pub fn to_csv(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::with_capacity(self.rows.len() * 300 + 500);
        out.push_str(
            "time_s,distance_m,speed_mps,reference_speed_mps,reference_distance_m,accel_mps2,\
wheel_force_n,motor_force_n,brake_force_n,motor_torque_nm,motor_speed_rad_s,battery_current_a,\
battery_voltage_v,battery_power_w,soc,cell_temperature_c,battery_energy_j,battery_chemical_energy_j",
        );
        Ledger::write_loss_header(&mut out);
        out.push('\n');
        for r in &self.rows {
            let _ = write!(
                out,
                "{:.3},{:.3},{:.5},{:.5},{:.3},{:.5},{:.2},{:.2},{:.2},{:.3},{:.3},{:.4},{:.3},{:.2},{:.6},{:.4},{:.1},{:.1}",
                r.time_s,
                r.distance_m,
                r.speed_mps,
                r.reference_speed_mps,
                r.reference_distance_m,
                r.accel_mps2,
                r.wheel_force_n,
                r.motor_force_n,
                r.brake_force_n,
                r.motor_torque_nm,
                r.motor_speed_rad_s,
                r.battery_current_a,
                r.battery_voltage_v,
                r.battery_power_w,
                r.soc,
                r.cell_temperature_c,
                r.energy.get(Flow::BatteryTerminal),
                r.energy.get(Flow::BatteryChemical),
            );
            r.energy.write_losses_row(&mut out, 1);
        }
        out
    }
}

/// Everything a driven run reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DrivenRun {
    /// Energy, ledger and constraints (the same summary as forward and backward runs).
    pub summary: Summary,
    /// Lateness and tracking error against the timetable.
    pub tracking: Tracking,
    /// Capacity fade of the trip.
    pub ageing: TripAgeing,
    /// Policy name.
    pub policy: String,
    /// SoC used, SoC_start − SoC_end [-].
    pub delta_soc: f64,
    /// Battery terminal energy per km [kWh/km].
    pub kwh_per_km: f64,
    /// RMS of the gap between tractive power F·v and battery power over the run [W] (J3).
    pub power_gap_rms_w: f64,
    /// RMS motor torque over the run [N·m] (checked against the continuous rating).
    pub rms_motor_torque_nm: f64,
    /// Largest rise rate of the drawn (discharge) current seen [A/s].
    pub max_current_rise_a_per_s: f64,
    /// SoC at the start [-].
    pub start_soc: f64,
    /// Capacity of one cell [A·h].
    pub cell_capacity_ah: f64,
    /// Every step, when asked for.
    #[serde(skip)]
    pub trace: DrivenTrace,
}

impl DrivenRun {
    /// The service life if every day repeats `duty` with this trip (one projection per cycle
    /// model, each with the calendar model).
    pub fn service_life(&self, duty: &DailyDuty) -> Result<Vec<LifeProjection>> {
        let summary = TripSummary {
            start_soc: self.start_soc,
            delta_soc: self.delta_soc,
            duration_s: self.summary.time_s,
            cell_capacity_ah: self.cell_capacity_ah,
        };
        project_life(&self.ageing, &summary, duty, &cycle_models())
    }
}

/// Runs `vehicle` along `reference` with the cycle follower under `policy`, on `road` (flat
/// when `None`). The SEM car is driven by a throttle strategy and is refused here.
pub fn simulate_driven(
    vehicle: &Vehicle,
    reference: &Reference,
    policy: &Policy,
    road: Option<&Track>,
    opts: &DrivenOptions,
) -> Result<DrivenRun> {
    match vehicle {
        Vehicle::SimpleEv(ev) => run_driven(ev, reference, policy, road, opts),
        Vehicle::PmsmEv(bus) => run_driven(bus.as_ref(), reference, policy, road, opts),
        Vehicle::SemCar(c) => Err(Error::Simulation(format!(
            "vehicle `{}` is the SEM car, driven by a throttle strategy (--strategy), not by a policy",
            c.params.name
        ))),
    }
}

/// Grade (sin θ, cos θ) and elevation of the road at `s`.
fn grade_at(road: Option<&Track>, s: f64) -> (f64, f64, f64) {
    match road {
        Some(r) => {
            let p = r.at(s);
            (p.sin_grade, p.cos_grade, p.elevation_m)
        }
        None => (0.0, 1.0, 0.0),
    }
}

/// Road load over a step from `s` covering `ds`, with the hill climb taken from energy:
/// F_grade = m·g·(h(s + ds) − h(s))/ds (m·g·sin θ at rest), so that the grade work of the
/// step is exactly m·g·Δh and the ledger closes on a graded road too.
#[inline]
fn step_road_load<D: Drivetrain + ?Sized>(
    d: &D,
    road: Option<&Track>,
    s: f64,
    ds: f64,
    v_mean: f64,
    (sin, cos, h0): (f64, f64, f64),
) -> RoadLoad {
    let mut load = d.road_load(v_mean, sin, cos);
    if let Some(r) = road {
        if ds > 1e-9 {
            load.grade_n = d.mass_kg() * GRAVITY_MPS2 * (r.elevation_m(s + ds) - h0) / ds;
        }
    }
    load
}

/// Running totals of a driven run besides the ledger.
#[derive(Debug, Default)]
struct Totals {
    max_ib: f64,
    min_cell_v: f64,
    max_cell_v: f64,
    gap_sq: f64,
    torque_sq: f64,
    max_rise: f64,
    undeliverable: usize,
    over_limit: usize,
    steps: usize,
}

/// The driven run of any [`Drivetrain`] (see the module docs).
pub fn run_driven<D: Drivetrain + ?Sized>(
    d: &D,
    reference: &Reference,
    policy: &Policy,
    road: Option<&Track>,
    opts: &DrivenOptions,
) -> Result<DrivenRun> {
    if !(opts.step_s > 0.0 && opts.step_s <= 1.0) {
        return Err(Error::Simulation(format!(
            "step {} s: expected a step in (0, 1] s",
            opts.step_s
        )));
    }
    if reference.stops.len() < 2 {
        return Err(Error::Simulation(format!(
            "timetable `{}` has no trip: it needs a start and an end stop",
            reference.name
        )));
    }
    let m = d.mass_kg();
    let m_eff = d.inertial_mass_kg();
    let pack_limits = d.pack_limits();
    let limit_a = policy
        .battery_current_limit_a
        .unwrap_or(f64::INFINITY)
        .min(pack_limits.max_a);
    let mut driver = CycleFollower::new(reference, policy, opts.step_s);
    let mut meter = TrackingMeter::new(reference);
    let mut ageing = TripAgeingMeter::new(d.cell_capacity_ah());
    let mut pack = d.initial_pack();
    let soc0 = pack.soc;
    let (mut t, mut s, mut v, mut ib_prev) = (0.0, 0.0, 0.0, 0.0);
    let mut ledger = Ledger::default();
    let mut trace = DrivenTrace::default();
    let mut tot = Totals {
        min_cell_v: f64::INFINITY,
        max_cell_v: f64::NEG_INFINITY,
        ..Totals::default()
    };
    let h0 = grade_at(road, 0.0).2;
    let t_max = reference.duration_s() + opts.max_overtime_s;
    let mut ref_hint = 0;
    let mut end_reason = EndReason::MaxTime;
    while t < t_max {
        let obs = Observation {
            time_s: t,
            distance_m: s,
            speed_mps: v,
        };
        let cmd = driver.command(&obs);
        if cmd.finished {
            end_reason = EndReason::Finished;
            break;
        }
        let mut dt = opts.step_s.min(t_max - t);
        if cmd.hold {
            dt = dt.min(cmd.hold_until_s - t).max(MIN_STEP_S);
        }
        let window = current_window(policy, pack_limits, limit_a, ib_prev, dt);
        let grade = grade_at(road, s);
        let th = d.thevenin(&pack);
        // kinematics first: the acceleration the drivetrain can deliver
        let mut a = if cmd.hold || (v <= 0.0 && cmd.accel_mps2 <= 0.0) {
            0.0
        } else {
            cmd.accel_mps2
        };
        let traction_allowed = cmd.traction && !cmd.hold;
        let mut last = None;
        for _ in 0..3 {
            let vm = (v + 0.5 * a * dt).max(0.5 * v);
            let road_n = step_road_load(d, road, s, vm * dt, vm, grade).total_n();
            let c = d.capability(vm, &th, window);
            let f_max = if traction_allowed {
                c.traction_max_n
            } else {
                0.0
            };
            last = Some(c);
            if m_eff * a + road_n > f_max {
                a = (f_max - road_n) / m_eff;
            } else {
                break;
            }
        }
        if v <= 0.0 && a < 0.0 {
            a = 0.0; // held at rest by the brakes
        }
        let full_step = dt;
        if v + a * dt < 0.0 {
            dt = (-v / a).max(MIN_STEP_S); // comes to rest inside the step
        }
        let v1 = v + a * dt;
        let v1 = if v1 < 1e-9 { 0.0 } else { v1 }; // at rest: exactly zero
        let vm = 0.5 * (v + v1);
        let ds = vm * dt;
        let road_load = step_road_load(d, road, s, ds, vm, grade);
        let f_wheel = m_eff * a + road_load.total_n();
        // the capability of the last pass holds at this speed, up to the fixed point's
        // residual (it decides only the regenerative share of braking, which the first pass
        // settles); a step shortened to the moment of rest has another mean speed
        let cap = match last {
            Some(c) if dt == full_step => c,
            _ => d.capability(vm, &th, window),
        };
        let out = d.drive(f_wheel, vm, &th, &cap);
        let ib = out.battery_current_a;
        // the ledger: every flow once
        let mut rates = out.rates;
        rates.set(Flow::BatteryChemical, th.ocv_v * ib);
        rates.set(Flow::BatteryInternal, th.ocv_v * ib - out.battery_power_w);
        rates.set(Flow::Rolling, road_load.rolling_n * vm);
        rates.set(Flow::Aero, road_load.aero_n * vm);
        rates.set(Flow::GradeWork, road_load.grade_n * vm);
        for i in 0..ledger.0.len() {
            ledger.0[i] += rates.0[i] * dt;
        }
        // constraints and run totals
        let cell_v = (th.source_v - th.resistance_ohm * ib) / d.series_cells();
        tot.min_cell_v = tot.min_cell_v.min(cell_v);
        tot.max_cell_v = tot.max_cell_v.max(cell_v);
        tot.max_ib = tot.max_ib.max(ib);
        tot.undeliverable += usize::from(out.undeliverable);
        tot.over_limit += usize::from(ib > limit_a * (1.0 + 1e-6) + 1e-6);
        let gap = f_wheel * vm - out.battery_power_w;
        tot.gap_sq += gap * gap * dt;
        tot.torque_sq += out.motor_torque_nm * out.motor_torque_nm * dt;
        tot.max_rise = tot.max_rise.max((ib - ib_prev.max(0.0)) / dt);
        tot.steps += 1;
        let pack1 = d.step_pack(&pack, ib, dt);
        ageing.step(
            dt,
            d.cell_current_a(ib),
            0.5 * (pack.soc + pack1.soc),
            0.5 * (pack.temperature_c + pack1.temperature_c),
        );
        let after = Observation {
            time_s: t + dt,
            distance_m: s + ds,
            speed_mps: v1,
        };
        meter.step(&obs, &after, a);
        if opts.record_trace {
            let r = reference.at(t + dt, &mut ref_hint);
            trace.rows.push(DrivenRow {
                time_s: t + dt,
                distance_m: s + ds,
                speed_mps: v1,
                reference_speed_mps: r.speed_mps,
                reference_distance_m: r.distance_m,
                accel_mps2: a,
                wheel_force_n: f_wheel,
                motor_force_n: out.motor_force_n,
                brake_force_n: out.brake_force_n,
                motor_torque_nm: out.motor_torque_nm,
                motor_speed_rad_s: out.motor_speed_rad_s,
                battery_current_a: ib,
                battery_voltage_v: th.source_v - th.resistance_ohm * ib,
                battery_power_w: out.battery_power_w,
                soc: pack1.soc,
                cell_temperature_c: pack1.temperature_c,
                energy: ledger,
            });
        }
        pack = pack1;
        ib_prev = ib;
        t += dt;
        s += ds;
        v = v1;
    }
    let tracking = meter.report(t, s);
    let ageing = ageing.report();
    let h1 = grade_at(road, s).2;
    let dpe = m * GRAVITY_MPS2 * (h1 - h0);
    let dke = 0.5 * m_eff * v * v;
    let violations = violations(d, policy, &tracking, &tot, limit_a, end_reason, t);
    let energy = ledger.get(Flow::BatteryTerminal);
    let chem = ledger.get(Flow::BatteryChemical);
    let summary = Summary {
        vehicle: d.name().into(),
        track: reference.name.clone(),
        strategy: policy.name.clone(),
        energy_j: energy,
        battery_chemical_energy_j: chem,
        distance_m: s,
        time_s: t,
        km_per_kwh: km_per_kwh(s, energy),
        max_battery_current_a: tot.max_ib,
        current_limit_a: limit_a,
        current_window_s: None,
        peak_battery_current_a: tot.max_ib,
        max_rms_battery_current_a: None,
        continuous_current_limit_a: None,
        min_cell_voltage_v: tot.min_cell_v.is_finite().then_some(tot.min_cell_v),
        final_soc: pack.soc,
        feasible: violations.is_empty(),
        violations,
        end_reason,
        time_limit_s: Some(reference.duration_s()),
        distance_at_time_limit_m: reference.total_distance_m() - tracking.distance_deficit_end_m,
        run_distance_m: reference.total_distance_m(),
        finish_speed_mps: v,
        losses_j: ledger.losses(),
        delta_kinetic_j: dke,
        delta_potential_j: dpe,
        balance_error_j: chem - (dke + dpe + ledger.total_loss_j()),
        steps: tot.steps,
        effects_modelled: Vec::new(),
        effects_left_out: Vec::new(),
    };
    let time = t.max(1e-9);
    Ok(DrivenRun {
        kwh_per_km: if s > 0.0 {
            energy / 3.6e6 / (s / 1000.0)
        } else {
            f64::NAN
        },
        delta_soc: soc0 - pack.soc,
        power_gap_rms_w: (tot.gap_sq / time).sqrt(),
        rms_motor_torque_nm: (tot.torque_sq / time).sqrt(),
        max_current_rise_a_per_s: tot.max_rise,
        start_soc: soc0,
        cell_capacity_ah: d.cell_capacity_ah(),
        policy: policy.name.clone(),
        summary,
        tracking,
        ageing,
        trace,
    })
}

/// The battery-current window of a step (module docs, item 2).
#[inline]
fn current_window(
    policy: &Policy,
    pack: CurrentWindow,
    limit_a: f64,
    ib_prev: f64,
    dt: f64,
) -> CurrentWindow {
    let mut hi = limit_a;
    if let Some(slew) = policy.current_slew_a_per_s {
        hi = hi.min(ib_prev.max(0.0) + slew * dt);
    }
    CurrentWindow {
        min_a: pack.min_a,
        max_a: hi,
    }
}

/// The constraint violations of a run, each with its size.
fn violations<D: Drivetrain + ?Sized>(
    d: &D,
    policy: &Policy,
    tracking: &Tracking,
    tot: &Totals,
    limit_a: f64,
    end_reason: EndReason,
    t: f64,
) -> Vec<String> {
    let mut v = Vec::new();
    if end_reason != EndReason::Finished || !tracking.finished {
        v.push(format!(
            "did not reach the last stop: stopped at t = {t:.1} s, {:.1} m short",
            tracking.distance_deficit_end_m.max(0.0)
        ));
    }
    if tracking.missed_stops > 0 {
        v.push(format!(
            "passed {} stops without stopping",
            tracking.missed_stops
        ));
    }
    if tot.over_limit > 0 {
        v.push(format!(
            "battery current {:.1} A above the {limit_a:.1} A limit in {} steps (policy `{}`)",
            tot.max_ib, tot.over_limit, policy.name
        ));
    }
    if tot.undeliverable > 0 {
        v.push(format!(
            "the pack cannot deliver the power asked in {} steps",
            tot.undeliverable
        ));
    }
    if let Some((lo, hi)) = d.cell_voltage_limits_v() {
        if tot.min_cell_v < lo {
            v.push(format!(
                "cell voltage {:.3} V below the {lo:.2} V cut-off",
                tot.min_cell_v
            ));
        }
        if tot.max_cell_v > hi {
            v.push(format!(
                "cell voltage {:.3} V above the {hi:.2} V charge limit",
                tot.max_cell_v
            ));
        }
    }
    if let Some(rated) = d.rated_torque_nm() {
        let rms = (tot.torque_sq / t.max(1e-9)).sqrt();
        if rms > rated {
            v.push(format!(
                "RMS motor torque {rms:.0} N·m above the {rated:.0} N·m continuous rating"
            ));
        }
    }
    v
}
