//! PWM motor controller (low-side MOSFET chopper, one channel per motor).
//!
//! Throttle h ∈ [0, 1] sets the duty d = h·d_max. The channel passes the motor power
//! P_m = d·V_batt·I_m and draws P_batt = P_m / η(I_m, h) from the battery, where η is read
//! bilinearly from an efficiency map over load current and throttle (docs/model.md §4).
//!
//! No measured map of the reference car's controller is published. The shipped map is
//! computed from the standard loss model of a chopper (TI application notes SLVAED3A and
//! SLUAAX9, and the LM5088 datasheet: conduction, switching and gate-drive losses; maxon ESCON
//! 50/5 Hardware Reference: 98 % peak efficiency and 98 % maximum duty):
//!
//! ```text
//! P_cond = d·I²·R_ds·k_hot   P_diode = V_F·I·(1 − d)   P_sw = ½·V·I·(t_r + t_f)·f_sw
//! P_fixed = P_gate + P_logic   P_wire = R_w·I²          η = P_m / (P_m + ΣP)
//! ```
//!
//! with the assumed values of [`ChopperLossModel::reference`]; see [`ChopperLossModel::map`].
//!
//! **Current limit.** A chopper limits the armature current cycle by cycle (`max_current_a`):
//! when the line I = (d·E − k·ω)/(R + n·d²·r_b/η) would exceed I_lim, the controller lowers
//! the duty to the d_lim that gives I = I_lim exactly (docs/model.md §4). It bounds the stall
//! current of a rotor spun up from rest and of a standing start. The reference car's value,
//! 25 A per channel, is the FuelFighter SEM simulation's 50 A limit for its two RE 50 motors
//! (FuelFighter/Car_Simulation, `initialization.m`); none (unlimited) when the key is absent.

use serde::{Deserialize, Serialize};

use crate::error::{check_range, Error, Result};
use crate::table::Table2;

/// Efficiency map as stored in a vehicle file: `efficiency[i][j]` at
/// (`load_current_a[i]`, `throttle[j]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EfficiencyMap {
    /// Load (motor) current axis [A], strictly increasing.
    pub load_current_a: Vec<f64>,
    /// Throttle axis [-], strictly increasing within [0, 1].
    pub throttle: Vec<f64>,
    /// Efficiency values in (0, 1], one row per current.
    pub efficiency: Vec<Vec<f64>>,
}

/// Controller parameters as stored in a vehicle file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerParams {
    /// Maximum PWM duty [-] (ESCON: 0.98).
    pub duty_max: f64,
    /// Armature current limit of one channel [A] (none: unlimited).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_current_a: Option<f64>,
    /// η(I_load, throttle).
    pub map: EfficiencyMap,
    /// Standby current [A]: what the controller's logic, the data logger and the car's
    /// other electronics draw from the pack whenever the car is switched on, whatever the
    /// throttle (docs/model.md §4, "Standby draw"). 0 (the default) when not measured; a
    /// car's own value comes from a log at standstill or from `ecotwin calibrate --mode
    /// forward --params …,standby_current_a`.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub standby_current_a: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Validated controller ready for the simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    pub duty_max: f64,
    /// Armature current limit of one channel [A] (`f64::INFINITY`: none).
    pub max_current_a: f64,
    map: Table2,
}

impl Controller {
    /// Validates the parameters (axes monotone, η in (0, 1]) and builds the bilinear map.
    pub fn new(p: &ControllerParams, context: &str) -> Result<Self> {
        let c = format!("{context} [controller]");
        check_range(&c, "duty_max", p.duty_max, 0.01, 1.0)?;
        if let Some(i) = p.max_current_a {
            check_range(&c, "max_current_a", i, 0.1, 10_000.0)?;
        }
        // from none to a few lamps and a radio on a 48 V pack
        check_range(&c, "standby_current_a", p.standby_current_a, 0.0, 5.0)?;
        for (i, &h) in p.map.throttle.iter().enumerate() {
            if !(0.0..=1.0).contains(&h) {
                return Err(Error::InvalidTable {
                    context: c.clone(),
                    message: format!("`map.throttle[{i}]` = {h}: expected a value in [0, 1]"),
                });
            }
        }
        for (i, row) in p.map.efficiency.iter().enumerate() {
            for (j, &e) in row.iter().enumerate() {
                if !(e > 0.0 && e <= 1.0) {
                    return Err(Error::InvalidTable {
                        context: c.clone(),
                        message: format!(
                            "`map.efficiency[{i}][{j}]` = {e}: an efficiency must lie in (0, 1]"
                        ),
                    });
                }
            }
        }
        let map = Table2::new(
            &c,
            "map.load_current_a",
            p.map.load_current_a.clone(),
            "map.throttle",
            p.map.throttle.clone(),
            "map.efficiency",
            &p.map.efficiency,
        )?;
        Ok(Controller {
            duty_max: p.duty_max,
            max_current_a: p.max_current_a.unwrap_or(f64::INFINITY),
            map,
        })
    }

