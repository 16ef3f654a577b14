//! Convex speed planner on Clarabel: a speed profile and a certified lower bound on the run
//! energy, and the pulse-and-glide plan that follows it.
//!
//! # The convex problem
//!
//! Nodes every Δs in distance, with b_k = v_k² (so that the dynamics are linear in b), a
//! traction force F_k [N] per stage and auxiliary variables for the cones:
//!
//! ```text
//! minimise   Σ_k E_k(F_k, q_k)  (+ P_aux·T for a simple EV)
//! subject to m·(b_k+1 − b_k)/(2Δs) ≤ F_k − R_k              dynamics (F above need = brake)
//!            R_k = m·g·(C_rr·cos θ + sin θ)_k + ½·ρ·C_dA·(b_k + b_k+1)/2
//!                  + (m·κ)²/C_α·(w_k + w_k+1)/2,   b_k² ≤ w_k        cornering, rotated cone
//!            c_k² ≤ b_k,   d_k·(c_k + c_k+1) ≥ 1,   Σ 2·Δs·d_k ≤ T_limit    time
//!            b_0 = v_start²,   0 ≤ F_k ≤ F_max(c_k)                 motor and controller limits
//! ```
//!
//! The time constraint is that of Lipp and Boyd, *Minimum-time speed optimisation over a
//! fixed path*, International Journal of Control 87 (2014) 1297–1311: c_k ≤ √b_k = v_k and
//! d_k ≥ 1/(c_k + c_k+1) make Σ 2Δs·d_k at least the trapezoidal run time 2Δs/(v_k + v_k+1).
//!
//! **SEM car energy** of a stage, battery terminal side ([`model::SemBound`]):
//!
//! ```text
//! E_k = [F_k·Δs/η_g  +  κ_cu·2Δs·q_k  +  e_nl·Δs·F_k/F_cap] / η_c,max,    q_k·(c_k + c_k+1) ≥ F_k²
//! ```
//!
//! mechanical work through the gears; copper loss R·I² with I = T/k (the no-load current
//! dropped), κ_cu = n·R·(r/(n·G·η_g·k))², over the stage time 2Δs/(v_k + v_k+1); the no-load
//! friction loss e_nl = n·k·I_0·G/r per metre, paid only while driving, replaced by its
//! convex envelope on [0, F_cap] (the line through (0, 0) and (F_cap, e_nl)); and the
//! controller map replaced by its best efficiency η_c,max.
//!
//! **Why it is a lower bound.** Every term under-estimates the twin's loss at the same
//! (F, v): I²R ≥ (T/k)²R, the envelope is below the on/off no-load loss, η ≤ η_c,max,
//! spin-ups after coasts cost ≥ 0, and the battery-current limit is dropped (a relaxation).
//! For any trajectory the twin can drive in time, setting c = v, d = 1/(c_k + c_k+1),
//! q = F²/(c_k + c_k+1), w = b² gives a feasible point of the convex problem whose objective
//! is at most the twin's energy; the convex minimum is therefore at most the energy of every
//! feasible plan, the DP optimum included. What it does not certify: both are discretised
//! (trapezoids of Δs), and the bound uses the engaged inertia for coasting stages too (the
//! freewheeling rotors, 0.3 kg equivalent on 162 kg). docs/optimizers.md measures both.
//!
//! **Simple EV**: E_k ≥ F_k·Δs/η_drive and E_k ≥ F_k·Δs·η_regen (the convex piecewise-linear
//! battery energy of docs/model.md §6), and the auxiliary power over the run time. The
//! optimum of such a convex problem has no pulse-and-glide: on a flat road it is the steady
//! speed.
//!
//! # The pulse-and-glide plan
//!
//! [`pulse`] turns the speed profile into a throttle plan the twin drives: a band of ±δ
//! around the planned speed, a pulse at level h below the band and a coast above it, with
//! (h, δ) chosen by a small search and the planned speed scaled until the re-simulated run
//! meets the time limit.

pub mod conic;
pub mod model;
pub mod pulse;

use std::time::Instant;

use crate::error::{check_range, Result};
use crate::optimize::dp::Plant;
use crate::track::Track;

pub use model::SpeedPlan;

/// Settings of the convex planner.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerSettings {
    /// Node spacing Δs [m] (default 2 m).
    pub ds_m: f64,
    /// Time limit [s] (default the track's).
    pub time_limit_s: Option<f64>,
    /// Initial speed [m/s] when the track has no standing start (default 0).
    pub initial_speed_mps: f64,
    /// A stop once per lap (default none): the bound and the plan stop there.
    pub lap_stop: Option<crate::sim::LapStop>,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        PlannerSettings {
            ds_m: 2.0,
            time_limit_s: None,
            initial_speed_mps: 0.0,
            lap_stop: None,
        }
    }
}

