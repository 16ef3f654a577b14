//! Heading and path curvature of a logged trip, and an estimate of κ² that sensor noise does
//! not inflate (docs/measurement.md §2, "Curvature").
//!
//! Heading. From the positions when they are logged (the course of each step between two
//! fixes, ψ = atan2(Δeast, Δnorth), held while the fixes are less than 0.5 m apart), else from
//! the heading channel (whose zero resets the corrections have bridged,
//! [`crate::measure::corrections`], step 2).
//!
//! Curvature. Interval k runs from row k to row k + 1; its curvature is
//! κ_k = wrap(ψ_k+1 − ψ_k) / Δs_k, then Gaussian-smoothed over distance (σ = 10 m, weights
//! ∝ exp(−u²/2)·Δs, u = Δs-distance / σ, cut at 3σ).
//!
//! κ² for the cornering drag. The drag c·(m·v²·κ)² needs κ², and a noisy estimate
//! κ̂ = κ + n gives E[κ̂²] = κ² + Var n: heading noise adds to κ² on every straight, where
//! v⁴ is largest, and the fitted drag comes out low in proportion (the fit attributes the
//! true cornering loss to a signature that is too large). When a log has two independent
//! sources of the heading — the GNSS positions and a course channel — the product of their
//! two curvatures has the mean E[(κ + n₁)(κ + n₂)] = κ² for independent zero-mean n₁, n₂
//! (the cross-spectrum estimate of a signal's power from two sensors; Bendat & Piersol,
//! *Random Data*, 4th ed. 2010, §9.1). As the noise no longer biases it, the two are
//! smoothed over only σ = 3 m ([`PRODUCT_SIGMA_M`]), which keeps sharp turns sharp. The
//! excess κ̂² − κ̂₁·κ̂₂ (κ̂ at 10 m) is stored as the interval's `curvature_sq_excess_1pm2`,
//! which the cornering drag subtracts. The product is
//! used only when the two sources agree — their smoothed curvatures correlate with r ≥ 0.2
//! over the moving intervals, which a channel that does not follow the path (stuck, another
//! convention, another vehicle) does not reach — otherwise the excess is 0 and κ̂² is used as
//! it is. Position noise of a metre at 1 Hz keeps r near 0.3–0.7 for two good sources; with
//! smooth positions it is 0.98–0.99.

use crate::measure::telemetry::Telemetry;

/// Gaussian smoothing length of the curvature [m].
pub const SMOOTHING_SIGMA_M: f64 = 10.0;
/// Gaussian smoothing length of the two curvatures whose product estimates κ² [m]: below
/// the step of a 1 Hz log at urban speeds (5–15 m), so a junction turn of 15–25 m radius
/// (25–40 m of arc) is not spread into the faster road around it. Noise needs no smoothing
/// here, as it does not bias the product.
pub const PRODUCT_SIGMA_M: f64 = 3.0;
/// Least correlation of the two curvature estimates for their product to be used.
pub const MIN_AGREEMENT: f64 = 0.2;
/// Least speed [m/s] of an interval counted in the agreement of the two sources.
const MOVING_MPS: f64 = 1.0;

/// Angle wrapped into (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let x = a.rem_euclid(two_pi);
    if x > std::f64::consts::PI {
        x - two_pi
    } else {
        x
    }
}

/// The curvature of each interval of a trip.
#[derive(Debug, Clone, PartialEq)]
pub struct PathCurvature {
    /// Compass heading at the middle of each interval [rad].
    pub heading_mid_rad: Vec<f64>,
    /// Smoothed curvature κ̂ [1/m].
    pub curvature_1pm: Vec<f64>,
    /// What κ̂² has beyond the path's κ²: κ̂² − κ̂₁·κ̂₂ [1/m²], κ̂₁ and κ̂₂ the two sources at
    /// [`PRODUCT_SIGMA_M`] (the noise, and the 10 m smoothing); 0 with one heading source.
    pub sq_excess_1pm2: Vec<f64>,
    /// A replicate of the product's noise, κ̄·(κ̂₁ − κ̂₂) [1/m²] (0 with one heading source):
    /// its sums over any set of intervals have, in expectation, the variance of the noise of
    /// the product's sums ([`noise_replicate`]); the errors-in-variables correction of a fit
    /// on the product reads it ([`crate::measure::eiv`]).
    pub noise_replicate_1pm2: Vec<f64>,
    /// Whether the two-source product was used.
    pub two_sources: bool,
}

