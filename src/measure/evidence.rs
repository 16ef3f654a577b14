//! The evidence a diagnosis and a calibration judge a model by: the residual (measured −
//! model) of the battery energy summed over bins of each trip, and the steps of the terminal
//! voltage residual.
//!
//! **Regime-split windows.** A bin is the set of intervals of one window (default 60 s) that
//! share a driving regime ([`Regime`]: standing, cornering, other moving). Its residual is
//! r_b(θ) = Σ_{k ∈ b} (E_measured,k − E_model,k(θ)). A window keeps where in it the energy is
//! missing: a load drawn at all times shows in the standing bins in proportion to their time,
//! where no traction or braking effect can reach; a cornering drag in the cornering bins.
//! Traction and braking stay together in the moving bin of a window: split apart, the
//! elevation noise no longer cancels along the window (m·g·δh at every change between them),
//! and an effect that acts in one of them only is not charged for what the model misses in
//! the other (on the BMW i3 summer trip, a regen surplus in braking made the A/C load lose
//! to a traction-only drive-efficiency change).
//!
//! **A variance per regime.** The noise of a bin differs by regime by orders of magnitude: a
//! standing bin carries only the power meter's noise, a moving bin the climb energy of the
//! elevation noise (m·g·δh per regime change, 25 kJ per metre on a 2.6 t bus) and the speed
//! noise. Each bin is modelled as r_b = (signal) + ε_b with ε_b ~ N(0, σ_c²·τ_b), τ_b the bin's
//! duration [s] and σ_c² unknown per regime class c. Maximising the likelihood over the σ_c²
//! leaves the profile
//!
//! L(θ) = Σ_c n_c·ln(S_c(θ)/n_c),  S_c = Σ_{b ∈ c} r_b(θ)²/τ_b,
//!
//! (−2 log-likelihood up to a constant), minimised by iteratively reweighted least squares
//! ([`fit_classed`]: weights 1/σ̂_c² from the last iterate). The information criterion is
//! BIC = L + k·ln n, so ΔBIC = L(θ₀) − L(θ̂) − k·ln n; with one class this is the familiar
//! n·ln(SSE₀/SSE) − k·ln n. The variances are estimated from the same residuals for every
//! candidate, so a regime whose residual a candidate cannot explain keeps its weight: a
//! traction-only effect cannot buy the standing bins that a constant load explains, and a
//! constant load cannot take a residual of the moving bins without spoiling the quiet
//! standing bins.
//! A class with fewer than [`MIN_CLASS_BINS`] bins is pooled with the moving class (its
//! variance could not be estimated).

use crate::effects::Param;
use crate::measure::fit::{fit_params, FitResult};
use crate::measure::model::Model;
use crate::measure::trip::Trip;

/// Below this mean speed an interval is standing [m/s].
pub const STANDING_BELOW_MPS: f64 = 0.5;
/// Above this lateral acceleration |v²κ| an interval is cornering [m/s²].
pub const CORNERING_ABOVE_MPS2: f64 = 1.0;
/// A regime class with fewer bins is pooled with the moving class.
pub const MIN_CLASS_BINS: usize = 8;

/// The driving regime of an interval, for the evidence (the first that applies).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Regime {
    /// Mean speed below [`STANDING_BELOW_MPS`].
    Standing = 0,
    /// Lateral acceleration above [`CORNERING_ABOVE_MPS2`].
    Cornering = 1,
    /// Any other moving interval: traction, braking and coasting together.
    Moving = 2,
}

/// Number of regime classes.
pub const REGIMES: usize = 3;

impl Regime {
    /// The regime of interval `iv`.
    pub fn of(iv: &crate::effects::Interval) -> Regime {
        if iv.speed_mps < STANDING_BELOW_MPS {
            Regime::Standing
        } else if iv.lateral_accel_mps2().abs() > CORNERING_ABOVE_MPS2 {
            Regime::Cornering
        } else {
            Regime::Moving
        }
    }
}

/// Window index ranges of a trip: consecutive intervals until `window_s` has passed.
pub fn windows(trip: &Trip, window_s: f64) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let (mut start, mut t) = (0usize, 0.0);
    for (k, iv) in trip.intervals.iter().enumerate() {
        t += iv.dt_s;
        if t >= window_s || k + 1 == trip.intervals.len() {
            out.push(start..k + 1);
            start = k + 1;
            t = 0.0;
        }
    }
    out
}

