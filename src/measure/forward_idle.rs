//! The standby current I_s of a SEM car from its own log: the rows where it is the model's
//! only current (docs/model.md §4, "Standby draw"; docs/measurement.md, "Forward-mode fit").
//!
//! ```text
//! throttle 0 ⇒ duty 0 ⇒ no controller current:   I_model = I_s
//! Î_s = median{ I_k : h_k−1 = h_k = h_k+1 = 0 }
//! sd(Î_s) = 1.2533·σ̂/√n · √((1 + ρ)/(1 − ρ)),   σ̂ = max(1.4826·MAD, q/√12)
//! ```
//!
//! At zero throttle the forward model draws I_s and nothing else, so the least-squares fit of
//! I_s on those rows alone is their mean; the median is its robust form (a logged current
//! samples the chopper's pulses late: a row just after a pulse can carry part of it, and the
//! neighbours are required to be idle too). Its standard deviation is the median's
//! asymptotic one, √(π/2)·σ/√n (Kenney & Keeping 1962, *Mathematics of Statistics* I, §13.13),
//! with σ from the MAD (Hampel 1974), floored at the rounding noise q/√12 of the channel's
//! smallest step q (a quantised current reads the same value for long: a MAD of 0), and n reduced to the effective count of an AR(1) series
//! of lag-1 autocorrelation ρ (Bayley & Hammersley 1946). The full least-squares fit over
//! every row was tried first: with I_s an offset on every current row, it absorbed the
//! pulses' mismatch (1.7 ± 1.7 A on the RAKATA log, whose gliding rows read 0.13 A).

/// Fewest idle rows the standby current is estimated from.
pub const MIN_IDLE_ROWS: usize = 20;

/// The estimate and the rows it comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdleEstimate {
    /// Î_s [A] and its standard deviation [A].
    pub current_a: f64,
    pub sd_a: f64,
    /// Idle rows used.
    pub rows: usize,
}

/// Rows whose throttle, and that of both neighbours, is zero (a row at an end needs its one
/// neighbour).
pub fn idle_rows(throttle: &[f64]) -> Vec<bool> {
    let n = throttle.len();
    (0..n)
        .map(|k| {
            let lo = k.saturating_sub(1);
            let hi = (k + 1).min(n.saturating_sub(1));
            throttle[lo..=hi].iter().all(|&h| h <= 0.0)
        })
        .collect()
}

/// Î_s from the logged currents of every piece with its idle flags; `None` with fewer than
/// [`MIN_IDLE_ROWS`] finite idle rows.
pub fn estimate(pieces: &[(&[f64], &[bool])]) -> Option<IdleEstimate> {
    let mut values: Vec<f64> = pieces
        .iter()
        .flat_map(|(c, idle)| {
            c.iter()
                .zip(idle.iter())
                .filter(|(i, &d)| d && i.is_finite())
                .map(|(&i, _)| i)
        })
        .collect();
    let n = values.len();
    if n < MIN_IDLE_ROWS {
        return None;
    }
    let median = median_of(&mut values);
    let mut dev: Vec<f64> = values.iter().map(|x| (x - median).abs()).collect();
    let sigma = (1.4826 * median_of(&mut dev)).max(quantisation_sd(&values, median));
    let rho = idle_autocorrelation(pieces, median).clamp(0.0, 0.999);
    let sd_a = 1.2533 * sigma / (n as f64).sqrt() * ((1.0 + rho) / (1.0 - rho)).sqrt();
    Some(IdleEstimate {
        current_a: median,
        sd_a,
        rows: n,
    })
}

/// The noise floor of a quantised channel: q/√12 for its smallest step q between distinct
/// sorted values (a uniform rounding error; Widrow & Kollár 2008, *Quantization Noise*, §4),
/// or 0.1 % of the value when every row reads the same. A MAD of 0 would claim an exact value.
fn quantisation_sd(sorted: &[f64], median: f64) -> f64 {
    let step = sorted
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|&d| d > 0.0)
        .fold(f64::INFINITY, f64::min);
    if step.is_finite() {
        step / 12f64.sqrt()
    } else {
        (1e-3 * median.abs()).max(1e-6)
    }
}

fn median_of(x: &mut [f64]) -> f64 {
    x.sort_by(f64::total_cmp);
    let n = x.len();
    if n % 2 == 1 {
        x[n / 2]
    } else {
        0.5 * (x[n / 2 - 1] + x[n / 2])
    }
}

/// Lag-1 autocorrelation about `centre` of the idle rows, lags between consecutive idle
/// rows only.
fn idle_autocorrelation(pieces: &[(&[f64], &[bool])], centre: f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (c, idle) in pieces {
        for k in 0..c.len().min(idle.len()) {
            if !idle[k] || !c[k].is_finite() {
                continue;
            }
            let a = c[k] - centre;
            den += a * a;
            if k > 0 && idle[k - 1] && c[k - 1].is_finite() {
                num += a * (c[k - 1] - centre);
            }
        }
    }
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row is idle only with its neighbours idle: the row after a pulse is left out.
    #[test]
    fn idle_rows_need_idle_neighbours() {
        let h = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0];
        assert_eq!(idle_rows(&h), vec![true, false, false, false, true, true]);
    }

    /// On a constant current with a few pulse remnants the estimate is the constant, and it
    /// refuses too few rows.
    #[test]
    fn the_median_ignores_pulse_remnants_and_short_logs_are_refused() {
        let mut c = vec![0.12; 100];
        for k in (0..100).step_by(17) {
            c[k] = 8.0;
        }
        let idle = vec![true; 100];
        let e = estimate(&[(&c, &idle)]).unwrap();
        assert_eq!(e.current_a, 0.12);
        assert_eq!(e.rows, 100);
        // the MAD is 0 here; the sd is not: the channel's own step sets a floor
        assert!(e.sd_a > 0.0, "{e:?}");
        assert!(estimate(&[(&c[..10], &idle[..10])]).is_none());
    }

    /// Gaussian-like noise of σ about I_s: the sd is √(π/2)·σ/√n within sampling error (the
    /// deterministic sequence has no autocorrelation to speak of).
    #[test]
    fn the_sd_is_the_medians() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let n = 4000;
        let sigma = 0.02;
        let c: Vec<f64> = (0..n)
            .map(|_| {
                // sum of 12 uniforms: a near-Gaussian of unit variance
                let z: f64 = (0..12).map(|_| rng.gen::<f64>()).sum::<f64>() - 6.0;
                0.1 + sigma * z
            })
            .collect();
        let idle = vec![true; n];
        let e = estimate(&[(&c, &idle)]).unwrap();
        let expect = 1.2533 * sigma / (n as f64).sqrt();
        assert!((e.current_a - 0.1).abs() < 4.0 * expect, "{e:?}");
        assert!(
            (e.sd_a / expect - 1.0).abs() < 0.1,
            "{} vs {expect}",
            e.sd_a
        );
    }
}
