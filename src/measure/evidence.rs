//! The evidence a diagnosis and a calibration judge a model by: the residual (measured −
//! model) of the battery energy summed over bins of each trip, and of the terminal voltage.
//!
//! A bin is a set of intervals of one trip ([`Bins`]); its residual is
//! r_b(θ) = Σ_{k ∈ b} (E_measured,k − E_model,k(θ)). [`windows`] cuts a trip into windows of a
//! given duration; the bins of a diagnosis split each window further by regime
//! (docs/measurement.md, "Regime-aware evidence").

use crate::measure::model::Model;
use crate::measure::trip::Trip;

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

/// The residual bins of one trip: the bin each interval belongs to.
#[derive(Debug, Clone)]
pub struct Bins {
    pub of_interval: Vec<usize>,
    pub count: usize,
}

/// Bins of a trip for windows of `window_s`.
pub fn bins(trip: &Trip, window_s: f64) -> Bins {
    let mut of_interval = vec![0; trip.intervals.len()];
    let ranges = windows(trip, window_s);
    for (w, range) in ranges.iter().enumerate() {
        for k in range.clone() {
            of_interval[k] = w;
        }
    }
    Bins {
        of_interval,
        count: ranges.len(),
    }
}

/// The energy residuals of every non-empty bin of every trip with a measured energy.
pub fn energy_residuals(model: &Model, trips: &[Trip], bins: &[Bins]) -> Vec<f64> {
    let mut r = Vec::new();
    for (trip, b) in trips.iter().zip(bins) {
        let Some(meas) = &trip.measured_j else {
            continue;
        };
        let mut acc = vec![0.0; b.count];
        let mut used = vec![false; b.count];
        for ((iv, &bin), m) in trip.intervals.iter().zip(&b.of_interval).zip(meas) {
            acc[bin] += m - model.interval_energy_j(iv);
            used[bin] = true;
        }
        r.extend(acc.iter().zip(&used).filter(|(_, u)| **u).map(|(a, _)| *a));
    }
    r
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
