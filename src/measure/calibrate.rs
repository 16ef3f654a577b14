//! Calibration: fit a chosen set of effects jointly by maximum likelihood on regime-split
//! window energies (and the terminal voltage for voltage-channel effects), report the
//! uncertainty and correlation of the parameters, warn when they are not identifiable, and
//! split trips into train and test sets.

use serde::Serialize;

use crate::effects::Param;
use crate::effects::{Channel, Effect, EffectSpec};
use crate::error::{Error, Result};
use crate::measure::compare::{compare_with, Overall};
use crate::measure::evidence::{
    bins, energy_evidence, fit_classed, voltage_residuals, windows, Bins, Classes,
};
use crate::measure::fit::warnings_for;
use crate::measure::lap_compare::Scoring;
use crate::measure::model::Model;
use crate::measure::trip::{Trip, TripMass};

/// One fitted parameter.
#[derive(Debug, Clone, Serialize)]
pub struct Fitted {
    pub effect: String,
    pub parameter: String,
    pub value: f64,
    /// Standard deviation; `null` in JSON when the data do not determine it.
    #[serde(serialize_with = "crate::io::finite::null_if_not_finite")]
    pub uncertainty: f64,
    /// The physical range the fit kept to (in the parameter's unit).
    pub lower: f64,
    pub upper: f64,
    /// How the value was corrected after the fit, if it was (errors in variables,
    /// [`crate::measure::eiv`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// The calibration.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    pub fitted: Vec<Fitted>,
    /// Correlation matrix, in the order of `fitted` (`null` entries: not determined).
    #[serde(serialize_with = "crate::io::finite::matrix_null_if_not_finite")]
    pub correlation: Vec<Vec<f64>>,
    pub warnings: Vec<String>,
    /// Nominal model and calibrated model on the training trips.
    pub before: Overall,
    pub after: Overall,
    /// The same on the test trips (when any).
    pub test_before: Option<Overall>,
    pub test_after: Option<Overall>,
    /// Effects whose fit is physically implausible: flagged, and kept out of `calibrated`.
    pub rejected: Vec<String>,
    /// The payload fitted per training trip ([`TripPayloadPrior`]; empty when not asked).
    pub trip_payloads: Vec<TripPayload>,
    /// The effects fitted here, as they go into a vehicle file.
    #[serde(skip)]
    pub specs: Vec<EffectSpec>,
    /// The model with its own effects and the fitted ones (what goes into the file).
    #[serde(skip)]
    pub calibrated: Model,
}

impl Calibration {
    /// Scores the nominal `model` and the calibrated one on the training and the test trips,
    /// with `scoring`'s energy floor (a trip measuring less has no percent error).
    pub fn score(&mut self, model: &Model, train: &[Trip], test: &[Trip], scoring: &Scoring) {
        let overall = |m: &Model, trips: &[Trip]| compare_with(m, trips, 1e9, scoring).overall;
        self.before = overall(model, train);
        self.after = overall(&self.calibrated, train);
        (self.test_before, self.test_after) = if test.is_empty() {
            (None, None)
        } else {
            (
                Some(overall(model, test)),
                Some(overall(&self.calibrated, test)),
            )
        };
    }
}

/// The effect `calibrate` fits when none is named ([`crate::measure::choice`]): the
/// diagnosis' top significant effect on the **training** trips, unless an energy effect
/// predicts the energy of unseen training trips better by inner cross-validation; the
/// reason when nothing is worth fitting. Only training trips may be passed: a test trip must
/// never influence what is fitted.
pub fn default_choice(
    model: &Model,
    train: &[Trip],
    settings: &crate::measure::diagnose::DiagnoseSettings,
) -> std::result::Result<String, String> {
    let c = crate::measure::choice::choose_default(model, train, settings);
    c.effect.ok_or(c.reason)
}

