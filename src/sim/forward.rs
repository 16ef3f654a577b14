//! Forward simulation: a throttle strategy drives the SEM car around a track.
//!
//! State: distance s, speed v, SoC, RC voltage, freewheel state and (while overrunning) the
//! rotor speed. Heun's method integrates the car and the battery; the overrunning rotor is
//! integrated in closed form ([`SemCar::free_rotor`]). Each step is shortened so that events
//! fall on its end: throttle breakpoints and distance triggers, the freewheel releasing
//! (motor torque crossing zero, located by linear interpolation of the torque over the
//! step) or engaging (rotor catching the wheel, located by bisection of the closed form),
//! the car coming to rest, the battery cut-off (cell voltage crossing it, linear in the
//! step), the time limit and the finish line.

use crate::error::{Error, Result};
use crate::strategy::{Segment, Strategy, ThrottlePlan, ThrottleRunner};

use super::closed_loop::{Observation, ThrottleSource};
use crate::track::{Track, TrackPoint};
use crate::vehicle::body::{RoadLoad, GRAVITY_MPS2};
use crate::vehicle::sem_car::DriveState;
use crate::vehicle::{SemCar, Vehicle};

use super::ledger::{Flow, Ledger};
use super::rating::RatingMonitor;
use super::trace::{Trace, TraceRow};
use super::{km_per_kwh, EndReason, SimOptions, Summary, STEP_CAP_FACTOR};

/// Distance tolerance of the finish line and of distance triggers [m].
const TOL_M: f64 = 1e-3;
/// Shortest step [s].
const MIN_STEP_S: f64 = 1e-7;
/// Torque margin [N·m] above which a rotor that has caught the wheel engages (about 1 % of
/// the RE 50's friction torque): it keeps a rotor gliding at the wheel speed with zero torque
/// from switching at every step.
const ENGAGE_TORQUE_NM: f64 = 1e-4;

/// Runs a strategy on a track with a vehicle. The vehicle must have a motor model (the
/// SEM car); a simple EV can only run backward from a speed trace.
pub fn simulate(
    vehicle: &Vehicle,
    track: &Track,
    strategy: &Strategy,
    opts: &SimOptions,
) -> Result<(Summary, Trace)> {
    opts.validate()?;
    let t_max = opts.max_time_for(track.time_limit_s());
    opts.check_size(
        &format!("run on track `{}`", track.meta.name),
        t_max / opts.step_s,
    )?;
    match vehicle {
        Vehicle::SemCar(car) => Ok(simulate_plan(car, track, &strategy.plan(), &strategy.name, opts)),
        Vehicle::SimpleEv(e) => Err(Error::Simulation(format!(
            "vehicle `{}` is a simple EV (no motor or throttle model): drive it backward from a speed trace with --cycle",
            e.name
        ))),
        Vehicle::PmsmEv(e) => Err(Error::Simulation(format!(
            "vehicle `{}` is driven by a driver policy, not a throttle strategy: use --cycle (with --policy for the forward driver)",
            e.params.name
        ))),
    }
}

#[derive(Debug, Clone, Copy)]
struct State {
    t: f64,
    s: f64,
    v: f64,
    soc: f64,
    v_rc: f64,
    engaged: bool,
    rotor_rad_s: f64,
    last_ib: f64,
    /// Throttle the free rotor's last step ran under (its mid-step value): the trace's
    /// current of a free rotor is the model's own, not that of the next step's throttle.
    free_throttle: f64,
    ledger: Ledger,
}

#[derive(Debug, Clone, Copy, Default)]
struct Stage {
    a: f64,
    ds: DriveState,
    road: RoadLoad,
    tp: TrackPoint,
    rates: Ledger,
    soc_rate: f64,
    vrc_rate: f64,
}

struct Attempt {
    new: State,
    /// Motor torque [N·m], battery voltage [V] and the datasheet-curve voltage flag at the
    /// end of an engaged step.
    end_torque_nm: f64,
    end_battery_v: f64,
    end_voltage_limited: bool,
    /// Fraction of the step at which an event happens, if inside it.
    event_frac: Option<f64>,
    /// Largest instantaneous battery current of the step [A].
    max_ib: f64,
    /// ∫I_b dt [A·s] and ∫I_b² dt [A²·s] over the step.
    charge_as: f64,
    charge_sq_a2s: f64,
    release: bool,
    engage: bool,
    /// Fraction at which the free rotor catches the wheel and engages, if inside the step.
    catch_frac: Option<f64>,
}

