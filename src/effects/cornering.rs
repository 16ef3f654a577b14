//! Cornering (radial) tyre drag: carrying the lateral force F_y = m·v²·κ takes a slip angle
//! α = F_y/C_α, whose drag is F_y·sin α ≈ F_y²/C_α (linear tyre, Pacejka §1.2):
//!
//! ΔF = c·(m·v²·κ)², c = 1/C_α [rad/N].
//!
//! On a log, κ² is the smoothed estimate's square less its noise part
//! (`Interval::curvature_sq_excess_1pm2`, from two independent heading sources,
//! [`crate::measure::curvature`]): ΔF = c·m²·v⁴·(κ̂² − n²). Its mean is the drag of the true
//! κ²; on a straight it may be slightly negative in one interval, and averages to zero.
//!
//! A SEM car, whose body already has this drag with a stiffness C, takes it as its own
//! stiffness: 1/C' = 1/C + c.

use super::{Adjust, Effect, Interval, ModelKind, Nominal, Param};
use crate::vehicle::SemCarParams;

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
    fn condition(&self) -> Option<super::Condition> {
        Some(super::Condition::Curvature)
    }
    fn params(&self) -> Vec<Param> {
        vec![Param::new("drag_per_n", 0.0, 1e-3, 1e-6, 3e-05)]
    }
    fn applies_to(&self, _kind: ModelKind) -> bool {
        true
    }
    fn absorb(&self, p: &[f64], car: &mut SemCarParams) -> bool {
        let c0 = car.body.cornering_stiffness_n_per_rad;
        let c = if c0 > 0.0 { 1.0 / c0 } else { 0.0 } + p[0];
        car.body.cornering_stiffness_n_per_rad = if c > 0.0 { (1.0 / c).min(1e9) } else { 0.0 };
        true
    }
    fn apply(&self, p: &[f64], iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        adj.force_n += p[0] * lateral_force_sq_n2(iv);
    }
    /// ΔF = c·(m·v²)²·κ², κ² the two-source product: c's regressor is noisy.
    fn noisy_param(&self) -> Option<usize> {
        Some(0)
    }
    /// κ² → κ² + by·q (through the interval's excess, which the drag subtracts).
    fn shift_regressor(&self, iv: &mut Interval, replicate: f64, by: f64) {
        iv.curvature_sq_excess_1pm2 -= by * replicate;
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

/// (m·v²)²·(κ̂² − n²) [N²]: the squared lateral force, with κ² less its noise part.
#[inline]
fn lateral_force_sq_n2(iv: &Interval) -> f64 {
    let mv2 = iv.mass_kg * iv.speed_mps * iv.speed_mps;
    let k2 = iv.curvature_1pm * iv.curvature_1pm - iv.curvature_sq_excess_1pm2;
    mv2 * mv2 * k2
}
