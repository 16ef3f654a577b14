//! Payload (mass) error: the vehicle is heavier (or lighter) than the model is told, which
//! changes rolling resistance, hill climbing and the inertia of every acceleration:
//!
//! ΔF = Δm·(g·C_rr·cos θ + g·sin θ + (1 + f_rot)·a) [N].

use super::{Adjust, Effect, Interval, Nominal, Param};

/// Extra mass.
pub struct Payload;

impl Effect for Payload {
    fn name(&self) -> &'static str {
        "payload"
    }
    fn physics(&self) -> &'static str {
        "the vehicle carries more (or less) mass than the model is told: more rolling resistance, climbing and inertia"
    }
    fn signature(&self) -> &'static str {
        "residual proportional to acceleration and climbing work, and to distance through rolling resistance"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param {
            name: "extra_mass_kg",
            lower: -20_000.0,
            upper: 40_000.0,
            initial: 0.0,
            angle_deg: false,
        }]
    }
    fn apply(&self, p: &[f64], _iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        adj.mass_kg += p[0];
    }
    fn explain(&self, p: &[f64], sd: &[f64], n: &Nominal) -> String {
        format!(
            "the residual follows acceleration and climbs: the vehicle carries about {:.0} ± {:.0} kg more than the nominal {:.0} kg",
            p[0], sd[0], n.mass_kg
        )
    }
}
