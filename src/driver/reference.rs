//! What a driver follows: a timetable of position and speed against time, its stops, and the
//! speed cap of each stretch (docs/model.md §13.2).
//!
//! - **From a drive cycle**: the cycle is the timetable. Its stops are the runs of samples at
//!   standstill (arrival = first zero sample, departure = last); the first one is the start
//!   and the last one the end of the trip. Between two stops the cap is the cycle's highest
//!   speed on that stretch (the bus may drive at the stretch's top speed to catch up, never
//!   faster).
//! - **From a route** (legs with speed limits, stops with dwell times): the timetable is the
//!   fastest profile within the limits at the route's nominal acceleration and deceleration
//!   (a forward and a backward pass over a 1 m grid), with the dwells inserted; the caps are
//!   the speed limits.
//!
//! Positions in the timetable are the trapezoid integral of the speed, s(t) = ∫v dt with v
//! linear between samples, which is what the simulation integrates.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{check_range, Error, Result};
use crate::sim::backward::SpeedTrace;

/// Built-in drive cycles: (name, CSV text) (tracks/cycles/README.md).
pub const CYCLES: &[(&str, &str)] = &[
    (
        "wltc3-low",
        include_str!("../../tracks/cycles/wltc3-low.csv"),
    ),
    ("udds", include_str!("../../tracks/cycles/udds.csv")),
];

/// The default cycle of the bus problem: the WLTC class 3 low phase ("WLTP-LOW").
pub const DEFAULT_CYCLE: &str = "wltc3-low";

/// A built-in cycle by name.
pub fn builtin_cycle(name: &str) -> Result<SpeedTrace> {
    let (_, text) =
        CYCLES
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| Error::UnknownPreset {
                kind: "cycle".into(),
                name: name.into(),
                known: CYCLES.iter().map(|c| c.0).collect::<Vec<_>>().join(", "),
            })?;
    let mut t = SpeedTrace::from_csv_str(Path::new(&format!("preset:{name}.csv")), text)?;
    t.name = name.into();
    Ok(t)
}

/// One stop of the timetable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stop {
    /// Position [m].
    pub position_m: f64,
    /// Scheduled arrival [s].
    pub arrive_s: f64,
    /// Scheduled departure [s].
    pub depart_s: f64,
}

/// A timetable to follow.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    pub name: String,
    time_s: Vec<f64>,
    speed_mps: Vec<f64>,
    distance_m: Vec<f64>,
    /// Stops in order of position; the first is the start, the last the end.
    pub stops: Vec<Stop>,
    /// Speed caps: (start position [m], cap [m/s]), in order, the first at 0.
    caps: Vec<(f64, f64)>,
}

/// A point of the timetable.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RefPoint {
    pub distance_m: f64,
    pub speed_mps: f64,
    pub accel_mps2: f64,
}

impl Reference {
    /// The timetable of a drive cycle (module docs).
    pub fn from_cycle(trace: &SpeedTrace) -> Result<Self> {
        let n = trace.time_s.len();
        if n < 2 {
            return Err(Error::Simulation(format!(
                "cycle `{}` needs at least 2 samples",
                trace.name
            )));
        }
        let distance_m = trace.distance_m();
        let zero = |i: usize| trace.speed_mps[i] <= 1e-9;
        let mut stops = Vec::new();
        let mut i = 0;
        while i < n {
            if zero(i) || i == 0 || i == n - 1 {
                let start = i;
                while i + 1 < n && zero(i + 1) && zero(i) {
                    i += 1;
                }
                stops.push(Stop {
                    position_m: distance_m[start],
                    arrive_s: trace.time_s[start],
                    depart_s: trace.time_s[i],
                });
            }
            i += 1;
        }
        // the cap of a stretch is its top speed
        let mut caps = Vec::with_capacity(stops.len());
        for w in stops.windows(2) {
            let top = (0..n)
                .filter(|&k| trace.time_s[k] >= w[0].depart_s && trace.time_s[k] <= w[1].arrive_s)
                .map(|k| trace.speed_mps[k])
                .fold(0.0, f64::max);
            caps.push((w[0].position_m, top));
        }
        if caps.is_empty() {
            caps.push((0.0, 0.0));
        }
        Ok(Reference {
            name: trace.name.clone(),
            time_s: trace.time_s.iter().map(|t| t - trace.time_s[0]).collect(),
            speed_mps: trace.speed_mps.clone(),
            distance_m,
            stops: stops
                .into_iter()
                .map(|s| Stop {
                    arrive_s: s.arrive_s - trace.time_s[0],
                    depart_s: s.depart_s - trace.time_s[0],
                    ..s
                })
                .collect(),
            caps,
        })
    }

