//! Energy ledger: every energy flow of a run, integrated with the same quadrature as the
//! state, so that the balance
//!
//! ```text
//! E_chemical = ΔE_kinetic + ΔE_potential + Σ losses
//! E_terminal = E_chemical − E_battery_internal
//! ```
//!
//! closes to the integration error, which the tests bound.

use std::collections::BTreeMap;

/// Index of each ledger entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(usize)]
pub enum Flow {
    /// Battery terminal energy ∫V·I dt (what a joulemeter reads).
    BatteryTerminal = 0,
    /// Battery chemical energy ∫OCV·I dt.
    BatteryChemical,
    Rolling,
    Aero,
    Cornering,
    /// Work against gravity ∫m·g·sin θ·v dt (a store, not a loss).
    GradeWork,
    Drivetrain,
    MotorCopper,
    MotorNoLoad,
    Controller,
    BatteryInternal,
    Brake,
    RegenLoss,
    Aux,
    /// Work against the extra wheel force ΔF of a vehicle file's effects (a cornering drag,
    /// a speed-dependent rolling resistance: [`crate::sim::effects`]), ∫ΔF·v dt.
    Effects,
}

/// Number of ledger entries.
pub const FLOWS: usize = 15;

/// Loss entries with their report names (the keys of `losses_j`).
pub const LOSSES: &[(Flow, &str)] = &[
    (Flow::Rolling, "rolling"),
    (Flow::Aero, "aero"),
    (Flow::Cornering, "cornering"),
    (Flow::Drivetrain, "drivetrain"),
    (Flow::MotorCopper, "motor_copper"),
    (Flow::MotorNoLoad, "motor_no_load"),
    (Flow::Controller, "controller"),
    (Flow::BatteryInternal, "battery_internal"),
    (Flow::Brake, "brake"),
    (Flow::RegenLoss, "regen"),
    (Flow::Aux, "aux"),
    (Flow::Effects, "effects"),
];

/// Cumulative energies [J] (or, used as rates, powers [W]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Ledger(pub [f64; FLOWS]);

impl Ledger {
    #[inline]
    pub fn get(&self, f: Flow) -> f64 {
        self.0[f as usize]
    }
    #[inline]
    pub fn set(&mut self, f: Flow, v: f64) {
        self.0[f as usize] = v;
    }
    #[inline]
    pub fn add(&mut self, f: Flow, v: f64) {
        self.0[f as usize] += v;
    }
    /// self += (a + b)·dt/2 (Heun's rule for the rates a and b).
    #[inline]
    pub fn add_trapezoid(&mut self, a: &Ledger, b: &Ledger, dt: f64) {
        for i in 0..FLOWS {
            self.0[i] += 0.5 * dt * (a.0[i] + b.0[i]);
        }
    }
    /// Sum of all losses [J].
    pub fn total_loss_j(&self) -> f64 {
        LOSSES.iter().map(|(f, _)| self.get(*f)).sum()
    }
    /// Appends `,NAME_loss_j` for every loss: the tail of a CSV header.
    pub fn write_loss_header(out: &mut String) {
        for (_, name) in LOSSES {
            out.push(',');
            out.push_str(name);
            out.push_str("_loss_j");
        }
    }

    /// Appends `,VALUE` for every loss with `decimals` decimals, then ends the CSV row.
    pub fn write_losses_row(&self, out: &mut String, decimals: usize) {
        use std::fmt::Write as _;
        for (f, _) in LOSSES {
            let _ = write!(out, ",{:.*}", decimals, self.get(*f));
        }
        out.push('\n');
    }

    /// Losses keyed by name.
    pub fn losses(&self) -> BTreeMap<String, f64> {
        LOSSES
            .iter()
            .map(|(f, n)| (n.to_string(), self.get(*f)))
            .collect()
    }
}
