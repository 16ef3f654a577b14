//! Freewheel in each rear hub.
//!
//! It transmits only positive (driving) torque. With ω_m the motor speed and ω_w = G·v/r the
//! wheel-side speed referred to the motor shaft:
//!
//! - **engaged** (ω_m = ω_w): the motor torque T ≥ 0 reaches the wheel, and the rotor inertia
//!   is part of the vehicle's inertia;
//! - **overrunning** (ω_m < ω_w): no torque is transmitted; the rotor spins down on its own
//!   inertia and friction, J·dω_m/dt = T(ω_m), and no traction current flows.
//!
//! Engaged → overrunning when the motor torque falls to zero; overrunning → engaged when the
//! free rotor speed catches up with ω_w. Both switches are located inside the integration step
//! (docs/model.md §3).

use serde::{Deserialize, Serialize};

/// Engagement state of the freewheel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FreewheelState {
    /// Motor drives the wheel.
    Engaged,
    /// Wheel outruns the motor; no torque.
    Overrunning,
}

/// Freewheel parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Freewheel {
    /// Relative speed margin [-] within which an overrunning rotor counts as caught up with
    /// the wheel (numerical tolerance of the engagement event).
    #[serde(default = "default_tolerance")]
    pub engage_tolerance: f64,
}

fn default_tolerance() -> f64 {
    1e-9
}

impl Freewheel {
    /// Torque transmitted to the wheel side for a motor torque `motor_torque_nm`:
    /// max(0, T) while engaged, 0 while overrunning. Never negative.
    #[inline]
    pub fn transmitted_torque_nm(&self, state: FreewheelState, motor_torque_nm: f64) -> f64 {
        match state {
            FreewheelState::Engaged => motor_torque_nm.max(0.0),
            FreewheelState::Overrunning => 0.0,
        }
    }

    /// Whether a free rotor at `motor_speed` has caught up with `wheel_side_speed` [rad/s].
    #[inline]
    pub fn caught_up(&self, motor_speed_rad_s: f64, wheel_side_speed_rad_s: f64) -> bool {
        motor_speed_rad_s >= wheel_side_speed_rad_s * (1.0 - self.engage_tolerance) - 1e-12
    }

    /// Checks the tolerance.
    pub fn validate(&self, context: &str) -> crate::error::Result<()> {
        crate::error::check_range(
            &format!("{context} [freewheel]"),
            "engage_tolerance",
            self.engage_tolerance,
            0.0,
            0.1,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn never_transmits_negative_torque() {
        let f = Freewheel::default();
        for t in [-5.0, -1e-9, 0.0, 2.0] {
            assert!(f.transmitted_torque_nm(FreewheelState::Engaged, t) >= 0.0);
            assert_eq!(f.transmitted_torque_nm(FreewheelState::Overrunning, t), 0.0);
        }
    }
}
