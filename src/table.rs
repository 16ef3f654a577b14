//! Interpolation tables: piecewise-linear in one variable and bilinear in two.
//!
//! Both clamp outside their axes (the end values are held), and both check at construction
//! that every axis is strictly increasing and every value finite, so that a lookup in the
//! simulation's hot loop never fails.

use crate::error::{Error, Result};

/// Piecewise-linear table y(x) on a strictly increasing axis; constant beyond the ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Table1 {
    x: Vec<f64>,
    y: Vec<f64>,
    /// (x0, 1/Δx) when the axis is uniform: O(1) lookup.
    uniform: Option<(f64, f64)>,
}

/// (x0, 1/Δx) if `axis` is uniformly spaced (to 1e-9 relative).
fn uniform_axis(axis: &[f64]) -> Option<(f64, f64)> {
    let n = axis.len();
    let dx = (axis[n - 1] - axis[0]) / (n - 1) as f64;
    let ok = axis
        .iter()
        .enumerate()
        .all(|(i, &x)| (x - (axis[0] + i as f64 * dx)).abs() <= 1e-9 * dx.abs().max(1e-300));
    ok.then_some((axis[0], 1.0 / dx))
}

/// Index `i` such that `axis[i] <= x < axis[i+1]`, clamped to `[0, len-2]`.
#[inline]
fn bracket(axis: &[f64], x: f64) -> usize {
    let n = axis.len();
    if x <= axis[0] {
        return 0;
    }
    if x >= axis[n - 1] {
        return n - 2;
    }
    // partition_point: first index with axis[i] > x
    let p = axis.partition_point(|&a| a <= x);
    p.saturating_sub(1).min(n - 2)
}

/// Checks that an axis has at least two points, all finite and strictly increasing.
pub fn check_axis(context: &str, name: &str, axis: &[f64]) -> Result<()> {
    if axis.len() < 2 {
        return Err(Error::InvalidTable {
            context: context.into(),
            message: format!("axis `{name}` needs at least 2 points, got {}", axis.len()),
        });
    }
    for (i, w) in axis.windows(2).enumerate() {
        if !w[0].is_finite() || !w[1].is_finite() {
            return Err(Error::InvalidTable {
                context: context.into(),
                message: format!("axis `{name}` has a non-finite value near index {i}"),
            });
        }
        if w[1] <= w[0] {
            return Err(Error::InvalidTable {
                context: context.into(),
                message: format!(
                    "axis `{name}` must be strictly increasing: {name}[{}] = {} follows {name}[{i}] = {}",
                    i + 1,
                    w[1],
                    w[0]
                ),
            });
        }
    }
    Ok(())
}

impl Table1 {
    /// Builds a table, checking the axis and the values; `context` names the file or key.
    pub fn new(
        context: &str,
        x_name: &str,
        x: Vec<f64>,
        y_name: &str,
        y: Vec<f64>,
    ) -> Result<Self> {
        check_axis(context, x_name, &x)?;
        if y.len() != x.len() {
            return Err(Error::InvalidTable {
                context: context.into(),
                message: format!(
                    "`{y_name}` has {} values but `{x_name}` has {}",
                    y.len(),
                    x.len()
                ),
            });
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(Error::InvalidTable {
                context: context.into(),
                message: format!("`{y_name}[{i}]` is not a finite number"),
            });
        }
        let uniform = uniform_axis(&x);
        Ok(Table1 { x, y, uniform })
    }

    /// Linear interpolation, clamped at the ends.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let i = match self.uniform {
            Some((x0, inv)) => (((x - x0) * inv).max(0.0) as usize).min(self.x.len() - 2),
            None => bracket(&self.x, x),
        };
        let (x0, x1) = (self.x[i], self.x[i + 1]);
        let t = ((x - x0) / (x1 - x0)).clamp(0.0, 1.0);
        self.y[i] + t * (self.y[i + 1] - self.y[i])
    }

    /// Axis values.
    pub fn x(&self) -> &[f64] {
        &self.x
    }
    /// Table values.
    pub fn y(&self) -> &[f64] {
        &self.y
    }
}

