//! Backward recursion over the distance × speed grid, the Lagrange multiplier on the run
//! time, and the forward pass that reads the optimal path off the value function.
//!
//! ```text
//! V_K(v, m) = 0
//! V_k(v, m) = min_u [ ΔE_k(v, u) + λ·Δt_k(v, u) + [m = coast ∧ u drives]·E_spin(v, u)
//!                      + V_{k+1}(v'_k(v, u), m'(u)) ]
//! ```
//!
//! with m ∈ {drive, coast} the mode the previous stage left the rotors in, V_{k+1} read
//! linearly between grid speeds (an unreachable neighbour makes the value unreachable), and
//! the transitions of [`super::model::Plant::step`] tabulated once per grid node, since they
//! do not depend on λ. For a fixed λ this is Bellman's principle on the discretised problem
//! (Bellman 1957; for eco-driving in the distance domain, e.g. Hellström, Åslund and Nielsen,
//! *Control Engineering Practice* 18 (2010) 1318–1327). The run time enters through λ ≥ 0 [J/s]:
//! T(λ) does not increase with λ, and λ is bisected to the smallest value whose path meets
//! the time target (Everett's generalised Lagrange multiplier method, *Operations Research*
//! 11 (1963) 399–417: the path minimises E among all paths no slower than itself).
//!
//! The forward pass starts from the real initial state and, at every stage, takes the
//! control that minimises the same right-hand side, with the stage computed exactly at the
//! off-grid speed it has reached. Its energy and time are the DP's values.

use rayon::prelude::*;

use super::model::{BatteryState, Control, Plant, Step};
use crate::error::{Error, Result};
use crate::track::Track;

/// The distance × speed grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Stage length Δs [m].
    pub ds_m: f64,
    /// Number of stages K (the run distance is K·Δs).
    pub stages: usize,
    /// Speed spacing Δv [m/s].
    pub dv_mps: f64,
    /// Speed nodes 0, Δv, …, (nodes − 1)·Δv.
    pub nodes: usize,
}

impl Grid {
    /// The grid for a run of `distance_m` with stages of about `ds_m` and speeds up to
    /// `max_speed_mps` every `dv_mps`.
    pub fn new(distance_m: f64, ds_m: f64, dv_mps: f64, max_speed_mps: f64) -> Self {
        let stages = ((distance_m / ds_m).round() as usize).max(1);
        Grid {
            ds_m: distance_m / stages as f64,
            stages,
            dv_mps,
            nodes: (max_speed_mps / dv_mps).ceil() as usize + 1,
        }
    }

    /// The grid of a run of `laps` laps of `lap_m`: a whole number of stages per lap, so
    /// that every lap boundary is a node.
    pub fn for_laps(lap_m: f64, laps: u32, ds_m: f64, dv_mps: f64, max_speed_mps: f64) -> Self {
        let per_lap = ((lap_m / ds_m).round() as usize).max(1);
        Grid {
            ds_m: lap_m / per_lap as f64,
            stages: per_lap * laps.max(1) as usize,
            dv_mps,
            nodes: (max_speed_mps / dv_mps).ceil() as usize + 1,
        }
    }

    /// Top grid speed [m/s].
    pub fn max_speed_mps(&self) -> f64 {
        (self.nodes - 1) as f64 * self.dv_mps
    }
}

/// Modes: what the previous stage left the rotors in.
const DRIVE: usize = 0;
const COAST: usize = 1;

/// Everything the recursion needs besides λ.
#[derive(Debug)]
pub struct Tables {
    pub grid: Grid,
    pub controls: Vec<Control>,
    /// Stages tabulated: stage k of the run uses the transitions of stage k mod `period`
    /// (a lap of a closed track repeats; the forward pass recomputes the path exactly).
    pub period: usize,
    /// Per (stage, node, control): end speed (NaN: infeasible), energy [J], time [s].
    v1: Vec<f32>,
    e: Vec<f32>,
    t: Vec<f32>,
    /// Per (node, control): spin-up energy after a coast [J].
    spin: Vec<f32>,
    /// Terminal condition: the run must end at this speed or faster [m/s] (default 0). A lap
    /// of a repeated run that must end as fast as it began uses it.
    pub final_speed_min_mps: f64,
    /// Stops: (node, the stop rule) where the car brakes to rest and starts again.
    pub stops: Vec<(usize, crate::sim::LapStop)>,
    /// Terminal power of the standby draw while the car stands at a stop [W]
    /// ([`Plant::standby_w`] at the start's battery state; 0 for a simple EV).
    pub standby_w: f64,
}

