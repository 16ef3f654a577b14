//! Driving policy: the file format that `ecotwin simulate --policy FILE` reads
//! (docs/guide.md §8, docs/model.md §13.1).
//!
//! ```toml
//! kind = "policy"
//! name = "gentle"
//! battery_current_limit_a = 300.0   # discharge limit on the pack current [A] (default: the pack's)
//! current_slew_a_per_s = 150.0      # how fast the drawn current may rise [A/s] (default: none)
//! max_accel_mps2 = 0.8              # default 2.0
//! max_decel_mps2 = 1.0              # default 2.0; also the braking rate into stops
//! coast_distance_m = 80.0           # no traction in the last metres before a stop (default 0)
//!
//! [driver]                          # optional: how the cycle follower tracks the timetable
//! speed_time_constant_s = 1.0       # τ_v of the speed loop
//! catch_up_time_s = 4.0             # τ_c of the position loop
//! min_dwell_s = 0.0                 # shortest stop when late
//! coast_min_speed_mps = 3.0         # coasting ends below this speed
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{check_range, Error, Result};

fn default_accel() -> f64 {
    2.0
}
fn default_tau_v() -> f64 {
    1.0
}
fn default_tau_c() -> f64 {
    4.0
}
fn default_coast_min() -> f64 {
    3.0
}

/// How the cycle follower tracks its timetable (the `[driver]` table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriverSettings {
    /// Time constant τ_v of the speed loop [s] (default 1).
    #[serde(default = "default_tau_v")]
    pub speed_time_constant_s: f64,
    /// Time constant τ_c of the position (catch-up) loop [s] (default 4: with τ_v = 1 the
    /// position error decays critically damped).
    #[serde(default = "default_tau_c")]
    pub catch_up_time_s: f64,
    /// Shortest dwell at a stop when the bus arrives after the scheduled departure [s]
    /// (default 0).
    #[serde(default)]
    pub min_dwell_s: f64,
    /// Coasting before a stop ends below this speed, so that a bus that would roll to a halt
    /// short of the stop drives on to it [m/s] (default 3).
    #[serde(default = "default_coast_min")]
    pub coast_min_speed_mps: f64,
}

impl Default for DriverSettings {
    fn default() -> Self {
        DriverSettings {
            speed_time_constant_s: default_tau_v(),
            catch_up_time_s: default_tau_c(),
            min_dwell_s: 0.0,
            coast_min_speed_mps: default_coast_min(),
        }
    }
}

/// A driving policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Policy {
    /// File kind tag, `"policy"` (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    pub name: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Limit on the discharge current of the pack [A] (default: the pack's own limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub battery_current_limit_a: Option<f64>,
    /// Limit on the rise rate of the drawn (discharge) current [A/s] (default: none). A
    /// falling current is never limited (releasing the pedal is always allowed), and neither
    /// is regeneration.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current_slew_a_per_s: Option<f64>,
    /// Largest acceleration [m/s²] (default 2).
    #[serde(default = "default_accel")]
    pub max_accel_mps2: f64,
    /// Largest deceleration, also the braking rate into stops [m/s²] (default 2).
    #[serde(default = "default_accel")]
    pub max_decel_mps2: f64,
    /// No traction in the last `coast_distance_m` before a stop [m] (default 0).
    #[serde(default)]
    pub coast_distance_m: f64,
    /// How the driver tracks the timetable.
    #[serde(default)]
    pub driver: DriverSettings,
}

impl Default for Policy {
    fn default() -> Self {
        Policy {
            kind: Some("policy".into()),
            name: "default".into(),
            description: String::new(),
            battery_current_limit_a: None,
            current_slew_a_per_s: None,
            max_accel_mps2: default_accel(),
            max_decel_mps2: default_accel(),
            coast_distance_m: 0.0,
            driver: DriverSettings::default(),
        }
    }
}

/// Built-in policies: (name, TOML text).
pub const POLICIES: &[(&str, &str)] = &[
    (
        "nominal",
        include_str!("../../strategies/policy-nominal.toml"),
    ),
    (
        "gentle",
        include_str!("../../strategies/policy-gentle.toml"),
    ),
    (
        "aggressive",
        include_str!("../../strategies/policy-aggressive.toml"),
    ),
];

