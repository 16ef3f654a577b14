//! Leave-one-log-out cross-validation of the forward fit (`calibrate --mode forward --cv
//! loo`): for every log, the SEM car is fitted on the other logs alone
//! ([`crate::measure::forward_fit`]) and the held-out log is driven by its logged throttle
//! through both the car as given and the car fitted without it. The held-out figures are what
//! a team can expect of the fitted twin on a session it was not fitted to: the speed RMSE and
//! the energy error of each piece (Stone 1974, *JRSS B* 36, 111–147).

use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::measure::forward::{forward_compare_with, ForwardComparison};
use crate::measure::forward_fit::{
    fit_forward, ForwardFitProblem, ForwardFitSettings, ForwardParam, Loss,
};
use crate::measure::lap_compare::Scoring;
use crate::measure::telemetry::Telemetry;
use crate::vehicle::{SemCar, SemCarParams};

/// One held-out log.
#[derive(Debug, Clone, Serialize)]
pub struct HeldOutLog {
    /// The log's name.
    pub log: String,
    /// The parameters the fit on the other logs wrote, with their values.
    pub written: Vec<(&'static str, f64)>,
    /// The log's pieces driven through the car as given.
    pub before: Vec<ForwardComparison>,
    /// The same pieces driven through the car fitted on the other logs.
    pub after: Vec<ForwardComparison>,
}

/// The cross-validation and its means over the held-out pieces.
#[derive(Debug, Clone, Serialize)]
pub struct ForwardCrossValidation {
    pub logs: Vec<HeldOutLog>,
    /// Mean speed RMSE of the held-out pieces, car as given and fitted on the others [m/s].
    pub mean_speed_rmse_before_mps: f64,
    pub mean_speed_rmse_after_mps: f64,
    /// Mean |energy error| of the held-out pieces that are scored [%] (`None` when none is).
    pub mean_abs_energy_error_before_pct: Option<f64>,
    pub mean_abs_energy_error_after_pct: Option<f64>,
}

/// Mean of the speed RMSE, and of |energy error| over the scored pieces.
fn means(rows: &[&ForwardComparison]) -> (f64, Option<f64>) {
    let n = rows.len().max(1) as f64;
    let rmse = rows.iter().map(|r| r.speed_rmse_mps).sum::<f64>() / n;
    let scored: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.score.energy_error_pct)
        .map(f64::abs)
        .collect();
    let energy = (!scored.is_empty()).then(|| scored.iter().sum::<f64>() / scored.len() as f64);
    (rmse, energy)
}

/// Fits `params` of `base` on every log but one, for each log in turn, and drives the
/// held-out log through the car as given and the car so fitted. Needs at least two logs.
pub fn forward_leave_one_out(
    base: &SemCarParams,
    params: &[ForwardParam],
    logs: &[Telemetry],
    loss: Loss,
    scoring: &Scoring,
) -> Result<ForwardCrossValidation> {
    if logs.len() < 2 {
        return Err(Error::Simulation(format!(
            "leave-one-log-out needs at least two logs, {} given: every log is fitted on the \
             others",
            logs.len()
        )));
    }
    let given = SemCar::new(base.clone(), "the car as given")?;
    let folds: Vec<HeldOutLog> = (0..logs.len())
        .into_par_iter()
        .map(|i| {
            let others: Vec<Telemetry> = logs
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, t)| t.clone())
                .collect();
            let problem = ForwardFitProblem::new(base, params, &others)?.with_loss(loss);
            let fit = fit_forward(&problem, &ForwardFitSettings::default());
            let fitted = SemCar::new(fit.car.clone(), "fitted on the other logs")?;
            Ok(HeldOutLog {
                log: logs[i].name.clone(),
                written: fit
                    .params
                    .iter()
                    .filter(|p| p.written)
                    .map(|p| (p.name, p.value))
                    .collect(),
                before: forward_compare_with(&given, &logs[i], None, scoring)?,
                after: forward_compare_with(&fitted, &logs[i], None, scoring)?,
            })
        })
        .collect::<Result<_>>()?;
    let all = |f: fn(&HeldOutLog) -> &Vec<ForwardComparison>| -> Vec<&ForwardComparison> {
        folds.iter().flat_map(|l| f(l).iter()).collect()
    };
    let (rmse_before, energy_before) = means(&all(|l| &l.before));
    let (rmse_after, energy_after) = means(&all(|l| &l.after));
    Ok(ForwardCrossValidation {
        logs: folds,
        mean_speed_rmse_before_mps: rmse_before,
        mean_speed_rmse_after_mps: rmse_after,
        mean_abs_energy_error_before_pct: energy_before,
        mean_abs_energy_error_after_pct: energy_after,
    })
}
