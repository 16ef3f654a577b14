//! Backward run of a simple EV whose vehicle file lists effects ([`super::effects`]): every
//! interval goes through the simple EV's one power function, [`SimpleEv::interval_power`],
//! with the changes the effects fold for it (docs/model.md §6, §11), the same function and
//! the same fold as the measurement code:
//!
//! ```text
//! F = F_roll + F_aero + (m·(1 + f_rot) + Δm)·a + ΔF,    F_roll, F_aero at mass m + Δm
//!                                                       (or f0 + f1·v̄, f2·v̄²)
//! P_wheel = F·v̄ + (m + Δm)·g·Δh/Δt
//! P_batt = P_wheel/(η_d·k_d) or max(P_wheel·η_r·k_r, −P_cap),  + P_aux + ΔP_aux
//! I = (OCV − √(OCV² − 4·(R + ΔR)·P_batt)) / (2·(R + ΔR))
//! ```
//!
//! The ledger books ΔF·Δs as [`Flow::Effects`], the extra mass's kinetic energy with the
//! vehicle's, and the extra resistance's loss as battery-internal loss, so that the balance
//! E_chemical = ΔKE + ΔPE + Σ losses closes as in the run without effects. A simple EV
//! regenerates without limit (its pack has none) unless a `regen_limit` effect caps it: the
//! braking beyond the cap is booked as friction-brake loss. A
//! vehicle without effects takes the drivetrain path of `backward.rs`, whose results this
//! path reproduces (a test holds them together).

use crate::sim::backward::{
    drivetrain_efficiency, finish, intervals, EvCounts, Occurrences, Road, SpeedTrace, Totals,
};
use crate::sim::effects::SimEffects;
use crate::sim::ledger::{Flow, Ledger};
use crate::sim::trace::{Trace, TraceRow};
use crate::sim::{SimOptions, Summary};
use crate::vehicle::drivetrain::current_or_fallback;
use crate::vehicle::{Drivetrain, SimpleEv};

/// The backward run of `ev` with the folded `effects` (module docs).
pub(super) fn backward_simple(
    ev: &SimpleEv,
    trace: &SpeedTrace,
    road: Road,
    opts: &SimOptions,
    effects: &SimEffects,
) -> (Summary, Trace) {
    let m = ev.mass_kg;
    let mut l = Ledger::default();
    let mut out = Trace::default();
    let (mut s, mut dpe, mut dke) = (0.0, 0.0, 0.0);
    let mut pack = ev.initial_pack();
    let mut max_ib: f64 = 0.0;
    let (mut undeliverable, mut first_bad) = (0usize, f64::NAN);
    let mut empty = Occurrences::default();
    for (k, mut iv) in intervals(trace, road, m) {
        let adj = effects.adjust(&mut iv);
        let p = ev.interval_power(&iv, &adj);
        let dt = iv.dt_s;
        let mut th = ev.thevenin(&pack);
        th.resistance_ohm += adj.battery_resistance_ohm;
        let p_batt = p.powers.battery_w;
        let (ib, bad) = current_or_fallback(&th, p_batt);
        if bad {
            if undeliverable == 0 {
                first_bad = trace.time_s[k];
            }
            undeliverable += 1;
        }
        l.add(Flow::BatteryTerminal, p_batt * dt);
        l.add(Flow::BatteryChemical, th.ocv_v * ib * dt);
        l.add(Flow::BatteryInternal, (th.ocv_v * ib - p_batt) * dt);
        l.add(Flow::Drivetrain, p.powers.drive_loss_w * dt);
        l.add(Flow::RegenLoss, p.powers.regen_loss_w * dt);
        l.add(Flow::Brake, p.powers.brake_w * dt);
        l.add(Flow::Aux, p.powers.aux_w * dt);
        l.add(Flow::Rolling, p.rolling_n * iv.ds_m);
        l.add(Flow::Aero, p.aero_n * iv.ds_m);
        l.add(Flow::Effects, adj.force_n * iv.ds_m);
        l.add(Flow::GradeWork, p.climb_w * dt);
        dke += p.inertia_n * iv.ds_m;
        dpe += p.climb_w * dt;
        s += iv.ds_m;
        max_ib = max_ib.max(ib);
        pack = ev.step_pack(&pack, ib, dt);
        if pack.soc < 0.0 {
            empty.note(trace.time_s[k + 1], pack.soc);
        }
        if opts.record_trace {
            let f_wheel = p.rolling_n + p.aero_n + p.inertia_n + adj.force_n;
            let grade_n = if iv.ds_m > 0.0 {
                p.climb_w * dt / iv.ds_m
            } else {
                0.0
            };
            out.rows.push(TraceRow {
                time_s: trace.time_s[k + 1],
                distance_m: s,
                speed_mps: trace.speed_mps[k + 1],
                accel_mps2: iv.accel_mps2,
                elevation_m: road.elevation_m(s),
                engaged: p.powers.wheel_w > 0.0,
                controller_efficiency: drivetrain_efficiency(
                    p.powers.wheel_w,
                    p_batt - p.powers.aux_w,
                ),
                battery_current_a: ib,
                battery_voltage_v: th.source_v - th.resistance_ohm * ib,
                battery_power_w: p_batt,
                soc: pack.soc,
                drive_force_n: if iv.speed_mps > 0.0 {
                    f_wheel + grade_n
                } else {
                    0.0
                },
                rolling_force_n: p.rolling_n,
                aero_force_n: p.aero_n,
                grade_force_n: grade_n,
                energy: l,
                ..TraceRow::default()
            });
        }
    }
    let limit = opts.current_limit_a.unwrap_or(f64::INFINITY);
    let violations = EvCounts {
        undeliverable,
        over: 0,
        first_bad_t: first_bad,
        empty,
        final_soc: pack.soc,
        max_ib,
        limit,
    }
    .violations();
    let totals = Totals {
        distance_m: s,
        time_s: trace.duration_s(),
        max_ib,
        current_limit: limit,
        min_cell_v: None,
        final_soc: pack.soc,
        dke,
        dpe,
    };
    (
        finish(&ev.name, road, &trace.name, l, totals, violations),
        out,
    )
}
