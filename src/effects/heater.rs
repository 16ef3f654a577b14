//! Temperature-dependent heater and air conditioning: cabin climate power that grows with the
//! difference between the ambient temperature and a comfort temperature (VT-CPEM: 850 / 1200 /
//! 2200 W at 25 / 35 / −5 °C; Küng et al. 2019: the heater is 18 % of an eGolf's energy).
//!
//! ΔP_batt = k_heat·max(0, T_comfort − T_amb) + k_cool·max(0, T_amb − T_comfort) [W],
//! with T_comfort = 20 °C.

use super::{Adjust, Effect, Interval, Nominal, Param};

/// Comfort temperature of the cabin [°C].
pub const COMFORT_C: f64 = 20.0;

/// Climate power proportional to the temperature difference.
pub struct Heater;

impl Effect for Heater {
    fn name(&self) -> &'static str {
        "heater"
    }
    fn physics(&self) -> &'static str {
        "cabin heating (or cooling) power that grows with the gap between ambient and a 20 °C comfort temperature"
    }
    fn signature(&self) -> &'static str {
        "residual power constant within a trip, larger on cold (heating) or hot (cooling) trips"
    }
    fn condition(&self) -> Option<super::Condition> {
        Some(super::Condition::Ambient)
    }
    fn params(&self) -> Vec<Param> {
        vec![
            Param::new("heat_w_per_k", 0.0, 2_000.0, 50.0, 50.0),
            Param::new("cool_w_per_k", 0.0, 2_000.0, 50.0, 50.0),
        ]
    }
    fn apply(&self, p: &[f64], iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        let heat = (COMFORT_C - iv.ambient_c).max(0.0);
        let cool = (iv.ambient_c - COMFORT_C).max(0.0);
        adj.aux_w += p[0] * heat + p[1] * cool;
    }
    fn explain(&self, p: &[f64], sd: &[f64], _n: &Nominal) -> String {
        format!(
            "the residual is a constant power per trip that grows with the temperature gap to {COMFORT_C:.0} °C: heating of {:.0} ± {:.0} W/K below it and cooling of {:.0} ± {:.0} W/K above it (e.g. {:.0} W at 0 °C)",
            p[0], sd[0], p[1], sd[1], p[0] * COMFORT_C
        )
    }
}
