//! Cabin climate as a machine: a blower and a heat pump (or air conditioner) whose coefficient
//! of performance falls as the gap between the cabin and the ambient air grows, with a
//! resistive (PTC) heater as its floor. Unlike the linear [`super::heater`], the electric
//! power is not linear in the ambient temperature:
//!
//! Q = UA·|T_set − T_amb| [W]  (heat the cabin loses, or gains, through its skin and its
//! fresh air),
//! COP = max(1, η_C·T_set,K/|T_set − T_amb|)  (a fraction η_C of the Carnot COP, whose hot
//! side is the cabin when heating and whose cold side is the cabin when cooling; never below
//! the COP of 1 of a resistive heater),
//! ΔP_batt = P_blower + Q/COP = P_blower + min(UA·|ΔT|, UA·ΔT²/(η_C·T_set,K)) [W].
//!
//! Near the setpoint the heat pump's power grows with ΔT²; far from it (or with η_C = 0, a
//! PTC heater alone) it is the heat load itself. Sources: the Carnot COP, T_hot/(T_hot −
//! T_cold) for heating and T_cold/(T_hot − T_cold) for cooling (Y. A. Çengel, M. A. Boles,
//! *Thermodynamics: An Engineering Approach*, McGraw-Hill, ch. 6); the heat load of a cabin
//! proportional to its temperature gap and the i3's PTC heating power against ambient
//! temperature (M. Steinstraeter, T. Heinrich, M. Lienkamp, "Effect of Low Temperature on
//! Electric Vehicle Range", World Electric Vehicle Journal 12(3), 115, 2021); heater and
//! blower power of the VT-CPEM climate model (C. Fiori, K. Ahn, H. A. Rakha, Applied Energy
//! 168, 257–268, 2016). The bounds (η_C ≤ 0.6, UA ≤ 1 000 W/K, a setpoint of 16–26 °C) are
//! physical ranges, not fitted values.

use super::{Adjust, Effect, Interval, Nominal, Param};

/// 0 °C in kelvin.
const ZERO_C_K: f64 = 273.15;

/// Blower plus a heat pump with a Carnot-fraction COP and a resistive floor.
pub struct Climate;

/// Electric power of the climate machine [W] at ambient `ambient_c` (parameters in the
/// order of [`Climate::params`]).
pub fn power_w(p: &[f64], ambient_c: f64) -> f64 {
    let (blower_w, ua_w_per_k, carnot_fraction, setpoint_c) = (p[0], p[1], p[2], p[3]);
    let gap_k = (setpoint_c - ambient_c).abs();
    let heat_w = ua_w_per_k * gap_k;
    let cop = if gap_k > 0.0 {
        (carnot_fraction * (setpoint_c + ZERO_C_K) / gap_k).max(1.0)
    } else {
        1.0
    };
    blower_w + heat_w / cop
}

impl Effect for Climate {
    fn name(&self) -> &'static str {
        "climate"
    }
    fn physics(&self) -> &'static str {
        "a blower and a heat pump (resistive below a COP of 1) hold the cabin at a setpoint: power grows with the square of a small temperature gap and linearly with a large one"
    }
    fn signature(&self) -> &'static str {
        "residual power constant within a trip, growing faster than linearly with the gap between ambient and cabin temperature, in both directions"
    }
    fn condition(&self) -> Option<super::Condition> {
        Some(super::Condition::Ambient)
    }
    fn params(&self) -> Vec<Param> {
        vec![
            Param::new("blower_w", 0.0, 1_500.0, 100.0, 100.0),
            Param::new("ua_w_per_k", 0.0, 1_000.0, 50.0, 50.0),
            Param::new("carnot_fraction", 0.0, 0.6, 0.3, 0.1),
            Param::new("setpoint_c", 16.0, 26.0, 21.0, 2.0),
        ]
    }
    /// It contains a constant load (the blower) and a heater: fitted when named only.
    fn candidate(&self) -> bool {
        false
    }
    fn apply(&self, p: &[f64], iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        adj.aux_w += power_w(p, iv.ambient_c);
    }
    fn explain(&self, p: &[f64], sd: &[f64], _n: &Nominal) -> String {
        format!(
            "the residual is a climate load: blower {:.0} ± {:.0} W, cabin heat loss {:.0} ± {:.0} W/K to a {:.1} °C setpoint, moved at {:.2} ± {:.2} of the Carnot COP (e.g. {:.0} W at 0 °C, {:.0} W at 30 °C)",
            p[0],
            sd[0],
            p[1],
            sd[1],
            p[3],
            p[2],
            sd[2],
            power_w(p, 0.0),
            power_w(p, 30.0)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_heat_pump_and_resistive_floor() {
        // 20 °C setpoint, 100 W/K, a third of Carnot, 200 W blower
        let p = [200.0, 100.0, 1.0 / 3.0, 20.0];
        let tk = 293.15;
        // at the setpoint only the blower runs
        assert_eq!(power_w(&p, 20.0), 200.0);
        // 10 K below: COP = (293.15/3)/10 = 9.77, power = 1 000 W / 9.77
        let cop = tk / 3.0 / 10.0;
        assert!((power_w(&p, 10.0) - (200.0 + 1_000.0 / cop)).abs() < 1e-9);
        // the same gap above (cooling) costs the same
        assert!((power_w(&p, 30.0) - power_w(&p, 10.0)).abs() < 1e-9);
        // quadratic while the COP is above 1: doubling the gap quadruples the machine power
        let m = |t: f64| power_w(&p, t) - 200.0;
        assert!((m(0.0) / m(10.0) - 4.0).abs() < 1e-9);
        // beyond a gap of η·T_K = 97.7 K the COP is 1: the heat load itself (resistive)
        assert!((power_w(&p, -90.0) - (200.0 + 100.0 * 110.0)).abs() < 1e-9);
        // η = 0 is a PTC heater: linear in the gap
        let ptc = [0.0, 100.0, 0.0, 20.0];
        assert!((power_w(&ptc, 5.0) - 1_500.0).abs() < 1e-9);
        assert!((power_w(&ptc, -5.0) - 2_500.0).abs() < 1e-9);
    }

    #[test]
    fn bounds_are_physical_and_hold_the_start() {
        for q in Climate.params() {
            assert!(q.lower <= q.initial && q.initial <= q.upper, "{}", q.name);
        }
        let p = Climate.params();
        assert_eq!(p[2].upper, 0.6); // below the Carnot limit
        assert!(p[3].lower >= 16.0 && p[3].upper <= 26.0);
        // within the bounds the power is never below the blower nor above blower + resistive
        let crate::vehicle::Vehicle::SimpleEv(ev) =
            crate::vehicle::presets::vehicle("bmw-i3").unwrap()
        else {
            unreachable!("bmw-i3 is a simple EV")
        };
        let n = crate::measure::model::simple_nominal(&ev);
        for t in [-20.0, 0.0, 15.0, 21.0, 35.0] {
            let v = [300.0, 200.0, 0.6, 21.0];
            let mut adj = Adjust::default();
            let iv = Interval {
                ambient_c: t,
                ..Interval::default()
            };
            Climate.apply(&v, &iv, &n, &mut adj);
            assert!(adj.aux_w >= 300.0 && adj.aux_w <= 300.0 + 200.0 * (21.0f64 - t).abs() + 1e-9);
        }
    }
}
