//! Throttle strategies: pulse-and-glide profiles and sampled throttle tables.
//!
//! **Pulses** use the published parameterisation: pulse i has a start delay δ_i, a linear
//! ramp of r_i seconds up to level h_i, a hold of b_i seconds, and a linear ramp of r_i down
//! to zero (docs/model.md §9). Pulse i starts δ_i after the end of pulse i − 1 (pulse 1: after
//! the start). A pulse with h_i = 0 is removed. A pulse with δ_i = 0 (i ≥ 2) is **merged**
//! with the one before: the ramp down of pulse i − 1 and the ramp up of pulse i are replaced
//! by one linear ramp of r_i from h_{i−1} to h_i.
//!
//! - `index = "time"`: δ_i in seconds (`delay_s`).
//! - `index = "distance"`: δ_i in metres (`delay_m`): the pulse is triggered when the car
//!   passes that track position (a driver's position cue); its ramps and hold still run in
//!   seconds from the trigger.
//!
//! **Tables** give the throttle at sampled times (`time_s`) or positions (`distance_m`),
//! linear in between and held at the end values.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{check_range, Error, Result};

/// Longest ramp or hold of one pulse [s] (docs/guide.md, "Limits").
pub const MAX_PULSE_PHASE_S: f64 = 3600.0;
/// Most pulses, or table points, of one strategy (docs/guide.md, "Limits").
pub const MAX_STRATEGY_POINTS: usize = 100_000;

/// What a strategy's positions are measured in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Index {
    Time,
    Distance,
}

/// One pulse as stored in a strategy file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PulseSpec {
    /// Start delay after the previous pulse [s] (time-indexed strategies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay_s: Option<f64>,
    /// Start delay after the previous pulse [m] (distance-indexed strategies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay_m: Option<f64>,
    /// Ramp duration, up and down [s].
    pub ramp_s: f64,
    /// Hold duration at the peak [s].
    pub hold_s: f64,
    /// Peak throttle [-], 0–1.
    pub level: f64,
}

/// Sampled throttle table as stored in a strategy file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_s: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance_m: Option<Vec<f64>>,
    pub throttle: Vec<f64>,
}

/// A strategy file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrategyFile {
    pub name: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    pub index: Index,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pulse: Vec<PulseSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<TableSpec>,
}

/// One validated pulse. `delay` is in seconds or metres according to the strategy's index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulse {
    pub delay: f64,
    pub ramp_s: f64,
    pub hold_s: f64,
    pub level: f64,
}

/// A validated strategy.
#[derive(Debug, Clone, PartialEq)]
pub struct Strategy {
    pub name: String,
    pub description: String,
    pub index: Index,
    pub body: StrategyBody,
}

/// The two strategy forms.
#[derive(Debug, Clone, PartialEq)]
pub enum StrategyBody {
    Pulses(Vec<Pulse>),
    /// (axis, throttle); the axis is time [s] or distance [m] per the index.
    Table(Vec<f64>, Vec<f64>),
}

/// A group of merged pulses: breakpoints (local time [s], throttle) from its trigger.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Trigger delay after the previous group [s or m].
    pub delay: f64,
    /// (local time [s], throttle) breakpoints from the trigger.
    pub points: Vec<(f64, f64)>,
}

impl Group {
    fn duration_s(&self) -> f64 {
        self.points.last().map(|p| p.0).unwrap_or(0.0)
    }
}

fn groups(pulses: &[Pulse]) -> Vec<Group> {
    let mut out: Vec<Group> = Vec::new();
    for (k, p) in pulses.iter().filter(|p| p.level > 0.0).enumerate() {
        let merge = k > 0 && p.delay == 0.0;
        if merge {
            if let Some(g) = out.last_mut() {
                // drop the previous ramp-down point, continue from the previous level
                g.points.pop();
                let t = g.duration_s();
                g.points.push((t + p.ramp_s, p.level));
                g.points.push((t + p.ramp_s + p.hold_s, p.level));
                g.points.push((t + 2.0 * p.ramp_s + p.hold_s, 0.0));
                continue;
            }
        }
        out.push(Group {
            delay: p.delay,
            points: vec![
                (0.0, 0.0),
                (p.ramp_s, p.level),
                (p.ramp_s + p.hold_s, p.level),
                (2.0 * p.ramp_s + p.hold_s, 0.0),
            ],
        });
    }
    out
}

