//! Li-ion pack of Ns × Np identical cells (13S4P Samsung INR18650-35E class on the reference car).
//!
//! Per cell (docs/model.md §5), with I_cell = I/Np (> 0 discharging):
//!
//! ```text
//! V_cell = OCV(SoC) − R_0·I_cell − v_RC              (Thevenin, optional 1-RC branch)
//! dv_RC/dt = I_cell/C_1 − v_RC/(R_1·C_1)
//! dSoC/dt = −I_cell / (3600·Q_cell)                   (coulomb counting, Q in A·h)
//! V_pack = Ns·V_cell
//! ```
//!
//! Alternatively a terminal-voltage table V_cell(I_cell, SoC) built from discharge curves
//! replaces OCV − R_0·I (its I = 0 column is the OCV). Tracked: the cut-off voltage, the
//! maximum cell current and the pack energy ∫V·I dt.
//!
//! Sources: OCV from the PyBaMM `Chen2020` parameter set (Chen et al. 2020, J. Electrochem.
//! Soc. 167 080534; NMC811/graphite-SiOx — the 35E is NCA; Samsung's 35E "orientation
//! values" agree within 75 mV between 20 and 90 % SoC); R_0 = 35 mΩ (the 1 kHz AC-impedance
//! bound of the Samsung SDI INR18650-35E specification); R_1 = 8 mΩ, C_1 = 1.5 kF (a 1-RC fit
//! to a PyBaMM DFN pulse of that cell chemistry scaled to 3.5 Ah: low confidence); 2.65 V
//! cut-off and 13 A pulse limit from the Samsung SDI INR18650-35E specification.

use serde::{Deserialize, Serialize};

use crate::error::{check_range, Error, Result};
use crate::table::{Table1, Table2};

/// Open-circuit voltage of one cell against state of charge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OcvTable {
    /// State-of-charge axis [-], strictly increasing within [0, 1].
    pub soc: Vec<f64>,
    /// Cell open-circuit voltage [V].
    pub ocv_v: Vec<f64>,
}

/// One RC branch of the cell's equivalent circuit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RcBranch {
    /// Branch resistance R_1 [Ω] per cell.
    pub r1_ohm: f64,
    /// Branch capacitance C_1 [F] per cell.
    pub c1_f: f64,
}

/// Cell terminal voltage as a table of discharge curves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VoltageMap {
    /// Cell current axis [A]; must start at 0 (its column is the OCV).
    pub cell_current_a: Vec<f64>,
    /// State-of-charge axis [-].
    pub soc: Vec<f64>,
    /// `voltage_v[i][j]` at (`cell_current_a[i]`, `soc[j]`) [V].
    pub voltage_v: Vec<Vec<f64>>,
}

/// Battery parameters as stored in a vehicle file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatteryParams {
    /// Cells in series, Ns.
    pub series_cells: u32,
    /// Cells in parallel, Np.
    pub parallel_cells: u32,
    /// Capacity of one cell [A·h].
    pub cell_capacity_ah: f64,
    /// State of charge at the start of a run [-].
    pub initial_soc: f64,
    /// Discharge cut-off voltage of one cell [V].
    pub cutoff_cell_v: f64,
    /// Maximum (pulse) discharge current of one cell [A], judged on its mean over
    /// `pulse_duration_s` ([`crate::sim::rating`]).
    pub max_cell_current_a: f64,
    /// Duration of the pulse rating [s] (default 10 s, the HPPC pulse of the INL battery
    /// test manual, when the datasheet gives none).
    #[serde(default = "default_pulse_duration_s")]
    pub pulse_duration_s: f64,
    /// Maximum continuous discharge current of one cell [A], judged on the RMS current over
    /// `continuous_window_s` (none: not rated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub continuous_cell_current_a: Option<f64>,
    /// Thermal window of the continuous rating [s] (default 600 s).
    #[serde(default = "default_continuous_window_s")]
    pub continuous_window_s: f64,
    /// Ohmic resistance R_0 of one cell [Ω].
    pub r0_ohm: f64,
    /// OCV(SoC) of one cell.
    pub ocv: OcvTable,
    /// Optional 1-RC branch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rc: Option<RcBranch>,
    /// Optional V(I, SoC) table that replaces OCV − R_0·I.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub voltage_map: Option<VoltageMap>,
}

fn default_pulse_duration_s() -> f64 {
    10.0
}

fn default_continuous_window_s() -> f64 {
    600.0
}