/// The residual bins of one trip: the bin each interval belongs to, bin = REGIMES·window +
/// regime, and what of them does not depend on the model (their durations, which are not
/// empty), worked out once for the many evaluations of a fit.
#[derive(Debug, Clone)]
pub struct Bins {
    pub of_interval: Vec<usize>,
    pub count: usize,
    /// Duration of each bin [s].
    pub duration_s: Vec<f64>,
    /// The bins with at least one interval, in order.
    pub non_empty: Vec<usize>,
}

/// Regime-split bins of a trip for windows of `window_s`.
pub fn bins(trip: &Trip, window_s: f64) -> Bins {
    let mut of_interval = vec![0; trip.intervals.len()];
    let ranges = windows(trip, window_s);
    let count = REGIMES * ranges.len();
    let mut duration_s = vec![0.0; count];
    let mut used = vec![false; count];
    for (w, range) in ranges.iter().enumerate() {
        for k in range.clone() {
            let iv = &trip.intervals[k];
            let bin = REGIMES * w + Regime::of(iv) as usize;
            of_interval[k] = bin;
            duration_s[bin] += iv.dt_s;
            used[bin] = true;
        }
    }
    Bins {
        of_interval,
        count,
        duration_s,
        non_empty: (0..count).filter(|&b| used[b]).collect(),
    }
}

/// The energy evidence: per non-empty bin its residual, regime class and duration.
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyEvidence {
    /// r_b = Σ (E_measured − E_model) [J].
    pub residual_j: Vec<f64>,
    /// Regime class of each bin (index into [`REGIMES`]).
    pub class: Vec<usize>,
    /// Duration τ_b [s].
    pub duration_s: Vec<f64>,
    /// The window of each bin (numbered over all trips).
    pub window: Vec<usize>,
}

impl EnergyEvidence {
    /// The exposure-scaled residuals r_b/√τ_b [J/√s].
    pub fn scaled(&self) -> Vec<f64> {
        self.residual_j
            .iter()
            .zip(&self.duration_s)
            .map(|(r, t)| r / t.max(1e-9).sqrt())
            .collect()
    }

    /// The residual of every whole window (the sum of its regime bins) [J].
    pub fn window_residuals_j(&self) -> Vec<f64> {
        let n = self.window.iter().max().map_or(0, |w| w + 1);
        let mut out = vec![0.0; n];
        for (r, &w) in self.residual_j.iter().zip(&self.window) {
            out[w] += r;
        }
        out
    }
}

/// The energy evidence of every trip with a measured energy.
pub fn energy_evidence(model: &Model, trips: &[Trip], bins: &[Bins]) -> EnergyEvidence {
    let mut out = EnergyEvidence {
        residual_j: Vec::new(),
        class: Vec::new(),
        duration_s: Vec::new(),
        window: Vec::new(),
    };
    let mut first_window = 0;
    for (trip, b) in trips.iter().zip(bins) {
        let Some(meas) = &trip.measured_j else {
            continue;
        };
        let mut acc = vec![0.0; b.count];
        for ((&bin, m), e) in b.of_interval.iter().zip(meas).zip(trip.model_j(model)) {
            acc[bin] += m - e;
        }
        for &bin in &b.non_empty {
            out.residual_j.push(acc[bin]);
            out.class.push(bin % REGIMES);
            out.duration_s.push(b.duration_s[bin]);
            out.window.push(first_window + bin / REGIMES);
        }
        first_window += b.count / REGIMES;
    }
    out
}

/// The energy residuals of every non-empty bin of every trip with a measured energy [J].
pub fn energy_residuals(model: &Model, trips: &[Trip], bins: &[Bins]) -> Vec<f64> {
    energy_evidence(model, trips, bins).residual_j
}

/// The steps of the terminal-voltage residual of every trip that logs voltage and current
/// ([`Trip::voltage_residual_steps`]).
pub fn voltage_residuals(model: &Model, trips: &[Trip]) -> Vec<f64> {
    let mut r = Vec::new();
    for trip in trips {
        if let Some(steps) = trip.voltage_residual_steps(model) {
            r.extend(steps);
        }
    }
    r
}

/// Sum of squares.
pub fn sse(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum()
}

/// The classes of a set of residuals, each with its own unknown variance: the class of every
/// residual after pooling the classes too small to estimate a variance.
#[derive(Debug, Clone, PartialEq)]
pub struct Classes {
    of: Vec<usize>,
    count: usize,
    /// Smallest variance of each class (so that noise-free data do not make a weight
    /// infinite): 10⁻¹² of the class's variance in the residuals given to [`Classes::floored`].
    floor: Vec<f64>,
    /// Classes whose variance is known to be 1 (standardised prior terms, [`Classes::then_prior`]).
    fixed: Vec<bool>,
}