    /// The timetable of a route (module docs).
    pub fn from_route(route: &Route) -> Result<Self> {
        route.validate()?;
        let total: f64 = route.leg.iter().map(|l| l.length_m).sum();
        let cells = total.round().max(1.0) as usize;
        let ds = total / cells as f64;
        let mut ends = Vec::with_capacity(route.leg.len());
        let mut acc = 0.0;
        for l in &route.leg {
            acc += l.length_m;
            ends.push(acc);
        }
        let leg_at = |s: f64| {
            ends.iter()
                .position(|&e| s < e - 1e-9)
                .unwrap_or(ends.len() - 1)
        };
        let s_grid: Vec<f64> = (0..=cells).map(|k| k as f64 * ds).collect();
        // caps on the grid: a node at a leg boundary takes the lower of the two limits, and
        // is a stop (v = 0) when the leg ends there with a stop
        let mut v: Vec<f64> = s_grid
            .iter()
            .map(|&s| route.leg[leg_at(s)].speed_limit_kmh / 3.6)
            .collect();
        let mut is_stop = vec![false; cells + 1];
        is_stop[0] = true;
        for (j, l) in route.leg.iter().enumerate() {
            let k = ((ends[j] / ds).round() as usize).min(cells);
            if l.stop || j + 1 == route.leg.len() {
                is_stop[k] = true;
            } else {
                v[k] = v[k].min(l.speed_limit_kmh / 3.6);
            }
        }
        for k in 0..=cells {
            if is_stop[k] {
                v[k] = 0.0;
            }
        }
        let (a, b) = (route.nominal_accel_mps2, route.nominal_decel_mps2);
        for k in 1..=cells {
            v[k] = v[k].min((v[k - 1] * v[k - 1] + 2.0 * a * ds).sqrt());
        }
        for k in (0..cells).rev() {
            v[k] = v[k].min((v[k + 1] * v[k + 1] + 2.0 * b * ds).sqrt());
        }
        // time along the grid, with the dwells inserted as a second sample at the same place
        let (mut time_s, mut speed_mps, mut distance_m) = (vec![0.0], vec![0.0], vec![0.0]);
        let mut stops = vec![Stop {
            position_m: 0.0,
            arrive_s: 0.0,
            depart_s: route.initial_dwell_s,
        }];
        let mut t = route.initial_dwell_s;
        if t > 0.0 {
            time_s.push(t);
            speed_mps.push(0.0);
            distance_m.push(0.0);
        }
        let mut leg = 0;
        for k in 1..=cells {
            t += 2.0 * ds / (v[k - 1] + v[k]);
            time_s.push(t);
            speed_mps.push(v[k]);
            distance_m.push(s_grid[k]);
            if is_stop[k] {
                while leg < route.leg.len() && ends[leg] < s_grid[k] - 0.5 * ds {
                    leg += 1;
                }
                let dwell = if k == cells {
                    0.0
                } else {
                    route.leg[leg.min(route.leg.len() - 1)].dwell_s
                };
                stops.push(Stop {
                    position_m: s_grid[k],
                    arrive_s: t,
                    depart_s: t + dwell,
                });
                if dwell > 0.0 {
                    t += dwell;
                    time_s.push(t);
                    speed_mps.push(0.0);
                    distance_m.push(s_grid[k]);
                }
            }
        }
        let mut caps = Vec::with_capacity(route.leg.len());
        let mut start = 0.0;
        for l in &route.leg {
            caps.push((start, l.speed_limit_kmh / 3.6));
            start += l.length_m;
        }
        Ok(Reference {
            name: route.name.clone(),
            time_s,
            speed_mps,
            distance_m,
            stops,
            caps,
        })
    }

    /// Duration of the timetable [s].
    pub fn duration_s(&self) -> f64 {
        self.time_s.last().copied().unwrap_or(0.0)
    }