impl Tables {
    /// Index of (stage k, node i, control u): the controls of a node are contiguous.
    #[inline]
    fn at(&self, k: usize, u: usize, i: usize) -> usize {
        ((k % self.period) * self.grid.nodes + i) * self.controls.len() + u
    }

    /// The tabulated transition of (stage k, node i, control u): end speed [m/s], energy
    /// [J] and time [s]; `None` when the control is infeasible there.
    pub(super) fn transition(&self, k: usize, i: usize, u: usize) -> Option<(f64, f64, f64)> {
        let j = self.at(k, u, i);
        let v1 = self.v1[j];
        (!v1.is_nan()).then(|| (f64::from(v1), f64::from(self.e[j]), f64::from(self.t[j])))
    }

    /// The spin-up energy of control `u` from a coast at node `i` [J].
    pub(super) fn spin_j(&self, i: usize, u: usize) -> f64 {
        f64::from(self.spin[i * self.controls.len() + u])
    }

    /// Bytes held by the tables.
    pub fn bytes(&self) -> usize {
        4 * (self.v1.len() + self.e.len() + self.t.len() + self.spin.len())
    }
}

/// What a stage needs to be computed.
#[derive(Debug, Clone, Copy)]
pub struct StageModel<'a> {
    pub plant: Plant<'a>,
    pub track: &'a Track,
    /// Battery current limit of a stage [A].
    pub current_limit_a: f64,
}

impl StageModel<'_> {
    /// Stage `k` from speed `v` under `u` with battery state `b` ([`Plant::step`]).
    pub fn step(&self, grid: &Grid, k: usize, v: f64, u: Control, b: BatteryState) -> Option<Step> {
        let s0 = k as f64 * grid.ds_m;
        self.plant
            .step(self.track, s0, grid.ds_m, v, u, b, self.current_limit_a)
    }

    /// The same with [`Plant::step_cached`], for the tables.
    fn step_cached(
        &self,
        grid: &Grid,
        k: usize,
        v: f64,
        u: Control,
        row: &super::model::PointRow,
    ) -> Option<Step> {
        let s0 = k as f64 * grid.ds_m;
        self.plant
            .step_cached(self.track, s0, grid.ds_m, v, u, row, self.current_limit_a)
    }
}

/// Speed spacing of the point rows, as a fraction of the grid's [-].
const POINT_ROW_FRACTION: f64 = 0.1;
/// Stages that share one set of point rows (one battery state) [-].
const STAGES_PER_CHUNK: usize = 16;

/// Tabulates the transitions of the first `period` stages, in parallel over chunks of
/// stages. In each chunk the drive force, power and current of each throttle come from point
/// rows on a speed grid ten times finer than the DP's ([`super::model::PointRow`]), computed
/// at the battery state that `battery` gives for the chunk's first stage; the forward pass
/// recomputes the chosen stages exactly with the battery state of the path.
pub fn build_tables(
    model: &StageModel,
    grid: Grid,
    controls: &[Control],
    battery: &[BatteryState],
    period: usize,
) -> Tables {
    let period = period.clamp(1, grid.stages);
    let nu = controls.len();
    let per_stage = nu * grid.nodes;
    let top = 1.5 * grid.max_speed_mps() + 1.0;
    let chunks: Vec<usize> = (0..period).step_by(STAGES_PER_CHUNK).collect();
    let parts: Vec<(Vec<f32>, Vec<f32>, Vec<f32>)> = chunks
        .par_iter()
        .map(|&k0| {
            let b = battery
                .get(k0)
                .copied()
                .unwrap_or(model.plant.initial_battery());
            let rows: Vec<super::model::PointRow> = controls
                .iter()
                .map(|&u| {
                    model
                        .plant
                        .point_row(u, b, top, POINT_ROW_FRACTION * grid.dv_mps)
                })
                .collect();
            let k1 = (k0 + STAGES_PER_CHUNK).min(period);
            let cap = (k1 - k0) * per_stage;
            let (mut v1, mut e, mut t) = (
                Vec::with_capacity(cap),
                Vec::with_capacity(cap),
                Vec::with_capacity(cap),
            );
            for k in k0..k1 {
                for i in 0..grid.nodes {
                    for (&u, row) in controls.iter().zip(&rows) {
                        match model.step_cached(&grid, k, i as f64 * grid.dv_mps, u, row) {
                            Some(st) => {
                                v1.push(st.v1_mps as f32);
                                e.push(st.energy_j as f32);
                                t.push(st.time_s as f32);
                            }
                            None => {
                                v1.push(f32::NAN);
                                e.push(0.0);
                                t.push(0.0);
                            }
                        }
                    }
                }
            }
            (v1, e, t)
        })
        .collect();
    let mut v1 = Vec::with_capacity(period * per_stage);
    let mut e = Vec::with_capacity(period * per_stage);
    let mut t = Vec::with_capacity(period * per_stage);
    for (a, b, c) in parts {
        v1.extend(a);
        e.extend(b);
        t.extend(c);
    }
    let b0 = battery
        .first()
        .copied()
        .unwrap_or(model.plant.initial_battery());
    let spin = (0..grid.nodes)
        .flat_map(|i| {
            controls.iter().map(move |&u| match u {
                Control::Throttle(h) => model.plant.spin_up_j(i as f64 * grid.dv_mps, h, b0) as f32,
                _ => 0.0,
            })
        })
        .collect();
    Tables {
        grid,
        controls: controls.to_vec(),
        period,
        v1,
        e,
        t,
        spin,
        final_speed_min_mps: 0.0,
        stops: Vec::new(),
        standby_w: model.plant.standby_w(
            battery
                .first()
                .copied()
                .unwrap_or(model.plant.initial_battery()),
        ),
    }
}

