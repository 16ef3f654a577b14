//! The imposed-plan driver (study test A): the throttle is imposed by the plan at the car's
//! position, and the driver only steers. What varies is the line the car drives: its length
//! and its curvature differ from the track's centreline (docs/model.md §16.2).
//!
//! **Driven line.** A lateral offset y(s) from the centreline (positive to the left) is a
//! stationary Gaussian process of standard deviation σ_y and correlation
//! ρ(Δ) = exp(−Δ²/(2ℓ_y²)), drawn as a sum of N = 16 random-phase cosines,
//! y(s) = σ_y·√(2/N)·Σ cos(k_j·s + φ_j), k_j ~ N(0, 1/ℓ_y²), φ_j ~ U(0, 2π) (the spectral
//! method of Shinozuka & Deodatis 1991, Appl. Mech. Rev. 44(4):191-204), so that y′ and y″
//! are exact. Along the centreline s (curvature κ, left positive) the driven line has
//!
//! ```text
//! dD/ds = √((1 − κ·y)² + y′²)          (arc length of the offset curve)
//! κ_d   = κ / (1 − κ·y) + y″            (offset-curve curvature, first order in y′)
//! ```
//!
//! and the elevation of the centreline at the same s. The twin then runs on that line as a
//! track of its own ([`Track::from_samples`], 1 m samples), and the plan's positions are
//! mapped from the centreline to the driven line (the cue is at the same place of the
//! track). σ_y = 0 gives the centreline track itself, and the run is the nominal one.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::error::Result;
use crate::robust::draw::normal;
use crate::sim::closed_loop::{Observation, ThrottleSource};
use crate::strategy::Segment;
use crate::track::{interp_clamped, Track, TrackMeta};

use super::human::HumanParams;

/// Cosines of the lateral-offset process.
const COSINES: usize = 16;
/// Sample spacing of the driven line [m].
const SAMPLE_M: f64 = 1.0;

/// The line a driver drives, as a track, with the map between its distance and the
/// centreline's.
#[derive(Debug, Clone)]
pub struct DrivenLine {
    /// The driven line as a track (the centreline track when σ_y = 0).
    pub track: Track,
    /// (centreline distance, driven distance) [m] samples; empty: the identity.
    centre_m: Vec<f64>,
    driven_m: Vec<f64>,
}

impl DrivenLine {
    /// The centreline itself.
    pub fn centreline(track: &Track) -> Self {
        DrivenLine {
            track: track.clone(),
            centre_m: Vec::new(),
            driven_m: Vec::new(),
        }
    }

    /// A driven line of `track` drawn with the lateral parameters of `human`.
    pub fn sample(track: &Track, human: &HumanParams, rng: &mut ChaCha8Rng) -> Result<Self> {
        human.validate()?;
        if human.sdlp_m <= 0.0 {
            return Ok(Self::centreline(track));
        }
        let amp = human.sdlp_m * (2.0 / COSINES as f64).sqrt();
        let waves: Vec<(f64, f64)> = (0..COSINES)
            .map(|_| {
                let k = normal(rng) / human.lateral_correlation_m;
                (k, rng.gen::<f64>() * std::f64::consts::TAU)
            })
            .collect();
        let offset = |s: f64| -> (f64, f64, f64) {
            waves
                .iter()
                .fold((0.0, 0.0, 0.0), |(y, dy, ddy), &(k, phi)| {
                    let (sn, cs) = (k * s + phi).sin_cos();
                    (y + amp * cs, dy - amp * k * sn, ddy - amp * k * k * cs)
                })
        };
        let run = track.run_distance_m();
        let n = (run / SAMPLE_M).ceil().max(1.0) as usize;
        let h = run / n as f64;
        let mut centre = Vec::with_capacity(n + 1);
        let mut driven = Vec::with_capacity(n + 1);
        let mut elevation = Vec::with_capacity(n + 1);
        let mut curvature = Vec::with_capacity(n + 1);
        let stretch = |s: f64| -> (f64, f64) {
            let k = track.at(s).curvature_1pm;
            let (y, dy, ddy) = offset(s);
            let f = 1.0 - k * y;
            ((f * f + dy * dy).sqrt(), k / f + ddy)
        };
        let mut d = 0.0;
        let mut prev = stretch(0.0).0;
        for i in 0..=n {
            let s = i as f64 * h;
            let (g, kd) = stretch(s);
            if i > 0 {
                d += 0.5 * (prev + g) * h;
            }
            prev = g;
            centre.push(s);
            driven.push(d);
            elevation.push(track.elevation_m(s));
            curvature.push(kd.clamp(-1.0, 1.0));
        }
        let meta = TrackMeta {
            name: format!("{} (driven line)", track.meta.name),
            description: format!(
                "a driven line of {}, lateral SD {} m",
                track.meta.name, human.sdlp_m
            ),
            closed_loop: false,
            lap_length_m: d,
            laps: 1,
            time_limit_s: track.time_limit_s(),
            min_average_speed_kmh: None,
            grade_smoothing_m: SAMPLE_M,
            curvature_smoothing_m: SAMPLE_M,
            ..track.meta.clone()
        };
        let line = Track::from_samples(meta, &driven, &elevation, &curvature)?;
        Ok(DrivenLine {
            track: line,
            centre_m: centre,
            driven_m: driven,
        })
    }

