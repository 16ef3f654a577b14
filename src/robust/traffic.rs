//! Traffic on the track (docs/model.md §16.6): slower cars at constant speeds, with an
//! overtaking rule, and stopped cars under yellow flags, as a wrapper around the ego car's
//! throttle source ([`InTraffic`]).
//!
//! **Rules**, at every step of the forward twin (positions along the driven run):
//!
//! - A slower car i is at x_i(t) = x_i,0 + v_i·t. Behind it the ego car's speed is capped
//!   by the braking envelope to the following gap g: v ≤ √(v_i² + 2·a_b·max(x_i − s − g, 0)).
//! - A pass may start when the ego car is within g + 10 m of the car, outside every
//!   yellow-flag zone, and the track ahead is straight (every radius ≥ R_min) and free of
//!   yellow-flag zones for the distance the pass takes, max(v, v_i)·T_pass + 2·g. The driver
//!   then gives full throttle until the ego car is g ahead of the car. A pass that reaches a
//!   yellow-flag zone, or has not succeeded after 3·T_pass, is given up: the ego car drops
//!   back behind the car (capped at its speed until it is g behind).
//! - A yellow flag at a stopped car p: from p − d_before to p + d_after the speed is capped
//!   at v_y (and approached on the braking envelope), and no pass may start or run. While
//!   the stopped car is recovered, it blocks the line for b seconds from the moment the ego
//!   car enters the zone: the ego car is capped by the envelope to rest at p − g, and waits.
//! - A capped car does not push against its cap: the driver lifts (throttle 0) within
//!   0.1 m/s of it, and the wheels are braked to the cap at the end of the step
//!   ([`ThrottleSource::speed_cap_mps`]: the energy is booked as brake loss). A car slowed
//!   below a third of the needed average with no throttle from its source and no cap is
//!   restarted at throttle 0.6 (an open-loop plan would otherwise stall after a traffic
//!   stop).
//!
//! The envelope v_cap(s) = √(v_L² + 2·a_b·d) is the constant-deceleration stopping law.

use crate::sim::closed_loop::{Observation, ThrottleSource};
use crate::strategy::Segment;
use crate::track::Track;

/// A slower car.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlowCar {
    /// Position at the start of the run [m].
    pub start_m: f64,
    /// Constant speed [m/s].
    pub speed_mps: f64,
}

/// A stopped car under a yellow flag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YellowFlag {
    /// Position of the stopped car [m].
    pub position_m: f64,
    /// Zone before and after it [m].
    pub before_m: f64,
    pub after_m: f64,
    /// Speed limit in the zone [m/s].
    pub speed_mps: f64,
    /// Time the car blocks the line from the ego car's entry into the zone [s].
    pub block_s: f64,
}

impl YellowFlag {
    fn contains(&self, s: f64) -> bool {
        s >= self.position_m - self.before_m && s <= self.position_m + self.after_m
    }
}

/// One traffic scenario of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Traffic {
    pub cars: Vec<SlowCar>,
    pub flags: Vec<YellowFlag>,
    /// Smallest radius where a pass may be made [m].
    pub min_radius_m: f64,
    /// Time a pass takes [s].
    pub pass_s: f64,
    /// Following gap [m].
    pub gap_m: f64,
    /// Braking deceleration [m/s²].
    pub decel_mps2: f64,
}

impl Traffic {
    /// No traffic.
    pub fn none() -> Self {
        Traffic {
            cars: Vec::new(),
            flags: Vec::new(),
            min_radius_m: 50.0,
            pass_s: 4.0,
            gap_m: 5.0,
            decel_mps2: 1.5,
        }
    }

    /// Whether there is nothing on the track.
    pub fn is_empty(&self) -> bool {
        self.cars.is_empty() && self.flags.is_empty()
    }
}

/// What the traffic did to a run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrafficLog {
    /// Passes made.
    pub passes: usize,
    /// Yellow-flag zones entered.
    pub flags: usize,
    /// Time spent at rest behind a blocking car [s].
    pub blocked_s: f64,
    /// Passes given up (a yellow-flag zone reached, or too long).
    pub aborted: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum CarState {
    Ahead,
    /// Being passed since this time [s].
    Passing(f64),
    Passed,
}

impl CarState {
    fn passing(&self) -> bool {
        matches!(self, CarState::Passing(_))
    }
}

/// A pass not done after this many times its duration is given up [-].
const PASS_TIMEOUT: f64 = 3.0;

/// Lifting margin below a cap [m/s].
const LIFT_MPS: f64 = 0.1;
/// Distance behind a car from which a pass may start, beyond the gap [m].
const PASS_REACH_M: f64 = 10.0;
/// Restart rule: speed fraction of the needed average, and throttle.
const RESTART_FRACTION: f64 = 1.0 / 3.0;
const RESTART_THROTTLE: f64 = 0.6;

/// The ego car's throttle source `S` in traffic.
#[derive(Debug)]
pub struct InTraffic<'t, S> {
    inner: S,
    traffic: &'t Traffic,
    /// Straight track ahead of each metre [m].
    straight_m: Vec<f64>,
    restart_mps: f64,
    cars: Vec<CarState>,
    entered_s: Vec<Option<f64>>,
    last: Option<(Observation, Segment)>,
    last_t: f64,
    pub log: TrafficLog,
}

