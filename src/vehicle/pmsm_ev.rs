//! Electric vehicle with a PMSM drive, a fixed gear, a traction pack and brake blending: the
//! 12 m electric bus `ebus-12m` (docs/model.md §12).
//!
//! ```text
//! road load        Body::road_load (§1), C_dA = C_d·A, no cornering term
//! inertia          m_eff = m + (n_w·J_w + J_m·G²)/r²
//! kinematics       ω_m = G·v/r
//! motoring         T_m = F·r/(G·η_g)          (F ≥ 0, the motor drives the wheels)
//! generating       T_m = F·r·η_g/G            (F < 0, the wheels drive the motor)
//! gear loss        P_g = T_m·ω_m − F_motor·v ≥ 0
//! motor/inverter   P_dc = T_m·ω_m + losses(T_m, ω_m)                       (pmsm.rs)
//! battery          P_batt = P_dc + P_aux,  I from (E − r·I)·I = P_batt    (traction_pack.rs)
//! ```
//!
//! **Brake blending.** A braking force is taken by regeneration up to the least of: the motor
//! envelope, the torque τ* that returns the most power (beyond it more regenerative torque
//! returns less), the charging-current floor of the step (pack limit, policy, slew), and a
//! linear fade to zero below `regen_fade_speed_mps`. The rest goes to the friction brakes,
//! which are not limited (a bus's service brakes exceed any deceleration a driver asks for).
//! Tractive force is limited by the envelope and by the step's discharge-current bound.

use serde::{Deserialize, Serialize};

use crate::error::{check_non_negative, check_positive, check_range, Error, Result};
use crate::sim::ledger::{Flow, Ledger};
use crate::vehicle::battery::PackThevenin;
use crate::vehicle::body::{Body, RoadLoad};
use crate::vehicle::drivetrain::{
    pack_power_at_current_w, Capability, CurrentWindow, DriveOutcome, Drivetrain,
};
use crate::vehicle::pmsm::{Pmsm, PmsmParams};
use crate::vehicle::traction_pack::{PackState, TractionPack, TractionPackParams};

/// Body of a PMSM EV (the `[body]` table): C_d and A apart, as a study fits them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PmsmEvBody {
    /// Curb mass [kg].
    pub curb_mass_kg: f64,
    /// Driver, passengers and load [kg].
    pub payload_kg: f64,
    /// Drag coefficient C_d [-].
    pub drag_coefficient: f64,
    /// Frontal area A [m²].
    pub frontal_area_m2: f64,
    /// Rolling-resistance coefficient f [-].
    pub crr: f64,
    /// Air density ρ [kg/m³].
    pub air_density_kg_m3: f64,
    /// Rolling radius of the driven wheels [m].
    pub wheel_radius_m: f64,
    /// Number of wheels.
    pub wheel_count: u32,
    /// Rotational inertia of one wheel with its tyre [kg·m²].
    pub wheel_inertia_kg_m2: f64,
}

impl PmsmEvBody {
    /// The shared road-load model of §1, with C_dA = C_d·A.
    pub fn to_body(&self) -> Body {
        Body {
            vehicle_mass_kg: self.curb_mass_kg,
            driver_mass_kg: self.payload_kg,
            crr: self.crr,
            crr_per_mps: 0.0,
            cda_m2: self.drag_coefficient * self.frontal_area_m2,
            air_density_kg_m3: self.air_density_kg_m3,
            wheel_radius_m: self.wheel_radius_m,
            wheel_count: self.wheel_count,
            wheel_inertia_kg_m2: self.wheel_inertia_kg_m2,
            cornering_stiffness_n_per_rad: 0.0,
        }
    }
}

/// Fixed reduction between the motor and the driven wheels (the `[driveline]` table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Driveline {
    /// Ratio G = motor speed / wheel speed [-].
    pub gear_ratio: f64,
    /// Gear and axle efficiency η_g [-], the same in both directions.
    pub gear_efficiency: f64,
}

/// Brake blending (the `[brakes]` table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BrakeBlending {
    /// Below this speed the regenerative torque fades linearly to zero [m/s].
    pub regen_fade_speed_mps: f64,
}

/// A PMSM EV as stored in a vehicle file (`kind = "pmsm_ev"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PmsmEvParams {
    pub name: String,
    /// File kind tag, `"pmsm_ev"`.
    pub kind: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Auxiliary load drawn at all times [W].
    pub aux_power_w: f64,
    pub body: PmsmEvBody,
    pub driveline: Driveline,
    pub brakes: BrakeBlending,
    pub motor: PmsmParams,
    pub battery: TractionPackParams,
}

/// A validated PMSM EV.
#[derive(Debug, Clone, PartialEq)]
pub struct PmsmEv {
    pub params: PmsmEvParams,
    pub body: Body,
    pub motor: Pmsm,
    pub pack: TractionPack,
    inertial_mass_kg: f64,
}

