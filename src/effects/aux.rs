//! Constant auxiliary load: extra DC power drawn at all times, moving or not
//! (lights, electronics, pumps, an unmodelled HVAC base load).
//!
//! ΔP_batt = P_aux [W].

use super::{Adjust, Effect, Interval, Nominal, Param};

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
        vec![Param {
            name: "extra_w",
            lower: -5_000.0,
            upper: 30_000.0,
            initial: 0.0,
            angle_deg: false,
        }]
    }
    fn apply(&self, p: &[f64], _iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        adj.aux_w += p[0];
    }
    fn explain(&self, p: &[f64], sd: &[f64], n: &Nominal) -> String {
        format!(
            "the residual is a constant power, also while stopped: an extra auxiliary load of {:.0} ± {:.0} W on top of the nominal {:.0} W",
            p[0], sd[0], n.aux_power_w
        )
    }
}
