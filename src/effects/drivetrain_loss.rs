//! A SEM car's drivetrain and controller lose more (or less) than its model: every loss of
//! the motor, gear and chopper scaled by s (a loss scale, as used to calibrate loss maps,
//! e.g. the scaled efficiency maps of FASTSim and ADVISOR):
//!
//! ```text
//! R' = s·R,   I₀' = s·I₀ (copper and no-load losses of the motor)
//! 1 − η_g' = s·(1 − η_g)                   (gear)
//! 1/η_c' − 1 = s·(1/η_c − 1)               (controller map, every point)
//! ```
//!
//! Taken as the car's own parameters, so the forward simulation and `optimize` use them.

use super::{Adjust, Effect, Interval, ModelKind, Nominal, Param};
use crate::vehicle::SemCarParams;

/// Scale on the drivetrain and controller losses.
pub struct DrivetrainLoss;

impl Effect for DrivetrainLoss {
    fn name(&self) -> &'static str {
        "drivetrain_loss"
    }
    fn physics(&self) -> &'static str {
        "the motors, gears and controller lose more (or less) than their datasheets and the assumed controller map say"
    }
    fn signature(&self) -> &'static str {
        "residual grows with the drive current and speed while driving, absent while freewheeling"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param::new("scale", 0.2, 5.0, 1.0, 0.1)]
    }
    fn applies_to(&self, kind: ModelKind) -> bool {
        kind == ModelKind::SemCar
    }
    /// Not a force or a power of its own: on a SEM car the scale is absorbed.
    fn apply(&self, _p: &[f64], _iv: &Interval, _n: &Nominal, _adj: &mut Adjust) {}
    fn absorb(&self, p: &[f64], car: &mut SemCarParams) -> bool {
        let s = p[0];
        car.motor.resistance_ohm *= s;
        car.motor.no_load_current_a *= s;
        car.transmission.efficiency =
            (1.0 - s * (1.0 - car.transmission.efficiency)).clamp(0.3, 1.0);
        for row in &mut car.controller.map.efficiency {
            for eta in row.iter_mut() {
                *eta = (1.0 / (1.0 + s * (1.0 / *eta - 1.0))).clamp(0.05, 1.0);
            }
        }
        true
    }
    fn explain(&self, p: &[f64], sd: &[f64], _n: &Nominal) -> String {
        format!(
            "the residual follows the drive losses: motor, gear and controller losses × {:.2} ± {:.2}",
            p[0], sd[0]
        )
    }
}
