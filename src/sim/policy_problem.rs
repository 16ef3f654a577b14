//! The bus policy problem: five policy variables → one driven trip → the objectives and
//! constraints an optimiser (NSGA-II) trades against each other (docs/model.md §15).
//!
//! Decision variables x (with bounds, [`BusPolicyProblem::variables`]):
//!
//! | index | name | unit | default bounds |
//! |---|---|---|---|
//! | 0 | `battery_current_limit_a` | A | 100 … the pack's discharge limit |
//! | 1 | `current_slew_a_per_s` | A/s | 20 … 2000 |
//! | 2 | `max_accel_mps2` | m/s² | 0.3 … 2.0 |
//! | 3 | `max_decel_mps2` | m/s² | 0.3 … 2.5 |
//! | 4 | `coast_distance_m` | m | 0 … 300 |
//!
//! Outcome of one trip ([`PolicyOutcome`]): the capacity loss of the trip `q_loss_pct` (the
//! study's form, Suri & Onori 2016, on a fresh cell: a monotone function of the trip's stress
//! integral, so any other convention ranks policies the same), the SoC used, the battery
//! energy and kWh/km, the lateness (the latest arrival at a stop, the end included), the RMS
//! speed error, J3 = the RMS gap between tractive power and battery power, the service life at
//! the stated daily duty, and feasibility with the violations (the trip must reach the last
//! stop, stay within the pack's current and voltage limits, and, when set, be at most
//! `max_lateness_s` late).
//!
//! Evaluation is deterministic and pure: `evaluate(&self, x)` may run on many threads at once.
//!
//! ```
//! use ecotwin::sim::policy_problem::BusPolicyProblem;
//!
//! let problem = BusPolicyProblem::default_bus()?;
//! let upper: Vec<f64> = problem.variables().iter().map(|v| v.upper).collect();
//! let out = problem.evaluate(&upper)?;
//! assert!(out.feasible, "{:?}", out.violations);
//! assert!(out.kwh_per_km > 1.0 && out.kwh_per_km < 2.0);
//! # Ok::<(), ecotwin::Error>(())
//! ```

use serde::Serialize;

use crate::degradation::CycleAgeing;
use crate::degradation::{DailyDuty, SuriOnori2016};
use crate::driver::reference::{builtin_cycle, DEFAULT_CYCLE};
use crate::driver::{Policy, Reference};
use crate::error::{Error, Result};
use crate::vehicle::{presets, Drivetrain, PmsmEv, Vehicle};

use super::driven::{run_driven, DrivenOptions, DrivenRun};

/// One decision variable with its bounds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolicyVariable {
    pub name: &'static str,
    pub unit: &'static str,
    pub lower: f64,
    pub upper: f64,
}

/// Settings of the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemSettings {
    /// Step of the driven run [s].
    pub step_s: f64,
    /// Daily duty of the service-life projection.
    pub duty: DailyDuty,
    /// Largest acceptable lateness [s]; `None`: lateness is an objective only.
    pub max_lateness_s: Option<f64>,
}

impl Default for ProblemSettings {
    fn default() -> Self {
        ProblemSettings {
            step_s: super::driven::DEFAULT_DRIVEN_STEP_S,
            duty: DailyDuty::default(),
            max_lateness_s: None,
        }
    }
}

/// The outcome of one policy on one trip.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolicyOutcome {
    /// Capacity loss of the trip, Suri & Onori 2016 form on a fresh cell [% of nominal] (J1).
    pub q_loss_pct: f64,
    /// The same with Wang et al. 2011 [%].
    pub q_loss_wang_pct: f64,
    /// SoC used, SoC_start − SoC_end [-] (J2).
    pub delta_soc: f64,
    /// Battery terminal energy [J].
    pub energy_j: f64,
    /// Battery terminal energy per km [kWh/km].
    pub kwh_per_km: f64,
    /// Latest arrival at a stop, the last one included [s] (≥ 0).
    pub lateness_s: f64,
    /// RMS speed error against the timetable [m/s].
    pub tracking_rms_mps: f64,
    /// RMS gap between tractive power and battery power [W] (J3).
    pub power_gap_rms_w: f64,
    /// Years to end of life at the daily duty (Suri & Onori cycle model + calendar); NaN
    /// when the duty does not fit the trip.
    pub service_life_years: f64,
    pub feasible: bool,
    pub violations: Vec<String>,
    /// Sum of the constraint violations, each scaled to be about 1 at a clear miss (0 when
    /// feasible), for constraint-domination.
    pub constraint_violation: f64,
}

