//! Diagnosis: which effect of the [`REGISTRY`] best explains what the nominal model misses.
//!
//! The residual is judged on energy over regime-split windows rather than on noisy
//! per-sample power: for bin b (the intervals of one 60 s window in one driving regime),
//! r_b(θ) = E_measured,b − E_model,b(θ), each regime with a variance of its own
//! ([`crate::measure::evidence`]). Each candidate effect is fitted (together with the effects
//! the model already has, refitted) by maximum likelihood; with L the profile −2
//! log-likelihood, the gain is L₀ − L(θ̂) and it is **significant** when the Bayesian
//! information criterion improves strongly, ΔBIC = L₀ − L(θ̂) − k·ln n > 10 (Kass & Raftery
//! 1995: "very strong" evidence), it explains at least a quarter of the residual energy of
//! the whole windows (1 − SSE/SSE₀ of the window sums), and it is large enough to
//! matter: it changes the modelled trip energy by at least 1 % (a voltage effect: the
//! modelled voltage sag by at least 10 %).
//! Candidates are ranked by ΔBIC, so that an effect with more parameters must earn them (a
//! three-parameter road-load model can mimic a constant load almost as well as the load itself).
//! When nothing is significant the diagnosis says so: the model is then as good as the data
//! can tell. Effects in the voltage channel (battery resistance) are judged the same way on
//! the steps of the terminal-voltage residual against the steps of the logged current
//! ([`Trip::voltage_residual_steps`]), which the slow drift of the open-circuit voltage with
//! SoC does not disturb.

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::Serialize;

use crate::effects::{by_name, Channel, Effect, EffectList, Param, REGISTRY};
use crate::measure::evidence::{
    bins, energy_evidence, fit_classed, sse, voltage_residuals, Bins, ClassedFit, Classes,
};
use crate::measure::fit::identifiability_warnings;
use crate::measure::lookahead::{look_ahead, PairChoice};
use crate::measure::model::Model;
use crate::measure::trip::Trip;

/// Settings of a diagnosis.
#[derive(Debug, Clone, PartialEq)]
pub struct DiagnoseSettings {
    /// Energy window [s] (default 60); each window is split by regime.
    pub window_s: f64,
    /// ΔBIC above which an effect is significant (default 10).
    pub min_delta_bic: f64,
    /// Smallest explained fraction of a significant effect (default 0.25).
    pub min_explained: f64,
    /// Smallest practical size: a significant energy effect must change the modelled trip
    /// energy by at least this fraction on average (default 0.01), and a voltage effect the
    /// modelled voltage sag by at least ten times that (default 0.1 of the nominal R·I).
    pub min_energy_change: f64,
}

impl Default for DiagnoseSettings {
    fn default() -> Self {
        DiagnoseSettings {
            window_s: 60.0,
            min_delta_bic: 10.0,
            min_explained: 0.25,
            min_energy_change: 0.01,
        }
    }
}

/// One candidate's verdict.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    pub name: String,
    pub channel: Channel,
    pub explained_fraction: f64,
    pub significant: bool,
    pub delta_bic: f64,
    pub parameters: BTreeMap<String, f64>,
    /// Standard deviation of each parameter; `null` in JSON when the data do not determine it.
    #[serde(serialize_with = "crate::io::finite::map_null_if_not_finite")]
    pub uncertainty: BTreeMap<String, f64>,
    pub explanation: String,
    /// Mean |trip energy error| with the effect fitted [%].
    pub mean_abs_trip_error_pct: f64,
    /// Parameters not determined by the data (on a bound, or correlated beyond 0.95).
    pub warnings: Vec<String>,
    /// Whether the fit would have been significant but for a physically impossible size.
    pub only_implausible: bool,
    #[serde(skip)]
    pub values: Vec<f64>,
}

/// The diagnosis.
#[derive(Debug, Clone, Serialize)]
pub struct Diagnosis {
    /// Candidates, best first.
    pub effects: Vec<Candidate>,
    /// Name of the top significant effect, or None when nothing is significant.
    pub top: Option<String>,
    /// A sentence for the user.
    pub verdict: String,
    /// When a pair of two other effects beat the single-effect ranking's pick alone and
    /// every pair with it ([`crate::measure::lookahead`]): which effect it named first
    /// instead.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pair: Option<PairChoice>,
    /// Number of energy bins (regime-split windows).
    pub windows: usize,
    /// Mean |trip energy error| of the nominal model [%].
    pub baseline_mean_abs_trip_error_pct: f64,
}

