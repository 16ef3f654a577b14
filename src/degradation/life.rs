//! Service life: the years until the pack has lost `100 − target_capacity_pct` % of its
//! capacity, when every day repeats a stated duty (docs/model.md §14.4).
//!
//! One day is `trips_per_day` runs of the simulated trip back to back (the SoC falls by the
//! trip's ΔSoC each time), one charge back to the start SoC at `charge_c_rate`, and rest at
//! the start SoC for the remaining hours. With the incremental form (module `degradation`),
//! identical days add identical stress, so after d days
//!
//! ```text
//! Q(d) = (d·X_day)^z + (d·Y_day)^p
//! X_day = Σ_i X_trip·(f(SoC̄_i)/f(SoC̄_0))^(1/z) + k(SoC̄_chg, T_rest, C_chg)^(1/z)·Ah_chg·Q_test/Q_cell
//! Y_day = Σ_phases k_cal(SoC̄, T)^(1/p)·t_phase / month
//! ```
//!
//! where trip i runs at mean SoC SoC̄_i = SoC̄_0 − i·ΔSoC and f is the model's SoC factor
//! (the trip's stress is moved to trip i's SoC through f alone: a trip changes the SoC by only
//! a percent or two), Ah_chg = N·ΔSoC·Q_cell, and the calendar phases are the service hours
//! (at the day's mean service SoC and the trip's mean temperature), the charge and the rest.
//! The capacity fade is assumed not to change the trip (no growing SoC swing as the cell ages).

use serde::Serialize;

use super::{CalendarAgeing, CycleAgeing, OperatingPoint, Swierczynski2015, TripAgeing};
use crate::error::{check_range, Error, Result};

/// The daily duty of a bus.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DailyDuty {
    /// Trips per day [-] (default 40: 124 km of WLTC class 3 low, 6.5 h of driving).
    pub trips_per_day: f64,
    /// Overnight charging rate [1/h] (default 0.2C).
    pub charge_c_rate: f64,
    /// Cell temperature while charging and at rest [°C] (default 25).
    pub rest_temperature_c: f64,
    /// End of life: remaining capacity [% of nominal] (default 80).
    pub target_capacity_pct: f64,
    /// Lowest SoC the duty may reach [-] (default 0.1).
    pub min_soc: f64,
}

impl Default for DailyDuty {
    fn default() -> Self {
        DailyDuty {
            trips_per_day: 40.0,
            charge_c_rate: 0.2,
            rest_temperature_c: 25.0,
            target_capacity_pct: 80.0,
            min_soc: 0.1,
        }
    }
}

/// What one trip brings to the projection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TripSummary {
    /// SoC at the start of the day's first trip [-].
    pub start_soc: f64,
    /// SoC used by one trip [-].
    pub delta_soc: f64,
    /// Duration of one trip [s].
    pub duration_s: f64,
    /// Capacity of one cell [A·h].
    pub cell_capacity_ah: f64,
}

/// The projected life under one cycle model (and the calendar model).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LifeProjection {
    pub cycle_model: String,
    pub calendar_model: String,
    /// Years to the end of life.
    pub years: f64,
    /// Cycle and calendar losses at the end of life [%].
    pub cycle_loss_pct: f64,
    pub calendar_loss_pct: f64,
    /// Daily stress integrals X_day and Y_day.
    pub daily_cycle_stress: f64,
    pub daily_calendar_stress: f64,
}