struct Sim<'a> {
    car: &'a SemCar,
    track: &'a Track,
    m_engaged: f64,
    m_free: f64,
    run_distance: f64,
}

impl<'a> Sim<'a> {
    #[inline]
    fn road_rates(&self, v: f64, road: &RoadLoad, rates: &mut Ledger) {
        rates.set(Flow::Rolling, road.rolling_n * v);
        rates.set(Flow::Aero, road.aero_n * v);
        rates.set(Flow::Cornering, road.cornering_n * v);
        rates.set(Flow::GradeWork, road.grade_n * v);
    }

    #[inline]
    fn eval_engaged(&self, seg: &Segment, t: f64, s: f64, v: f64, soc: f64, v_rc: f64) -> Stage {
        let h = seg.throttle(t, s);
        let ds = self.car.engaged(h, v, soc, v_rc);
        let tp = self.track.at(s);
        let road = self
            .car
            .body
            .road_load(v, tp.sin_grade, tp.cos_grade, tp.curvature_1pm);
        let mut a = (ds.drive_force_n - road.total_n()) / self.m_engaged;
        if v <= 0.0 && a < 0.0 {
            a = 0.0; // held at rest
        }
        let mut rates = Ledger::default();
        self.road_rates(v, &road, &mut rates);
        rates.set(Flow::BatteryTerminal, ds.battery_power_w);
        rates.set(Flow::BatteryChemical, ds.chemical_power_w);
        rates.set(Flow::Drivetrain, ds.gear_w);
        rates.set(Flow::MotorCopper, ds.copper_w);
        rates.set(Flow::MotorNoLoad, ds.no_load_w);
        rates.set(Flow::Controller, ds.controller_w);
        rates.set(Flow::BatteryInternal, ds.battery_internal_w);
        rates.set(Flow::Aux, ds.standby_w);
        let b = &self.car.battery;
        Stage {
            a,
            ds,
            road,
            tp,
            rates,
            soc_rate: b.soc_rate_per_s(ds.battery_current_a),
            vrc_rate: b.v_rc_rate_v_per_s(ds.battery_current_a, v_rc),
        }
    }

    /// A stage with the rotor overrunning: the road loads, and the pack's standby draw
    /// ([`SemCar::standby`]); the free rotor's own draw is integrated in closed form by
    /// [`Sim::attempt_free`].
    #[inline]
    fn eval_free(&self, s: f64, v: f64, soc: f64, v_rc: f64) -> Stage {
        let tp = self.track.at(s);
        let road = self
            .car
            .body
            .road_load(v, tp.sin_grade, tp.cos_grade, tp.curvature_1pm);
        let mut a = -road.total_n() / self.m_free;
        if v <= 0.0 && a < 0.0 {
            a = 0.0;
        }
        let mut rates = Ledger::default();
        self.road_rates(v, &road, &mut rates);
        let i_s = self.car.standby_current_a;
        if i_s > 0.0 {
            // (a hot path: the free steps of every lap leave the rates at zero without it)
            let sb = self.car.standby(soc, v_rc);
            rates.set(Flow::Aux, sb.power_w);
            rates.set(Flow::BatteryTerminal, sb.power_w);
            rates.set(Flow::BatteryChemical, sb.chemical_w);
            rates.set(Flow::BatteryInternal, sb.chemical_w - sb.power_w);
        }
        let b = &self.car.battery;
        Stage {
            a,
            road,
            tp,
            rates,
            soc_rate: b.soc_rate_per_s(i_s),
            vrc_rate: b.v_rc_rate_v_per_s(i_s, v_rc),
            ..Default::default()
        }
    }

    /// Whether an overrunning rotor runs at the wheel-side speed (pinned by the freewheel).
    #[inline]
    fn pinned(&self, st: &State) -> bool {
        self.car
            .freewheel
            .caught_up(st.rotor_rad_s, self.car.motor_rad_per_m * st.v)
    }

    /// Shaft torque one motor would give at the wheel-side speed `omega` [N·m].
    #[inline]
    fn torque_at_wheel(&self, throttle: f64, st: &State, omega: f64) -> f64 {
        self.car
            .driven_line(throttle, st.soc, st.v_rc)
            .map_or(f64::NEG_INFINITY, |l| l.torque_nm(omega))
    }

    /// Events inside a step from the car's motion: stopping, and passing `s_limit`.
    #[inline]
    fn motion_event(&self, st: &State, new: &State, s_limit: f64) -> Option<f64> {
        let mut frac: Option<f64> = None;
        let mut take = |f: f64| {
            let f = f.clamp(0.0, 1.0);
            frac = Some(frac.map_or(f, |g: f64| g.min(f)));
        };
        if new.v < 0.0 && st.v > 0.0 {
            take(st.v / (st.v - new.v));
        }
        if new.s > s_limit + TOL_M && new.s > st.s {
            take((s_limit - st.s) / (new.s - st.s));
        }
        frac
    }

