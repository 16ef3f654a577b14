//! Permanent-magnet synchronous traction motor with its inverter, as a loss model over torque
//! and speed (docs/model.md §12.2).
//!
//! With T the shaft torque [N·m] (> 0 motoring, < 0 generating), ω the shaft speed [rad/s]
//! and n = 30·ω/π the speed in rpm, the losses are separated into the usual components
//! (Larminie & Lowry, *Electric Vehicle Technology Explained*, Wiley 2003, §7.3: losses =
//! k_c·T² + k_i·ω + k_w·ω³ + C; Roshandel et al., "Losses in efficiency maps of electric
//! vehicles: an overview", Energies 14 (2021) 7805, for the iron-loss speed exponent):
//!
//! ```text
//! copper (stator I²R, I ∝ T below base speed)   P_cu  = k_cu·T²
//! iron (hysteresis + eddy, Steinmetz/Bertotti)  P_fe  = P_fe,1000·(n/1000)^a      1 ≤ a ≤ 2
//! friction (bearings)                           P_fr  = P_fr,1000·(n/1000)
//! windage                                       P_w   = P_w,1000·(n/1000)³
//! inverter conduction (∝ I²)                    P_con = k_con·T²
//! inverter switching (∝ |I| at fixed V_dc)      P_sw  = k_sw·|T|
//! DC power                                      P_dc  = T·ω + P_cu + P_fe + P_fr + P_w + P_con + P_sw
//! ```
//!
//! The inverter holds the commanded torque whenever the shaft turns, so the no-load losses
//! (iron, friction, windage) are drawn from the DC bus even at T = 0 (the usual loss-map
//! convention). The torque envelope is |T| ≤ min(T_peak, P_peak/ω), for ω ≤ ω_max, in both
//! directions. The continuous rating (T_rated, P_rated) is checked as an RMS-torque limit over
//! a run, not per step. Field weakening is not modelled beyond the envelope (no extra d-axis
//! current above base speed).

use serde::{Deserialize, Serialize};

use crate::error::{check_positive, check_range, Error, Result};

/// rpm per rad/s.
const RPM_PER_RAD_S: f64 = 30.0 / std::f64::consts::PI;

/// PMSM and inverter parameters (the `[motor]` table of a `pmsm_ev` vehicle file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PmsmParams {
    /// Continuous (rated) power [W].
    pub rated_power_w: f64,
    /// Peak power [W].
    pub peak_power_w: f64,
    /// Continuous (rated) torque [N·m].
    pub rated_torque_nm: f64,
    /// Peak torque [N·m].
    pub peak_torque_nm: f64,
    /// Maximum shaft speed [rpm].
    pub max_speed_rpm: f64,
    /// Rotor inertia [kg·m²].
    pub rotor_inertia_kg_m2: f64,
    /// Copper-loss coefficient k_cu [W/(N·m)²].
    pub copper_loss_w_per_nm2: f64,
    /// Iron loss at 1000 rpm, P_fe,1000 [W].
    pub iron_loss_w_at_1000rpm: f64,
    /// Speed exponent a of the iron loss [-] (1 = hysteresis only, 2 = eddy only).
    pub iron_loss_speed_exponent: f64,
    /// Bearing-friction loss at 1000 rpm [W] (∝ speed).
    pub friction_loss_w_at_1000rpm: f64,
    /// Windage loss at 1000 rpm [W] (∝ speed³).
    pub windage_loss_w_at_1000rpm: f64,
    /// Inverter conduction-loss coefficient k_con [W/(N·m)²].
    pub inverter_conduction_w_per_nm2: f64,
    /// Inverter switching-loss coefficient k_sw [W/(N·m)].
    pub inverter_switching_w_per_nm: f64,
}

/// Loss components at one operating point [W].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PmsmLosses {
    /// Stator copper loss.
    pub copper_w: f64,
    /// Iron, friction and windage (the no-load losses).
    pub no_load_w: f64,
    /// Inverter conduction and switching.
    pub inverter_w: f64,
}

impl PmsmLosses {
    /// Sum of all losses [W].
    #[inline]
    pub fn total_w(&self) -> f64 {
        self.copper_w + self.no_load_w + self.inverter_w
    }
}

