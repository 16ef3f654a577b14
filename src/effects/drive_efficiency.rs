//! Drive-efficiency error: the battery-to-wheel efficiency while driving differs from the
//! nominal one, P_batt = P_wheel/(η_d·k) for P_wheel > 0.

use super::{Adjust, Effect, Interval, Nominal, Param};

/// Factor on the drive efficiency.
pub struct DriveEfficiency;

impl Effect for DriveEfficiency {
    fn name(&self) -> &'static str {
        "drive_efficiency"
    }
    fn physics(&self) -> &'static str {
        "the motor, inverter and gearbox lose more (or less) of the traction power than the model assumes"
    }
    fn signature(&self) -> &'static str {
        "residual proportional to the positive traction power, absent while braking or stopped"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param {
            name: "factor",
            lower: 0.5,
            upper: 1.3,
            initial: 1.0,
            angle_deg: false,
        }]
    }
    fn apply(&self, p: &[f64], _iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        adj.drive_efficiency_factor *= p[0];
    }
    fn explain(&self, p: &[f64], sd: &[f64], n: &Nominal) -> String {
        format!(
            "the residual scales with traction power: the drive efficiency is {:.3} ± {:.3} instead of {:.3}",
            n.drive_efficiency * p[0],
            n.drive_efficiency * sd[0],
            n.drive_efficiency
        )
    }
}
