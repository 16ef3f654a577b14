//! The DP's transition model: one stage of Δs driven with one control, computed by the
//! twin's own component models (no second physics).
//!
//! A stage from s_k to s_k + Δs starts at speed v0 with a control held over the stage. With
//! E = v²/2 the motion is integrated by Heun's method in distance, the same second-order
//! trapezoid the forward simulation uses in time:
//!
//! ```text
//! a(s, v) = (F_drive(u, v) − F_road(s, v)) / m_u           m_u = m_engaged or m_free
//! E* = E0 + Δs·a(s_k, v0),   E1 = E0 + ½·Δs·(a(s_k, v0) + a(s_k+1, √(2E*)))
//! Δt = 2·Δs / (v0 + v1)                       exact for a constant acceleration, also from rest
//! ΔE_b = ½·(P_b(v0) + P_b(v1))·Δt             battery terminal energy, the objective
//! ```
//!
//! F_drive and P_b come from [`SemCar::engaged`] (motor, controller map and current limit,
//! gears, battery OCV–R) or, for a simple EV, from [`SimpleEv::powers`]; F_road from
//! [`crate::vehicle::body::Body::road_load`] or [`SimpleEv::road_forces_n`], at the track's
//! grade and curvature ([`Track::at`]).
//!
//! **Controls.** The SEM car coasts on its freewheels (throttle 0, free mass, only the
//! standby current of its electronics, [`SemCar::standby`]) or
//! drives at a throttle level h with the freewheels engaged. A level at which the motor
//! cannot drive the wheel at v0 or v1 is left out: the forward simulation would let the
//! freewheel overrun and spin the free rotor at no load, which costs energy and gives
//! nothing. A simple EV is driven by a commanded acceleration (its traction force is
//! m_eff·a + F_road, with regeneration when negative).
//!
//! **Spin-up.** After a coast the rotors have stopped (they spin down on friction in 2.4 s
//! at 25 km/h, docs/model.md §3). Re-engaging spins them up from rest to the wheel speed
//! first: [`Plant::spin_up_j`] integrates that with [`SemCar::free_rotor`], the forward
//! simulation's closed form. The DP charges it on every coast → drive switch, which is exact
//! after a coast longer than the spin-down time and an upper bound after a shorter one.

use crate::track::Track;
use crate::vehicle::{SemCar, SimpleEv};

/// Start speed below which a stage is integrated in sub-steps [m/s].
pub const SUB_STEP_SPEED_MPS: f64 = 2.0;
/// Sub-steps of a low-speed stage.
pub const SUB_STEPS: usize = 8;
/// Longest sub-step in time [s] (the forward simulation's default step).
pub const SUB_STEP_S: f64 = crate::sim::DEFAULT_STEP_S;

/// Battery state assumed for a stage: state of charge and RC voltage of one cell [V].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatteryState {
    pub soc: f64,
    pub v_rc: f64,
}

/// One control held over a stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Control {
    /// Freewheel overrunning, no current (SEM car) / no traction force (simple EV).
    Coast,
    /// SEM car: throttle h ∈ (0, 1] with the freewheels engaged.
    Throttle(f64),
    /// Simple EV: commanded acceleration [m/s²].
    Accel(f64),
    /// Simple EV: the constant acceleration that changes the speed by this much over the
    /// stage [m/s]; on the DP's speed grid it lands on a node, so holding a speed is exact.
    SpeedStep(f64),
}

impl Control {
    /// The throttle this control sets (0 for coasting and for a simple EV).
    pub fn throttle(&self) -> f64 {
        match *self {
            Control::Throttle(h) => h,
            _ => 0.0,
        }
    }

    /// Whether the motors are engaged during the stage.
    pub fn drives(&self) -> bool {
        !matches!(self, Control::Coast)
    }
}