/// Mean over trips of |E(with) − E(without)| / |E_measured|.
fn energy_change(with: &Model, without: &Model, trips: &[Trip]) -> f64 {
    let mut acc = 0.0;
    let mut n = 0.0;
    for trip in trips {
        let Some(meas) = &trip.measured_j else {
            continue;
        };
        let m: f64 = meas.iter().sum();
        let a: f64 = trip.model_j(with).iter().sum();
        let b: f64 = trip.model_j(without).iter().sum();
        acc += (a - b).abs() / m.abs().max(1.0);
        n += 1.0;
    }
    if n > 0.0 {
        acc / n
    } else {
        0.0
    }
}

/// RMS change of the modelled terminal voltage, relative to the RMS of the nominal voltage
/// sag R·I.
fn voltage_change(with: &Model, without: &Model, trips: &[Trip]) -> f64 {
    let r = without.nominal().battery_resistance_ohm;
    let (mut d2, mut s2) = (0.0, 0.0);
    for trip in trips {
        let (Some(a), Some(b), Some(i)) = (
            trip.model_voltage_v(with),
            trip.model_voltage_v(without),
            &trip.current_a,
        ) else {
            continue;
        };
        for k in 0..a.len() {
            d2 += (a[k] - b[k]).powi(2);
            s2 += (r * i[k]).powi(2);
        }
    }
    if s2 > 0.0 {
        (d2 / s2).sqrt()
    } else {
        0.0
    }
}

fn mean_abs_trip_error(model: &Model, trips: &[Trip]) -> f64 {
    crate::measure::compare::compare(model, trips, 1e9)
        .overall
        .mean_abs_trip_error_pct
}

/// What one candidate is fitted against: the evidence of its channel and the model's own
/// effects, refitted with it.
struct Setting<'a> {
    base: &'a Model,
    own: &'a EffectList,
    trips: &'a [Trip],
    wins: &'a [Bins],
}

impl Setting<'_> {
    /// The own effects (from their values, unless `own` is false) and then `extras`, as one
    /// parameter list, with the function that splits a parameter vector back into effects.
    fn params(&self, extras: &[&'static dyn Effect], own: bool) -> (EffectList, Vec<Param>) {
        let nom = self.base.nominal();
        let mut set: EffectList = if own { self.own.clone() } else { Vec::new() };
        for e in extras {
            set.push((*e, e.params_for(nom).iter().map(|p| p.initial).collect()));
        }
        let spec = set
            .iter()
            .flat_map(|(e, v)| {
                e.params_for(nom)
                    .into_iter()
                    .zip(v.clone())
                    .map(|(mut p, x)| {
                        p.initial = x.clamp(p.lower, p.upper);
                        p
                    })
            })
            .collect();
        (set, spec)
    }

    /// Fits `set` (the starting values in `spec`) on the channel's evidence; with `report`,
    /// also the values to report corrected for a noisy regressor ([`ClassedFit::reported`]).
    fn fit(
        &self,
        set: &EffectList,
        spec: &[Param],
        channel: Channel,
        classes: &Classes,
        report: bool,
    ) -> (ClassedFit, Model) {
        let split = |x: &[f64]| split_values(set, x);
        let n = classes.len();
        let residuals = |x: &[f64]| -> Vec<f64> {
            let Ok(m) = self.base.with(&split(x)) else {
                return vec![f64::MAX.sqrt(); n];
            };
            match channel {
                Channel::Energy => energy_evidence(&m, self.trips, self.wins).scaled(),
                Channel::Voltage => voltage_residuals(&m, self.trips),
            }
        };
        let mut fit = fit_classed(residuals, spec, classes);
        let mut at = 0;
        for (e, v) in set {
            crate::effects::normalize_angles(*e, &mut fit.fit.params[at..at + v.len()]);
            at += v.len();
        }
        let with = self
            .base
            .with(&split(&fit.fit.params))
            .unwrap_or_else(|_| self.base.clone());
        // the ranking is the maximum-likelihood fit's; the size it reports is corrected for a
        // noisy regressor, as calibrate's is (crate::measure::eiv)
        if !report {
            return (fit, with);
        }
        let effects: Vec<&'static dyn Effect> = set.iter().map(|(e, _)| *e).collect();
        let evidence = crate::measure::eiv::Evidence {
            train: self.trips,
            wins: self.wins,
            rows: n,
        };
        let noisy = crate::measure::eiv::columns(&effects, spec, &fit.fit.params, &with, &evidence);
        if let Some(c) = crate::measure::eiv::correct(residuals, spec, &fit.fit, classes, &noisy) {
            fit.reported = Some((c.params, c.sd));
        }
        (fit, with)
    }
}