    /// Length of the driven run [m].
    pub fn length_m(&self) -> f64 {
        self.track.run_distance_m()
    }

    /// The driven distance at centreline distance `s_m`.
    pub fn to_driven(&self, s_m: f64) -> f64 {
        map(&self.centre_m, &self.driven_m, s_m)
    }

    /// The centreline distance at driven distance `d_m`.
    pub fn to_centre(&self, d_m: f64) -> f64 {
        map(&self.driven_m, &self.centre_m, d_m)
    }
}

/// Piecewise-linear map, continued with slope 1 beyond the ends; the identity when empty.
fn map(from: &[f64], to: &[f64], x: f64) -> f64 {
    match (from.first(), from.last()) {
        (Some(&a), Some(&b)) => {
            if x < a {
                to[0] + (x - a)
            } else if x > b {
                to[to.len() - 1] + (x - b)
            } else {
                interp_clamped(from, to, x)
            }
        }
        _ => x,
    }
}

/// A throttle source (a plan, a cue follower, a policy: all in centreline positions) driven
/// on a [`DrivenLine`]: it sees the centreline position of the car, and its segments' positions
/// are mapped onto the driven line. On the centreline it is the source itself.
#[derive(Debug)]
pub struct OnLine<'l, S> {
    pub inner: S,
    pub line: &'l DrivenLine,
}

impl<S: ThrottleSource> OnLine<'_, S> {
    fn centre_obs(&self, obs: &Observation) -> Observation {
        Observation {
            distance_m: self.line.to_centre(obs.distance_m),
            ..*obs
        }
    }
}

impl<S: ThrottleSource> ThrottleSource for OnLine<'_, S> {
    fn segment(&mut self, obs: &Observation, tol_m: f64) -> Segment {
        let o = self.centre_obs(obs);
        let seg = self.inner.segment(&o, tol_m);
        if self.line.centre_m.is_empty() {
            seg
        } else {
            seg.map_distance(|s| self.line.to_driven(s))
        }
    }

    fn can_move_from_rest(&self, obs: &Observation) -> bool {
        self.inner.can_move_from_rest(&self.centre_obs(obs))
    }

    fn speed_cap_mps(&mut self, obs: &Observation) -> Option<f64> {
        let o = self.centre_obs(obs);
        self.inner.speed_cap_mps(&o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets;
    use crate::robust::draw::{rng, Stream};

    #[test]
    fn a_driven_line_is_longer_by_the_offsets_slope_and_maps_both_ways() {
        // on a straight road the line is longer by ½·∫y′² ds, E[y′²] = σ²/ℓ²
        let track = Track::flat("straight", 1000.0);
        let h = HumanParams {
            sdlp_m: 1.0,
            lateral_correlation_m: 20.0,
            ..HumanParams::default()
        };
        let runs = 20;
        let mut extra = 0.0;
        for run in 0..runs {
            let line = DrivenLine::sample(&track, &h, &mut rng(5, run, Stream::Line)).unwrap();
            extra += line.length_m() - track.run_distance_m();
            for s in [0.0, 300.0, 734.5] {
                let back = line.to_centre(line.to_driven(s));
                assert!((back - s).abs() < 1e-9, "{s} → {back}");
            }
        }
        let mean_rel = extra / runs as f64 / track.run_distance_m();
        let expect = 0.5 * (h.sdlp_m / h.lateral_correlation_m).powi(2);
        assert!(
            (mean_rel / expect - 1.0).abs() < 0.3,
            "{mean_rel} vs {expect}"
        );
    }

    #[test]
    fn no_lateral_spread_is_the_centreline() {
        let track = presets::track("brooklands-like").unwrap();
        let line = DrivenLine::sample(&track, &HumanParams::exact(), &mut rng(1, 0, Stream::Line))
            .unwrap();
        assert_eq!(line.length_m(), track.run_distance_m());
        assert_eq!(line.to_driven(123.4), 123.4);
    }
}
