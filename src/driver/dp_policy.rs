//! The closed-loop DP policy (docs/model.md §16.5): the throttle comes from the car's
//! current state through the DP's value function, not from the clock or the position alone.
//!
//! At every stage start s_k the driver observes (s, v, rotor mode, battery) and applies
//! u = argmin_u [E_k(v, u) + λ·T_k(v, u) + V_{k+1}(v′)] ([`Policy::control`], the rule the DP's
//! own forward pass follows), held to the next stage start. A car pushed off the optimal path
//! is then driven optimally from where it is.
//!
//! **Time feedback.** One λ trades energy against time at a fixed rate, so a car that lost
//! time in traffic is not hurried: the lap would end late. With a family of policies for
//! λ_0 < λ_1 < … (the DP's λ* times [`crate::optimize::dp::DpSettings::family_multipliers`], on
//! the same tables), the driver estimates the time to go of each from the value function by
//! the envelope theorem, T(λ) = ∂V/∂λ, as the secant
//!
//! ```text
//! T̂_j = (V_{j+1}(k, v) − V_j(k, v)) / (λ_{j+1} − λ_j)     (the last j: the secant to j − 1)
//! ```
//!
//! and drives the least λ_j whose T̂_j fits in the time left, T_limit − t (the largest λ when
//! none does). V is concave in λ, so T̂_j lies between T(λ_j) and T(λ_{j+1}). A family of one
//! policy is the plain fixed-λ policy.

use crate::optimize::dp::{BatteryState, Policy, StageModel};
use crate::sim::closed_loop::{Observation, ThrottleSource};
use crate::strategy::Segment;

/// The closed-loop DP driver.
#[derive(Debug)]
pub struct PolicyDriver<'a> {
    model: StageModel<'a>,
    /// Policies, λ ascending (at least one).
    policies: &'a [Policy],
    time_limit_s: f64,
    last: Option<(Observation, Segment)>,
    /// Decisions taken under each policy.
    pub decisions: Vec<usize>,
}

impl<'a> PolicyDriver<'a> {
    /// The driver of `policies` (λ ascending, at least one) with the stage model they were
    /// solved on, to finish within `time_limit_s`.
    pub fn new(model: StageModel<'a>, policies: &'a [Policy], time_limit_s: f64) -> Self {
        PolicyDriver {
            model,
            policies,
            time_limit_s,
            last: None,
            decisions: vec![0; policies.len()],
        }
    }

    fn pick(&self, k: usize, v: f64, coasting: bool, left_s: f64) -> usize {
        pick(self.policies, k, v, coasting, left_s).0
    }
}

/// The least λ_j of `policies` whose estimated time to go T̂_j from stage `k`, speed `v`
/// fits in `left_s` (the largest λ when none does), with T̂_j (see the module docs).
pub fn pick(policies: &[Policy], k: usize, v: f64, coasting: bool, left_s: f64) -> (usize, f64) {
    let n = policies.len();
    let secant = |j: usize| {
        let (a, b) = if j + 1 < n { (j, j + 1) } else { (j - 1, j) };
        let (pa, pb) = (&policies[a], &policies[b]);
        (pb.value_at(k, v, coasting) - pa.value_at(k, v, coasting))
            / (pb.lambda_j_per_s - pa.lambda_j_per_s)
    };
    if n < 2 {
        return (0, f64::NAN);
    }
    for j in 0..n {
        let t_hat = secant(j);
        if t_hat.is_finite() && t_hat <= left_s {
            return (j, t_hat);
        }
    }
    (n - 1, secant(n - 1))
}

impl ThrottleSource for PolicyDriver<'_> {
    fn segment(&mut self, obs: &Observation, tol_m: f64) -> Segment {
        if let Some((o, seg)) = self.last {
            if o == *obs {
                return seg;
            }
        }
        let base = &self.policies[0];
        let k = base.stage_at(obs.distance_m + tol_m);
        let ds = base.value.grid().ds_m;
        let coasting = !obs.engaged;
        let b = BatteryState {
            soc: obs.soc,
            v_rc: obs.v_rc,
        };
        let j = self.pick(k, obs.speed_mps, coasting, self.time_limit_s - obs.time_s);
        let s_k = k as f64 * ds;
        // the chosen policy first, then the others: a state off one value function's
        // reachable set may be on another's
        let order = std::iter::once(j).chain((0..self.policies.len()).filter(|&i| i != j));
        let mut h = None;
        for i in order {
            if let Some(st) = self.policies[i].control(&self.model, s_k, obs.speed_mps, coasting, b)
            {
                self.decisions[i] += 1;
                h = Some(st.control.throttle());
                break;
            }
        }
        // no control keeps any policy's run feasible: too fast for the grid → coast,
        // otherwise drive as hard as the car can to get back onto it
        let h = h.unwrap_or(if obs.speed_mps > base.value.grid().max_speed_mps() {
            0.0
        } else {
            1.0
        });
        let seg = Segment::hold(h, f64::INFINITY, (k + 1) as f64 * ds);
        self.last = Some((*obs, seg));
        seg
    }

    fn can_move_from_rest(&self, _obs: &Observation) -> bool {
        true
    }
}
