//! Cycle ageing of LiFePO4/graphite cells under vehicle duty: the form of Suri & Onori 2016,
//! which the electric-bus study of issue 7 uses (docs/model.md §14.1).
//!
//! ```text
//! Q_loss[%] = (α·SoC + β)·exp((−E_a + η·I_c)/(R_g·(273.15 + T)))·Ah^z,   I_c = |I|/Q_cell
//! α = 2896.6, β = 7411.2 (SoC < 0.45);   α = 2694.5, β = 6022.2 (SoC ≥ 0.45)
//! E_a = 31 500 J/mol,  η = 152.5,  z = 0.57,  R_g = 8.314 J/(mol·K)
//! ```
//!
//! with T in °C and Ah the charge throughput of the test cell (A123 ANR26650M1, 2.3 A·h).
//! The study prints the last factor as "Q²"; the cited model's exponent is z = 0.57 on the
//! throughput, the usual square-root-like law of LFP fade (Wang et al. 2011 fit z = 0.55 on the
//! same cell), and a square would make the fade accelerate with use, against every ageing
//! dataset of these cells. We use z = 0.57 (docs/model.md §14.1).
//!
//! Source: G. Suri, S. Onori, "A control-oriented cycle-life model for hybrid electric vehicle
//! lithium-ion batteries", Energy 96 (2016) 644–653. The parameter values are the ones commonly
//! quoted from it; we could not check them against the paper (confidence L).

use super::{CycleAgeing, OperatingPoint, GAS_CONSTANT_J_PER_MOL_K, ZERO_CELSIUS_K};

/// The Suri & Onori 2016 cycle model with its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuriOnori2016 {
    /// (α, β) below the SoC breakpoint.
    pub low_soc: (f64, f64),
    /// (α, β) at and above the breakpoint.
    pub high_soc: (f64, f64),
    /// SoC breakpoint [-].
    pub soc_breakpoint: f64,
    /// Activation energy E_a [J/mol].
    pub activation_j_per_mol: f64,
    /// C-rate coefficient η [J/mol per unit C-rate].
    pub rate_j_per_mol: f64,
    /// Throughput exponent z.
    pub exponent: f64,
}

impl Default for SuriOnori2016 {
    fn default() -> Self {
        SuriOnori2016 {
            low_soc: (2896.6, 7411.2),
            high_soc: (2694.5, 6022.2),
            soc_breakpoint: 0.45,
            activation_j_per_mol: 31_500.0,
            rate_j_per_mol: 152.5,
            exponent: 0.57,
        }
    }
}

impl CycleAgeing for SuriOnori2016 {
    fn name(&self) -> &'static str {
        "suri-onori-2016"
    }
    fn exponent(&self) -> f64 {
        self.exponent
    }
    fn test_cell_ah(&self) -> f64 {
        2.3
    }
    fn rate_pct(&self, op: &OperatingPoint) -> f64 {
        self.soc_factor(op.soc) * self.arrhenius(op).exp()
    }
    fn soc_factor(&self, soc: f64) -> f64 {
        let (a, b) = if soc < self.soc_breakpoint {
            self.low_soc
        } else {
            self.high_soc
        };
        a * soc + b
    }
    #[inline]
    fn rate_root(&self, op: &OperatingPoint) -> f64 {
        ((self.soc_factor(op.soc).ln() + self.arrhenius(op)) / self.exponent).exp()
    }
}

impl SuriOnori2016 {
    /// (−E_a + η·I_c)/(R_g·T).
    #[inline]
    fn arrhenius(&self, op: &OperatingPoint) -> f64 {
        (-self.activation_j_per_mol + self.rate_j_per_mol * op.c_rate.abs())
            / (GAS_CONSTANT_J_PER_MOL_K * (ZERO_CELSIUS_K + op.temperature_c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The formula at a hand-computed point: SoC 0.5, 25 °C, 1C, 1000 A·h.
    #[test]
    fn hand_computed_point() {
        let m = SuriOnori2016::default();
        let op = OperatingPoint {
            soc: 0.5,
            temperature_c: 25.0,
            c_rate: 1.0,
        };
        let pre = 2694.5 * 0.5 + 6022.2;
        let expect = pre * ((-31_500.0f64 + 152.5) / (8.314 * 298.15)).exp() * 1000f64.powf(0.57);
        let got = m.rate_pct(&op) * 1000f64.powf(0.57);
        assert!((got - expect).abs() < 1e-12 * expect);
        // about 1.2 % after 1000 A·h of a 2.3 A·h cell
        assert!((got - 1.2).abs() < 0.1, "{got}");
        let root = m.rate_root(&op);
        assert!((root - m.rate_pct(&op).powf(1.0 / 0.57)).abs() < 1e-12 * root);
    }

    /// Low SoC ages faster per A·h (the model's two branches), and so do high rates and heat.
    #[test]
    fn stress_factors_go_the_published_way() {
        let m = SuriOnori2016::default();
        let at = |soc, t, c| {
            m.rate_pct(&OperatingPoint {
                soc,
                temperature_c: t,
                c_rate: c,
            })
        };
        assert!(at(0.3, 25.0, 1.0) > at(0.6, 25.0, 1.0));
        assert!(at(0.6, 25.0, 4.0) > at(0.6, 25.0, 1.0));
        assert!(at(0.6, 40.0, 1.0) > at(0.6, 25.0, 1.0));
    }
}
