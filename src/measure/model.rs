//! The vehicle a measurement is judged against: a simple EV or a SEM car, with the effects
//! its file lists (fitted earlier) and any candidate effects on top.
//!
//! Every modelled energy of the measurement code goes through [`Model::interval_energy_j`]
//! (or its batch form [`Model::interval_energies_j`], the same numbers for a whole trip):
//! the effects are folded in one place ([`crate::effects::fold`]) and the interval goes
//! through the vehicle's one power function, [`SimpleEv::interval_power`] or
//! [`SemCar::interval_power`] (the same functions the backward simulation and `synth` call).
//! On a SEM car an effect that is one of the car's own parameters (C_rr, C_dA, cornering
//! stiffness, the drivetrain loss scale: [`Effect::absorb`]) is written into the car instead
//! of being folded, so that a calibrated car is a plain SEM car file the forward simulation
//! and `optimize` read as it is.

use crate::effects::{
    fold, fold_all, split_absorbed, Adjust, Effect, EffectList, EffectSet, EffectSpec, Interval,
    ModelKind, Nominal,
};
use crate::error::{Error, Result};
use crate::vehicle::sem_car::PackPoint;
use crate::vehicle::{SemCar, SimpleEv, Vehicle};

/// The vehicle of a [`Model`].
#[derive(Debug, Clone)]
pub enum ModelVehicle {
    SimpleEv(SimpleEv),
    SemCar(Box<SemCar>),
}

/// A vehicle with its effects (those of its file, then any added).
#[derive(Clone)]
pub struct Model {
    vehicle: ModelVehicle,
    /// Effects folded into every interval, in order.
    effects: Vec<(&'static dyn Effect, Vec<f64>)>,
    /// Effects absorbed into the SEM car's parameters (kept to write the file back).
    absorbed: Vec<(&'static dyn Effect, Vec<f64>)>,
    nominal: Nominal,
    /// The pack point a SEM car's intervals are taken at (the initial SoC, no RC voltage).
    pack: PackPoint,
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("vehicle", &self.name())
            .field("effects", &self.specs())
            .finish()
    }
}

/// What effects are told about a simple EV ([`SimpleEv::nominal`]).
pub fn simple_nominal(ev: &SimpleEv) -> Nominal {
    ev.nominal()
}

/// What effects are told about a SEM car ([`SemCar::nominal`]).
pub fn sem_nominal(car: &SemCar) -> Nominal {
    car.nominal()
}

impl Model {
    /// The model of a vehicle with the effects its file lists.
    pub fn new(vehicle: &Vehicle) -> Result<Model> {
        match vehicle {
            Vehicle::SimpleEv(ev) => Model::simple(ev.clone()),
            Vehicle::SemCar(car) => Model::sem(car.as_ref().clone()),
            Vehicle::PmsmEv(_) => Err(Error::Parse {
                path: vehicle.name().into(),
                message: "compare/diagnose/calibrate model a simple EV (kind = \"simple_ev\") or a SEM car (kind = \"sem_car\"); a PMSM EV (bus) is not supported by the measurement loop yet".into(),
            }),
        }
    }

    /// A simple EV with the effects of its file.
    pub fn simple(ev: SimpleEv) -> Result<Model> {
        let listed = resolve_all(&ev.effects, &ev.name)?;
        let nominal = simple_nominal(&ev);
        let mut ev = ev;
        ev.effects.clear();
        Ok(Model {
            vehicle: ModelVehicle::SimpleEv(ev),
            effects: listed,
            absorbed: Vec::new(),
            nominal,
            pack: PackPoint::default(),
        })
    }

    /// A SEM car with the effects of its file.
    pub fn sem(car: SemCar) -> Result<Model> {
        let listed = resolve_all(&car.params.effects, &car.params.name)?;
        let mut params = car.params.clone();
        params.effects.clear();
        let car = SemCar::new(params, &car.params.name)?;
        let nominal = sem_nominal(&car);
        let pack = PackPoint {
            soc: car.battery.initial_soc,
            ..PackPoint::default()
        };
        let m = Model {
            vehicle: ModelVehicle::SemCar(Box::new(car)),
            effects: Vec::new(),
            absorbed: Vec::new(),
            nominal,
            pack,
        };
        m.with(&listed)
    }

    /// This model with `extra` effects added after its own (on a SEM car, the effects it can
    /// take as its own parameters are written into it).
    pub fn with(&self, extra: &EffectSet<'static>) -> Result<Model> {
        let mut out = self.clone();
        if extra.is_empty() {
            return Ok(out);
        }
        if let ModelVehicle::SemCar(car) = &self.vehicle {
            let mut params = car.params.clone();
            let (absorbed, folded) = split_absorbed(extra, &mut params);
            let changed = !absorbed.is_empty();
            out.absorbed.extend(absorbed);
            out.effects.extend(folded);
            if changed {
                let name = params.name.clone();
                out.vehicle = ModelVehicle::SemCar(Box::new(SemCar::new(params, &name)?));
            }
            return Ok(out);
        }
        out.effects
            .extend(extra.iter().map(|(e, p)| (*e, p.clone())));
        Ok(out)
    }

