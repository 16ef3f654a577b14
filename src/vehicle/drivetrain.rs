//! The interface between a driven (forward or backward) simulation and an EV drivetrain: one
//! power function per vehicle, behind a small trait (docs/model.md §12.4, §13).
//!
//! A step asks the drivetrain for its [`Capability`] at the step's mean speed within a
//! battery-current window (the policy's current and slew limits, the pack's limits), picks a
//! wheel force within it, and calls [`Drivetrain::drive`], which splits a braking force into
//! regeneration and friction brake and returns every power of the step:
//!
//! ```text
//! P_batt = P_aux + F_motor·v̄ + Σ drivetrain losses        (the ledger rates of DriveOutcome)
//! F_wheel = F_motor − F_brake
//! ```
//!
//! Implemented here for the simple EV (constant efficiencies, [`SimpleEv::powers`]) and in
//! `pmsm_ev.rs` for the PMSM EV (the electric bus).

use crate::sim::ledger::{Flow, Ledger};
use crate::vehicle::battery::PackThevenin;
use crate::vehicle::body::RoadLoad;
use crate::vehicle::simple_ev::SimpleEv;
use crate::vehicle::traction_pack::PackState;

/// Battery-current window of one step [A]: `min_a` ≤ 0 (charging) ≤ `max_a` (discharging).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurrentWindow {
    pub min_a: f64,
    pub max_a: f64,
}

impl CurrentWindow {
    /// No limit in either direction.
    pub const UNLIMITED: CurrentWindow = CurrentWindow {
        min_a: f64::NEG_INFINITY,
        max_a: f64::INFINITY,
    };
}

/// What the drivetrain can do at one speed within a current window [N, magnitudes].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Capability {
    /// Largest tractive wheel force.
    pub traction_max_n: f64,
    /// Largest regenerative braking wheel force (friction brakes add to it without limit).
    pub regen_max_n: f64,
}

impl Capability {
    /// Brake blending: a wheel force F as (motor force, friction-brake force). Traction is all
    /// motor; braking goes to regeneration up to `regen_max_n` and the rest to the brakes.
    #[inline]
    pub fn blend(&self, wheel_force_n: f64) -> (f64, f64) {
        if wheel_force_n >= 0.0 {
            (wheel_force_n, 0.0)
        } else {
            let regen = (-wheel_force_n).min(self.regen_max_n);
            (-regen, -wheel_force_n - regen)
        }
    }
}

/// Everything one drive request produces.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DriveOutcome {
    /// Wheel force from the motor [N] (negative while regenerating).
    pub motor_force_n: f64,
    /// Friction-brake wheel force [N] (≥ 0).
    pub brake_force_n: f64,
    /// Motor shaft torque [N·m] (0 for a simple EV).
    pub motor_torque_nm: f64,
    /// Motor shaft speed [rad/s] (0 for a simple EV).
    pub motor_speed_rad_s: f64,
    /// Battery terminal power [W].
    pub battery_power_w: f64,
    /// Battery current [A].
    pub battery_current_a: f64,
    /// The pack could not deliver the power (the current falls back to P/E).
    pub undeliverable: bool,
    /// The tractive force asked for exceeds the capability (delivered all the same).
    pub over_capability: bool,
    /// Power rates [W] of the flows of this step: the drivetrain losses, the brake, the aux
    /// load and `BatteryTerminal`.
    pub rates: Ledger,
}

/// An EV drivetrain that a driven simulation can step.
pub trait Drivetrain {
    /// Vehicle name.
    fn name(&self) -> &str;
    /// Mass m [kg].
    fn mass_kg(&self) -> f64;
    /// Inertial mass m_eff (with the rotating parts) [kg].
    fn inertial_mass_kg(&self) -> f64;
    /// Road load at speed v on a grade (sin θ, cos θ).
    fn road_load(&self, speed_mps: f64, sin_grade: f64, cos_grade: f64) -> RoadLoad;
    /// Pack state at the start of a run.
    fn initial_pack(&self) -> PackState;
    /// The pack's own current limits (charge ≤ 0 ≤ discharge) [A].
    fn pack_limits(&self) -> CurrentWindow;
    /// Thevenin equivalent of the pack in state `s`.
    fn thevenin(&self, s: &PackState) -> PackThevenin;
    /// Advances the pack by `dt_s` at constant current.
    fn step_pack(&self, s: &PackState, current_a: f64, dt_s: f64) -> PackState;
    /// Current of one cell [A] for a pack current.
    fn cell_current_a(&self, pack_current_a: f64) -> f64;
    /// Capacity of one cell [A·h].
    fn cell_capacity_ah(&self) -> f64;
    /// Cell terminal-voltage limits (cut-off, charge limit) [V], if the pack has cell data.
    fn cell_voltage_limits_v(&self) -> Option<(f64, f64)>;
    /// Number of cells in series (to turn the pack voltage into a cell voltage).
    fn series_cells(&self) -> f64;
    /// Continuous motor torque rating [N·m], checked as an RMS limit over a run.
    fn rated_torque_nm(&self) -> Option<f64>;
    /// Tractive and regenerative capability at mean speed `speed_mps`, with the pack at
    /// Thevenin equivalent `th` ([`Drivetrain::thevenin`] of its state).
    fn capability(&self, speed_mps: f64, th: &PackThevenin, window: CurrentWindow) -> Capability;
    /// The one power function: wheel force `wheel_force_n` at mean speed `speed_mps`.
    /// Braking beyond `cap.regen_max_n` goes to the friction brake.
    fn drive(
        &self,
        wheel_force_n: f64,
        speed_mps: f64,
        th: &PackThevenin,
        cap: &Capability,
    ) -> DriveOutcome;
}