/// The value function V_k(v, m), (K + 1) × 2 × nodes.
#[derive(Debug, Clone)]
pub struct Value {
    grid: Grid,
    v: Vec<f64>,
}

impl Value {
    fn row(&self, k: usize, m: usize) -> &[f64] {
        let n = self.grid.nodes;
        &self.v[(2 * k + m) * n..(2 * k + m + 1) * n]
    }

    /// V_k at speed `v` in mode `m`, linear between nodes (∞ beyond the grid or next to an
    /// unreachable node).
    pub fn at(&self, k: usize, coasting: bool, v: f64) -> f64 {
        interp(
            self.row(k, if coasting { COAST } else { DRIVE }),
            self.grid.dv_mps,
            v,
        )
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
}

/// V between grid speeds, linearly; an unreachable neighbour with weight makes it
/// unreachable. Above the top of the grid the top node's value is held: the grid's top is a
/// bound of the tabulation, not of the physics, and treating it as a wall would make every
/// speed unreachable on a long descent, where coasting accelerates the car a node per stage.
/// The forward pass refuses a path that leaves the grid.
#[inline]
fn interp(row: &[f64], dv: f64, v: f64) -> f64 {
    if v.is_nan() || v < 0.0 {
        return f64::INFINITY;
    }
    let mut x = v / dv;
    // a speed on a node is read from that node alone (10.0 / 0.05 = 199.999…)
    let r = x.round();
    if (x - r).abs() < 1e-9 {
        x = r;
    }
    let i = x as usize;
    let n = row.len();
    if i + 1 >= n {
        return row[n - 1];
    }
    let f = x - i as f64;
    let (a, b) = (row[i], row[i + 1]);
    if f <= 0.0 {
        return a;
    }
    if !a.is_finite() || !b.is_finite() {
        return f64::INFINITY;
    }
    a + f * (b - a)
}

/// The backward recursion for one λ [J/s]. Both modes share a node's transitions: they
/// differ only by the spin-up charged when a coasting car engages.
pub fn backward(tab: &Tables, lambda: f64) -> Value {
    let g = tab.grid;
    let n = g.nodes;
    let nu = tab.controls.len();
    let mut v = vec![f64::INFINITY; (g.stages + 1) * 2 * n];
    let last = 2 * g.stages * n;
    for (j, x) in v[last..].iter_mut().enumerate() {
        let speed = (j % n) as f64 * g.dv_mps;
        *x = if speed >= tab.final_speed_min_mps - 1e-9 {
            0.0
        } else {
            f64::INFINITY
        };
    }
    for k in (0..g.stages).rev() {
        let (head, tail) = v.split_at_mut(2 * (k + 1) * n);
        let next_drive = &tail[..n];
        let next_coast = &tail[n..2 * n];
        let (drive, coast) = head[2 * k * n..].split_at_mut(n);
        drive
            .par_iter_mut()
            .zip(coast.par_iter_mut())
            .enumerate()
            .for_each(|(i, (out_drive, out_coast))| {
                let base = tab.at(k, 0, i);
                let (mut best_d, mut best_c) = (f64::INFINITY, f64::INFINITY);
                for u in 0..nu {
                    let v1 = tab.v1[base + u];
                    if v1.is_nan() {
                        continue;
                    }
                    let drives = tab.controls[u].drives();
                    let next = if drives { next_drive } else { next_coast };
                    let c = f64::from(tab.e[base + u])
                        + lambda * f64::from(tab.t[base + u])
                        + interp(next, g.dv_mps, f64::from(v1));
                    let spin = if drives {
                        f64::from(tab.spin[i * nu + u])
                    } else {
                        0.0
                    };
                    best_d = best_d.min(c);
                    best_c = best_c.min(c + spin);
                }
                *out_drive = best_d;
                *out_coast = best_c;
            });
        if let Some((_, stop)) = tab.stops.iter().find(|(node, _)| *node == k) {
            // arriving at v: stop ((λ + P_standby)·time), then leave from rest with the
            // motors engaged
            let depart = v[2 * k * n];
            for m in 0..2 {
                for i in 0..n {
                    v[(2 * k + m) * n + i] =
                        (lambda + tab.standby_w) * stop.time_cost_s(i as f64 * g.dv_mps) + depart;
                }
            }
        }
    }
    Value { grid: g, v }
}

/// One stage of an optimal path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathStage {
    /// Stage start [m].
    pub s0_m: f64,
    /// Speed at the stage start [m/s].
    pub v0_mps: f64,
    pub control: Control,
    pub step: Step,
    /// Spin-up energy charged at the stage start [J].
    pub spin_up_j: f64,
    /// Battery state at the stage start (integrated along the path).
    pub battery: BatteryState,
}

