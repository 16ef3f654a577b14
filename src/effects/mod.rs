//! Candidate physical effects that a nominal model may lack.
//!
//! Each effect is one file holding its parameters (with units and bounds), its equations, a
//! residual signature and a one-line physical explanation, behind the small [`Effect`]
//! trait. An effect changes the simple-EV energy model of one logged interval through an
//! [`Adjust`] (an extra force at the wheel, extra mass, extra DC power, an efficiency, a
//! battery resistance). The diagnosis, the calibration and the synthetic-data generator all
//! read the one [`REGISTRY`]; adding an effect is one new file and one line there
//! (docs/measurement.md, "Adding an effect").

pub mod aero;
pub mod ambient_road_load;
pub mod aux;
pub mod battery_resistance;
pub mod climate;
pub mod cornering;
pub mod crr_speed;
pub mod drive_efficiency;
pub mod drivetrain_loss;
pub mod heater;
pub mod payload;
pub mod regen_decel;
pub mod regen_limit;
pub mod road_load;
pub mod rolling;
pub mod wind;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::vehicle::SemCarParams;

/// What an effect can see of one logged (or simulated) interval, and what the vehicle's one
/// power function ([`crate::vehicle::SimpleEv::interval_power`],
/// [`crate::vehicle::SemCar::interval_power`]) is given.
#[derive(Debug, Clone, Copy, PartialEq)]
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
    /// Direction of travel ([`Heading`]: the unit vector of a compass heading).
    pub heading: Heading,
    /// Path curvature [1/m].
    pub curvature_1pm: f64,
    /// What `curvature_1pm`² has beyond the path's κ² [1/m²] (sensor noise, and the
    /// smoothing of `curvature_1pm`), estimated from two independent heading sources
    /// ([`crate::measure::curvature`]); 0 when unknown. The cornering drag uses κ² − this.
    pub curvature_sq_excess_1pm2: f64,
    /// Ambient temperature [°C].
    pub ambient_c: f64,
    /// Vehicle mass of the trip [kg] (a trip-level parameter: the nominal mass, a logged
    /// `mass_kg`, a trip table or a fitted payload).
    pub mass_kg: f64,
    /// Logged auxiliary power drawn besides traction (heater, A/C, any `*_power_w` channel
    /// mapped as auxiliary), a known load [W] (0 when none is logged).
    pub known_aux_w: f64,
    /// Battery temperature [°C] (the ambient when not logged).
    pub battery_temp_c: f64,
    /// Time since the start of the trip, at the middle of the interval [s].
    pub trip_time_s: f64,
}

impl Default for Interval {
    fn default() -> Self {
        Interval {
            dt_s: 0.0,
            speed_mps: 0.0,
            accel_mps2: 0.0,
            ds_m: 0.0,
            dh_m: 0.0,
            heading: Heading::default(),
            curvature_1pm: 0.0,
            curvature_sq_excess_1pm2: 0.0,
            ambient_c: 20.0,
            mass_kg: 0.0,
            known_aux_w: 0.0,
            battery_temp_c: 20.0,
            trip_time_s: 0.0,
        }
    }
}

/// The direction of travel as a unit vector, (east, north) = (sin ψ, cos ψ) for a compass
/// heading ψ (0 = north, π/2 = east). Kept as a vector, computed once when an interval is
/// made, so that a component along another direction θ, cos(ψ − θ) = cos ψ·cos θ + sin ψ·sin θ
/// ([`Heading::cos_to`]), costs no trigonometry per interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heading {
    /// sin ψ [-].
    pub east: f64,
    /// cos ψ [-].
    pub north: f64,
}

impl Default for Heading {
    /// North.
    fn default() -> Self {
        Heading::compass_rad(0.0)
    }
}

impl Heading {
    /// The heading of compass angle `psi_rad` [rad].
    pub fn compass_rad(psi_rad: f64) -> Heading {
        let (east, north) = psi_rad.sin_cos();
        Heading { east, north }
    }