/// Pack current for terminal power `power_w`, with the fallback P/E (flagged) when the pack
/// cannot deliver it.
#[inline]
pub fn current_or_fallback(th: &PackThevenin, power_w: f64) -> (f64, bool) {
    match crate::vehicle::simple_ev::ocv_r_current_a(th.source_v, th.resistance_ohm, power_w) {
        Some(i) => (i, false),
        None => (power_w / th.source_v, true),
    }
}

/// Terminal power (E − r·I)·I at pack current I, with I held below E/2r (the maximum-power
/// current), so that a larger current bound never means less power.
#[inline]
pub fn pack_power_at_current_w(th: &PackThevenin, current_a: f64) -> f64 {
    let i = if th.resistance_ohm > 0.0 {
        current_a.min(th.source_v / (2.0 * th.resistance_ohm))
    } else {
        current_a
    };
    (th.source_v - th.resistance_ohm * i) * i
}

impl DriveOutcome {
    /// Fills in the battery side from the terminal power.
    #[inline]
    pub fn with_battery(mut self, th: &PackThevenin, battery_power_w: f64) -> Self {
        let (i, bad) = current_or_fallback(th, battery_power_w);
        self.battery_power_w = battery_power_w;
        self.battery_current_a = i;
        self.undeliverable = bad;
        self.rates.set(Flow::BatteryTerminal, battery_power_w);
        self
    }
}

impl Drivetrain for SimpleEv {
    fn name(&self) -> &str {
        &self.name
    }
    fn mass_kg(&self) -> f64 {
        self.mass_kg
    }
    fn inertial_mass_kg(&self) -> f64 {
        SimpleEv::inertial_mass_kg(self)
    }
    #[inline]
    fn road_load(&self, speed_mps: f64, sin_grade: f64, cos_grade: f64) -> RoadLoad {
        let (rolling_n, aero_n, grade_n) = self.road_forces_n(speed_mps, sin_grade, cos_grade);
        RoadLoad {
            rolling_n,
            aero_n,
            grade_n,
            cornering_n: 0.0,
        }
    }
    /// The simple EV has no thermal model: its cells are taken at 25 °C.
    fn initial_pack(&self) -> PackState {
        PackState {
            soc: self.initial_soc,
            v_rc_v: [0.0; 2],
            temperature_c: 25.0,
        }
    }
    fn pack_limits(&self) -> CurrentWindow {
        CurrentWindow::UNLIMITED
    }
    #[inline]
    fn thevenin(&self, _s: &PackState) -> PackThevenin {
        PackThevenin {
            source_v: self.battery_ocv_v,
            resistance_ohm: self.battery_resistance_ohm,
            ocv_v: self.battery_ocv_v,
        }
    }
    #[inline]
    fn step_pack(&self, s: &PackState, current_a: f64, dt_s: f64) -> PackState {
        PackState {
            soc: s.soc - current_a * dt_s / (3600.0 * self.battery_capacity_ah),
            ..*s
        }
    }
    /// The simple EV has no cell data: the pack is treated as one cell.
    fn cell_current_a(&self, pack_current_a: f64) -> f64 {
        pack_current_a
    }
    fn cell_capacity_ah(&self) -> f64 {
        self.battery_capacity_ah
    }
    fn cell_voltage_limits_v(&self) -> Option<(f64, f64)> {
        None
    }
    fn series_cells(&self) -> f64 {
        1.0
    }
    fn rated_torque_nm(&self) -> Option<f64> {
        None
    }
    /// Traction: the wheel power of the largest battery power in the window; regeneration:
    /// the wheel power of the most negative one (unlimited without a window).
    #[inline]
    fn capability(&self, speed_mps: f64, th: &PackThevenin, window: CurrentWindow) -> Capability {
        let inv_v = 1.0 / speed_mps.max(1e-6);
        let p_max = pack_power_at_current_w(th, window.max_a);
        // no charge limit (the simple EV's own pack): regeneration is not limited
        let regen_max_n = if window.min_a == f64::NEG_INFINITY {
            f64::INFINITY
        } else {
            let p_min = pack_power_at_current_w(th, window.min_a);
            (-self.wheel_power_for_battery_w(p_min)).max(0.0) * inv_v
        };
        Capability {
            traction_max_n: self.wheel_power_for_battery_w(p_max).max(0.0) * inv_v,
            regen_max_n,
        }
    }
    #[inline]
    fn drive(
        &self,
        wheel_force_n: f64,
        speed_mps: f64,
        th: &PackThevenin,
        cap: &Capability,
    ) -> DriveOutcome {
        let v = speed_mps.max(0.0);
        let (motor_force_n, brake_force_n) = cap.blend(wheel_force_n);
        let p = self.powers(motor_force_n * v);
        let mut rates = Ledger::default();
        rates.set(Flow::Drivetrain, p.drive_loss_w);
        rates.set(Flow::RegenLoss, p.regen_loss_w);
        rates.set(Flow::Brake, brake_force_n * v);
        rates.set(Flow::Aux, p.aux_w);
        let out = DriveOutcome {
            motor_force_n,
            brake_force_n,
            over_capability: wheel_force_n > cap.traction_max_n * (1.0 + 1e-9) + 1e-9,
            rates,
            ..DriveOutcome::default()
        };
        out.with_battery(th, p.battery_w)
    }
}

