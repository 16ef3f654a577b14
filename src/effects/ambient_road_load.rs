//! A road load that follows the ambient temperature T [°C]: the model's ρ and C_rr hold at
//! T_ref = 20 °C, and
//!
//! ```text
//! ρ(T)    = ρ · (T_ref + 273.15)/(T + 273.15)          ideal gas at the site's pressure
//! C_rr(T) = C_rr · (1 + K_t·(T_ref − T))              tyre rolling resistance, linearised
//! ΔF      = ½·(ρ(T) − ρ)·C_dA·v² + m·g·cos θ·(C_rr(T) − C_rr)   (the second term while moving)
//! ```
//!
//! with K_t fitted. The air-density part has no free parameter: at a fixed pressure the
//! density of dry air is p/(R_d·T) (the ideal-gas law; ISO 2533 for the standard atmosphere),
//! so a day at 0 °C has 7.3 % more aerodynamic drag than one at 20 °C, and one at 35 °C 4.9 %
//! less. Tyres roll with more resistance when cold: ISO 28580:2018 corrects a measured rolling
//! resistance to 25 °C with F_r,25 = F_r,T·(1 + K_t·(T − 25)), K_t = 0.008 /K for passenger
//! car (C1) tyres and 0.010 /K for truck and bus tyres; the fit starts from 0.008 and keeps K_t
//! in [0, 0.03] /K. An effect of the season: trips at different temperatures need different
//! road loads, which one constant C_dA or C_rr cannot give.

use super::{Adjust, Effect, Interval, Nominal, Param};
use crate::vehicle::body::GRAVITY_MPS2;

/// The temperature at which the vehicle's ρ and C_rr hold [°C].
pub const REFERENCE_C: f64 = 20.0;
/// 0 °C in kelvin.
const ZERO_C_K: f64 = 273.15;

/// Road load (air density and tyre rolling resistance) that follows the ambient temperature.
pub struct AmbientRoadLoad;

impl AmbientRoadLoad {
    /// ρ(T)/ρ(T_ref) at a fixed pressure [-].
    #[inline]
    pub fn density_ratio(ambient_c: f64) -> f64 {
        (REFERENCE_C + ZERO_C_K) / (ambient_c + ZERO_C_K).max(1.0)
    }
}

impl Effect for AmbientRoadLoad {
    fn name(&self) -> &'static str {
        "ambient_road_load"
    }
    fn physics(&self) -> &'static str {
        "the road load follows the ambient temperature: denser air (ρ ∝ 1/T) and stiffer, \
         lossier tyres in the cold, lighter air and softer tyres in the heat"
    }
    fn signature(&self) -> &'static str {
        "residual force while moving that grows with v² and with a constant part, larger on \
         cold trips than on warm ones (of one sign below 20 °C and the other above)"
    }
    fn condition(&self) -> Option<super::Condition> {
        Some(super::Condition::Ambient)
    }
    fn params(&self) -> Vec<Param> {
        vec![Param::new("crr_temp_coeff_per_k", 0.0, 0.03, 0.008, 0.004)]
    }
    fn apply(&self, p: &[f64], iv: &Interval, n: &Nominal, adj: &mut Adjust) {
        let v = iv.speed_mps;
        let aero = 0.5 * n.air_density_kg_m3 * n.cda_m2 * v * v;
        adj.force_n += aero * (Self::density_ratio(iv.ambient_c) - 1.0);
        if v > 0.0 {
            adj.force_n += iv.mass_kg
                * GRAVITY_MPS2
                * iv.cos_grade()
                * n.crr
                * p[0]
                * (REFERENCE_C - iv.ambient_c);
        }
    }
    fn explain(&self, p: &[f64], sd: &[f64], n: &Nominal) -> String {
        let pct = |t: f64| 100.0 * (Self::density_ratio(t) - 1.0);
        format!(
            "a road load that follows the temperature: air density {:+.1} % at 0 °C and {:+.1} % \
             at 30 °C against 20 °C, and C_rr {:.5} rising by {:.2} ± {:.2} % per K below 20 °C \
             (ISO 28580 gives 0.8 % for car tyres)",
            pct(0.0),
            pct(30.0),
            n.crr,
            100.0 * p[0],
            100.0 * sd[0]
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::effects::ModelKind;

    fn nominal() -> Nominal {
        Nominal {
            kind: ModelKind::SimpleEv,
            mass_kg: 1300.0,
            cda_m2: 0.7,
            crr: 0.008,
            air_density_kg_m3: 1.2,
            aux_power_w: 300.0,
            drive_efficiency: 0.85,
            regen_efficiency: 0.65,
            battery_resistance_ohm: 0.1,
        }
    }

    fn force(ambient_c: f64, speed_mps: f64, k: f64) -> f64 {
        let iv = Interval {
            ambient_c,
            speed_mps,
            ds_m: speed_mps,
            dt_s: 1.0,
            mass_kg: 1300.0,
            ..Interval::default()
        };
        let mut adj = Adjust::default();
        AmbientRoadLoad.apply(&[k], &iv, &nominal(), &mut adj);
        adj.force_n
    }

    #[test]
    fn nothing_changes_at_the_reference_temperature() {
        assert_eq!(force(REFERENCE_C, 25.0, 0.008), 0.0);
        assert_eq!(force(REFERENCE_C, 0.0, 0.03), 0.0);
    }

    #[test]
    fn air_density_follows_the_ideal_gas_law() {
        // with K_t = 0 only the density changes: ρ(0 °C)/ρ(20 °C) = 293.15/273.15
        let v = 30.0;
        let aero = 0.5 * 1.2 * 0.7 * v * v;
        let df = force(0.0, v, 0.0);
        assert!((df / aero - (293.15 / 273.15 - 1.0)).abs() < 1e-12, "{df}");
        // the textbook figure: about 7.3 % more drag at 0 °C, 3.3 % less at 30 °C
        assert!((df / aero - 0.0732).abs() < 1e-3);
        assert!((force(30.0, v, 0.0) / aero + 0.0330).abs() < 1e-3);
    }

    #[test]
    fn cold_tyres_add_k_t_per_kelvin_of_rolling_resistance_while_moving() {
        // at a crawl the aero part is negligible: ΔF ≈ m·g·C_rr·K_t·(20 − T)
        let roll = 1300.0 * GRAVITY_MPS2 * 0.008;
        let df = force(0.0, 0.01, 0.008) - force(0.0, 0.01, 0.0);
        assert!((df / roll - 0.008 * 20.0).abs() < 1e-12, "{df}");
        // standing: no rolling resistance, so no change
        assert_eq!(force(0.0, 0.0, 0.008), 0.0);
    }
}