/// The smallest variance a class may take, relative to its starting variance.
const VARIANCE_FLOOR: f64 = 1e-12;

impl Classes {
    /// One class for all `n` residuals.
    pub fn single(n: usize) -> Classes {
        Classes {
            of: vec![0; n],
            count: 1,
            floor: vec![f64::MIN_POSITIVE],
            fixed: vec![false],
        }
    }

    /// Classes from labels (any `usize`), a label with fewer than [`MIN_CLASS_BINS`]
    /// residuals pooled with `pool_into` (or, when that is small too, with the largest).
    pub fn from_labels(labels: &[usize], pool_into: usize) -> Classes {
        let max = labels.iter().copied().max().unwrap_or(0).max(pool_into) + 1;
        let mut n = vec![0usize; max];
        for &l in labels {
            n[l] += 1;
        }
        let largest = (0..max).max_by_key(|&l| n[l]).unwrap_or(0);
        let target = if n[pool_into] >= MIN_CLASS_BINS {
            pool_into
        } else {
            largest
        };
        let merged: Vec<usize> = labels
            .iter()
            .map(|&l| if n[l] >= MIN_CLASS_BINS { l } else { target })
            .collect();
        // renumber 0..count
        let mut id = vec![usize::MAX; max];
        let mut count = 0;
        let of = merged
            .iter()
            .map(|&l| {
                if id[l] == usize::MAX {
                    id[l] = count;
                    count += 1;
                }
                id[l]
            })
            .collect();
        Classes {
            of,
            count,
            floor: vec![f64::MIN_POSITIVE; count],
            fixed: vec![false; count],
        }
    }

    /// These classes with each variance floored at 10⁻¹² of its variance in `r`.
    pub fn floored(mut self, r: &[f64]) -> Classes {
        self.floor = self
            .sums(r)
            .iter()
            .zip(&self.fixed)
            .map(|(&(s, n), &fixed)| {
                if fixed {
                    1.0
                } else {
                    (VARIANCE_FLOOR * s / n.max(1) as f64).max(f64::MIN_POSITIVE)
                }
            })
            .collect();
        self
    }

    /// These classes followed by `n` residuals of one more class of their own.
    pub fn then(&self, n: usize) -> Classes {
        let mut of = self.of.clone();
        of.extend(std::iter::repeat_n(self.count, n));
        let mut floor = self.floor.clone();
        floor.push(f64::MIN_POSITIVE);
        let mut fixed = self.fixed.clone();
        fixed.push(false);
        Classes {
            of,
            count: self.count + 1,
            floor,
            fixed,
        }
    }

    /// These classes followed by `n` standardised prior terms z = (θ − μ)/σ, a class whose
    /// variance is known to be 1: each adds z² to L (a Gaussian prior, −2 log p(θ) up to a
    /// constant) and is never reweighted.
    pub fn then_prior(&self, n: usize) -> Classes {
        let mut c = self.then(n);
        c.floor[self.count] = 1.0;
        c.fixed[self.count] = true;
        c
    }

    /// The classes of the energy evidence (regimes, small ones pooled with the moving one).
    pub fn of_energy(ev: &EnergyEvidence) -> Classes {
        Classes::from_labels(&ev.class, Regime::Moving as usize)
    }

    /// Number of residuals.
    pub fn len(&self) -> usize {
        self.of.len()
    }

    /// Whether there are no residuals.
    pub fn is_empty(&self) -> bool {
        self.of.is_empty()
    }

    /// Σ of squares and count per class.
    fn sums(&self, r: &[f64]) -> Vec<(f64, usize)> {
        let mut s = vec![(0.0, 0usize); self.count];
        for (x, &c) in r.iter().zip(&self.of) {
            s[c].0 += x * x;
            s[c].1 += 1;
        }
        s
    }

    /// The profile −2 log-likelihood L = Σ_c n_c·ln(S_c/n_c) of residuals `r` (scaled by
    /// their exposure), each class with its own maximum-likelihood variance; a prior class
    /// of known variance 1 adds its S_c.
    pub fn profile(&self, r: &[f64]) -> f64 {
        self.sums(r)
            .iter()
            .zip(&self.floor)
            .zip(&self.fixed)
            .filter(|(((_, n), _), _)| *n > 0)
            .map(|((&(s, n), &f), &fixed)| {
                if fixed {
                    s
                } else {
                    n as f64 * (s / n as f64).max(f).ln()
                }
            })
            .sum()
    }

