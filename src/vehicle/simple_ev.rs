//! Simple EV drivetrain for buses, minibuses and logs without throttle (backward mode).
//!
//! Exactly the nominal model of `shared/data/hidden-effects-dev` (its `vehicle.json` loads
//! as it is), docs/model.md §6:
//!
//! ```text
//! F = ½·ρ·C_dA·v² + m·g·C_rr·cos θ (while moving) + m·g·sin θ + m·(1 + f_rot)·a
//! P_wheel = F·v
//! P_batt  = P_wheel / η_drive   (P_wheel > 0)
//!         = P_wheel · η_regen   (P_wheel ≤ 0)      + P_aux at all times
//! V = OCV − R·I,  P_batt = V·I  →  I = (OCV − √(OCV² − 4·R·P_batt)) / (2R)
//! ```
//!
//! Over one interval of a speed trace the same equations are [`SimpleEv::interval_power`],
//! the one power function of the backward simulation, the measurement code and `synth`
//! (docs/model.md §6, §11): with the interval's mean speed v̄, acceleration a, climb Δh and
//! trip mass m, and the changes of an effect [`Adjust`] (ΔF, Δm, ΔP_aux, factors k_d, k_r
//! on the efficiencies, or f0 + f1·v + f2·v² in place of rolling + aero),
//!
//! ```text
//! F = F_roll + F_aero + (m·(1 + f_rot) + Δm)·a + ΔF,     F_roll, F_aero at mass m + Δm
//! P_wheel = F·v̄ + (m + Δm)·g·Δh/Δt
//! P_batt = P_wheel/(η_d·k_d) (P_wheel > 0),  max(P_wheel·η_r·k_r, −P_cap) (else)
//!          + P_aux + P_known + ΔP_aux
//! ```
//!
//! with P_known a logged auxiliary load (heater, A/C; 0 in simulation).
//!
//! Sources: hidden-effects-dev README (the nominal model); the same structure as the
//! EV-Fleet-Sim minibus model (propulsion 0.9 / regen 0.65; the published validation of
//! EV-Fleet-Sim on electric minibus taxis) and VT-CPEM (Fiori, Ahn and Rakha 2016, Applied
//! Energy 168, 257–268).

use serde::{Deserialize, Serialize};

use crate::effects::{Adjust, Interval, ModelKind, Nominal};
use crate::error::{check_range, Result};
use crate::vehicle::body::GRAVITY_MPS2;

fn default_air_density() -> f64 {
    1.2
}
fn default_initial_soc() -> f64 {
    0.9
}

/// Current [A] of an open-circuit voltage `ocv_v` behind `r_ohm` delivering terminal power
/// `power_w`: (OCV − √(OCV² − 4RP))/(2R); `None` when the pack cannot deliver it.
#[inline]
pub fn ocv_r_current_a(ocv_v: f64, r_ohm: f64, power_w: f64) -> Option<f64> {
    if r_ohm.abs() < 1e-12 {
        return Some(power_w / ocv_v);
    }
    let disc = ocv_v * ocv_v - 4.0 * r_ohm * power_w;
    (disc >= 0.0).then(|| (ocv_v - disc.sqrt()) / (2.0 * r_ohm))
}

/// Simple EV parameters (a flat file; the keys of `hidden-effects-dev/vehicle.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimpleEv {
    /// Vehicle name.
    pub name: String,
    /// File kind tag, `"simple_ev"` (optional in JSON files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// One-line description.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Test mass [kg].
    pub mass_kg: f64,
    /// Equivalent rotating mass as a fraction of the mass, f_rot [-].
    pub rotating_mass_factor: f64,
    /// Drag area C_d·A [m²].
    pub cda_m2: f64,
    /// Rolling-resistance coefficient [-].
    pub crr: f64,
    /// Battery-to-wheel efficiency while driving [-].
    pub drive_efficiency: f64,
    /// Wheel-to-battery efficiency while braking [-].
    pub regen_efficiency: f64,
    /// Auxiliary power drawn at all times [W].
    pub aux_power_w: f64,
    /// Pack open-circuit voltage [V].
    pub battery_ocv_v: f64,
    /// Pack internal resistance [Ω].
    pub battery_resistance_ohm: f64,
    /// Pack capacity [A·h].
    pub battery_capacity_ah: f64,
    /// Air density [kg/m³] (default 1.2).
    #[serde(default = "default_air_density")]
    pub air_density_kg_m3: f64,
    /// SoC at the start [-] (default 0.9).
    #[serde(default = "default_initial_soc")]
    pub initial_soc: f64,
    /// Extra physical effects (docs/measurement.md), e.g. from `ecotwin calibrate`.
    #[serde(default, skip_serializing_if = "Vec::is_empty", rename = "effect")]
    pub effects: Vec<crate::effects::EffectSpec>,
}

