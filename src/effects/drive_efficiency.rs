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
        vec![Param::new("factor", 0.5, 1.3, 1.0, 0.05)]
    }
    fn apply(&self, p: &[f64], _iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        adj.drive_efficiency_factor *= p[0];
    }
    /// A drive efficiency above 1 is not a drivetrain.
    fn implausible(&self, p: &[f64], n: &Nominal) -> Vec<String> {
        let eta = n.drive_efficiency * p[0];
        if eta > 1.0 {
            vec![format!("drive efficiency {eta:.3} is above 1")]
        } else {
            Vec::new()
        }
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