impl Strategy {
    /// Loads a strategy TOML file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = crate::io::read_text(path)?;
        Self::from_toml_str(path, &text)
    }

    /// Parses a strategy TOML document; `path` names it in errors.
    pub fn from_toml_str(path: &Path, text: &str) -> Result<Self> {
        let f: StrategyFile = crate::io::parse_toml(
            path,
            text,
            "a strategy (`name`, `index` and `[[pulse]]` entries or a `[table]`)",
        )?;
        Self::from_spec(f, &path.display().to_string())
    }

    /// Validates a parsed strategy file.
    pub fn from_spec(f: StrategyFile, ctx: &str) -> Result<Self> {
        let points = f.pulse.len() + f.table.as_ref().map_or(0, |t| t.throttle.len());
        if points > MAX_STRATEGY_POINTS {
            return Err(Error::TooLarge {
                context: ctx.into(),
                what: "pulses and table points".into(),
                size: points as f64,
                limit: MAX_STRATEGY_POINTS,
                hint: String::new(),
            });
        }
        let body = match (&f.table, f.pulse.is_empty()) {
            (Some(_), false) => {
                return Err(Error::Parse {
                    path: ctx.into(),
                    message: "give either `[[pulse]]` entries or a `[table]`, not both".into(),
                })
            }
            (None, true) => {
                return Err(Error::Parse {
                    path: ctx.into(),
                    message: "no throttle: expected `[[pulse]]` entries or a `[table]`".into(),
                })
            }
            (Some(t), true) => {
                let (axis, key) = match f.index {
                    Index::Time => (&t.time_s, "table.time_s"),
                    Index::Distance => (&t.distance_m, "table.distance_m"),
                };
                let other = match f.index {
                    Index::Time => t.distance_m.is_some().then_some("table.distance_m"),
                    Index::Distance => t.time_s.is_some().then_some("table.time_s"),
                };
                if let Some(o) = other {
                    return Err(Error::Parse {
                        path: ctx.into(),
                        message: format!("key `{o}` does not match `index = \"{:?}\"`", f.index)
                            .to_lowercase(),
                    });
                }
                let axis = axis.clone().ok_or_else(|| Error::Parse {
                    path: ctx.into(),
                    message: format!("missing key `{key}`"),
                })?;
                crate::table::check_axis(ctx, key, &axis)?;
                let (lo, hi) = match f.index {
                    Index::Time => (-86_400.0, 86_400.0),
                    Index::Distance => (-2e6, 2e6),
                };
                for (i, &x) in axis.iter().enumerate() {
                    check_range(ctx, &format!("{key}[{i}]"), x, lo, hi)?;
                }
                if axis.len() != t.throttle.len() {
                    return Err(Error::InvalidTable {
                        context: ctx.into(),
                        message: format!(
                            "`{key}` has {} values but `table.throttle` has {}",
                            axis.len(),
                            t.throttle.len()
                        ),
                    });
                }
                for (i, &h) in t.throttle.iter().enumerate() {
                    if !(0.0..=1.0).contains(&h) {
                        return Err(Error::param(
                            ctx,
                            format!("table.throttle[{i}]"),
                            h,
                            "expected a throttle in [0, 1]",
                        ));
                    }
                }
                StrategyBody::Table(axis, t.throttle.clone())
            }
            (None, false) => {
                let mut pulses = Vec::with_capacity(f.pulse.len());
                for (i, p) in f.pulse.iter().enumerate() {
                    let key = |k: &str| format!("pulse[{i}].{k}");
                    let delay = match (f.index, p.delay_s, p.delay_m) {
                        (Index::Time, Some(d), None) => d,
                        (Index::Distance, None, Some(d)) => d,
                        (Index::Time, _, _) => {
                            return Err(Error::Parse {
                                path: ctx.into(),
                                message: format!(
                                    "`{}`: a time-indexed pulse needs `delay_s` (and no `delay_m`)",
                                    key("delay_s")
                                ),
                            })
                        }
                        (Index::Distance, _, _) => {
                            return Err(Error::Parse {
                                path: ctx.into(),
                                message: format!(
                                "`{}`: a distance-indexed pulse needs `delay_m` (and no `delay_s`)",
                                key("delay_m")
                            ),
                            })
                        }
                    };
                    let dk = if f.index == Index::Time {
                        "delay_s"
                    } else {
                        "delay_m"
                    };
                    // ranges (docs/guide.md, "Limits"): a run of up to a day, a track of up
                    // to 2000 km
                    let max_delay = if f.index == Index::Time {
                        86_400.0
                    } else {
                        2e6
                    };
                    check_range(ctx, &key(dk), delay, 0.0, max_delay)?;
                    check_range(ctx, &key("ramp_s"), p.ramp_s, 0.0, MAX_PULSE_PHASE_S)?;
                    check_range(ctx, &key("hold_s"), p.hold_s, 0.0, MAX_PULSE_PHASE_S)?;
                    check_range(ctx, &key("level"), p.level, 0.0, 1.0)?;
                    pulses.push(Pulse {
                        delay,
                        ramp_s: p.ramp_s,
                        hold_s: p.hold_s,
                        level: p.level,
                    });
                }
                StrategyBody::Pulses(pulses)
            }
        };
        Ok(Strategy {
            name: f.name,
            description: f.description,
            index: f.index,
            body,
        })
    }

    /// Builds a pulse strategy directly (used by the optimisers).
    pub fn pulses(name: &str, index: Index, pulses: Vec<Pulse>) -> Self {
        Strategy {
            name: name.into(),
            description: String::new(),
            index,
            body: StrategyBody::Pulses(pulses),
        }
    }

    /// The strategy as a file structure, ready to write as TOML.
    pub fn to_spec(&self) -> StrategyFile {
        let (pulse, table) = match &self.body {
            StrategyBody::Pulses(ps) => (
                ps.iter()
                    .map(|p| PulseSpec {
                        delay_s: (self.index == Index::Time).then_some(p.delay),
                        delay_m: (self.index == Index::Distance).then_some(p.delay),
                        ramp_s: p.ramp_s,
                        hold_s: p.hold_s,
                        level: p.level,
                    })
                    .collect(),
                None,
            ),
            StrategyBody::Table(x, h) => (
                Vec::new(),
                Some(TableSpec {
                    time_s: (self.index == Index::Time).then(|| x.clone()),
                    distance_m: (self.index == Index::Distance).then(|| x.clone()),
                    throttle: h.clone(),
                }),
            ),
        };
        StrategyFile {
            name: self.name.clone(),
            description: self.description.clone(),
            index: self.index,
            pulse,
            table,
        }
    }

    /// TOML text of the strategy.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(&self.to_spec()).map_err(|e| Error::Parse {
            path: self.name.clone().into(),
            message: format!("cannot serialise: {e}"),
        })
    }

    /// Compiles the strategy into a plan the simulation can run.
    pub fn plan(&self) -> ThrottlePlan {
        match (&self.body, self.index) {
            (StrategyBody::Pulses(ps), Index::Time) => {
                let mut pts: Vec<(f64, f64)> = vec![(0.0, 0.0)];
                let mut t_end = 0.0;
                for g in groups(ps) {
                    let t0 = t_end + g.delay;
                    for &(t, h) in &g.points {
                        pts.push((t0 + t, h));
                    }
                    t_end = t0 + g.duration_s();
                }
                ThrottlePlan::TimePoints(pts)
            }
            (StrategyBody::Pulses(ps), Index::Distance) => ThrottlePlan::DistancePulses(groups(ps)),
            (StrategyBody::Table(x, h), Index::Time) => {
                ThrottlePlan::TimePoints(x.iter().copied().zip(h.iter().copied()).collect())
            }
            (StrategyBody::Table(x, h), Index::Distance) => {
                ThrottlePlan::DistancePoints(x.iter().copied().zip(h.iter().copied()).collect())
            }
        }
    }
}

