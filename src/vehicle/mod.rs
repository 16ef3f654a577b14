//! Vehicle models: the detailed SEM car (components in one file each), a simple EV, and an EV
//! with a PMSM drive and a traction pack (the electric bus).
//!
//! A vehicle file is TOML (or JSON for a flat simple EV, such as
//! `hidden-effects-dev/vehicle.json`). Its `kind` key selects the model: `"sem_car"`
//! (default when `[motor]` is present), `"simple_ev"` or `"pmsm_ev"`. Unknown keys are errors.

pub mod battery;
pub mod body;
pub mod controller;
pub mod drivetrain;
pub mod freewheel;
pub mod motor;
pub mod pmsm;
pub mod pmsm_ev;
pub mod presets;
pub mod sem_car;
pub mod simple_ev;
pub mod traction_pack;
pub mod transmission;

use std::path::Path;

use serde::Deserialize;

use crate::error::{Error, Result};
pub use crate::io::toml_message;
use crate::io::toml_message_at;
pub use drivetrain::Drivetrain;
pub use pmsm_ev::{PmsmEv, PmsmEvParams};
pub use sem_car::{SemCar, SemCarParams};
pub use simple_ev::SimpleEv;

/// A validated vehicle.
#[derive(Debug, Clone)]
pub enum Vehicle {
    /// Detailed SEM car: motor, freewheel, controller map, cell-level battery.
    SemCar(Box<SemCar>),
    /// Simple EV: constant efficiencies and an OCV–R pack.
    SimpleEv(SimpleEv),
    /// PMSM EV: loss-model motor, fixed gear, brake blending, cell-level 2-RC pack (the bus).
    PmsmEv(Box<PmsmEv>),
}

impl Vehicle {
    /// Vehicle name.
    pub fn name(&self) -> &str {
        match self {
            Vehicle::SemCar(c) => &c.params.name,
            Vehicle::SimpleEv(e) => &e.name,
            Vehicle::PmsmEv(e) => &e.params.name,
        }
    }

    /// The `[[effect]]`s the vehicle file lists beyond the car's own parameters, by name.
    /// The measurement commands (`compare`, `diagnose`, `calibrate`, `explain`) fold them
    /// into the model of a logged trip, and the backward simulation of a cycle folds those
    /// that are properties of the vehicle ([`crate::sim::effects::SimEffects`]); the forward
    /// simulations of a plan (forward, the DP, the GA, the driven bus) do not model them,
    /// and say so.
    pub fn effect_names(&self) -> Vec<&str> {
        let specs: &[crate::effects::EffectSpec] = match self {
            Vehicle::SemCar(c) => &c.params.effects,
            Vehicle::SimpleEv(e) => &e.effects,
            Vehicle::PmsmEv(_) => &[],
        };
        specs.iter().map(|e| e.name.as_str()).collect()
    }

    /// Total mass [kg].
    pub fn mass_kg(&self) -> f64 {
        match self {
            Vehicle::SemCar(c) => c.body.mass_kg(),
            Vehicle::SimpleEv(e) => e.mass_kg,
            Vehicle::PmsmEv(e) => e.body.mass_kg(),
        }
    }

    /// The vehicle as an editable TOML document.
    pub fn to_toml(&self) -> Result<String> {
        let r = match self {
            Vehicle::SemCar(c) => toml::to_string(&c.params),
            Vehicle::SimpleEv(e) => toml::to_string(e),
            Vehicle::PmsmEv(e) => toml::to_string(&e.params),
        };
        r.map_err(|e| Error::Parse {
            path: self.name().into(),
            message: format!("cannot serialise: {e}"),
        })
    }

    /// Loads a vehicle file (`.toml` or `.json`).
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = crate::io::read_text(path)?;
        let is_json = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        if is_json {
            Self::from_json_str(path, &text)
        } else {
            Self::from_toml_str(path, &text)
        }
    }

    /// Parses a TOML vehicle; `path` names it in errors.
    pub fn from_toml_str(path: &Path, text: &str) -> Result<Self> {
        if text.trim().is_empty() {
            return Err(Error::EmptyFile {
                path: path.into(),
                expected: "a vehicle (keys `name`, `kind` and the component tables)".into(),
            });
        }
        let parse_error = |e: toml_edit::de::Error| Error::Parse {
            path: path.into(),
            message: toml_message_at(e.message(), e.span(), text),
        };
        // the document is parsed once: its `kind` (or a `motor` table) picks the type it
        // is then read as
        let doc = toml_edit::ImDocument::parse(text).map_err(|e| parse_error(e.into()))?;
        let kind = match doc.get("kind") {
            None => None,
            Some(k) => match k.as_str() {
                Some(k) => Some(k.to_string()),
                // not a string: serde names the type found, as for any other key
                None => return Err(Self::kind_type_error(path, text)),
            },
        };
        let kind = kind.unwrap_or_else(|| {
            if doc.contains_key("motor") {
                "sem_car".into()
            } else {
                "simple_ev".into()
            }
        });
        let de = toml_edit::de::Deserializer::from(doc);
        let ctx = path.display().to_string();
        match kind.as_str() {
            "sem_car" => {
                let p = SemCarParams::deserialize(de).map_err(parse_error)?;
                Ok(Vehicle::SemCar(Box::new(SemCar::new(p, &ctx)?)))
            }
            "simple_ev" => {
                let p = SimpleEv::deserialize(de).map_err(parse_error)?;
                p.validate(&ctx)?;
                Ok(Vehicle::SimpleEv(p))
            }
            "pmsm_ev" => {
                let p = PmsmEvParams::deserialize(de).map_err(parse_error)?;
                Ok(Vehicle::PmsmEv(Box::new(PmsmEv::new(p, &ctx)?)))
            }
            other => Err(Error::Parse {
                path: path.into(),
                message: format!(
                    "key `kind` = \"{other}\": expected \"sem_car\", \"simple_ev\" or \"pmsm_ev\""
                ),
            }),
        }
    }

    /// The error of a `kind` that is not a string, in serde's words (the type found, the line).
    fn kind_type_error(path: &Path, text: &str) -> Error {
        #[derive(Deserialize)]
        struct Kind {
            #[allow(dead_code)] // read only for its type error
            kind: String,
        }
        let message = match toml::from_str::<Kind>(text) {
            Err(e) => toml_message(&e, text),
            Ok(_) => "key `kind`: expected a string".into(),
        };
        Error::Parse {
            path: path.into(),
            message,
        }
    }

    /// Parses a flat JSON simple EV (the `hidden-effects-dev/vehicle.json` format).
    pub fn from_json_str(path: &Path, text: &str) -> Result<Self> {
        if text.trim().is_empty() {
            return Err(Error::EmptyFile {
                path: path.into(),
                expected: "a JSON vehicle object".into(),
            });
        }
        let p: SimpleEv = serde_json::from_str(text).map_err(|e| Error::Parse {
            path: path.into(),
            message: format!("line {}: {e}", e.line()),
        })?;
        p.validate(&path.display().to_string())?;
        Ok(Vehicle::SimpleEv(p))
    }
}