impl Path {
    /// The battery state at every stage start, to tabulate the next iteration with.
    pub fn battery_profile(&self) -> Vec<BatteryState> {
        self.stages.iter().map(|s| s.battery).collect()
    }
}

/// An optimal path read off the value function.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    pub stages: Vec<PathStage>,
    /// Battery terminal energy [J], spin-ups included.
    pub energy_j: f64,
    /// Run time [s].
    pub time_s: f64,
    /// Speed at the finish [m/s].
    pub finish_speed_mps: f64,
    /// Largest stage current [A].
    pub max_current_a: f64,
    /// The multiplier the path was found with [J/s].
    pub lambda_j_per_s: f64,
}

/// The cost of stage `k` from (v, coasting) under `u`: its energy, spin-up and λ·time
/// plus the value of the state it reaches, with the stage itself.
#[allow(clippy::too_many_arguments)]
pub(super) fn stage_cost(
    model: &StageModel,
    value: &Value,
    k: usize,
    v: f64,
    coasting: bool,
    u: Control,
    b: BatteryState,
    lambda: f64,
) -> Option<(f64, PathStage)> {
    let g = value.grid;
    let st = model.step(&g, k, v, u, b)?;
    let spin = match u {
        Control::Throttle(h) if coasting => model.plant.spin_up_j(v, h, b),
        _ => 0.0,
    };
    let c = st.energy_j + spin + lambda * st.time_s + value.at(k + 1, !u.drives(), st.v1_mps);
    c.is_finite().then_some((
        c,
        PathStage {
            s0_m: k as f64 * g.ds_m,
            v0_mps: v,
            control: u,
            step: st,
            spin_up_j: spin,
            battery: b,
        },
    ))
}

