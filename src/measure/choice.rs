//! The effect `calibrate` fits when none is named, chosen for what the user scores: the
//! energy of a trip the fit has not seen.
//!
//! The diagnosis ranks candidates by the information criterion of their own channel, and
//! ΔBIC of the voltage channel (one residual per sample) cannot be weighed against ΔBIC of the
//! energy windows. An energy effect that the diagnosis picks stands: it won on the energy
//! evidence, and a single effect that predicts trip totals best may only mimic two (on a
//! generated case with a hidden load and a regen loss, `crr_speed` predicted unseen trips
//! better than either). But when an effect that changes no modelled energy (a pack
//! resistance), or nothing, is the diagnosis' pick while energy effects earn their
//! parameters (ΔBIC > 10) without
//! passing every test of significance (on real logs, the elevation noise of the moving
//! windows keeps the share of the window residual that a constant load explains below a
//! quarter, although it halves the trip error), the choice between them is made on the
//! quantity the user scores, by **inner cross-validation on the training trips**: the
//! training trips are split into K = min(n, 5) folds (trip i in fold i mod K); each
//! candidate is fitted on the other folds and scores the trips of its fold; its figure is
//! the mean |trip energy error| over the training trips, each scored once (the effects the
//! model already carries are refitted on the other folds with every option, "nothing new"
//! included, so that no option is scored on trips it was fitted on), e_CV =
//! (1/n)·Σ_i |E_model,i − E_measured,i| / E_measured,i (Stone 1974; Hastie, Tibshirani &
//! Friedman, *The Elements of Statistical Learning*, 2nd ed., §7.10).
//!
//! The diagnosis' pick (or fitting nothing, when nothing is significant) stands unless a
//! challenger's e_CV is lower by at least the practical size of the diagnosis
//! ([`DiagnoseSettings::min_energy_change`], 1 % of the trip energy, so 1 percentage
//! point): the inner folds are few and a small difference is noise. The challengers are the
//! energy candidates with ΔBIC above [`DiagnoseSettings::min_delta_bic`] whose fit is
//! physically plausible, at most [`MAX_CHALLENGERS`] of them, those of least in-sample mean
//! |trip energy error| first (the quantity scored, before it is scored out of fold). Only
//! the training trips are seen: the held-out trips of `calibrate --test` or `--cv loo` never
//! influence the choice. When a second challenger also beats the pick by the margin and
//! comes within the margin of the winner, it is reported as the runner-up
//! ([`DefaultChoice::runner_up`]): the inner folds cannot tell the two apart, and the loop of
//! [`crate::measure::explain`] follows both.

use rayon::prelude::*;
use serde::Serialize;

use crate::effects::{by_name, Channel, Effect};
use crate::measure::calibrate::{calibrate_with, OwnEffects};
use crate::measure::compare::compare;
use crate::measure::diagnose::{diagnose, DiagnoseSettings, Diagnosis};
use crate::measure::model::Model;
use crate::measure::trip::Trip;

/// At most this many energy candidates challenge the diagnosis' pick.
pub const MAX_CHALLENGERS: usize = 3;
/// At most this many inner folds.
pub const INNER_FOLDS: usize = 5;

/// One option of the choice and its inner cross-validation figure.
#[derive(Debug, Clone, Serialize)]
pub struct InnerScore {
    /// The effect, or `None` for fitting nothing.
    pub effect: Option<String>,
    /// Mean |trip energy error| of the training trips, each scored by a fit on the other
    /// folds [%].
    pub cv_error_pct: f64,
}

/// The default choice and why.
#[derive(Debug, Clone, Serialize)]
pub struct DefaultChoice {
    /// The effect to fit (`None`: nothing is worth fitting).
    pub effect: Option<String>,
    /// The diagnosis' pick on the training trips.
    pub diagnosis_top: Option<String>,
    /// The inner cross-validation (empty when there was nothing to choose between).
    pub inner: Vec<InnerScore>,
    /// A second challenger that also beats the diagnosis' pick by the margin but comes
    /// within the margin of the chosen one: the inner folds cannot tell the two apart, so
    /// [`crate::measure::explain`] follows both (`None` when there is no such near tie).
    pub runner_up: Option<String>,
    /// One sentence for the user.
    pub reason: String,
}

