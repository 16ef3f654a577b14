//! Road-load coefficients as an alternative body model (Küng et al. 2019): rolling and aero
//! drag are replaced by F = f0 + f1·v + f2·v² (the coast-down "f-coefficients").

use super::{Adjust, Effect, Interval, Nominal, Param};

/// f0 + f1·v + f2·v² in place of rolling and aero.
pub struct RoadLoad;

/// The factor a fitted f0 may be off the nominal C_rr·m·g by (and f2 off ½·ρ·C_dA): tyre
/// rolling coefficients of road vehicles span about 0.006–0.015 (SAE J2452 data), a factor
/// of 2.5, and a body's C_dA is known to better than that.
pub const F0_FACTOR: f64 = 3.0;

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
    /// f1·v is `crr_speed`, and on a SEM car f0 is `rolling` and f2 is `aero`.
    fn contains(&self) -> &'static [&'static str] {
        &["crr_speed", "rolling", "aero"]
    }
    fn params(&self) -> Vec<Param> {
        vec![
            Param::new("f0_n", 0.0, 5_000.0, 200.0, 50.0),
            Param::new("f1_n_s_per_m", 0.0, 200.0, 0.0, 2.0),
            Param::new("f2_n_s2_per_m2", 0.0, 20.0, 1.0, 0.1),
        ]
    }
    /// A fit keeps to physical road-load coefficients: f0 within a factor
    /// [`F0_FACTOR`] of the nominal C_rr·m·g, f1 ≥ 0, and f2 within a factor [`F0_FACTOR`]
    /// of the nominal ½·ρ·C_dA.
    fn params_for(&self, n: &Nominal) -> Vec<Param> {
        let mut p = self.params();
        let f0 = n.mass_kg * crate::vehicle::body::GRAVITY_MPS2 * n.crr;
        let f2 = 0.5 * n.air_density_kg_m3 * n.cda_m2;
        if f0 > 0.0 {
            p[0] = Param::new("f0_n", f0 / F0_FACTOR, F0_FACTOR * f0, f0, 0.1 * f0);
        }
        if f2 > 0.0 {
            p[2] = Param::new(
                "f2_n_s2_per_m2",
                f2 / F0_FACTOR,
                F0_FACTOR * f2,
                f2,
                0.1 * f2,
            );
        }
        p
    }
    fn apply(&self, p: &[f64], _iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        adj.road_load = Some([p[0], p[1], p[2]]);
    }
    /// f1 < 0 (a resistance falling with speed) and an f0 more than a factor 3 from the
    /// nominal C_rr·m·g are not a vehicle's road load: a fit that gives them is trading the
    /// coefficients against another effect.
    fn implausible(&self, p: &[f64], n: &Nominal) -> Vec<String> {
        let mut out = Vec::new();
        if p[1] < 0.0 {
            out.push(format!(
                "f1 = {:.2} N·s/m is negative: a resistance that falls with speed is not a road load",
                p[1]
            ));
        }
        let f0_nominal = n.mass_kg * crate::vehicle::body::GRAVITY_MPS2 * n.crr;
        let tol = 1.0 + 1e-9;
        if f0_nominal > 0.0
            && !(f0_nominal / F0_FACTOR / tol..=F0_FACTOR * f0_nominal * tol).contains(&p[0])
        {
            out.push(format!(
                "f0 = {:.0} N is {:.1} × C_rr·m·g = {f0_nominal:.0} N: outside the factor {F0_FACTOR} a rolling resistance can be off by",
                p[0],
                p[0] / f0_nominal
            ));
        }
        out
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