/// Validated PMSM.
#[derive(Debug, Clone, PartialEq)]
pub struct Pmsm {
    pub params: PmsmParams,
    /// k_cu + k_con [W/(N·m)²].
    quadratic_w_per_nm2: f64,
    max_speed_rad_s: f64,
}

impl Pmsm {
    /// Validates the parameters; errors name the key.
    pub fn new(p: &PmsmParams, context: &str) -> Result<Self> {
        let c = format!("{context} [motor]");
        check_positive(&c, "rated_power_w", p.rated_power_w)?;
        check_positive(&c, "peak_power_w", p.peak_power_w)?;
        check_positive(&c, "rated_torque_nm", p.rated_torque_nm)?;
        check_positive(&c, "peak_torque_nm", p.peak_torque_nm)?;
        if p.peak_power_w < p.rated_power_w {
            return Err(Error::param(
                &c,
                "peak_power_w",
                p.peak_power_w,
                format!("expected at least rated_power_w = {}", p.rated_power_w),
            ));
        }
        if p.peak_torque_nm < p.rated_torque_nm {
            return Err(Error::param(
                &c,
                "peak_torque_nm",
                p.peak_torque_nm,
                format!("expected at least rated_torque_nm = {}", p.rated_torque_nm),
            ));
        }
        check_range(&c, "max_speed_rpm", p.max_speed_rpm, 1.0, 50_000.0)?;
        check_range(&c, "rotor_inertia_kg_m2", p.rotor_inertia_kg_m2, 0.0, 100.0)?;
        check_range(
            &c,
            "copper_loss_w_per_nm2",
            p.copper_loss_w_per_nm2,
            0.0,
            1.0,
        )?;
        check_range(
            &c,
            "iron_loss_w_at_1000rpm",
            p.iron_loss_w_at_1000rpm,
            0.0,
            1e6,
        )?;
        check_range(
            &c,
            "iron_loss_speed_exponent",
            p.iron_loss_speed_exponent,
            1.0,
            2.0,
        )?;
        check_range(
            &c,
            "friction_loss_w_at_1000rpm",
            p.friction_loss_w_at_1000rpm,
            0.0,
            1e6,
        )?;
        check_range(
            &c,
            "windage_loss_w_at_1000rpm",
            p.windage_loss_w_at_1000rpm,
            0.0,
            1e6,
        )?;
        check_range(
            &c,
            "inverter_conduction_w_per_nm2",
            p.inverter_conduction_w_per_nm2,
            0.0,
            1.0,
        )?;
        check_range(
            &c,
            "inverter_switching_w_per_nm",
            p.inverter_switching_w_per_nm,
            0.0,
            1e3,
        )?;
        Ok(Pmsm {
            params: p.clone(),
            quadratic_w_per_nm2: p.copper_loss_w_per_nm2 + p.inverter_conduction_w_per_nm2,
            max_speed_rad_s: p.max_speed_rpm / RPM_PER_RAD_S,
        })
    }

    /// Maximum shaft speed [rad/s].
    #[inline]
    pub fn max_speed_rad_s(&self) -> f64 {
        self.max_speed_rad_s
    }

    /// Peak torque envelope min(T_peak, P_peak/ω) [N·m]; zero above the maximum speed.
    #[inline]
    pub fn max_torque_nm(&self, speed_rad_s: f64) -> f64 {
        let w = speed_rad_s.abs();
        if w > self.max_speed_rad_s * (1.0 + 1e-9) {
            return 0.0;
        }
        if w * self.params.peak_torque_nm > self.params.peak_power_w {
            self.params.peak_power_w / w
        } else {
            self.params.peak_torque_nm
        }
    }

    /// No-load losses P_fe + P_fr + P_w at shaft speed ω [W].
    #[inline]
    pub fn no_load_loss_w(&self, speed_rad_s: f64) -> f64 {
        let x = speed_rad_s.abs() * RPM_PER_RAD_S / 1000.0;
        if x == 0.0 {
            return 0.0;
        }
        let p = &self.params;
        let a = p.iron_loss_speed_exponent;
        // x^a, with the usual exponents exact and without a pow
        let iron = if a == 1.5 {
            x * x.sqrt()
        } else if a == 1.0 {
            x
        } else if a == 2.0 {
            x * x
        } else {
            x.powf(a)
        };
        p.iron_loss_w_at_1000rpm * iron
            + p.friction_loss_w_at_1000rpm * x
            + p.windage_loss_w_at_1000rpm * x * x * x
    }

