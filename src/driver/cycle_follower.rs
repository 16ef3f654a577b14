//! A driver that follows a timetable within a policy (docs/model.md §13.3).
//!
//! At time t with position s and speed v, the timetable gives s_ref, v_ref, a_ref, and the
//! next stop lies at S, d = S − s:
//!
//! ```text
//! v_des = v_ref + (s_ref − s)/τ_c        while s_ref < S: catch up (or fall back) in position
//! v_des = ∞                              once s_ref ≥ S: the timetable is at the stop
//! v_des = clamp(v_des, 0, min(cap(s), √(2·b·d)))          the cap, and a speed it can stop from
//! a_des = a_ref + (v_des − v)/τ_v        a_ref = (v_ref(t + Δt) − v_ref(t))/Δt, the timetable's
//!                                        mean acceleration over the step; dropped when a cap
//!                                        clamps v_des
//! a_des = clamp(a_des, −b, a_max)                         the policy's limits
//! braking into the stop: once v'²/(2·(d − v̄·Δt)) ≥ b,     a = −v²/(2·d)
//!                        (v' the speed after the step at a_des, v̄ the step's mean speed)
//! at the stop (d ≤ 0.5 m), creeping (v ≤ min(0.25 m/s, b·Δt)): a = −v/Δt (rest in the step)
//! braking for a lower cap c at S_c ahead:                 v ≤ √(c² + 2·b·(S_c − s))
//! coasting: no traction while 0 < S − s ≤ d_coast, until v < v_coast,min (then not again
//!           before this stop, so that a slow bus drives on instead of chattering)
//! ```
//!
//! With τ_v = 1 s and τ_c = 4 s the position error obeys τ_v·ë + ė + e/τ_c = 0, critically
//! damped: a bus that falls behind catches up without overshooting, as fast as the cap and the
//! policy allow. The constant deceleration v²/(2d) lands exactly on the stop (the simulation
//! shortens the last step to the moment of rest). At a stop the driver waits until the
//! scheduled departure, or `min_dwell_s` after arriving when late, then drives on; at the
//! last stop the trip ends.

use super::{Command, Driver, Observation, Policy, Reference};

/// Distance within which a vehicle at rest counts as being at a stop [m] (the tracking
/// meter's arrival tolerance).
pub const AT_STOP_M: f64 = super::tracking::ARRIVAL_TOLERANCE_M;

/// Below this speed a vehicle at a stop is brought to rest within one step [m/s].
pub const CREEP_MPS: f64 = 0.25;

/// The timetable follower.
#[derive(Debug, Clone)]
pub struct CycleFollower<'a> {
    reference: &'a Reference,
    policy: &'a Policy,
    /// Index of the stop the vehicle is heading for or standing at.
    next_stop: usize,
    /// Time of arrival at `next_stop` while standing there.
    arrived_s: Option<f64>,
    /// Committed to the braking curve into `next_stop`.
    braking: bool,
    /// Coasting into `next_stop` has ended (the speed fell below the coasting minimum): it
    /// does not start again before this stop.
    coast_over: bool,
    hint: usize,
    /// Step length the simulation uses [s] (for the braking trigger).
    step_s: f64,
}

impl<'a> CycleFollower<'a> {
    /// A follower standing at the first stop at t = 0.
    pub fn new(reference: &'a Reference, policy: &'a Policy, step_s: f64) -> Self {
        CycleFollower {
            reference,
            policy,
            next_stop: 0,
            arrived_s: Some(0.0),
            braking: false,
            coast_over: false,
            hint: 0,
            step_s,
        }
    }

    fn at_rest_at_stop(&self, obs: &Observation) -> bool {
        let stop = self.reference.stops[self.next_stop];
        obs.speed_mps <= 0.0 && (obs.distance_m - stop.position_m).abs() <= AT_STOP_M
    }

