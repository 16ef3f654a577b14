//! Capacity fade of Li-ion cells: semi-empirical cycle-ageing and calendar-ageing models, their
//! integration over a trip, and the projection of a service life (docs/model.md §14).
//!
//! Every cycle model here has the power-law form Q_loss[%] = k(op)·Ah^z, with Ah the charge
//! throughput (charge and discharge, ∫|I|dt/3600) of the cell the model was fitted on, and k a
//! stress factor of the operating point op = (SoC, T, C-rate). Calendar models have the form
//! Q_loss[%] = k_cal(SoC, T)·t^p.
//!
//! **Time-varying stress: the incremental (equivalent-throughput) form.** Under a changing
//! stress the loss is advanced so that its *rate* at each moment is that of the power law at
//! the current stress and the loss reached so far (the "virtual throughput" rule of BLAST-Lite's
//! `update_power_state` and of the TUM ageing functions): dQ/dAh = z·k·(Q/k)^((z−1)/z). This
//! ODE integrates exactly as
//!
//! ```text
//! Q^(1/z) = Q_0^(1/z) + ∫ k(op(t))^(1/z) dAh          (cycle)
//! Q^(1/p) = Q_0^(1/p) + ∫ k_cal(op(t))^(1/p) dt       (calendar)
//! ```
//!
//! so a trip is summarised by its *stress integral* X = ∫k^(1/z) dAh, and a fresh cell loses
//! X^z on it. At constant stress this is the closed form k·Ah^z. Throughput is scaled to the
//! model's test cell by capacity: Ah_model = Ah_cell·Q_test/Q_cell (equal C-rates and equivalent
//! full cycles).
//!
//! Calendar and cycle losses add (Q = Q_cal + Q_cyc), each with its own equivalent state, as in
//! BLAST-Lite (q = 1 − q_t − q_EFC).

pub mod life;
pub mod suri_onori;
pub mod swierczynski;
pub mod wang2011;

use serde::Serialize;

pub use life::{profile_stress, project_life, DailyDuty, LifeProjection, ProfileStress};
pub use suri_onori::SuriOnori2016;
pub use swierczynski::Swierczynski2015;
pub use wang2011::Wang2011;

/// Universal gas constant as the cited models use it [J/(mol·K)].
pub const GAS_CONSTANT_J_PER_MOL_K: f64 = 8.314;

/// Kelvin at 0 °C.
pub const ZERO_CELSIUS_K: f64 = 273.15;

/// Operating point of one cell.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct OperatingPoint {
    /// State of charge [-].
    pub soc: f64,
    /// Cell temperature [°C].
    pub temperature_c: f64,
    /// C-rate |I|/Q_cell [1/h].
    pub c_rate: f64,
}

/// A cycle-ageing model Q_loss[%] = k(op)·Ah^z.
pub trait CycleAgeing: Send + Sync + std::fmt::Debug {
    /// Short name (`suri-onori-2016`, `wang-2011`).
    fn name(&self) -> &'static str;
    /// Throughput exponent z [-].
    fn exponent(&self) -> f64;
    /// Capacity of the cell the model was fitted on [A·h].
    fn test_cell_ah(&self) -> f64;
    /// Stress factor k [%/Ah^z] at an operating point.
    fn rate_pct(&self, op: &OperatingPoint) -> f64;
    /// The SoC factor of k, when k = f(SoC)·g(T, C) separates (1 when k does not depend on
    /// SoC); used to move a trip's stress to another SoC in the life projection.
    fn soc_factor(&self, soc: f64) -> f64;
    /// k^(1/z), the integrand of the stress integral.
    #[inline]
    fn rate_root(&self, op: &OperatingPoint) -> f64 {
        self.rate_pct(op).powf(1.0 / self.exponent())
    }
}

/// A calendar-ageing model Q_loss[%] = k_cal(SoC, T)·t^p.
pub trait CalendarAgeing: Send + Sync + std::fmt::Debug {
    fn name(&self) -> &'static str;
    /// Time exponent p [-].
    fn exponent(&self) -> f64;
    /// Time unit of the model [s] (a month for Swierczynski et al.).
    fn time_unit_s(&self) -> f64;
    /// k_cal [%/unit^p] at (SoC, T).
    fn rate_pct(&self, soc: f64, temperature_c: f64) -> f64;
}

/// The cycle models, in report order: the study's form (Suri & Onori 2016) first.
pub fn cycle_models() -> Vec<Box<dyn CycleAgeing>> {
    vec![Box::new(SuriOnori2016::default()), Box::new(Wang2011)]
}

/// The loss Q = (Q_0^(1/z) + X)^z of a cell at loss Q_0 [%] after a stress integral X.
#[inline]
pub fn loss_after_pct(initial_loss_pct: f64, stress: f64, exponent: f64) -> f64 {
    (initial_loss_pct.max(0.0).powf(1.0 / exponent) + stress).powf(exponent)
}

/// Running stress integrals and totals of one trip.
#[derive(Debug)]
pub struct TripAgeingMeter {
    models: Vec<Box<dyn CycleAgeing>>,
    /// Per model: its stress integral X and the throughput scale Q_test/Q_cell.
    stress: Vec<f64>,
    scale: Vec<f64>,
    cell_capacity_ah: f64,
    throughput_ah: f64,
    time_s: f64,
    soc_time: f64,
    temperature_time: f64,
    c2_time: f64,
    peak_c_rate: f64,
}

