//! Payload (mass) error: the vehicle is heavier (or lighter) than the model is told, which
//! changes rolling resistance, hill climbing and the inertia of every acceleration:
//!
//! ΔF = Δm·(g·C_rr·cos θ + g·sin θ + (1 + f_rot)·a) [N].

use super::{Adjust, Effect, Interval, ModelKind, Nominal, Param};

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
        vec![Param::new("extra_mass_kg", -20_000.0, 40_000.0, 0.0, 100.0)]
    }
    fn applies_to(&self, _kind: ModelKind) -> bool {
        true
    }
    fn apply(&self, p: &[f64], _iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        adj.mass_kg += p[0];
    }
    /// Less than half the nominal mass, or more than four times it, is not a payload.
    fn implausible(&self, p: &[f64], n: &Nominal) -> Vec<String> {
        let m = n.mass_kg + p[0];
        if m < 0.5 * n.mass_kg || m > 4.0 * n.mass_kg {
            vec![format!(
                "a mass of {m:.0} kg is {:.2} × the nominal {:.0} kg",
                m / n.mass_kg,
                n.mass_kg
            )]
        } else {
            Vec::new()
        }
    }
    fn explain(&self, p: &[f64], sd: &[f64], n: &Nominal) -> String {
        format!(
            "the residual follows acceleration and climbs: the vehicle carries about {:.0} ± {:.0} kg more than the nominal {:.0} kg",
            p[0], sd[0], n.mass_kg
        )
    }
}