/// Mean |trip energy error| [%] of `effect` (or of nothing) over `trips`, each trip scored by
/// a fit on the folds it is not in. `None` when a fit fails.
fn inner_cv_error(
    model: &Model,
    effect: Option<&'static dyn Effect>,
    trips: &[Trip],
    folds: usize,
    window_s: f64,
) -> Option<f64> {
    let own_first = model.release_folded().1.first().map(|(e, _)| *e);
    let errors: Vec<Option<Vec<f64>>> = (0..folds)
        .into_par_iter()
        .map(|f| {
            let part = |in_fold: bool| -> Vec<Trip> {
                trips
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| (i % folds == f) == in_fold)
                    .map(|(_, t)| t.clone())
                    .collect()
            };
            let (test, train) = (part(true), part(false));
            // fitting nothing new still refits the effects the model already carries on
            // the other folds: scored with the values fitted on every training trip, the
            // incumbent "nothing" would be scored in sample and beat every challenger
            let fitted = match effect.or(own_first) {
                None => model.clone(),
                Some(e) => {
                    calibrate_with(model, &[e], &train, &test, window_s, OwnEffects::Refit)
                        .ok()?
                        .calibrated
                }
            };
            Some(
                compare(&fitted, &test, 1e9)
                    .trips
                    .iter()
                    .map(|t| t.energy_error_pct.abs())
                    .collect(),
            )
        })
        .collect();
    let all: Vec<f64> = errors.into_iter().collect::<Option<Vec<_>>>()?.concat();
    (!all.is_empty()).then(|| all.iter().sum::<f64>() / all.len() as f64)
}

/// The energy candidates that challenge the diagnosis' pick: those that earn their
/// parameters in the windows (ΔBIC above [`DiagnoseSettings::min_delta_bic`]) with a
/// physically plausible fit, the [`MAX_CHALLENGERS`] of least in-sample mean |trip energy
/// error| first. The windows' ΔBIC admits a candidate; the trip error, the quantity the
/// inner cross-validation then scores out of fold, orders them, since the elevation noise
/// of the windows can put an effect that halves the trip error below three that do not.
fn challengers(
    d: &Diagnosis,
    model: &Model,
    settings: &DiagnoseSettings,
) -> Vec<&'static dyn Effect> {
    let nom = model.nominal();
    let mut admitted: Vec<(&'static dyn Effect, f64)> = d
        .effects
        .iter()
        .filter(|c| c.channel == Channel::Energy && Some(&c.name) != d.top.as_ref())
        .filter(|c| c.delta_bic > settings.min_delta_bic)
        .filter_map(|c| by_name(&c.name).ok().map(|e| (e, c)))
        .filter(|(e, c)| e.implausible(&c.values, nom).is_empty())
        .map(|(e, c)| (e, c.mean_abs_trip_error_pct))
        .collect();
    admitted.sort_by(|a, b| a.1.total_cmp(&b.1));
    admitted
        .into_iter()
        .take(MAX_CHALLENGERS)
        .map(|(e, _)| e)
        .collect()
}

/// The mean |trip energy error| [%] of the effects `model` carries, each training trip
/// scored by a refit of them on the inner folds it is not in (the figure of "nothing new" in
/// [`choose_default`]): the score by which [`crate::measure::explain`] compares the ends of
/// two paths. `None` when fewer than 3 trips have a measured energy or a fit fails.
pub fn carried_cv_error(model: &Model, train: &[Trip], settings: &DiagnoseSettings) -> Option<f64> {
    let scored: Vec<Trip> = train
        .iter()
        .filter(|t| t.measured_j.is_some())
        .cloned()
        .collect();
    if scored.len() < 3 {
        return None;
    }
    let folds = scored.len().min(INNER_FOLDS);
    inner_cv_error(model, None, &scored, folds, settings.window_s)
}