/// Projects the service life for each cycle model of the trip report.
pub fn project_life(
    trip: &TripAgeing,
    summary: &TripSummary,
    duty: &DailyDuty,
    models: &[Box<dyn CycleAgeing>],
) -> Result<Vec<LifeProjection>> {
    let c = "daily duty";
    check_range(c, "trips_per_day", duty.trips_per_day, 0.0, 1000.0)?;
    check_range(c, "charge_c_rate", duty.charge_c_rate, 0.01, 10.0)?;
    check_range(
        c,
        "target_capacity_pct",
        duty.target_capacity_pct,
        1.0,
        99.9,
    )?;
    let n = duty.trips_per_day;
    let used = n * summary.delta_soc;
    if summary.start_soc - used < duty.min_soc {
        return Err(Error::Simulation(format!(
            "the daily duty of {n} trips uses {:.1} % of the pack from SoC {:.2}: it would go below SoC {:.2}",
            100.0 * used,
            summary.start_soc,
            duty.min_soc
        )));
    }
    let t_service = n * summary.duration_s;
    let t_charge = if used > 0.0 {
        used / duty.charge_c_rate * 3600.0
    } else {
        0.0
    };
    let t_rest = 86_400.0 - t_service - t_charge;
    if t_rest < 0.0 {
        return Err(Error::Simulation(format!(
            "the daily duty does not fit in a day: {:.1} h of trips and {:.1} h of charging",
            t_service / 3600.0,
            t_charge / 3600.0
        )));
    }
    let cal = Swierczynski2015;
    let p = cal.exponent();
    let soc_charge = summary.start_soc - 0.5 * used;
    let soc_service = soc_charge;
    let y_day = (cal
        .rate_pct(soc_service, trip.mean_temperature_c)
        .powf(1.0 / p)
        * t_service
        + cal
            .rate_pct(soc_charge, duty.rest_temperature_c)
            .powf(1.0 / p)
            * t_charge
        + cal
            .rate_pct(summary.start_soc, duty.rest_temperature_c)
            .powf(1.0 / p)
            * t_rest)
        / cal.time_unit_s();
    let loss_target = 100.0 - duty.target_capacity_pct;
    let mut out = Vec::with_capacity(models.len());
    for m in models {
        let Some(ml) = trip.models.iter().find(|x| x.model == m.name()) else {
            continue;
        };
        let z = m.exponent();
        let f0 = m.soc_factor(trip.mean_soc);
        let whole = n.floor() as usize;
        let mut x_day = 0.0;
        for i in 0..whole + 1 {
            let share = if i < whole { 1.0 } else { n - whole as f64 };
            if share <= 0.0 {
                continue;
            }
            let soc_i = trip.mean_soc - i as f64 * summary.delta_soc;
            x_day += share * ml.stress * (m.soc_factor(soc_i) / f0).powf(1.0 / z);
        }
        let charge = OperatingPoint {
            soc: soc_charge,
            temperature_c: duty.rest_temperature_c,
            c_rate: duty.charge_c_rate,
        };
        let ah_charge = used * summary.cell_capacity_ah;
        x_day += m.rate_root(&charge) * ah_charge * m.test_cell_ah() / summary.cell_capacity_ah;
        let loss = |d: f64| (d * x_day).powf(z) + (d * y_day).powf(p);
        let days = solve_days(loss, loss_target);
        out.push(LifeProjection {
            cycle_model: m.name().into(),
            calendar_model: cal.name().into(),
            years: days / 365.25,
            cycle_loss_pct: (days * x_day).powf(z),
            calendar_loss_pct: (days * y_day).powf(p),
            daily_cycle_stress: x_day,
            daily_calendar_stress: y_day,
        });
    }
    Ok(out)
}

/// Stress integrals of one period of an SoC/temperature profile (for example one day of a
/// duty, repeated): per cycle model X = ∫k^(1/z) dAh_test with the C-rate |dSoC/dt| of each
/// interval, and the calendar Y = ∫k_cal^(1/p) dt (in the model's time unit).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProfileStress {
    /// Per cycle model: (name, exponent z, X).
    pub cycle: Vec<(String, f64, f64)>,
    /// Calendar model name, exponent p and Y.
    pub calendar: (String, f64, f64),
    /// Length of the profile [s].
    pub period_s: f64,
    /// Charge throughput of one cell over the profile [A·h].
    pub cell_throughput_ah: f64,
}

/// The stress integrals of a profile `time_s`, `soc`, `temperature_c` (equal lengths, time
/// increasing) of cells of capacity `cell_capacity_ah`, with intervals taken at their mean.
pub fn profile_stress(
    time_s: &[f64],
    soc: &[f64],
    temperature_c: &[f64],
    cell_capacity_ah: f64,
    models: &[Box<dyn CycleAgeing>],
) -> Result<ProfileStress> {
    let n = time_s.len();
    if n < 2 || soc.len() != n || temperature_c.len() != n {
        return Err(Error::Simulation(format!(
            "SoC/temperature profile: {n} times, {} SoC and {} temperatures: expected equal lengths of at least 2",
            soc.len(),
            temperature_c.len()
        )));
    }
    let cal = Swierczynski2015;
    let p = cal.exponent();
    let mut x = vec![0.0; models.len()];
    let (mut y, mut ah_total) = (0.0, 0.0);
    for k in 0..n - 1 {
        let dt = time_s[k + 1] - time_s[k];
        if dt <= 0.0 {
            return Err(Error::Simulation(format!(
                "SoC/temperature profile: time {} s at index {} does not increase",
                time_s[k + 1],
                k + 1
            )));
        }
        let s_mid = 0.5 * (soc[k] + soc[k + 1]);
        let t_mid = 0.5 * (temperature_c[k] + temperature_c[k + 1]);
        let ah = (soc[k + 1] - soc[k]).abs() * cell_capacity_ah;
        ah_total += ah;
        let op = OperatingPoint {
            soc: s_mid,
            temperature_c: t_mid,
            c_rate: ah / cell_capacity_ah / (dt / 3600.0),
        };
        if ah > 0.0 {
            for (i, m) in models.iter().enumerate() {
                x[i] += m.rate_root(&op) * ah * m.test_cell_ah() / cell_capacity_ah;
            }
        }
        y += cal.rate_pct(s_mid, t_mid).powf(1.0 / p) * dt / cal.time_unit_s();
    }
    Ok(ProfileStress {
        cycle: models
            .iter()
            .zip(x)
            .map(|(m, x)| (m.name().to_string(), m.exponent(), x))
            .collect(),
        calendar: (cal.name().into(), p, y),
        period_s: time_s[n - 1] - time_s[0],
        cell_throughput_ah: ah_total,
    })
}

