//! Candidate physical effects that a nominal model may lack.
//!
//! Each effect is one file holding its parameters (with units and bounds), its equations, a
//! residual signature and a one-line physical explanation, behind the small [`Effect`]
//! trait. An effect changes the simple-EV energy model of one logged interval through an
//! [`Adjust`] (an extra force at the wheel, extra mass, extra DC power, an efficiency, a
//! battery resistance). The diagnosis, the calibration and the synthetic-data generator all
//! read the one [`REGISTRY`]; adding an effect is one new file and one line there
//! (docs/measurement.md, "Adding an effect").

pub mod aux;
pub mod battery_resistance;
pub mod cornering;
pub mod crr_speed;
pub mod drive_efficiency;
pub mod heater;
pub mod payload;
pub mod regen_decel;
pub mod road_load;
pub mod wind;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// What an effect can see of one logged interval.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Interval {
    /// Duration [s].
    pub dt_s: f64,
    /// Mean speed over the interval [m/s].
    pub speed_mps: f64,
    /// Acceleration [m/s²].
    pub accel_mps2: f64,
    /// Distance travelled [m].
    pub ds_m: f64,
    /// Elevation gained [m].
    pub dh_m: f64,
    /// Direction of travel, compass [rad] (0 = north, π/2 = east).
    pub heading_rad: f64,
    /// Path curvature [1/m].
    pub curvature_1pm: f64,
    /// Ambient temperature [°C].
    pub ambient_c: f64,
    /// Vehicle mass of the trip [kg].
    pub mass_kg: f64,
}

/// Changes an effect makes to the nominal model of one interval. Start from
/// [`Adjust::default`] (no change); effects add to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adjust {
    /// Extra resisting force at the wheel [N].
    pub force_n: f64,
    /// Extra mass [kg] (rolling, grade and inertia).
    pub mass_kg: f64,
    /// Extra DC (auxiliary) power [W].
    pub aux_w: f64,
    /// Factor on the drive efficiency [-].
    pub drive_efficiency_factor: f64,
    /// Factor on the regen efficiency [-].
    pub regen_efficiency_factor: f64,
    /// Extra battery resistance [Ω].
    pub battery_resistance_ohm: f64,
    /// Replace rolling + aero by f0 + f1·v + f2·v² [N, N·s/m, N·s²/m²].
    pub road_load: Option<[f64; 3]>,
}

impl Default for Adjust {
    fn default() -> Self {
        Adjust {
            force_n: 0.0,
            mass_kg: 0.0,
            aux_w: 0.0,
            drive_efficiency_factor: 1.0,
            regen_efficiency_factor: 1.0,
            battery_resistance_ohm: 0.0,
            road_load: None,
        }
    }
}

/// One parameter of an effect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param {
    /// Name with unit, as in files and reports (e.g. `speed_mps`).
    pub name: &'static str,
    /// Lower and upper bound.
    pub lower: f64,
    pub upper: f64,
    /// Starting value of a fit.
    pub initial: f64,
    /// Whether the parameter is an angle in degrees (periodic; the fit starts from several
    /// values).
    pub angle_deg: bool,
}

/// What the nominal vehicle tells an effect (for bounds and explanations).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nominal {
    pub mass_kg: f64,
    pub cda_m2: f64,
    pub crr: f64,
    pub air_density_kg_m3: f64,
    pub aux_power_w: f64,
    pub drive_efficiency: f64,
    pub regen_efficiency: f64,
    pub battery_resistance_ohm: f64,
}

/// Which measured channel an effect shows in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// Battery energy (power integrated over windows).
    Energy,
    /// Battery terminal voltage against current.
    Voltage,
}

/// A candidate physical effect.
pub trait Effect: Sync + Send {
    /// Short name (`wind`, `aux`, …), as used on the command line and in files.
    fn name(&self) -> &'static str;
    /// One-line physical explanation.
    fn physics(&self) -> &'static str;
    /// How the effect shows in the residual (measured − model).
    fn signature(&self) -> &'static str;
    /// The parameters, in order.
    fn params(&self) -> Vec<Param>;
    /// The channel it shows in (default: energy).
    fn channel(&self) -> Channel {
        Channel::Energy
    }
    /// Adds the effect with parameters `p` to `adj` for one interval.
    fn apply(&self, p: &[f64], iv: &Interval, nominal: &Nominal, adj: &mut Adjust);
    /// A sentence that explains a fit in words, e.g. "wind of about 4 m/s from the south-west".
    fn explain(&self, p: &[f64], sd: &[f64], nominal: &Nominal) -> String;
}