/// The ageing report of one trip.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TripAgeing {
    /// Per cycle model: the capacity loss of a fresh cell on this trip, X^z [%].
    pub models: Vec<ModelLoss>,
    /// Charge throughput of one cell, ∫|I_cell| dt [A·h].
    pub cell_throughput_ah: f64,
    /// Equivalent full cycles, throughput / (2·Q_cell).
    pub equivalent_full_cycles: f64,
    /// Time-mean SoC and cell temperature over the trip.
    pub mean_soc: f64,
    pub mean_temperature_c: f64,
    /// RMS and peak C-rate of one cell [1/h].
    pub rms_c_rate: f64,
    pub peak_c_rate: f64,
    /// Trip time [s].
    pub time_s: f64,
}

/// One model's result on a trip.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelLoss {
    pub model: String,
    /// Capacity loss of a fresh cell on the trip [% of nominal].
    pub q_loss_pct: f64,
    /// Stress integral X = ∫k^(1/z) dAh.
    pub stress: f64,
    /// Exponent z.
    pub exponent: f64,
}

impl TripAgeingMeter {
    /// A meter for cells of capacity `cell_capacity_ah`.
    pub fn new(cell_capacity_ah: f64) -> Self {
        let models = cycle_models();
        let scale = models
            .iter()
            .map(|m| m.test_cell_ah() / cell_capacity_ah)
            .collect();
        TripAgeingMeter {
            stress: vec![0.0; models.len()],
            scale,
            models,
            cell_capacity_ah,
            throughput_ah: 0.0,
            time_s: 0.0,
            soc_time: 0.0,
            temperature_time: 0.0,
            c2_time: 0.0,
            peak_c_rate: 0.0,
        }
    }

    /// Books `dt_s` at constant cell current `cell_current_a`, at mean SoC and temperature.
    #[inline]
    pub fn step(&mut self, dt_s: f64, cell_current_a: f64, soc: f64, temperature_c: f64) {
        let c_rate = cell_current_a.abs() / self.cell_capacity_ah;
        let ah = cell_current_a.abs() * dt_s / 3600.0;
        self.time_s += dt_s;
        self.soc_time += soc * dt_s;
        self.temperature_time += temperature_c * dt_s;
        self.c2_time += c_rate * c_rate * dt_s;
        self.peak_c_rate = self.peak_c_rate.max(c_rate);
        if ah <= 0.0 {
            return;
        }
        self.throughput_ah += ah;
        let op = OperatingPoint {
            soc,
            temperature_c,
            c_rate,
        };
        for (k, m) in self.models.iter().enumerate() {
            self.stress[k] += m.rate_root(&op) * ah * self.scale[k];
        }
    }

    /// The trip's report.
    pub fn report(&self) -> TripAgeing {
        let t = self.time_s.max(1e-9);
        TripAgeing {
            models: self
                .models
                .iter()
                .zip(&self.stress)
                .map(|(m, &x)| ModelLoss {
                    model: m.name().into(),
                    q_loss_pct: loss_after_pct(0.0, x, m.exponent()),
                    stress: x,
                    exponent: m.exponent(),
                })
                .collect(),
            cell_throughput_ah: self.throughput_ah,
            equivalent_full_cycles: self.throughput_ah / (2.0 * self.cell_capacity_ah),
            mean_soc: self.soc_time / t,
            mean_temperature_c: self.temperature_time / t,
            rms_c_rate: (self.c2_time / t).sqrt(),
            peak_c_rate: self.peak_c_rate,
            time_s: self.time_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At constant stress the incremental form is the closed form k·Ah^z, however the
    /// throughput is split.
    #[test]
    fn incremental_form_reduces_to_the_closed_form() {
        let m = Wang2011;
        let op = OperatingPoint {
            soc: 0.5,
            temperature_c: 25.0,
            c_rate: 0.5,
        };
        let k = m.rate_pct(&op);
        let z = m.exponent();
        let mut q = 0.0;
        for _ in 0..1000 {
            q = loss_after_pct(q, m.rate_root(&op) * 3.0, z);
        }
        let closed = k * 3000f64.powf(z);
        assert!((q - closed).abs() < 1e-9 * closed, "{q} vs {closed}");
        assert!((closed - 7.781).abs() < 5e-4, "{closed}");
    }

    /// A trip meter on a cell of the model's own size gives the closed form.
    #[test]
    fn trip_meter_on_the_test_cell_matches_the_closed_form() {
        let mut meter = TripAgeingMeter::new(2.3);
        // 0.5C of a 2.3 Ah cell for 100 h: 115 Ah
        for _ in 0..3600 {
            meter.step(100.0, 1.15, 0.5, 25.0);
        }
        let r = meter.report();
        assert!((r.cell_throughput_ah - 115.0).abs() < 1e-9);
        let wang = r.models.iter().find(|m| m.model == "wang-2011").unwrap();
        let op = OperatingPoint {
            soc: 0.5,
            temperature_c: 25.0,
            c_rate: 0.5,
        };
        let closed = Wang2011.rate_pct(&op) * 115f64.powf(0.55);
        assert!((wang.q_loss_pct - closed).abs() < 1e-9 * closed);
        assert!((r.rms_c_rate - 0.5).abs() < 1e-12);
    }
}