impl PlannerSettings {
    /// Checks the settings; the errors name the key.
    pub fn validate(&self) -> Result<()> {
        check_range("planner settings", "ds_m", self.ds_m, 0.05, 100.0)?;
        if let Some(t) = self.time_limit_s {
            check_range("planner settings", "time_limit_s", t, 1e-3, 1e7)?;
        }
        check_range(
            "planner settings",
            "initial_speed_mps",
            self.initial_speed_mps,
            0.0,
            100.0,
        )
    }
}

/// The convex speed plan and bound of a run of `plant` on `track`.
pub fn plan_speed(plant: Plant, track: &Track, settings: &PlannerSettings) -> Result<SpeedPlan> {
    settings.validate()?;
    let clock = Instant::now();
    let v0 = if track.meta.standing_start {
        0.0
    } else {
        settings.initial_speed_mps
    };
    let time_limit = settings.time_limit_s.or_else(|| track.time_limit_s());
    let mut plan = model::solve(
        plant,
        track,
        settings.ds_m,
        v0,
        time_limit,
        settings.lap_stop,
    )?;
    plan.wall_s = clock.elapsed().as_secs_f64();
    Ok(plan)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::body::GRAVITY_MPS2;
    use crate::vehicle::SimpleEv;

    fn flat_ev() -> SimpleEv {
        SimpleEv {
            name: "flat-ev".into(),
            kind: None,
            description: String::new(),
            mass_kg: 1500.0,
            rotating_mass_factor: 0.03,
            cda_m2: 0.6,
            crr: 0.01,
            drive_efficiency: 0.85,
            regen_efficiency: 0.6,
            aux_power_w: 0.0,
            battery_ocv_v: 360.0,
            battery_resistance_ohm: 0.1,
            battery_capacity_ah: 100.0,
            air_density_kg_m3: 1.2,
            initial_soc: 0.9,
            effects: Vec::new(),
        }
    }

    /// A simple EV's loss is convex (constant efficiency, v² drag on a flat road): pulse and
    /// glide cannot beat steady driving, and the planner's plan is steady. With the end
    /// speed free, the optimum is the classic one: reach the cruise speed at once, cruise
    /// with the traction equal to the road load, and coast the last part, spending the
    /// kinetic energy at the end; its energy is below the steady run's
    /// (m·g·C_rr + ½·ρ·C_dA·v²)·L/η at L/T and above that less the initial kinetic energy.
    #[test]
    fn a_convex_loss_vehicle_gets_a_steady_plan() {
        let ev = flat_ev();
        let mut track = Track::flat("flat", 1000.0);
        track.meta.standing_start = false;
        let settings = PlannerSettings {
            ds_m: 2.0,
            time_limit_s: Some(100.0),
            initial_speed_mps: 10.0,
            lap_stop: None,
        };
        let plan = plan_speed(Plant::Simple(&ev), &track, &settings).unwrap();
        // the interior-point solution meets the time cone to Clarabel's tolerance; the last
        // stage ends near rest, where that tolerance is a few ms of trapezoidal time
        assert!(plan.time_s <= 100.0 * (1.0 + 1e-4), "{} s", plan.time_s);
        // cruise over 100–500 m: one speed, traction = road load
        let cruise: Vec<(f64, f64, f64)> = (0..plan.force_n.len())
            .filter(|&k| plan.distance_m[k] >= 100.0 && plan.distance_m[k + 1] <= 500.0)
            .map(|k| (plan.speed_mps[k], plan.speed_mps[k + 1], plan.force_n[k]))
            .collect();
        let v_c = cruise[0].0;
        for &(v0, v1, f) in &cruise {
            assert!((v0 / v_c - 1.0).abs() < 1e-3 && (v1 / v_c - 1.0).abs() < 1e-3);
            // the stage's dynamics row, tight in a cruise: inertia + rolling + aero on b̄
            let m_eff = ev.mass_kg * (1.0 + ev.rotating_mass_factor);
            let need = m_eff * (v1 * v1 - v0 * v0) / (2.0 * 2.0)
                + ev.mass_kg * GRAVITY_MPS2 * ev.crr
                + 0.5 * 1.2 * ev.cda_m2 * 0.5 * (v0 * v0 + v1 * v1);
            assert!(
                (f / need - 1.0).abs() < 1e-4,
                "{f} N against the road load {need} N"
            );
        }
        // after the cruise, no traction again: no pulse
        let coast_k = plan.force_n.iter().position(|f| *f < 1.0).unwrap();
        assert!(plan.force_n[coast_k..].iter().all(|f| *f < 1.0));
        assert!(plan.speed_mps[coast_k..]
            .windows(2)
            .all(|w| w[1] <= w[0] + 1e-9));
        let steady = model::simple_ev_steady_energy_j(&ev, 1000.0, 10.0);
        let kinetic_j = 0.5 * ev.mass_kg * (1.0 + ev.rotating_mass_factor) * 100.0;
        assert!(
            plan.bound_j <= steady * (1.0 + 1e-6),
            "{} > {steady}",
            plan.bound_j
        );
        assert!(
            plan.bound_j >= steady - kinetic_j / ev.drive_efficiency,
            "{} far below {steady}",
            plan.bound_j
        );
    }
}
