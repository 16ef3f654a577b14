//! Bounded nonlinear least squares (Levenberg–Marquardt, Marquardt 1963, with the parameters
//! projected onto their bounds), and the parameter uncertainty from the Jacobian:
//! Cov = s²·(JᵀJ)⁻¹ with s² = SSE/(n − k) (linearised; valid near the optimum).

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// Result of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitResult {
    pub params: Vec<f64>,
    /// Sum of squared residuals at the optimum.
    pub sse: f64,
    /// Standard deviations of the parameters (∞ when not identifiable).
    pub sd: Vec<f64>,
    /// Correlation matrix of the parameters.
    pub correlation: Vec<Vec<f64>>,
    /// Condition number of JᵀJ (scaled), large when parameters are not identifiable.
    pub condition: f64,
    pub iterations: usize,
    /// Parameters sitting on a bound.
    pub at_bound: Vec<bool>,
}

impl FitResult {
    /// The part of a joint fit that concerns parameters `range` (values, uncertainties,
    /// bounds and their correlation block; the condition number is the joint fit's).
    pub fn slice(&self, range: std::ops::Range<usize>) -> FitResult {
        FitResult {
            params: self.params[range.clone()].to_vec(),
            sse: self.sse,
            sd: self.sd[range.clone()].to_vec(),
            correlation: self.correlation[range.clone()]
                .iter()
                .map(|row| row[range.clone()].to_vec())
                .collect(),
            condition: self.condition,
            iterations: self.iterations,
            at_bound: self.at_bound[range].to_vec(),
        }
    }
}

/// Minimises Σ rᵢ(θ)² over lower ≤ θ ≤ upper from `x0`.
pub fn least_squares<F>(residuals: F, x0: &[f64], lower: &[f64], upper: &[f64]) -> FitResult
where
    F: Fn(&[f64]) -> Vec<f64>,
{
    let k = x0.len();
    let clamp = |x: &mut [f64]| {
        for j in 0..k {
            x[j] = x[j].clamp(lower[j], upper[j]);
        }
    };
    let mut x = x0.to_vec();
    clamp(&mut x);
    let mut r = residuals(&x);
    let n = r.len();
    let sse_of = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let mut sse = sse_of(&r);
    let steps: Vec<f64> = (0..k)
        .map(|j| {
            let span = upper[j] - lower[j];
            (1e-6 * span).max(1e-8 * x[j].abs()).max(1e-12)
        })
        .collect();
    let jacobian = |x: &[f64], r: &[f64]| -> DMatrix<f64> {
        let mut jm = DMatrix::zeros(n, k);
        for j in 0..k {
            let mut xp = x.to_vec();
            let h = if xp[j] + steps[j] <= upper[j] {
                steps[j]
            } else {
                -steps[j]
            };
            xp[j] += h;
            let rp = residuals(&xp);
            for i in 0..n {
                jm[(i, j)] = (rp[i] - r[i]) / h;
            }
        }
        jm
    };
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let mut jm = jacobian(&x, &r);
    // whether `jm` is the Jacobian at `x` (then the uncertainty reuses it)
    let mut jm_at_x = true;
    for it in 0..100 {
        iterations = it + 1;
        let jtj = jm.transpose() * &jm;
        let g = jm.transpose() * DVector::from_column_slice(&r);
        let mut improved = false;
        for _ in 0..12 {
            let mut a = jtj.clone();
            for j in 0..k {
                a[(j, j)] += lambda * jtj[(j, j)].max(1e-12);
            }
            let Some(delta) = a.lu().solve(&(-&g)) else {
                lambda *= 10.0;
                continue;
            };
            let mut xn: Vec<f64> = (0..k).map(|j| x[j] + delta[j]).collect();
            clamp(&mut xn);
            let rn = residuals(&xn);
            let sn = sse_of(&rn);
            if sn < sse {
                let rel = (sse - sn) / sse.max(1e-300);
                x = xn;
                r = rn;
                sse = sn;
                jm_at_x = false;
                lambda = (lambda / 3.0).max(1e-12);
                improved = true;
                if rel < 1e-12 {
                    lambda = f64::INFINITY; // converged
                }
                break;
            }
            lambda *= 4.0;
        }
        if !improved || !lambda.is_finite() {
            break;
        }
        jm = jacobian(&x, &r);
        jm_at_x = true;
    }
    if !jm_at_x {
        jm = jacobian(&x, &r);
    }
    let at_bound: Vec<bool> = (0..k)
        .map(|j| {
            (x[j] - lower[j]).abs() <= 1e-9 * (upper[j] - lower[j])
                || (upper[j] - x[j]).abs() <= 1e-9 * (upper[j] - lower[j])
        })
        .collect();
    let (sd, correlation, condition) = uncertainty(&jm, sse, n);
    FitResult {
        params: x,
        sse,
        sd,
        correlation,
        condition,
        iterations,
        at_bound,
    }
}

