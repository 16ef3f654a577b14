//! Speed-dependent rolling resistance: C_rr(v) = C_rr + c_v·v (tyre hysteresis grows with
//! the deformation rate):
//!
//! ΔF = m·g·cos θ·c_v·v [N].

use super::{Adjust, Effect, Interval, ModelKind, Nominal, Param};
use crate::vehicle::body::GRAVITY_MPS2;
use crate::vehicle::SemCarParams;

/// Rolling-resistance coefficient growing linearly with speed.
pub struct CrrSpeed;

impl Effect for CrrSpeed {
    fn name(&self) -> &'static str {
        "crr_speed"
    }
    fn physics(&self) -> &'static str {
        "tyre rolling resistance grows with speed (hysteresis at a higher deformation rate)"
    }
    fn signature(&self) -> &'static str {
        "residual force proportional to speed, the same in every direction, zero at rest"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param::new("crr_per_mps", -0.002, 0.01, 0.0, 0.0001)]
    }
    fn applies_to(&self, _kind: ModelKind) -> bool {
        true
    }
    fn absorb(&self, p: &[f64], car: &mut SemCarParams) -> bool {
        car.body.crr_per_mps += p[0];
        true
    }
    fn apply(&self, p: &[f64], iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        if iv.speed_mps > 0.0 {
            adj.force_n += iv.mass_kg * GRAVITY_MPS2 * iv.cos_grade() * p[0] * iv.speed_mps;
        }
    }
    fn explain(&self, p: &[f64], sd: &[f64], n: &Nominal) -> String {
        format!(
            "the residual force grows linearly with speed in every direction: rolling resistance C_rr = {:.4} + {:.2e} ± {:.1e}·v (v in m/s), {:.0} % more at 20 m/s",
            n.crr,
            p[0],
            sd[0],
            100.0 * p[0] * 20.0 / n.crr.max(1e-9)
        )
    }
}
