//! "Nice" axis ticks: steps of 1, 2 or 5 × 10^k, and an axis range that starts and ends on a
//! tick, so that the ticks cover the data (Heckbert, "Nice numbers for graph labels",
//! Graphics Gems, 1990, with the step chosen as the smallest nice number that keeps the tick
//! count within a limit, instead of rounding).

/// Ticks of one linear axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// Distance between ticks: 1, 2 or 5 × 10^`exponent`.
    pub step: f64,
    /// Mantissa of the step: 1, 2 or 5.
    pub mantissa: u8,
    /// Decimal exponent of the step.
    pub exponent: i32,
    /// Tick values, ascending; the first is ≤ the data minimum and the last ≥ the data maximum.
    pub values: Vec<f64>,
}

impl Ticks {
    /// Lower end of the axis (the first tick).
    pub fn lo(&self) -> f64 {
        self.values[0]
    }

    /// Upper end of the axis (the last tick).
    pub fn hi(&self) -> f64 {
        self.values[self.values.len() - 1]
    }

    /// Tick labels with as many decimals as the step needs (0.05 → 2, 20 → 0), a typographic
    /// minus sign, and no `-0`. Values of 10⁶ and more use an exponent (`2.5e6`).
    pub fn labels(&self) -> Vec<String> {
        let max_abs = self.values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let decimals = usize::try_from(-self.exponent).unwrap_or(0);
        self.values
            .iter()
            .map(|&v| {
                let text = if max_abs >= 1e6 || decimals > 6 {
                    let s = format!("{v:e}");
                    if v == 0.0 {
                        "0".to_string()
                    } else {
                        s
                    }
                } else {
                    format!("{v:.decimals$}")
                };
                let text = if text
                    .trim_start_matches('-')
                    .chars()
                    .all(|c| c == '0' || c == '.')
                {
                    text.trim_start_matches('-').to_string()
                } else {
                    text
                };
                text.replace('-', "−")
            })
            .collect()
    }
}

/// Ticks for data in `[lo, hi]` with at most `max_intervals` intervals between the first and
/// the last tick (at least 1). The step is the smallest of 1, 2, 5 × 10^k that fits.
///
/// A degenerate range is widened first: `lo == hi` becomes `lo ± 10 %` (`±1` at zero);
/// non-finite ends give `[0, 1]`; `lo > hi` is swapped.
pub fn nice_ticks(lo: f64, hi: f64, max_intervals: usize) -> Ticks {
    let max_intervals = max_intervals.max(1) as f64;
    let (mut lo, mut hi) = if lo.is_finite() && hi.is_finite() {
        (lo.min(hi), lo.max(hi))
    } else {
        (0.0, 1.0)
    };
    let scale = lo.abs().max(hi.abs());
    if hi - lo <= scale * 1e-12 {
        let pad = if scale == 0.0 { 1.0 } else { 0.1 * scale };
        lo -= pad;
        hi += pad;
    }
    // guard against ranges so wide that hi - lo overflows
    if !(hi - lo).is_finite() {
        lo /= 2.0;
        hi /= 2.0;
    }
    let raw = (hi - lo) / max_intervals;
    let mut exponent = raw.log10().floor() as i32;
    loop {
        for mantissa in [1u8, 2, 5] {
            let step = step_of(mantissa, exponent);
            // tolerate rounding: 0.3 / 0.1 = 2.9999999999999996
            let first = (lo / step + 1e-9).floor();
            let last = (hi / step - 1e-9).ceil();
            if last - first <= max_intervals {
                let values = (first as i64..=last as i64)
                    .map(|k| value_of(k, mantissa, exponent))
                    .collect();
                return Ticks {
                    step,
                    mantissa,
                    exponent,
                    values,
                };
            }
        }
        exponent += 1;
    }
}

/// `mantissa × 10^exponent`, exact for the decimal digits that matter.
fn step_of(mantissa: u8, exponent: i32) -> f64 {
    value_of(1, mantissa, exponent)
}

/// `k × mantissa × 10^exponent`, computed as an integer divided by an exact power of ten, so
/// that 3 × 0.1 prints as 0.3 and not 0.30000000000000004.
fn value_of(k: i64, mantissa: u8, exponent: i32) -> f64 {
    let n = (k * i64::from(mantissa)) as f64;
    if exponent >= 0 {
        n * 10f64.powi(exponent)
    } else {
        n / 10f64.powi(-exponent)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_one_two_five() {
        let t = nice_ticks(0.0, 523.0, 8);
        assert_eq!(t.step, 100.0);
        assert_eq!(
            t.values,
            vec![0.0, 100.0, 200.0, 300.0, 400.0, 500.0, 600.0]
        );
        let t = nice_ticks(-0.13, 0.92, 6);
        assert_eq!(t.step, 0.2);
        assert_eq!(
            t.labels(),
            vec!["−0.2", "0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]
        );
    }

    #[test]
    fn degenerate_ranges() {
        assert_eq!(
            nice_ticks(0.0, 0.0, 4).values,
            vec![-1.0, -0.5, 0.0, 0.5, 1.0]
        );
        let t = nice_ticks(5.0, 5.0, 4);
        assert!(t.lo() <= 4.5 && t.hi() >= 5.5);
        assert_eq!(nice_ticks(f64::NAN, 1.0, 4).values.first(), Some(&0.0));
        let t = nice_ticks(3.0, -2.0, 5);
        assert!(t.lo() <= -2.0 && t.hi() >= 3.0);
    }

    #[test]
    fn large_values_use_an_exponent() {
        let t = nice_ticks(0.0, 3.2e6, 4);
        assert_eq!(t.labels()[1], "1e6");
    }
}