    /// cos(ψ − θ) for the direction θ given as `(sin θ, cos θ)`.
    #[inline]
    pub fn cos_to(&self, (sin_theta, cos_theta): (f64, f64)) -> f64 {
        self.north * cos_theta + self.east * sin_theta
    }
}

/// Largest |sin θ| of a grade taken from Δh/Δs (50 %: beyond it a logged elevation is noise).
pub const MAX_SIN_GRADE: f64 = 0.5;

impl Interval {
    /// An interval from the speeds at its ends: v̄ = (v₀ + v₁)/2, a = (v₁ − v₀)/Δt,
    /// Δs = v̄·Δt (the trapezoid of docs/model.md §11); the other fields at their defaults.
    pub fn from_speeds(dt_s: f64, v0_mps: f64, v1_mps: f64, dh_m: f64, mass_kg: f64) -> Self {
        let v = 0.5 * (v0_mps + v1_mps);
        Interval {
            dt_s,
            speed_mps: v,
            accel_mps2: (v1_mps - v0_mps) / dt_s,
            ds_m: v * dt_s,
            dh_m,
            mass_kg,
            ..Interval::default()
        }
    }

    /// sin θ = clamp(Δh/Δs, ±[`MAX_SIN_GRADE`]) (0 when standing).
    #[inline]
    pub fn sin_grade(&self) -> f64 {
        if self.ds_m > 1e-9 {
            (self.dh_m / self.ds_m).clamp(-MAX_SIN_GRADE, MAX_SIN_GRADE)
        } else {
            0.0
        }
    }

    /// cos θ = √(1 − sin²θ).
    #[inline]
    pub fn cos_grade(&self) -> f64 {
        let s = self.sin_grade();
        (1.0 - s * s).sqrt()
    }

    /// Lateral acceleration v²·κ [m/s²].
    #[inline]
    pub fn lateral_accel_mps2(&self) -> f64 {
        self.speed_mps * self.speed_mps * self.curvature_1pm
    }
}

/// Changes effects make to the nominal model of one interval. Start from
/// [`Adjust::default`] (no change); effects add to it ([`fold`]).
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
    /// Largest regenerated (charging) power of the drive [W] (infinite: no limit); braking
    /// beyond it goes to the friction brakes.
    pub regen_cap_w: f64,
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
            regen_cap_w: f64::INFINITY,
            road_load: None,
        }
    }
}

/// Effects with their parameter values, in the order they are folded.
pub type EffectSet<'a> = [(&'a dyn Effect, Vec<f64>)];

/// Registered effects with their parameter values, owned (a model's list of effects).
pub type EffectList = Vec<(&'static dyn Effect, Vec<f64>)>;

/// The one place effects are folded: every effect of `set` adds to one [`Adjust`] for the
/// interval, in order.
#[inline]
pub fn fold(set: &EffectSet, iv: &Interval, nominal: &Nominal) -> Adjust {
    let mut adj = Adjust::default();
    for (e, p) in set {
        e.apply(p, iv, nominal, &mut adj);
    }
    adj
}

/// [`fold`] for every interval of `ivs`: `adjs[k]` becomes the fold for `ivs[k]` (the same
/// operations in the same order), each effect's [`Effect::apply_all`] called once for the
/// batch rather than once per interval.
#[inline]
pub fn fold_all(set: &EffectSet, ivs: &[Interval], nominal: &Nominal, adjs: &mut [Adjust]) {
    adjs.fill(Adjust::default());
    for (e, p) in set {
        e.apply_all(p, ivs, nominal, adjs);
    }
}

/// Splits `set` for a SEM car: each effect that is one of the car's own parameters
/// ([`Effect::absorb`]) is written into `car` and returned first; the others, to be folded
/// into every interval, second (each list in the order of `set`).
pub fn split_absorbed(
    set: &EffectSet<'static>,
    car: &mut SemCarParams,
) -> (EffectList, EffectList) {
    let (mut absorbed, mut folded) = (Vec::new(), Vec::new());
    for (e, p) in set {
        if e.absorb(p, car) {
            absorbed.push((*e, p.clone()));
        } else {
            folded.push((*e, p.clone()));
        }
    }
    (absorbed, folded)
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
    /// Typical size of a value that matters, in the parameter's unit: the fit works on
    /// θ/scale so that every parameter is of order one (a cornering drag of 3·10⁻⁵ rad/N and
    /// an auxiliary load of 1 500 W alike), and multi-start fits start at multiples of it.
    pub scale: f64,
    /// Whether the parameter is an angle in degrees (periodic; the fit starts from several
    /// values).
    pub angle_deg: bool,
}

impl Param {
    /// A bounded parameter with its starting value and typical size.
    pub const fn new(
        name: &'static str,
        lower: f64,
        upper: f64,
        initial: f64,
        scale: f64,
    ) -> Param {
        Param {
            name,
            lower,
            upper,
            initial,
            scale,
            angle_deg: false,
        }
    }

    /// The scale a fit divides the parameter by: [`Param::scale`] when it is finite and
    /// positive, else 1.
    pub fn fit_scale(&self) -> f64 {
        if self.scale.is_finite() && self.scale > 0.0 {
            self.scale
        } else {
            1.0
        }
    }

    /// An angle in degrees (periodic), fitted from several starting directions.
    pub const fn angle(name: &'static str) -> Param {
        Param {
            name,
            lower: -360.0,
            upper: 720.0,
            initial: 0.0,
            scale: 90.0,
            angle_deg: true,
        }
    }
}

/// The kind of vehicle model an effect is applied to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// Constant efficiencies and an OCV–R pack (`kind = "simple_ev"`).
    SimpleEv,
    /// The SEM car: DC motors, freewheels, controller map, cell-level pack (`kind = "sem_car"`).
    SemCar,
}

