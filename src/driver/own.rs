//! The driver's own strategy (study test C): a heuristic human pulse-and-glide driver who
//! knows the lap length and the time limit, reads the speedometer, and has no plan
//! (docs/model.md §16.4).
//!
//! Every decision period the driver reads the speed of τ seconds ago (the run's reaction
//! time, [`super::human`]) and compares it with a band around a target speed:
//!
//! ```text
//! v_need   = (L − s) / (T − t)                       the average still needed
//! v_target = max(L / T, v_need) · (1 + m)            catch-up: the band rises when late
//! band     = [v_target·(1 − b), v_target·(1 + b)]
//! ```
//!
//! Below the band the driver starts a pulse, above it the pulse ends (a glide). A pulse has a
//! human shape: the throttle ramps up over r seconds to a level h·(1 + ε) (ε: the throttle
//! error of [`super::human`], drawn per pulse), and back down over r at the end; when late
//! (v_need > (1 + m)·L/T: behind the driver's own target) the level is full throttle. The heuristic's parameters ([`OwnParams`]) are
//! assumptions that describe a plausible practised driver, documented with their reasons in
//! docs/model.md §16.4, not fitted to any energy result.

use std::collections::VecDeque;

use rand_chacha::ChaCha8Rng;

use crate::error::{check_range, Result};
use crate::sim::closed_loop::{Observation, ThrottleSource};
use crate::strategy::Segment;

use super::human::HumanParams;

/// Parameters of the own-strategy heuristic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OwnParams {
    /// Margin m of the target above the needed average [-].
    pub margin: f64,
    /// Half-width b of the speed band, relative to the target [-].
    pub band_rel: f64,
    /// Pulse level h [-].
    pub level: f64,
    /// Ramp time r of a pulse's rise and fall [s].
    pub ramp_s: f64,
}

impl Default for OwnParams {
    fn default() -> Self {
        OwnParams {
            margin: 0.03,
            band_rel: 0.15,
            level: 0.8,
            ramp_s: 0.6,
        }
    }
}

impl OwnParams {
    /// Checks every parameter; errors name the key.
    pub fn validate(&self) -> Result<()> {
        let c = "own-strategy driver";
        check_range(c, "margin", self.margin, 0.0, 0.5)?;
        check_range(c, "band_rel", self.band_rel, 0.0, 0.5)?;
        check_range(c, "level", self.level, 0.05, 1.0)?;
        check_range(c, "ramp_s", self.ramp_s, 0.0, 10.0)
    }
}

/// The own-strategy driver on a run of `run_m` metres within `time_limit_s`.
#[derive(Debug)]
pub struct OwnStrategy {
    p: OwnParams,
    human: HumanParams,
    rng: ChaCha8Rng,
    run_m: f64,
    time_limit_s: f64,
    period_s: f64,
    reaction_s: f64,
    /// Speeds read (time [s], speed [m/s]), oldest first.
    speeds: VecDeque<(f64, f64)>,
    /// Pulsing, with the level of this pulse, and the throttle now.
    pulsing: bool,
    level: f64,
    throttle: f64,
    last: Option<(Observation, Segment)>,
}

impl OwnStrategy {
    /// The driver with this run's reaction time drawn from `rng`.
    pub fn new(
        p: OwnParams,
        human: HumanParams,
        run_m: f64,
        time_limit_s: f64,
        period_s: f64,
        mut rng: ChaCha8Rng,
    ) -> Self {
        let reaction_s = human.reaction_s(&mut rng);
        OwnStrategy {
            p,
            human,
            rng,
            run_m,
            time_limit_s,
            period_s,
            reaction_s,
            speeds: VecDeque::new(),
            pulsing: false,
            level: 0.0,
            throttle: 0.0,
            last: None,
        }
    }

    /// The speed the driver reads now: the one of τ ago (the first reading before that).
    fn seen_speed(&mut self, t: f64) -> f64 {
        let when = t - self.reaction_s + 1e-9;
        while self.speeds.len() > 1 && self.speeds[1].0 <= when {
            self.speeds.pop_front();
        }
        self.speeds.front().map_or(0.0, |s| s.1)
    }

    fn decide(&mut self, obs: &Observation) -> f64 {
        self.speeds.push_back((obs.time_s, obs.speed_mps));
        let v = self.seen_speed(obs.time_s);
        let v_avg = self.run_m / self.time_limit_s;
        let left_s = self.time_limit_s - obs.time_s;
        let v_need = if left_s > 0.0 {
            (self.run_m - obs.distance_m).max(0.0) / left_s
        } else {
            f64::INFINITY
        };
        let target = v_avg.max(v_need).min(1e3) * (1.0 + self.p.margin);
        // late: behind the driver's own target, not merely behind a constant average (every
        // standing start is behind that)
        let late = v_need > v_avg * (1.0 + self.p.margin);
        let (lo, hi) = (
            target * (1.0 - self.p.band_rel),
            target * (1.0 + self.p.band_rel),
        );
        if !self.pulsing && v < lo {
            self.pulsing = true;
            self.level = self.human.held_throttle(self.p.level, &mut self.rng);
        } else if self.pulsing && v > hi {
            self.pulsing = false;
        }
        if self.pulsing && late {
            self.level = 1.0;
        }
        let step = if self.p.ramp_s > 0.0 {
            self.period_s / self.p.ramp_s
        } else {
            1.0
        };
        self.throttle = if self.pulsing {
            (self.throttle + step).min(self.level)
        } else {
            (self.throttle - step).max(0.0)
        };
        self.throttle
    }
}

impl ThrottleSource for OwnStrategy {
    fn segment(&mut self, obs: &Observation, _tol_m: f64) -> Segment {
        if let Some((o, seg)) = self.last {
            if o == *obs {
                return seg;
            }
        }
        let h = self.decide(obs);
        let seg = Segment::hold(h, obs.time_s + self.period_s, f64::INFINITY);
        self.last = Some((*obs, seg));
        seg
    }

    fn can_move_from_rest(&self, obs: &Observation) -> bool {
        obs.distance_m < self.run_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robust::draw::{rng, Stream};

    fn obs(t: f64, s: f64, v: f64) -> Observation {
        Observation {
            time_s: t,
            distance_m: s,
            speed_mps: v,
            engaged: true,
            rotor_rad_s: 0.0,
            soc: 1.0,
            v_rc: 0.0,
        }
    }

    #[test]
    fn pulses_below_the_band_glides_above_it_and_goes_full_when_late() {
        let human = HumanParams::exact();
        let p = OwnParams::default();
        let mut d = OwnStrategy::new(p, human, 1000.0, 100.0, 0.2, rng(1, 0, Stream::Driver));
        // slow at the start: a pulse that ramps up by Δt/r per decision
        let h1 = d.segment(&obs(0.0, 0.0, 5.0), 1e-6).throttle(0.0, 0.0);
        assert!((h1 - 0.2 / 0.6).abs() < 1e-12, "{h1}");
        // fast: the pulse ends and the throttle ramps down
        let h2 = d.segment(&obs(0.2, 1.0, 13.0), 1e-6).throttle(0.2, 1.0);
        assert!(h2 < h1 && h2 >= 0.0, "{h2}");
        // late (900 m to go in 50 s, 18 m/s needed): full throttle
        let mut h = 0.0;
        for i in 0..10 {
            let t = 50.0 + 0.2 * i as f64;
            h = d.segment(&obs(t, 100.0, 12.0), 1e-6).throttle(t, 100.0);
        }
        assert_eq!(h, 1.0);
    }
}
