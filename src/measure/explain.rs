//! The measurement loop as one step-by-step explanation: diagnose the model on the training
//! trips, fit the top effect (jointly with those already found, [`calibrate`]), and repeat
//! until nothing is significant, a fit is physically implausible, or a step no longer lowers
//! the error (the held-out error when there are test trips, else the training error).
//! Effects are selected and fitted on the training trips only.

use serde::Serialize;

use crate::effects::by_name;
use crate::error::Result;
use crate::measure::calibrate::{calibrate, default_choice, Fitted};
use crate::measure::compare::{compare, Overall};
use crate::measure::diagnose::DiagnoseSettings;
use crate::measure::model::Model;
use crate::measure::trip::Trip;

/// One accepted step.
#[derive(Debug, Clone, Serialize)]
pub struct Step {
    /// The effect added at this step.
    pub effect: String,
    /// Every fitted parameter after the step (the earlier effects refitted with it).
    pub fitted: Vec<Fitted>,
    pub train: Overall,
    pub test: Option<Overall>,
    pub warnings: Vec<String>,
}

/// The explanation: the starting errors, the accepted steps, and why it stopped.
#[derive(Debug, Clone, Serialize)]
pub struct Explanation {
    pub start_train: Overall,
    pub start_test: Option<Overall>,
    pub steps: Vec<Step>,
    pub stopped: String,
    /// The model after the last accepted step.
    #[serde(skip)]
    pub model: Model,
}

/// Runs the loop for at most `max_steps` steps.
pub fn explain(
    model: &Model,
    train: &[Trip],
    test: &[Trip],
    settings: &DiagnoseSettings,
    max_steps: usize,
) -> Result<Explanation> {
    let score =
        |m: &Model, trips: &[Trip]| (!trips.is_empty()).then(|| compare(m, trips, 1e9).overall);
    let mut m = model.clone();
    let start_train = compare(&m, train, 1e9).overall;
    let start_test = score(&m, test);
    let mut steps = Vec::new();
    let mut stopped = format!("stopped after the maximum of {max_steps} steps");
    for _ in 0..max_steps {
        let name = match default_choice(&m, train, settings) {
            Ok(n) => n,
            Err(verdict) => {
                stopped = verdict;
                break;
            }
        };
        let effect = by_name(&name)?;
        let cal = calibrate(&m, &[effect], train, test, settings.window_s)?;
        if cal.rejected.contains(&name) {
            stopped =
                format!("`{name}` was named, but its fit is physically implausible: not added");
            break;
        }
        let (before, after) = match (cal.test_before, cal.test_after) {
            (Some(b), Some(a)) => (b, a),
            _ => (cal.before, cal.after),
        };
        let which = if cal.test_after.is_some() {
            "held-out"
        } else {
            "training"
        };
        if after.mean_abs_trip_error_pct >= before.mean_abs_trip_error_pct {
            stopped = format!(
                "`{name}` was named, but adding it does not lower the {which} error ({:.2} % → {:.2} %): not added",
                before.mean_abs_trip_error_pct, after.mean_abs_trip_error_pct
            );
            break;
        }
        steps.push(Step {
            effect: name,
            fitted: cal.fitted.clone(),
            train: cal.after,
            test: cal.test_after,
            warnings: cal.warnings.clone(),
        });
        m = cal.calibrated;
    }
    Ok(Explanation {
        start_train,
        start_test,
        steps,
        stopped,
        model: m,
    })
}