impl ProfileStress {
    /// Years until the loss reaches `loss_pct` when the profile repeats, per cycle model:
    /// (name, years, cycle loss, calendar loss).
    pub fn years_to_loss(&self, loss_pct: f64) -> Vec<(String, f64, f64, f64)> {
        let (_, p, y) = self.calendar;
        let periods_per_day = 86_400.0 / self.period_s;
        self.cycle
            .iter()
            .map(|(name, z, x)| {
                let loss = |d: f64| {
                    let k = d * periods_per_day;
                    (k * x).powf(*z) + (k * y).powf(p)
                };
                let days = solve_days(loss, loss_pct);
                let k = days * periods_per_day;
                (
                    name.clone(),
                    days / 365.25,
                    (k * x).powf(*z),
                    (k * y).powf(p),
                )
            })
            .collect()
    }
}

/// Days d at which the increasing function `loss(d)` reaches `target` (bisection in log d).
fn solve_days(loss: impl Fn(f64) -> f64, target: f64) -> f64 {
    let (mut lo, mut hi) = (1e-6f64, 1.0f64);
    while loss(hi) < target && hi < 1e9 {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..100 {
        let mid = (lo * hi).sqrt();
        if loss(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::degradation::{cycle_models, ModelLoss};

    fn trip(stress: f64) -> TripAgeing {
        TripAgeing {
            models: vec![ModelLoss {
                model: "wang-2011".into(),
                q_loss_pct: 0.0,
                stress,
                exponent: 0.55,
            }],
            cell_throughput_ah: 0.0,
            equivalent_full_cycles: 0.0,
            mean_soc: 0.5,
            mean_temperature_c: 25.0,
            rms_c_rate: 0.0,
            peak_c_rate: 0.0,
            time_s: 600.0,
        }
    }

    /// With no cycling the life is the calendar life: 166 months at 25 °C and 50 % SoC.
    #[test]
    fn calendar_only_life_is_the_published_calendar_life() {
        let s = TripSummary {
            start_soc: 0.5,
            delta_soc: 0.0,
            duration_s: 600.0,
            cell_capacity_ah: 280.0,
        };
        let duty = DailyDuty {
            trips_per_day: 0.0,
            ..DailyDuty::default()
        };
        let p = project_life(&trip(0.0), &s, &duty, &cycle_models()).unwrap();
        let wang = p.iter().find(|x| x.cycle_model == "wang-2011").unwrap();
        let months = wang.years * 365.25 / 30.44;
        assert!((months - 166.0).abs() < 1.0, "{months}");
        assert_eq!(wang.cycle_loss_pct, 0.0);
    }

    /// More stress per trip shortens the life; the losses at the end of life sum to 20 %.
    #[test]
    fn more_stress_means_a_shorter_life() {
        let s = TripSummary {
            start_soc: 0.9,
            delta_soc: 0.01,
            duration_s: 600.0,
            cell_capacity_ah: 280.0,
        };
        let models = cycle_models();
        let duty = DailyDuty::default();
        let a = &project_life(&trip(0.001), &s, &duty, &models).unwrap()[0];
        let b = &project_life(&trip(0.002), &s, &duty, &models).unwrap()[0];
        assert!(b.years < a.years, "{} vs {}", b.years, a.years);
        assert!((a.cycle_loss_pct + a.calendar_loss_pct - 20.0).abs() < 1e-6);
    }

    #[test]
    fn a_duty_that_empties_the_pack_is_refused() {
        let s = TripSummary {
            start_soc: 0.9,
            delta_soc: 0.05,
            duration_s: 600.0,
            cell_capacity_ah: 280.0,
        };
        let e = project_life(&trip(0.001), &s, &DailyDuty::default(), &cycle_models())
            .unwrap_err()
            .to_string();
        assert!(e.contains("below SoC"), "{e}");
    }
}
