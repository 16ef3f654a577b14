//! Traffic scenario files (docs/model.md §16.6): the rates and sizes of the traffic events
//! of a Monte Carlo, read through [`crate::io::parse_toml`]; presets `none`, `light` and
//! `heavy` in `scenarios/` ([`crate::presets::TRAFFIC`]).

use std::path::Path;

use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

use crate::error::{check_range, Error, Result};

use super::draw::{poisson, uniform};
use super::traffic::{SlowCar, Traffic, YellowFlag};

/// Slower cars.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlowCarsSpec {
    /// Mean number on the lap at the start (Poisson) [-].
    pub per_lap: f64,
    /// Range of their speeds as fractions of the lap's needed average speed [-].
    pub speed_fraction: [f64; 2],
}

/// The overtaking rule.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OvertakingSpec {
    /// Smallest radius of a stretch where a pass may be made [m].
    pub min_radius_m: f64,
    /// Time a pass takes [s].
    pub duration_s: f64,
    /// Following gap behind a car that cannot be passed [m].
    pub gap_m: f64,
}

/// Stopped cars under yellow flags.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct YellowFlagsSpec {
    /// Mean number per lap (Poisson) [-].
    pub per_lap: f64,
    /// Zone before and after the stopped car [m].
    pub zone_before_m: f64,
    pub zone_after_m: f64,
    /// Speed limit in the zone [km/h].
    pub speed_kmh: f64,
    /// Range of the time the stopped car blocks the line [s].
    pub block_s: [f64; 2],
}

/// Braking for traffic.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BrakingSpec {
    /// Deceleration [m/s²].
    pub decel_mps2: f64,
}

/// A traffic scenario file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub slow_cars: SlowCarsSpec,
    pub overtaking: OvertakingSpec,
    pub yellow_flags: YellowFlagsSpec,
    pub braking: BrakingSpec,
}

impl Scenario {
    /// Reads and checks a scenario file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = crate::io::read_text(path)?;
        Self::from_toml_str(path, &text)
    }

    /// Parses and checks scenario TOML; errors name `path` and the key.
    pub fn from_toml_str(path: &Path, text: &str) -> Result<Self> {
        let s: Scenario = crate::io::parse_toml(path, text, "a traffic scenario (TOML)")?;
        s.validate(&path.display().to_string())?;
        Ok(s)
    }

    fn validate(&self, file: &str) -> Result<()> {
        let c = |key: &str, v: f64, lo: f64, hi: f64| check_range(file, key, v, lo, hi);
        c("slow_cars.per_lap", self.slow_cars.per_lap, 0.0, 20.0)?;
        let [a, b] = self.slow_cars.speed_fraction;
        c("slow_cars.speed_fraction[0]", a, 0.1, 1.5)?;
        c("slow_cars.speed_fraction[1]", b, 0.1, 1.5)?;
        if b < a {
            return Err(Error::param(
                file,
                "slow_cars.speed_fraction[1]",
                b,
                format!("expected at least speed_fraction[0] = {a}"),
            ));
        }
        c(
            "overtaking.min_radius_m",
            self.overtaking.min_radius_m,
            1.0,
            1e5,
        )?;
        c(
            "overtaking.duration_s",
            self.overtaking.duration_s,
            0.1,
            120.0,
        )?;
        c("overtaking.gap_m", self.overtaking.gap_m, 0.5, 100.0)?;
        let y = &self.yellow_flags;
        c("yellow_flags.per_lap", y.per_lap, 0.0, 20.0)?;
        c("yellow_flags.zone_before_m", y.zone_before_m, 0.0, 1000.0)?;
        c("yellow_flags.zone_after_m", y.zone_after_m, 0.0, 1000.0)?;
        c("yellow_flags.speed_kmh", y.speed_kmh, 1.0, 100.0)?;
        c("yellow_flags.block_s[0]", y.block_s[0], 0.0, 600.0)?;
        c("yellow_flags.block_s[1]", y.block_s[1], 0.0, 600.0)?;
        if y.block_s[1] < y.block_s[0] {
            return Err(Error::param(
                file,
                "yellow_flags.block_s[1]",
                y.block_s[1],
                format!("expected at least block_s[0] = {}", y.block_s[0]),
            ));
        }
        c("braking.decel_mps2", self.braking.decel_mps2, 0.1, 10.0)
    }

    /// A built-in scenario by name.
    pub fn preset(name: &str) -> Result<Self> {
        Self::from_toml_str(
            Path::new(&format!("preset:{name}")),
            crate::presets::traffic_toml(name)?,
        )
    }

    /// One random traffic of this scenario on a run of `run_m` metres within `time_limit_s`
    /// (laps: `laps`), drawn from `rng`.
    pub fn sample(
        &self,
        run_m: f64,
        time_limit_s: f64,
        laps: u32,
        rng: &mut ChaCha8Rng,
    ) -> Traffic {
        let laps = laps.max(1) as f64;
        let v_avg = run_m / time_limit_s;
        let gap = self.overtaking.gap_m;
        let n_cars = poisson(rng, self.slow_cars.per_lap * laps);
        let [f0, f1] = self.slow_cars.speed_fraction;
        let mut cars: Vec<SlowCar> = (0..n_cars)
            .map(|_| SlowCar {
                start_m: uniform(rng, 2.0 * gap, run_m),
                speed_mps: uniform(rng, f0, f1) * v_avg,
            })
            .collect();
        cars.sort_by(|a, b| a.start_m.total_cmp(&b.start_m));
        let y = &self.yellow_flags;
        let n_flags = poisson(rng, y.per_lap * laps);
        let mut flags: Vec<YellowFlag> = (0..n_flags)
            .map(|_| YellowFlag {
                position_m: uniform(rng, y.zone_before_m.min(run_m), run_m),
                before_m: y.zone_before_m,
                after_m: y.zone_after_m,
                speed_mps: y.speed_kmh / 3.6,
                block_s: uniform(rng, y.block_s[0], y.block_s[1]),
            })
            .collect();
        flags.sort_by(|a, b| a.position_m.total_cmp(&b.position_m));
        Traffic {
            cars,
            flags,
            min_radius_m: self.overtaking.min_radius_m,
            pass_s: self.overtaking.duration_s,
            gap_m: gap,
            decel_mps2: self.braking.decel_mps2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_load_and_bad_keys_are_named() {
        for n in ["none", "light", "heavy"] {
            Scenario::preset(n).unwrap();
        }
        let text = crate::presets::traffic_toml("light")
            .unwrap()
            .replace("speed_kmh = 15.0", "speed_kmh = -3.0");
        let e = Scenario::from_toml_str(Path::new("my.toml"), &text)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("my.toml") && e.contains("yellow_flags.speed_kmh"),
            "{e}"
        );
        let text = crate::presets::traffic_toml("light")
            .unwrap()
            .replace("[braking]", "[brake]");
        let e = Scenario::from_toml_str(Path::new("my.toml"), &text)
            .unwrap_err()
            .to_string();
        assert!(e.contains("my.toml") && e.contains("line"), "{e}");
    }
}
