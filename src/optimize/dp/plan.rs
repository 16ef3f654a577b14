//! The DP path as a plan the twin drives: a distance-indexed throttle table.
//!
//! The path holds one throttle per stage. The table keeps it constant over the stage and
//! changes it over ±1 cm around each stage boundary where it changes (a table's axis must
//! increase strictly), so that `simulate --strategy` drives, position by position, the
//! controls the DP chose. Runs of equal throttle (long coasts) need no points.
//!
//! A stop sits on the grid node nearest to it, up to Δs/2 from where the twin stops. The
//! throttle change at a stop node is moved to the stop's true position, so that the car,
//! started again from rest there, drives the DP's launch at once instead of the
//! approach's coast (and stalling).

use crate::sim::forward::simulate_plan;
use crate::sim::{SimOptions, Summary};
use crate::strategy::{Index, Strategy, StrategyBody};
use crate::track::Track;
use crate::vehicle::SemCar;

use super::solve::Path;

/// Half-width of the throttle change at a stage boundary [m].
const EDGE_M: f64 = 0.01;

/// The path's throttle as a distance-indexed table strategy named `name`; `stops` are the
/// (grid node, true position [m]) of the run's stops.
pub fn path_strategy(path: &Path, name: &str, stops: &[(usize, f64)]) -> Strategy {
    let mut x: Vec<f64> = Vec::new();
    let mut h: Vec<f64> = Vec::new();
    let mut current: Option<f64> = None;
    let edge = EDGE_M.min(0.25 * path_ds(path));
    for (k, st) in path.stages.iter().enumerate() {
        let level = st.control.throttle();
        match current {
            None => {
                x.push(st.s0_m);
                h.push(level);
            }
            Some(prev) if prev != level => {
                let at_stop = stops
                    .iter()
                    .find(|(node, _)| *node == k)
                    .map(|&(_, s)| s)
                    .filter(|&s| x.last().is_none_or(|&l| s - 2.0 * edge > l));
                let (a, b) = match at_stop {
                    // the launch holds from the stop itself
                    Some(s) => (s - 2.0 * edge, s),
                    None => (st.s0_m - edge, st.s0_m + edge),
                };
                x.push(a);
                h.push(prev);
                x.push(b);
                h.push(level);
            }
            _ => {}
        }
        current = Some(level);
    }
    if let (Some(last), Some(level)) = (path.stages.last(), current) {
        let end = last.s0_m + path_ds(path);
        if x.last().is_none_or(|&l| end > l) {
            x.push(end);
            h.push(level);
        }
    }
    if x.len() < 2 {
        // a one-stage path: a table needs two points
        let end = x.first().copied().unwrap_or(0.0) + path_ds(path).max(1.0);
        x.push(end);
        h.push(h.first().copied().unwrap_or(0.0));
    }
    Strategy {
        name: name.into(),
        description: String::new(),
        index: Index::Distance,
        body: StrategyBody::Table(x, h),
    }
}

fn path_ds(path: &Path) -> f64 {
    match path.stages.as_slice() {
        [a, b, ..] => b.s0_m - a.s0_m,
        _ => 1.0,
    }
}

/// The strategy run forward by the twin, to the line, as `simulate` runs it.
pub fn resimulate(car: &SemCar, track: &Track, strategy: &Strategy, opts: &SimOptions) -> Summary {
    simulate_plan(car, track, &strategy.plan(), &strategy.name, opts).0
}