impl PmsmEv {
    /// Validates the parameters; errors name the file and the key.
    pub fn new(p: PmsmEvParams, context: &str) -> Result<Self> {
        if p.kind != "pmsm_ev" {
            return Err(Error::Parse {
                path: context.into(),
                message: format!(
                    "key `kind` = \"{}\": expected \"pmsm_ev\" for this file",
                    p.kind
                ),
            });
        }
        check_non_negative(context, "aux_power_w", p.aux_power_w)?;
        let bc = format!("{context} [body]");
        let b = &p.body;
        check_positive(&bc, "curb_mass_kg", b.curb_mass_kg)?;
        check_non_negative(&bc, "payload_kg", b.payload_kg)?;
        check_range(&bc, "drag_coefficient", b.drag_coefficient, 0.0, 3.0)?;
        check_range(&bc, "frontal_area_m2", b.frontal_area_m2, 0.0, 30.0)?;
        let body = b.to_body();
        body.validate(context)?;
        let dc = format!("{context} [driveline]");
        check_range(&dc, "gear_ratio", p.driveline.gear_ratio, 0.1, 100.0)?;
        check_range(
            &dc,
            "gear_efficiency",
            p.driveline.gear_efficiency,
            0.5,
            1.0,
        )?;
        check_range(
            &format!("{context} [brakes]"),
            "regen_fade_speed_mps",
            p.brakes.regen_fade_speed_mps,
            0.0,
            20.0,
        )?;
        let motor = Pmsm::new(&p.motor, context)?;
        let pack = TractionPack::new(&p.battery, context)?;
        let g = p.driveline.gear_ratio;
        let r = b.wheel_radius_m;
        let inertial_mass_kg =
            body.inertial_mass_kg() + p.motor.rotor_inertia_kg_m2 * g * g / (r * r);
        Ok(PmsmEv {
            params: p,
            body,
            motor,
            pack,
            inertial_mass_kg,
        })
    }

    /// Motor shaft speed ω_m = G·v/r [rad/s].
    #[inline]
    pub fn motor_speed_rad_s(&self, speed_mps: f64) -> f64 {
        self.params.driveline.gear_ratio * speed_mps.max(0.0) / self.body.wheel_radius_m
    }

    /// Wheel force per unit motor torque while motoring, G·η_g/r [1/m].
    #[inline]
    fn motoring_lever_per_m(&self) -> f64 {
        let d = &self.params.driveline;
        d.gear_ratio * d.gear_efficiency / self.body.wheel_radius_m
    }

    /// Wheel force per unit motor torque while generating, G/(η_g·r) [1/m].
    #[inline]
    fn generating_lever_per_m(&self) -> f64 {
        let d = &self.params.driveline;
        d.gear_ratio / (d.gear_efficiency * self.body.wheel_radius_m)
    }
}

impl Drivetrain for PmsmEv {
    fn name(&self) -> &str {
        &self.params.name
    }
    fn mass_kg(&self) -> f64 {
        self.body.mass_kg()
    }
    fn inertial_mass_kg(&self) -> f64 {
        self.inertial_mass_kg
    }
    fn road_load(&self, speed_mps: f64, sin_grade: f64, cos_grade: f64) -> RoadLoad {
        self.body.road_load(speed_mps, sin_grade, cos_grade, 0.0)
    }
    fn initial_pack(&self) -> PackState {
        self.pack.initial_state()
    }
    fn pack_limits(&self) -> CurrentWindow {
        CurrentWindow {
            min_a: -self.pack.max_charge_current_a(),
            max_a: self.pack.max_discharge_current_a(),
        }
    }
    fn thevenin(&self, s: &PackState) -> PackThevenin {
        self.pack.thevenin(s)
    }
    fn step_pack(&self, s: &PackState, current_a: f64, dt_s: f64) -> PackState {
        self.pack.step(s, current_a, dt_s)
    }
    fn cell_current_a(&self, pack_current_a: f64) -> f64 {
        pack_current_a / self.pack.parallel_cells()
    }
    fn cell_capacity_ah(&self) -> f64 {
        self.pack.params.cell.capacity_ah
    }
    fn cell_voltage_limits_v(&self) -> Option<(f64, f64)> {
        let c = &self.pack.params.cell;
        Some((c.min_voltage_v, c.max_voltage_v))
    }
    fn series_cells(&self) -> f64 {
        self.pack.series_cells()
    }
    fn rated_torque_nm(&self) -> Option<f64> {
        Some(self.motor.params.rated_torque_nm)
    }