    /// Loss components at torque T and speed ω.
    #[inline]
    pub fn losses(&self, torque_nm: f64, speed_rad_s: f64) -> PmsmLosses {
        let p = &self.params;
        let t2 = torque_nm * torque_nm;
        PmsmLosses {
            copper_w: p.copper_loss_w_per_nm2 * t2,
            no_load_w: self.no_load_loss_w(speed_rad_s),
            inverter_w: p.inverter_conduction_w_per_nm2 * t2
                + p.inverter_switching_w_per_nm * torque_nm.abs(),
        }
    }

    /// DC-bus power P_dc = T·ω + losses [W] and the losses.
    #[inline]
    pub fn dc_power_w(&self, torque_nm: f64, speed_rad_s: f64) -> (f64, PmsmLosses) {
        let l = self.losses(torque_nm, speed_rad_s);
        (torque_nm * speed_rad_s.abs() + l.total_w(), l)
    }

    /// Largest motoring torque whose DC power does not exceed `dc_power_w` at speed ω: the root
    /// T ≥ 0 of K·T² + (ω + k_sw)·T + P_nl(ω) − P = 0, with K = k_cu + k_con. Zero when the
    /// power does not cover the no-load losses.
    pub fn motoring_torque_for_dc_power_nm(&self, dc_power_w: f64, speed_rad_s: f64) -> f64 {
        let w = speed_rad_s.abs();
        let k = self.quadratic_w_per_nm2;
        let b = w + self.params.inverter_switching_w_per_nm;
        let c = self.no_load_loss_w(w) - dc_power_w;
        if c >= 0.0 {
            return 0.0;
        }
        if k <= 0.0 {
            return -c / b;
        }
        // stable form of (−b + √(b² − 4kc))/(2k) for c < 0
        2.0 * (-c) / (b + (b * b - 4.0 * k * c).sqrt())
    }

    /// Generating torque magnitude τ* ≥ 0 that returns the most power to the DC bus at speed
    /// ω: P_dc(−τ) = K·τ² − (ω − k_sw)·τ + P_nl is least at τ* = (ω − k_sw)/(2K). Beyond τ*
    /// more braking torque returns less power, so the brake blending stops there.
    #[inline]
    pub fn best_regen_torque_nm(&self, speed_rad_s: f64) -> f64 {
        let k = self.quadratic_w_per_nm2;
        let b = speed_rad_s.abs() - self.params.inverter_switching_w_per_nm;
        if b <= 0.0 {
            return 0.0;
        }
        if k <= 0.0 {
            return f64::INFINITY;
        }
        b / (2.0 * k)
    }

    /// Largest generating torque magnitude τ ≤ τ* whose DC power is not below `dc_power_w`
    /// (a charging-power floor, negative): the smaller root of K·τ² − (ω − k_sw)·τ + P_nl − P
    /// = 0, or τ* when the floor is never reached.
    pub fn regen_torque_for_dc_power_nm(&self, dc_power_w: f64, speed_rad_s: f64) -> f64 {
        let best = self.best_regen_torque_nm(speed_rad_s);
        if best <= 0.0 {
            return 0.0;
        }
        let k = self.quadratic_w_per_nm2;
        let b = speed_rad_s.abs() - self.params.inverter_switching_w_per_nm;
        let c = self.no_load_loss_w(speed_rad_s) - dc_power_w;
        if c <= 0.0 {
            return 0.0; // even τ = 0 is below the floor
        }
        if k <= 0.0 {
            return c / b;
        }
        let disc = b * b - 4.0 * k * c;
        if disc <= 0.0 {
            return best;
        }
        // smaller root (b − √disc)/(2k) in the stable form 2c/(b + √disc)
        (2.0 * c / (b + disc.sqrt())).min(best)
    }