/// The result of one stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Speed at the end [m/s].
    pub v1_mps: f64,
    /// Battery terminal energy [J].
    pub energy_j: f64,
    /// Duration [s].
    pub time_s: f64,
    /// Largest battery current at the two ends [A].
    pub max_current_a: f64,
    /// Battery current at the start and at the end [A].
    pub current_start_a: f64,
    pub current_end_a: f64,
}

/// Where a tabulation takes the drive force, terminal power and current of one control.
#[derive(Debug, Clone)]
pub enum PointRow {
    /// Computed at every point (coasting, a simple EV).
    Exact(BatteryState),
    /// The SEM car's values at speeds 0, dv, 2·dv, … (NaN where the control cannot
    /// drive), read linearly: `engaged` does not depend on the position, only on the speed
    /// and the battery state.
    Table { dv: f64, values: Vec<[f64; 3]> },
}

/// A [`Control::SpeedStep`] as the acceleration it needs over a stage of `ds` from `v0`
/// (`None` when it would stop the car); other controls unchanged.
fn resolve(control: Control, v0: f64, ds: f64) -> Option<Control> {
    match control {
        Control::SpeedStep(dv) => {
            let v1 = v0 + dv;
            (v1 > 0.0).then(|| Control::Accel((v1 * v1 - v0 * v0) / (2.0 * ds)))
        }
        c => Some(c),
    }
}

#[inline]
fn lookup(values: &[[f64; 3]], dv: f64, v: f64) -> Point {
    let x = v / dv;
    let j = x as usize;
    if x.is_nan() || x < 0.0 || j + 1 >= values.len() {
        return None;
    }
    let (a, b) = (values[j], values[j + 1]);
    if a[0].is_nan() || b[0].is_nan() {
        return None;
    }
    let f = x - j as f64;
    Some((
        a[0] + f * (b[0] - a[0]),
        a[1] + f * (b[1] - a[1]),
        a[2] + f * (b[2] - a[2]),
    ))
}

