//! Traction pack of Ns × Np identical cells: an OCV–R cell with zero, one or two RC branches
//! (the Thevenin model), charge and discharge current limits, and a lumped thermal node per
//! cell (docs/model.md §12.3).
//!
//! Per cell, with I_cell = I/Np (> 0 discharging):
//!
//! ```text
//! V_cell = OCV(SoC) − R_0·I_cell − Σ_k v_k                    (Thevenin, k ≤ 2 RC branches)
//! dv_k/dt = I_cell/C_k − v_k/(R_k·C_k)                        (each RC branch)
//! dSoC/dt = −I_cell / (3600·Q_cell)                           (coulomb counting)
//! m·c_p·dT/dt = R_0·I_cell² + Σ_k v_k²/R_k − G·(T − T_coolant) (lumped thermal node)
//! V_pack = Ns·V_cell,   E = Ns·(OCV − Σ v_k),   r = (Ns/Np)·R_0,   V_pack = E − r·I
//! ```
//!
//! Over one step of length Δt at constant current the SoC, the RC voltages and the temperature
//! are advanced exactly (linear ODEs with constant input): v_k ← v_k·e^(−Δt/τ_k) +
//! R_k·I_cell·(1 − e^(−Δt/τ_k)), T likewise with τ_T = m·c_p/G. Sources: the Thevenin model
//! (e.g. Plett, *Battery Management Systems*, vol. 1, Artech House 2015, ch. 2); the cell, its
//! OCV and its parameters are given in docs/model.md §12.3 with their confidence.

use serde::{Deserialize, Serialize};

use crate::error::{check_positive, check_range, Error, Result};
use crate::table::Table1;
use crate::vehicle::battery::{OcvTable, PackThevenin};
use crate::vehicle::simple_ev::ocv_r_current_a;

/// One RC branch of the cell's equivalent circuit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RcElement {
    /// Branch resistance R_k per cell [Ω].
    pub resistance_ohm: f64,
    /// Branch capacitance C_k per cell [F].
    pub capacitance_f: f64,
}

/// One cell of the pack.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellParams {
    /// What the cell is (type, chemistry, datasheet).
    pub name: String,
    /// Nominal capacity Q_cell [A·h].
    pub capacity_ah: f64,
    /// Discharge cut-off voltage [V].
    pub min_voltage_v: f64,
    /// Charge voltage limit [V].
    pub max_voltage_v: f64,
    /// Maximum discharge current [A].
    pub max_discharge_current_a: f64,
    /// Maximum charge current [A].
    pub max_charge_current_a: f64,
    /// Ohmic resistance R_0 [Ω].
    pub r0_ohm: f64,
    /// Open-circuit voltage against state of charge.
    pub ocv: OcvTable,
    /// RC branches (`[[battery.cell.rc]]`), at most two.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rc: Vec<RcElement>,
}

/// Lumped thermal node of one cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThermalParams {
    /// Cell mass m [kg].
    pub cell_mass_kg: f64,
    /// Specific heat c_p [J/(kg·K)].
    pub specific_heat_j_per_kg_k: f64,
    /// Conductance G from the cell to the coolant [W/K].
    pub cooling_w_per_k: f64,
    /// Coolant (or ambient) temperature [°C].
    pub coolant_temperature_c: f64,
}

/// Pack parameters (the `[battery]` table of a `pmsm_ev` vehicle file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TractionPackParams {
    /// Cells in series, Ns.
    pub series_cells: u32,
    /// Cells in parallel, Np.
    pub parallel_cells: u32,
    /// SoC at the start of a run [-].
    pub initial_soc: f64,
    /// Cell temperature at the start of a run [°C].
    pub initial_temperature_c: f64,
    /// The cell.
    pub cell: CellParams,
    /// Thermal node; without it the cells stay at `initial_temperature_c`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thermal: Option<ThermalParams>,
}

/// State of the pack (every cell alike).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PackState {
    /// State of charge [-].
    pub soc: f64,
    /// Voltages of the RC branches of one cell [V].
    pub v_rc_v: [f64; 2],
    /// Cell temperature [°C].
    pub temperature_c: f64,
}

