//! The measurement loop as one step-by-step explanation: diagnose the model on the training
//! trips, fit the top effect (jointly with those already found, [`calibrate`]), and repeat
//! until nothing is significant, a fit is physically implausible, or a step no longer lowers
//! the error (the held-out error when there are test trips, else the training error; an
//! effect of the voltage channel, which changes no modelled energy, by the RMS of the steps
//! of the terminal-voltage residual). Effects are selected and fitted on the training trips
//! only.
//!
//! The loop is greedy, and a greedy path can lock itself in: an effect that is chosen by a
//! hair can absorb what a pair of others explains better together (on the BMW i3 logs, a
//! constant load chosen first leaves nothing for the road load and its temperature term,
//! which together predict unseen trips better). So at the first step whose choice is a near
//! tie — two energy effects that both beat the diagnosis' pick in the inner
//! cross-validation of [`choose_default`] and come within its margin of each other — both
//! are followed to the end, and the end whose effects predict unseen training trips best
//! ([`carried_cv_error`]) is kept, a path with more effects only when it is better by the
//! margin ([`DiagnoseSettings::min_energy_change`]): the parsimony of the one-standard-error
//! rule (Hastie, Tibshirani & Friedman, *The Elements of Statistical Learning*, 2nd ed.,
//! §7.10). Only the first near tie branches, so a loop costs at most two paths.

use serde::Serialize;

use crate::effects::{by_name, Channel};
use crate::error::Result;
use crate::measure::calibrate::{calibrate, Fitted};
use crate::measure::choice::{carried_cv_error, choose_default};
use crate::measure::compare::{compare, Overall};
use crate::measure::diagnose::DiagnoseSettings;
use crate::measure::evidence::voltage_residuals;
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
    /// For an effect of the voltage channel (a pack resistance, which changes no modelled
    /// energy): the RMS of the terminal-voltage residual's steps on the judged trips, before
    /// and after the step [V].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub voltage_step_rms_v: Option<[f64; 2]>,
    pub warnings: Vec<String>,
}

/// The explanation: the starting errors, the accepted steps, and why it stopped.
#[derive(Debug, Clone, Serialize)]
pub struct Explanation {
    pub start_train: Overall,
    pub start_test: Option<Overall>,
    pub steps: Vec<Step>,
    pub stopped: String,
    /// The near tie that was followed both ways, when there was one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub branch: Option<Branch>,
    /// The model after the last accepted step.
    #[serde(skip)]
    pub model: Model,
}

/// The end of one path of a branch.
#[derive(Debug, Clone, Serialize)]
pub struct PathEnd {
    /// The effects the path added, in order.
    pub effects: Vec<String>,
    /// Mean |trip energy error| of the training trips with these effects refitted on the
    /// inner folds each trip is not in [%] (`None`: not computable).
    pub inner_cv_error_pct: Option<f64>,
    pub stopped: String,
}

/// A near tie at one step, followed both ways.
#[derive(Debug, Clone, Serialize)]
pub struct Branch {
    /// The 1-based step at which the two effects tied.
    pub step: usize,
    /// The path of the effect chosen first, then the path of the runner-up.
    pub paths: [PathEnd; 2],
    /// Index in `paths` of the path kept.
    pub kept: usize,
    /// One sentence for the user.
    pub reason: String,
}

/// One greedy path: its steps, why it stopped, its model, and the first near tie met on the
/// way (the step index, the runner-up, and the model before that step).
struct Walk {
    steps: Vec<Step>,
    stopped: String,
    model: Model,
    tie: Option<(usize, String, Model)>,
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
    let start_train = compare(model, train, 1e9).overall;
    let start_test = score(model, test);
    let loop_on = Loop {
        train,
        test,
        settings,
        max_steps,
    };
    let first = loop_on.walk(model.clone(), Vec::new(), None, true)?;
    let (kept, branch) = match first.tie.clone() {
        None => (first, None),
        Some((k, runner_up, before)) => {
            let second = loop_on.walk(before, first.steps[..k].to_vec(), Some(runner_up), false)?;
            let (kept, branch) = settle(k + 1, [first, second], train, settings);
            (kept, Some(branch))
        }
    };
    Ok(Explanation {
        start_train,
        start_test,
        steps: kept.steps,
        stopped: kept.stopped,
        branch,
        model: kept.model,
    })
}

