//! Aerodynamic drag different from the model's: ΔF = ½·ρ·ΔC_dA·v² (the drag area of a
//! coast-down, SAE J2263, against the one assumed).
//!
//! A SEM car takes it as its own `body.cda_m2` (C_dA + ΔC_dA).

use super::{Adjust, Effect, Interval, ModelKind, Nominal, Param};
use crate::vehicle::SemCarParams;

/// Extra drag area.
pub struct Aero;

impl Effect for Aero {
    fn name(&self) -> &'static str {
        "aero"
    }
    fn physics(&self) -> &'static str {
        "the body has more (or less) aerodynamic drag than the model's C_dA"
    }
    fn signature(&self) -> &'static str {
        "residual force growing with v², the same in every direction"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param::new("extra_cda_m2", -2.0, 5.0, 0.0, 0.01)]
    }
    fn applies_to(&self, kind: ModelKind) -> bool {
        kind == ModelKind::SemCar
    }
    fn apply(&self, p: &[f64], iv: &Interval, n: &Nominal, adj: &mut Adjust) {
        adj.force_n += 0.5 * n.air_density_kg_m3 * p[0] * iv.speed_mps * iv.speed_mps;
    }
    fn absorb(&self, p: &[f64], car: &mut SemCarParams) -> bool {
        car.body.cda_m2 = (car.body.cda_m2 + p[0]).max(0.0);
        true
    }
    fn implausible(&self, p: &[f64], n: &Nominal) -> Vec<String> {
        let cda = n.cda_m2 + p[0];
        if cda <= 0.0 {
            vec![format!(
                "C_dA = {cda:.4} m² is not positive: the fit trades drag against another effect"
            )]
        } else {
            Vec::new()
        }
    }
    fn explain(&self, p: &[f64], sd: &[f64], n: &Nominal) -> String {
        format!(
            "a drag growing with v²: C_dA {:.4} ± {:.4} m² instead of {:.4} m²",
            n.cda_m2 + p[0],
            sd[0],
            n.cda_m2
        )
    }
}