    /// Length of the trip [m].
    pub fn total_distance_m(&self) -> f64 {
        self.distance_m.last().copied().unwrap_or(0.0)
    }

    /// The timetable as a speed trace (for backward mode).
    pub fn speed_trace(&self) -> SpeedTrace {
        SpeedTrace {
            name: self.name.clone(),
            time_s: self.time_s.clone(),
            speed_mps: self.speed_mps.clone(),
            elevation_m: None,
        }
    }

    /// Index of the sample interval holding `t`, starting the search at `hint`.
    fn interval(&self, t: f64, hint: usize) -> usize {
        let n = self.time_s.len();
        let mut k = hint.min(n - 2);
        while k > 0 && self.time_s[k] > t {
            k -= 1;
        }
        while k + 2 < n && self.time_s[k + 1] <= t {
            k += 1;
        }
        k
    }

    /// Position, speed and acceleration of the timetable at time `t` (held at the ends);
    /// `hint` is the interval of the last call (updated), for a search in O(1).
    pub fn at(&self, t: f64, hint: &mut usize) -> RefPoint {
        if t >= self.duration_s() {
            return RefPoint {
                distance_m: self.total_distance_m(),
                speed_mps: *self.speed_mps.last().unwrap_or(&0.0),
                accel_mps2: 0.0,
            };
        }
        let k = self.interval(t.max(0.0), *hint);
        *hint = k;
        let dt = self.time_s[k + 1] - self.time_s[k];
        let a = (self.speed_mps[k + 1] - self.speed_mps[k]) / dt;
        let tau = (t.max(0.0) - self.time_s[k]).clamp(0.0, dt);
        RefPoint {
            distance_m: self.distance_m[k] + self.speed_mps[k] * tau + 0.5 * a * tau * tau,
            speed_mps: self.speed_mps[k] + a * tau,
            accel_mps2: a,
        }
    }

    /// Speed cap at position `s` [m/s].
    pub fn cap_mps(&self, s: f64) -> f64 {
        let k = self.caps.partition_point(|c| c.0 <= s + 1e-9);
        self.caps[k.saturating_sub(1)].1
    }

    /// The next cap change ahead of `s`, before `until_m`: (position, cap).
    pub fn next_cap_change(&self, s: f64, until_m: f64) -> Option<(f64, f64)> {
        self.caps
            .iter()
            .find(|c| c.0 > s + 1e-9 && c.0 < until_m - 1e-9)
            .copied()
    }
}

fn default_true() -> bool {
    true
}

/// One leg of a route: a stretch with one speed limit, ending at a stop unless `stop = false`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Leg {
    /// Length [m].
    pub length_m: f64,
    /// Speed limit [km/h].
    pub speed_limit_kmh: f64,
    /// Whether the leg ends at a stop (default true; the last leg always does).
    #[serde(default = "default_true")]
    pub stop: bool,
    /// Dwell at the stop at the end [s] (default 0).
    #[serde(default)]
    pub dwell_s: f64,
}

/// A route file: legs with speed limits and stops.
///
/// ```toml
/// kind = "route"
/// name = "line-7"
/// nominal_accel_mps2 = 1.0      # how the timetable is built
/// nominal_decel_mps2 = 1.0
/// initial_dwell_s = 5.0         # at the first stop (default 0)
/// [[leg]]
/// length_m = 300.0
/// speed_limit_kmh = 30.0
/// stop = false                  # the limit changes here; no stop
/// [[leg]]
/// length_m = 600.0
/// speed_limit_kmh = 50.0
/// dwell_s = 20.0
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Route {
    /// File kind tag, `"route"` (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    pub name: String,
    /// Acceleration of the timetable [m/s²].
    pub nominal_accel_mps2: f64,
    /// Deceleration of the timetable [m/s²].
    pub nominal_decel_mps2: f64,
    /// Dwell at the first stop [s] (default 0).
    #[serde(default)]
    pub initial_dwell_s: f64,
    pub leg: Vec<Leg>,
}

