//! Leave-one-trip-out cross-validation of a calibration: for every trip k, the effect is
//! chosen (the top significant effect of a diagnosis, unless effects are named) and fitted on
//! the other trips only, and trip k is scored with that fit. The held-out errors say how well
//! the calibration predicts a trip it has never seen, which the training error cannot.

use serde::Serialize;

use crate::effects::{by_name, Effect};
use crate::error::Result;
use crate::measure::calibrate::{calibrate_trips, default_choice, OwnEffects, TripPayloadPrior};
use crate::measure::compare::compare;
use crate::measure::diagnose::DiagnoseSettings;
use crate::measure::explain::explain;
use crate::measure::model::Model;
use crate::measure::trip::{Trip, TripMass};

/// One held-out trip.
#[derive(Debug, Clone, Serialize)]
pub struct HeldOut {
    pub trip: String,
    /// The effects fitted on the other trips (empty when nothing was significant there).
    pub effects: Vec<String>,
    /// Energy error of the model as given, (model − measured)/measured [%].
    pub nominal_error_pct: f64,
    /// Energy error with the effects fitted on the other trips [%].
    pub error_pct: f64,
}

/// The cross-validation.
#[derive(Debug, Clone, Serialize)]
pub struct CrossValidation {
    pub folds: Vec<HeldOut>,
    /// Mean |held-out error| of the model as given and of the fits [%].
    pub mean_abs_nominal_pct: f64,
    pub mean_abs_error_pct: f64,
}

/// Leave-one-trip-out: `named` effects (or the default choice on each training set) fitted on
/// all trips but one and scored on that one. Trips without a measured energy are not scored.
/// With `payload`, each training trip's payload is fitted with that prior next to the global
/// effects; the held-out trip carries the prior mean (its energy is never fitted).
pub fn leave_one_trip_out(
    model: &Model,
    named: &[&'static dyn Effect],
    trips: &[Trip],
    settings: &DiagnoseSettings,
    own: OwnEffects,
    payload: Option<TripPayloadPrior>,
) -> Result<CrossValidation> {
    let held_as = |held: &Trip| match payload {
        Some(p) if p.mean_kg != 0.0 && matches!(held.mass, TripMass::Nominal(_)) => held
            .clone()
            .with_mass(TripMass::Nominal(held.mass.kg() + p.mean_kg)),
        _ => held.clone(),
    };
    each_held_out(model, trips, held_as, |train, held| {
        let effects: Vec<&'static dyn Effect> = if named.is_empty() {
            match default_choice(model, train, settings) {
                Ok(name) => vec![by_name(&name)?],
                Err(_) => return Ok(None),
            }
        } else {
            named.to_vec()
        };
        let cal = calibrate_trips(
            model,
            &effects,
            train,
            std::slice::from_ref(held),
            settings.window_s,
            own,
            payload,
        )?;
        let names = cal.specs.iter().map(|s| s.name.clone()).collect();
        Ok(Some((names, cal.calibrated)))
    })
}

/// Leave-one-trip-out of the whole measurement loop ([`explain`]): for every trip k the loop
/// runs on the other trips alone (it chooses, fits and stops on them: the held-out trip never
/// stops it), and trip k is scored with the model of its last step. This is the held-out
/// figure of what the tool does unaided, with no effect named by the user.
pub fn explain_leave_one_out(
    model: &Model,
    trips: &[Trip],
    settings: &DiagnoseSettings,
    max_steps: usize,
) -> Result<CrossValidation> {
    each_held_out(model, trips, Trip::clone, |train, _| {
        let e = explain(model, train, &[], settings, max_steps)?;
        if e.steps.is_empty() {
            return Ok(None);
        }
        let names = e.steps.iter().map(|s| s.effect.clone()).collect();
        Ok(Some((names, e.model)))
    })
}

