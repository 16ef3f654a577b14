//! Diagnosis: which effect of the [`REGISTRY`] best explains what the nominal model misses.
//!
//! The residual is judged on energy over windows (default 60 s) rather than on noisy
//! per-sample power: for window w of any trip, r_w(θ) = E_measured,w − E_model,w(θ). Each
//! candidate effect is fitted alone by bounded least squares ([`crate::measure::fit`]); its
//! explained fraction is 1 − SSE(θ̂)/SSE₀, and it is **significant** when the Bayesian
//! information criterion improves strongly, ΔBIC = n·ln(SSE₀/SSE(θ̂)) − k·ln n > 10 (Kass &
//! Raftery 1995: "very strong" evidence), it explains at least a quarter of the residual, and
//! it is large enough to matter: it changes the modelled trip energy by at least 1 % (a
//! voltage effect: the modelled voltage sag by at least 10 %).
//! Candidates are ranked by ΔBIC, so that an effect with more parameters must earn them (a
//! three-parameter road-load model can mimic a constant load almost as well as the load itself).
//! When nothing is significant the diagnosis says so: the model is then as good as the data
//! can tell. Effects in the voltage channel (battery resistance) are judged the same way on
//! the steps of the terminal-voltage residual against the steps of the logged current
//! ([`Trip::voltage_residual_steps`]), which the slow drift of the open-circuit voltage with
//! SoC does not disturb.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::effects::{Channel, Effect, REGISTRY};
use crate::measure::evidence::{bins, energy_residuals, sse, voltage_residuals, Bins};
use crate::measure::fit::{fit_params, identifiability_warnings};
use crate::measure::model::Model;
use crate::measure::trip::Trip;

/// Settings of a diagnosis.
#[derive(Debug, Clone, PartialEq)]
pub struct DiagnoseSettings {
    /// Energy window [s] (default 60).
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

/// The model with one effect at `p` added (the base model when it cannot be built: a SEM
/// car whose parameters the values would make invalid).
fn with_one(base: &Model, effect: &'static dyn Effect, p: &[f64]) -> Option<Model> {
    base.with(&[(effect, p.to_vec())]).ok()
}

/// Ranks every registered effect that applies to the model, each fitted alone on top of the
/// model's own effects.
pub fn diagnose(model: &Model, trips: &[Trip], settings: &DiagnoseSettings) -> Diagnosis {
    let wins: Vec<Bins> = trips.iter().map(|t| bins(t, settings.window_s)).collect();
    let nom = *model.nominal();
    let e0 = energy_residuals(model, trips, &wins);
    let v0 = voltage_residuals(model, trips);
    let (sse_e0, sse_v0) = (sse(&e0), sse(&v0));
    let baseline = mean_abs_trip_error(model, trips);
    let mut out = Vec::new();
    for &effect in REGISTRY.iter().filter(|e| e.applies_to(model.kind())) {
        let (n, sse0) = match effect.channel() {
            Channel::Energy => (e0.len(), sse_e0),
            Channel::Voltage => (v0.len(), sse_v0),
        };
        let spec = effect.params_for(&nom);
        let k = spec.len();
        if n <= k + 1 || sse0 <= 0.0 {
            continue;
        }
        let residuals = |p: &[f64]| -> Vec<f64> {
            let Some(m) = with_one(model, effect, p) else {
                return vec![f64::MAX.sqrt(); n];
            };
            match effect.channel() {
                Channel::Energy => energy_residuals(&m, trips, &wins),
                Channel::Voltage => voltage_residuals(&m, trips),
            }
        };
        let mut fit = fit_params(residuals, &spec);
        crate::effects::normalize_angles(effect, &mut fit.params);
        let with = with_one(model, effect, &fit.params).unwrap_or_else(|| model.clone());
        let explained = (1.0 - fit.sse / sse0).max(0.0);
        let delta_bic = n as f64 * (sse0 / fit.sse.max(1e-300)).ln() - k as f64 * (n as f64).ln();
        let size = match effect.channel() {
            Channel::Energy => energy_change(&with, model, trips) >= settings.min_energy_change,
            Channel::Voltage => {
                voltage_change(&with, model, trips) >= 10.0 * settings.min_energy_change
            }
        };
        // a physically impossible fit is never the answer, however well it fits
        let implausible = effect.implausible(&fit.params, &nom);
        let significant = delta_bic > settings.min_delta_bic
            && explained >= settings.min_explained
            && size
            && implausible.is_empty();
        let mut warnings = identifiability_warnings(effect, &fit);
        warnings.extend(
            implausible
                .iter()
                .map(|w| format!("physically implausible, so not significant: {w}")),
        );
        let after = match effect.channel() {
            Channel::Energy => mean_abs_trip_error(&with, trips),
            Channel::Voltage => baseline,
        };
        out.push(Candidate {
            name: effect.name().into(),
            channel: effect.channel(),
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
            values: fit.params.clone(),
        });
    }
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
    let top = out.iter().find(|c| c.significant).map(|c| c.name.clone());
    let verdict = match out.iter().find(|c| c.significant) {
        Some(c) => {
            let mut v = format!(
                "most likely missing: {} ({:.0} % of the residual explained). {}",
                c.name,
                100.0 * c.explained_fraction,
                c.explanation
            );
            // a runner-up within 2 of ΔBIC is not distinguishable (Kass & Raftery)
            if let Some(r) = out
                .iter()
                .filter(|o| o.significant && o.name != c.name && o.channel == c.channel)
                .find(|o| c.delta_bic - o.delta_bic < 2.0)
            {
                v.push_str(&format!(
                    " Note: {} explains these data almost as well (ΔBIC {:.1} against {:.1}); the data cannot tell the two apart.",
                    r.name, r.delta_bic, c.delta_bic
                ));
            }
            v
        }
        None => "nothing significant: no candidate effect explains the residual better than the noise; the nominal model is as good as these data can tell".into(),
    };
    Diagnosis {
        effects: out,
        top,
        verdict,
        windows: e0.len(),
        baseline_mean_abs_trip_error_pct: baseline,
    }
}
