//! Deceleration-dependent regenerative braking: the share of braking energy the motor
//! recovers falls in gentle decelerations (VT-CPEM, Fiori et al. 2016):
//! η_rb = exp(−α/|a|) for a < −a_db, applied on top of the nominal regen efficiency.
//!
//! The form is meant for braking events; it tends to zero as a → 0⁻, so on a logged speed a
//! little noise would switch regeneration off in every steady downhill interval. Decelerations
//! gentler than the deadband a_db = 0.15 m/s² (about 3σ of the acceleration noise of a 1 Hz
//! log after 1 s smoothing) are treated as steady driving.

use super::{Adjust, Effect, Interval, Nominal, Param};

/// Decelerations gentler than this are steady driving [m/s²].
pub const DEADBAND_MPS2: f64 = 0.15;

/// Regen efficiency exp(−α/|a|).
pub struct RegenDecel;

impl Effect for RegenDecel {
    fn name(&self) -> &'static str {
        "regen_decel"
    }
    fn physics(&self) -> &'static str {
        "regenerative braking recovers less in gentle decelerations (VT-CPEM η = exp(−α/|a|))"
    }
    fn signature(&self) -> &'static str {
        "residual only while braking, largest in gentle decelerations"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param::new("alpha_mps2", 0.0, 3.0, 0.05, 0.1)]
    }
    fn apply(&self, p: &[f64], iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        if iv.accel_mps2 < -DEADBAND_MPS2 {
            adj.regen_efficiency_factor *= (-p[0] / iv.accel_mps2.abs()).exp();
        }
    }
    fn explain(&self, p: &[f64], sd: &[f64], n: &Nominal) -> String {
        format!(
            "the residual appears while braking, most in gentle decelerations: regen efficiency {:.2}·exp(−α/|a|) with α = {:.3} ± {:.3} m/s² ({:.0} % recovered at −0.5 m/s²)",
            n.regen_efficiency,
            p[0],
            sd[0],
            100.0 * n.regen_efficiency * (-p[0] / 0.5).exp()
        )
    }
}