    /// This model without its folded effects, and those effects in order (to refit them
    /// jointly with new ones). Effects absorbed into a SEM car's parameters stay in the car.
    pub fn release_folded(&self) -> (Model, EffectList) {
        let mut base = self.clone();
        let folded = std::mem::take(&mut base.effects);
        (base, folded)
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &ModelVehicle {
        &self.vehicle
    }

    /// Simple EV or SEM car.
    pub fn kind(&self) -> ModelKind {
        self.nominal.kind
    }

    /// Vehicle name.
    pub fn name(&self) -> &str {
        match &self.vehicle {
            ModelVehicle::SimpleEv(ev) => &ev.name,
            ModelVehicle::SemCar(car) => &car.params.name,
        }
    }

    /// Nominal (test) mass [kg].
    pub fn mass_kg(&self) -> f64 {
        self.nominal.mass_kg
    }

    /// What effects are told about the vehicle (its nominal values, before any effect).
    pub fn nominal(&self) -> &Nominal {
        &self.nominal
    }

    /// The effects as in a vehicle file, in order (absorbed ones included).
    pub fn specs(&self) -> Vec<EffectSpec> {
        self.absorbed
            .iter()
            .chain(&self.effects)
            .map(|(e, p)| EffectSpec::new(*e, p))
            .collect()
    }

    /// The changes of every folded effect for one interval.
    #[inline]
    pub fn adjust(&self, iv: &Interval) -> Adjust {
        fold(&self.effects, iv, &self.nominal)
    }

    /// Battery terminal energy of one interval [J].
    #[inline]
    pub fn interval_energy_j(&self, iv: &Interval) -> f64 {
        self.energy_with_j(iv, &self.adjust(iv))
    }

    /// [`Model::interval_energy_j`] of every interval of `ivs` [J], the same numbers: the
    /// effects are folded a batch of intervals at a time ([`fold_all`]), which is what a fit
    /// that evaluates every interval for every parameter trial spends its time on.
    pub fn interval_energies_j(&self, ivs: &[Interval]) -> Vec<f64> {
        const BATCH: usize = 256;
        let mut adjs = [Adjust::default(); BATCH];
        let mut out = Vec::with_capacity(ivs.len());
        for batch in ivs.chunks(BATCH) {
            let adjs = &mut adjs[..batch.len()];
            fold_all(&self.effects, batch, &self.nominal, adjs);
            out.extend(
                batch
                    .iter()
                    .zip(adjs.iter())
                    .map(|(iv, a)| self.energy_with_j(iv, a)),
            );
        }
        out
    }

    /// Battery terminal energy of one interval with the effects' changes `adj` [J].
    #[inline]
    fn energy_with_j(&self, iv: &Interval, adj: &Adjust) -> f64 {
        let p = match &self.vehicle {
            ModelVehicle::SimpleEv(ev) => ev.interval_power(iv, adj).powers.battery_w,
            ModelVehicle::SemCar(car) => car.interval_power(iv, adj, &self.pack).battery_w,
        };
        p * iv.dt_s
    }

    /// Terminal voltage at pack current `current_a` [V] (with any extra resistance of the
    /// effects): OCV − (R + ΔR)·I for a simple EV, the pack's curve at the model's pack point
    /// for a SEM car.
    #[inline]
    pub fn terminal_voltage_v(&self, iv: &Interval, current_a: f64) -> f64 {
        let adj = self.adjust(iv);
        match &self.vehicle {
            ModelVehicle::SimpleEv(ev) => {
                ev.battery_ocv_v
                    - (ev.battery_resistance_ohm + adj.battery_resistance_ohm) * current_a
            }
            ModelVehicle::SemCar(car) => {
                car.battery
                    .terminal_voltage_v(self.pack.soc, self.pack.v_rc_v, current_a)
                    - adj.battery_resistance_ohm * current_a
            }
        }
    }

    /// Whether a log without a voltage is scored by ∫ V_model·I_measured dt (a SEM car's
    /// logger often records the current only); a simple EV needs a logged power or voltage.
    pub fn scores_current_only(&self) -> bool {
        matches!(self.vehicle, ModelVehicle::SemCar(_))
    }

    /// The vehicle as it goes into a file: the nominal one with `effects` (a SEM car with the
    /// absorbable ones written into its parameters).
    pub fn to_vehicle(&self) -> Result<Vehicle> {
        let specs: Vec<EffectSpec> = self
            .effects
            .iter()
            .map(|(e, p)| EffectSpec::new(*e, p))
            .collect();
        Ok(match &self.vehicle {
            ModelVehicle::SimpleEv(ev) => {
                let mut ev = ev.clone();
                ev.effects = self.specs();
                Vehicle::SimpleEv(ev)
            }
            ModelVehicle::SemCar(car) => {
                let mut params = car.params.clone();
                params.effects = specs;
                let name = params.name.clone();
                Vehicle::SemCar(Box::new(SemCar::new(params, &name)?))
            }
        })
    }
}

fn resolve_all(
    specs: &[EffectSpec],
    context: &str,
) -> Result<Vec<(&'static dyn Effect, Vec<f64>)>> {
    specs.iter().map(|s| s.resolve(context)).collect()
}

/// Refuses an effect that does not apply to the model's kind of vehicle.
pub fn check_applies(model: &Model, effect: &dyn Effect) -> Result<()> {
    if effect.applies_to(model.kind()) {
        return Ok(());
    }
    Err(Error::Parse {
        path: model.name().into(),
        message: format!(
            "effect `{}` does not apply to a {} (effects for it: {})",
            effect.name(),
            model.kind().label(),
            crate::effects::REGISTRY
                .iter()
                .filter(|e| e.applies_to(model.kind()))
                .map(|e| e.name())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}