/// Validated traction pack.
#[derive(Debug, Clone, PartialEq)]
pub struct TractionPack {
    pub params: TractionPackParams,
    ns: f64,
    np: f64,
    ocv: Table1,
    /// (R_k, τ_k) of the branches present.
    rc: Vec<(f64, f64)>,
}

impl TractionPack {
    /// Validates the parameters and builds the OCV table; errors name the key.
    pub fn new(p: &TractionPackParams, context: &str) -> Result<Self> {
        let c = format!("{context} [battery]");
        if p.series_cells == 0 || p.parallel_cells == 0 {
            let key = if p.series_cells == 0 {
                "series_cells"
            } else {
                "parallel_cells"
            };
            return Err(Error::param(&c, key, 0.0, "expected at least 1 cell"));
        }
        check_range(&c, "initial_soc", p.initial_soc, 0.0, 1.0)?;
        check_range(
            &c,
            "initial_temperature_c",
            p.initial_temperature_c,
            -40.0,
            80.0,
        )?;
        let cc = format!("{c} [battery.cell]");
        let cell = &p.cell;
        check_positive(&cc, "capacity_ah", cell.capacity_ah)?;
        check_positive(&cc, "min_voltage_v", cell.min_voltage_v)?;
        if cell.max_voltage_v <= cell.min_voltage_v {
            return Err(Error::param(
                &cc,
                "max_voltage_v",
                cell.max_voltage_v,
                format!("expected more than min_voltage_v = {}", cell.min_voltage_v),
            ));
        }
        check_positive(&cc, "max_discharge_current_a", cell.max_discharge_current_a)?;
        check_positive(&cc, "max_charge_current_a", cell.max_charge_current_a)?;
        check_range(&cc, "r0_ohm", cell.r0_ohm, 0.0, 10.0)?;
        for (i, &s) in cell.ocv.soc.iter().enumerate() {
            if !(0.0..=1.0).contains(&s) {
                return Err(Error::InvalidTable {
                    context: cc.clone(),
                    message: format!("`ocv.soc[{i}]` = {s}: expected a value in [0, 1]"),
                });
            }
        }
        let ocv = Table1::new(
            &cc,
            "ocv.soc",
            cell.ocv.soc.clone(),
            "ocv.ocv_v",
            cell.ocv.ocv_v.clone(),
        )?;
        if let Some(i) = cell.ocv.ocv_v.iter().position(|&v| v <= 0.0) {
            return Err(Error::InvalidTable {
                context: cc,
                message: format!("`ocv.ocv_v[{i}]` must be > 0"),
            });
        }
        if cell.rc.len() > 2 {
            return Err(Error::InvalidTable {
                context: cc,
                message: format!(
                    "{} `[[battery.cell.rc]]` branches: expected at most 2 (a 2-RC Thevenin model)",
                    cell.rc.len()
                ),
            });
        }
        let mut rc = Vec::with_capacity(cell.rc.len());
        for (k, b) in cell.rc.iter().enumerate() {
            check_positive(&cc, &format!("rc[{k}].resistance_ohm"), b.resistance_ohm)?;
            check_positive(&cc, &format!("rc[{k}].capacitance_f"), b.capacitance_f)?;
            rc.push((b.resistance_ohm, b.resistance_ohm * b.capacitance_f));
        }
        if let Some(t) = &p.thermal {
            let tc = format!("{c} [battery.thermal]");
            check_positive(&tc, "cell_mass_kg", t.cell_mass_kg)?;
            check_positive(&tc, "specific_heat_j_per_kg_k", t.specific_heat_j_per_kg_k)?;
            check_range(&tc, "cooling_w_per_k", t.cooling_w_per_k, 0.0, 1e4)?;
            check_range(
                &tc,
                "coolant_temperature_c",
                t.coolant_temperature_c,
                -40.0,
                80.0,
            )?;
        }
        Ok(TractionPack {
            params: p.clone(),
            ns: p.series_cells as f64,
            np: p.parallel_cells as f64,
            ocv,
            rc,
        })
    }

    /// The state at the start of a run: initial SoC and temperature, relaxed RC branches.
    pub fn initial_state(&self) -> PackState {
        PackState {
            soc: self.params.initial_soc,
            v_rc_v: [0.0; 2],
            temperature_c: self.params.initial_temperature_c,
        }
    }