    fn attempt_engaged(
        &self,
        st: &State,
        k1: &Stage,
        seg: &Segment,
        dt: f64,
        s_limit: f64,
    ) -> Attempt {
        let s1 = st.s + dt * st.v;
        let v1 = (st.v + dt * k1.a).max(0.0);
        let soc1 = st.soc + dt * k1.soc_rate;
        let vrc1 = st.v_rc + dt * k1.vrc_rate;
        let k2 = self.eval_engaged(seg, st.t + dt, s1, v1, soc1, vrc1);
        let mut new = *st;
        new.t = st.t + dt;
        new.s = st.s + 0.5 * dt * (st.v + v1);
        new.v = st.v + 0.5 * dt * (k1.a + k2.a);
        new.soc = st.soc + 0.5 * dt * (k1.soc_rate + k2.soc_rate);
        new.v_rc = st.v_rc + 0.5 * dt * (k1.vrc_rate + k2.vrc_rate);
        new.ledger.add_trapezoid(&k1.rates, &k2.rates, dt);
        new.last_ib = k2.ds.battery_current_a;
        // a rotor released at the end of this step runs free under the step's end throttle
        new.free_throttle = k2.ds.throttle;
        let mut event_frac = self.motion_event(st, &new, s_limit);
        let t1 = k1.ds.motor_torque_nm;
        let t2 = k2.ds.motor_torque_nm;
        let release = t2 <= 0.0 || k2.ds.drive_force_n <= 0.0;
        if release && t1 > 0.0 {
            let f = (t1 / (t1 - t2)).clamp(0.0, 1.0);
            event_frac = Some(event_frac.map_or(f, |g| g.min(f)));
        }
        // battery cut-off crossed inside the step: end the step where the cell voltage
        // reaches it (linear in the step), so the run stops at the crossing
        let b = &self.car.battery;
        let (u1, u2) = (
            k1.ds.battery_voltage_v / b.series_cells,
            k2.ds.battery_voltage_v / b.series_cells,
        );
        if u1 > b.cutoff_cell_v && u2 > 0.0 && u2 < b.cutoff_cell_v {
            let f = ((u1 - b.cutoff_cell_v) / (u1 - u2)).clamp(0.0, 1.0);
            event_frac = Some(event_frac.map_or(f, |g| g.min(f)));
        }
        let (i1, i2) = (k1.ds.battery_current_a, k2.ds.battery_current_a);
        Attempt {
            new,
            end_torque_nm: k2.ds.motor_torque_nm,
            end_battery_v: k2.ds.battery_voltage_v,
            end_voltage_limited: k2.ds.voltage_limited,
            event_frac,
            max_ib: i1.max(i2),
            charge_as: 0.5 * dt * (i1 + i2),
            charge_sq_a2s: 0.5 * dt * (i1 * i1 + i2 * i2),
            release,
            engage: false,
            catch_frac: None,
        }
    }