    /// Efficiency at (T, ω): P_mech/P_dc motoring, P_dc/P_mech generating; NaN where it is not
    /// defined (no shaft power, or losses above the generated power).
    pub fn efficiency(&self, torque_nm: f64, speed_rad_s: f64) -> f64 {
        let mech = torque_nm * speed_rad_s.abs();
        let (dc, _) = self.dc_power_w(torque_nm, speed_rad_s);
        if mech > 0.0 && dc > 0.0 {
            mech / dc
        } else if mech < 0.0 && dc < 0.0 {
            dc / mech
        } else {
            f64::NAN
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bus_motor() -> Pmsm {
        let v = crate::vehicle::presets::vehicle("ebus-12m").unwrap();
        match v {
            crate::vehicle::Vehicle::PmsmEv(e) => e.motor.clone(),
            _ => unreachable!(),
        }
    }

    fn rad_s(rpm: f64) -> f64 {
        rpm / RPM_PER_RAD_S
    }

    /// The loss model at a hand-computed point: 1000 N·m at 1000 rpm.
    #[test]
    fn losses_match_the_hand_computed_point() {
        let m = bus_motor();
        let p = &m.params;
        let l = m.losses(1000.0, rad_s(1000.0));
        let cu = p.copper_loss_w_per_nm2 * 1e6;
        let nl =
            p.iron_loss_w_at_1000rpm + p.friction_loss_w_at_1000rpm + p.windage_loss_w_at_1000rpm;
        let inv = p.inverter_conduction_w_per_nm2 * 1e6 + p.inverter_switching_w_per_nm * 1000.0;
        assert!((l.copper_w - cu).abs() < 1e-9);
        assert!((l.no_load_w - nl).abs() < 1e-9);
        assert!((l.inverter_w - inv).abs() < 1e-9);
        // the copper loss is even in T, the switching loss in |T|
        assert_eq!(m.losses(-1000.0, rad_s(1000.0)), l);
    }

    #[test]
    fn envelope_is_peak_torque_then_peak_power() {
        let m = bus_motor();
        assert_eq!(m.max_torque_nm(0.0), 3500.0);
        assert_eq!(m.max_torque_nm(50.0), 3500.0);
        assert!((m.max_torque_nm(200.0) - 350_000.0 / 200.0).abs() < 1e-9);
        assert_eq!(m.max_torque_nm(m.max_speed_rad_s() * 1.01), 0.0);
    }

    /// The inverse functions return the torque whose DC power is the one asked for.
    #[test]
    fn torque_for_power_inverts_dc_power() {
        let m = bus_motor();
        for &(t, rpm) in &[
            (10.0, 300.0),
            (800.0, 1200.0),
            (3000.0, 700.0),
            (400.0, 2400.0),
        ] {
            let w = rad_s(rpm);
            let (p, _) = m.dc_power_w(t, w);
            let back = m.motoring_torque_for_dc_power_nm(p, w);
            assert!((back - t).abs() < 1e-9 * t.max(1.0), "{t} at {rpm}: {back}");
        }
        let w = rad_s(1500.0);
        let best = m.best_regen_torque_nm(w);
        for tau in [50.0, 500.0, 0.9 * best] {
            let (p, _) = m.dc_power_w(-tau, w);
            let back = m.regen_torque_for_dc_power_nm(p, w);
            assert!((back - tau).abs() < 1e-6 * tau, "{tau}: {back}");
        }
    }

    /// Regenerating at τ* returns the most power; at very low speed regeneration is useless.
    #[test]
    fn best_regen_torque_maximises_returned_power() {
        let m = bus_motor();
        let w = rad_s(1000.0);
        let best = m.best_regen_torque_nm(w);
        let p = |tau: f64| m.dc_power_w(-tau, w).0;
        assert!(p(best) < p(0.99 * best) && p(best) < p(1.01 * best));
        assert!(p(best) < 0.0);
        assert_eq!(m.best_regen_torque_nm(0.1), 0.0);
    }

    /// Efficiency at the rated point (3200 N·m, 195 kW) and the map's peak, the values the
    /// coefficients were chosen for (docs/model.md §12.2).
    #[test]
    fn rated_point_and_peak_efficiency() {
        let m = bus_motor();
        let w = 195_000.0 / 3200.0;
        let eta = m.efficiency(3200.0, w);
        assert!((0.92..0.94).contains(&eta), "{eta}");
        let mut best: f64 = 0.0;
        for i in 1..60 {
            for j in 1..60 {
                let w = m.max_speed_rad_s() * i as f64 / 60.0;
                let t = m.max_torque_nm(w) * j as f64 / 60.0;
                best = best.max(m.efficiency(t, w));
            }
        }
        assert!((0.955..0.975).contains(&best), "{best}");
    }
}
