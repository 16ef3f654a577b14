//! Calendar ageing of nanophosphate LiFePO4/C cells: Swierczynski et al. 2015
//! (docs/model.md §14.3).
//!
//! ```text
//! Q_loss[%] = (0.019·SoC%^0.823 + 0.5195)·(3.258·10⁻⁹·T°C^5.087 + 0.295)·t^0.8
//! ```
//!
//! with SoC in percent, T in °C and t in months (30.44 days). It gives 166 months to 20 % loss
//! at 25 °C and 50 % SoC. Under a time-varying SoC and temperature it is integrated in the
//! incremental form of the module `degradation`.
//!
//! Source: M. Swierczynski, D.-I. Stroe, A.-I. Stan, R. Teodorescu, S. K. Kær, "Lifetime
//! estimation of the nanophosphate LiFePO4/C battery chemistry used in fully electric
//! vehicles", IEEE Transactions on Industry Applications 51 (2015) 3453–3461; as implemented in
//! the TUM function `CLFP_Goebel_CalAging` (Göbel, Hesse, Schimpe, Jossen, Jacobsen), which
//! quotes the 166-month calendar life (confidence M).

use super::CalendarAgeing;

/// Seconds in the model's month (30.44 days).
pub const MONTH_S: f64 = 30.44 * 86_400.0;

/// The Swierczynski et al. 2015 calendar model.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Swierczynski2015;

impl CalendarAgeing for Swierczynski2015 {
    fn name(&self) -> &'static str {
        "swierczynski-2015"
    }
    fn exponent(&self) -> f64 {
        0.8
    }
    fn time_unit_s(&self) -> f64 {
        MONTH_S
    }
    fn rate_pct(&self, soc: f64, temperature_c: f64) -> f64 {
        let soc_pct = (100.0 * soc).clamp(0.0, 100.0);
        let t = temperature_c.max(0.0);
        (0.019 * soc_pct.powf(0.823) + 0.5195) * (3.258e-9 * t.powf(5.087) + 0.295)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The published calendar life: 166 months to 20 % at 25 °C and 50 % SoC.
    #[test]
    fn calendar_life_at_25_c_and_half_charge() {
        let k = Swierczynski2015.rate_pct(0.5, 25.0);
        let months = (20.0 / k).powf(1.0 / 0.8);
        assert!((months - 166.0).abs() < 1.0, "{months}");
    }

    #[test]
    fn higher_soc_and_temperature_age_faster() {
        let m = Swierczynski2015;
        assert!(m.rate_pct(0.9, 25.0) > m.rate_pct(0.5, 25.0));
        assert!(m.rate_pct(0.5, 40.0) > m.rate_pct(0.5, 25.0));
    }
}
