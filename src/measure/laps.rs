//! Lap segmentation of a log: where each lap of a closed circuit starts and ends.
//!
//! Two ways, chosen by [`LapMethod`] (docs/measurement.md, "Laps"):
//!
//! * **Positions** (the default when the log has GPS): the start point is the first position
//!   with a fix (or one given). A lap ends where the car comes back to it: once it has left
//!   the start gate (farther than the exit radius 2·r_gate) and travelled at least
//!   `min_lap_m` and `min_lap_s` since the lap began, the next rows within r_gate of the start
//!   point form a pass, and the row of the pass closest to the start point is the boundary.
//!   Rows without a fix (lat = lon = 0, or not finite) are skipped for this test.
//! * **Length** (`--lap-m`, or a track file's `lap_length_m` with `--track`): a lap ends every
//!   `lap_length_m` of distance integrated from the logged speed, s_k = Σ (v_j + v_j+1)/2·Δt_j,
//!   counted from the first row; the log must start on the line.
//!
//! Leading rows at a standstill (v < 0.5 m/s) are waiting on the line, not lap time: lap 1
//! starts at the last of them. A lap is **complete** only when both of its ends are lap
//! boundaries and every row inside it is measured: a lap that contains a time gap (a step
//! longer than `gap_factor` × the median step) or a row whose speed is a placeholder, or that
//! the log starts or ends in, is **partial** and says why. Across a gap the distance is not
//! known: with the length method, a gap after which the car is moving (on either side
//! v ≥ 0.5 m/s) leaves the position on the lap unknown, so every later stretch is partial.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::measure::telemetry::Telemetry;

/// Below this speed a row is at a standstill [m/s].
pub const STANDSTILL_BELOW_MPS: f64 = 0.5;

/// How laps are found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "method")]
pub enum LapMethod {
    /// The car passes near the start point again.
    Positions {
        /// Gate radius r_gate around the start point [m]; the exit radius is 2·r_gate.
        gate_radius_m: f64,
        /// Start point (lat, lon) [°]; None: the first row with a fix.
        start: Option<(f64, f64)>,
    },
    /// A lap every `lap_length_m` of logged distance.
    Length { lap_length_m: f64 },
}

/// Settings of the segmentation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LapSettings {
    pub method: LapMethod,
    /// A lap is at least this long [m] (positions method).
    pub min_lap_m: f64,
    /// A lap lasts at least this long [s] (positions method).
    pub min_lap_s: f64,
    /// A step longer than this many median steps is a time gap.
    pub gap_factor: f64,
}

impl Default for LapSettings {
    fn default() -> Self {
        LapSettings {
            method: LapMethod::Positions {
                gate_radius_m: 15.0,
                start: None,
            },
            min_lap_m: 100.0,
            min_lap_s: 20.0,
            gap_factor: 3.0,
        }
    }
}

impl LapSettings {
    /// Laps of a given length [m], checked to be in (0, 1e6].
    pub fn by_length(lap_length_m: f64) -> Result<Self> {
        if !(lap_length_m > 0.0 && lap_length_m <= 1e6) {
            return Err(Error::Simulation(format!(
                "lap length {lap_length_m} m: expected a length in (0, 1000000] m"
            )));
        }
        Ok(LapSettings {
            method: LapMethod::Length { lap_length_m },
            ..LapSettings::default()
        })
    }
}

/// One lap, or one partial stretch of a lap.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Lap {
    /// Number of the complete lap (1, 2, …); None for a partial stretch.
    pub number: Option<usize>,
    /// First and last row (0-based, inclusive; consecutive laps share their boundary row).
    pub start_row: usize,
    pub end_row: usize,
    pub start_s: f64,
    pub end_s: f64,
    /// Distance integrated from the logged speed, time gaps left out [m].
    pub distance_m: f64,
    /// Why the stretch is partial (None for a complete lap).
    pub partial: Option<String>,
}

impl Lap {
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
    pub fn complete(&self) -> bool {
        self.partial.is_none()
    }
}

/// The laps of a log and how they were found.
#[derive(Debug, Clone, Serialize)]
pub struct LapSplit {
    /// How: "positions" or "length".
    pub method: String,
    pub laps: Vec<Lap>,
    /// Number of complete laps.
    pub complete: usize,
    /// What the reader must know (no positions, few laps, …).
    pub notes: Vec<String>,
}

/// Distance integrated from the speed, not across time gaps [m], and the gap flags (row k is
/// after a gap when the step into it is one).
fn distance_and_gaps(tel: &Telemetry, gap_factor: f64) -> (Vec<f64>, Vec<bool>) {
    let n = tel.time_s.len();
    let dt_med = tel.median_dt_s().max(1e-9);
    let mut s = vec![0.0; n];
    let mut gap = vec![false; n];
    for k in 1..n {
        let dt = tel.time_s[k] - tel.time_s[k - 1];
        gap[k] = dt > gap_factor * dt_med;
        let ds = if gap[k] {
            0.0
        } else {
            0.5 * (tel.speed_mps[k] + tel.speed_mps[k - 1]) * dt
        };
        s[k] = s[k - 1] + ds;
    }
    (s, gap)
}