/// A strategy compiled for the simulation.
#[derive(Debug, Clone, PartialEq)]
pub enum ThrottlePlan {
    /// Piecewise-linear throttle over time; equal times give a step.
    TimePoints(Vec<(f64, f64)>),
    /// Piecewise-linear throttle over distance.
    DistancePoints(Vec<(f64, f64)>),
    /// Pulse groups triggered at track positions.
    DistancePulses(Vec<Group>),
}

/// The throttle over one integration step: linear in time or in distance, plus the time and
/// distance at which the step must end because the throttle's slope changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    axis: Index,
    x0: f64,
    x1: f64,
    h0: f64,
    h1: f64,
    /// Latest end time of a step in this segment [s].
    pub t_end: f64,
    /// Latest end distance of a step in this segment [m].
    pub s_end: f64,
}

impl Segment {
    fn constant(h: f64) -> Self {
        Segment {
            axis: Index::Time,
            x0: 0.0,
            x1: 1.0,
            h0: h,
            h1: h,
            t_end: f64::INFINITY,
            s_end: f64::INFINITY,
        }
    }

    /// A throttle held at `h` until time `t_end` [s] or position `s_end` [m], whichever
    /// comes first (a closed-loop decision: [`crate::sim::closed_loop`]).
    pub fn hold(h: f64, t_end: f64, s_end: f64) -> Self {
        Segment {
            t_end,
            s_end,
            ..Segment::constant(h)
        }
    }