/// Fits parameters described by `params` (bounds, starting values and typical sizes). The
/// fit works in scaled parameters u_j = θ_j / scale_j, so that every parameter is of order one
/// (a cornering drag of 3·10⁻⁵ rad/N next to an auxiliary load of 1 500 W): the finite-difference
/// steps, the damping and the convergence test then treat them alike. The result is in θ
/// (parameters, uncertainties), unchanged by the scaling. A fit with angle parameters starts
/// from eight directions 45° apart (the residual is periodic in them and has local minima),
/// and the best of those fits is returned.
pub fn fit_params<F>(residuals: F, params: &[crate::effects::Param]) -> FitResult
where
    F: Fn(&[f64]) -> Vec<f64> + Sync,
{
    let scale: Vec<f64> = params
        .iter()
        .map(crate::effects::Param::fit_scale)
        .collect();
    let to_u = |x: &[f64]| -> Vec<f64> { x.iter().zip(&scale).map(|(x, s)| x / s).collect() };
    let to_theta = |u: &[f64]| -> Vec<f64> { u.iter().zip(&scale).map(|(u, s)| u * s).collect() };
    let scaled = |u: &[f64]| residuals(&to_theta(u));
    let lower = to_u(&params.iter().map(|p| p.lower).collect::<Vec<_>>());
    let upper = to_u(&params.iter().map(|p| p.upper).collect::<Vec<_>>());
    let base: Vec<f64> = params.iter().map(|p| p.initial).collect();
    let has_angle = params.iter().any(|p| p.angle_deg);
    let start = |k: usize| -> Vec<f64> {
        params
            .iter()
            .zip(&base)
            .map(|(p, &b)| if p.angle_deg { 45.0 * k as f64 } else { b })
            .collect()
    };
    let best = if has_angle {
        // the starts are independent: fitted in parallel, the best taken in their order (the
        // first of equal ones), the same at any number of threads
        let fits: Vec<FitResult> = (0..8)
            .into_par_iter()
            .map(|k| least_squares(scaled, &to_u(&start(k)), &lower, &upper))
            .collect();
        fits.into_iter()
            .reduce(|best, f| if f.sse < best.sse { f } else { best })
            .expect("eight starts")
    } else {
        least_squares(scaled, &to_u(&base), &lower, &upper)
    };
    FitResult {
        params: to_theta(&best.params),
        sd: to_theta(&best.sd),
        ..best
    }
}

/// Warnings about parameters the data do not determine, named `names[j]`: on a bound, not
/// identifiable (infinite uncertainty), correlated beyond 0.95, or an ill-conditioned fit.
pub fn warnings_for(names: &[String], fit: &FitResult) -> Vec<String> {
    let mut w = Vec::new();
    for (j, name) in names.iter().enumerate() {
        if fit.at_bound[j] {
            w.push(format!(
                "`{name}` sits on its bound: the data push it beyond the allowed range"
            ));
        }
        if !fit.sd[j].is_finite() {
            w.push(format!("`{name}` is not identifiable from these data"));
        }
        for (i, other) in names.iter().enumerate().take(j) {
            let c = fit.correlation[i][j];
            if c.is_finite() && c.abs() > 0.95 {
                w.push(format!(
                    "`{other}` and `{name}` are correlated ({c:.3}): the data fix a combination, not each one"
                ));
            }
        }
    }
    if fit.condition > 1e8 {
        w.push(format!(
            "ill-conditioned fit (condition number {:.1e})",
            fit.condition
        ));
    }
    w
}

/// [`warnings_for`] one effect's parameters, named as in its file.
pub fn identifiability_warnings(
    effect: &dyn crate::effects::Effect,
    fit: &FitResult,
) -> Vec<String> {
    let names: Vec<String> = effect.params().iter().map(|p| p.name.to_string()).collect();
    warnings_for(&names, fit)
}