    fn attempt_free(
        &self,
        st: &State,
        k1: &Stage,
        seg: &Segment,
        dt: f64,
        s_limit: f64,
        catch_at_end: bool,
    ) -> Attempt {
        let car = self.car;
        let mut catch_frac = None;
        let s1 = st.s + dt * st.v;
        let v1 = (st.v + dt * k1.a).max(0.0);
        let k2 = self.eval_free(
            s1,
            v1,
            st.soc + dt * k1.soc_rate,
            st.v_rc + dt * k1.vrc_rate,
        );
        let mut new = *st;
        new.t = st.t + dt;
        new.s = st.s + 0.5 * dt * (st.v + v1);
        new.v = st.v + 0.5 * dt * (k1.a + k2.a);
        // road loads and the standby draw by Heun's rule; the rotor's draw is added below
        new.ledger.add_trapezoid(&k1.rates, &k2.rates, dt);
        new.soc = st.soc + 0.5 * dt * (k1.soc_rate + k2.soc_rate);
        let i_s = car.standby_current_a;
        let mut event_frac = self.motion_event(st, &new, s_limit);
        // the rotor, in closed form, with the throttle at mid-step
        let h = seg.throttle(st.t + 0.5 * dt, st.s + 0.5 * dt * st.v);
        let th = car.battery.thevenin(st.soc, st.v_rc, st.last_ib);
        let vb = th.source_v - th.resistance_ohm * st.last_ib;
        let line = car.driven_line(h, st.soc, st.v_rc);
        new.free_throttle = h;
        let w0 = car.motor_rad_per_m * st.v;
        let w_rate = car.motor_rad_per_m * (new.v - st.v) / dt;
        let w_end = car.motor_rad_per_m * new.v.max(0.0);
        let mut engage = false;
        let r = if self.pinned(st) {
            // the rotor runs at the wheel speed with no torque: it engages when the torque
            // the motor would give there rises past the margin (a throttle-driven event)
            let t_end = self.torque_at_wheel(seg.throttle(new.t, new.s), st, w_end);
            if t_end > ENGAGE_TORQUE_NM {
                let t_start = self.torque_at_wheel(seg.throttle(st.t, st.s), st, w0);
                let f = ((ENGAGE_TORQUE_NM - t_start) / (t_end - t_start)).clamp(0.0, 1.0);
                if f < 1.0 - 1e-9 {
                    event_frac = Some(event_frac.map_or(f, |g| g.min(f)));
                }
                engage = true;
            }
            car.free_rotor(line, st.rotor_rad_s, dt, f64::INFINITY, 0.0)
        } else if catch_at_end {
            // this step was shortened to end where the rotor catches the wheel
            engage = true;
            car.free_rotor(line, st.rotor_rad_s, dt, f64::INFINITY, 0.0)
        } else if self.torque_at_wheel(seg.throttle(new.t, new.s), st, w_end) <= ENGAGE_TORQUE_NM {
            // the motor could not drive the wheel even at the end of the step: no catch search
            car.free_rotor(line, st.rotor_rad_s, dt, f64::INFINITY, 0.0)
        } else {
            let r = car.free_rotor(line, st.rotor_rad_s, dt, w0, w_rate);
            if r.engaged {
                // engage only if the motor then drives the wheel, at the throttle of that instant
                let tc = st.t + r.duration_s;
                let w_catch = w0 + w_rate * r.duration_s;
                let drives =
                    self.torque_at_wheel(seg.throttle(tc, st.s + st.v * r.duration_s), st, w_catch)
                        > ENGAGE_TORQUE_NM;
                if drives {
                    engage = true;
                    if r.duration_s < dt * (1.0 - 1e-12) {
                        let f = r.duration_s / dt;
                        catch_frac = Some(f);
                        event_frac = Some(event_frac.map_or(f, |g| g.min(f)));
                    }
                    r
                } else {
                    car.free_rotor(line, st.rotor_rad_s, dt, f64::INFINITY, 0.0)
                }
            } else {
                r
            }
        };
        new.rotor_rad_s = r.omega_end_rad_s.min(car.motor_rad_per_m * new.v.max(0.0));
        let n = car.motor_count();
        let m = &car.motor;
        let copper = n * m.resistance_ohm * r.int_current_sq;
        let e_in = copper + n * m.torque_constant_nm_per_a * r.int_omega_current;
        let (max_ib, charge_as, charge_sq_a2s) = if e_in > 0.0 {
            let i_mean = r.int_current / r.duration_s;
            let eta = car.controller.efficiency(i_mean, h);
            let e_term = e_in / eta;
            let q = e_term / vb; // ∫I_b dt
            let e_chem = th.ocv_v * q;
            let l = &mut new.ledger;
            l.add(Flow::MotorCopper, copper);
            l.add(Flow::MotorNoLoad, n * m.friction_torque_nm() * r.int_omega);
            l.add(Flow::Controller, e_term - e_in);
            l.add(Flow::BatteryTerminal, e_term);
            l.add(Flow::BatteryChemical, e_chem);
            l.add(Flow::BatteryInternal, e_chem - e_term);
            new.soc += car.battery.soc_rate_per_s(q / r.duration_s) * r.duration_s;
            let ib_mean = q / r.duration_s;
            new.v_rc =
                st.v_rc + r.duration_s * car.battery.v_rc_rate_v_per_s(ib_mean + i_s, st.v_rc);
            new.last_ib = ib_mean + i_s;
            // the peak current of a driven rotor is at its lowest speed (the start of the
            // interval), bounded by the controller's limit; battery side from the power
            let w_low = st.rotor_rad_s.min(r.omega_end_rad_s);
            let i_peak = line.map_or(0.0, |l| l.current_a(w_low));
            let peak = n * m.terminal_voltage_v(i_peak, w_low) * i_peak / eta / vb;
            // ∫(I_b + I_s) dt and ∫(I_b + I_s)² dt, with I_b at its mean for the cross term
            (
                peak + i_s,
                q + i_s * dt,
                q * ib_mean + 2.0 * i_s * q + i_s * i_s * dt,
            )
        } else {
            new.ledger
                .add(Flow::MotorNoLoad, n * m.friction_torque_nm() * r.int_omega);
            new.v_rc = st.v_rc + dt * k1.vrc_rate;
            new.last_ib = i_s;
            (i_s, i_s * dt, i_s * i_s * dt)
        };
        Attempt {
            new,
            end_torque_nm: 0.0,
            end_battery_v: 0.0,
            end_voltage_limited: false,
            event_frac,
            max_ib,
            charge_as,
            charge_sq_a2s,
            release: false,
            engage,
            catch_frac,
        }
    }
}