    /// The same segment with its positions mapped by `f` (a monotone map between two
    /// distance axes, e.g. from the track's centreline to the driven line): the distance
    /// ends of a distance-axis ramp and `s_end`.
    pub fn map_distance(self, f: impl Fn(f64) -> f64) -> Self {
        let (x0, x1) = if self.axis == Index::Distance {
            (f(self.x0), f(self.x1))
        } else {
            (self.x0, self.x1)
        };
        Segment {
            x0,
            x1,
            s_end: if self.s_end.is_finite() {
                f(self.s_end)
            } else {
                self.s_end
            },
            ..self
        }
    }

    /// Throttle at time `t` / position `s` inside the segment.
    #[inline]
    pub fn throttle(&self, t: f64, s: f64) -> f64 {
        let x = if self.axis == Index::Time { t } else { s };
        if self.x1 <= self.x0 {
            return self.h1;
        }
        let u = ((x - self.x0) / (self.x1 - self.x0)).clamp(0.0, 1.0);
        self.h0 + u * (self.h1 - self.h0)
    }
}

/// Locates the linear piece of `pts` that holds `x` (right-continuous: at a step the later
/// value wins). Returns (segment index or None beyond the ends).
fn piece(pts: &[(f64, f64)], x: f64, cursor: &mut usize) -> Option<usize> {
    if pts.len() < 2 || x < pts[0].0 {
        return None;
    }
    if *cursor >= pts.len() - 1 || pts[*cursor].0 > x {
        *cursor = 0;
    }
    while *cursor < pts.len() - 1 && pts[*cursor + 1].0 <= x {
        *cursor += 1;
    }
    (*cursor < pts.len() - 1).then_some(*cursor)
}

/// Runs a [`ThrottlePlan`] through a simulation, keeping the trigger state of distance pulses.
#[derive(Debug, Clone)]
pub struct ThrottleRunner<'a> {
    plan: &'a ThrottlePlan,
    cursor: usize,
    /// Distance pulses: index of the current group, and its trigger time once triggered.
    group: usize,
    trigger_s: f64,
    started_t: Option<f64>,
}

