//! Rolling resistance different from the model's: ΔF = m·g·cos θ·ΔC_rr while moving
//! (the C_rr of a coast-down or of the tyre data; SAE J2452 gives the tyre's own C_rr).
//!
//! A SEM car takes it as its own `body.crr` (C_rr + ΔC_rr), so that the forward simulation
//! and `optimize` use the fitted value.

use super::{Adjust, Effect, Interval, ModelKind, Nominal, Param};
use crate::vehicle::body::GRAVITY_MPS2;
use crate::vehicle::SemCarParams;

/// Extra rolling-resistance coefficient.
pub struct Rolling;

impl Effect for Rolling {
    fn name(&self) -> &'static str {
        "rolling"
    }
    fn physics(&self) -> &'static str {
        "the tyres roll with more (or less) resistance than the model's C_rr (pressure, surface, temperature)"
    }
    fn signature(&self) -> &'static str {
        "residual force constant while moving, zero at rest, the same at every speed"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param::new("extra_crr", -0.01, 0.03, 0.0, 5e-4)]
    }
    fn applies_to(&self, kind: ModelKind) -> bool {
        kind == ModelKind::SemCar
    }
    fn apply(&self, p: &[f64], iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        if iv.speed_mps > 0.0 {
            adj.force_n += iv.mass_kg * GRAVITY_MPS2 * iv.cos_grade() * p[0];
        }
    }
    fn absorb(&self, p: &[f64], car: &mut SemCarParams) -> bool {
        car.body.crr = (car.body.crr + p[0]).max(0.0);
        true
    }
    fn implausible(&self, p: &[f64], n: &Nominal) -> Vec<String> {
        let crr = n.crr + p[0];
        if crr <= 0.0 {
            vec![format!("C_rr = {crr:.5} is not positive: the fit trades rolling resistance against another effect")]
        } else {
            Vec::new()
        }
    }
    fn explain(&self, p: &[f64], sd: &[f64], n: &Nominal) -> String {
        format!(
            "a constant drag while moving: C_rr {:.5} ± {:.5} instead of {:.5}",
            n.crr + p[0],
            sd[0],
            n.crr
        )
    }
}