/// The effect `calibrate` fits when none is named (see the module documentation). Only
/// training trips may be passed.
pub fn choose_default(model: &Model, train: &[Trip], settings: &DiagnoseSettings) -> DefaultChoice {
    let d = diagnose(model, train, settings);
    let challengers = challengers(&d, model, settings);
    let scored: Vec<Trip> = train
        .iter()
        .filter(|t| t.measured_j.is_some())
        .cloned()
        .collect();
    let as_diagnosed = |reason: String| DefaultChoice {
        effect: d.top.clone(),
        diagnosis_top: d.top.clone(),
        inner: Vec::new(),
        runner_up: None,
        reason,
    };
    // an energy effect picked by the diagnosis won on the energy evidence itself (ΔBIC
    // within one channel); only a pick that changes no modelled energy, or none, is
    // weighed against the energy candidates
    let top_is_energy = d
        .effects
        .iter()
        .any(|c| Some(&c.name) == d.top.as_ref() && c.channel == Channel::Energy);
    if top_is_energy || challengers.is_empty() || scored.len() < 3 {
        return as_diagnosed(d.verdict.clone());
    }
    let folds = scored.len().min(INNER_FOLDS);
    let incumbent = d.top.as_deref().and_then(|n| by_name(n).ok());
    let options: Vec<Option<&'static dyn Effect>> = std::iter::once(incumbent)
        .chain(challengers.into_iter().map(Some))
        .collect();
    let inner: Vec<InnerScore> = options
        .par_iter()
        .filter_map(|&e| {
            let err = inner_cv_error(model, e, &scored, folds, settings.window_s)?;
            Some(InnerScore {
                effect: e.map(|e| e.name().to_string()),
                cv_error_pct: err,
            })
        })
        .collect();
    let label = |s: &InnerScore| s.effect.clone().unwrap_or_else(|| "nothing".into());
    let Some(first) = inner.first().filter(|s| s.effect == d.top) else {
        return as_diagnosed(d.verdict.clone());
    };
    let best = inner
        .iter()
        .skip(1)
        .min_by(|a, b| a.cv_error_pct.total_cmp(&b.cv_error_pct));
    let margin_pct = 100.0 * settings.min_energy_change;
    let figures = inner
        .iter()
        .map(|s| format!("{} {:.2} %", label(s), s.cv_error_pct))
        .collect::<Vec<_>>()
        .join(", ");
    match best.filter(|b| first.cv_error_pct - b.cv_error_pct >= margin_pct) {
        Some(b) => DefaultChoice {
            effect: b.effect.clone(),
            diagnosis_top: d.top.clone(),
            runner_up: inner
                .iter()
                .skip(1)
                .filter(|s| s.effect != b.effect)
                .min_by(|x, y| x.cv_error_pct.total_cmp(&y.cv_error_pct))
                .filter(|r| {
                    r.cv_error_pct - b.cv_error_pct < margin_pct
                        && first.cv_error_pct - r.cv_error_pct >= margin_pct
                })
                .and_then(|r| r.effect.clone()),
            reason: format!(
                "{} predicts the energy of a training trip it was not fitted on best ({}-fold cross-validation on the {} training trips, mean |trip energy error|: {figures}); the diagnosis named {}",
                label(b),
                folds,
                scored.len(),
                label(first)
            ),
            inner,
        },
        None => {
            let reason = format!(
                "{} (no other candidate predicts the energy of an unseen training trip better by {margin_pct:.0} point or more: {figures})",
                d.verdict
            );
            DefaultChoice {
                effect: d.top.clone(),
                diagnosis_top: d.top.clone(),
                inner,
                runner_up: None,
                reason,
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::measure::calibrate::tests::{minibus, trip};
    use crate::measure::diagnose::Candidate;
    use crate::measure::evidence::{windows, Regime};
    use crate::vehicle::{presets, Vehicle};

    /// The minibus model and its [`trips`].
    pub(crate) fn minibus_trips() -> (Model, Vec<Trip>) {
        let Vehicle::SimpleEv(ev) = presets::vehicle("minibus-ev").unwrap() else {
            unreachable!("minibus-ev is a simple EV")
        };
        let ocv = ev.battery_ocv_v;
        let model = Model::simple(ev).unwrap();
        let trips = trips(&model, ocv);
        (model, trips)
    }

    /// Trips of a minibus with an extra auxiliary load of 1 500 W and a pack resistance 0.04 Ω
    /// above the nominal 0.08 Ω, logged with voltage and current; the energy of the moving
    /// (not cornering) intervals carries a noise of ±1 MJ per window, alternating from window
    /// to window, that a trip total hardly sees but that drowns the load in the windows.
    pub(crate) fn trips(model: &Model, ocv: f64) -> Vec<Trip> {
        let aux = by_name("aux").unwrap();
        (0..4)
            .map(|k| {
                let mut t = trip(model, &[(aux, vec![1500.0])], k as f64);
                let mut meas = t.measured_j.take().unwrap();
                for (w, range) in windows(&t, 60.0).into_iter().enumerate() {
                    let moving: Vec<usize> = range
                        .filter(|&i| Regime::of(&t.intervals[i]) == Regime::Moving)
                        .collect();
                    let sign = if w % 2 == 0 { 1.0 } else { -1.0 };
                    for &i in &moving {
                        meas[i] += sign * 1.0e6 / moving.len() as f64;
                    }
                }
                let current: Vec<f64> = meas
                    .iter()
                    .zip(&t.intervals)
                    .map(|(e, iv)| e / iv.dt_s / ocv)
                    .collect();
                let r = model.nominal().battery_resistance_ohm + 0.04;
                t.voltage_v = Some(current.iter().map(|i| ocv - r * i).collect());
                t.current_a = Some(current);
                t.measured_j = Some(meas);
                t
            })
            .collect()
    }

    /// "Nothing new" on a model that already carries an effect is scored out of fold: the
    /// carried effect is refitted on the other folds, as it is with every challenger. Each
    /// trip has its own auxiliary load (1 000 … 2 500 W), so a load fitted on all of them
    /// scores each trip better in sample than a load fitted without it.
    #[test]
    fn nothing_new_refits_the_carried_effects_out_of_fold() {
        let base = minibus();
        let aux = by_name("aux").unwrap();
        let trips: Vec<Trip> = (0..5)
            .map(|k| trip(&base, &[(aux, vec![1000.0 + 375.0 * k as f64])], k as f64))
            .collect();
        let carried = calibrate_with(&base, &[aux], &trips, &[], 60.0, OwnEffects::Refit)
            .unwrap()
            .calibrated;
        let in_sample = compare(&carried, &trips, 1e9)
            .overall
            .mean_abs_trip_error_pct;
        let nothing = inner_cv_error(&carried, None, &trips, 5, 60.0).unwrap();
        let aux_again = inner_cv_error(&carried, Some(aux), &trips, 5, 60.0).unwrap();
        // naming the carried effect again refits it: the same folds, the same fits
        assert!(
            (nothing - aux_again).abs() < 1e-9,
            "{nothing} vs {aux_again}"
        );
        // out of fold the spread of the loads is not fitted to each trip
        assert!(nothing > in_sample + 0.1, "{nothing} vs {in_sample}");
    }

    #[test]
    fn an_energy_effect_that_predicts_unseen_trips_beats_a_voltage_pick() {
        let (model, trips) = minibus_trips();
        let settings = DiagnoseSettings::default();
        let c = choose_default(&model, &trips, &settings);
        // the diagnosis ranks the pack resistance first: the load explains too little of
        // the noisy windows to be significant
        assert_eq!(
            c.diagnosis_top.as_deref(),
            Some("battery_resistance"),
            "{c:?}"
        );
        // but the load is what predicts an unseen trip's energy
        assert_eq!(c.effect.as_deref(), Some("aux"), "{c:?}");
        let cv = |name: &str| {
            c.inner
                .iter()
                .find(|s| s.effect.as_deref() == Some(name))
                .unwrap()
                .cv_error_pct
        };
        assert!(cv("aux") + 1.0 <= cv("battery_resistance"), "{c:?}");
        assert!(c.reason.contains("cross-validation"), "{}", c.reason);
    }

    /// A diagnosis candidate of the energy channel with the given ΔBIC and in-sample mean
    /// |trip energy error|, fitted at the effect's starting values (plausible).
    fn candidate(name: &str, delta_bic: f64, trip_error_pct: f64) -> Candidate {
        let e = by_name(name).unwrap();
        Candidate {
            name: name.into(),
            channel: e.channel(),
            explained_fraction: 0.1,
            significant: false,
            delta_bic,
            parameters: Default::default(),
            uncertainty: Default::default(),
            explanation: String::new(),
            mean_abs_trip_error_pct: trip_error_pct,
            warnings: Vec::new(),
            only_implausible: false,
            values: e.params().iter().map(|p| p.initial).collect(),
        }
    }

    /// The challengers are ordered by the quantity the inner cross-validation scores, the
    /// trip error, not by the windows' ΔBIC: the fifth candidate by ΔBIC, which predicts the
    /// trips best, is weighed; a candidate below the ΔBIC threshold is not, however small
    /// its trip error; nor is the diagnosis' own pick.
    #[test]
    fn challengers_are_the_candidates_of_least_trip_error_that_earn_their_parameters() {
        let d = Diagnosis {
            effects: vec![
                candidate("battery_resistance", 80.0, 6.3),
                candidate("aux", 53.0, 5.9),
                candidate("regen_decel", 37.0, 7.1),
                candidate("heater", 36.0, 6.9),
                candidate("payload", 33.0, 6.4),
                candidate("ambient_road_load", 24.0, 4.5),
                candidate("crr_speed", 5.0, 3.0),
            ],
            top: Some("battery_resistance".into()),
            verdict: String::new(),
            pair: None,
            windows: 100,
            baseline_mean_abs_trip_error_pct: 6.3,
        };
        let names: Vec<&str> = challengers(&d, &minibus(), &DiagnoseSettings::default())
            .iter()
            .map(|e| e.name())
            .collect();
        assert_eq!(names, ["ambient_road_load", "aux", "payload"]);
    }
}