impl Route {
    /// Reads a route file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = crate::io::read_text(path)?;
        let r: Route = crate::io::parse_toml(
            path,
            &text,
            "a route (`name`, `nominal_accel_mps2`, `nominal_decel_mps2` and `[[leg]]` entries)",
        )?;
        r.validate_in(&path.display().to_string())?;
        Ok(r)
    }

    fn validate(&self) -> Result<()> {
        self.validate_in(&self.name)
    }

    fn validate_in(&self, c: &str) -> Result<()> {
        if let Some(k) = &self.kind {
            if k != "route" {
                return Err(Error::Parse {
                    path: c.into(),
                    message: format!("key `kind` = \"{k}\": expected \"route\" for this file"),
                });
            }
        }
        check_range(c, "nominal_accel_mps2", self.nominal_accel_mps2, 0.05, 5.0)?;
        check_range(c, "nominal_decel_mps2", self.nominal_decel_mps2, 0.05, 8.0)?;
        check_range(c, "initial_dwell_s", self.initial_dwell_s, 0.0, 3600.0)?;
        if self.leg.is_empty() {
            return Err(Error::Parse {
                path: c.into(),
                message: "no `[[leg]]` entries: expected at least one leg".into(),
            });
        }
        for (i, l) in self.leg.iter().enumerate() {
            let lc = format!("{c} [[leg]] {}", i + 1);
            check_range(&lc, "length_m", l.length_m, 1.0, 1e6)?;
            check_range(&lc, "speed_limit_kmh", l.speed_limit_kmh, 1.0, 200.0)?;
            check_range(&lc, "dwell_s", l.dwell_s, 0.0, 3600.0)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wltc_low_has_its_published_length_and_stops() {
        let r = Reference::from_cycle(&builtin_cycle("wltc3-low").unwrap()).unwrap();
        assert_eq!(r.duration_s(), 589.0);
        // 3.095 km by the rectangle sum; the trapezoid gives the same here (the ends are 0)
        assert!(
            (r.total_distance_m() - 3094.53).abs() < 0.01,
            "{}",
            r.total_distance_m()
        );
        let first = r.stops[0];
        assert_eq!((first.position_m, first.arrive_s), (0.0, 0.0));
        assert!(first.depart_s > 0.0);
        let last = r.stops.last().unwrap();
        assert!((last.position_m - r.total_distance_m()).abs() < 1e-9);
        assert!(r.stops.len() >= 5, "{}", r.stops.len());
        let mut hint = 0;
        let p = r.at(300.0, &mut hint);
        assert!(p.distance_m > 0.0 && p.distance_m < r.total_distance_m());
    }

    #[test]
    fn route_timetable_respects_limits_and_dwells() {
        let route = Route {
            kind: None,
            name: "t".into(),
            nominal_accel_mps2: 1.0,
            nominal_decel_mps2: 1.0,
            initial_dwell_s: 5.0,
            leg: vec![
                Leg {
                    length_m: 300.0,
                    speed_limit_kmh: 36.0,
                    stop: false,
                    dwell_s: 0.0,
                },
                Leg {
                    length_m: 500.0,
                    speed_limit_kmh: 54.0,
                    stop: true,
                    dwell_s: 20.0,
                },
                Leg {
                    length_m: 200.0,
                    speed_limit_kmh: 36.0,
                    stop: true,
                    dwell_s: 0.0,
                },
            ],
        };
        let r = Reference::from_route(&route).unwrap();
        assert_eq!(r.stops.len(), 3);
        assert!((r.total_distance_m() - 1000.0).abs() < 1e-9);
        assert!((r.stops[1].position_m - 800.0).abs() < 1e-9);
        assert!((r.stops[1].depart_s - r.stops[1].arrive_s - 20.0).abs() < 1e-9);
        assert_eq!(r.cap_mps(100.0), 10.0);
        assert_eq!(r.cap_mps(400.0), 15.0);
        let tr = r.speed_trace();
        assert!(tr.speed_mps.iter().all(|&v| v <= 15.0 + 1e-9));
        // after the 5 s dwell, 1 m/s² from rest: 10 m/s and 50 m after 10 s
        let mut hint = 0;
        let p = r.at(5.0 + 10.0, &mut hint);
        assert!((p.speed_mps - 10.0).abs() < 0.05, "{p:?}");
        assert!((p.distance_m - 50.0).abs() < 0.5, "{p:?}");
    }
}
