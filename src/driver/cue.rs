//! The cue follower (study test B): the dashboard shows the plan's throttle and the driver
//! follows it by hand (docs/model.md §16.3).
//!
//! Every decision period Δt_d (the twin's step, 0.2 s) the dashboard shows the cue
//! c(t) = Q(h_plan(t, s + e_s)): the throttle of the source (a plan, or a policy's decision
//! at the current state) at the position the dashboard believes the car is at, s + e_s
//! (e_s: the lap's cue position error), rounded to the display step q (Q). The driver acts
//! on the cue of τ seconds ago (τ: the run's reaction time) and holds
//!
//! ```text
//! h(t) = c(t − τ)·(1 + ε_i)      ε_i ~ N(0, σ_h²), drawn anew at every change of the cue
//! ```
//!
//! (0 stays 0), clamped to [0, 1]. The parameters and their sources are in
//! [`super::human`]; with all of them zero the driver is the source itself.

use std::collections::VecDeque;

use rand_chacha::ChaCha8Rng;

use crate::sim::closed_loop::{Observation, ThrottleSource};
use crate::strategy::Segment;

use super::human::HumanParams;

/// The cue follower around a throttle source `S`.
#[derive(Debug)]
pub struct CueFollower<S> {
    inner: S,
    human: HumanParams,
    rng: ChaCha8Rng,
    /// This run's reaction time τ [s] and cue position error e_s [m].
    reaction_s: f64,
    cue_offset_m: f64,
    /// Decision period [s].
    period_s: f64,
    /// Cues shown (time [s], cue), oldest first.
    shown: VecDeque<(f64, f64)>,
    /// The cue being acted on and the throttle held for it.
    acting_cue: f64,
    held: f64,
    /// The last decision: its state and segment (asked again at the same state).
    last: Option<(Observation, Segment)>,
}

impl<S: ThrottleSource> CueFollower<S> {
    /// A cue follower of `inner` deciding every `period_s`, with this run's reaction time
    /// and cue offset drawn from `rng` (which then draws the throttle errors).
    pub fn new(inner: S, human: HumanParams, period_s: f64, mut rng: ChaCha8Rng) -> Self {
        let reaction_s = human.reaction_s(&mut rng);
        let cue_offset_m = human.cue_offset_m(&mut rng);
        CueFollower {
            inner,
            human,
            rng,
            reaction_s,
            cue_offset_m,
            period_s,
            shown: VecDeque::new(),
            acting_cue: 0.0,
            held: 0.0,
            last: None,
        }
    }

    /// This run's reaction time [s].
    pub fn reaction_s(&self) -> f64 {
        self.reaction_s
    }

    fn cue_obs(&self, obs: &Observation) -> Observation {
        Observation {
            distance_m: obs.distance_m + self.cue_offset_m,
            ..*obs
        }
    }

    /// The cue shown τ ago (0 before the first).
    fn seen_cue(&mut self, t: f64) -> f64 {
        let when = t - self.reaction_s + 1e-9;
        while self.shown.len() > 1 && self.shown[1].0 <= when {
            self.shown.pop_front();
        }
        match self.shown.front() {
            Some(&(t0, c)) if t0 <= when => c,
            _ => 0.0,
        }
    }
}

impl<S: ThrottleSource> ThrottleSource for CueFollower<S> {
    fn segment(&mut self, obs: &Observation, tol_m: f64) -> Segment {
        if let Some((o, seg)) = self.last {
            if o == *obs {
                return seg;
            }
        }
        let o = self.cue_obs(obs);
        let raw = self
            .inner
            .segment(&o, tol_m)
            .throttle(o.time_s, o.distance_m);
        let cue = self.human.quantise(raw);
        self.shown.push_back((obs.time_s, cue));
        let seen = self.seen_cue(obs.time_s);
        if seen != self.acting_cue || self.last.is_none() {
            self.acting_cue = seen;
            self.held = self.human.held_throttle(seen, &mut self.rng);
        }
        let seg = Segment::hold(self.held, obs.time_s + self.period_s, f64::INFINITY);
        self.last = Some((*obs, seg));
        seg
    }

    fn can_move_from_rest(&self, obs: &Observation) -> bool {
        self.held > 0.0
            || self.shown.iter().any(|&(_, c)| c > 0.0)
            || self.inner.can_move_from_rest(&self.cue_obs(obs))
    }

    fn speed_cap_mps(&mut self, obs: &Observation) -> Option<f64> {
        let o = self.cue_obs(obs);
        self.inner.speed_cap_mps(&o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robust::draw::{rng, Stream};
    use crate::strategy::{ThrottlePlan, ThrottleRunner};

    fn at(t: f64) -> Observation {
        Observation {
            time_s: t,
            distance_m: 0.0,
            speed_mps: 0.0,
            engaged: true,
            rotor_rad_s: 0.0,
            soc: 1.0,
            v_rc: 0.0,
        }
    }

    #[test]
    fn the_cue_is_quantised_and_followed_a_reaction_time_later() {
        // the plan steps from 0 to 0.43 at t = 1 s
        let plan =
            ThrottlePlan::TimePoints(vec![(0.0, 0.0), (1.0, 0.0), (1.0, 0.43), (20.0, 0.43)]);
        let human = HumanParams {
            throttle_error_sd: 0.0,
            ..HumanParams::default()
        };
        let mut d = CueFollower::new(
            ThrottleRunner::new(&plan),
            human,
            0.2,
            rng(3, 0, Stream::Driver),
        );
        let tau = d.reaction_s();
        assert!(tau > 0.2 && tau < 5.0, "{tau}");
        let mut first_on = None;
        for i in 0..60 {
            let t = 0.2 * i as f64;
            let h = d.segment(&at(t), 1e-6).throttle(t, 0.0);
            if h > 0.0 && first_on.is_none() {
                first_on = Some(t);
                // shown in steps of 0.1
                assert!((h - 0.4).abs() < 1e-12, "{h}");
            }
        }
        // acted on at the first decision at least τ after the cue
        let on = first_on.unwrap();
        assert!(
            on >= 1.0 + tau - 1e-9 && on < 1.0 + tau + 0.2 + 1e-9,
            "{on} vs τ = {tau}"
        );
    }
}
