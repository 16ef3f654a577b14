//! Human-driver parameters of the SEM-car drivers and their distributions, with sources
//! (docs/model.md §16.1). Every driver model ([`super::imposed`], [`super::cue`],
//! [`super::own`]) draws its run's values from one [`HumanParams`]; a parameter at zero
//! switches its effect off (the noise-free limit the tests check).
//!
//! - Lateral position: the driven line's offset from the track's centreline has a standard
//!   deviation σ_y = 0.20 m, the SDLP of sober drivers in the standardised on-the-road test
//!   (Verster & Roth 2011, Int. J. Gen. Med. 4:359-371: about 18-20 cm under placebo), with a
//!   correlation length ℓ_y = 30 m (an assumption: the lateral wander of drivers is below
//!   about 0.2 Hz, i.e. wavelengths of 30 m and more at 7 m/s).
//! - Reaction time to an expected cue: log-normal with median τ₅₀ = 0.7 s (Green 2000,
//!   Transportation Human Factors 2(3):195-216: about 0.7 s when the driver expects the
//!   signal) and log-SD 0.35, so that its 95th percentile is Green's 1.25 s for unexpected
//!   signals (0.7·e^{1.645·0.35} = 1.25 s).
//! - Throttle error: a level is held at h·(1 + ε), ε ~ N(0, σ_h²) drawn per change of level,
//!   σ_h = 2.5 %, so that 95 % of the errors are below the 5 % that the published
//!   simulator study measured for its drivers (the study of issue 10).
//! - Cue quantisation: the dashboard shows the throttle in steps of q = 0.1 (a 10-segment
//!   bar; a display choice, not a human parameter).
//! - Cue position error: the dashboard places the cue from a smartphone-grade GNSS fix, 4.9 m
//!   radius at 95 % under open sky (GPS.gov, "GPS Accuracy", after van Diggelen & Enge,
//!   ION GNSS+ 2015); for a circular normal error that is σ = 4.9 / 2.45 = 2.0 m along the
//!   track, held over the lap (the GNSS error is slowly varying).

use rand_chacha::ChaCha8Rng;

use crate::error::{check_range, Result};
use crate::robust::draw::{lognormal, normal};

/// The human-driver parameters (see the module docs for their values and sources).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanParams {
    /// Standard deviation of the lateral position of the driven line, σ_y [m].
    pub sdlp_m: f64,
    /// Correlation length of the lateral offset along the track, ℓ_y [m].
    pub lateral_correlation_m: f64,
    /// Median reaction time to an expected cue, τ₅₀ [s].
    pub reaction_median_s: f64,
    /// Log-standard deviation of the reaction time [-].
    pub reaction_log_sd: f64,
    /// Relative standard deviation of a held throttle level, σ_h [-].
    pub throttle_error_sd: f64,
    /// Throttle step of the dashboard cue, q [-] (0: continuous).
    pub cue_quantum: f64,
    /// Standard deviation of the cue's position error along the track [m].
    pub cue_position_sd_m: f64,
}

impl Default for HumanParams {
    fn default() -> Self {
        HumanParams {
            sdlp_m: 0.20,
            lateral_correlation_m: 30.0,
            reaction_median_s: 0.7,
            reaction_log_sd: 0.35,
            throttle_error_sd: 0.025,
            cue_quantum: 0.1,
            cue_position_sd_m: 2.0,
        }
    }
}

impl HumanParams {
    /// No human error at all: the centreline, no delay, exact continuous throttle.
    pub fn exact() -> Self {
        HumanParams {
            sdlp_m: 0.0,
            lateral_correlation_m: 30.0,
            reaction_median_s: 0.0,
            reaction_log_sd: 0.0,
            throttle_error_sd: 0.0,
            cue_quantum: 0.0,
            cue_position_sd_m: 0.0,
        }
    }

    /// Checks every parameter; errors name the key.
    pub fn validate(&self) -> Result<()> {
        let c = "human driver";
        check_range(c, "sdlp_m", self.sdlp_m, 0.0, 2.0)?;
        check_range(
            c,
            "lateral_correlation_m",
            self.lateral_correlation_m,
            1.0,
            1000.0,
        )?;
        check_range(c, "reaction_median_s", self.reaction_median_s, 0.0, 5.0)?;
        check_range(c, "reaction_log_sd", self.reaction_log_sd, 0.0, 2.0)?;
        check_range(c, "throttle_error_sd", self.throttle_error_sd, 0.0, 0.5)?;
        check_range(c, "cue_quantum", self.cue_quantum, 0.0, 0.5)?;
        check_range(c, "cue_position_sd_m", self.cue_position_sd_m, 0.0, 100.0)
    }

    /// One reaction time [s] (0 when the median is 0).
    pub fn reaction_s(&self, rng: &mut ChaCha8Rng) -> f64 {
        if self.reaction_median_s <= 0.0 {
            return 0.0;
        }
        lognormal(rng, self.reaction_median_s, self.reaction_log_sd).min(5.0)
    }

    /// The throttle a driver holds for an intended level `h`: h·(1 + ε), clamped to [0, 1]
    /// (0 stays 0: the foot off the pedal is exact).
    pub fn held_throttle(&self, h: f64, rng: &mut ChaCha8Rng) -> f64 {
        if h <= 0.0 {
            return 0.0;
        }
        if self.throttle_error_sd <= 0.0 {
            return h.min(1.0);
        }
        (h * (1.0 + self.throttle_error_sd * normal(rng))).clamp(0.0, 1.0)
    }

    /// The cue as the dashboard shows it: `h` rounded to the step q (q = 0: as is).
    pub fn quantise(&self, h: f64) -> f64 {
        if self.cue_quantum <= 0.0 {
            h
        } else {
            ((h / self.cue_quantum).round() * self.cue_quantum).clamp(0.0, 1.0)
        }
    }

    /// The cue's position error of one lap [m].
    pub fn cue_offset_m(&self, rng: &mut ChaCha8Rng) -> f64 {
        self.cue_position_sd_m * normal(rng)
    }
}