/// Test helper: at its capability in `window` a drivetrain draws the window's bounds, with no
/// friction braking; returns the pack's Thevenin equivalent and the capability.
#[cfg(test)]
pub(crate) fn check_capability_bounds<D: Drivetrain>(
    d: &D,
    speed_mps: f64,
    window: CurrentWindow,
    tol_a: f64,
) -> (PackThevenin, Capability) {
    let th = d.thevenin(&d.initial_pack());
    let cap = d.capability(speed_mps, &th, window);
    let up = d.drive(cap.traction_max_n, speed_mps, &th, &cap);
    assert!(
        (up.battery_current_a - window.max_a).abs() < tol_a,
        "{up:?}"
    );
    let down = d.drive(-cap.regen_max_n, speed_mps, &th, &cap);
    assert!(
        (down.battery_current_a - window.min_a).abs() < tol_a,
        "{down:?}"
    );
    assert_eq!(down.brake_force_n, 0.0);
    (th, cap)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::{presets, Vehicle};

    fn minibus() -> SimpleEv {
        match presets::vehicle("minibus-ev").unwrap() {
            Vehicle::SimpleEv(e) => e,
            _ => unreachable!(),
        }
    }

    /// Driving at the traction capability draws exactly the window's current.
    #[test]
    fn simple_ev_capability_matches_the_current_window() {
        let ev = minibus();
        let w = CurrentWindow {
            min_a: -40.0,
            max_a: 120.0,
        };
        let (s, cap) = check_capability_bounds(&ev, 12.0, w, 1e-9);
        // braking harder than regeneration allows goes to the friction brake
        let hard = ev.drive(-cap.regen_max_n - 500.0, 12.0, &s, &cap);
        assert!((hard.brake_force_n - 500.0).abs() < 1e-9);
        assert!((hard.battery_current_a + 40.0).abs() < 1e-9);
    }

    /// Power balance of one request: P_batt = aux + F_motor·v + drivetrain and regen losses.
    #[test]
    fn simple_ev_drive_balances_power() {
        let ev = minibus();
        let s = Drivetrain::thevenin(&ev, &Drivetrain::initial_pack(&ev));
        let cap = ev.capability(10.0, &s, CurrentWindow::UNLIMITED);
        for f in [-3000.0, -200.0, 0.0, 800.0, 4000.0] {
            let o = ev.drive(f, 10.0, &s, &cap);
            let r = &o.rates;
            let sum = r.get(Flow::Aux)
                + o.motor_force_n * 10.0
                + r.get(Flow::Drivetrain)
                + r.get(Flow::RegenLoss);
            assert!((sum - o.battery_power_w).abs() < 1e-9, "{f}: {o:?}");
        }
    }
}