impl<'t, S: ThrottleSource> InTraffic<'t, S> {
    /// `inner` on `track` (the line driven) in `traffic`, on a run needing the average
    /// speed `needed_mps`.
    pub fn new(inner: S, track: &Track, traffic: &'t Traffic, needed_mps: f64) -> Self {
        let run = track.run_distance_m();
        let n = run.ceil() as usize + 1;
        let k_max = 1.0 / traffic.min_radius_m;
        let mut straight_m = vec![0.0; n + 1];
        for i in (0..n).rev() {
            straight_m[i] = if track.at(i as f64).curvature_1pm.abs() < k_max {
                straight_m[i + 1] + 1.0
            } else {
                0.0
            };
        }
        InTraffic {
            inner,
            traffic,
            straight_m,
            restart_mps: RESTART_FRACTION * needed_mps,
            cars: vec![CarState::Ahead; traffic.cars.len()],
            entered_s: vec![None; traffic.flags.len()],
            last: None,
            last_t: 0.0,
            log: TrafficLog::default(),
        }
    }

    fn car_at(&self, i: usize, t: f64) -> f64 {
        let c = &self.traffic.cars[i];
        c.start_m + c.speed_mps * t
    }

    fn envelope(&self, v_to: f64, d: f64) -> f64 {
        (v_to * v_to + 2.0 * self.traffic.decel_mps2 * d.max(0.0)).sqrt()
    }

    /// The speed cap at `obs` from the cars not being passed and the flags.
    fn cap(&self, obs: &Observation) -> f64 {
        let (s, t, g) = (obs.distance_m, obs.time_s, self.traffic.gap_m);
        let mut cap = f64::INFINITY;
        for (i, c) in self.traffic.cars.iter().enumerate() {
            if self.cars[i] == CarState::Ahead {
                cap = cap.min(self.envelope(c.speed_mps, self.car_at(i, t) - s - g));
            }
        }
        for (j, f) in self.traffic.flags.iter().enumerate() {
            let entry = f.position_m - f.before_m;
            if s <= f.position_m + f.after_m {
                cap = cap.min(self.envelope(f.speed_mps, entry - s));
            }
            let blocked = self.entered_s[j].is_none_or(|t0| t < t0 + f.block_s);
            let stop = f.position_m - g;
            // up to the stopped car itself: a step may end a little past the stop point
            if blocked && f.block_s > 0.0 && s <= f.position_m {
                cap = cap.min(self.envelope(0.0, stop - s));
            }
        }
        cap
    }

    fn zone_free(&self, a: f64, b: f64) -> bool {
        self.traffic
            .flags
            .iter()
            .all(|f| b < f.position_m - f.before_m || a > f.position_m + f.after_m)
    }

    fn update(&mut self, obs: &Observation) {
        let (s, t, v, g) = (
            obs.distance_m,
            obs.time_s,
            obs.speed_mps,
            self.traffic.gap_m,
        );
        let dt = (t - self.last_t).max(0.0);
        self.last_t = t;
        for j in 0..self.traffic.flags.len() {
            if self.entered_s[j].is_none() && self.traffic.flags[j].contains(s) {
                self.entered_s[j] = Some(t);
                self.log.flags += 1;
            }
        }
        if v <= 0.0 && self.cap(obs) <= LIFT_MPS {
            self.log.blocked_s += dt;
        }
        let passing = self.cars.iter().any(CarState::passing);
        let in_zone = self.traffic.flags.iter().any(|f| f.contains(s));
        for i in 0..self.cars.len() {
            let x = self.car_at(i, t);
            match self.cars[i] {
                CarState::Passing(_) | CarState::Ahead if s > x + g => {
                    self.cars[i] = CarState::Passed
                }
                CarState::Passing(t0) if in_zone || t - t0 > PASS_TIMEOUT * self.traffic.pass_s => {
                    self.cars[i] = CarState::Ahead;
                    self.log.aborted += 1;
                }
                CarState::Ahead if !passing && !in_zone && x - s <= g + PASS_REACH_M => {
                    let need =
                        v.max(self.traffic.cars[i].speed_mps) * self.traffic.pass_s + 2.0 * g;
                    let k = (s.max(0.0) as usize).min(self.straight_m.len() - 1);
                    if self.straight_m[k] >= need && self.zone_free(s, s + need) {
                        self.cars[i] = CarState::Passing(t);
                        self.log.passes += 1;
                        return;
                    }
                }
                _ => {}
            }
        }
    }
}

impl<S: ThrottleSource> ThrottleSource for InTraffic<'_, S> {
    fn segment(&mut self, obs: &Observation, tol_m: f64) -> Segment {
        if let Some((o, seg)) = self.last {
            if o == *obs {
                return seg;
            }
        }
        let seg = self.inner.segment(obs, tol_m);
        if self.traffic.is_empty() {
            self.last = Some((*obs, seg));
            return seg;
        }
        self.update(obs);
        let cap = self.cap(obs);
        let own = seg.throttle(obs.time_s, obs.distance_m);
        // at a cap the driver lifts, passing or not: the motor never pushes against the brake
        let h = if obs.speed_mps >= cap - LIFT_MPS {
            Some(0.0)
        } else if self.cars.iter().any(CarState::passing) {
            Some(1.0)
        } else if own <= 0.0 && obs.speed_mps < self.restart_mps && cap > self.restart_mps {
            Some(RESTART_THROTTLE)
        } else {
            None
        };
        let out = match h {
            Some(h) => Segment::hold(h, seg.t_end, seg.s_end),
            None => seg,
        };
        self.last = Some((*obs, out));
        out
    }

    fn can_move_from_rest(&self, obs: &Observation) -> bool {
        !self.traffic.is_empty() || self.inner.can_move_from_rest(obs)
    }

    fn speed_cap_mps(&mut self, obs: &Observation) -> Option<f64> {
        if self.traffic.is_empty() {
            return self.inner.speed_cap_mps(obs);
        }
        let cap = self.cap(obs);
        cap.is_finite().then_some(cap)
    }
}