/// Standard deviations, correlation matrix and condition number from the Jacobian.
fn uncertainty(jm: &DMatrix<f64>, sse: f64, n: usize) -> (Vec<f64>, Vec<Vec<f64>>, f64) {
    let k = jm.ncols();
    let jtj = jm.transpose() * jm;
    if jtj.iter().any(|x| !x.is_finite()) {
        // a residual or its slope overflowed (e.g. weights of a class whose variance is at
        // its floor on noise-free data): nothing is determined, and an SVD of a matrix with
        // NaN panics or does not end
        return undetermined(k, f64::INFINITY);
    }
    // scale to unit diagonal for a meaningful condition number
    let d: Vec<f64> = (0..k).map(|j| jtj[(j, j)].max(1e-300).sqrt()).collect();
    let scaled = DMatrix::from_fn(k, k, |i, j| jtj[(i, j)] / (d[i] * d[j]));
    let sv = scaled.clone().svd(false, false).singular_values;
    let (smax, smin) = sv
        .iter()
        .fold((0.0f64, f64::INFINITY), |(a, b), &s| (a.max(s), b.min(s)));
    let condition = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    let dof = n.saturating_sub(k).max(1) as f64;
    let s2 = sse / dof;
    match scaled.try_inverse().filter(|_| condition < 1e14) {
        Some(inv) => {
            let cov = DMatrix::from_fn(k, k, |i, j| s2 * inv[(i, j)] / (d[i] * d[j]));
            let sd: Vec<f64> = (0..k).map(|j| cov[(j, j)].max(0.0).sqrt()).collect();
            let corr = (0..k)
                .map(|i| {
                    (0..k)
                        .map(|j| cov[(i, j)] / (sd[i] * sd[j]).max(1e-300))
                        .collect()
                })
                .collect();
            (sd, corr, condition)
        }
        None => undetermined(k, condition),
    }
}

/// The uncertainty of `k` parameters none of which the data determine: infinite standard
/// deviations, correlations unknown.
fn undetermined(k: usize, condition: f64) -> (Vec<f64>, Vec<Vec<f64>>, f64) {
    let corr = (0..k)
        .map(|i| {
            (0..k)
                .map(|j| if i == j { 1.0 } else { f64::NAN })
                .collect()
        })
        .collect();
    (vec![f64::INFINITY; k], corr, condition)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_overflowed_jacobian_is_undetermined_not_a_panic() {
        let jm = DMatrix::from_row_slice(3, 2, &[1.0, 2.0, f64::INFINITY, 0.5, 3.0, f64::NAN]);
        let (sd, corr, condition) = uncertainty(&jm, 1.0, 3);
        assert!(sd.iter().all(|s| s.is_infinite()), "{sd:?}");
        assert!(condition.is_infinite());
        assert_eq!(corr[0][0], 1.0);
    }

    #[test]
    fn fits_an_exponential_and_its_uncertainty() {
        // y = 2·exp(−0.3 t) + noise-free
        let t: Vec<f64> = (0..30).map(|i| i as f64 * 0.5).collect();
        let y: Vec<f64> = t.iter().map(|t| 2.0 * (-0.3 * t).exp()).collect();
        let f = |p: &[f64]| {
            t.iter()
                .zip(&y)
                .map(|(t, y)| p[0] * (-p[1] * t).exp() - y)
                .collect()
        };
        let r = least_squares(f, &[1.0, 1.0], &[0.0, 0.0], &[10.0, 5.0]);
        assert!(
            (r.params[0] - 2.0).abs() < 1e-6 && (r.params[1] - 0.3).abs() < 1e-6,
            "{:?}",
            r.params
        );
        assert!(r.sse < 1e-12);
    }

    #[test]
    fn respects_bounds_and_flags_them() {
        let f = |p: &[f64]| vec![p[0] - 5.0];
        let r = least_squares(f, &[0.0], &[0.0], &[2.0]);
        assert_eq!(r.params, vec![2.0]);
        assert!(r.at_bound[0]);
    }

    #[test]
    fn collinear_parameters_are_not_identifiable() {
        // y = (a + b)·x: only a + b is determined
        let x: Vec<f64> = (0..20).map(|i| i as f64).collect();
        let f = |p: &[f64]| {
            x.iter()
                .map(|x| (p[0] + p[1]) * x - 3.0 * x + 0.01 * (x * 7.0).sin())
                .collect()
        };
        let r = least_squares(f, &[1.0, 1.0], &[-10.0, -10.0], &[10.0, 10.0]);
        assert!(
            r.condition > 1e6 || r.sd.iter().any(|s| !s.is_finite()),
            "{r:?}"
        );
    }
}
