//! Steady wind. The air speed is the ground speed plus the head-wind component
//! v_h = v_w·cos(ψ − θ_w), with ψ the compass heading of travel and θ_w the compass direction
//! the wind blows **from**:
//!
//! ΔF = ½·ρ·C_dA·[(v + v_h)·|v + v_h| − v²] [N].
//!
//! cos(ψ − θ_w) = cos ψ·cos θ_w + sin ψ·sin θ_w, with the interval's heading kept as a unit
//! vector ([`super::Heading`]) and sin θ_w, cos θ_w taken once per batch of intervals
//! ([`Effect::apply_all`]): a fit evaluates the wind on every interval for every trial of
//! its direction.

use super::{Adjust, Effect, Interval, ModelKind, Nominal, Param};

/// ΔF of the wind [N] for `speed_mps` from the direction of `(sin θ_w, cos θ_w)`, on one
/// interval (the module's equation).
#[inline]
fn extra_drag_n(speed_mps: f64, from: (f64, f64), iv: &Interval, n: &Nominal) -> f64 {
    let v = iv.speed_mps;
    if v <= 0.0 {
        return 0.0;
    }
    let head = speed_mps * iv.heading.cos_to(from);
    let air = v + head;
    0.5 * n.air_density_kg_m3 * n.cda_m2 * (air * air.abs() - v * v)
}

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
    fn condition(&self) -> Option<super::Condition> {
        Some(super::Condition::Heading)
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
        adj.force_n += extra_drag_n(p[0], p[1].to_radians().sin_cos(), iv, n);
    }
    /// A steady wind at the top of its range (25 m/s, Beaufort 10, a storm) is the data
    /// asking for more drag than any wind a vehicle is tested in: the residual has the
    /// signature, not the cause (on the RAKATA log a 187 s session of one loop direction).
    fn implausible(&self, p: &[f64], _n: &Nominal) -> Vec<String> {
        let top = self.params()[0].upper;
        if p[0] >= top * (1.0 - 1e-6) {
            vec![format!(
                "a steady wind of {:.1} m/s sits at the top of its range ({top} m/s, a storm): \
                 the data ask for more than a wind gives",
                p[0]
            )]
        } else {
            Vec::new()
        }
    }
    fn apply_all(&self, p: &[f64], ivs: &[Interval], n: &Nominal, adjs: &mut [Adjust]) {
        let from = p[1].to_radians().sin_cos();
        for (iv, adj) in ivs.iter().zip(adjs) {
            adj.force_n += extra_drag_n(p[0], from, iv, n);
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn nominal() -> Nominal {
        Nominal {
            kind: ModelKind::SimpleEv,
            mass_kg: 1500.0,
            cda_m2: 0.6,
            crr: 0.01,
            air_density_kg_m3: 1.2,
            aux_power_w: 300.0,
            drive_efficiency: 0.9,
            regen_efficiency: 0.7,
            battery_resistance_ohm: 0.1,
        }
    }

    #[test]
    fn a_wind_at_the_top_of_its_range_is_implausible_and_a_fresh_breeze_is_not() {
        let top = Wind.params()[0].upper;
        assert_eq!(Wind.implausible(&[top, 0.0], &nominal()).len(), 1);
        assert!(Wind.implausible(&[10.0, 180.0], &nominal()).is_empty());
        assert!(Wind.implausible(&[0.0, 0.0], &nominal()).is_empty());
    }
}