/// Whether a calibration refits the effects the vehicle file already carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OwnEffects {
    /// Refit them jointly with the new effects, starting from their values in the file
    /// (the default: an effect fitted alone earlier has absorbed part of what the next one
    /// explains, and a joint fit gives that back).
    #[default]
    Refit,
    /// Keep them at their values in the file.
    Freeze,
}

/// A payload fitted per trip, a **trip-level** parameter kept apart from the global ones
/// (C_rr, C_dA, loads, efficiencies): trip i carries Δm_i on top of its nominal mass, with a
/// Gaussian prior Δm_i ~ N(μ, σ²). The joint fit maximises the likelihood of the energy
/// evidence of every trip (its mass through the `payload` effect, ΔF = Δm·(g·C_rr·cos θ +
/// g·sin θ + (1 + f_rot)·a)) times the prior, −2 log p = L(θ, Δm) + Σ_i ((Δm_i − μ)/σ)²
/// (Gelman et al., *Bayesian Data Analysis*, 3rd ed., §5: a hierarchical model with a known
/// population spread). A trip whose mass is logged or in a trip table keeps it (Δm = 0);
/// a trip that is not fitted (a test trip, a held-out trip) carries the prior mean μ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TripPayloadPrior {
    /// Prior mean μ [kg] (0: the vehicle's nominal mass, driver included).
    pub mean_kg: f64,
    /// Prior standard deviation σ [kg] (> 0).
    pub sd_kg: f64,
}

/// One trip's fitted payload.
#[derive(Debug, Clone, Serialize)]
pub struct TripPayload {
    pub trip: String,
    /// Δm on top of the trip's nominal mass [kg], the posterior mode.
    pub payload_kg: f64,
    /// Its posterior standard deviation [kg] (the prior's σ when the data say nothing).
    #[serde(serialize_with = "crate::io::finite::null_if_not_finite")]
    pub uncertainty_kg: f64,
}