/// A replicate of the noise of the product κ̂₁·κ̂₂ of two independent estimates
/// κ̂ⱼ = κ + eⱼ (noise variances σⱼ²): q = κ̄·(κ̂₁ − κ̂₂), with κ̄ = w₁κ̂₁ + w₂κ̂₂ the
/// inverse-variance mean (w₁ = σ₂²/(σ₁² + σ₂²), w₂ = 1 − w₁).
///
/// The product's noise is κ(e₁ + e₂) + e₁e₂; q = κ(e₁ − e₂) + w₁e₁² − w₂e₂² + (w₂ − w₁)e₁e₂.
/// For independent e₁, e₂ the linear parts κ(e₁ ± e₂) have the same covariance at every pair
/// of intervals (the cross terms vanish in both), so Var Σ aₖ·κₖ(e₁ₖ − e₂ₖ) =
/// Var Σ aₖ·κₖ(e₁ₖ + e₂ₖ) for any weights aₖ and any autocorrelation of the noise. The
/// quadratic part has mean w₁σ₁² − w₂σ₂² = 0, and for white Gaussian noise the variance
/// 2w₁²σ₁⁴ + 2w₂²σ₂⁴ + (w₂ − w₁)²σ₁²σ₂² = σ₁²σ₂², that of e₁e₂, at any ratio of the two
/// (for autocorrelated noise, when both sources have the same autocorrelation). So
/// E[(Σ aₖqₖ)²] estimates Var Σ aₖ(κ̂₁κ̂₂ − κ²) from the data alone: the noise the
/// difference of the sources shows, times the curvature where it shows (Fuller, *Measurement
/// Error Models*, 1987, §1.2, uses replicates the same way; the inverse-variance mean is
/// uncorrelated with the difference, which keeps κ̄'s own noise out of the linear part).
///
/// The quadratic mean cancels only where w₁ matches the interval's own ratio of noises, and
/// the two ratios differ with the step: a heading from positions has a noise ∝ 1/Δs, a
/// course channel's does not. So σⱼ² = Var κ̂ⱼ − Cov(κ̂₁, κ̂₂) is estimated in bands of
/// the interval length Δs ([`REPLICATE_BANDS`] at most, of equal counts of moving
/// intervals, at least [`REPLICATE_BAND_MIN`] each), and each interval takes its band's w₁.
pub fn noise_replicate(
    k1: &[f64],
    k2: &[f64],
    ds_m: &[f64],
    moving: impl Fn(usize) -> bool,
) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..k1.len()).filter(|&i| moving(i)).collect();
    if idx.len() < 3 {
        return vec![0.0; k1.len()];
    }
    idx.sort_by(|&a, &b| ds_m[a].total_cmp(&ds_m[b]));
    let bands = (idx.len() / REPLICATE_BAND_MIN).clamp(1, REPLICATE_BANDS);
    // each moving interval takes its band's w₁; any other the w₁ of the first band that
    // reaches its Δs (its weight in a fit, ∝ v⁴, is near zero anyway)
    let per = idx.len().div_ceil(bands);
    let mut w = vec![f64::NAN; k1.len()];
    let mut tops = Vec::with_capacity(bands);
    for band in idx.chunks(per) {
        let w1 = inverse_variance_weight(band.iter().map(|&i| (k1[i], k2[i])));
        for &i in band {
            w[i] = w1;
        }
        tops.push((ds_m[*band.last().expect("a band is not empty")], w1));
    }
    (0..k1.len())
        .map(|i| {
            let w1 = if w[i].is_nan() {
                tops.iter()
                    .find(|(top, _)| ds_m[i] <= *top)
                    .unwrap_or(tops.last().expect("one band at least"))
                    .1
            } else {
                w[i]
            };
            let (a, b) = (k1[i], k2[i]);
            (w1 * a + (1.0 - w1) * b) * (a - b)
        })
        .collect()
}

