//! Road-load coefficients as an alternative body model (Küng et al. 2019): rolling and aero
//! drag are replaced by F = f0 + f1·v + f2·v² (the coast-down "f-coefficients").

use super::{Adjust, Effect, Interval, Nominal, Param};

/// f0 + f1·v + f2·v² in place of rolling and aero.
pub struct RoadLoad;

impl Effect for RoadLoad {
    fn name(&self) -> &'static str {
        "road_load"
    }
    fn physics(&self) -> &'static str {
        "the body's resistance is better described by coast-down coefficients f0 + f1·v + f2·v² than by C_rr and C_dA"
    }
    fn signature(&self) -> &'static str {
        "residual force a smooth quadratic in speed, the same in every direction"
    }
    fn params(&self) -> Vec<Param> {
        vec![
            Param {
                name: "f0_n",
                lower: 0.0,
                upper: 5_000.0,
                initial: 200.0,
                angle_deg: false,
            },
            Param {
                name: "f1_n_s_per_m",
                lower: -200.0,
                upper: 200.0,
                initial: 0.0,
                angle_deg: false,
            },
            Param {
                name: "f2_n_s2_per_m2",
                lower: 0.0,
                upper: 20.0,
                initial: 1.0,
                angle_deg: false,
            },
        ]
    }
    fn apply(&self, p: &[f64], _iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        adj.road_load = Some([p[0], p[1], p[2]]);
    }
    fn explain(&self, p: &[f64], sd: &[f64], n: &Nominal) -> String {
        format!(
            "the resistance is better fitted by f0 = {:.0} ± {:.0} N, f1 = {:.2} ± {:.2} N·s/m, f2 = {:.3} ± {:.3} N·s²/m² (nominal: f0 ≈ {:.0} N, f2 ≈ {:.3})",
            p[0],
            sd[0],
            p[1],
            sd[1],
            p[2],
            sd[2],
            n.mass_kg * crate::vehicle::body::GRAVITY_MPS2 * n.crr,
            0.5 * n.air_density_kg_m3 * n.cda_m2
        )
    }
}