/// Validated battery ready for the simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Battery {
    pub series_cells: f64,
    pub parallel_cells: f64,
    pub cell_capacity_ah: f64,
    pub initial_soc: f64,
    pub cutoff_cell_v: f64,
    pub max_cell_current_a: f64,
    pub pulse_duration_s: f64,
    /// Continuous current rating of one cell [A] (`f64::INFINITY`: not rated).
    pub continuous_cell_current_a: f64,
    pub continuous_window_s: f64,
    pub r0_ohm: f64,
    /// (R_1, C_1) when the RC branch is present.
    pub rc: Option<(f64, f64)>,
    ocv: Table1,
    voltage_map: Option<Table2>,
}

/// Thevenin equivalent of the pack at one instant: V = e − r·I.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackThevenin {
    /// Source voltage [V] (OCV minus the RC voltage).
    pub source_v: f64,
    /// Series resistance [Ω].
    pub resistance_ohm: f64,
    /// Pack open-circuit voltage Ns·OCV(SoC) [V].
    pub ocv_v: f64,
}

impl Battery {
    /// Validates the parameters and builds the tables.
    pub fn new(p: &BatteryParams, context: &str) -> Result<Self> {
        let c = format!("{context} [battery]");
        if !(1..=1000).contains(&p.series_cells) {
            return Err(Error::param(
                &c,
                "series_cells",
                p.series_cells as f64,
                "expected 1 to 1000 cells",
            ));
        }
        if !(1..=1000).contains(&p.parallel_cells) {
            return Err(Error::param(
                &c,
                "parallel_cells",
                p.parallel_cells as f64,
                "expected 1 to 1000 cells",
            ));
        }
        check_range(&c, "cell_capacity_ah", p.cell_capacity_ah, 0.01, 1000.0)?;
        check_range(&c, "initial_soc", p.initial_soc, 0.0, 1.0)?;
        check_range(&c, "cutoff_cell_v", p.cutoff_cell_v, 0.5, 5.0)?;
        check_range(&c, "max_cell_current_a", p.max_cell_current_a, 0.01, 5000.0)?;
        check_range(&c, "pulse_duration_s", p.pulse_duration_s, 0.01, 3600.0)?;
        check_range(
            &c,
            "continuous_window_s",
            p.continuous_window_s,
            1.0,
            86_400.0,
        )?;
        if let Some(i) = p.continuous_cell_current_a {
            check_range(&c, "continuous_cell_current_a", i, 0.01, 5000.0)?;
            if i > p.max_cell_current_a {
                return Err(Error::param(
                    &c,
                    "continuous_cell_current_a",
                    i,
                    format!(
                        "expected at most the pulse rating `max_cell_current_a` = {}",
                        p.max_cell_current_a
                    ),
                ));
            }
        }
        check_range(&c, "r0_ohm", p.r0_ohm, 0.0, 10.0)?;
        for (i, &s) in p.ocv.soc.iter().enumerate() {
            if !(0.0..=1.0).contains(&s) {
                return Err(Error::InvalidTable {
                    context: c.clone(),
                    message: format!("`ocv.soc[{i}]` = {s}: expected a value in [0, 1]"),
                });
            }
        }
        let ocv = Table1::new(
            &c,
            "ocv.soc",
            p.ocv.soc.clone(),
            "ocv.ocv_v",
            p.ocv.ocv_v.clone(),
        )?;
        if let Some(i) = p.ocv.ocv_v.iter().position(|&v| !(v > 0.0 && v <= 10.0)) {
            return Err(Error::InvalidTable {
                context: c,
                message: format!(
                    "`ocv.ocv_v[{i}]` = {}: expected a cell voltage in (0, 10] V",
                    crate::error::short_number(p.ocv.ocv_v[i])
                ),
            });
        }
        let rc = match &p.rc {
            Some(b) => {
                check_range(&c, "rc.r1_ohm", b.r1_ohm, 1e-6, 10.0)?;
                check_range(&c, "rc.c1_f", b.c1_f, 1e-3, 1e7)?;
                Some((b.r1_ohm, b.c1_f))
            }
            None => None,
        };
        let voltage_map = match &p.voltage_map {
            Some(m) => {
                if m.cell_current_a.first().copied() != Some(0.0) {
                    return Err(Error::InvalidTable {
                        context: c,
                        message:
                            "`voltage_map.cell_current_a` must start at 0 (its column is the OCV)"
                                .into(),
                    });
                }
                if rc.is_some() {
                    return Err(Error::InvalidTable {
                        context: c,
                        message: "`voltage_map` and `rc` exclude each other: the map already holds the voltage drop".into(),
                    });
                }
                Some(Table2::new(
                    &c,
                    "voltage_map.cell_current_a",
                    m.cell_current_a.clone(),
                    "voltage_map.soc",
                    m.soc.clone(),
                    "voltage_map.voltage_v",
                    &m.voltage_v,
                )?)
            }
            None => None,
        };
        Ok(Battery {
            series_cells: p.series_cells as f64,
            parallel_cells: p.parallel_cells as f64,
            cell_capacity_ah: p.cell_capacity_ah,
            initial_soc: p.initial_soc,
            cutoff_cell_v: p.cutoff_cell_v,
            max_cell_current_a: p.max_cell_current_a,
            pulse_duration_s: p.pulse_duration_s,
            continuous_cell_current_a: p.continuous_cell_current_a.unwrap_or(f64::INFINITY),
            continuous_window_s: p.continuous_window_s,
            r0_ohm: p.r0_ohm,
            rc,
            ocv,
            voltage_map,
        })
    }

