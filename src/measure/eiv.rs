//! Errors in variables: the correction of a fitted parameter whose regressor the log measures
//! with noise (the cornering drag's κ², from two noisy heading sources).
//!
//! **The bias.** A linear fit of y = X·θ + ε on X_obs = X + U, with U independent of X and ε,
//! estimates θ̂ = (X_obsᵀX_obs)⁻¹X_obsᵀy, whose limit is (XᵀX + S)⁻¹XᵀX·θ with
//! S = E[UᵀU]: the slope of a noisy regressor comes out low ("regression dilution"). On 1 Hz
//! GNSS-quality logs the cornering drag was fitted 20–49 % low in the noisiest cases of the
//! independent generator, by 6–8 of its own standard deviations (docs/validation.md §7).
//!
//! **The correction** (the method-of-moments, or "corrected least squares", estimator of
//! Fuller, *Measurement Error Models*, Wiley 1987, §2.2, eq. 2.2.3):
//!
//! θ̃ = (M − S)⁻¹·M·θ̂ = θ̂ + (M − S)⁻¹·S·θ̂,   M = JᵀWJ,
//!
//! with J the Jacobian of the residuals at the fit, W the weights at the fit (1/σ̂_c² per
//! regime class, from the fit's residuals), and S diagonal: for a noisy parameter j,
//! S_jj = Σ_b w_b·N_b², N_b the noise of J's column j in bin b. The fit is nonlinear in other parameters, but the
//! effect's force is linear in θ_j with its zero at θ_j = 0, so the linearised form holds
//! about the fit. N_b is the model's response in bin b when each interval's regressor is moved
//! by its noise replicate (`noisy_column`; the replicate's sums have the variance of the
//! regressor's noise, [`crate::measure::curvature::noise_replicate`]), per unit of θ_j: the
//! noise of the wheel force carried to the battery through the drive at that interval's own
//! operating point (1/η while driving, η_r in regeneration). The covariance follows as
//! (M − S)⁻¹·M·Cov·M·(M − S)⁻¹.
//!
//! The correction is refused (the fit kept as it is, and said so) when the estimated noise
//! leaves less than [`MIN_RELIABILITY`] of the regressor's information, λ_j =
//! 1 − S_jj·(M⁻¹)_jj: the data then cannot tell the signal from its noise.
//!
//! On the generator the measured dilution explains only part of the cornering drag's low bias
//! (docs/validation.md §7): the noise may also choose the cornering bins, which this does not
//! correct.

use nalgebra::{DMatrix, DVector};

use crate::effects::{Effect, ModelKind, Param};
use crate::measure::evidence::{Bins, Classes};
use crate::measure::fit::FitResult;
use crate::measure::model::Model;
use crate::measure::trip::Trip;

/// The least reliability λ (the share of a noisy regressor's information that is signal) at
/// which a fit is corrected: below it the correction would multiply the estimate by more than
/// 1/λ = 4, from a noise that is itself estimated.
pub const MIN_RELIABILITY: f64 = 0.25;

/// A noisy regressor of a fit: its parameter (index into the fit's parameters) and, per
/// residual row, a replicate of the noise of the Jacobian's column, ∂r/∂θ_j, in the row's
/// units.
#[derive(Debug, Clone, PartialEq)]
pub struct NoisyColumn {
    pub param: usize,
    pub noise: Vec<f64>,
}

/// The energy evidence a fit was made on: its trips, their bins (in the order of
/// [`crate::measure::evidence::energy_evidence`], rows r_b/√τ_b) and the number of residual
/// rows of the fit (energy rows first; voltage and prior rows after them carry no noise).
pub struct Evidence<'a> {
    pub train: &'a [Trip],
    pub wins: &'a [Bins],
    pub rows: usize,
}

