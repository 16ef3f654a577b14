//! A limit on regenerative braking power: the drive returns at most P_max to the battery
//! (the generating limit of the motor and inverter, or the pack's charge acceptance); the
//! braking power beyond it goes to the friction brakes:
//!
//! P_regen = max(P_wheel·η_r, −P_max)   (P_wheel ≤ 0) [W],
//!
//! the wheel power the brakes take being (P_regen − P_wheel·η_r)/η_r. Applied in the simple
//! EV's power function ([`crate::vehicle::SimpleEv::interval_power`], through
//! `Adjust::regen_cap_w`); with several limits the lowest holds. Sources: the motor's and the
//! battery's power limits on regeneration (Y. Gao, L. Chen, M. Ehsani, "Investigation of the
//! Effectiveness of Regenerative Braking for EV and HEV", SAE Technical Paper 1999-01-2910);
//! FASTSim limits the regenerated power by the motor's and the pack's power ratings in the
//! same way (NREL FASTSim documentation, "regenerative braking").

use super::{Adjust, Effect, Interval, Nominal, Param};

/// Regenerated power capped at P_max.
pub struct RegenLimit;

/// Bounds of P_max [W].
const MIN_W: f64 = 1_000.0;
const MAX_W: f64 = 1_000_000.0;

impl Effect for RegenLimit {
    fn name(&self) -> &'static str {
        "regen_limit"
    }
    fn physics(&self) -> &'static str {
        "regenerative braking is capped at a power (the motor's generating limit or the pack's charge acceptance); the friction brakes take the rest"
    }
    fn signature(&self) -> &'static str {
        "residual only in hard braking at speed, where the braking power exceeds the cap: the model recovers energy the vehicle does not"
    }
    fn params(&self) -> Vec<Param> {
        vec![Param::new("max_w", MIN_W, MAX_W, 20_000.0, 10_000.0)]
    }
    /// The fit starts from a cap of 5 W per kg of the vehicle (15 kW for a 3 t minibus), where
    /// part of the braking is capped: a cap above every braking power has no gradient.
    fn params_for(&self, nominal: &Nominal) -> Vec<Param> {
        let initial = (5.0 * nominal.mass_kg).clamp(MIN_W, MAX_W);
        vec![Param::new("max_w", MIN_W, MAX_W, initial, 10_000.0)]
    }
    fn apply(&self, p: &[f64], _iv: &Interval, _n: &Nominal, adj: &mut Adjust) {
        adj.regen_cap_w = adj.regen_cap_w.min(p[0]);
    }
    fn explain(&self, p: &[f64], sd: &[f64], _n: &Nominal) -> String {
        format!(
            "the residual appears in hard braking only: regeneration is capped at about {:.1} ± {:.1} kW, the friction brakes taking the rest",
            p[0] / 1000.0,
            sd[0] / 1000.0
        )
    }
}