/// Runs a compiled throttle plan. This is the optimisers' entry point: it allocates nothing
/// when `opts.record_trace` is false.
pub fn simulate_plan(
    car: &SemCar,
    track: &Track,
    plan: &ThrottlePlan,
    strategy_name: &str,
    opts: &SimOptions,
) -> (Summary, Trace) {
    run(
        car,
        track,
        &mut ThrottleRunner::new(plan),
        strategy_name,
        opts,
    )
}

/// The state as a throttle source sees it.
#[inline]
fn observe(st: &State) -> Observation {
    Observation {
        time_s: st.t,
        distance_m: st.s,
        speed_mps: st.v,
        engaged: st.engaged,
        rotor_rad_s: st.rotor_rad_s,
        soc: st.soc,
        v_rc: st.v_rc,
    }
}

/// The forward run with the throttle from `runner` (an open-loop plan, or a closed-loop
/// source: [`super::closed_loop`]).
pub(super) fn run<S: ThrottleSource + ?Sized>(
    car: &SemCar,
    track: &Track,
    runner: &mut S,
    strategy_name: &str,
    opts: &SimOptions,
) -> (Summary, Trace) {
    let sim = Sim {
        car,
        track,
        m_engaged: car.engaged_mass_kg(),
        m_free: car.body.inertial_mass_kg(),
        run_distance: track.run_distance_m(),
    };
    let time_limit = track.time_limit_s();
    let t_max = opts.max_time_for(time_limit);
    let mut rating = RatingMonitor::new(car.battery.rating(opts.current_limit_a));
    let v0 = if track.meta.standing_start {
        0.0
    } else {
        opts.initial_speed_mps.max(0.0)
    };
    let mut st = State {
        t: 0.0,
        s: 0.0,
        v: v0,
        soc: car.battery.initial_soc,
        v_rc: 0.0,
        engaged: true,
        rotor_rad_s: car.motor_rad_per_m * v0,
        last_ib: 0.0,
        free_throttle: 0.0,
        ledger: Ledger::default(),
    };
    let ke0 = car.kinetic_energy_j(v0, st.rotor_rad_s);
    let h0 = track.elevation_m(0.0);
    let mut trace = Trace::default();
    let mut min_cell_v = f64::INFINITY;
    let mut voltage_limited = 0usize;
    let mut distance_at_limit: Option<f64> = None;
    let mut steps = 0usize;
    let mut violations: Vec<String> = Vec::new();
    let ns = car.battery.series_cells;
    let end_reason;
    if opts.record_trace {
        trace.rows.push(row(
            &sim,
            &st,
            &sim.eval_engaged(
                &runner.segment(&observe(&st), TOL_M),
                0.0,
                0.0,
                v0,
                st.soc,
                0.0,
            ),
            0.0,
        ));
    }
    // defensive: events that keep re-firing without time advancing end the run
    let mut no_progress = 0usize;
    let mut last_t = f64::NEG_INFINITY;
    let stops = opts.lap_stop.map_or_else(Vec::new, |l| {
        l.positions(track.meta.lap_length_m, track.meta.laps)
    });
    let mut next_stop = 0usize;
    // a bounded number of steps, however the events shorten them
    let step_cap = super::step_cap(t_max, opts.step_s);
    loop {
        if st.t > last_t {
            last_t = st.t;
            no_progress = 0;
        } else {
            no_progress += 1;
            if no_progress > 100 {
                violations.push(format!("integrator made no progress at t = {:.6} s", st.t));
                end_reason = EndReason::MaxTime;
                break;
            }
        }
        if st.s >= sim.run_distance - TOL_M {
            end_reason = EndReason::Finished;
            break;
        }
        if steps > step_cap {
            violations.push(format!(
                "integrator stopped at t = {:.3} s after {steps} steps, {STEP_CAP_FACTOR} × the nominal count: events keep shortening the steps (docs/guide.md, \"Limits\")",
                st.t
            ));
            end_reason = EndReason::MaxTime;
            break;
        }
        if st.t >= t_max - 1e-12 {
            end_reason = EndReason::MaxTime;
            break;
        }
        if let Some(tl) = time_limit {
            if distance_at_limit.is_none() && st.t >= tl - 1e-9 {
                distance_at_limit = Some(st.s);
                if opts.stop_at_time_limit {
                    end_reason = EndReason::TimeLimit;
                    break;
                }
            }
        }
        if let Some(stop) = opts.lap_stop {
            if next_stop < stops.len() && st.s >= stops[next_stop] - TOL_M {
                // the car brakes to rest here, waits, and starts again from rest
                let ke = car.kinetic_energy_j(st.v, st.rotor_rad_s);
                st.ledger.add(Flow::Brake, ke);
                let wait_s = stop.time_cost_s(st.v);
                wait_on_standby(car, &mut st, wait_s);
                // the wait in the rating's windows: without it, their cumulative charge was
                // interpolated across the stop, spreading the departure's current over it
                let i_s = car.standby_current_a;
                rating.record(st.t, i_s * wait_s, i_s * i_s * wait_s, i_s);
                st.v = 0.0;
                st.rotor_rad_s = 0.0;
                st.engaged = true;
                next_stop += 1;
                if opts.record_trace {
                    let seg = runner.segment(&observe(&st), TOL_M);
                    let k = sim.eval_engaged(&seg, st.t, st.s, 0.0, st.soc, st.v_rc);
                    trace.rows.push(row(&sim, &st, &k, 0.0));
                }
                continue;
            }
        }
        let seg = runner.segment(&observe(&st), TOL_M);
        let mut dt = opts.step_s.min(seg.t_end - st.t).min(t_max - st.t);
        if let Some(tl) = time_limit {
            if st.t < tl - 1e-9 {
                dt = dt.min(tl - st.t);
            }
        }
        if dt < MIN_STEP_S {
            dt = MIN_STEP_S;
        }
        let s_limit = seg
            .s_end
            .min(sim.run_distance)
            .min(stops.get(next_stop).copied().unwrap_or(f64::INFINITY));
        // at rest with nothing to move it: stalled before the line
        if st.v <= 0.0 {
            let moving = if st.engaged {
                let k = sim.eval_engaged(&seg, st.t, st.s, 0.0, st.soc, st.v_rc);
                k.a > 0.0
            } else {
                false
            };
            if !moving
                && !runner.can_move_from_rest(&observe(&st))
                && (st.rotor_rad_s <= 0.0 || st.engaged)
            {
                end_reason = EndReason::Stalled;
                break;
            }
        }
        if !st.engaged
            && sim.pinned(&st)
            && sim.torque_at_wheel(seg.throttle(st.t, st.s), &st, car.motor_rad_per_m * st.v)
                > ENGAGE_TORQUE_NM
        {
            st.engaged = true;
            st.rotor_rad_s = car.motor_rad_per_m * st.v;
        }
        let k1 = if st.engaged {
            sim.eval_engaged(&seg, st.t, st.s, st.v, st.soc, st.v_rc)
        } else {
            sim.eval_free(st.s, st.v, st.soc, st.v_rc)
        };
        if st.engaged && (k1.ds.motor_torque_nm <= 0.0 || k1.ds.drive_force_n <= 0.0) {
            // the freewheel overruns from here on
            st.engaged = false;
            st.rotor_rad_s = car.motor_rad_per_m * st.v;
            continue;
        }
        let attempt = |dt: f64, catch_at_end: bool| {
            if st.engaged {
                sim.attempt_engaged(&st, &k1, &seg, dt, s_limit)
            } else {
                sim.attempt_free(&st, &k1, &seg, dt, s_limit, catch_at_end)
            }
        };
        let mut a = attempt(dt, false);
        let mut forced = false;
        for _ in 0..3 {
            match a.event_frac {
                Some(f) if f < 1.0 - 1e-9 => {
                    let catch_at_end = a.catch_frac.is_some_and(|c| c <= f);
                    dt = (dt * f).max(MIN_STEP_S);
                    a = attempt(dt, catch_at_end);
                    forced = true;
                }
                _ => break,
            }
        }
        let mut new = a.new;
        if forced && new.v.abs() < 1e-6 {
            new.v = 0.0;
        }
        if new.v < 0.0 {
            new.v = 0.0;
        }
        if st.engaged {
            if a.release && (forced || a.end_torque_nm <= 0.0) {
                new.engaged = false;
                new.rotor_rad_s = car.motor_rad_per_m * new.v;
            } else {
                new.rotor_rad_s = car.motor_rad_per_m * new.v;
            }
            if a.end_battery_v > 0.0 {
                min_cell_v = min_cell_v.min(a.end_battery_v / ns);
            }
            if a.end_voltage_limited {
                voltage_limited += 1;
            }
        } else {
            if a.max_ib > 0.0 {
                // the peak current of a spinning-up rotor sags the pack too
                let th = car.battery.thevenin(st.soc, st.v_rc, a.max_ib);
                min_cell_v = min_cell_v.min((th.source_v - th.resistance_ohm * a.max_ib) / ns);
            }
            if a.engage {
                new.engaged = true;
                new.rotor_rad_s = car.motor_rad_per_m * new.v;
            }
        }
        rating.record(new.t, a.charge_as, a.charge_sq_a2s, a.max_ib);
        st = new;
        steps += 1;
        if let Some(cap) = runner.speed_cap_mps(&observe(&st)) {
            brake_to(car, &mut st, cap);
        }
        if opts.record_trace {
            let seg_now = runner.segment(&observe(&st), TOL_M);
            let k = if st.engaged {
                sim.eval_engaged(&seg_now, st.t, st.s, st.v, st.soc, st.v_rc)
            } else {
                let mut k = sim.eval_free(st.s, st.v, st.soc, st.v_rc);
                k.ds.throttle = seg_now.throttle(st.t, st.s);
                k.ds.duty = car.controller.duty(k.ds.throttle);
                k.ds.motor_speed_rad_s = st.rotor_rad_s;
                // current of the free rotor at the end of the step, under the throttle the
                // step ran with (the rotor settles in a few ms: with the row's own throttle a
                // ramp would show a spike that the step never drew, about 10× its mean)
                // (a throttle released at the row passes no current at all)
                let h_step = if k.ds.throttle > 0.0 {
                    st.free_throttle
                } else {
                    0.0
                };
                let i_m = car
                    .driven_line(h_step, st.soc, st.v_rc)
                    .filter(|l| l.t0_nm > 0.0)
                    .map_or(0.0, |l| l.current_a(st.rotor_rad_s));
                let eta = car.controller.efficiency(i_m, h_step);
                let duty = car.controller.duty(h_step);
                let i_b = car.motor_count() * duty * i_m / eta + car.standby_current_a;
                k.ds.motor_current_a = i_m;
                k.ds.controller_efficiency = eta;
                k.ds.battery_current_a = i_b;
                k.ds.battery_voltage_v = car.battery.terminal_voltage_v(st.soc, st.v_rc, i_b);
                k.ds.battery_power_w = k.ds.battery_voltage_v * i_b;
                k
            };
            trace.rows.push(row(&sim, &st, &k, k.a));
        }
        // (within 0.1 mV: a step shortened to the crossing ends on it)
        if min_cell_v < car.battery.cutoff_cell_v + 1e-4 {
            violations.push(format!(
                "battery cut-off: cell voltage {:.3} V below {:.2} V at t = {:.1} s",
                min_cell_v, car.battery.cutoff_cell_v, st.t
            ));
            end_reason = EndReason::Cutoff;
            break;
        }
    }
    let mut ke1 = car.kinetic_energy_j(st.v, st.rotor_rad_s);
    if end_reason == EndReason::Finished && track.meta.final_stop {
        // mandatory stop after the line: the kinetic energy left is braked away
        st.ledger.add(Flow::Brake, ke1);
        ke1 = 0.0;
    }
    let mass = car.body.mass_kg();
    let dpe = mass * GRAVITY_MPS2 * (track.elevation_m(st.s) - h0);
    let l = &st.ledger;
    let energy = l.get(Flow::BatteryTerminal);
    let chem = l.get(Flow::BatteryChemical);
    let balance = chem - (ke1 - ke0 + dpe + l.total_loss_j());
    let distance_at_time_limit_m = distance_at_limit.unwrap_or(st.s);
    if let Some(tl) = time_limit {
        if distance_at_time_limit_m < sim.run_distance - TOL_M {
            violations.push(format!(
                "time limit: {:.1} m of {:.1} m covered in {:.1} s",
                distance_at_time_limit_m, sim.run_distance, tl
            ));
        }
    }
    match end_reason {
        EndReason::Stalled => violations.push(format!(
            "stalled before the line at s = {:.1} m, t = {:.1} s",
            st.s, st.t
        )),
        EndReason::MaxTime => violations.push(format!("not finished after {:.0} s", st.t)),
        _ => {}
    }
    if voltage_limited > 0 {
        violations.push(format!(
            "the datasheet curve asked for more than the pack voltage in {voltage_limited} steps"
        ));
    }
    violations.extend(rating.violations());
    let r = *rating.rating();
    let summary = Summary {
        vehicle: car.params.name.clone(),
        track: track.meta.name.clone(),
        strategy: strategy_name.to_string(),
        energy_j: energy,
        battery_chemical_energy_j: chem,
        distance_m: st.s,
        time_s: st.t,
        km_per_kwh: km_per_kwh(st.s, energy),
        max_battery_current_a: rating.max_pulse_mean_a,
        current_limit_a: r.pulse_limit_a,
        current_window_s: Some(r.pulse_window_s),
        peak_battery_current_a: rating.peak_instant_a,
        max_rms_battery_current_a: Some(rating.max_rms_a),
        continuous_current_limit_a: r
            .continuous_limit_a
            .is_finite()
            .then_some(r.continuous_limit_a),
        min_cell_voltage_v: min_cell_v.is_finite().then_some(min_cell_v),
        final_soc: st.soc,
        feasible: violations.is_empty(),
        violations,
        end_reason,
        time_limit_s: time_limit,
        distance_at_time_limit_m,
        run_distance_m: sim.run_distance,
        finish_speed_mps: st.v,
        losses_j: l.losses(),
        delta_kinetic_j: ke1 - ke0,
        delta_potential_j: dpe,
        balance_error_j: balance,
        steps,
        effects_modelled: Vec::new(),
        effects_left_out: Vec::new(),
    };
    (summary, trace)
}