impl Policy {
    /// Reads a policy file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = crate::io::read_text(path)?;
        Self::from_toml_str(path, &text)
    }

    /// Parses a policy TOML document; `path` names it in errors.
    pub fn from_toml_str(path: &Path, text: &str) -> Result<Self> {
        let p: Policy = crate::io::parse_toml(
            path,
            text,
            "a policy (`name` and the limits: battery_current_limit_a, current_slew_a_per_s, max_accel_mps2, max_decel_mps2, coast_distance_m)",
        )?;
        p.validate(&path.display().to_string())?;
        Ok(p)
    }

    /// A built-in policy by name.
    pub fn builtin(name: &str) -> Result<Self> {
        let (_, text) =
            POLICIES
                .iter()
                .find(|(n, _)| *n == name)
                .ok_or_else(|| Error::UnknownPreset {
                    kind: "policy".into(),
                    name: name.into(),
                    known: POLICIES.iter().map(|p| p.0).collect::<Vec<_>>().join(", "),
                })?;
        Self::from_toml_str(Path::new(&format!("preset:{name}")), text)
    }

    /// The policy as a TOML document (what `pareto` writes for each front point).
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(self).map_err(|e| Error::Parse {
            path: self.name.clone().into(),
            message: format!("cannot serialise: {e}"),
        })
    }

    /// Checks every value; errors name the key.
    pub fn validate(&self, context: &str) -> Result<()> {
        if let Some(k) = &self.kind {
            if k != "policy" {
                return Err(Error::Parse {
                    path: context.into(),
                    message: format!("key `kind` = \"{k}\": expected \"policy\" for this file"),
                });
            }
        }
        if let Some(i) = self.battery_current_limit_a {
            check_range(context, "battery_current_limit_a", i, 1.0, 1e5)?;
        }
        if let Some(s) = self.current_slew_a_per_s {
            check_range(context, "current_slew_a_per_s", s, 0.1, 1e7)?;
        }
        check_range(context, "max_accel_mps2", self.max_accel_mps2, 0.05, 5.0)?;
        check_range(context, "max_decel_mps2", self.max_decel_mps2, 0.05, 8.0)?;
        check_range(
            context,
            "coast_distance_m",
            self.coast_distance_m,
            0.0,
            5000.0,
        )?;
        let d = &self.driver;
        let dc = format!("{context} [driver]");
        check_range(
            &dc,
            "speed_time_constant_s",
            d.speed_time_constant_s,
            0.1,
            10.0,
        )?;
        check_range(&dc, "catch_up_time_s", d.catch_up_time_s, 0.5, 120.0)?;
        check_range(&dc, "min_dwell_s", d.min_dwell_s, 0.0, 600.0)?;
        check_range(&dc, "coast_min_speed_mps", d.coast_min_speed_mps, 0.0, 30.0)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_policies_load_and_round_trip() {
        for (n, _) in POLICIES {
            let p = Policy::builtin(n).unwrap();
            let text = p.to_toml().unwrap();
            let back = Policy::from_toml_str(Path::new("x.toml"), &text).unwrap();
            assert_eq!(p, back);
        }
    }

    #[test]
    fn out_of_range_value_names_the_key() {
        let e = Policy::from_toml_str(Path::new("p.toml"), "name = \"x\"\nmax_accel_mps2 = 9.0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("p.toml") && e.contains("max_accel_mps2"), "{e}");
    }

    #[test]
    fn unknown_key_names_the_line() {
        let e = Policy::from_toml_str(Path::new("p.toml"), "name = \"x\"\nmax_speed = 3.0\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("p.toml") && e.contains("line 2") && e.contains("max_speed"),
            "{e}"
        );
    }

    #[test]
    fn wrong_kind_is_rejected() {
        let e = Policy::from_toml_str(Path::new("p.toml"), "kind = \"route\"\nname = \"x\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected \"policy\""), "{e}");
    }
}
