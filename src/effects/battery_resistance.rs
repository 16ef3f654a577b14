//! Battery internal resistance: the pack is more resistive than the model is told, so the
//! terminal voltage sags more under load, V = OCV − (R + ΔR)·I. It shows in the voltage
//! channel (the logged terminal power is the load's power and does not change).

use super::{Adjust, Channel, Effect, Interval, Nominal, Param};

/// Extra series resistance of the pack.
pub struct BatteryResistance;

impl Effect for BatteryResistance {
    fn name(&self) -> &'static str {
        "battery_resistance"
    }
    fn physics(&self) -> &'static str {
        "the pack's internal resistance is higher (ageing, cold), so its voltage sags more under load"
    }
    fn signature(&self) -> &'static str {
        "terminal-voltage residual proportional to the current: V_meas − V_model = −ΔR·I"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param::new("extra_ohm", -1.0, 5.0, 0.0, 0.05)]
    }
    fn channel(&self) -> Channel {
        Channel::Voltage
    }
    fn apply(&self, p: &[f64], _iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        adj.battery_resistance_ohm += p[0];
    }
    fn explain(&self, p: &[f64], sd: &[f64], n: &Nominal) -> String {
        format!(
            "the terminal voltage sags in proportion to the current: pack resistance {:.4} ± {:.4} Ω instead of {:.4} Ω",
            n.battery_resistance_ohm + p[0],
            sd[0],
            n.battery_resistance_ohm
        )
    }
}
