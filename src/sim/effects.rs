//! The `[[effect]]`s of a vehicle file in a simulation (docs/measurement.md, "Effects in the
//! simulations").
//!
//! A calibrated vehicle file carries the effects the measurement loop fitted beyond the
//! vehicle's own parameters (an auxiliary load, a payload, a heater, a speed-dependent
//! rolling resistance, …). A backward simulation models those that are properties of the
//! vehicle and its path through the same fold as the measurement code
//! ([`crate::effects::fold`]) and the vehicle's one power function, with each interval's
//! kinematics and, on a track, its curvature:
//!
//! ```text
//! Adjust = fold(effects, interval)      (ΔF, Δm, ΔP_aux, k_d, k_r, ΔR, f0 + f1·v + f2·v²)
//! ```
//!
//! An effect that depends on a condition of the day or the path ([`Condition`]) is modelled
//! only when the simulation is told it: the ambient temperature from `SimOptions::ambient_c`
//! (`--ambient-c`), the curvature from a track with curves (a cycle alone is straight). A wind is the weather of the logged days and needs a heading that a
//! cycle does not have: it is left out, and so named. On a SEM car an effect that is one of
//! the car's own parameters (C_rr, C_dA, cornering stiffness, the loss scale) is written
//! into the car, as the measurement code does ([`crate::effects::split_absorbed`]).

use crate::effects::{fold, split_absorbed, Adjust, Condition, EffectList, Interval, Nominal};
use crate::error::Result;
use crate::track::Track;
use crate::vehicle::{SemCar, Vehicle};

/// An effect of the file that a simulation leaves out, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LeftOut {
    /// The effect's name.
    pub name: &'static str,
    /// Why, in words (e.g. "it depends on the ambient temperature: give --ambient-c").
    pub reason: &'static str,
}

/// The effects of a vehicle file that a simulation models, and those it leaves out.
#[derive(Clone)]
pub struct SimEffects {
    /// Folded into every interval, in the file's order.
    folded: EffectList,
    /// What the effects are told about the vehicle (None: a vehicle without effects).
    nominal: Option<Nominal>,
    /// The ambient temperature the intervals are given [°C] (when told).
    ambient_c: Option<f64>,
    /// The SEM car with the effects that are its own parameters written in (None when the
    /// file lists none).
    car: Option<Box<SemCar>>,
    /// The names of every modelled effect, in the file's order.
    modelled: Vec<&'static str>,
    left_out: Vec<LeftOut>,
}

impl std::fmt::Debug for SimEffects {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimEffects")
            .field("modelled", &self.modelled)
            .field("left_out", &self.left_out)
            .field("ambient_c", &self.ambient_c)
            .finish()
    }
}

impl SimEffects {
    /// The effects of `vehicle`'s file that a backward simulation models at the ambient
    /// temperature `ambient_c` (None: not told, and the effects that need it are left out),
    /// on `track` (None: a straight road; a track's curvature is looked at only for an
    /// effect that needs it).
    pub fn of(
        vehicle: &Vehicle,
        ambient_c: Option<f64>,
        track: Option<&Track>,
    ) -> Result<SimEffects> {
        let (specs, nominal) = match vehicle {
            Vehicle::SimpleEv(ev) => (&ev.effects[..], ev.nominal()),
            Vehicle::SemCar(car) => (&car.params.effects[..], car.nominal()),
            // a PMSM EV's file has no effects
            Vehicle::PmsmEv(_) => return Ok(SimEffects::none()),
        };
        let kind = nominal.kind;
        let mut out = SimEffects {
            nominal: Some(nominal),
            ambient_c,
            ..SimEffects::none()
        };
        let curved = || track.is_some_and(|t| t.max_curvature_1pm() > 0.0);
        let mut kept: EffectList = Vec::new();
        for spec in specs {
            let (e, p) = spec.resolve(vehicle.name())?;
            let missing = e.condition().filter(|c| match c {
                Condition::Ambient => ambient_c.is_none(),
                Condition::Heading => true,
                Condition::Curvature => !curved(),
            });
            if let Some(c) = missing {
                out.left_out.push(LeftOut {
                    name: e.name(),
                    reason: c.missing(),
                });
            } else if !e.applies_to(kind) {
                out.left_out.push(LeftOut {
                    name: e.name(),
                    reason: "it does not apply to this kind of vehicle",
                });
            } else {
                out.modelled.push(e.name());
                kept.push((e, p));
            }
        }
        match vehicle {
            Vehicle::SemCar(car) if !kept.is_empty() => {
                let mut params = car.params.clone();
                params.effects.clear();
                let (absorbed, folded) = split_absorbed(&kept, &mut params);
                if !absorbed.is_empty() {
                    let name = params.name.clone();
                    out.car = Some(Box::new(SemCar::new(params, &name)?));
                }
                out.folded = folded;
            }
            _ => out.folded = kept,
        }
        Ok(out)
    }

    /// No effects at all.
    fn none() -> SimEffects {
        SimEffects {
            folded: Vec::new(),
            nominal: None,
            ambient_c: None,
            car: None,
            modelled: Vec::new(),
            left_out: Vec::new(),
        }
    }

    /// Whether any effect is folded into the intervals (none: the bare vehicle's run).
    #[inline]
    pub fn folds_none(&self) -> bool {
        self.folded.is_empty()
    }

    /// The changes of the folded effects for one interval, which is first given the
    /// simulation's ambient temperature (when told).
    #[inline]
    pub fn adjust(&self, iv: &mut Interval) -> Adjust {
        let Some(nominal) = self.nominal.as_ref().filter(|_| !self.folded.is_empty()) else {
            return Adjust::default();
        };
        if let Some(t) = self.ambient_c {
            iv.ambient_c = t;
        }
        fold(&self.folded, iv, nominal)
    }

    /// The SEM car to simulate: the file's car with the effects that are its own parameters
    /// written in, or `car` itself when there are none.
    pub fn car<'a>(&'a self, car: &'a SemCar) -> &'a SemCar {
        self.car.as_deref().unwrap_or(car)
    }

    /// The names of the modelled effects, in the file's order.
    pub fn modelled(&self) -> &[&'static str] {
        &self.modelled
    }

    /// The effects left out, and why.
    pub fn left_out(&self) -> &[LeftOut] {
        &self.left_out
    }
}