    /// Acceleration from the tracking loops (before the stop and cap logic).
    fn tracking_accel(&mut self, obs: &Observation, stop_m: f64) -> f64 {
        let r = self.reference.at(obs.time_s, &mut self.hint);
        let d = &self.policy.driver;
        let cap = self.reference.cap_mps(obs.distance_m);
        let to_stop = (stop_m - obs.distance_m).max(0.0);
        // never plan a speed from which the stop cannot be made at the policy's deceleration
        let stoppable = (2.0 * self.policy.max_decel_mps2 * to_stop).sqrt();
        let (v_free, ff) = if r.distance_m >= stop_m {
            // the timetable has reached the stop (the bus is late, or arriving): drive to it
            // as fast as the cap and the braking curve allow
            (f64::INFINITY, 0.0)
        } else {
            // feed-forward: the timetable's mean acceleration over the coming step
            let mut ahead = self.hint;
            let r1 = self.reference.at(obs.time_s + self.step_s, &mut ahead);
            (
                r.speed_mps + (r.distance_m - obs.distance_m) / d.catch_up_time_s,
                (r1.speed_mps - r.speed_mps) / self.step_s,
            )
        };
        let v_des = v_free.min(cap).min(stoppable);
        // the feed-forward goes when a cap clamps the target; a negative target (just past the
        // position of the timetable) is held at 0 and keeps it, so the bus moves off on time
        let ff = if v_des < v_free { 0.0 } else { ff };
        let v_des = v_des.max(0.0);
        ff + (v_des - obs.speed_mps) / d.speed_time_constant_s
    }

    /// Largest speed allowed now by a lower cap ahead (braking at b to reach it).
    fn cap_envelope(&self, obs: &Observation, stop_m: f64) -> f64 {
        let b = self.policy.max_decel_mps2;
        match self.reference.next_cap_change(obs.distance_m, stop_m) {
            Some((at, cap)) if cap < self.reference.cap_mps(obs.distance_m) => {
                (cap * cap + 2.0 * b * (at - obs.distance_m).max(0.0)).sqrt()
            }
            _ => f64::INFINITY,
        }
    }
}

impl Driver for CycleFollower<'_> {
    fn name(&self) -> &str {
        "cycle-follower"
    }

    fn command(&mut self, obs: &Observation) -> Command {
        let stops = &self.reference.stops;
        let p = self.policy;
        // standing at a stop: wait for the departure
        if let Some(arrived) = self.arrived_s {
            if self.next_stop + 1 == stops.len() {
                return Command::finished();
            }
            let stop = stops[self.next_stop];
            let depart = stop.depart_s.max(arrived + p.driver.min_dwell_s);
            if obs.time_s < depart - 1e-9 {
                return Command::hold_until(depart);
            }
            self.arrived_s = None;
            self.next_stop += 1;
            self.braking = false;
            self.coast_over = false;
        } else if self.at_rest_at_stop(obs) {
            self.arrived_s = Some(obs.time_s);
            return self.command(obs);
        }
        let stop_m = stops[self.next_stop].position_m;
        let d = (stop_m - obs.distance_m).max(0.0);
        let v = obs.speed_mps;
        let b = p.max_decel_mps2;
        let dt = self.step_s;
        if v > 0.0 && d <= AT_STOP_M && v <= CREEP_MPS.min(b * dt) {
            // at the stop and creeping: come to rest within this step
            return Command::drive(-v / dt, false);
        }
        let mut a = self.tracking_accel(obs, stop_m);
        if !self.braking && v > 0.0 {
            // would braking at b after this step (at the speed and position it leads to) be
            // too late?
            let v_next = v + a.max(0.0) * dt;
            let d_next = d - 0.5 * (v + v_next) * dt;
            self.braking = d_next <= 0.0 || v_next * v_next / (2.0 * d_next) >= b;
        }
        if self.braking && v > 0.0 {
            let a = if d > 1e-9 { -v * v / (2.0 * d) } else { -b };
            return Command::drive(a, false);
        }
        let envelope = self.cap_envelope(obs, stop_m);
        if v > envelope {
            a = a.min((envelope * envelope - v * v) / (2.0 * v * dt).max(1e-9));
        }
        let a = a.clamp(-b, p.max_accel_mps2);
        let in_zone = d > 0.0 && d <= p.coast_distance_m;
        if in_zone && v < p.driver.coast_min_speed_mps {
            self.coast_over = true;
        }
        let coasting = in_zone && !self.coast_over;
        if v <= 0.0 && a <= 0.0 {
            // at rest away from a stop with nothing to do: stay until the timetable moves on
            return Command::drive(0.0, false);
        }
        Command::drive(a, !coasting)
    }
}