/// Brakes the wheels to `cap_mps` at once when the car is faster (closed loop only,
/// [`super::closed_loop`]): the kinetic energy of the car and wheels above the cap is booked
/// as brake loss; an engaged rotor keeps its speed and overruns on the freewheel.
fn brake_to(car: &SemCar, st: &mut State, cap_mps: f64) {
    let cap = cap_mps.max(0.0);
    if st.v <= cap {
        return;
    }
    let ke = car.kinetic_energy_j(st.v, st.rotor_rad_s);
    st.v = cap;
    st.engaged = false;
    st.last_ib = car.standby_current_a;
    st.ledger
        .add(Flow::Brake, ke - car.kinetic_energy_j(st.v, st.rotor_rad_s));
}

/// The car stands for `wait_s` with only the standby current I_s flowing (a lap stop):
/// the pack gives E_term = V_b·I_s·t (booked as `aux`) and E_chem = OCV·I_s·t, the SoC falls
/// by I_s·t/(3600·N_p·Q) and the RC voltage relaxes towards R_1·I_s/N_p (exactly, at the
/// voltage of the stop's start).
fn wait_on_standby(car: &SemCar, st: &mut State, wait_s: f64) {
    let w = car.stand(st.soc, st.v_rc, wait_s);
    st.ledger.add(Flow::Aux, w.terminal_j);
    st.ledger.add(Flow::BatteryTerminal, w.terminal_j);
    st.ledger.add(Flow::BatteryChemical, w.chemical_j);
    st.ledger
        .add(Flow::BatteryInternal, w.chemical_j - w.terminal_j);
    (st.soc, st.v_rc) = (w.soc, w.v_rc);
    st.t += wait_s;
    st.last_ib = car.standby_current_a;
}

fn row(sim: &Sim, st: &State, k: &Stage, a: f64) -> TraceRow {
    TraceRow {
        time_s: st.t,
        distance_m: st.s,
        speed_mps: st.v,
        accel_mps2: a,
        elevation_m: k.tp.elevation_m,
        throttle: k.ds.throttle,
        duty: k.ds.duty,
        motor_speed_rad_s: if st.engaged {
            sim.car.motor_rad_per_m * st.v
        } else {
            st.rotor_rad_s
        },
        motor_current_a: k.ds.motor_current_a,
        motor_torque_nm: k.ds.motor_torque_nm,
        engaged: st.engaged,
        controller_efficiency: k.ds.controller_efficiency,
        battery_current_a: k.ds.battery_current_a,
        battery_voltage_v: k.ds.battery_voltage_v,
        battery_power_w: k.ds.battery_power_w,
        soc: st.soc,
        drive_force_n: k.ds.drive_force_n,
        rolling_force_n: k.road.rolling_n,
        aero_force_n: k.road.aero_n,
        grade_force_n: k.road.grade_n,
        cornering_force_n: k.road.cornering_n,
        energy: st.ledger,
    }
}