    /// The maximum-likelihood variance of each residual's class, S_c/n_c.
    pub(crate) fn variances(&self, r: &[f64]) -> Vec<f64> {
        let s = self.sums(r);
        self.of
            .iter()
            .map(|&c| {
                if self.fixed[c] {
                    1.0
                } else {
                    (s[c].0 / s[c].1.max(1) as f64).max(self.floor[c])
                }
            })
            .collect()
    }
}

/// Result of a fit with a variance per class.
#[derive(Debug, Clone)]
pub struct ClassedFit {
    /// The fit at the last weights (its `sse` is of the weighted residuals).
    pub fit: FitResult,
    /// The profile −2 log-likelihood at the optimum ([`Classes::profile`]).
    pub profile: f64,
    /// The values and standard deviations to report, when they differ from the fit's (a
    /// parameter corrected for its regressor's noise, [`crate::measure::eiv`]); the ranking
    /// and the model stay those of the fit.
    pub reported: Option<(Vec<f64>, Vec<f64>)>,
}

/// Maximum-likelihood fit of `params` when each residual's class has its own unknown
/// variance: iteratively reweighted least squares, each pass a bounded least-squares fit
/// ([`fit_params`]) of r_i/σ̂_c(i) with σ̂_c² = S_c/n_c of the previous pass, started where
/// that pass ended, until L changes by less than 10⁻³ (at most six passes). A stationary
/// point of the weighted fit is one of L, since ∂L/∂θ = Σ_c (n_c/S_c)·∂S_c/∂θ.
pub fn fit_classed<F>(residuals: F, params: &[Param], classes: &Classes) -> ClassedFit
where
    F: Fn(&[f64]) -> Vec<f64> + Sync,
{
    let start: Vec<f64> = params.iter().map(|p| p.initial).collect();
    let mut var = classes.variances(&residuals(&start));
    let mut spec = params.to_vec();
    let mut best: Option<ClassedFit> = None;
    for _ in 0..6 {
        let weighted = |p: &[f64]| -> Vec<f64> {
            residuals(p)
                .iter()
                .zip(&var)
                .map(|(r, v)| r / v.sqrt())
                .collect()
        };
        let fit = fit_params(weighted, &spec);
        let r = residuals(&fit.params);
        let profile = classes.profile(&r);
        let done = best
            .as_ref()
            .is_some_and(|b| (b.profile - profile).abs() < 1e-3);
        var = classes.variances(&r);
        for (p, &x) in spec.iter_mut().zip(&fit.params) {
            p.initial = x;
        }
        if best.as_ref().is_none_or(|b| profile <= b.profile) {
            best = Some(ClassedFit {
                fit,
                profile,
                reported: None,
            });
        }
        if done {
            break;
        }
    }
    best.expect("at least one pass runs")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_profile_likelihood_of_one_class_is_the_log_of_the_sum_of_squares() {
        let r = [1.0, -2.0, 3.0, 0.5];
        let c = Classes::single(4);
        let want = 4.0 * (sse(&r) / 4.0).ln();
        assert!((c.profile(&r) - want).abs() < 1e-12);
    }

    #[test]
    fn small_classes_are_pooled() {
        let mut labels = vec![2; 20];
        labels.extend([0; 3]); // too few: pooled with class 2
        labels.extend([3; 10]);
        let c = Classes::from_labels(&labels, 2);
        assert_eq!(c.count, 2);
        assert!(c.of[..23].iter().all(|&x| x == 0));
        assert!(c.of[23..].iter().all(|&x| x == 1));
    }

    #[test]
    fn a_quiet_class_keeps_a_constant_from_fitting_a_loud_one() {
        // y = θ·x in a quiet class (x = 1, noise 0.01) and a loud class (x = 1, a residual
        // of 5 ± 2 that θ should not chase): the ML fit follows the quiet class
        let mut r0 = Vec::new();
        let mut labels = Vec::new();
        for i in 0..30 {
            let s = ((i * 7919) % 13) as f64 / 13.0 - 0.5;
            r0.push(0.01 * s); // quiet: θ = 0 is right
            labels.push(0);
            r0.push(5.0 + 2.0 * s); // loud, with a systematic part no constant should take
            labels.push(1);
        }
        let classes = Classes::from_labels(&labels, 1);
        let res = |p: &[f64]| -> Vec<f64> { r0.iter().map(|r| r - p[0]).collect() };
        let spec = [Param::new("theta", -10.0, 10.0, 0.0, 1.0)];
        let f = fit_classed(res, &spec, &classes);
        assert!(f.fit.params[0].abs() < 0.05, "{:?}", f.fit.params);
        // unweighted least squares would take the mean, about 2.5
        let plain = fit_params(res, &spec);
        assert!((plain.params[0] - 2.5).abs() < 0.1, "{:?}", plain.params);
    }
}