impl<'a> ThrottleRunner<'a> {
    pub fn new(plan: &'a ThrottlePlan) -> Self {
        let trigger_s = match plan {
            ThrottlePlan::DistancePulses(g) => g.first().map(|g| g.delay).unwrap_or(f64::INFINITY),
            _ => 0.0,
        };
        ThrottleRunner {
            plan,
            cursor: 0,
            group: 0,
            trigger_s,
            started_t: None,
        }
    }

    /// The throttle segment in force at (t, s). For distance pulses this also fires the
    /// trigger when `s` has reached it (within `tol_m`).
    pub fn segment(&mut self, t: f64, s: f64, tol_m: f64) -> Segment {
        match self.plan {
            ThrottlePlan::TimePoints(pts) | ThrottlePlan::DistancePoints(pts) => {
                let axis = if matches!(self.plan, ThrottlePlan::TimePoints(_)) {
                    Index::Time
                } else {
                    Index::Distance
                };
                let x = if axis == Index::Time { t } else { s };
                match piece(pts, x, &mut self.cursor) {
                    Some(i) => {
                        let (x0, h0) = pts[i];
                        let (x1, h1) = pts[i + 1];
                        let (t_end, s_end) = if axis == Index::Time {
                            (x1, f64::INFINITY)
                        } else {
                            (f64::INFINITY, x1)
                        };
                        Segment {
                            axis,
                            x0,
                            x1,
                            h0,
                            h1,
                            t_end,
                            s_end,
                        }
                    }
                    None => {
                        let h = if x < pts[0].0 {
                            pts[0].1
                        } else {
                            pts[pts.len() - 1].1
                        };
                        let mut seg = Segment::constant(h);
                        if x < pts[0].0 {
                            if axis == Index::Time {
                                seg.t_end = pts[0].0;
                            } else {
                                seg.s_end = pts[0].0;
                            }
                        }
                        seg
                    }
                }
            }
            ThrottlePlan::DistancePulses(groups) => loop {
                let Some(g) = groups.get(self.group) else {
                    return Segment::constant(0.0);
                };
                match self.started_t {
                    None => {
                        if s + tol_m >= self.trigger_s {
                            self.started_t = Some(t);
                            self.cursor = 0;
                            continue;
                        }
                        let mut seg = Segment::constant(0.0);
                        seg.s_end = self.trigger_s;
                        return seg;
                    }
                    Some(t0) => {
                        let local = t - t0;
                        match piece(&g.points, local, &mut self.cursor) {
                            Some(i) => {
                                let (x0, h0) = g.points[i];
                                let (x1, h1) = g.points[i + 1];
                                return Segment {
                                    axis: Index::Time,
                                    x0: t0 + x0,
                                    x1: t0 + x1,
                                    h0,
                                    h1,
                                    t_end: t0 + x1,
                                    s_end: f64::INFINITY,
                                };
                            }
                            None => {
                                // group finished here: arm the next trigger from this position
                                self.group += 1;
                                self.started_t = None;
                                self.trigger_s =
                                    s + groups.get(self.group).map(|g| g.delay).unwrap_or(0.0);
                                continue;
                            }
                        }
                    }
                }
            },
        }
    }