/// The effects of `set` with the values of `x`, in order.
fn split_values(set: &EffectList, x: &[f64]) -> EffectList {
    let mut at = 0;
    set.iter()
        .map(|(e, v)| {
            let p = x[at..at + v.len()].to_vec();
            at += v.len();
            (*e, p)
        })
        .collect()
}

/// The model without the effects it carries that change the modelled energy, and those
/// effects (refitted with every energy candidate). A carried effect of the voltage channel (a
/// pack resistance) stays in the model at its value: it changes no modelled energy, so the
/// energy evidence cannot determine it, and refitted there its zero slope made the joint fit
/// singular and every candidate "not identifiable".
fn energy_refit(model: &Model) -> (Model, EffectList) {
    let (base, own) = model.release_folded();
    let (energy, voltage): (EffectList, EffectList) = own
        .into_iter()
        .partition(|(e, _)| e.channel() == Channel::Energy);
    match base.with(&voltage) {
        Ok(with) => (with, energy),
        // (never on a simple EV) refit them all, as before
        Err(_) => (base, energy.into_iter().chain(voltage).collect()),
    }
}

/// Ranks every registered effect that applies to the model, each fitted together with the
/// model's own effects (refitted from their values: an effect fitted alone earlier has
/// absorbed part of what the next one explains), on regime-split windows with a variance
/// per regime ([`crate::measure::evidence`]).
pub fn diagnose(model: &Model, trips: &[Trip], settings: &DiagnoseSettings) -> Diagnosis {
    let wins: Vec<Bins> = trips.iter().map(|t| bins(t, settings.window_s)).collect();
    let nom = *model.nominal();
    let (base, own) = energy_refit(model);
    let setting = Setting {
        base: &base,
        own: &own,
        trips,
        wins: &wins,
    };
    let ev0 = energy_evidence(model, trips, &wins);
    let v0 = voltage_residuals(model, trips);
    let energy_classes = Classes::of_energy(&ev0).floored(&ev0.scaled());
    let voltage_classes = Classes::single(v0.len()).floored(&v0);
    // the baseline: the model with its own effects refitted alone
    let (null_energy, null_model) = if own.is_empty() {
        (energy_classes.profile(&ev0.scaled()), model.clone())
    } else {
        let (set, spec) = setting.params(&[], true);
        let (f, m) = setting.fit(&set, &spec, Channel::Energy, &energy_classes, false);
        (f.profile.min(energy_classes.profile(&ev0.scaled())), m)
    };
    let null_voltage = voltage_classes.profile(&v0);
    let null_windows_sse = sse(&energy_evidence(&null_model, trips, &wins).window_residuals_j());
    let baseline = mean_abs_trip_error(model, trips);
    // one candidate's fit and verdict (None when the data cannot fit it)
    let judge = |effect: &'static dyn Effect| -> Option<Candidate> {
        let channel = effect.channel();
        let (classes, null) = match channel {
            Channel::Energy => (&energy_classes, null_energy),
            Channel::Voltage => (&voltage_classes, null_voltage),
        };
        let n = classes.len();
        let spec = effect.params_for(&nom);
        let k = spec.len();
        if n <= k + 1 || (channel == Channel::Voltage && sse(&v0) <= 0.0) {
            return None;
        }
        // a voltage effect is fitted alone: the energy effects do not change the voltage
        let refit_own = channel == Channel::Energy;
        let (set, all) = setting.params(&[effect], refit_own);
        // only the candidate's own values are reported: corrected when its regressor is noisy
        let report = effect.noisy_param().is_some();
        let (cf, with) = setting.fit(&set, &all, channel, classes, report);
        let at = all.len() - k;
        let mut fit = cf.fit.slice(at..all.len());
        // judged on the fit's own values; reported corrected for a noisy regressor
        let ranked = fit.params.clone();
        if let Some((p, sd)) = &cf.reported {
            fit.params = p[at..all.len()].to_vec();
            fit.sd = sd[at..all.len()].to_vec();
        }
        // the same model without the candidate: its size is judged against that
        let without = base
            .with(&split_values(&set, &cf.fit.params)[..set.len() - 1])
            .unwrap_or_else(|_| null_model.clone());
        let gain = null - cf.profile;
        let explained = match channel {
            Channel::Energy => {
                let after = sse(&energy_evidence(&with, trips, &wins).window_residuals_j());
                (1.0 - after / null_windows_sse.max(1e-300)).max(0.0)
            }
            Channel::Voltage => (1.0 - (-gain / n as f64).exp()).max(0.0),
        };
        let delta_bic = gain - k as f64 * (n as f64).ln();
        let size = match channel {
            Channel::Energy => energy_change(&with, &without, trips) >= settings.min_energy_change,
            Channel::Voltage => {
                voltage_change(&with, &without, trips) >= 10.0 * settings.min_energy_change
            }
        };
        // a physically impossible fit is never the answer, however well it fits
        let implausible = effect.implausible(&ranked, &nom);
        let strong = delta_bic > settings.min_delta_bic && explained >= settings.min_explained;
        let significant = strong && size && implausible.is_empty();
        let only_implausible = strong && size && !implausible.is_empty();
        let mut warnings = identifiability_warnings(effect, &fit);
        warnings.extend(
            implausible
                .iter()
                .map(|w| format!("physically implausible, so not significant: {w}")),
        );
        let after = match channel {
            Channel::Energy => mean_abs_trip_error(&with, trips),
            Channel::Voltage => baseline,
        };
        Some(Candidate {
            name: effect.name().into(),
            channel,
            explained_fraction: explained,
            significant,
            delta_bic,
            parameters: spec
                .iter()
                .zip(&fit.params)
                .map(|(p, v)| (p.name.to_string(), *v))
                .collect(),
            uncertainty: spec
                .iter()
                .zip(&fit.sd)
                .map(|(p, v)| (p.name.to_string(), *v))
                .collect(),
            explanation: effect.explain(&fit.params, &fit.sd, &nom),
            mean_abs_trip_error_pct: after,
            warnings,
            only_implausible,
            values: ranked,
        })
    };
    // every candidate is fitted on its own, so they are fitted in parallel; the list keeps
    // the registry's order, and each fit is the same at any number of threads
    let candidates: Vec<&'static dyn Effect> = REGISTRY
        .iter()
        .copied()
        .filter(|e| e.candidate() && e.applies_to(model.kind()))
        // one already in the model is refitted with every other candidate
        .filter(|e| !own.iter().any(|(o, _)| o.name() == e.name()))
        .collect();
    let mut out: Vec<Candidate> = candidates.par_iter().filter_map(|&e| judge(e)).collect();
    // rank by the information criterion, which weighs the fit against the parameters spent
    // ΔBIC is only comparable within a channel (the voltage channel has one residual per
    // sample, the energy channel one per window): energy effects first, as they are what
    // the energy prediction lacks; a voltage effect is the top one only when no energy
    // effect is significant
    let channel_rank = |c: &Candidate| u8::from(c.channel != Channel::Energy);
    out.sort_by(|a, b| {
        b.significant
            .cmp(&a.significant)
            .then(channel_rank(a).cmp(&channel_rank(b)))
            .then(b.delta_bic.total_cmp(&a.delta_bic))
            .then(b.explained_fraction.total_cmp(&a.explained_fraction))
    });
    let nested_over = prefer_nested(&mut out, settings.min_delta_bic);
    let pair = pair_look_ahead(
        &mut out,
        &setting,
        (null_energy, &energy_classes),
        settings.min_delta_bic,
    );
    let top = out.iter().find(|c| c.significant).map(|c| c.name.clone());
    let verdict = match out.iter().find(|c| c.significant) {
        Some(c) => {
            let mut v = format!(
                "most likely missing: {} ({:.0} % of the residual explained). {}",
                c.name,
                100.0 * c.explained_fraction,
                c.explanation
            );
            if !v.ends_with('.') {
                v.push('.');
            }
            if let Some(p) = &pair {
                v.push_str(&format!(
                    " Note: {} fits best alone, but {} with {} explains the data better together (joint ΔBIC {:.1}) than {} with any partner (at best with {}: {:.1}), so {} is named first.",
                    p.replaced,
                    p.pair[0],
                    p.pair[1],
                    p.pair_delta_bic,
                    p.replaced,
                    p.best_with_replaced.iter().find(|n| **n != p.replaced).map_or("?", String::as_str),
                    p.best_with_replaced_delta_bic,
                    p.named
                ));
            } else if let Some((general, bic)) = &nested_over {
                v.push_str(&format!(
                    " Note: {general} fits slightly better (ΔBIC {bic:.1} against {:.1}) but contains {} as a special case, and its extra parameters do not beat it by the significance margin of {:.0}.",
                    c.delta_bic, c.name, settings.min_delta_bic
                ));
            }
            // a runner-up within 2 of ΔBIC is not distinguishable (Kass & Raftery)
            if let Some(r) = out
                .iter()
                .filter(|o| o.significant && o.name != c.name && o.channel == c.channel)
                .filter(|o| nested_over.as_ref().is_none_or(|(g, _)| *g != o.name))
                .filter(|o| pair.as_ref().is_none_or(|p| p.replaced != o.name))
                .find(|o| c.delta_bic - o.delta_bic < 2.0)
            {
                v.push_str(&format!(
                    " Note: {} explains these data almost as well (ΔBIC {:.1} against {:.1}); the data cannot tell the two apart.",
                    r.name, r.delta_bic, c.delta_bic
                ));
            }
            v
        }
        None => match out.iter().find(|c| c.only_implausible) {
            // the residual has an effect's signature, but only at a size no vehicle shows
            Some(c) => format!(
                "nothing physical found: {} has the residual's signature (ΔBIC {:.1}, {:.0} % explained) only at a physically impossible size (see the warnings); the cause is missing from the candidates, or the data are too few to tell",
                c.name,
                c.delta_bic,
                100.0 * c.explained_fraction
            ),
            None => "nothing significant: no candidate effect explains the residual better than the noise; the nominal model is as good as these data can tell".into(),
        },
    };
    Diagnosis {
        effects: out,
        top,
        verdict,
        pair,
        windows: ev0.residual_j.len(),
        baseline_mean_abs_trip_error_pct: baseline,
    }
}