/// Most bands of the interval length for the replicate's noise ratio.
pub const REPLICATE_BANDS: usize = 6;
/// Fewest moving intervals in a band of the replicate's noise ratio.
pub const REPLICATE_BAND_MIN: usize = 200;

/// w₁ = σ₂²/(σ₁² + σ₂²) of pairs (κ̂₁, κ̂₂), σⱼ² = Var κ̂ⱼ − Cov(κ̂₁, κ̂₂) (each floored at
/// 10⁻⁶ of the total).
fn inverse_variance_weight(pairs: impl Iterator<Item = (f64, f64)> + Clone) -> f64 {
    let n = pairs.clone().count().max(1) as f64;
    let (m1, m2) = pairs
        .clone()
        .fold((0.0, 0.0), |(x, y), (a, b)| (x + a / n, y + b / n));
    let (mut s11, mut s22, mut s12) = (0.0, 0.0, 0.0);
    for (a, b) in pairs {
        let (a, b) = (a - m1, b - m2);
        s11 += a * a;
        s22 += b * b;
        s12 += a * b;
    }
    let floor = 1e-6 * (s11 + s22).max(f64::MIN_POSITIVE);
    let (v1, v2) = ((s11 - s12).max(floor), (s22 - s12).max(floor));
    v2 / (v1 + v2)
}

/// Heading at each row [rad] from the positions, or `None` when the log has none.
fn position_headings(tel: &Telemetry) -> Option<Vec<f64>> {
    let (lat, lon) = (tel.lat_deg.as_ref()?, tel.lon_deg.as_ref()?);
    let n = tel.len();
    let cos_lat0 = lat[0].to_radians().cos();
    let mut h = vec![0.0; n];
    let mut last = tel
        .heading_deg
        .as_ref()
        .map_or(0.0, |hd| hd[0].to_radians());
    for k in 0..n - 1 {
        let (dx, dy) =
            crate::track::east_north_m(lat[k + 1] - lat[k], lon[k + 1] - lon[k], cos_lat0);
        if dx * dx + dy * dy > 0.25 {
            last = dx.atan2(dy); // compass: 0 = north, π/2 = east
        }
        h[k] = last;
    }
    h[n - 1] = last;
    Some(h)
}

/// Heading at each row [rad] from the heading channel, or `None`.
fn channel_headings(tel: &Telemetry) -> Option<Vec<f64>> {
    Some(
        tel.heading_deg
            .as_ref()?
            .iter()
            .map(|d| d.to_radians())
            .collect(),
    )
}

/// Raw curvature Δψ/Δs of each interval [1/m] (0 over less than 0.5 m).
fn raw_curvature(heading: &[f64], ds_m: &[f64]) -> Vec<f64> {
    ds_m.iter()
        .enumerate()
        .map(|(k, &ds)| {
            if ds > 0.5 {
                wrap_pi(heading[k + 1] - heading[k]) / ds
            } else {
                0.0
            }
        })
        .collect()
}