/// Fits `effects` jointly on `train` on top of the model's own effects (refitted with them,
/// [`OwnEffects::Refit`]), and reports on `test` too.
pub fn calibrate(
    model: &Model,
    effects: &[&'static dyn Effect],
    train: &[Trip],
    test: &[Trip],
    window_s: f64,
) -> Result<Calibration> {
    calibrate_with(model, effects, train, test, window_s, OwnEffects::Refit)
}

/// [`calibrate`] with the choice of what happens to the model's own effects.
///
/// The residual of the joint fit is the energy residual of every regime-split window and,
/// when a voltage-channel effect is fitted, the steps of the terminal-voltage residual; each
/// regime and the voltage steps have a variance of their own, estimated with the parameters
/// (maximum likelihood, [`fit_classed`]), so that joules and volts weigh by their own noise.
pub fn calibrate_with(
    model: &Model,
    effects: &[&'static dyn Effect],
    train: &[Trip],
    test: &[Trip],
    window_s: f64,
    own: OwnEffects,
) -> Result<Calibration> {
    calibrate_trips(model, effects, train, test, window_s, own, None)
}

/// [`calibrate_with`], and with `payload` a payload fitted per training trip with that
/// prior ([`TripPayloadPrior`]) jointly with the global effects.
pub fn calibrate_trips(
    model: &Model,
    effects: &[&'static dyn Effect],
    train: &[Trip],
    test: &[Trip],
    window_s: f64,
    own: OwnEffects,
    payload: Option<TripPayloadPrior>,
) -> Result<Calibration> {
    if let Some(p) = payload {
        if !(p.sd_kg.is_finite() && p.sd_kg > 0.0 && p.mean_kg.is_finite()) {
            return Err(Error::Optimizer(format!(
                "calibrate: a payload prior needs a finite mean and a positive standard deviation (got {} ± {} kg)",
                p.mean_kg, p.sd_kg
            )));
        }
        if effects.iter().any(|e| e.name() == "payload")
            || model.specs().iter().any(|s| s.name == "payload")
        {
            return Err(Error::Optimizer(
                "calibrate: a payload fitted per trip cannot go with a global `payload` effect (one mass would be fitted twice)".into(),
            ));
        }
    }
    if effects.is_empty() {
        return Err(Error::Optimizer(
            "calibrate: no effect to fit (name one with --effects, or run diagnose)".into(),
        ));
    }
    for e in effects {
        crate::measure::model::check_applies(model, *e)?;
    }
    // the effects to fit: the model's own (refitted from their values) then the new ones;
    // an effect named again is refitted, not stacked twice
    let (base, mut start) = match own {
        OwnEffects::Refit => model.release_folded(),
        OwnEffects::Freeze => (model.clone(), Vec::new()),
    };
    for e in effects {
        if !start.iter().any(|(o, _)| o.name() == e.name()) {
            start.push((
                *e,
                e.params_for(base.nominal())
                    .iter()
                    .map(|p| p.initial)
                    .collect(),
            ));
        }
    }
    let fitted_effects: Vec<&'static dyn Effect> = start.iter().map(|(e, _)| *e).collect();
    if let Some(e) = fitted_effects
        .iter()
        .find(|e| e.channel() == Channel::Voltage)
    {
        if train
            .iter()
            .all(|t| t.voltage_v.is_none() || t.current_a.is_none() || t.voltage_from_model)
        {
            return Err(Error::Optimizer(format!(
                "calibrate: `{}` needs battery voltage and current in the logs",
                e.name()
            )));
        }
    }
    let specs: Vec<Vec<crate::effects::Param>> = start
        .iter()
        .map(|(e, v)| {
            e.params_for(base.nominal())
                .into_iter()
                .zip(v)
                .map(|(mut p, &x)| {
                    p.initial = x.clamp(p.lower, p.upper);
                    p
                })
                .collect()
        })
        .collect();
    let split = |x: &[f64]| -> Vec<(&'static dyn Effect, Vec<f64>)> {
        let mut at = 0;
        fitted_effects
            .iter()
            .zip(&specs)
            .map(|(e, s)| {
                let v = x[at..at + s.len()].to_vec();
                at += s.len();
                (*e, v)
            })
            .collect()
    };
    let effects = &fitted_effects;
    let starting = base.with(&start)?;
    let wins: Vec<_> = train.iter().map(|t| bins(t, window_s)).collect();
    let has_voltage = effects.iter().any(|e| e.channel() == Channel::Voltage);
    let e0 = energy_evidence(&starting, train, &wins);
    let v0 = if has_voltage {
        voltage_residuals(&starting, train)
    } else {
        Vec::new()
    };
    // each regime of the energy evidence and the voltage steps has a variance of its own
    // (so joules and volts weigh by their own noise)
    let mut r0 = e0.scaled();
    r0.extend(&v0);
    let trip_level = TripLevel::new(payload, train);
    let classes = Classes::of_energy(&e0)
        .then(v0.len())
        .floored(&r0)
        .then_prior(trip_level.free.len());
    let n_res = classes.len();
    let n_global: usize = specs.iter().map(Vec::len).sum();
    let residuals = |x: &[f64]| -> Vec<f64> {
        let Ok(m) = base.with(&split(x)) else {
            return vec![f64::MAX.sqrt(); n_res];
        };
        let Some(mut r) = trip_level.energy(&m, &x[n_global..], train, &wins) else {
            return vec![f64::MAX.sqrt(); n_res];
        };
        if has_voltage {
            r.extend(voltage_residuals(&m, train));
        }
        r.extend(trip_level.prior(&x[n_global..]));
        r
    };
    let mut all: Vec<crate::effects::Param> = specs.iter().flatten().copied().collect();
    all.extend(trip_level.params());
    let mut fit = fit_classed(residuals, &all, &classes).fit;
    // a parameter whose regressor the logs measure with noise comes out low: corrected
    let evidence = crate::measure::eiv::Evidence {
        train,
        wins: &wins,
        rows: n_res,
    };
    let noisy = match base.with(&split(&fit.params[..n_global])) {
        Ok(at_fit) => crate::measure::eiv::columns(effects, &all, &fit.params, &at_fit, &evidence),
        Err(_) => Vec::new(),
    };
    let mut notes = Vec::new();
    if let Some(c) = crate::measure::eiv::correct(residuals, &all, &fit, &classes, &noisy) {
        fit.params = c.params;
        fit.sd = c.sd;
        fit.correlation = c.correlation;
        notes = c.notes;
    }
    let trip_payloads = trip_level.report(&fit, n_global, train);
    let fit = fit.slice(0..n_global);
    let mut params = fit.params.clone();
    let mut at0 = 0;
    for (e, s) in effects.iter().zip(&specs) {
        crate::effects::normalize_angles(*e, &mut params[at0..at0 + s.len()]);
        at0 += s.len();
    }
    let set = split(&params);
    // a physically impossible fit is flagged and kept out of the calibrated model (and so out
    // of the written file)
    let mut rejected = Vec::new();
    let mut implausible_warnings = Vec::new();
    let kept: Vec<(&'static dyn Effect, Vec<f64>)> = set
        .iter()
        .filter(|(e, v)| {
            let problems = e.implausible(v, base.nominal());
            for p in &problems {
                implausible_warnings.push(format!(
                    "`{}` is physically implausible ({p}): it is kept out of the calibrated vehicle",
                    e.name()
                ));
            }
            if !problems.is_empty() {
                rejected.push(e.name().to_string());
            }
            problems.is_empty()
        })
        .cloned()
        .collect();
    let calibrated = base.with(&kept)?;
    let mut fitted = Vec::new();
    let mut at = 0;
    for (e, s) in effects.iter().zip(&specs) {
        for p in s {
            fitted.push(Fitted {
                effect: e.name().into(),
                parameter: p.name.into(),
                value: params[at],
                uncertainty: fit.sd[at],
                lower: p.lower,
                upper: p.upper,
                note: notes.iter().find(|(j, _)| *j == at).map(|(_, n)| n.clone()),
            });
            at += 1;
        }
    }
    // identifiability over the joint fit, with effect-qualified names
    let names: Vec<String> = fitted
        .iter()
        .map(|f| format!("{}.{}", f.effect, f.parameter))
        .collect();
    let mut warnings = implausible_warnings;
    warnings.extend(warnings_for(&names, &fit));
    let n_windows: usize = train.iter().map(|t| windows(t, window_s).len()).sum();
    if n_windows <= fitted.len() {
        warnings.push(format!(
            "{} parameters from {} energy windows: not identifiable (one energy number cannot fix several parameters)",
            fitted.len(),
            n_windows
        ));
    }
    let mut out = Calibration {
        fitted,
        correlation: fit.correlation.clone(),
        warnings,
        before: Overall::default(),
        after: Overall::default(),
        test_before: None,
        test_after: None,
        rejected,
        trip_payloads,
        specs: kept.iter().map(|(e, v)| EffectSpec::new(*e, v)).collect(),
        calibrated,
    };
    out.score(model, train, test, &Scoring::default());
    Ok(out)
}

/// The trip-level payloads of a fit: which trips carry a free Δm, their prior, and their
/// share of the residuals.
struct TripLevel {
    prior: Option<TripPayloadPrior>,
    /// Indices of the training trips whose payload is fitted (measured energy, nominal mass).
    free: Vec<usize>,
}

impl TripLevel {
    fn new(prior: Option<TripPayloadPrior>, train: &[Trip]) -> TripLevel {
        let free = match prior {
            None => Vec::new(),
            Some(_) => train
                .iter()
                .enumerate()
                .filter(|(_, t)| t.measured_j.is_some() && matches!(t.mass, TripMass::Nominal(_)))
                .map(|(i, _)| i)
                .collect(),
        };
        TripLevel { prior, free }
    }

    /// The Δm parameters, started at the prior mean and bounded by the `payload` effect's
    /// range and ±6 σ around the mean.
    fn params(&self) -> Vec<Param> {
        let Some(p) = self.prior else {
            return Vec::new();
        };
        let range = payload_effect().params()[0];
        let one = Param::new(
            "payload_kg",
            (p.mean_kg - 6.0 * p.sd_kg).max(range.lower),
            (p.mean_kg + 6.0 * p.sd_kg).min(range.upper),
            p.mean_kg,
            p.sd_kg,
        );
        vec![one; self.free.len()]
    }

    /// The scaled energy evidence of every trip with `model`, a free trip with its payload
    /// `dm` on top (in the order of [`energy_evidence`]).
    fn energy(&self, model: &Model, dm: &[f64], train: &[Trip], wins: &[Bins]) -> Option<Vec<f64>> {
        if self.free.is_empty() {
            return Some(energy_evidence(model, train, wins).scaled());
        }
        let mut r = Vec::new();
        for (i, trip) in train.iter().enumerate() {
            let own = match self.free.iter().position(|&f| f == i) {
                Some(k) => model.with(&[(payload_effect(), vec![dm[k]])]).ok()?,
                None => model.clone(),
            };
            r.extend(
                energy_evidence(
                    &own,
                    std::slice::from_ref(trip),
                    std::slice::from_ref(&wins[i]),
                )
                .scaled(),
            );
        }
        Some(r)
    }

    /// The standardised prior terms (Δm_i − μ)/σ.
    fn prior(&self, dm: &[f64]) -> Vec<f64> {
        match self.prior {
            None => Vec::new(),
            Some(p) => dm.iter().map(|m| (m - p.mean_kg) / p.sd_kg).collect(),
        }
    }

    fn report(
        &self,
        fit: &crate::measure::fit::FitResult,
        n_global: usize,
        train: &[Trip],
    ) -> Vec<TripPayload> {
        self.free
            .iter()
            .enumerate()
            .map(|(k, &i)| TripPayload {
                trip: train[i].name.clone(),
                payload_kg: fit.params[n_global + k],
                uncertainty_kg: fit.sd[n_global + k],
            })
            .collect()
    }
}

fn payload_effect() -> &'static dyn Effect {
    &crate::effects::payload::Payload
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::effects::{by_name, Interval};
    use crate::measure::trip::TripMass;
    use crate::vehicle::{presets, Vehicle};

    /// The nominal minibus model of the measurement tests.
    pub(crate) fn minibus() -> Model {
        match presets::vehicle("minibus-ev").unwrap() {
            Vehicle::SimpleEv(ev) => Model::simple(ev).unwrap(),
            _ => unreachable!("minibus-ev is a simple EV"),
        }
    }

    /// A 30-minute trip at 1 Hz with stops, hills and curves whose measured energy is the
    /// model's with `truth` (noise-free: a fit must recover it).
    pub(crate) fn trip(
        model: &Model,
        truth: &[(&'static dyn Effect, Vec<f64>)],
        phase: f64,
    ) -> Trip {
        let with = model.with(truth).unwrap();
        let n = 1800;
        let speed = |k: usize| {
            let t = k as f64;
            (9.0 + 6.0 * (t / 37.0 + phase).sin() + 3.0 * (t / 11.0).sin()).max(0.0)
        };
        let mut intervals = Vec::with_capacity(n);
        let (mut t_start, mut s_start, mut s) = (Vec::new(), Vec::new(), 0.0);
        for k in 0..n {
            let t = k as f64;
            let mut iv = Interval::from_speeds(
                1.0,
                speed(k),
                speed(k + 1),
                0.3 * (t / 53.0).sin(),
                model.mass_kg(),
            );
            // curves of radius 30 m and more, in both directions
            iv.curvature_1pm = 0.033 * (t / 23.0 + 2.0 * phase).sin().powi(3);
            iv.ambient_c = 5.0 + 10.0 * phase;
            iv.trip_time_s = t + 0.5;
            t_start.push(t);
            s_start.push(s);
            s += iv.ds_m;
            intervals.push(iv);
        }
        let measured = intervals
            .iter()
            .map(|iv| with.interval_energy_j(iv))
            .collect();
        Trip {
            name: format!("synthetic-{phase}"),
            intervals,
            t_start_s: t_start,
            s_start_m: s_start,
            measured_j: Some(measured),
            voltage_from_model: false,
            current_a: None,
            voltage_v: None,
            known_loads: Vec::new(),
            mass: TripMass::Nominal(model.mass_kg()),
            curvature_noise_1pm2: vec![0.0; n],
        }
    }

    #[test]
    fn a_payload_per_trip_is_recovered_next_to_a_global_load() {
        // three trips of one minibus, each with its own payload, and one auxiliary load on
        // all of them: the global load and every trip's payload come back, and the trips
        // without a fitted payload (one mass for all) bias the load
        let model = minibus();
        let aux = by_name("aux").unwrap();
        let payload = by_name("payload").unwrap();
        let truth_kg = [0.0, 400.0, -250.0];
        let trips: Vec<Trip> = truth_kg
            .iter()
            .enumerate()
            .map(|(k, &dm)| {
                trip(
                    &model,
                    &[(payload, vec![dm]), (aux, vec![1500.0])],
                    k as f64,
                )
            })
            .collect();
        let prior = TripPayloadPrior {
            mean_kg: 0.0,
            sd_kg: 300.0,
        };
        let cal = calibrate_trips(
            &model,
            &[aux],
            &trips,
            &[],
            60.0,
            OwnEffects::Refit,
            Some(prior),
        )
        .unwrap();
        assert_eq!(cal.trip_payloads.len(), 3, "{:?}", cal.trip_payloads);
        for (p, want) in cal.trip_payloads.iter().zip(truth_kg) {
            assert!(
                (p.payload_kg - want).abs() < 10.0 && p.uncertainty_kg < prior.sd_kg,
                "{:?}",
                cal.trip_payloads
            );
        }
        assert!(
            (cal.fitted[0].value / 1500.0 - 1.0).abs() < 0.01,
            "{:?}",
            cal.fitted
        );
        assert!(
            cal.fitted.iter().all(|f| f.effect == "aux"),
            "{:?}",
            cal.fitted
        );
        // a payload in a trip table is known: that trip's mass is not fitted
        let mut known = trips.clone();
        known[1] = known[1]
            .clone()
            .with_mass(TripMass::Table(model.mass_kg() + 400.0));
        let with_table = calibrate_trips(
            &model,
            &[aux],
            &known,
            &[],
            60.0,
            OwnEffects::Refit,
            Some(prior),
        )
        .unwrap();
        let names: Vec<&str> = with_table
            .trip_payloads
            .iter()
            .map(|p| p.trip.as_str())
            .collect();
        assert_eq!(names, vec![trips[0].name.as_str(), trips[2].name.as_str()]);
        // one global load alone takes part of the payloads' energy
        let plain = calibrate(&model, &[aux], &trips, &[], 60.0).unwrap();
        assert!(
            (plain.fitted[0].value / 1500.0 - 1.0).abs() > 0.01,
            "{:?}",
            plain.fitted
        );
        // a global payload next to per-trip payloads is refused
        assert!(calibrate_trips(
            &model,
            &[payload],
            &trips,
            &[],
            60.0,
            OwnEffects::Refit,
            Some(prior)
        )
        .is_err());
    }

    #[test]
    fn cornering_drag_is_recovered_from_its_start_value() {
        // c = 1/C_α for C_α = 45 000 N/rad: five orders of magnitude below the other
        // parameters; the fit starts at 1e-6 and must move to it
        let model = minibus();
        let cornering = by_name("cornering").unwrap();
        let truth_c = 1.0 / 45_000.0;
        let trips: Vec<Trip> = [0.0, 1.0, 2.0]
            .iter()
            .map(|&ph| trip(&model, &[(cornering, vec![truth_c])], ph))
            .collect();
        let cal = calibrate(&model, &[cornering], &trips, &[], 60.0).unwrap();
        let got = cal.fitted[0].value;
        assert!(
            (got / truth_c - 1.0).abs() < 0.01,
            "fitted {got:.4e}, truth {truth_c:.4e}: {:?}",
            cal.warnings
        );
        // jointly with an auxiliary load of 1 500 W (parameters of order 1e3 and 1e-5)
        let aux = by_name("aux").unwrap();
        let trips: Vec<Trip> = [0.0, 1.0, 2.0]
            .iter()
            .map(|&ph| {
                trip(
                    &model,
                    &[(cornering, vec![truth_c]), (aux, vec![1500.0])],
                    ph,
                )
            })
            .collect();
        let cal = calibrate(&model, &[aux, cornering], &trips, &[], 60.0).unwrap();
        let value = |name: &str| cal.fitted.iter().find(|f| f.effect == name).unwrap().value;
        assert!(
            (value("cornering") / truth_c - 1.0).abs() < 0.01,
            "{:?}",
            cal.fitted
        );
        assert!(
            (value("aux") / 1500.0 - 1.0).abs() < 0.01,
            "{:?}",
            cal.fitted
        );
    }

    #[test]
    fn an_impossible_fit_is_flagged_and_kept_out_of_the_vehicle() {
        // the data draw 3 kW less than the nominal 300 W auxiliary load: a negative load
        let model = minibus();
        let aux = by_name("aux").unwrap();
        let trips: Vec<Trip> = [0.0, 1.0]
            .iter()
            .map(|&ph| trip(&model, &[(aux, vec![-3000.0])], ph))
            .collect();
        let cal = calibrate(&model, &[aux], &trips, &[], 60.0).unwrap();
        assert!(
            (cal.fitted[0].value + 3000.0).abs() < 1.0,
            "{:?}",
            cal.fitted
        );
        assert_eq!(cal.rejected, vec!["aux".to_string()]);
        assert!(cal.specs.is_empty());
        assert!(cal.calibrated.specs().is_empty());
        assert!(
            cal.warnings
                .iter()
                .any(|w| w.contains("physically implausible") && w.contains("negative")),
            "{:?}",
            cal.warnings
        );
    }

    #[test]
    fn road_load_keeps_to_physical_bounds() {
        // a constant 3 kW load is what the data show; road load can only mimic it with an f0
        // far above C_rr·m·g: the fit stops at its bound (3 × C_rr·m·g) and says so
        let model = minibus();
        let n = *model.nominal();
        let f0 = n.mass_kg * crate::vehicle::body::GRAVITY_MPS2 * n.crr;
        let aux = by_name("aux").unwrap();
        let road = by_name("road_load").unwrap();
        let trips: Vec<Trip> = [0.0, 1.0]
            .iter()
            .map(|&ph| trip(&model, &[(aux, vec![3000.0])], ph))
            .collect();
        let cal = calibrate(&model, &[road], &trips, &[], 60.0).unwrap();
        let v = |p: &str| cal.fitted.iter().find(|f| f.parameter == p).unwrap();
        assert!(
            v("f0_n").value <= 3.0 * f0 * (1.0 + 1e-9),
            "{:?}",
            cal.fitted
        );
        assert!(v("f1_n_s_per_m").value >= 0.0);
        assert_eq!(v("f0_n").upper, 3.0 * f0);
        assert!(
            cal.warnings.iter().any(|w| w.contains("sits on its bound")),
            "{:?}",
            cal.warnings
        );
    }
}