/// Every effect the tool knows. The diagnosis tries each of them.
pub static REGISTRY: &[&dyn Effect] = &[
    &wind::Wind,
    &aux::Aux,
    &heater::Heater,
    &payload::Payload,
    &cornering::Cornering,
    &crr_speed::CrrSpeed,
    &regen_decel::RegenDecel,
    &drive_efficiency::DriveEfficiency,
    &battery_resistance::BatteryResistance,
    &road_load::RoadLoad,
];

/// The effect of that name.
pub fn by_name(name: &str) -> Result<&'static dyn Effect> {
    REGISTRY
        .iter()
        .copied()
        .find(|e| e.name() == name)
        .ok_or_else(|| Error::UnknownPreset {
            kind: "effect".into(),
            name: name.into(),
            known: REGISTRY
                .iter()
                .map(|e| e.name())
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// An effect with its parameter values, as stored in a vehicle file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EffectSpec {
    /// Effect name (see [`REGISTRY`]).
    pub name: String,
    /// Parameter values by name.
    pub params: std::collections::BTreeMap<String, f64>,
}

impl EffectSpec {
    /// Resolves the effect and orders its parameters, checking names and bounds.
    pub fn resolve(&self, context: &str) -> Result<(&'static dyn Effect, Vec<f64>)> {
        let e = by_name(&self.name)?;
        let spec = e.params();
        for k in self.params.keys() {
            if !spec.iter().any(|p| p.name == k) {
                return Err(Error::Parse {
                    path: context.into(),
                    message: format!(
                        "effect `{}`: unknown parameter `{k}` (expected {})",
                        self.name,
                        spec.iter().map(|p| p.name).collect::<Vec<_>>().join(", ")
                    ),
                });
            }
        }
        let mut values = Vec::with_capacity(spec.len());
        for p in &spec {
            let v = *self.params.get(p.name).ok_or_else(|| Error::Parse {
                path: context.into(),
                message: format!("effect `{}`: missing parameter `{}`", self.name, p.name),
            })?;
            crate::error::check_range(
                context,
                &format!("{}.{}", self.name, p.name),
                v,
                p.lower,
                p.upper,
            )?;
            values.push(v);
        }
        Ok((e, values))
    }

    /// A spec from an effect and values.
    pub fn new(effect: &dyn Effect, values: &[f64]) -> Self {
        EffectSpec {
            name: effect.name().into(),
            params: effect
                .params()
                .iter()
                .zip(values)
                .map(|(p, v)| (p.name.to_string(), *v))
                .collect(),
        }
    }
}

/// Wraps angle parameters (degrees) of fitted values into [0, 360).
pub fn normalize_angles(effect: &dyn Effect, values: &mut [f64]) {
    for (p, v) in effect.params().iter().zip(values.iter_mut()) {
        if p.angle_deg {
            *v = v.rem_euclid(360.0);
        }
    }
}

/// Compass name of a direction in degrees ("north", "south-west", …).
pub fn compass_name(deg: f64) -> &'static str {
    const NAMES: [&str; 8] = [
        "north",
        "north-east",
        "east",
        "south-east",
        "south",
        "south-west",
        "west",
        "north-west",
    ];
    let i = ((deg.rem_euclid(360.0) + 22.5) / 45.0).floor() as usize % 8;
    NAMES[i]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registry_names_are_unique_and_bounds_hold_the_initial_value() {
        let mut names: Vec<_> = REGISTRY.iter().map(|e| e.name()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), REGISTRY.len());
        for e in REGISTRY {
            for p in e.params() {
                assert!(
                    p.lower <= p.initial && p.initial <= p.upper,
                    "{}.{}",
                    e.name(),
                    p.name
                );
            }
            assert!(!e.physics().is_empty() && !e.signature().is_empty());
        }
    }

    #[test]
    fn compass_names() {
        assert_eq!(compass_name(0.0), "north");
        assert_eq!(compass_name(225.0), "south-west");
        assert_eq!(compass_name(350.0), "north");
        assert_eq!(compass_name(95.0), "east");
    }

    #[test]
    fn spec_checks_names_and_bounds() {
        let mut s = EffectSpec::new(&aux::Aux, &[500.0]);
        assert_eq!(s.resolve("v.toml").map(|r| r.1).ok(), Some(vec![500.0]));
        s.params.insert("watts".into(), 1.0);
        let e = s
            .resolve("v.toml")
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("unknown parameter `watts`"), "{e}");
    }
}