/// Golden-section refinement of a throttle between its neighbouring levels: the forward
/// pass is not bound to the tabulated levels.
#[allow(clippy::too_many_arguments)]
fn refine_throttle(
    model: &StageModel,
    value: &Value,
    k: usize,
    v: f64,
    coasting: bool,
    b: BatteryState,
    lambda: f64,
    (lo, hi): (f64, f64),
    best: (f64, PathStage),
) -> (f64, PathStage) {
    const R: f64 = 0.618_033_988_749_895;
    let cost = |h: f64| {
        stage_cost(
            model,
            value,
            k,
            v,
            coasting,
            Control::Throttle(h),
            b,
            lambda,
        )
    };
    let (mut a, mut z) = (lo, hi);
    let mut x1 = z - R * (z - a);
    let mut x2 = a + R * (z - a);
    let mut f1 = cost(x1);
    let mut f2 = cost(x2);
    let key = |f: &Option<(f64, PathStage)>| f.as_ref().map_or(f64::INFINITY, |c| c.0);
    let mut out = best;
    for _ in 0..14 {
        if key(&f1) <= key(&f2) {
            z = x2;
            x2 = x1;
            f2 = f1;
            x1 = z - R * (z - a);
            f1 = cost(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + R * (z - a);
            f2 = cost(x2);
        }
        for c in [&f1, &f2].into_iter().flatten() {
            if c.0 < out.0 {
                out = *c;
            }
        }
    }
    out
}

/// The optimal control of stage `k` from the state (v, coasting) with battery state `b`: the
/// minimum over `controls` of the stage cost plus the value of the state reached, a throttle
/// refined between its neighbouring levels. `None` when no control keeps the run feasible.
#[allow(clippy::too_many_arguments)]
pub fn decide(
    model: &StageModel,
    controls: &[Control],
    value: &Value,
    k: usize,
    v: f64,
    coasting: bool,
    b: BatteryState,
    lambda: f64,
) -> Option<PathStage> {
    let mut best: Option<(f64, PathStage)> = None;
    for &u in controls {
        if let Some(c) = stage_cost(model, value, k, v, coasting, u, b, lambda) {
            if best.as_ref().is_none_or(|b| c.0 < b.0) {
                best = Some(c);
            }
        }
    }
    let mut found = best?;
    if let (Control::Throttle(h), Some(dh)) = (found.1.control, throttle_spacing(controls)) {
        let range = ((h - dh).max(0.5 * dh), (h + dh).min(1.0));
        found = refine_throttle(model, value, k, v, coasting, b, lambda, range, found);
    }
    Some(found.1)
}

/// The forward pass from speed `v0` (motors engaged) for multiplier `lambda`.
pub fn forward(
    model: &StageModel,
    tab: &Tables,
    value: &Value,
    battery: &[BatteryState],
    v0: f64,
    lambda: f64,
) -> Result<Path> {
    let g = tab.grid;
    let mut v = v0;
    let mut b = battery
        .first()
        .copied()
        .unwrap_or(model.plant.initial_battery());
    let mut coasting = false;
    let mut stages = Vec::with_capacity(g.stages);
    let (mut energy, mut time, mut i_max) = (0.0, 0.0, 0.0f64);
    for k in 0..g.stages {
        if let Some((_, stop)) = tab.stops.iter().find(|(node, _)| *node == k) {
            let wait_s = stop.time_cost_s(v);
            time += wait_s;
            if let Plant::Sem(car) = model.plant {
                // standing on the standby draw, as the forward simulation books it
                let w = car.stand(b.soc, b.v_rc, wait_s);
                energy += w.terminal_j;
                (b.soc, b.v_rc) = (w.soc, w.v_rc);
            }
            v = 0.0;
            coasting = false;
        }
        let Some(ps) = decide(model, &tab.controls, value, k, v, coasting, b, lambda) else {
            return Err(Error::Optimizer(format!(
                "DP: no feasible control at s = {:.1} m, v = {:.3} m/s (the grid cannot carry the run on; refine it or raise the speed range)",
                k as f64 * g.ds_m,
                v
            )));
        };
        if ps.step.v1_mps > g.max_speed_mps() {
            return Err(Error::Optimizer(format!(
                "DP: the optimal path leaves the speed grid at s = {:.1} m ({:.2} m/s above the top of {:.2} m/s): raise `max_speed_mps`",
                ps.s0_m + g.ds_m,
                ps.step.v1_mps,
                g.max_speed_mps()
            )));
        }
        energy += ps.step.energy_j + ps.spin_up_j;
        time += ps.step.time_s;
        i_max = i_max.max(ps.step.max_current_a);
        v = ps.step.v1_mps;
        b = model.plant.battery_after(b, &ps.step);
        coasting = !ps.control.drives();
        stages.push(ps);
    }
    Ok(Path {
        stages,
        energy_j: energy,
        time_s: time,
        finish_speed_mps: v,
        max_current_a: i_max,
        lambda_j_per_s: lambda,
    })
}

/// The spacing of the throttle levels among `controls` (None without throttle controls).
pub(super) fn throttle_spacing(controls: &[Control]) -> Option<f64> {
    let levels: Vec<f64> = controls
        .iter()
        .filter_map(|c| match c {
            Control::Throttle(h) => Some(*h),
            _ => None,
        })
        .collect();
    match levels.as_slice() {
        [] => None,
        [h] => Some(*h),
        [a, b, ..] => Some((b - a).abs()),
    }
}

/// Time tolerance of the multiplier search [s]: it stops once a path is in time and at most
/// this much early.
pub const TIME_TOLERANCE_S: f64 = 0.01;

/// The path of least energy whose time is at most `time_target_s` (or the unconstrained
/// least-energy path when `None`), with its value function. `lambda_hint` (e.g. the
/// multiplier of a previous tabulation) starts the bracket; `on_iteration` sees each λ tried
/// and the time it gave.
///
/// The search brackets λ (doubling, or ×1.25 around the hint) and then narrows the bracket
/// by regula falsi with the Illinois modification (Dowell and Jarratt, *BIT* 11 (1971)
/// 168–174) on T(λ) − target, keeping the best path in time.
#[allow(clippy::too_many_arguments)]
pub fn solve_for_time(
    model: &StageModel,
    tab: &Tables,
    battery: &[BatteryState],
    v0: f64,
    time_target_s: Option<f64>,
    lambda_hint: Option<f64>,
    on_iteration: &mut dyn FnMut(f64, f64),
) -> Result<(Path, Value)> {
    let mut run = |lambda: f64| -> Result<(Path, Value)> {
        let value = backward(tab, lambda);
        let path = forward(model, tab, &value, battery, v0, lambda)?;
        on_iteration(lambda, path.time_s);
        Ok((path, value))
    };
    let Some(target) = time_target_s else {
        return run(0.0);
    };
    // in time to rounding: a steady speed meets its own time limit exactly
    let in_time = |r: &Result<(Path, Value)>| {
        r.as_ref()
            .is_ok_and(|(p, _)| p.time_s <= target * (1.0 + 1e-12))
    };
    let time_of = |r: &Result<(Path, Value)>| r.as_ref().map_or(f64::INFINITY, |(p, _)| p.time_s);
    // bracket [lo, hi]: lo late (or failing), hi in time
    let (mut lo, mut t_lo, mut hi, mut best) = match lambda_hint.filter(|l| *l > 0.0) {
        None => {
            let free = run(0.0);
            if in_time(&free) {
                return free;
            }
            let (mut lo, mut t_lo) = (0.0, time_of(&free));
            let mut hi = 1.0;
            loop {
                let r = run(hi);
                if in_time(&r) {
                    break (lo, t_lo, hi, r?);
                }
                if hi > 1e9 {
                    return Err(Error::Optimizer(format!(
                        "DP: no path of the grid meets the time target {target:.2} s (fastest tried: λ = {hi:.3e} J/s)"
                    )));
                }
                (lo, t_lo) = (hi, time_of(&r));
                hi *= 2.0;
            }
        }
        Some(h) => {
            let r = run(h);
            if in_time(&r) {
                let (mut hi, mut best) = (h, r?);
                loop {
                    let lo = hi / 1.25;
                    let r = run(lo);
                    if !in_time(&r) || lo < 1e-6 {
                        break (lo, time_of(&r), hi, best);
                    }
                    hi = lo;
                    best = r?;
                }
            } else {
                let (mut lo, mut t_lo) = (h, time_of(&r));
                let mut hi = h * 1.25;
                loop {
                    let r = run(hi);
                    if in_time(&r) {
                        break (lo, t_lo, hi, r?);
                    }
                    if hi > 1e9 {
                        return Err(Error::Optimizer(format!(
                            "DP: no path of the grid meets the time target {target:.2} s"
                        )));
                    }
                    (lo, t_lo) = (hi, time_of(&r));
                    hi *= 1.25;
                }
            }
        }
    };
    let mut t_hi = best.0.time_s;
    let mut side = 0i32;
    for _ in 0..40 {
        if target - t_hi <= TIME_TOLERANCE_S || hi - lo <= 1e-6 * hi {
            break;
        }
        // regula falsi on f = T − target (f(lo) > 0 ≥ f(hi)); bisect when f(lo) is unknown
        let (f_lo, f_hi) = (t_lo - target, t_hi - target);
        let mid = if f_lo.is_finite() {
            let m = hi - f_hi * (hi - lo) / (f_hi - f_lo);
            m.clamp(lo + 0.01 * (hi - lo), hi - 0.01 * (hi - lo))
        } else {
            0.5 * (lo + hi)
        };
        let r = run(mid);
        if in_time(&r) {
            let (p, v) = r?;
            (hi, t_hi) = (mid, p.time_s);
            best = (p, v);
            if side == 1 {
                t_lo = target + 0.5 * (t_lo - target);
            }
            side = 1;
        } else {
            (lo, t_lo) = (mid, time_of(&r));
            if side == -1 {
                t_hi = target + 0.5 * (t_hi - target);
            }
            side = -1;
        }
    }
    Ok(best)
}