/// The two paths of a near tie at `step` (1-based): the one kept, and the record of both.
/// The end of least inner-CV error is kept; a path that added more effects must be better by
/// the margin; an equal count, or a figure that cannot be computed, keeps the first path.
fn settle(
    step: usize,
    walks: [Walk; 2],
    train: &[Trip],
    settings: &DiagnoseSettings,
) -> (Walk, Branch) {
    let ends = walks.each_ref().map(|w| PathEnd {
        effects: w.steps.iter().map(|s| s.effect.clone()).collect(),
        inner_cv_error_pct: carried_cv_error(&w.model, train, settings),
        stopped: w.stopped.clone(),
    });
    let margin_pct = 100.0 * settings.min_energy_change;
    let second_wins = second_end_wins(&ends, margin_pct);
    let kept = usize::from(second_wins);
    let label = |e: &PathEnd| {
        let cv = e
            .inner_cv_error_pct
            .map_or("not computable".into(), |v| format!("{v:.2} %"));
        format!("{} (inner cross-validation {cv})", e.effects.join(" → "))
    };
    let reason = format!(
        "at step {step}, `{}` and `{}` predicted unseen training trips within {margin_pct:.0} point of each other, so both were followed: {} against {}; kept {}",
        ends[0].effects.get(step - 1).map_or("?", String::as_str),
        ends[1].effects.get(step - 1).map_or("?", String::as_str),
        label(&ends[0]),
        label(&ends[1]),
        if kept == 0 { "the first" } else { "the second" },
    );
    let [w0, w1] = walks;
    let walk = if kept == 0 { w0 } else { w1 };
    (
        walk,
        Branch {
            step,
            paths: ends,
            kept,
            reason,
        },
    )
}

/// Whether the second of two path ends is kept: the lower inner-CV figure wins between
/// ends of as many effects; an end with more effects must be lower by `margin_pct`, one with
/// fewer wins unless it is higher by `margin_pct`; a figure that cannot be computed keeps the
/// first.
fn second_end_wins(ends: &[PathEnd; 2], margin_pct: f64) -> bool {
    let (Some(a), Some(b)) = (ends[0].inner_cv_error_pct, ends[1].inner_cv_error_pct) else {
        return false;
    };
    match ends[1].effects.len().cmp(&ends[0].effects.len()) {
        std::cmp::Ordering::Greater => b <= a - margin_pct,
        std::cmp::Ordering::Less => b < a + margin_pct,
        std::cmp::Ordering::Equal => b < a,
    }
}

/// RMS of the steps of the terminal-voltage residual of `m` on `trips` (the residual the
/// voltage channel of the diagnosis fits: the slow drift of the open-circuit voltage cancels
/// in its steps) [V]; `None` when no trip logs a voltage.
fn voltage_step_rms_v_of(m: &Model, trips: &[Trip]) -> Option<f64> {
    let r = voltage_residuals(m, trips);
    (!r.is_empty()).then(|| (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt())
}

/// The fixed inputs of the loop.
struct Loop<'a> {
    train: &'a [Trip],
    test: &'a [Trip],
    settings: &'a DiagnoseSettings,
    max_steps: usize,
}