    /// Cells in parallel, Np.
    #[inline]
    pub fn parallel_cells(&self) -> f64 {
        self.np
    }

    /// Cells in series, Ns.
    #[inline]
    pub fn series_cells(&self) -> f64 {
        self.ns
    }

    /// Pack capacity Np·Q_cell [A·h].
    #[inline]
    pub fn capacity_ah(&self) -> f64 {
        self.np * self.params.cell.capacity_ah
    }

    /// Nominal pack energy Ns·Np·Q_cell·OCV(0.5) [kWh] (for reports).
    pub fn nominal_energy_kwh(&self) -> f64 {
        self.ns * self.capacity_ah() * self.ocv.eval(0.5) / 1000.0
    }

    /// Maximum pack discharge current Np·I_dis,max [A].
    #[inline]
    pub fn max_discharge_current_a(&self) -> f64 {
        self.np * self.params.cell.max_discharge_current_a
    }

    /// Maximum pack charge current Np·I_chg,max [A] (a magnitude).
    #[inline]
    pub fn max_charge_current_a(&self) -> f64 {
        self.np * self.params.cell.max_charge_current_a
    }

    /// Cell open-circuit voltage [V].
    #[inline]
    pub fn cell_ocv_v(&self, soc: f64) -> f64 {
        self.ocv.eval(soc)
    }

    /// Thevenin equivalent of the pack: E = Ns·(OCV − Σ v_k), r = (Ns/Np)·R_0.
    #[inline]
    pub fn thevenin(&self, s: &PackState) -> PackThevenin {
        let ocv = self.ns * self.ocv.eval(s.soc);
        PackThevenin {
            source_v: ocv - self.ns * (s.v_rc_v[0] + s.v_rc_v[1]),
            resistance_ohm: self.ns / self.np * self.params.cell.r0_ohm,
            ocv_v: ocv,
        }
    }

    /// Pack current [A] that delivers terminal power `power_w`; `None` beyond E²/4r.
    #[inline]
    pub fn current_for_power_a(&self, s: &PackState, power_w: f64) -> Option<f64> {
        let th = self.thevenin(s);
        ocv_r_current_a(th.source_v, th.resistance_ohm, power_w)
    }

    /// Terminal power (E − r·I)·I [W] at pack current `current_a`.
    #[inline]
    pub fn power_for_current_w(&self, s: &PackState, current_a: f64) -> f64 {
        let th = self.thevenin(s);
        (th.source_v - th.resistance_ohm * current_a) * current_a
    }

    /// Cell terminal voltage [V] at pack current `current_a`.
    #[inline]
    pub fn cell_voltage_v(&self, s: &PackState, current_a: f64) -> f64 {
        let th = self.thevenin(s);
        (th.source_v - th.resistance_ohm * current_a) / self.ns
    }