    /// Whether a V(I, SoC) table replaces OCV − R_0·I.
    #[inline]
    pub fn has_voltage_map(&self) -> bool {
        self.voltage_map.is_some()
    }

    /// Pack capacity [A·h].
    #[inline]
    pub fn pack_capacity_ah(&self) -> f64 {
        self.cell_capacity_ah * self.parallel_cells
    }

    /// Maximum pack discharge current Np·I_cell,max [A].
    #[inline]
    pub fn max_pack_current_a(&self) -> f64 {
        self.max_cell_current_a * self.parallel_cells
    }

    /// The pack's current rating: the pulse limit `pulse_limit_a` (default Np·I_cell,max)
    /// over the pulse duration, and the continuous limit Np·I_cell,cont over its window.
    pub fn rating(&self, pulse_limit_a: Option<f64>) -> crate::sim::rating::CurrentRating {
        crate::sim::rating::CurrentRating {
            pulse_limit_a: pulse_limit_a.unwrap_or_else(|| self.max_pack_current_a()),
            pulse_window_s: self.pulse_duration_s,
            continuous_limit_a: self.continuous_cell_current_a * self.parallel_cells,
            continuous_window_s: self.continuous_window_s,
        }
    }

    /// Cell open-circuit voltage [V].
    #[inline]
    pub fn cell_ocv_v(&self, soc: f64) -> f64 {
        match &self.voltage_map {
            Some(m) => m.eval(0.0, soc),
            None => self.ocv.eval(soc),
        }
    }

    /// Thevenin equivalent of the pack. `pack_current_guess_a` is used only by the voltage
    /// map, whose chord resistance depends on the current.
    #[inline]
    pub fn thevenin(&self, soc: f64, v_rc_cell: f64, pack_current_guess_a: f64) -> PackThevenin {
        let ns = self.series_cells;
        let np = self.parallel_cells;
        match &self.voltage_map {
            None => {
                let ocv = ns * self.ocv.eval(soc);
                PackThevenin {
                    source_v: ocv - ns * v_rc_cell,
                    resistance_ohm: ns / np * self.r0_ohm,
                    ocv_v: ocv,
                }
            }
            Some(m) => {
                let v0 = m.eval(0.0, soc);
                let i_cell = (pack_current_guess_a / np).max(0.05);
                let r_cell = ((v0 - m.eval(i_cell, soc)) / i_cell).max(0.0);
                PackThevenin {
                    source_v: ns * v0,
                    resistance_ohm: ns / np * r_cell,
                    ocv_v: ns * v0,
                }
            }
        }
    }

    /// The Thevenin equivalent that a load sees when a constant standing current I_s (the
    /// car's electronics, [`crate::vehicle::ControllerParams::standby_current_a`]) is drawn
    /// beside it: the pack current is I = I_load + I_s, so
    ///
    /// ```text
    /// V = e − r·(I_load + I_s) = (e − r·I_s) − r·I_load      e' = e − r·I_s, same r
    /// ```
    ///
    /// `load_current_guess_a` is the load's share (the voltage map's chord resistance is
    /// taken at the pack current). With I_s = 0 this is [`Battery::thevenin`].
    #[inline]
    pub fn thevenin_beside(
        &self,
        soc: f64,
        v_rc_cell: f64,
        load_current_guess_a: f64,
        standing_a: f64,
    ) -> PackThevenin {
        let mut th = self.thevenin(soc, v_rc_cell, load_current_guess_a + standing_a);
        th.source_v -= th.resistance_ohm * standing_a;
        th
    }

    /// dSoC/dt [1/s] at pack current `pack_current_a`.
    #[inline]
    pub fn soc_rate_per_s(&self, pack_current_a: f64) -> f64 {
        -pack_current_a / self.parallel_cells / (3600.0 * self.cell_capacity_ah)
    }