/// The one-step look-ahead of [`crate::measure::lookahead`] on the ranked candidates `out`
/// (energy channel; `null` its profile −2 log-likelihood without a new effect, over
/// `classes`): when a pair without the pick wins, its member named first is moved to the
/// front.
fn pair_look_ahead(
    out: &mut [Candidate],
    setting: &Setting,
    (null, classes): (f64, &Classes),
    margin: f64,
) -> Option<PairChoice> {
    out.first()
        .filter(|c| c.significant && c.channel == Channel::Energy)?;
    let nom = *setting.base.nominal();
    let ln_n = (classes.len() as f64).ln();
    let joint = |a: &str, b: &str| -> Option<f64> {
        let (ea, eb) = (by_name(a).ok()?, by_name(b).ok()?);
        let (ka, kb) = (ea.params_for(&nom).len(), eb.params_for(&nom).len());
        if classes.len() <= ka + kb + 1 {
            return None;
        }
        let (set, spec) = setting.params(&[ea, eb], true);
        let (cf, _) = setting.fit(&set, &spec, Channel::Energy, classes, false);
        let at = spec.len() - ka - kb;
        let p = &cf.fit.params;
        let plausible = ea.implausible(&p[at..at + ka], &nom).is_empty()
            && eb.implausible(&p[at + ka..], &nom).is_empty();
        plausible.then(|| null - cf.profile - (ka + kb) as f64 * ln_n)
    };
    let contains = |a: &str, b: &str| by_name(a).is_ok_and(|e| e.contains().contains(&b));
    let choice = {
        let ranked: Vec<(&str, f64)> = out
            .iter()
            .filter(|c| c.significant && c.channel == Channel::Energy)
            .map(|c| (c.name.as_str(), c.delta_bic))
            .collect();
        look_ahead(&ranked, margin, joint, contains)?
    };
    let at = out.iter().position(|c| c.name == choice.named)?;
    out[..=at].rotate_right(1);
    Some(choice)
}