/// Gaussian smoothing of per-interval values over distance (σ in metres).
fn smooth_over_distance(k: &[f64], ds_m: &[f64], sigma_m: f64) -> Vec<f64> {
    let n = k.len();
    let mut s = Vec::with_capacity(n);
    let mut acc = 0.0;
    for &d in ds_m {
        s.push(acc + 0.5 * d);
        acc += d;
    }
    let mut out = k.to_vec();
    let mut lo = 0;
    for j in 0..n {
        while s[j] - s[lo] > 3.0 * sigma_m {
            lo += 1;
        }
        let (mut num, mut den) = (0.0, 0.0);
        let mut m = lo;
        while m < n && s[m] - s[j] <= 3.0 * sigma_m {
            let u = (s[m] - s[j]) / sigma_m;
            let g = (-0.5 * u * u).exp() * ds_m[m];
            num += g * k[m];
            den += g;
            m += 1;
        }
        if den > 0.0 {
            out[j] = num / den;
        }
    }
    out
}

/// Pearson correlation of `a` and `b` over the entries where `keep` holds (0 when either is
/// constant there).
fn correlation(a: &[f64], b: &[f64], keep: impl Fn(usize) -> bool) -> f64 {
    let idx: Vec<usize> = (0..a.len()).filter(|&i| keep(i)).collect();
    let n = idx.len() as f64;
    if idx.len() < 3 {
        return 0.0;
    }
    let ma = idx.iter().map(|&i| a[i]).sum::<f64>() / n;
    let mb = idx.iter().map(|&i| b[i]).sum::<f64>() / n;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for &i in &idx {
        let (x, y) = (a[i] - ma, b[i] - mb);
        sab += x * y;
        saa += x * x;
        sbb += y * y;
    }
    if saa > 0.0 && sbb > 0.0 {
        sab / (saa * sbb).sqrt()
    } else {
        0.0
    }
}