/// Battery-side powers of the simple EV at one instant [W].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SimplePowers {
    /// Wheel power F·v.
    pub wheel_w: f64,
    /// Battery terminal power (load power, including aux).
    pub battery_w: f64,
    /// Drive loss P/η − P while driving.
    pub drive_loss_w: f64,
    /// Regen loss |P|·(1 − η_r) while braking (of the part the drive regenerates).
    pub regen_loss_w: f64,
    /// Wheel braking power beyond a regeneration limit, taken by the friction brakes
    /// (`Adjust::regen_cap_w`; 0 without one).
    pub brake_w: f64,
    /// Auxiliary power drawn beside the drive: the vehicle's, a logged load and an effect's.
    pub aux_w: f64,
}

/// Every power of one interval [W] (forces [N]), from [`SimpleEv::interval_power`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct IntervalPower {
    /// Rolling resistance (or f0 + f1·v̄ with a road-load effect) [N].
    pub rolling_n: f64,
    /// Aerodynamic drag (or f2·v̄²) [N].
    pub aero_n: f64,
    /// Hill-climb power m·g·Δh/Δt [W].
    pub climb_w: f64,
    /// Inertial force (m·(1 + f_rot) + Δm)·a [N].
    pub inertia_n: f64,
    /// The battery side of the wheel power, with the wheel power itself.
    pub powers: SimplePowers,
}

impl SimpleEv {
    /// The one power function of an interval: the interval's kinematics `iv` (mass
    /// `iv.mass_kg`) with the changes `adj` of any effects (module docs).
    #[inline]
    pub fn interval_power(&self, iv: &Interval, adj: &Adjust) -> IntervalPower {
        let v = iv.speed_mps;
        let m = iv.mass_kg + adj.mass_kg;
        let (rolling_n, aero_n) = match adj.road_load {
            Some([f0, f1, f2]) if v > 0.0 => (f0 + f1 * v, f2 * v * v),
            Some(_) => (0.0, 0.0),
            None => {
                let (r, a, _) = self.road_forces_at_mass_n(m, v, 0.0, iv.cos_grade());
                (r, a)
            }
        };
        let inertia_n =
            (iv.mass_kg * (1.0 + self.rotating_mass_factor) + adj.mass_kg) * iv.accel_mps2;
        let climb_w = m * GRAVITY_MPS2 * iv.dh_m / iv.dt_s;
        let wheel_w = (rolling_n + aero_n + inertia_n + adj.force_n) * v + climb_w;
        IntervalPower {
            rolling_n,
            aero_n,
            climb_w,
            inertia_n,
            powers: self.adjusted_powers(wheel_w, adj, iv.known_aux_w),
        }
    }

    /// What effects are told about the vehicle (its nominal values, for bounds, explanations
    /// and the equations of some effects).
    pub fn nominal(&self) -> Nominal {
        Nominal {
            kind: ModelKind::SimpleEv,
            mass_kg: self.mass_kg,
            cda_m2: self.cda_m2,
            crr: self.crr,
            air_density_kg_m3: self.air_density_kg_m3,
            aux_power_w: self.aux_power_w,
            drive_efficiency: self.drive_efficiency,
            regen_efficiency: self.regen_efficiency,
            battery_resistance_ohm: self.battery_resistance_ohm,
        }
    }

    /// Inertial mass m·(1 + f_rot) [kg].
    #[inline]
    pub fn inertial_mass_kg(&self) -> f64 {
        self.mass_kg * (1.0 + self.rotating_mass_factor)
    }