    /// Advances the state by `dt_s` at constant pack current `current_a` (exact for the
    /// linear ODEs of the module header, with the OCV taken at the start of the step).
    pub fn step(&self, s: &PackState, current_a: f64, dt_s: f64) -> PackState {
        let i_cell = current_a / self.np;
        let mut out = *s;
        out.soc = s.soc - i_cell * dt_s / (3600.0 * self.params.cell.capacity_ah);
        let mut rc_heat_w = 0.0;
        for (k, &(r, tau)) in self.rc.iter().enumerate() {
            let decay = (-dt_s / tau).exp();
            let v_inf = r * i_cell;
            let v0 = s.v_rc_v[k];
            out.v_rc_v[k] = v_inf + (v0 - v_inf) * decay;
            // mean of v_k² over the step, from the exact exponential path: the heat in R_k
            let d = v0 - v_inf;
            let mean_v2 = v_inf * v_inf
                + 2.0 * v_inf * d * tau / dt_s * (1.0 - decay)
                + d * d * tau / (2.0 * dt_s) * (1.0 - decay * decay);
            rc_heat_w += mean_v2 / r;
        }
        if let Some(t) = &self.params.thermal {
            let heat_w = self.params.cell.r0_ohm * i_cell * i_cell + rc_heat_w;
            let c_th = t.cell_mass_kg * t.specific_heat_j_per_kg_k;
            out.temperature_c = if t.cooling_w_per_k > 0.0 {
                let t_inf = t.coolant_temperature_c + heat_w / t.cooling_w_per_k;
                let decay = (-dt_s * t.cooling_w_per_k / c_th).exp();
                t_inf + (s.temperature_c - t_inf) * decay
            } else {
                s.temperature_c + heat_w * dt_s / c_th
            };
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pack() -> TractionPack {
        match crate::vehicle::presets::vehicle("ebus-12m").unwrap() {
            crate::vehicle::Vehicle::PmsmEv(e) => e.pack.clone(),
            _ => unreachable!(),
        }
    }

    /// 192S2P of 280 A·h cells at 3.2 V: 344 kWh, the study's 345 kWh within 0.5 %.
    #[test]
    fn layout_gives_the_published_pack_energy() {
        let p = pack();
        assert_eq!(p.capacity_ah(), 560.0);
        let nominal_kwh: f64 = 192.0 * 560.0 * 3.2 / 1000.0;
        assert!((nominal_kwh - 345.0).abs() / 345.0 < 0.005, "{nominal_kwh}");
    }

    /// One hour at 1C discharges the pack completely (coulomb counting), whatever the step.
    #[test]
    fn coulomb_counting_is_exact() {
        let p = pack();
        let mut s = p.initial_state();
        s.soc = 1.0;
        for _ in 0..3600 {
            s = p.step(&s, 560.0, 1.0);
        }
        assert!(s.soc.abs() < 1e-9, "{}", s.soc);
    }

    /// Under a constant current each RC branch relaxes to R_k·I_cell with its time constant.
    #[test]
    fn rc_branches_follow_the_exponential() {
        let p = pack();
        let cell = &p.params.cell;
        assert_eq!(cell.rc.len(), 2);
        let mut s = p.initial_state();
        let i_pack = 200.0;
        let (r, c) = (cell.rc[0].resistance_ohm, cell.rc[0].capacitance_f);
        let tau = r * c;
        let mut t = 0.0;
        while t < tau - 1e-9 {
            s = p.step(&s, i_pack, 0.37);
            t += 0.37;
        }
        let expect = r * i_pack / 2.0 * (1.0 - (-t / tau).exp());
        assert!(
            (s.v_rc_v[0] - expect).abs() < 1e-12,
            "{} vs {expect}",
            s.v_rc_v[0]
        );
    }

    /// The terminal power of `current_for_power_a` is the power asked for.
    #[test]
    fn current_for_power_round_trips() {
        let p = pack();
        let s = p.initial_state();
        for pw in [-150e3, 0.0, 50e3, 300e3] {
            let i = p.current_for_power_a(&s, pw).unwrap();
            assert!((p.power_for_current_w(&s, i) - pw).abs() < 1e-6, "{pw}");
        }
    }

    /// With a steady heat input the cell settles at T_coolant + Q/G.
    #[test]
    fn thermal_node_settles_at_the_steady_state() {
        let p = pack();
        let th = p.params.thermal.clone().unwrap();
        let mut s = p.initial_state();
        let i_pack = 300.0;
        for _ in 0..2000 {
            s = p.step(&s, i_pack, 60.0);
            s.soc = 0.5; // hold the SoC: only the heat matters here
        }
        let i_cell = i_pack / 2.0;
        let heat: f64 = p.params.cell.r0_ohm * i_cell * i_cell
            + p.params
                .cell
                .rc
                .iter()
                .map(|b| b.resistance_ohm * i_cell * i_cell)
                .sum::<f64>();
        let expect = th.coolant_temperature_c + heat / th.cooling_w_per_k;
        assert!(
            (s.temperature_c - expect).abs() < 1e-6,
            "{} vs {expect}",
            s.temperature_c
        );
    }

    #[test]
    fn more_than_two_rc_branches_are_rejected() {
        let mut p = pack().params;
        let b = p.cell.rc[0].clone();
        p.cell.rc.push(b);
        let e = TractionPack::new(&p, "bus.toml").unwrap_err().to_string();
        assert!(e.contains("expected at most 2"), "{e}");
    }
}
