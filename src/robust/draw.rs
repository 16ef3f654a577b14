//! Random draws of the Monte Carlo (docs/model.md §16): one ChaCha8 stream per run and
//! per component, so that a run's draws do not depend on the thread it ran on, nor on what
//! the other components drew (common random numbers across the plans compared).

use std::f64::consts::PI;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The independent random streams of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// The driven line (lateral offset).
    Line = 1,
    /// The driver's reaction, throttle and cue errors.
    Driver = 2,
    /// The traffic scenario.
    Traffic = 3,
}

/// The generator of run `run` of seed `seed`, component `stream`: ChaCha8 seeded with the
/// seed, and the run and the stream as the stream number (independent, reproducible streams).
pub fn rng(seed: u64, run: u64, stream: Stream) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream((run << 4) | stream as u64);
    r
}

/// Uniform draw in [lo, hi].
pub fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.gen::<f64>()
}

/// Standard normal draw (Box–Muller).
pub fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.gen::<f64>(); // (0, 1]
    let u2: f64 = rng.gen::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}

/// Log-normal draw with median `median` and log-standard deviation `log_sd`.
pub fn lognormal(rng: &mut ChaCha8Rng, median: f64, log_sd: f64) -> f64 {
    median * (log_sd * normal(rng)).exp()
}

/// Poisson draw of mean `mean` (Knuth's product of uniforms; the means here are below 10,
/// and a mean above 50 is capped there).
pub fn poisson(rng: &mut ChaCha8Rng, mean: f64) -> usize {
    if mean <= 0.0 || !mean.is_finite() {
        return 0;
    }
    let limit = (-mean.min(50.0)).exp();
    let mut k = 0;
    let mut p = rng.gen::<f64>();
    while p > limit {
        k += 1;
        p *= rng.gen::<f64>();
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: f64 = rng(7, 3, Stream::Driver).gen();
        let b: f64 = rng(7, 3, Stream::Driver).gen();
        let c: f64 = rng(7, 3, Stream::Traffic).gen();
        let d: f64 = rng(7, 4, Stream::Driver).gen();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }

    #[test]
    fn poisson_and_normal_have_their_moments() {
        let mut r = rng(1, 0, Stream::Traffic);
        let n = 20_000;
        let mean = (0..n).map(|_| poisson(&mut r, 2.5) as f64).sum::<f64>() / n as f64;
        assert!((mean - 2.5).abs() < 0.06, "Poisson mean {mean}");
        let xs: Vec<f64> = (0..n).map(|_| normal(&mut r)).collect();
        let m = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n as f64;
        assert!(m.abs() < 0.03 && (var - 1.0).abs() < 0.04, "{m} {var}");
    }
}