/// The noisy column of `effect` (whose parameters start at `offset` in the fit, at values
/// `values`; `scale` the typical size of its noisy parameter) in `fitted`, the model at the
/// fit, over the evidence `ev`, padded with zeros to its rows. Each interval's regressor is moved by ε times its noise replicate
/// ([`Effect::shift_regressor`]) and the model's energy response, per unit of the parameter,
/// is the replicate of ∂E/∂θ_j's noise, through the drive's efficiency at the interval's own
/// operating point. `None` when the effect has no noisy regressor, its value is not positive
/// (a zero slope has nothing to dilute) or the trips carry no noise replicate.
fn noisy_column(
    effect: &dyn Effect,
    offset: usize,
    values: &[f64],
    scale: f64,
    fitted: &Model,
    ev: &Evidence,
) -> Option<NoisyColumn> {
    let j = effect.noisy_param()?;
    let theta = *values.get(j)?;
    let (train, wins, rows) = (ev.train, ev.wins, ev.rows);
    if !theta.is_finite()
        || theta <= 0.0
        || train
            .iter()
            .all(|t| t.curvature_noise_1pm2.iter().all(|&q| q == 0.0))
    {
        return None;
    }
    // a shift whose force is that of the Jacobian's step (a thousandth of the scale)
    let eps = 1e-3 * scale / theta;
    let mut noise = Vec::with_capacity(rows);
    for (trip, b) in train.iter().zip(wins) {
        if trip.measured_j.is_none() {
            continue;
        }
        let mut moved = trip.intervals.clone();
        for (iv, &q) in moved.iter_mut().zip(&trip.curvature_noise_1pm2) {
            effect.shift_regressor(iv, q, eps);
        }
        let mut acc = vec![0.0; b.count];
        let e0 = fitted.interval_energies_j(&trip.intervals);
        let e1 = fitted.interval_energies_j(&moved);
        for ((&bin, a), z) in b.of_interval.iter().zip(e0).zip(e1) {
            // the residual is measured − model
            acc[bin] -= (z - a) / (eps * theta);
        }
        for &bin in &b.non_empty {
            noise.push(acc[bin] / b.duration_s[bin].max(1e-9).sqrt());
        }
    }
    if noise.len() > rows {
        return None;
    }
    noise.resize(rows, 0.0);
    Some(NoisyColumn {
        param: offset + j,
        noise,
    })
}

/// The noisy columns of a fit of `effects` (in order, their parameters first in `spec` and in
/// the fitted values `x`; trip-level parameters may follow) on the evidence `ev`, with
/// `at_fit` the model at the fit, for folded effects on a simple EV ([`noisy_column`]); empty for a SEM car, which
/// takes the cornering drag as its own stiffness, whose drag is not the effect's two-source
/// regressor.
pub fn columns(
    effects: &[&'static dyn Effect],
    spec: &[Param],
    x: &[f64],
    at_fit: &Model,
    ev: &Evidence,
) -> Vec<NoisyColumn> {
    let mut out = Vec::new();
    if at_fit.kind() != ModelKind::SimpleEv {
        return out;
    }
    let mut offset = 0;
    for e in effects {
        let len = e.params().len();
        if offset + len > x.len() || offset + len > spec.len() {
            break;
        }
        let scale = e
            .noisy_param()
            .and_then(|j| spec.get(offset + j))
            .map_or(1.0, Param::fit_scale);
        out.extend(noisy_column(
            *e,
            offset,
            &x[offset..offset + len],
            scale,
            at_fit,
            ev,
        ));
        offset += len;
    }
    out
}

/// A corrected fit: values, standard deviations, and one sentence per corrected parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Corrected {
    pub params: Vec<f64>,
    pub sd: Vec<f64>,
    /// The correlation matrix of the corrected estimator.
    pub correlation: Vec<Vec<f64>>,
    /// What was done, per noisy parameter (its reliability, the value before and after; or
    /// why it was not corrected).
    pub notes: Vec<(usize, String)>,
}