    /// dv_RC/dt [V/s] of one cell.
    #[inline]
    pub fn v_rc_rate_v_per_s(&self, pack_current_a: f64, v_rc_cell: f64) -> f64 {
        match self.rc {
            Some((r1, c1)) => pack_current_a / self.parallel_cells / c1 - v_rc_cell / (r1 * c1),
            None => 0.0,
        }
    }

    /// The RC voltage of one cell after resting (no current) for `dt_s`:
    /// v_RC·e^(−dt/(R_1·C_1)) [V].
    #[inline]
    pub fn rested_v_rc(&self, v_rc_cell: f64, dt_s: f64) -> f64 {
        self.v_rc_after(v_rc_cell, 0.0, dt_s)
    }

    /// The RC voltage of one cell after `dt_s` at a constant pack current `pack_current_a`,
    /// the exact solution of dv/dt = I/(N_p·C_1) − v/(R_1·C_1):
    /// v_ss + (v_RC − v_ss)·e^(−dt/(R_1·C_1)) with v_ss = R_1·I/N_p [V].
    #[inline]
    pub fn v_rc_after(&self, v_rc_cell: f64, pack_current_a: f64, dt_s: f64) -> f64 {
        match self.rc {
            Some((r1, c1)) => {
                let v_ss = r1 * pack_current_a / self.parallel_cells;
                v_ss + (v_rc_cell - v_ss) * (-dt_s / (r1 * c1)).exp()
            }
            None => v_rc_cell,
        }
    }

    /// Pack terminal voltage at current `pack_current_a` [V].
    #[inline]
    pub fn terminal_voltage_v(&self, soc: f64, v_rc_cell: f64, pack_current_a: f64) -> f64 {
        match &self.voltage_map {
            None => {
                let th = self.thevenin(soc, v_rc_cell, pack_current_a);
                th.source_v - th.resistance_ohm * pack_current_a
            }
            Some(m) => self.series_cells * m.eval(pack_current_a / self.parallel_cells, soc),
        }
    }

    /// Pack current [A] that delivers terminal power `power_w` (solves (e − r·I)·I = P);
    /// `None` when the pack cannot deliver that power.
    pub fn current_for_power_a(&self, soc: f64, v_rc_cell: f64, power_w: f64) -> Option<f64> {
        self.load_current_for_power_a(soc, v_rc_cell, power_w, 0.0)
    }

    /// The current [A] of a load that takes terminal power `power_w` beside a standing
    /// current `standing_a`: (e' − r·I)·I = P with the e' of [`Battery::thevenin_beside`]
    /// (the pack current is I + I_s); `None` when the pack cannot deliver that power.
    pub fn load_current_for_power_a(
        &self,
        soc: f64,
        v_rc_cell: f64,
        power_w: f64,
        standing_a: f64,
    ) -> Option<f64> {
        let mut i = power_w
            / self
                .thevenin_beside(soc, v_rc_cell, 0.0, standing_a)
                .source_v;
        for _ in 0..3 {
            let th = self.thevenin_beside(soc, v_rc_cell, i, standing_a);
            let (e, r) = (th.source_v, th.resistance_ohm);
            if r <= 0.0 {
                i = power_w / e;
                continue;
            }
            let disc = e * e - 4.0 * r * power_w;
            if disc < 0.0 {
                return None;
            }
            i = (e - disc.sqrt()) / (2.0 * r);
            if self.voltage_map.is_none() {
                break;
            }
        }
        Some(i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::presets;

    /// At constant current the SoC falls at I/(3600·Np·Q_cell) per second.
    #[test]
    fn soc_falls_at_the_coulomb_counting_rate() {
        let b = Battery::new(&presets::sem_car_params().battery, "t").unwrap();
        // 14 A on a 4P pack of 3.5 Ah cells: 1C, 1/3600 per second
        let rate = b.soc_rate_per_s(14.0);
        assert!((rate + 1.0 / 3600.0).abs() < 1e-15, "{rate}");
    }

    #[test]
    fn thevenin_gives_terminal_voltage() {
        let b = Battery::new(&presets::sem_car_params().battery, "t").unwrap();
        let v = b.terminal_voltage_v(0.5, 0.0, 20.0);
        let expect = 13.0 * (b.cell_ocv_v(0.5) - 0.035 * 5.0);
        assert!((v - expect).abs() < 1e-9, "{v} vs {expect}");
        let i = b.current_for_power_a(0.5, 0.0, v * 20.0).unwrap();
        assert!((i - 20.0).abs() < 1e-9);
    }

    #[test]
    fn soc_out_of_range_is_rejected() {
        let mut p = presets::sem_car_params().battery;
        p.initial_soc = 1.2;
        let e = Battery::new(&p, "car.toml").unwrap_err().to_string();
        assert!(e.contains("initial_soc"), "{e}");
    }
}