    fn capability(&self, speed_mps: f64, th: &PackThevenin, window: CurrentWindow) -> Capability {
        let w = self.motor_speed_rad_s(speed_mps);
        let aux = self.params.aux_power_w;
        let envelope = self.motor.max_torque_nm(w);
        let p_dc_max = pack_power_at_current_w(th, window.max_a) - aux;
        let traction = envelope.min(self.motor.motoring_torque_for_dc_power_nm(p_dc_max, w));
        let p_dc_min = pack_power_at_current_w(th, window.min_a) - aux;
        let fade_v = self.params.brakes.regen_fade_speed_mps;
        let fade = if fade_v > 0.0 {
            (speed_mps / fade_v).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let regen = envelope.min(self.motor.regen_torque_for_dc_power_nm(p_dc_min, w)) * fade;
        Capability {
            traction_max_n: traction * self.motoring_lever_per_m(),
            regen_max_n: regen * self.generating_lever_per_m(),
        }
    }

    fn drive(
        &self,
        wheel_force_n: f64,
        speed_mps: f64,
        th: &PackThevenin,
        cap: &Capability,
    ) -> DriveOutcome {
        let v = speed_mps.max(0.0);
        let w = self.motor_speed_rad_s(v);
        let (motor_force_n, brake_force_n) = cap.blend(wheel_force_n);
        let torque = if motor_force_n >= 0.0 {
            motor_force_n / self.motoring_lever_per_m()
        } else {
            motor_force_n / self.generating_lever_per_m()
        };
        let (p_dc, losses) = self.motor.dc_power_w(torque, w);
        let mut rates = Ledger::default();
        rates.set(Flow::MotorCopper, losses.copper_w);
        rates.set(Flow::MotorNoLoad, losses.no_load_w);
        rates.set(Flow::Controller, losses.inverter_w);
        rates.set(Flow::Drivetrain, torque * w - motor_force_n * v);
        rates.set(Flow::Brake, brake_force_n * v);
        rates.set(Flow::Aux, self.params.aux_power_w);
        let out = DriveOutcome {
            motor_force_n,
            brake_force_n,
            motor_torque_nm: torque,
            motor_speed_rad_s: w,
            over_capability: wheel_force_n > cap.traction_max_n * (1.0 + 1e-9) + 1e-9,
            rates,
            ..DriveOutcome::default()
        };
        out.with_battery(th, p_dc + self.params.aux_power_w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::{presets, Vehicle};

    fn bus() -> PmsmEv {
        match presets::vehicle("ebus-12m").unwrap() {
            Vehicle::PmsmEv(b) => *b,
            _ => unreachable!(),
        }
    }

    /// Power balance of one request in every regime: P_batt = aux + F_motor·v + Σ losses.
    #[test]
    fn drive_balances_power() {
        let b = bus();
        let s = b.thevenin(&b.initial_pack());
        for v in [0.5, 3.0, 12.0] {
            let cap = b.capability(v, &s, b.pack_limits());
            for f in [-60e3, -5e3, 0.0, 4e3, cap.traction_max_n] {
                let o = b.drive(f, v, &s, &cap);
                let r = &o.rates;
                let losses = r.get(Flow::MotorCopper)
                    + r.get(Flow::MotorNoLoad)
                    + r.get(Flow::Controller)
                    + r.get(Flow::Drivetrain);
                let sum = r.get(Flow::Aux) + o.motor_force_n * v + losses;
                assert!((sum - o.battery_power_w).abs() < 1e-6, "{v} {f}: {o:?}");
                assert!(r.get(Flow::Drivetrain) >= -1e-9);
                assert!((o.motor_force_n - o.brake_force_n - f).abs() < 1e-9);
            }
        }
    }

    /// At the capability the current sits on the window's bound (or the motor envelope).
    #[test]
    fn capability_respects_the_current_window() {
        let b = bus();
        let w = CurrentWindow {
            min_a: -150.0,
            max_a: 250.0,
        };
        let (s, _) = crate::vehicle::drivetrain::check_capability_bounds(&b, 10.0, w, 1e-6);
        // the motor envelope binds at full window: 3500 N·m at low speed
        let full = b.capability(2.0, &s, b.pack_limits());
        let t = full.traction_max_n * b.body.wheel_radius_m
            / (b.params.driveline.gear_ratio * b.params.driveline.gear_efficiency);
        assert!((t - 3500.0).abs() < 1e-6, "{t}");
    }

    /// Regeneration fades out at standstill and never draws power to brake.
    #[test]
    fn regeneration_fades_and_never_costs_power() {
        let b = bus();
        let s = b.thevenin(&b.initial_pack());
        assert_eq!(b.capability(0.0, &s, b.pack_limits()).regen_max_n, 0.0);
        for v in [0.3, 1.0, 2.0, 5.0, 15.0] {
            let cap = b.capability(v, &s, b.pack_limits());
            let o = b.drive(-cap.regen_max_n, v, &s, &cap);
            let p_dc = o.battery_power_w - b.params.aux_power_w;
            assert!(p_dc <= 1e-9, "{v}: {p_dc}");
        }
    }

    #[test]
    fn inertial_mass_includes_wheels_and_rotor() {
        let b = bus();
        let p = &b.params;
        let r = p.body.wheel_radius_m;
        let g = p.driveline.gear_ratio;
        let expect = 19_000.0
            + (p.body.wheel_count as f64 * p.body.wheel_inertia_kg_m2
                + p.motor.rotor_inertia_kg_m2 * g * g)
                / (r * r);
        assert!((b.inertial_mass_kg() - expect).abs() < 1e-9);
    }
}