    /// Duty from throttle, d = h·d_max.
    #[inline]
    pub fn duty(&self, throttle: f64) -> f64 {
        throttle.clamp(0.0, 1.0) * self.duty_max
    }

    /// Efficiency at load current `current_a` and `throttle` (clamped to the map).
    #[inline]
    pub fn efficiency(&self, current_a: f64, throttle: f64) -> f64 {
        self.map.eval(current_a, throttle)
    }

    /// The map's highest efficiency (bilinear reading never exceeds a node value).
    pub fn max_efficiency(&self) -> f64 {
        self.map.min_max().1
    }
}

/// Loss model of one chopper channel used to compute the shipped efficiency map.
/// Every value is an assumption (docs/model.md §4 lists what is known); change them and call
/// [`ChopperLossModel::map`] to make a map for another controller.
#[derive(Debug, Clone, PartialEq)]
pub struct ChopperLossModel {
    /// MOSFET on-resistance at 25 °C [Ω].
    pub r_ds_on_ohm: f64,
    /// Hot factor on R_ds(on) [-] (TI: ×1.3).
    pub r_ds_hot_factor: f64,
    /// Freewheel-diode forward drop [V] (Schottky).
    pub diode_forward_v: f64,
    /// Rise + fall time [s].
    pub switching_time_s: f64,
    /// Switching frequency [Hz].
    pub switching_frequency_hz: f64,
    /// Gate drive + logic power per channel [W].
    pub fixed_loss_w: f64,
    /// Wiring and shunt resistance [Ω].
    pub wiring_resistance_ohm: f64,
    /// Supply voltage used to compute the map [V].
    pub supply_v: f64,
}

impl ChopperLossModel {
    /// Assumed values for the reference car's controller.
    pub fn reference() -> Self {
        ChopperLossModel {
            r_ds_on_ohm: 0.008,
            r_ds_hot_factor: 1.3,
            diode_forward_v: 0.45,
            switching_time_s: 100e-9,
            switching_frequency_hz: 20_000.0,
            fixed_loss_w: 0.25,
            wiring_resistance_ohm: 0.010,
            supply_v: 50.0,
        }
    }

    /// Channel efficiency at load current `current_a` and duty `duty`.
    pub fn efficiency(&self, current_a: f64, duty: f64) -> f64 {
        let i = current_a;
        let p_out = duty * self.supply_v * i;
        let loss = duty * i * i * self.r_ds_on_ohm * self.r_ds_hot_factor
            + self.diode_forward_v * i * (1.0 - duty)
            + 0.5 * self.supply_v * i * self.switching_time_s * self.switching_frequency_hz
            + self.fixed_loss_w
            + self.wiring_resistance_ohm * i * i;
        if p_out <= 0.0 {
            return 0.01;
        }
        (p_out / (p_out + loss)).clamp(0.01, 1.0)
    }

    /// Map on the given axes (duty = throttle·duty_max), rounded to 4 decimals.
    pub fn map(&self, load_current_a: &[f64], throttle: &[f64], duty_max: f64) -> EfficiencyMap {
        let efficiency = load_current_a
            .iter()
            .map(|&i| {
                throttle
                    .iter()
                    .map(|&h| (self.efficiency(i, h * duty_max) * 1e4).round() / 1e4)
                    .map(|e: f64| e.max(0.01))
                    .collect()
            })
            .collect();
        EfficiencyMap {
            load_current_a: load_current_a.to_vec(),
            throttle: throttle.to_vec(),
            efficiency,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::presets;

    /// The shipped map is exactly what the documented loss model gives, so it can be
    /// regenerated and audited.
    #[test]
    fn shipped_map_is_the_documented_loss_model() {
        let p = presets::sem_car_params().controller;
        let m =
            ChopperLossModel::reference().map(&p.map.load_current_a, &p.map.throttle, p.duty_max);
        assert_eq!(m, p.map);
    }

    #[test]
    fn efficiency_above_one_is_rejected() {
        let mut p = presets::sem_car_params().controller;
        p.map.efficiency[1][2] = 1.02;
        let e = Controller::new(&p, "car.toml").unwrap_err().to_string();
        assert!(
            e.contains("map.efficiency[1][2]") && e.contains("(0, 1]"),
            "{e}"
        );
    }

    #[test]
    fn non_monotone_current_axis_is_rejected() {
        let mut p = presets::sem_car_params().controller;
        p.map.load_current_a.swap(1, 2);
        let e = Controller::new(&p, "car.toml").unwrap_err().to_string();
        assert!(
            e.contains("map.load_current_a") && e.contains("strictly increasing"),
            "{e}"
        );
    }
}