impl Loop<'_> {
    /// Continues a path from `m` after `steps`: `first` names the next effect instead of the
    /// choice (the runner-up of a branch); `note_tie` records the first near tie met.
    fn walk(
        &self,
        mut m: Model,
        mut steps: Vec<Step>,
        mut first: Option<String>,
        note_tie: bool,
    ) -> Result<Walk> {
        let mut tie = None;
        let mut stopped = format!("stopped after the maximum of {} steps", self.max_steps);
        while steps.len() < self.max_steps {
            let name = match first.take() {
                Some(n) => n,
                None => {
                    let c = choose_default(&m, self.train, self.settings);
                    let Some(name) = c.effect else {
                        stopped = c.reason;
                        break;
                    };
                    if let (true, None, Some(r)) = (note_tie, &tie, c.runner_up) {
                        tie = Some((steps.len(), r, m.clone()));
                    }
                    name
                }
            };
            match self.step(&m, &name)? {
                Ok((step, next)) => {
                    steps.push(step);
                    m = next;
                }
                Err(reason) => {
                    stopped = reason;
                    break;
                }
            }
        }
        Ok(Walk {
            steps,
            stopped,
            model: m,
            tie,
        })
    }

    /// Fits `name` on top of `m`: the step and the model after it, or why it is not added.
    fn step(&self, m: &Model, name: &str) -> Result<std::result::Result<(Step, Model), String>> {
        let effect = by_name(name)?;
        let cal = calibrate(m, &[effect], self.train, self.test, self.settings.window_s)?;
        if cal.rejected.iter().any(|r| r == name) {
            return Ok(Err(format!(
                "`{name}` was named, but its fit is physically implausible: not added"
            )));
        }
        let which = if cal.test_after.is_some() {
            "held-out"
        } else {
            "training"
        };
        let mut voltage_step_rms_v = None;
        if effect.channel() == Channel::Voltage {
            // a pack resistance changes no modelled energy: it is judged on the voltage
            let judged = if self.test.is_empty() {
                self.train
            } else {
                self.test
            };
            let (before, after) = match (
                voltage_step_rms_v_of(m, judged),
                voltage_step_rms_v_of(&cal.calibrated, judged),
            ) {
                (Some(b), Some(a)) => (b, a),
                _ => {
                    return Ok(Err(format!(
                        "`{name}` was named, but the {which} trips log no terminal voltage to judge it by: not added"
                    )))
                }
            };
            if after >= before {
                return Ok(Err(format!(
                    "`{name}` was named, but adding it does not lower the {which} voltage residual (RMS step {before:.4} V → {after:.4} V): not added"
                )));
            }
            voltage_step_rms_v = Some([before, after]);
        } else {
            let (before, after) = match (cal.test_before, cal.test_after) {
                (Some(b), Some(a)) => (b, a),
                _ => (cal.before, cal.after),
            };
            if after.mean_abs_trip_error_pct >= before.mean_abs_trip_error_pct {
                return Ok(Err(format!(
                    "`{name}` was named, but adding it does not lower the {which} error ({:.2} % → {:.2} %): not added",
                    before.mean_abs_trip_error_pct, after.mean_abs_trip_error_pct
                )));
            }
        }
        let step = Step {
            effect: name.to_string(),
            fitted: cal.fitted.clone(),
            train: cal.after,
            test: cal.test_after,
            voltage_step_rms_v,
            warnings: cal.warnings.clone(),
        };
        Ok(Ok((step, cal.calibrated)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::choice::tests::minibus_trips;

    /// With every trip at one ambient temperature, a heater is a constant load too: `aux`
    /// and `heater` fit the hidden 1 500 W load equally well, so the choice is a near tie.
    /// Both paths are followed to their end, the record names both, and the path kept is the
    /// one the rule of [`settle`] picks from the two inner cross-validation figures.
    #[test]
    fn a_near_tie_is_followed_both_ways_and_the_better_end_is_kept() {
        let (model, mut trips) = minibus_trips();
        for t in &mut trips {
            for iv in &mut t.intervals {
                iv.ambient_c = 10.0;
            }
        }
        let settings = DiagnoseSettings::default();
        let choice = choose_default(&model, &trips, &settings);
        assert!(choice.runner_up.is_some(), "no near tie: {choice:?}");
        let x = explain(&model, &trips, &[], &settings, 3).unwrap();
        let b = x.branch.as_ref().expect("the near tie is followed");
        assert_eq!(b.step, 1);
        let firsts: Vec<&str> = b.paths.iter().map(|p| p.effects[0].as_str()).collect();
        let mut sorted = firsts.clone();
        sorted.sort();
        assert_eq!(sorted, ["aux", "heater"], "{b:?}");
        assert_eq!(firsts[0], choice.effect.as_deref().unwrap());
        // the kept path is the explanation's, and the rule picked it
        let kept = &b.paths[b.kept];
        let steps: Vec<&str> = x.steps.iter().map(|s| s.effect.as_str()).collect();
        assert_eq!(steps, kept.effects, "{b:?}");
        assert_eq!(b.kept, usize::from(second_end_wins(&b.paths, 1.0)), "{b:?}");
        // either load explains the trips: the one added comes back near 1 500 W
        assert!(x.steps[0].train.mean_abs_trip_error_pct < 1.0, "{x:?}");
        assert!(b.reason.contains("both were followed"), "{}", b.reason);
    }

    /// The rule of [`second_end_wins`]: of two ends with as many effects the lower figure
    /// wins; a path with more effects must be better by the margin (1 point); one with fewer
    /// wins unless it is worse by the margin; a figure that is missing keeps the first path.
    #[test]
    fn a_path_with_more_effects_must_be_better_by_the_margin() {
        let end = |n: usize, cv: Option<f64>| PathEnd {
            effects: vec!["aux".into(); n],
            inner_cv_error_pct: cv,
            stopped: String::new(),
        };
        let wins = |a: PathEnd, b: PathEnd| second_end_wins(&[a, b], 1.0);
        assert!(wins(end(1, Some(5.0)), end(1, Some(4.9))));
        assert!(!wins(end(1, Some(5.0)), end(1, Some(5.0))));
        assert!(!wins(end(1, Some(5.0)), end(2, Some(4.1))));
        assert!(wins(end(1, Some(5.0)), end(2, Some(3.9))));
        assert!(wins(end(2, Some(5.0)), end(1, Some(5.9))));
        assert!(!wins(end(2, Some(5.0)), end(1, Some(6.1))));
        assert!(!wins(end(1, Some(5.0)), end(1, None)));
        assert!(!wins(end(1, None), end(1, Some(1.0))));
    }

    /// A pack resistance changes no modelled energy, so it is judged on the voltage: on
    /// trips with a hidden load and a pack resistance 0.04 Ω above the nominal, the loop adds
    /// the load and the resistance (its voltage residual falls by more than half), at its size.
    #[test]
    fn a_pack_resistance_is_added_when_it_lowers_the_voltage_residual() {
        let (model, trips) = minibus_trips();
        let x = explain(&model, &trips, &[], &DiagnoseSettings::default(), 4).unwrap();
        let named: Vec<&str> = x.steps.iter().map(|s| s.effect.as_str()).collect();
        assert!(named.contains(&"aux"), "{named:?}: {}", x.stopped);
        let r = x
            .steps
            .iter()
            .find(|s| s.effect == "battery_resistance")
            .unwrap_or_else(|| panic!("{named:?}: {}", x.stopped));
        let [before, after] = r.voltage_step_rms_v.unwrap();
        assert!(after < 0.5 * before, "{before} → {after}");
        let extra = r
            .fitted
            .iter()
            .find(|f| f.parameter == "extra_ohm")
            .unwrap()
            .value;
        assert!((extra - 0.04).abs() < 0.004, "extra_ohm {extra}");
        // the energy steps carry no voltage figure
        assert!(x
            .steps
            .iter()
            .filter(|s| s.effect != "battery_resistance")
            .all(|s| s.voltage_step_rms_v.is_none()));
    }
}