/// The errors-in-variables correction of `fit` (of `params` to the unweighted `residuals`,
/// with the variance classes `classes`) for the noisy columns `noisy` (module docs). `None`
/// when there is nothing to correct or the fit's uncertainty is not finite.
pub fn correct<F>(
    residuals: F,
    params: &[Param],
    fit: &FitResult,
    classes: &Classes,
    noisy: &[NoisyColumn],
) -> Option<Corrected>
where
    F: Fn(&[f64]) -> Vec<f64>,
{
    let x = &fit.params;
    let k = x.len();
    if noisy.is_empty() || fit.sd.iter().any(|s| !s.is_finite()) || params.len() != k {
        return None;
    }
    let r0 = residuals(x);
    let n = r0.len();
    let var = classes.variances(&r0);
    let scale: Vec<f64> = params.iter().map(Param::fit_scale).collect();
    // the Jacobian in natural units, by forward differences of a thousandth of each scale
    let mut jac = DMatrix::zeros(n, k);
    for j in 0..k {
        let mut xp = x.clone();
        let h = if x[j] + 1e-3 * scale[j] <= params[j].upper {
            1e-3 * scale[j]
        } else {
            -1e-3 * scale[j]
        };
        xp[j] += h;
        let rp = residuals(&xp);
        if rp.len() != n {
            return None;
        }
        for i in 0..n {
            jac[(i, j)] = (rp[i] - r0[i]) / h;
        }
    }
    // weighted and in units of the scales
    let w: Vec<f64> = var
        .iter()
        .map(|v| 1.0 / v.max(f64::MIN_POSITIVE).sqrt())
        .collect();
    let jw = DMatrix::from_fn(n, k, |i, j| jac[(i, j)] * w[i] * scale[j]);
    let m = jw.transpose() * &jw;
    let mut s = DMatrix::zeros(k, k);
    for col in noisy {
        let j = col.param;
        if j >= k || col.noise.len() != n {
            return None;
        }
        s[(j, j)] = (0..n)
            .map(|i| (col.noise[i] * w[i] * scale[j]).powi(2))
            .sum::<f64>();
    }
    let m_inv = m.clone().try_inverse()?;
    let a = &m - &s;
    let mut notes = Vec::new();
    // λ_j = 1 − S_jj·(M⁻¹)_jj of each noisy parameter, in the order of `noisy`
    let reliability: Vec<f64> = noisy
        .iter()
        .map(|c| 1.0 - s[(c.param, c.param)] * m_inv[(c.param, c.param)])
        .collect();
    for (col, &reliability) in noisy.iter().zip(&reliability) {
        let j = col.param;
        if reliability.is_nan() || reliability < MIN_RELIABILITY {
            notes.push((
                j,
                format!(
                    "not corrected for its regressor's noise: the estimated noise leaves a reliability of {reliability:.2} (below {MIN_RELIABILITY}), the data cannot tell the signal from its noise"
                ),
            ));
            return Some(Corrected {
                params: x.clone(),
                sd: fit.sd.clone(),
                correlation: fit.correlation.clone(),
                notes,
            });
        }
    }
    let Some(chol) = a.clone().cholesky() else {
        let notes = noisy
            .iter()
            .map(|c| {
                (
                    c.param,
                    "not corrected for its regressor's noise: the fit's information less the noise's is not positive definite (the noise cannot be told from the other parameters)".to_string(),
                )
            })
            .collect();
        return Some(Corrected {
            params: x.clone(),
            sd: fit.sd.clone(),
            correlation: fit.correlation.clone(),
            notes,
        });
    };
    let a_inv = chol.inverse();
    let u: DVector<f64> = DVector::from_fn(k, |j, _| x[j] / scale[j]);
    let delta = &a_inv * (&s * &u);
    let mut out = x.clone();
    for j in 0..k {
        out[j] = (x[j] + delta[j] * scale[j]).clamp(params[j].lower, params[j].upper);
    }
    // Cov' = B·Cov·Bᵀ, B = (M − S)⁻¹·M, in scaled units
    let cov = DMatrix::from_fn(k, k, |i, j| {
        fit.sd[i] * fit.sd[j] * fit.correlation[i][j] / (scale[i] * scale[j])
    });
    let b = &a_inv * &m;
    let cov_c = &b * cov * b.transpose();
    let sd: Vec<f64> = (0..k)
        .map(|j| cov_c[(j, j)].max(0.0).sqrt() * scale[j])
        .collect();
    let correlation: Vec<Vec<f64>> = (0..k)
        .map(|i| {
            (0..k)
                .map(|j| {
                    let d = (cov_c[(i, i)] * cov_c[(j, j)]).sqrt();
                    if d > 0.0 {
                        cov_c[(i, j)] / d
                    } else {
                        fit.correlation[i][j]
                    }
                })
                .collect()
        })
        .collect();
    for (col, reliability) in noisy.iter().zip(reliability) {
        let j = col.param;
        notes.push((
            j,
            format!(
                "corrected for its regressor's noise (errors in variables): reliability {reliability:.2}, {:.4e} → {:.4e}",
                x[j], out[j]
            ),
        ));
    }
    Some(Corrected {
        params: out,
        sd,
        correlation,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use crate::effects::by_name;
    use crate::measure::calibrate::calibrate;
    use crate::measure::calibrate::tests::{minibus, trip};
    use crate::measure::curvature::noise_replicate;
    use crate::measure::trip::Trip;

    /// The trip of `calibrate`'s tests (a known cornering drag, measured without noise), its
    /// curvature then read by two independent noisy sources of white noise σ₁ and σ₂ [1/m]
    /// at the sharpest curvature (in proportion to |κ| elsewhere):
    /// κ² is their product, as on a log with positions and a heading channel (the regimes
    /// are left to the true curvature: the replicate assumes the noise does not choose the
    /// bins).
    fn noisy(trip: &mut Trip, sigma: (f64, f64), seed: u64, replicate: bool) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut normal = move || crate::measure::synth::normal(&mut rng);
        let (mut k1, mut k2) = (Vec::new(), Vec::new());
        for iv in &mut trip.intervals {
            // noise where the path curves (the sources' ratio of noise the same everywhere)
            let k = iv.curvature_1pm;
            let shape = k.abs() / 0.033;
            let (a, b) = (
                k + sigma.0 * shape * normal(),
                k + sigma.1 * shape * normal(),
            );
            // the regimes stay those of the path (a log's are judged on the curvature
            // smoothed over 10 m, where little of the noise is left)
            iv.curvature_sq_excess_1pm2 = iv.curvature_1pm * iv.curvature_1pm - a * b;
            k1.push(a);
            k2.push(b);
        }
        // and a power meter's noise on the measured energy
        for e in trip.measured_j.as_mut().unwrap() {
            *e += 2_000.0 * normal();
        }
        trip.curvature_noise_1pm2 = if replicate {
            noise_replicate(&k1, &k2, &vec![10.0; k1.len()], |_| true)
        } else {
            vec![0.0; k1.len()]
        };
    }

    #[test]
    fn a_drag_fitted_on_a_noisy_curvature_is_corrected_to_the_truth() {
        let model = minibus();
        let cornering = by_name("cornering").unwrap();
        let truth = 2e-5;
        let fit = |replicate: bool| {
            let trips: Vec<Trip> = [0.0, 1.0, 2.0]
                .iter()
                .enumerate()
                .map(|(i, &ph)| {
                    let mut t = trip(&model, &[(cornering, vec![truth])], ph);
                    noisy(&mut t, (0.1, 0.04), 7 + i as u64, replicate);
                    t
                })
                .collect();
            let cal = calibrate(&model, &[cornering], &trips, &[], 60.0).unwrap();
            cal.fitted[0].clone()
        };
        // without the replicate nothing is corrected, and the noise dilutes the slope
        let plain = fit(false);
        assert!(plain.note.is_none());
        assert!(
            plain.value < 0.85 * truth,
            "the dilution this test is about: {plain:?}"
        );
        // with it, the corrected value is the truth within its (inflated) uncertainty
        let corrected = fit(true);
        assert!(
            corrected.note.as_deref().unwrap().starts_with("corrected"),
            "{corrected:?}"
        );
        assert!(
            (corrected.value / truth - 1.0).abs() < 0.08,
            "{corrected:?} against {truth:e} (uncorrected {:e})",
            plain.value
        );
        assert!((corrected.value - truth).abs() < 3.0 * corrected.uncertainty);
        assert!(corrected.uncertainty > plain.uncertainty);
    }

    #[test]
    fn noise_free_sources_are_left_alone() {
        // two sources that agree exactly: no noise, no replicate, no correction
        let model = minibus();
        let cornering = by_name("cornering").unwrap();
        let trips: Vec<Trip> = [0.0, 1.0]
            .iter()
            .map(|&ph| {
                let mut t = trip(&model, &[(cornering, vec![2e-5])], ph);
                let k: Vec<f64> = t.intervals.iter().map(|iv| iv.curvature_1pm).collect();
                t.curvature_noise_1pm2 = noise_replicate(&k, &k, &vec![10.0; k.len()], |_| true);
                t
            })
            .collect();
        let cal = calibrate(&model, &[cornering], &trips, &[], 60.0).unwrap();
        assert!(cal.fitted[0].note.is_none(), "{:?}", cal.fitted[0]);
        assert!((cal.fitted[0].value / 2e-5 - 1.0).abs() < 0.01);
    }
}