impl ModelKind {
    /// Words for messages.
    pub fn label(self) -> &'static str {
        match self {
            ModelKind::SimpleEv => "simple EV",
            ModelKind::SemCar => "SEM car",
        }
    }
}

/// What the nominal vehicle tells an effect (for bounds and explanations).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nominal {
    /// The kind of model.
    pub kind: ModelKind,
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

/// A condition of the day that an effect depends on beyond the vehicle and the path: a
/// simulation of a plan or a cycle models the effect only when it is told the condition
/// ([`crate::sim::effects::SimEffects`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condition {
    /// The ambient temperature (heating, cooling, air density and tyres in the cold): a
    /// simulation takes it from `SimOptions::ambient_c` (`--ambient-c`).
    Ambient,
    /// The direction of travel against a wind: a cycle has no heading, and the wind is the
    /// weather of the logged days.
    Heading,
    /// The path's curvature (a cornering drag): a simulation has it from a track with
    /// positions (`--track`), not from a cycle's speeds.
    Curvature,
}

impl Condition {
    /// Why a simulation without the condition leaves the effect out, in words.
    pub fn missing(self) -> &'static str {
        match self {
            Condition::Ambient => "it depends on the ambient temperature: give --ambient-c",
            Condition::Heading => {
                "it is the wind of the logged days and needs the direction of travel"
            }
            Condition::Curvature => "it needs the path's curvature: give a --track with curves",
        }
    }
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
    /// The parameters with the bounds a fit on this vehicle keeps to: physical ranges that
    /// may depend on the nominal vehicle (e.g. road-load f0 within a factor of C_rr·m·g).
    /// Default: [`params`](Effect::params).
    fn params_for(&self, _nominal: &Nominal) -> Vec<Param> {
        self.params()
    }
    /// The channel it shows in (default: energy).
    fn channel(&self) -> Channel {
        Channel::Energy
    }
    /// Adds the effect with parameters `p` to `adj` for one interval.
    fn apply(&self, p: &[f64], iv: &Interval, nominal: &Nominal, adj: &mut Adjust);
    /// [`apply`](Effect::apply) for every interval of `ivs`, to `adjs[k]` for `ivs[k]`. An
    /// effect with work that depends on its parameters only (the wind's sin and cos of its
    /// direction) overrides it to do that work once per batch, through the same equation.
    #[inline]
    fn apply_all(&self, p: &[f64], ivs: &[Interval], nominal: &Nominal, adjs: &mut [Adjust]) {
        for (iv, adj) in ivs.iter().zip(adjs) {
            self.apply(p, iv, nominal, adj);
        }
    }
    /// A sentence that explains a fit in words, e.g. "wind of about 4 m/s from the south-west".
    fn explain(&self, p: &[f64], sd: &[f64], nominal: &Nominal) -> String;
    /// Whether the diagnosis tries it as a candidate (default: yes). An effect that contains
    /// others of the catalogue (the climate machine holds a constant load and a heater) is
    /// fitted only when named (`calibrate --effects`), so that it cannot win a diagnosis by
    /// its extra freedom alone.
    fn candidate(&self) -> bool {
        true
    }
    /// Simpler effects of the catalogue that this one holds as a special case (the road
    /// load's f1·v is a speed-proportional rolling resistance). The diagnosis names the
    /// simpler one unless this one beats it by as much as any effect must beat the nominal
    /// model (the significance ΔBIC, 10 by default): two extra parameters must earn their
    /// place against the nested model as the nested model did against none (default: none).
    fn contains(&self) -> &'static [&'static str] {
        &[]
    }
    /// A condition of the day beyond the vehicle and the path that the effect depends on
    /// (default: none: the effect is a property of the vehicle, modelled in every backward
    /// simulation of it).
    fn condition(&self) -> Option<Condition> {
        None
    }
    /// The kinds of vehicle the effect applies to (default: the simple EV only).
    fn applies_to(&self, kind: ModelKind) -> bool {
        kind == ModelKind::SimpleEv
    }
    /// Writes the effect into a SEM car's own parameters when it is one of them (C_rr, C_dA,
    /// cornering stiffness, loss scale), so that the forward simulation models it; returns
    /// whether it did. Such an effect is then not folded ([`apply`](Effect::apply) is not
    /// called for that car). Default: not a car parameter.
    fn absorb(&self, _p: &[f64], _car: &mut SemCarParams) -> bool {
        false
    }
    /// For an effect whose force is one parameter times a regressor that the log measures
    /// with noise of its own (the cornering drag's κ²): that parameter's index. A fit on a
    /// noisy regressor comes out low (regression dilution); [`crate::measure::eiv`] corrects
    /// it. Default: none.
    fn noisy_param(&self) -> Option<usize> {
        None
    }
    /// Moves the interval's noisy regressor by `by` times its noise replicate `replicate`
    /// ([`crate::measure::curvature::noise_replicate`]): the model's response to it is a
    /// replicate of the noise of the fit's Jacobian, at the model's own operating point.
    /// Default: nothing (no noisy regressor).
    fn shift_regressor(&self, _iv: &mut Interval, _replicate: f64, _by: f64) {}
    /// Physical implausibility of fitted values (e.g. a negative f1, an f0 far from C_rr·m·g):
    /// each problem as a sentence; an effect with any is flagged and kept out of a written
    /// vehicle file (docs/measurement.md, "An honest protocol"). Default: none.
    fn implausible(&self, _p: &[f64], _nominal: &Nominal) -> Vec<String> {
        Vec::new()
    }
}

/// Every effect the tool knows. The diagnosis tries each of them.
pub static REGISTRY: &[&dyn Effect] = &[
    &wind::Wind,
    &aux::Aux,
    &heater::Heater,
    &climate::Climate,
    &payload::Payload,
    &cornering::Cornering,
    &crr_speed::CrrSpeed,
    &regen_decel::RegenDecel,
    &regen_limit::RegenLimit,
    &drive_efficiency::DriveEfficiency,
    &battery_resistance::BatteryResistance,
    &road_load::RoadLoad,
    &ambient_road_load::AmbientRoadLoad,
    &rolling::Rolling,
    &aero::Aero,
    &drivetrain_loss::DrivetrainLoss,
];

/// The effect of that name.
pub fn by_name(name: &str) -> Result<&'static dyn Effect> {
    REGISTRY
        .iter()
        .copied()
        .find(|e| e.name() == name)
        .ok_or_else(|| Error::UnknownName {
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
