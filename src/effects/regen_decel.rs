//! Deceleration-dependent regenerative braking: the share of braking energy the motor
//! recovers falls in gentle decelerations (VT-CPEM, Fiori et al. 2016):
//! η_rb = exp(−α/|a|) for a < 0, applied on top of the nominal regen efficiency.

use super::{Adjust, Effect, Interval, Nominal, Param};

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
        vec![Param {
            name: "alpha_mps2",
            lower: 0.0,
            upper: 3.0,
            initial: 0.05,
            angle_deg: false,
        }]
    }
    fn apply(&self, p: &[f64], iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        if iv.accel_mps2 < 0.0 {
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
