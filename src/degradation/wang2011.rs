//! Cycle ageing of graphite/LiFePO4 cells: Wang et al. 2011 (docs/model.md §14.2).
//!
//! ```text
//! Q_loss[%] = B(C)·exp(−(E_a − 370.3·C)/(R·T))·Ah^z,   E_a = 31 700 J/mol, z = 0.55
//! ```
//!
//! with C the C-rate, R = 8.314 J/(mol·K), T in K and Ah the charge throughput of the test
//! cell (A123 ANR26650M1, 2.3 A·h). B(C) is the paper's table: 31 630 at C/2, 21 681 at 2C,
//! 12 934 at 6C, 15 512 at 10C, linear in between (as the TUM implementation `CLFP_Goebel_
//! CycAging` does between C/2 and 2C) and held beyond the ends.
//!
//! Source: J. Wang, P. Liu, J. Hicks-Garner, E. Sherman, S. Soukiazian, M. Verbrugge,
//! H. Tataria, J. Musser, P. Finamore, "Cycle-life model for graphite-LiFePO4 cells", Journal
//! of Power Sources 196 (2011) 3942–3948, eq. (5) and Table 2. The B table and E_a, z are
//! confirmed by two independent implementations (the TUM MATLAB function of Göbel, Hesse,
//! Schimpe, Jossen, Jacobsen, and the Python tool `janis09/Energy-Storage-dim-tool`).

use super::{CycleAgeing, OperatingPoint, GAS_CONSTANT_J_PER_MOL_K, ZERO_CELSIUS_K};

/// C-rates and pre-factors B of Wang et al. 2011, Table 2.
pub const B_TABLE: [(f64, f64); 4] = [
    (0.5, 31_630.0),
    (2.0, 21_681.0),
    (6.0, 12_934.0),
    (10.0, 15_512.0),
];

/// Activation energy E_a [J/mol].
pub const ACTIVATION_J_PER_MOL: f64 = 31_700.0;
/// Rate term of the exponent [J/mol per unit C-rate].
pub const RATE_J_PER_MOL: f64 = 370.3;
/// Throughput exponent z.
pub const EXPONENT: f64 = 0.55;

/// The Wang et al. 2011 cycle model.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Wang2011;

/// B(C), linear between the table's C-rates and held beyond them.
pub fn prefactor(c_rate: f64) -> f64 {
    let c = c_rate.abs();
    if c <= B_TABLE[0].0 {
        return B_TABLE[0].1;
    }
    for w in B_TABLE.windows(2) {
        let ((c0, b0), (c1, b1)) = (w[0], w[1]);
        if c <= c1 {
            return b0 + (b1 - b0) * (c - c0) / (c1 - c0);
        }
    }
    B_TABLE[3].1
}

impl CycleAgeing for Wang2011 {
    fn name(&self) -> &'static str {
        "wang-2011"
    }
    fn exponent(&self) -> f64 {
        EXPONENT
    }
    fn test_cell_ah(&self) -> f64 {
        2.3
    }
    fn rate_pct(&self, op: &OperatingPoint) -> f64 {
        let t_k = ZERO_CELSIUS_K + op.temperature_c;
        prefactor(op.c_rate)
            * ((-ACTIVATION_J_PER_MOL + RATE_J_PER_MOL * op.c_rate.abs())
                / (GAS_CONSTANT_J_PER_MOL_K * t_k))
                .exp()
    }
    fn soc_factor(&self, _soc: f64) -> f64 {
        1.0
    }
    #[inline]
    fn rate_root(&self, op: &OperatingPoint) -> f64 {
        let t_k = ZERO_CELSIUS_K + op.temperature_c;
        ((prefactor(op.c_rate).ln()
            + (-ACTIVATION_J_PER_MOL + RATE_J_PER_MOL * op.c_rate.abs())
                / (GAS_CONSTANT_J_PER_MOL_K * t_k))
            / EXPONENT)
            .exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(c_rate: f64, temperature_c: f64, ah: f64) -> f64 {
        let op = OperatingPoint {
            soc: 0.5,
            temperature_c,
            c_rate,
        };
        Wang2011.rate_pct(&op) * ah.powf(EXPONENT)
    }

    /// Reference values computed from the paper's equation and Table 2 at 25 °C.
    #[test]
    fn reference_values_at_25_c() {
        let cases = [
            (0.5, 1000.0, 4.252),
            (0.5, 3000.0, 7.781),
            (0.5, 10_000.0, 15.088),
            (2.0, 1000.0, 3.647),
            (2.0, 3000.0, 6.673),
            (2.0, 10_000.0, 12.940),
            (6.0, 1000.0, 3.954),
            (10.0, 1000.0, 8.621),
            (10.0, 3000.0, 15.774),
            (10.0, 10_000.0, 30.587),
        ];
        for (c, ah, expect) in cases {
            let got = q(c, 25.0, ah);
            assert!(
                (got - expect).abs() < 6e-4,
                "{c}C {ah} Ah: {got} vs {expect}"
            );
        }
    }

    #[test]
    fn reference_values_at_45_and_15_c() {
        for (c, t, ah, expect) in [
            (0.5, 45.0, 1000.0, 9.456),
            (0.5, 45.0, 3000.0, 17.304),
            (0.5, 45.0, 10_000.0, 33.553),
            (2.0, 45.0, 1000.0, 7.997),
            (2.0, 45.0, 3000.0, 14.633),
            (2.0, 45.0, 10_000.0, 28.373),
            (0.5, 15.0, 1000.0, 2.735),
            (0.5, 15.0, 3000.0, 5.005),
            (0.5, 15.0, 10_000.0, 9.705),
        ] {
            let got = q(c, t, ah);
            assert!(
                (got - expect).abs() < 6e-4,
                "{c}C {t} °C {ah} Ah: {got} vs {expect}"
            );
        }
    }

    /// 16 694 A·h to 20 % at C/2 and 25 °C (the throughput where the power law reaches 20 %).
    #[test]
    fn throughput_to_twenty_percent_at_c_over_2() {
        let k = q(0.5, 25.0, 1.0);
        let ah = (20.0 / k).powf(1.0 / EXPONENT);
        assert!((ah - 16_694.0).abs() < 2.0, "{ah}");
    }

    #[test]
    fn prefactor_interpolates_the_table() {
        assert_eq!(prefactor(0.1), 31_630.0);
        assert_eq!(prefactor(2.0), 21_681.0);
        assert!((prefactor(1.25) - (31_630.0 + 21_681.0) / 2.0).abs() < 1e-9);
        assert_eq!(prefactor(12.0), 15_512.0);
        let op = OperatingPoint {
            soc: 0.3,
            temperature_c: 30.0,
            c_rate: 1.3,
        };
        let root = Wang2011.rate_root(&op);
        assert!((root - Wang2011.rate_pct(&op).powf(1.0 / EXPONENT)).abs() < 1e-12 * root);
    }
}