/// The bus policy problem (module docs).
#[derive(Debug, Clone)]
pub struct BusPolicyProblem {
    bus: PmsmEv,
    reference: Reference,
    settings: ProblemSettings,
    variables: Vec<PolicyVariable>,
}

impl BusPolicyProblem {
    /// A problem for `vehicle` (a PMSM EV) on `reference`.
    pub fn new(vehicle: &Vehicle, reference: Reference, settings: ProblemSettings) -> Result<Self> {
        let Vehicle::PmsmEv(bus) = vehicle else {
            return Err(Error::Simulation(format!(
                "the bus policy problem needs a PMSM EV (kind = \"pmsm_ev\"); `{}` is not one",
                vehicle.name()
            )));
        };
        let pack_max = bus.pack_limits().max_a;
        let variables = vec![
            PolicyVariable {
                name: "battery_current_limit_a",
                unit: "A",
                lower: 100.0f64.min(pack_max),
                upper: pack_max,
            },
            PolicyVariable {
                name: "current_slew_a_per_s",
                unit: "A/s",
                lower: 20.0,
                upper: 2000.0,
            },
            PolicyVariable {
                name: "max_accel_mps2",
                unit: "m/s²",
                lower: 0.3,
                upper: 2.0,
            },
            PolicyVariable {
                name: "max_decel_mps2",
                unit: "m/s²",
                lower: 0.3,
                upper: 2.5,
            },
            PolicyVariable {
                name: "coast_distance_m",
                unit: "m",
                lower: 0.0,
                upper: 300.0,
            },
        ];
        Ok(BusPolicyProblem {
            bus: (**bus).clone(),
            reference,
            settings,
            variables,
        })
    }

    /// The default problem: `ebus-12m` on the WLTC class 3 low phase.
    pub fn default_bus() -> Result<Self> {
        let reference = Reference::from_cycle(&builtin_cycle(DEFAULT_CYCLE)?)?;
        Self::new(
            &presets::vehicle("ebus-12m")?,
            reference,
            ProblemSettings::default(),
        )
    }

    /// The decision variables and their bounds, in the order of `x`.
    pub fn variables(&self) -> &[PolicyVariable] {
        &self.variables
    }

    /// Names of the outcome's objectives, in the order of [`PolicyOutcome::objectives`].
    pub fn objective_names() -> [&'static str; 4] {
        ["q_loss_pct", "delta_soc", "lateness_s", "power_gap_rms_w"]
    }

    /// The policy of decision vector `x` (checked against the bounds).
    pub fn policy(&self, x: &[f64]) -> Result<Policy> {
        if x.len() != self.variables.len() {
            return Err(Error::Optimizer(format!(
                "bus policy problem: {} variables given, expected {}",
                x.len(),
                self.variables.len()
            )));
        }
        for (v, &xi) in self.variables.iter().zip(x) {
            if !xi.is_finite() || xi < v.lower - 1e-9 || xi > v.upper + 1e-9 {
                return Err(Error::param(
                    "bus policy problem",
                    v.name,
                    xi,
                    format!("expected a value in [{}, {}] {}", v.lower, v.upper, v.unit),
                ));
            }
        }
        Ok(Policy {
            name: "candidate".into(),
            battery_current_limit_a: Some(x[0]),
            current_slew_a_per_s: Some(x[1]),
            max_accel_mps2: x[2],
            max_decel_mps2: x[3],
            coast_distance_m: x[4],
            ..Policy::default()
        })
    }

    /// One trip with the policy of `x`.
    pub fn evaluate(&self, x: &[f64]) -> Result<PolicyOutcome> {
        let policy = self.policy(x)?;
        Ok(self.evaluate_policy(&policy))
    }

    /// The driven run of a policy (for reports and plots).
    pub fn run(&self, policy: &Policy, record_trace: bool) -> Result<DrivenRun> {
        let opts = DrivenOptions {
            step_s: self.settings.step_s,
            record_trace,
            ..DrivenOptions::default()
        };
        run_driven(&self.bus, &self.reference, policy, None, &opts)
    }

    /// One trip with `policy`.
    pub fn evaluate_policy(&self, policy: &Policy) -> PolicyOutcome {
        match self.run(policy, false) {
            Ok(run) => self.outcome(&run),
            Err(e) => infeasible(e.to_string()),
        }
    }