/// Local east/north coordinates [m] of the rows with a fix (None without one).
fn local_xy(lat: &[f64], lon: &[f64], origin: (f64, f64)) -> Vec<Option<(f64, f64)>> {
    let c = origin.0.to_radians().cos();
    lat.iter()
        .zip(lon)
        .map(|(&la, &lo)| {
            let fix = la.is_finite() && lo.is_finite() && !(la == 0.0 && lo == 0.0);
            fix.then(|| crate::track::east_north_m(la - origin.0, lo - origin.1, c))
        })
        .collect()
}

/// The start point: the one given, or the first row with a fix, and that row.
fn origin(tel: &Telemetry, start: Option<(f64, f64)>) -> Option<((f64, f64), Option<usize>)> {
    let (lat, lon) = tel.lat_deg.as_ref().zip(tel.lon_deg.as_ref())?;
    if let Some(p) = start {
        return Some((p, None));
    }
    let all = local_xy(lat, lon, (0.0, 0.0));
    let k = all.iter().position(Option::is_some)?;
    Some(((lat[k], lon[k]), Some(k)))
}

/// Boundaries found by the positions method, from row `first` on, and those that fall in a
/// run of rows without a fix (placed by the straight line between the fixes either side).
fn position_boundaries(
    tel: &Telemetry,
    s: &[f64],
    first: usize,
    gate_m: f64,
    origin: (f64, f64),
    set: &LapSettings,
) -> (Vec<usize>, Vec<usize>) {
    let (Some(lat), Some(lon)) = (tel.lat_deg.as_ref(), tel.lon_deg.as_ref()) else {
        return (Vec::new(), Vec::new());
    };
    let xy = local_xy(lat, lon, origin);
    let (mut out, mut blind) = (Vec::new(), Vec::new());
    let (mut last, mut left) = (first, false);
    let mut pass: Option<(usize, f64)> = None;
    let mut prev_fix: Option<usize> = None;
    for k in first..xy.len() {
        let Some((x, y)) = xy[k] else { continue };
        let d = x.hypot(y);
        let armed = |at: usize, last: usize| {
            s[at] - s[last] >= set.min_lap_m && tel.time_s[at] - tel.time_s[last] >= set.min_lap_s
        };
        // a pass hidden in a dropout: the line between the fixes either side comes near
        if let (Some(p), None) = (prev_fix, pass) {
            if k > p + 1 && left {
                if let Some((px, py)) = xy[p] {
                    let (ex, ey) = (x - px, y - py);
                    let len2 = ex * ex + ey * ey;
                    let u = if len2 > 0.0 {
                        (-(px * ex + py * ey) / len2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let near = (px + u * ex).hypot(py + u * ey);
                    let at_s = s[p] + u * (s[k] - s[p]);
                    let j = (p..=k)
                        .min_by(|&a, &b| (s[a] - at_s).abs().total_cmp(&(s[b] - at_s).abs()));
                    if let Some(j) =
                        j.filter(|&j| near <= gate_m && armed(j, last) && j > p && j < k)
                    {
                        out.push(j);
                        blind.push(j);
                        (last, left) = (j, false);
                    }
                }
            }
        }
        prev_fix = Some(k);
        if let Some((best, dmin)) = pass {
            if d > gate_m {
                out.push(best);
                (last, left, pass) = (best, false, None);
            } else if d < dmin {
                pass = Some((k, d));
            }
            continue;
        }
        left |= d > 2.0 * gate_m;
        if left && armed(k, last) && d <= gate_m {
            pass = Some((k, d));
        }
    }
    if let Some((best, _)) = pass {
        // the log ends inside the gate: the closest row so far closes the lap
        out.push(best);
    }
    (out, blind)
}

/// Splits a log into laps (see the module documentation).
pub fn split_laps(tel: &Telemetry, set: &LapSettings) -> Result<LapSplit> {
    let n = tel.time_s.len();
    if n < 2 {
        return Err(Error::Simulation(format!(
            "{}: {n} row(s): a lap split needs at least 2",
            tel.context()
        )));
    }
    if !(set.gap_factor > 1.0 && set.min_lap_m >= 0.0 && set.min_lap_s >= 0.0) {
        return Err(Error::Simulation(format!(
            "lap settings: gap_factor {} (expected > 1), min_lap_m {}, min_lap_s {} (expected ≥ 0)",
            set.gap_factor, set.min_lap_m, set.min_lap_s
        )));
    }
    let (s, gap) = distance_and_gaps(tel, set.gap_factor);
    let mut notes = Vec::new();
    // waiting on the line before the start is no lap time
    let moving = (0..n).find(|&k| tel.speed_mps[k] >= STANDSTILL_BELOW_MPS);
    let first = moving.map_or(0, |k| k.saturating_sub(1));
    if first > 0 {
        let paused = (1..=first).filter(|&k| gap[k]).count();
        notes.push(format!(
            "the log's first {:.1} s (at a standstill{}) are before the car first moves: not lap time",
            tel.time_s[first] - tel.time_s[0],
            if paused > 0 {
                format!(", with {paused} time gap(s)")
            } else {
                String::new()
            }
        ));
    }
    // after this row the position on the lap is unknown (length method only)
    let mut lost_from = n;
    // boundaries placed inside a GPS dropout, and whether lap 1 starts on the line
    let mut blind: Vec<usize> = Vec::new();
    let mut on_line = true;
    let (method, mut bounds) = match set.method {
        LapMethod::Length { lap_length_m } => {
            if !(lap_length_m > 0.0 && lap_length_m.is_finite()) {
                return Err(Error::Simulation(format!(
                    "lap length {lap_length_m} m: expected a positive length"
                )));
            }
            let moved_gap = (first + 1..n).find(|&k| {
                gap[k]
                    && (tel.speed_mps[k] >= STANDSTILL_BELOW_MPS
                        || tel.speed_mps[k - 1] >= STANDSTILL_BELOW_MPS)
            });
            if let Some(k) = moved_gap {
                lost_from = k;
                notes.push(format!(
                    "time gap at t = {:.1} s with the car moving: the distance across it is unknown, so the position on the lap is lost from there on",
                    tel.time_s[k]
                ));
            }
            let mut b = Vec::new();
            let mut next = s[first] + lap_length_m;
            for k in first + 1..lost_from {
                if s[k] >= next {
                    // the row nearer the exact lap length
                    let j = if k > first + 1 && next - s[k - 1] < s[k] - next {
                        k - 1
                    } else {
                        k
                    };
                    if b.last() != Some(&j) && j > first {
                        b.push(j);
                    }
                    next += lap_length_m;
                }
            }
            ("length", b)
        }
        LapMethod::Positions {
            gate_radius_m,
            start,
        } => {
            if !(gate_radius_m > 0.0 && gate_radius_m.is_finite()) {
                return Err(Error::Simulation(format!(
                    "gate radius {gate_radius_m} m: expected a positive radius"
                )));
            }
            match origin(tel, start) {
                Some((o, fix_row)) => {
                    let (b, bl) = position_boundaries(tel, &s, first, gate_radius_m, o, set);
                    blind = bl;
                    on_line = match fix_row {
                        // the first fix is the start point: the car is there unless it
                        // moved more than the gate radius before its first fix
                        Some(f) => f <= first || s[f] - s[first] <= gate_radius_m,
                        None => local_xy(
                            &tel.lat_deg.as_deref().unwrap_or_default()[first..=first],
                            &tel.lon_deg.as_deref().unwrap_or_default()[first..=first],
                            o,
                        )[0]
                        .is_some_and(|(x, y)| x.hypot(y) <= gate_radius_m),
                    };
                    ("positions", b)
                }
                None => {
                    notes.push(
                        "no GPS positions with a fix and no lap length: the log is not split into laps (give --lap-m or --track)"
                            .into(),
                    );
                    on_line = false;
                    ("none", Vec::new())
                }
            }
        }
    };
    bounds.retain(|&b| b > first && b < n);
    let mut edges = vec![first];
    edges.extend(bounds.iter().copied());
    if *edges.last().unwrap_or(&first) < n - 1 {
        edges.push(n - 1);
    }
    let mut laps = Vec::new();
    let mut number = 0;
    for w in edges.windows(2) {
        let (a, b) = (w[0], w[1]);
        let mut why = Vec::new();
        if method == "none" {
            why.push("not split into laps (no GPS fix and no lap length)".to_string());
        } else if a == first && !on_line {
            why.push("the log starts away from the start point".to_string());
        }
        if blind.contains(&a) || blind.contains(&b) {
            why.push("a boundary falls in a GPS dropout (placed by interpolation)".to_string());
        }
        if method != "none" && !bounds.contains(&b) {
            why.push("the log ends before the lap does".to_string());
        }
        let gaps = (a + 1..=b).filter(|&k| gap[k]).count();
        if gaps > 0 {
            why.push(format!("{gaps} time gap(s) inside (not measured)"));
        }
        let unmeasured = (a..=b).filter(|&k| tel.speed_unmeasured(k)).count();
        if unmeasured > 0 {
            why.push(format!("{unmeasured} row(s) with a placeholder speed"));
        }
        if b > lost_from {
            why.push("after a gap while moving (position on the lap unknown)".into());
        }
        let partial = (!why.is_empty()).then(|| why.join("; "));
        if partial.is_none() {
            number += 1;
        }
        laps.push(Lap {
            number: partial.is_none().then_some(number),
            start_row: a,
            end_row: b,
            start_s: tel.time_s[a],
            end_s: tel.time_s[b],
            distance_m: s[b] - s[a],
            partial,
        });
    }
    if number < 2 && method != "none" {
        notes.push(format!(
            "only {number} complete lap(s) in the log: per-lap figures rest on {}",
            if number == 0 {
                "partial stretches only, which are reported and not scored as laps"
            } else {
                "a single lap"
            }
        ));
    }
    Ok(LapSplit {
        method: method.to_string(),
        complete: number,
        laps,
        notes,
    })
}

#[cfg(test)]
#[path = "laps_tests.rs"]
mod tests;