    /// Whether the throttle can still become positive while the car stands still at (t, s).
    pub fn can_move_from_rest(&self, t: f64, s: f64) -> bool {
        match self.plan {
            ThrottlePlan::TimePoints(pts) => pts.iter().any(|&(x, h)| x >= t && h > 0.0),
            ThrottlePlan::DistancePoints(pts) => {
                let mut c = 0;
                let h = match piece(pts, s, &mut c) {
                    Some(i) => {
                        let (x0, h0) = pts[i];
                        let (x1, h1) = pts[i + 1];
                        if x1 > x0 {
                            h0 + (s - x0) / (x1 - x0) * (h1 - h0)
                        } else {
                            h1
                        }
                    }
                    None => {
                        if s < pts[0].0 {
                            pts[0].1
                        } else {
                            pts[pts.len() - 1].1
                        }
                    }
                };
                h > 0.0
            }
            ThrottlePlan::DistancePulses(groups) => match self.started_t {
                Some(_) => self.group < groups.len(),
                None => self.group < groups.len() && s + 1e-6 >= self.trigger_s,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run_time(plan: &ThrottlePlan, t: f64) -> f64 {
        let mut r = ThrottleRunner::new(plan);
        r.segment(t, 0.0, 1e-6).throttle(t, 0.0)
    }

    #[test]
    fn pulse_shape_has_linear_ramps() {
        let s = Strategy::pulses(
            "t",
            Index::Time,
            vec![Pulse {
                delay: 2.0,
                ramp_s: 4.0,
                hold_s: 3.0,
                level: 0.8,
            }],
        );
        let p = s.plan();
        assert_eq!(run_time(&p, 1.0), 0.0);
        assert!((run_time(&p, 4.0) - 0.4).abs() < 1e-12);
        assert!((run_time(&p, 7.0) - 0.8).abs() < 1e-12);
        assert!((run_time(&p, 11.0) - 0.4).abs() < 1e-12);
        assert_eq!(run_time(&p, 14.0), 0.0);
    }

    #[test]
    fn zero_delay_merges_and_zero_level_is_removed() {
        let s = Strategy::pulses(
            "t",
            Index::Time,
            vec![
                Pulse {
                    delay: 0.0,
                    ramp_s: 2.0,
                    hold_s: 2.0,
                    level: 1.0,
                },
                Pulse {
                    delay: 5.0,
                    ramp_s: 1.0,
                    hold_s: 1.0,
                    level: 0.0,
                },
                Pulse {
                    delay: 0.0,
                    ramp_s: 2.0,
                    hold_s: 2.0,
                    level: 0.5,
                },
            ],
        );
        let p = s.plan();
        // 0–2 ramp to 1.0, hold to 4, merged ramp 1.0 → 0.5 over 2 s, hold to 8, down by 10
        assert!((run_time(&p, 5.0) - 0.75).abs() < 1e-12);
        assert!((run_time(&p, 7.0) - 0.5).abs() < 1e-12);
        assert!((run_time(&p, 9.0) - 0.25).abs() < 1e-12);
        assert_eq!(run_time(&p, 10.5), 0.0);
    }

    #[test]
    fn zero_ramp_is_a_step_and_right_continuous() {
        let s = Strategy::pulses(
            "t",
            Index::Time,
            vec![Pulse {
                delay: 1.0,
                ramp_s: 0.0,
                hold_s: 2.0,
                level: 0.6,
            }],
        );
        let p = s.plan();
        assert_eq!(run_time(&p, 0.999), 0.0);
        assert_eq!(run_time(&p, 1.0), 0.6);
        assert_eq!(run_time(&p, 3.0), 0.0);
    }

    #[test]
    fn distance_pulse_waits_for_its_position() {
        let s = Strategy::pulses(
            "t",
            Index::Distance,
            vec![Pulse {
                delay: 50.0,
                ramp_s: 1.0,
                hold_s: 1.0,
                level: 0.5,
            }],
        );
        let p = s.plan();
        let mut r = ThrottleRunner::new(&p);
        let seg = r.segment(0.0, 10.0, 1e-6);
        assert_eq!(seg.throttle(0.0, 10.0), 0.0);
        assert_eq!(seg.s_end, 50.0);
        let seg = r.segment(7.0, 50.0, 1e-6);
        assert!((seg.throttle(7.5, 55.0) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn bad_strategy_keys_are_named() {
        let e = Strategy::from_toml_str(
            Path::new("s.toml"),
            "name='x'\nindex='time'\n[[pulse]]\ndelay_s=1\nramp_s=1\nhold_s=1\nlevel=1.5\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("pulse[0].level") && e.contains("s.toml"), "{e}");
        let e = Strategy::from_toml_str(Path::new("s.toml"), "name='x'\nindex='time'\nspeed=3\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 3") && e.contains("unknown field `speed`"),
            "{e}"
        );
    }
}