/// Bilinear table z(x, y) on two strictly increasing axes; `z[i][j]` is at `(x[i], y[j])`.
#[derive(Debug, Clone, PartialEq)]
pub struct Table2 {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Row-major, `x.len() * y.len()` values.
    z: Vec<f64>,
}

impl Table2 {
    /// Builds a table; `z` has one row per `x` value and one column per `y` value.
    pub fn new(
        context: &str,
        x_name: &str,
        x: Vec<f64>,
        y_name: &str,
        y: Vec<f64>,
        z_name: &str,
        z: &[Vec<f64>],
    ) -> Result<Self> {
        check_axis(context, x_name, &x)?;
        check_axis(context, y_name, &y)?;
        if z.len() != x.len() {
            return Err(Error::InvalidTable {
                context: context.into(),
                message: format!(
                    "`{z_name}` has {} rows but `{x_name}` has {} values",
                    z.len(),
                    x.len()
                ),
            });
        }
        let mut flat = Vec::with_capacity(x.len() * y.len());
        for (i, row) in z.iter().enumerate() {
            if row.len() != y.len() {
                return Err(Error::InvalidTable {
                    context: context.into(),
                    message: format!(
                        "`{z_name}` row {i} has {} values but `{y_name}` has {}",
                        row.len(),
                        y.len()
                    ),
                });
            }
            for (j, v) in row.iter().enumerate() {
                if !v.is_finite() {
                    return Err(Error::InvalidTable {
                        context: context.into(),
                        message: format!("`{z_name}[{i}][{j}]` is not a finite number"),
                    });
                }
            }
            flat.extend_from_slice(row);
        }
        Ok(Table2 { x, y, z: flat })
    }

    /// Bilinear interpolation, clamped at the edges.
    #[inline]
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        let i = bracket(&self.x, x);
        let j = bracket(&self.y, y);
        let tx = ((x - self.x[i]) / (self.x[i + 1] - self.x[i])).clamp(0.0, 1.0);
        let ty = ((y - self.y[j]) / (self.y[j + 1] - self.y[j])).clamp(0.0, 1.0);
        let ny = self.y.len();
        let z00 = self.z[i * ny + j];
        let z01 = self.z[i * ny + j + 1];
        let z10 = self.z[(i + 1) * ny + j];
        let z11 = self.z[(i + 1) * ny + j + 1];
        let a = z00 + ty * (z01 - z00);
        let b = z10 + ty * (z11 - z10);
        a + tx * (b - a)
    }

    /// Smallest and largest table value.
    pub fn min_max(&self) -> (f64, f64) {
        self.z
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table1_interpolates_and_clamps() {
        let t = Table1::new("t", "x", vec![0.0, 1.0, 3.0], "y", vec![0.0, 2.0, 6.0]).unwrap();
        assert_eq!(t.eval(0.5), 1.0);
        assert_eq!(t.eval(2.0), 4.0);
        assert_eq!(t.eval(-1.0), 0.0);
        assert_eq!(t.eval(9.0), 6.0);
        assert_eq!(t.eval(3.0), 6.0);
    }

    #[test]
    fn table1_rejects_non_monotone_axis() {
        let e = Table1::new("f.toml", "soc", vec![0.0, 0.5, 0.4], "v", vec![1.0; 3]).unwrap_err();
        assert!(e.to_string().contains("strictly increasing"), "{e}");
        assert!(e.to_string().contains("soc[2] = 0.4"), "{e}");
    }

    #[test]
    fn table2_is_bilinear() {
        let z = vec![vec![0.0, 1.0], vec![2.0, 3.0]];
        let t = Table2::new("t", "x", vec![0.0, 1.0], "y", vec![0.0, 1.0], "z", &z).unwrap();
        assert!((t.eval(0.5, 0.5) - 1.5).abs() < 1e-12);
        assert!((t.eval(1.0, 0.0) - 2.0).abs() < 1e-12);
        assert!((t.eval(0.25, 1.0) - 1.5).abs() < 1e-12);
    }
}
