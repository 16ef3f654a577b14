//! A robust plan by sample average (docs/model.md §16.8, `optimize --robust`): the DP optimum
//! solved for a shortened time target T − δ, with the least margin δ whose open-loop plan is
//! late in at most ε of the training scenarios; then evaluated on fresh scenarios.
//!
//! ```text
//! δ* = min { δ ∈ [0, δ_max] : P̂_train(late | plan_DP(T − δ)) ≤ ε }
//! ```
//!
//! P̂_train is the fraction of late runs over N training scenarios (one seed, common random
//! numbers for every δ), so that it falls with δ run by run up to the DP's discreteness; δ* is
//! found by bisection to [`MARGIN_TOL_S`]. The evaluation uses another seed: scenarios the
//! margin was not chosen on. Sample-average approximation in the sense of Kleywegt, Shapiro &
//! Homem-de-Mello 2002 (SIAM J. Optim. 12(2):479-502), with the chance constraint estimated
//! by its sample frequency (Luedtke & Ahmed 2008, SIAM J. Optim. 19(2):674-699).

use crate::error::{check_range, Error, Result};
use crate::optimize::dp::{optimize_run, DpSettings};
use crate::strategy::Strategy;
use crate::track::Track;
use crate::vehicle::SemCar;

use super::{monte_carlo, Controller, McReport, McSettings, Scenario};

/// Resolution of the margin [s].
pub const MARGIN_TOL_S: f64 = 0.1;

/// Settings of the robust plan.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustSettings {
    /// Largest P(late) allowed, ε [-].
    pub epsilon: f64,
    /// Largest margin tried, δ_max [s].
    pub max_margin_s: f64,
    /// The training Monte Carlo (its seed and runs).
    pub train: McSettings,
    /// The evaluation Monte Carlo: another seed.
    pub eval: McSettings,
}

/// A robust plan and its evaluation.
#[derive(Debug, Clone)]
pub struct RobustPlan {
    /// The margin δ* [s].
    pub margin_s: f64,
    /// The plan (the optimiser's plan for T − δ*).
    pub strategy: Strategy,
    /// Its training report.
    pub train: McReport,
    /// Its report on fresh scenarios, and the nominal optimum's (δ = 0) on the same ones.
    pub eval: McReport,
    pub nominal_eval: McReport,
    /// Optimiser runs made (DP solves or GA runs).
    pub solves: usize,
}

/// The robust DP plan of `track` (see the module docs).
pub fn robust_dp_plan(
    car: &SemCar,
    track: &Track,
    dp: &DpSettings,
    scenario: &Scenario,
    rs: &RobustSettings,
) -> Result<RobustPlan> {
    let mut plan_for = |time_limit_s: f64| -> Result<Strategy> {
        let settings = DpSettings {
            time_limit_s: Some(time_limit_s),
            ..dp.clone()
        };
        Ok(optimize_run(car, track, &settings, &mut |_| {})?.strategy)
    };
    robust_plan(car, track, &mut plan_for, "robust-dp", scenario, rs)
}

/// The robust plan of any optimiser (see the module docs, with plan_DP replaced by
/// `plan_for`): `plan_for(T)` returns the optimiser's plan for the time limit T, and the
/// margin is bisected over T = T_limit − δ. The GA's robust plan is this with a GA run per δ.
pub fn robust_plan(
    car: &SemCar,
    track: &Track,
    plan_for: &mut dyn FnMut(f64) -> Result<Strategy>,
    name: &str,
    scenario: &Scenario,
    rs: &RobustSettings,
) -> Result<RobustPlan> {
    let c = "robust plan";
    check_range(c, "epsilon", rs.epsilon, 0.0, 1.0)?;
    let t_lim = track.time_limit_s().ok_or_else(|| {
        Error::Optimizer(format!("track `{}` has no time limit", track.meta.name))
    })?;
    check_range(c, "max_margin_s", rs.max_margin_s, 0.0, 0.9 * t_lim)?;
    if rs.train.seed == rs.eval.seed {
        return Err(Error::param(
            c,
            "eval.seed",
            rs.eval.seed as f64,
            "expected a seed other than the training one (fresh scenarios)",
        ));
    }
    let mut solves = 0;
    let mut solve = |margin_s: f64| -> Result<(Strategy, McReport)> {
        let strategy = plan_for(t_lim - margin_s)?;
        solves += 1;
        let plan = strategy.plan();
        let (_, rep) = monte_carlo(car, track, &Controller::Plan(&plan), scenario, &rs.train)?;
        Ok((strategy, rep))
    };
    let zero = solve(0.0)?;
    let mut best = if zero.1.p_late <= rs.epsilon {
        (0.0, zero.clone())
    } else {
        let top = solve(rs.max_margin_s)?;
        if top.1.p_late > rs.epsilon {
            return Err(Error::Optimizer(format!(
                "robust plan: even a margin of {} s leaves P(late) = {:.3} > ε = {} on the training scenarios",
                rs.max_margin_s, top.1.p_late, rs.epsilon
            )));
        }
        let (mut lo, mut hi) = (0.0, (rs.max_margin_s, top));
        while hi.0 - lo > MARGIN_TOL_S {
            let mid = 0.5 * (lo + hi.0);
            let r = solve(mid)?;
            if r.1.p_late <= rs.epsilon {
                hi = (mid, r);
            } else {
                lo = mid;
            }
        }
        hi
    };
    best.1 .0.name = format!("{name}-margin-{:.1}s", best.0);
    let (_, eval) = monte_carlo(
        car,
        track,
        &Controller::Plan(&best.1 .0.plan()),
        scenario,
        &rs.eval,
    )?;
    let (_, nominal_eval) = monte_carlo(
        car,
        track,
        &Controller::Plan(&zero.0.plan()),
        scenario,
        &rs.eval,
    )?;
    Ok(RobustPlan {
        margin_s: best.0,
        strategy: best.1 .0,
        train: best.1 .1,
        eval,
        nominal_eval,
        solves,
    })
}
