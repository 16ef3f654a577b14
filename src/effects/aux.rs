//! Constant auxiliary load: extra DC power drawn at all times, moving or not
//! (lights, electronics, pumps, an unmodelled HVAC base load).
//!
//! ΔP_batt = P_aux [W].

use super::{Adjust, Effect, Interval, ModelKind, Nominal, Param};

/// Extra constant auxiliary power.
pub struct Aux;

impl Effect for Aux {
    fn name(&self) -> &'static str {
        "aux"
    }
    fn physics(&self) -> &'static str {
        "an auxiliary load drawn at all times, moving or standing (electronics, pumps, HVAC base load)"
    }
    fn signature(&self) -> &'static str {
        "residual power constant in time: energy residual proportional to duration, present while stopped"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param::new("extra_w", -5_000.0, 30_000.0, 0.0, 500.0)]
    }
    fn applies_to(&self, _kind: ModelKind) -> bool {
        true
    }
    fn apply(&self, p: &[f64], _iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        adj.aux_w += p[0];
    }
    /// A total auxiliary power below zero would charge the battery.
    fn implausible(&self, p: &[f64], n: &Nominal) -> Vec<String> {
        let total = n.aux_power_w + p[0];
        if total < 0.0 {
            vec![format!("the auxiliary load {total:.0} W is negative")]
        } else {
            Vec::new()
        }
    }
    fn explain(&self, p: &[f64], sd: &[f64], n: &Nominal) -> String {
        format!(
            "the residual is a constant power, also while stopped: an extra auxiliary load of {:.0} ± {:.0} W on top of the nominal {:.0} W",
            p[0], sd[0], n.aux_power_w
        )
    }
}
