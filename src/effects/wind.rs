//! Steady wind. The air speed is the ground speed plus the head-wind component
//! v_h = v_w·cos(ψ − θ_w), with ψ the compass heading of travel and θ_w the compass direction
//! the wind blows **from**:
//!
//! ΔF = ½·ρ·C_dA·[(v + v_h)·|v + v_h| − v²] [N].

use super::{Adjust, Effect, Interval, ModelKind, Nominal, Param};

/// Steady wind of a speed and a direction.
pub struct Wind;

impl Effect for Wind {
    fn name(&self) -> &'static str {
        "wind"
    }
    fn physics(&self) -> &'static str {
        "a steady wind adds its head-wind component to the air speed, so aero drag rises into the wind and falls with it"
    }
    fn signature(&self) -> &'static str {
        "residual force grows with speed and changes sign with heading (positive into the wind, negative downwind)"
    }
    fn params(&self) -> Vec<Param> {
        vec![
            Param::new("speed_mps", 0.0, 25.0, 3.0, 3.0),
            Param::angle("from_deg"),
        ]
    }
    fn applies_to(&self, _kind: ModelKind) -> bool {
        true
    }
    fn apply(&self, p: &[f64], iv: &Interval, n: &Nominal, adj: &mut Adjust) {
        let v = iv.speed_mps;
        if v <= 0.0 {
            return;
        }
        let head = p[0] * (iv.heading_rad - p[1].to_radians()).cos();
        let air = v + head;
        adj.force_n += 0.5 * n.air_density_kg_m3 * n.cda_m2 * (air * air.abs() - v * v);
    }
    fn explain(&self, p: &[f64], sd: &[f64], _n: &Nominal) -> String {
        let from = p[1].rem_euclid(360.0);
        format!(
            "the residual grows with v² and changes sign with heading: wind of about {:.1} ± {:.1} m/s from the {} ({:.0}° ± {:.0}°)",
            p[0],
            sd[0],
            super::compass_name(from),
            from,
            sd[1]
        )
    }
}