/// The vehicle a DP runs on.
#[derive(Debug, Clone, Copy)]
pub enum Plant<'a> {
    Sem(&'a SemCar),
    Simple(&'a SimpleEv),
}

/// Drive force [N], battery terminal power [W] and battery current [A] at one point, or
/// `None` when the control cannot be applied there.
type Point = Option<(f64, f64, f64)>;

impl<'a> Plant<'a> {
    /// Inertial mass under `control` [kg].
    fn mass_kg(&self, control: Control) -> f64 {
        match self {
            Plant::Sem(c) if control.drives() => c.engaged_mass_kg(),
            Plant::Sem(c) => c.body.inertial_mass_kg(),
            Plant::Simple(e) => e.inertial_mass_kg(),
        }
    }

    /// Resisting force at position `s` and speed `v` [N].
    fn road_n(&self, track: &Track, s: f64, v: f64) -> f64 {
        let tp = track.at(s);
        match self {
            Plant::Sem(c) => c
                .body
                .road_load(v, tp.sin_grade, tp.cos_grade, tp.curvature_1pm)
                .total_n(),
            Plant::Simple(e) => {
                let (r, a, g) = e.road_forces_n(v, tp.sin_grade, tp.cos_grade);
                r + a + g
            }
        }
    }

    /// Drive force, terminal power and current of `control` at (s, v) with `road_n` the
    /// resisting force there.
    fn point(&self, control: Control, v: f64, road_n: f64, b: BatteryState) -> Point {
        match (self, control) {
            // coasting, the SEM car's pack still feeds the standby draw
            (Plant::Sem(c), Control::Coast) => {
                let sb = c.standby(b.soc, b.v_rc);
                Some((0.0, sb.power_w, sb.current_a))
            }
            (_, Control::Coast) => Some((0.0, 0.0, 0.0)),
            (Plant::Sem(c), Control::Throttle(h)) => {
                let ds = c.engaged(h, v, b.soc, b.v_rc);
                (ds.drive_force_n > 0.0 && ds.motor_torque_nm > 0.0).then_some((
                    ds.drive_force_n,
                    ds.battery_power_w,
                    ds.battery_current_a,
                ))
            }
            (Plant::Simple(e), Control::Accel(a)) => {
                let f = e.inertial_mass_kg() * a + road_n;
                let p = e.powers(f * v).battery_w;
                let i = e.battery_current_a(p)?;
                Some((f, p, i))
            }
            _ => None,
        }
    }

    /// Acceleration [m/s²] under `control` with drive force `f` and road load `road`.
    fn accel(&self, control: Control, f: f64, road: f64) -> f64 {
        match control {
            Control::Accel(a) => a,
            _ => (f - road) / self.mass_kg(control),
        }
    }

    /// One stage from `s0` over `ds` at speed `v0`, or `None` when the control cannot be
    /// applied, the car would stop before the stage end, or the current exceeds `i_max`.
    ///
    /// A stage is split into sub-steps no longer than about [`SUB_STEP_S`] in time, the
    /// forward simulation's own step; below [`SUB_STEP_SPEED_MPS`] into [`SUB_STEPS`]
    /// sub-steps at s0 + Δs·(j/n)², uniform in speed for a start from rest (E ∝ s). At low
    /// speed the motor's back-EMF changes its current several-fold within one stage (at
    /// h = 0.25 from 18 A at rest to 4 A at 2 m/s): one trapezoid per 2 m stage overstated
    /// the reference lap's launch by about 200 J and 0.3 s.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &self,
        track: &Track,
        s0: f64,
        ds: f64,
        v0: f64,
        control: Control,
        b: BatteryState,
        i_max: f64,
    ) -> Option<Step> {
        self.step_in(track, s0, ds, v0, control, b, i_max, true)
    }

    #[allow(clippy::too_many_arguments)]
    fn step_in(
        &self,
        track: &Track,
        s0: f64,
        ds: f64,
        v0: f64,
        control: Control,
        b: BatteryState,
        i_max: f64,
        timed: bool,
    ) -> Option<Step> {
        let control = resolve(control, v0, ds)?;
        let point = |v: f64, road: f64| self.point(control, v, road, b);
        self.integrate(track, s0, ds, v0, control, i_max, timed, &point)
    }

    /// The stage in sub-steps: squared spacing from (near) rest, else (when `timed`)
    /// uniform ones no longer than about [`SUB_STEP_S`] in time.
    #[allow(clippy::too_many_arguments)]
    fn integrate(
        &self,
        track: &Track,
        s0: f64,
        ds: f64,
        v0: f64,
        control: Control,
        i_max: f64,
        timed: bool,
        point: &dyn Fn(f64, f64) -> Point,
    ) -> Option<Step> {
        let (n, squared) = if v0 < SUB_STEP_SPEED_MPS {
            (SUB_STEPS, true)
        } else if timed {
            (
                (ds / (v0 * SUB_STEP_S)).ceil().clamp(1.0, 16.0) as usize,
                false,
            )
        } else {
            (1, false)
        };
        if n == 1 {
            return self.heun(track, s0, ds, v0, control, i_max, point);
        }
        let at = |j: usize| {
            let f = j as f64 / n as f64;
            ds * if squared { f * f } else { f }
        };
        let mut out: Option<Step> = None;
        let mut v = v0;
        for j in 0..n {
            let (a, z) = (at(j), at(j + 1));
            let st = self.heun(track, s0 + a, z - a, v, control, i_max, point)?;
            v = st.v1_mps;
            out = Some(match out {
                None => st,
                Some(acc) => Step {
                    v1_mps: st.v1_mps,
                    energy_j: acc.energy_j + st.energy_j,
                    time_s: acc.time_s + st.time_s,
                    max_current_a: acc.max_current_a.max(st.max_current_a),
                    current_start_a: acc.current_start_a,
                    current_end_a: st.current_end_a,
                },
            });
        }
        out
    }

    /// One Heun step in distance (see the module docs) with `point` giving the drive force,
    /// terminal power and current at (v, road load).
    #[allow(clippy::too_many_arguments)]
    fn heun(
        &self,
        track: &Track,
        s0: f64,
        ds: f64,
        v0: f64,
        control: Control,
        i_max: f64,
        point: &dyn Fn(f64, f64) -> Point,
    ) -> Option<Step> {
        let r0 = self.road_n(track, s0, v0);
        let (f0, p0, i0) = point(v0, r0)?;
        let a0 = self.accel(control, f0, r0);
        let e0 = 0.5 * v0 * v0;
        let e_pred = e0 + ds * a0;
        if e_pred <= 0.0 {
            return None;
        }
        let s1 = s0 + ds;
        let v_pred = (2.0 * e_pred).sqrt();
        let r1p = self.road_n(track, s1, v_pred);
        let (f1p, _, _) = point(v_pred, r1p)?;
        let e1 = e0 + 0.5 * ds * (a0 + self.accel(control, f1p, r1p));
        if e1 <= 0.0 {
            return None;
        }
        let v1 = (2.0 * e1).sqrt();
        let r1 = self.road_n(track, s1, v1);
        let (_, p1, i1) = point(v1, r1)?;
        let max_current_a = i0.max(i1);
        if max_current_a > i_max {
            return None;
        }
        let time_s = 2.0 * ds / (v0 + v1);
        Some(Step {
            v1_mps: v1,
            energy_j: 0.5 * (p0 + p1) * time_s,
            time_s,
            max_current_a,
            current_start_a: i0,
            current_end_a: i1,
        })
    }

    /// One stage like [`Plant::step`], but in one Heun step above [`SUB_STEP_SPEED_MPS`]
    /// and with the drive force, power and current read from `cache` (the twin's own values
    /// on a fine speed grid) instead of computed: the DP's tables.
    #[allow(clippy::too_many_arguments)]
    pub fn step_cached(
        &self,
        track: &Track,
        s0: f64,
        ds: f64,
        v0: f64,
        control: Control,
        cache: &PointRow,
        i_max: f64,
    ) -> Option<Step> {
        let control = resolve(control, v0, ds)?;
        let point = |v: f64, road: f64| match cache {
            PointRow::Exact(b) => self.point(control, v, road, *b),
            PointRow::Table { dv, values } => lookup(values, *dv, v),
        };
        self.integrate(track, s0, ds, v0, control, i_max, false, &point)
    }

    /// Battery terminal energy [J] to spin the rotors up from rest to the wheel speed at
    /// `v` under throttle `h` before they engage (0 for a simple EV, or when the motor
    /// cannot reach the wheel speed).
    pub fn spin_up_j(&self, v: f64, h: f64, b: BatteryState) -> f64 {
        let Plant::Sem(car) = self else {
            return 0.0;
        };
        let w = car.motor_rad_per_m * v;
        let Some(line) = car.driven_line(h, b.soc, b.v_rc) else {
            return 0.0;
        };
        if line.torque_nm(w) <= 0.0 {
            return 0.0;
        }
        // a generous interval: the rotor catches the wheel in a few time constants
        let r = car.free_rotor(Some(line), 0.0, 1.0, w, 0.0);
        if !r.engaged || r.duration_s <= 0.0 {
            return 0.0;
        }
        let m = &car.motor;
        let e_in = car.motor_count()
            * (m.resistance_ohm * r.int_current_sq
                + m.torque_constant_nm_per_a * r.int_omega_current);
        let eta = car.controller.efficiency(r.int_current / r.duration_s, h);
        e_in / eta
    }

    /// The point row of `control` for a tabulation at battery state `b`, up to
    /// `max_speed_mps` every `dv` [m/s].
    pub fn point_row(
        &self,
        control: Control,
        b: BatteryState,
        max_speed_mps: f64,
        dv: f64,
    ) -> PointRow {
        match (self, control) {
            (Plant::Sem(_), Control::Throttle(_)) => {
                let n = (max_speed_mps / dv).ceil() as usize + 2;
                let values = (0..n)
                    .map(|j| {
                        self.point(control, j as f64 * dv, 0.0, b)
                            .map_or([f64::NAN; 3], |(f, p, i)| [f, p, i])
                    })
                    .collect();
                PointRow::Table { dv, values }
            }
            _ => PointRow::Exact(b),
        }
    }

    /// Battery state after `step`, integrated as the forward simulation does (coulomb
    /// counting and the RC branch, Heun's method over the stage's time; docs/model.md §5).
    pub fn battery_after(&self, b: BatteryState, step: &Step) -> BatteryState {
        let Plant::Sem(car) = self else {
            return b;
        };
        let bat = &car.battery;
        let dt = step.time_s;
        let (i0, i1) = (step.current_start_a, step.current_end_a);
        let k1 = bat.v_rc_rate_v_per_s(i0, b.v_rc);
        let k2 = bat.v_rc_rate_v_per_s(i1, b.v_rc + dt * k1);
        BatteryState {
            soc: b.soc + 0.5 * dt * (bat.soc_rate_per_s(i0) + bat.soc_rate_per_s(i1)),
            v_rc: b.v_rc + 0.5 * dt * (k1 + k2),
        }
    }

    /// Terminal power of the SEM car's standby draw at battery state `b`
    /// ([`SemCar::standby`]; 0 for a simple EV) [W]: what a stop at rest costs per second.
    pub fn standby_w(&self, b: BatteryState) -> f64 {
        match self {
            Plant::Sem(c) => c.standby(b.soc, b.v_rc).power_w,
            Plant::Simple(_) => 0.0,
        }
    }

    /// Battery state at the start of a run.
    pub fn initial_battery(&self) -> BatteryState {
        match self {
            Plant::Sem(c) => BatteryState {
                soc: c.battery.initial_soc,
                v_rc: 0.0,
            },
            Plant::Simple(e) => BatteryState {
                soc: e.initial_soc,
                v_rc: 0.0,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::presets;

    /// From rest at constant acceleration the stage time is exactly √(2Δs/a).
    #[test]
    fn a_stage_from_rest_takes_the_constant_acceleration_time() {
        let ev = match presets::vehicle("compact-bev").unwrap() {
            crate::vehicle::Vehicle::SimpleEv(e) => e,
            _ => unreachable!(),
        };
        let track = Track::flat("flat", 1000.0);
        let p = Plant::Simple(&ev);
        let b = p.initial_battery();
        let st = p
            .step(&track, 0.0, 2.0, 0.0, Control::Accel(0.5), b, f64::INFINITY)
            .unwrap();
        assert!(
            (st.time_s - (2.0f64 * 2.0 / 0.5).sqrt()).abs() < 1e-12,
            "{}",
            st.time_s
        );
        assert!((st.v1_mps - (2.0f64 * 0.5 * 2.0).sqrt()).abs() < 1e-12);
    }

    /// Coasting the SEM car draws nothing; a throttle too low to drive is refused.
    #[test]
    fn coasting_is_free_and_a_throttle_that_cannot_drive_is_refused() {
        let car = presets::sem_car();
        let track = presets::track("flat-oval").unwrap();
        let p = Plant::Sem(&car);
        let b = p.initial_battery();
        let c = p
            .step(&track, 10.0, 2.0, 7.0, Control::Coast, b, 52.0)
            .unwrap();
        assert_eq!(c.energy_j, 0.0);
        assert!(c.v1_mps < 7.0);
        // at 7 m/s the rotors turn at 370 rad/s: h = 0.05 gives a free speed far below that
        assert!(p
            .step(&track, 10.0, 2.0, 7.0, Control::Throttle(0.05), b, 52.0)
            .is_none());
        let d = p
            .step(&track, 10.0, 2.0, 7.0, Control::Throttle(0.9), b, 52.0)
            .unwrap();
        assert!(d.energy_j > 0.0 && d.v1_mps > 7.0);
        assert!(p.spin_up_j(7.0, 0.9, b) > 5.0);
    }
}