/// Moves a nested effect ahead of the more general one that contains it
/// ([`Effect::contains`]) when the general one is first but better by no more than `margin`
/// of ΔBIC (both significant, the same channel): the extension is a model comparison of its
/// own, nested against general, and must be significant as any effect must be. Returns the
/// general effect's (name, ΔBIC) when it was moved behind.
fn prefer_nested(out: &mut [Candidate], margin: f64) -> Option<(String, f64)> {
    let first = out.iter().position(|c| c.significant)?;
    let general = &out[first];
    let contains = REGISTRY
        .iter()
        .find(|e| e.name() == general.name)
        .map_or(&[][..], |e| e.contains());
    let nested = out.iter().position(|o| {
        o.significant
            && o.channel == general.channel
            && contains.contains(&o.name.as_str())
            && general.delta_bic - o.delta_bic <= margin
    })?;
    let moved = (general.name.clone(), general.delta_bic);
    out[first..=nested].rotate_right(1);
    Some(moved)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn candidate(name: &str, delta_bic: f64) -> Candidate {
        Candidate {
            name: name.into(),
            channel: Channel::Energy,
            explained_fraction: 0.9,
            significant: true,
            delta_bic,
            parameters: BTreeMap::new(),
            uncertainty: BTreeMap::new(),
            explanation: String::new(),
            mean_abs_trip_error_pct: 1.0,
            warnings: Vec::new(),
            only_implausible: false,
            values: Vec::new(),
        }
    }

    /// A pack resistance the vehicle file carries changes no modelled energy: the energy
    /// candidates are fitted with it held at its value, and stay identifiable.
    #[test]
    fn a_carried_voltage_effect_does_not_make_the_energy_fits_singular() {
        use crate::effects::by_name;
        use crate::measure::calibrate::tests::{minibus, trip};
        let base = minibus();
        let aux = by_name("aux").unwrap();
        let trips: Vec<Trip> = (0..3)
            .map(|k| trip(&base, &[(aux, vec![1500.0])], k as f64))
            .collect();
        let r = by_name("battery_resistance").unwrap();
        let carried = base.with(&[(r, vec![0.02])]).unwrap();
        let d = diagnose(&carried, &trips, &DiagnoseSettings::default());
        assert_eq!(d.top.as_deref(), Some("aux"), "{:?}", d.verdict);
        let c = d.effects.iter().find(|c| c.name == "aux").unwrap();
        assert!(
            c.uncertainty.values().all(|sd| sd.is_finite()),
            "{:?} {:?}",
            c.uncertainty,
            c.warnings
        );
        assert!(
            !c.warnings.iter().any(|w| w.contains("not identifiable")),
            "{:?}",
            c.warnings
        );
        assert!(
            (c.parameters["extra_w"] - 1500.0).abs() < 15.0,
            "{:?}",
            c.parameters
        );
    }

    fn names(out: &[Candidate]) -> Vec<&str> {
        out.iter().map(|c| c.name.as_str()).collect()
    }

    #[test]
    fn a_nested_effect_is_named_unless_the_general_one_beats_it_by_the_margin() {
        // road load better by 7.4: not by the margin of 10, so crr_speed is named
        let mut out = vec![
            candidate("road_load", 305.8),
            candidate("drive_efficiency", 100.0),
            candidate("crr_speed", 298.4),
        ];
        let moved = prefer_nested(&mut out, 10.0);
        assert_eq!(moved, Some(("road_load".into(), 305.8)));
        assert_eq!(names(&out), ["crr_speed", "road_load", "drive_efficiency"]);
        // better by 12: the road load's extra parameters earn their place
        let mut out = vec![candidate("road_load", 310.4), candidate("crr_speed", 298.4)];
        assert_eq!(prefer_nested(&mut out, 10.0), None);
        assert_eq!(names(&out), ["road_load", "crr_speed"]);
        // not nested: the order stays
        let mut out = vec![candidate("payload", 305.8), candidate("crr_speed", 300.0)];
        assert_eq!(prefer_nested(&mut out, 10.0), None);
        // a nested candidate that is not significant is not moved up
        let mut out = vec![candidate("road_load", 305.8), candidate("crr_speed", 300.0)];
        out[1].significant = false;
        assert_eq!(prefer_nested(&mut out, 10.0), None);
    }
}