/// The folds: for every trip with a measured energy, `fit` on the others (`None`: nothing is
/// fitted, the model as given scores it) and the held-out trip, as `held_as` makes it, scored
/// with that fit.
fn each_held_out(
    model: &Model,
    trips: &[Trip],
    held_as: impl Fn(&Trip) -> Trip,
    mut fit: impl FnMut(&[Trip], &Trip) -> Result<Option<(Vec<String>, Model)>>,
) -> Result<CrossValidation> {
    let mut folds = Vec::new();
    for (k, held) in trips.iter().enumerate() {
        if held.measured_j.is_none() {
            continue;
        }
        let train: Vec<Trip> = trips
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .map(|(_, t)| t.clone())
            .collect();
        let nominal = compare(model, std::slice::from_ref(held), 1e9).trips[0].energy_error_pct;
        let held = held_as(held);
        let (effects, fitted) = fit(&train, &held)?.unwrap_or_else(|| (Vec::new(), model.clone()));
        let error = compare(&fitted, std::slice::from_ref(&held), 1e9).trips[0].energy_error_pct;
        folds.push(HeldOut {
            trip: held.name.clone(),
            effects,
            nominal_error_pct: nominal,
            error_pct: error,
        });
    }
    let mean = |f: &dyn Fn(&HeldOut) -> f64| {
        folds.iter().map(|h| f(h).abs()).sum::<f64>() / folds.len().max(1) as f64
    };
    Ok(CrossValidation {
        mean_abs_nominal_pct: mean(&|h| h.nominal_error_pct),
        mean_abs_error_pct: mean(&|h| h.error_pct),
        folds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::calibrate::tests::{minibus, trip};

    /// Leave-one-trip-out of an auxiliary load on three noise-free trips, one load per trip.
    fn cv_of_loads(loads_w: [f64; 3]) -> CrossValidation {
        let model = minibus();
        let aux = by_name("aux").unwrap();
        let trips: Vec<Trip> = loads_w
            .iter()
            .enumerate()
            .map(|(k, &w)| trip(&model, &[(aux, vec![w])], k as f64))
            .collect();
        let settings = DiagnoseSettings::default();
        leave_one_trip_out(&model, &[aux], &trips, &settings, OwnEffects::Refit, None).unwrap()
    }

    #[test]
    fn a_load_fitted_on_the_other_trips_predicts_the_held_out_one() {
        // the same 1 500 W on three trips: every fold predicts its trip almost exactly
        let cv = cv_of_loads([1500.0; 3]);
        assert_eq!(cv.folds.len(), 3);
        assert!(cv.mean_abs_nominal_pct > 5.0, "{cv:?}");
        assert!(cv.mean_abs_error_pct < 0.01, "{cv:?}");
        // a load that differs per trip cannot be predicted from the others: the held-out
        // error of the odd trip out is what its load differs by
        let cv = cv_of_loads([500.0, 500.0, 3000.0]);
        assert!(cv.folds[2].error_pct.abs() > 5.0, "{cv:?}");
        assert_eq!(cv.folds[2].effects, vec!["aux".to_string()]);
    }

    /// The loop, left to choose by itself on the other trips, finds the load that every trip
    /// carries and predicts the held-out trip with it; the model as given misses by the load.
    /// The trips are noise-free, so the loop's second diagnosis sees residuals at the variance
    /// floor (this once panicked in the SVD of an overflowed Jacobian).
    #[test]
    fn the_loop_fitted_on_the_other_trips_predicts_the_held_out_one() {
        let model = minibus();
        let aux = by_name("aux").unwrap();
        let trips: Vec<Trip> = (0..4)
            .map(|k| trip(&model, &[(aux, vec![1500.0])], k as f64))
            .collect();
        let cv = explain_leave_one_out(&model, &trips, &DiagnoseSettings::default(), 3).unwrap();
        assert_eq!(cv.folds.len(), 4);
        assert!(cv.mean_abs_nominal_pct > 5.0, "{cv:?}");
        assert!(cv.mean_abs_error_pct < 0.5, "{cv:?}");
        for f in &cv.folds {
            assert_eq!(f.effects.first().map(String::as_str), Some("aux"), "{cv:?}");
        }
    }
}