/// The heading and curvature of the intervals of `tel`, whose lengths are `ds_m` and mean
/// speeds `speed_mps` (one fewer than the rows).
pub fn path_curvature(tel: &Telemetry, ds_m: &[f64], speed_mps: &[f64]) -> PathCurvature {
    let n = tel.len();
    let from_positions = position_headings(tel);
    let from_channel = channel_headings(tel);
    let none = vec![0.0; n];
    let heading: &[f64] = from_positions
        .as_deref()
        .or(from_channel.as_deref())
        .unwrap_or(&none);
    let heading_mid_rad = (0..n - 1)
        .map(|k| heading[k] + 0.5 * wrap_pi(heading[k + 1] - heading[k]))
        .collect();
    let smooth =
        |h: &[f64], sigma_m: f64| smooth_over_distance(&raw_curvature(h, ds_m), ds_m, sigma_m);
    let curvature_1pm = smooth(heading, SMOOTHING_SIGMA_M);
    let two_sources = match (&from_positions, &from_channel) {
        (Some(hp), Some(hc)) => {
            let k2 = smooth(hc, SMOOTHING_SIGMA_M);
            let r = correlation(&curvature_1pm, &k2, |i| speed_mps[i] >= MOVING_MPS);
            (r >= MIN_AGREEMENT).then_some((hp, hc))
        }
        _ => None,
    };
    let (sq_excess_1pm2, noise_replicate_1pm2) = match two_sources {
        Some((hp, hc)) => {
            let (k1, k2) = (smooth(hp, PRODUCT_SIGMA_M), smooth(hc, PRODUCT_SIGMA_M));
            let excess = curvature_1pm
                .iter()
                .zip(k1.iter().zip(&k2))
                .map(|(k, (a, b))| k * k - a * b)
                .collect();
            let replicate = noise_replicate(&k1, &k2, ds_m, |i| speed_mps[i] >= MOVING_MPS);
            (excess, replicate)
        }
        None => (vec![0.0; n - 1], vec![0.0; n - 1]),
    };
    PathCurvature {
        heading_mid_rad,
        curvature_1pm,
        sq_excess_1pm2,
        noise_replicate_1pm2,
        two_sources: two_sources.is_some(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A drive at 10 m/s: 1 km straight, then 1 km on a circle of radius 50 m, logged at 1 Hz
    /// with white position noise of `pos_sd_m` per axis and heading noise of `hdg_sd_deg`.
    fn noisy_drive(pos_sd_m: f64, hdg_sd_deg: f64, seed: u64) -> (Telemetry, Vec<f64>) {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let normal = crate::measure::synth::normal;
        let (v, r, n) = (10.0, 50.0, 201);
        let (mut lat, mut lon, mut head) = (vec![], vec![], vec![]);
        let lat0: f64 = 48.0;
        let cos0 = lat0.to_radians().cos();
        for k in 0..n {
            let s = v * k as f64;
            // heading ψ (compass, 0 = north); the circle turns left
            let (e, nn, psi) = if s <= 1000.0 {
                (0.0, s, 0.0)
            } else {
                let a = (s - 1000.0) / r;
                (-r * (1.0 - a.cos()), 1000.0 + r * a.sin(), -a)
            };
            let (e, nn) = (
                e + pos_sd_m * normal(&mut rng),
                nn + pos_sd_m * normal(&mut rng),
            );
            lat.push(lat0 + (nn / crate::track::EARTH_RADIUS_M).to_degrees());
            lon.push((e / (crate::track::EARTH_RADIUS_M * cos0)).to_degrees());
            let h = (psi.to_degrees() + hdg_sd_deg * normal(&mut rng)).rem_euclid(360.0);
            head.push(h);
        }
        let mut tel = Telemetry::new("t", (0..n).map(|k| k as f64).collect(), vec![v; n]).unwrap();
        tel.lat_deg = Some(lat);
        tel.lon_deg = Some(lon);
        tel.heading_deg = Some(head);
        (tel, vec![v; n - 1])
    }

    /// Mean of κ̂² and of κ̂² − n² over the straight (intervals 5..95) and the circle
    /// (intervals 105..195), over a few seeds.
    fn means(pos_sd_m: f64, two_sources: bool) -> [f64; 4] {
        let mut m = [0.0; 4];
        let seeds = 20u32;
        for seed in 0..u64::from(seeds) {
            let (mut tel, v) = noisy_drive(pos_sd_m, 1.0, seed);
            if !two_sources {
                tel.heading_deg = None;
            }
            let ds = vec![10.0; v.len()];
            let p = path_curvature(&tel, &ds, &v);
            assert_eq!(p.two_sources, two_sources);
            for (i, range) in [(0, 5..95), (2, 105..195)] {
                let len = range.len() as f64 * f64::from(seeds);
                for k in range {
                    let k2 = p.curvature_1pm[k] * p.curvature_1pm[k];
                    m[i] += k2 / len;
                    m[i + 1] += (k2 - p.sq_excess_1pm2[k]) / len;
                }
            }
        }
        m
    }

    #[test]
    fn two_heading_sources_take_the_noise_out_of_the_squared_curvature() {
        let true_k2 = 1.0 / (50.0f64 * 50.0);
        // positions alone (2 m of white noise per fix, 10 m apart): the noise adds about
        // 0.16·κ² on the straight and in the circle
        let [straight, _, circle, _] = means(2.0, false);
        assert!(
            straight > 0.1 * true_k2,
            "noise on the straight {straight:e}"
        );
        assert!(
            circle > 1.1 * true_k2,
            "circle {circle:e} against {true_k2:e}"
        );
        // with the heading channel as a second source, the excess is gone
        let [_, straight2, _, circle2] = means(2.0, true);
        assert!(straight2.abs() < 0.01 * true_k2, "straight {straight2:e}");
        assert!(
            (circle2 / true_k2 - 1.0).abs() < 0.05,
            "circle {circle2:e} against {true_k2:e}"
        );
    }

    #[test]
    fn the_noise_replicate_has_the_variance_of_the_products_noise() {
        // two sources of a curving path with independent noise, autocorrelated (a moving
        // average over two intervals, as a heading difference makes it) and twice as large
        // where the path curves: the sums of the replicate over windows of 10 intervals, with
        // weights, have the variance of the sums of the product's noise
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut normal = move || crate::measure::synth::normal(&mut rng);
        let n = 40_000;
        let (mut k, mut k1, mut k2) = (vec![], vec![], vec![]);
        let (mut z1, mut z2) = (normal(), normal());
        for i in 0..n {
            let kk = 0.03 * (i as f64 / 23.0).sin().powi(3);
            let shape = 1.0 + kk.abs() / 0.03;
            let (y1, y2) = (normal(), normal());
            k.push(kk);
            k1.push(kk + 0.02 * shape * (y1 + z1) / 2f64.sqrt());
            k2.push(kk + 0.008 * shape * (y2 + z2) / 2f64.sqrt());
            (z1, z2) = (y1, y2);
        }
        let q = noise_replicate(&k1, &k2, &vec![10.0; n], |_| true);
        let (mut product, mut replicate) = (0.0, 0.0);
        for w in 0..n / 10 {
            let (mut u, mut v) = (0.0, 0.0);
            for i in 10 * w..10 * w + 10 {
                let a = 1.0 + (i % 7) as f64; // any weights
                u += a * (k1[i] * k2[i] - k[i] * k[i]);
                v += a * q[i];
            }
            product += u * u;
            replicate += v * v;
        }
        let ratio = replicate / product;
        assert!(
            (ratio - 1.0).abs() < 0.06,
            "replicate / product noise {ratio}"
        );
    }

    #[test]
    fn the_replicate_follows_a_ratio_of_noises_that_changes_with_the_step() {
        // slow stretches (5 m steps) and fast ones (15 m): the positions' curvature noise
        // ∝ 1/Δs², the channel's ∝ 1/Δs, so the ratio of the two changes by 3× between them;
        // the replicate, with a weight per band of Δs, keeps the variance of the product's
        // noise in each
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut normal = move || crate::measure::synth::normal(&mut rng);
        let n = 40_000;
        let (mut k, mut k1, mut k2, mut ds) = (vec![], vec![], vec![], vec![]);
        for i in 0..n {
            let d = if (i / 500) % 2 == 0 { 5.0 } else { 15.0 };
            let kk = 0.03 * (i as f64 / 23.0).sin().powi(3);
            k.push(kk);
            k1.push(kk + 2.0 / (d * d) * normal());
            k2.push(kk + 0.1 / d * normal());
            ds.push(d);
        }
        let q = noise_replicate(&k1, &k2, &ds, |_| true);
        for step in [5.0, 15.0] {
            let (mut product, mut replicate) = (0.0, 0.0);
            for w in 0..n / 10 {
                if ds[10 * w] != step {
                    continue;
                }
                let (mut u, mut v) = (0.0, 0.0);
                for i in 10 * w..10 * w + 10 {
                    u += k1[i] * k2[i] - k[i] * k[i];
                    v += q[i];
                }
                product += u * u;
                replicate += v * v;
            }
            let ratio = replicate / product;
            assert!(
                (ratio - 1.0).abs() < 0.08,
                "Δs {step} m: replicate / product noise {ratio}"
            );
        }
    }

    #[test]
    fn sources_that_disagree_are_not_multiplied() {
        let (mut tel, v) = noisy_drive(0.3, 1.0, 1);
        // a heading channel that is stuck at one value does not follow the path
        tel.heading_deg = Some(vec![123.0; tel.len()]);
        let p = path_curvature(&tel, &vec![10.0; v.len()], &v);
        assert!(!p.two_sources);
        assert!(p.sq_excess_1pm2.iter().all(|&x| x == 0.0));
    }

    #[test]
    fn smoothing_keeps_a_constant_curvature() {
        let ds = vec![7.0; 50];
        let k = vec![0.02; 50];
        let s = smooth_over_distance(&k, &ds, SMOOTHING_SIGMA_M);
        assert!(s.iter().all(|x| (x - 0.02).abs() < 1e-15));
    }
}