    /// Resistive forces (rolling, aero, grade) [N] at speed v.
    #[inline]
    pub fn road_forces_n(&self, speed_mps: f64, sin_grade: f64, cos_grade: f64) -> (f64, f64, f64) {
        self.road_forces_at_mass_n(self.mass_kg, speed_mps, sin_grade, cos_grade)
    }

    /// Resistive forces (rolling, aero, grade) [N] at speed v for a mass of `mass_kg`.
    #[inline]
    fn road_forces_at_mass_n(
        &self,
        mass_kg: f64,
        speed_mps: f64,
        sin_grade: f64,
        cos_grade: f64,
    ) -> (f64, f64, f64) {
        let rolling = if speed_mps > 0.0 {
            mass_kg * GRAVITY_MPS2 * self.crr * cos_grade
        } else {
            0.0
        };
        let aero = 0.5 * self.air_density_kg_m3 * self.cda_m2 * speed_mps * speed_mps;
        let grade = mass_kg * GRAVITY_MPS2 * sin_grade;
        (rolling, aero, grade)
    }

    /// Battery powers for wheel power `wheel_w`.
    #[inline]
    pub fn powers(&self, wheel_w: f64) -> SimplePowers {
        self.adjusted_powers(wheel_w, &Adjust::default(), 0.0)
    }

    /// Battery powers for wheel power `wheel_w` with the efficiency factors and the extra
    /// auxiliary power of `adj`, plus a known (logged) auxiliary load `known_aux_w`.
    #[inline]
    fn adjusted_powers(&self, wheel_w: f64, adj: &Adjust, known_aux_w: f64) -> SimplePowers {
        let aux = self.aux_power_w + known_aux_w + adj.aux_w;
        if wheel_w > 0.0 {
            let dc = wheel_w / (self.drive_efficiency * adj.drive_efficiency_factor);
            SimplePowers {
                wheel_w,
                battery_w: dc + aux,
                drive_loss_w: dc - wheel_w,
                regen_loss_w: 0.0,
                brake_w: 0.0,
                aux_w: aux,
            }
        } else {
            let eta = self.regen_efficiency * adj.regen_efficiency_factor;
            let regen = wheel_w * eta;
            // a regeneration limit: the drive returns at most the cap, the brakes take the rest
            let dc = regen.max(-adj.regen_cap_w);
            let brake_w = if dc > regen && eta > 0.0 {
                (dc - regen) / eta
            } else {
                0.0
            };
            SimplePowers {
                wheel_w,
                battery_w: dc + aux,
                drive_loss_w: 0.0,
                regen_loss_w: dc - wheel_w - brake_w,
                brake_w,
                aux_w: aux,
            }
        }
    }

    /// Wheel power [W] whose battery power is `battery_w`: the inverse of [`Self::powers`],
    /// (P_batt − P_aux)·η_drive when positive, (P_batt − P_aux)/η_regen when negative
    /// (−∞ when η_regen = 0: braking then returns nothing, so no floor is ever reached).
    #[inline]
    pub fn wheel_power_for_battery_w(&self, battery_w: f64) -> f64 {
        let dc = battery_w - self.aux_power_w;
        if dc > 0.0 {
            dc * self.drive_efficiency
        } else if self.regen_efficiency > 0.0 {
            dc / self.regen_efficiency
        } else if dc < 0.0 {
            f64::NEG_INFINITY
        } else {
            0.0
        }
    }

    /// Pack current for terminal power `power_w`: (OCV − √(OCV² − 4RP))/(2R); `None` if the
    /// pack cannot deliver it.
    #[inline]
    pub fn battery_current_a(&self, power_w: f64) -> Option<f64> {
        ocv_r_current_a(self.battery_ocv_v, self.battery_resistance_ohm, power_w)
    }