    fn outcome(&self, run: &DrivenRun) -> PolicyOutcome {
        let loss = |name: &str| {
            run.ageing
                .models
                .iter()
                .find(|m| m.model == name)
                .map_or(f64::NAN, |m| m.q_loss_pct)
        };
        let study = SuriOnori2016::default();
        let life = run.service_life(&self.settings.duty);
        let life_years = life
            .as_ref()
            .ok()
            .and_then(|l| l.iter().find(|p| p.cycle_model == study.name()))
            .map_or(f64::NAN, |p| p.years);
        let t = &run.tracking;
        let mut violations = run.summary.violations.clone();
        let mut cv = 0.0;
        if !t.finished {
            cv += 1.0 + t.distance_deficit_end_m.max(0.0) / 100.0;
        }
        cv += violations.len().saturating_sub(usize::from(!t.finished)) as f64;
        if let Some(max_late) = self.settings.max_lateness_s {
            if t.lateness_max_s > max_late {
                violations.push(format!(
                    "{:.1} s late at a stop: more than the {max_late:.1} s allowed",
                    t.lateness_max_s
                ));
                cv += (t.lateness_max_s - max_late) / max_late.max(1.0);
            }
        }
        PolicyOutcome {
            q_loss_pct: loss(study.name()),
            q_loss_wang_pct: loss("wang-2011"),
            delta_soc: run.delta_soc,
            energy_j: run.summary.energy_j,
            kwh_per_km: run.kwh_per_km,
            lateness_s: t.lateness_max_s,
            tracking_rms_mps: t.speed_rms_error_mps,
            power_gap_rms_w: run.power_gap_rms_w,
            service_life_years: life_years,
            feasible: violations.is_empty(),
            violations,
            constraint_violation: cv,
        }
    }
}

impl PolicyOutcome {
    /// The objectives to minimise, in the order of [`BusPolicyProblem::objective_names`].
    pub fn objectives(&self) -> [f64; 4] {
        [
            self.q_loss_pct,
            self.delta_soc,
            self.lateness_s,
            self.power_gap_rms_w,
        ]
    }
}

fn infeasible(reason: String) -> PolicyOutcome {
    PolicyOutcome {
        q_loss_pct: f64::INFINITY,
        q_loss_wang_pct: f64::INFINITY,
        delta_soc: f64::INFINITY,
        energy_j: f64::INFINITY,
        kwh_per_km: f64::INFINITY,
        lateness_s: f64::INFINITY,
        tracking_rms_mps: f64::INFINITY,
        power_gap_rms_w: f64::INFINITY,
        service_life_years: f64::NAN,
        feasible: false,
        violations: vec![reason],
        constraint_violation: 1e6,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_bounds_variable_names_the_key() {
        let p = BusPolicyProblem::default_bus().unwrap();
        let mut x: Vec<f64> = p.variables().iter().map(|v| v.upper).collect();
        x[2] = 9.0;
        let e = p.evaluate(&x).unwrap_err().to_string();
        assert!(
            e.contains("max_accel_mps2") && e.contains("[0.3, 2]"),
            "{e}"
        );
        let e = p.evaluate(&x[..3]).unwrap_err().to_string();
        assert!(e.contains("3 variables given, expected 5"), "{e}");
    }

    /// Same x, same outcome, bit for bit (the optimiser's parallel runs rely on it).
    #[test]
    fn evaluation_is_deterministic() {
        let p = BusPolicyProblem::default_bus().unwrap();
        let x = [300.0, 200.0, 1.0, 0.8, 150.0];
        assert_eq!(p.evaluate(&x).unwrap(), p.evaluate(&x).unwrap());
    }

    /// A lateness bound turns lateness into a constraint.
    #[test]
    fn lateness_bound_is_a_constraint() {
        let mut p = BusPolicyProblem::default_bus().unwrap();
        let slow = [100.0, 20.0, 0.3, 0.3, 300.0];
        let free = p.evaluate(&slow).unwrap();
        assert!(free.lateness_s > 5.0, "{free:?}");
        p.settings.max_lateness_s = Some(5.0);
        let bound = p.evaluate(&slow).unwrap();
        assert!(
            !bound.feasible && bound.constraint_violation > 0.0,
            "{bound:?}"
        );
    }
}
