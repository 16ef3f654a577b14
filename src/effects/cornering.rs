//! Cornering (radial) tyre drag: carrying the lateral force F_y = m·v²·κ takes a slip angle
//! α = F_y/C_α, whose drag is F_y·sin α ≈ F_y²/C_α (linear tyre, Pacejka §1.2):
//!
//! ΔF = c·(m·v²·κ)², c = 1/C_α [rad/N].

use super::{Adjust, Effect, Interval, Nominal, Param};

/// Cornering drag through a total cornering stiffness.
pub struct Cornering;

impl Effect for Cornering {
    fn name(&self) -> &'static str {
        "cornering"
    }
    fn physics(&self) -> &'static str {
        "tyres need a slip angle to carry the lateral force in a curve, and that slip drags the vehicle"
    }
    fn signature(&self) -> &'static str {
        "residual only in curves, growing with the square of the lateral force (v² κ)²"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param {
            name: "drag_per_n",
            lower: 0.0,
            upper: 1e-3,
            initial: 1e-6,
            angle_deg: false,
        }]
    }
    fn apply(&self, p: &[f64], iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        let fy = iv.mass_kg * iv.speed_mps * iv.speed_mps * iv.curvature_1pm;
        adj.force_n += p[0] * fy * fy;
    }
    fn explain(&self, p: &[f64], sd: &[f64], _n: &Nominal) -> String {
        let stiffness = if p[0] > 0.0 {
            1.0 / p[0]
        } else {
            f64::INFINITY
        };
        format!(
            "the residual appears in curves and grows with (v²κ)²: cornering drag F_y²/C_α with C_α ≈ {:.3e} N/rad (c = {:.3e} ± {:.1e} rad/N)",
            stiffness, p[0], sd[0]
        )
    }
}