    /// The physical range of every numeric key, [`SimpleEv::validate`] checks them
    /// (docs/guide.md, "Limits"): from a 50 kg e-bike-like cart to a 60 t articulated bus.
    pub const RANGES: [(&'static str, f64, f64); 12] = [
        ("mass_kg", 50.0, 60_000.0),
        ("rotating_mass_factor", 0.0, 0.5),
        ("cda_m2", 0.0, 15.0),
        ("crr", 0.0, 0.05),
        ("drive_efficiency", 0.3, 1.0),
        ("regen_efficiency", 0.0, 1.0),
        ("aux_power_w", 0.0, 50_000.0),
        ("battery_ocv_v", 1.0, 1500.0),
        ("battery_resistance_ohm", 0.0, 10.0),
        ("battery_capacity_ah", 0.1, 5000.0),
        ("air_density_kg_m3", 0.5, 1.6),
        ("initial_soc", 0.0, 1.0),
    ];

    /// The value of a key of [`SimpleEv::RANGES`].
    fn number(&self, key: &str) -> f64 {
        match key {
            "mass_kg" => self.mass_kg,
            "rotating_mass_factor" => self.rotating_mass_factor,
            "cda_m2" => self.cda_m2,
            "crr" => self.crr,
            "drive_efficiency" => self.drive_efficiency,
            "regen_efficiency" => self.regen_efficiency,
            "aux_power_w" => self.aux_power_w,
            "battery_ocv_v" => self.battery_ocv_v,
            "battery_resistance_ohm" => self.battery_resistance_ohm,
            "battery_capacity_ah" => self.battery_capacity_ah,
            "air_density_kg_m3" => self.air_density_kg_m3,
            _ => self.initial_soc,
        }
    }

    /// Checks every parameter against [`SimpleEv::RANGES`]; errors name the key.
    pub fn validate(&self, context: &str) -> Result<()> {
        let c = context;
        for (key, lo, hi) in Self::RANGES {
            check_range(c, key, self.number(key), lo, hi)?;
        }
        for e in &self.effects {
            e.resolve(c)?;
        }
        if let Some(k) = &self.kind {
            if k != "simple_ev" {
                return Err(crate::error::Error::Parse {
                    path: c.into(),
                    message: format!("key `kind` = \"{k}\": expected \"simple_ev\" for this file"),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::vehicle::{presets, Vehicle};

    /// A regeneration cap holds the battery power at −P_cap in hard braking and sends the
    /// rest to the brakes: wheel power + losses + brake = DC power, on both sides of it.
    #[test]
    fn a_regen_cap_sends_the_excess_to_the_brakes() {
        let Vehicle::SimpleEv(ev) = presets::vehicle("minibus-ev").unwrap() else {
            unreachable!()
        };
        let adj = crate::effects::Adjust {
            regen_cap_w: 10_000.0,
            ..crate::effects::Adjust::default()
        };
        let iv = crate::effects::Interval {
            dt_s: 1.0,
            speed_mps: 12.0,
            ds_m: 12.0,
            mass_kg: ev.mass_kg,
            ..crate::effects::Interval::default()
        };
        for accel in [-0.1, -0.5, -2.0] {
            let iv = crate::effects::Interval {
                accel_mps2: accel,
                ..iv
            };
            let free = ev
                .interval_power(&iv, &crate::effects::Adjust::default())
                .powers;
            let p = ev.interval_power(&iv, &adj).powers;
            let dc = p.battery_w - ev.aux_power_w;
            assert!(dc >= -10_000.0 - 1e-9, "{accel}: {p:?}");
            assert!((p.wheel_w + p.drive_loss_w + p.regen_loss_w + p.brake_w - dc).abs() < 1e-9);
            if free.battery_w - ev.aux_power_w < -10_000.0 {
                assert!(
                    (dc + 10_000.0).abs() < 1e-9 && p.brake_w > 0.0,
                    "{accel}: {p:?}"
                );
            } else {
                assert_eq!(p, free, "below the cap nothing changes");
            }
        }
    }

    /// `wheel_power_for_battery_w` inverts `powers` on both sides of zero.
    #[test]
    fn wheel_power_for_battery_inverts_powers() {
        let Vehicle::SimpleEv(ev) = presets::vehicle("minibus-ev").unwrap() else {
            unreachable!()
        };
        for p in [-40e3, -1.0, 0.0, 1.0, 25e3] {
            let back = ev.wheel_power_for_battery_w(ev.powers(p).battery_w);
            assert!((back - p).abs() < 1e-9, "{p}: {back}");
        }
    }
}
