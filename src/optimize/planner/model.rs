//! The planner's convex model of each vehicle, built from the twin's parameters, and the
//! conic program of a run (the problem is stated in [`super`]).

use crate::error::{Error, Result};
use crate::optimize::dp::Plant;
use crate::track::Track;
use crate::vehicle::body::GRAVITY_MPS2;
use crate::vehicle::{SemCar, SimpleEv};

use super::conic::{Affine, Conic};

/// The convex energy model of the SEM car (see [`super`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SemBound {
    /// Gear efficiency η_g [-].
    pub gear_efficiency: f64,
    /// κ_cu [Ω/N²·…]: copper loss = κ_cu·F²·Δt [J].
    pub copper_j_per_n2_s: f64,
    /// No-load friction loss per metre while driving, e_nl [J/m].
    pub no_load_j_per_m: f64,
    /// Largest traction force, at the controller's current limit (or at stall) [N].
    pub force_cap_n: f64,
    /// Best controller efficiency η_c,max [-].
    pub controller_efficiency: f64,
    /// Full-throttle force line F ≤ f0 − f1·v [N], [N·s/m].
    pub line_f0_n: f64,
    pub line_f1_n_s_per_m: f64,
}

impl SemBound {
    /// The coefficients of `car` at its initial battery state.
    pub fn new(car: &SemCar) -> Self {
        let m = &car.motor;
        let n = car.motor_count();
        let g = car.transmission.ratio();
        let eta_g = car.transmission.efficiency;
        let r = car.body.wheel_radius_m;
        let k = m.torque_constant_nm_per_a;
        // wheel force per motor shaft torque
        let f_per_t = n * g * eta_g / r;
        let line = car.driven_line(1.0, car.battery.initial_soc, 0.0);
        let (t0, t1, t_cap) = line.map_or((0.0, 0.0, 0.0), |l| {
            (l.t0_nm, l.t1_nm_s_per_rad, l.max_torque_nm.min(l.t0_nm))
        });
        SemBound {
            gear_efficiency: eta_g,
            copper_j_per_n2_s: n * m.resistance_ohm * (1.0 / (f_per_t * k)).powi(2),
            no_load_j_per_m: n * m.friction_torque_nm() * car.motor_rad_per_m,
            force_cap_n: f_per_t * t_cap,
            controller_efficiency: car.controller.max_efficiency(),
            line_f0_n: f_per_t * t0,
            line_f1_n_s_per_m: f_per_t * t1 * car.motor_rad_per_m,
        }
    }
}

/// A planned speed profile and its energy bound.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedPlan {
    /// Node positions [m] and planned speeds [m/s].
    pub distance_m: Vec<f64>,
    pub speed_mps: Vec<f64>,
    /// Planned traction force of each stage [N].
    pub force_n: Vec<f64>,
    /// The convex objective: a lower bound on the run energy [J].
    pub bound_j: f64,
    /// Planned run time [s] (the trapezoidal time of the profile).
    pub time_s: f64,
    /// Clarabel's status, iterations and solve time [s].
    pub status: String,
    pub iterations: u32,
    pub solve_s: f64,
    /// Wall time of the whole plan, building included [s].
    pub wall_s: f64,
}

/// Variables of one node / stage.
struct Vars {
    b: Vec<usize>,
    c: Vec<usize>,
    w: Vec<usize>,
    f: Vec<usize>,
    d: Vec<usize>,
}

/// Builds and solves the conic program of a run from speed `v0` within `time_limit`, with
/// the stops of `lap_stop` in every lap.
///
/// **Stops.** A stop at node j (the node nearest to it) splits the node: the stage before
/// arrives at b_j, free (the brake takes the rest, at no energy cost in the bound), and the
/// stage after leaves from rest, with b = c = w = 0 at its start. The stop adds its dwell
/// and the braking time c_j/(2·a_b) to the run time: c_j ≤ v_j makes that at most the
/// twin's v_j/(2·a_b) ([`crate::sim::LapStop::time_cost_s`]), so the bound stays a bound.
pub fn solve(
    plant: Plant,
    track: &Track,
    ds_target_m: f64,
    v0: f64,
    time_limit: Option<f64>,
    lap_stop: Option<crate::sim::LapStop>,
) -> Result<SpeedPlan> {
    let length = track.run_distance_m();
    let stages = ((length / ds_target_m).round() as usize).max(1);
    let ds = length / stages as f64;
    // an energy of ~10⁴ J needs no more than 10⁻⁴ J of gap and 10⁻⁷ relative accuracy
    let mut p = Conic::default();
    p.tolerances = Some((1e-4, 1e-7, 1e-7));
    let vars = Vars {
        b: (0..=stages).map(|_| p.var()).collect(),
        c: (0..=stages).map(|_| p.var()).collect(),
        w: (0..=stages).map(|_| p.var()).collect(),
        f: (0..stages).map(|_| p.var()).collect(),
        d: (0..stages).map(|_| p.var()).collect(),
    };
    let (mass, rolling_coef, aero_coef, corner_stiff, air_kept) = match plant {
        Plant::Sem(c) => (
            c.engaged_mass_kg(),
            c.body.mass_kg() * GRAVITY_MPS2 * c.body.crr,
            0.5 * c.body.air_density_kg_m3 * c.body.cda_m2,
            c.body.cornering_stiffness_n_per_rad,
            c.body.mass_kg(),
        ),
        Plant::Simple(e) => (
            e.inertial_mass_kg(),
            e.mass_kg * GRAVITY_MPS2 * e.crr,
            0.5 * e.air_density_kg_m3 * e.cda_m2,
            0.0,
            e.mass_kg,
        ),
    };
    let bound = match plant {
        Plant::Sem(c) => Bound::Sem(SemBound::new(c)),
        Plant::Simple(e) => Bound::Simple(e),
    };
    // start
    p.eq_zero(Affine::var(vars.b[0], 1.0).plus_constant(-v0 * v0));
    let mut time = Affine::default();
    // stops: the node each is on, and the variables its departing stage starts from
    let stop_nodes: Vec<usize> = lap_stop.map_or_else(Vec::new, |l| {
        l.positions(track.meta.lap_length_m, track.meta.laps)
            .into_iter()
            .map(|s| (s / ds).round() as usize)
            .filter(|&j| j < stages)
            .collect()
    });
    let mut start = Starts {
        b: vars.b[..stages].to_vec(),
        c: vars.c[..stages].to_vec(),
        w: vars.w[..stages].to_vec(),
    };
    if let Some(stop) = lap_stop {
        for &j in &stop_nodes {
            let (b, c, w) = (p.var(), p.var(), p.var());
            for x in [b, c, w] {
                p.eq_zero(Affine::var(x, 1.0));
            }
            (start.b[j], start.c[j], start.w[j]) = (b, c, w);
            time = time
                .plus(vars.c[j], 1.0 / (2.0 * stop.decel_mps2))
                .plus_constant(stop.dwell_s);
        }
    }
    for k in 0..=stages {
        // c_k ≥ 0, c_k² ≤ b_k, b_k² ≤ w_k
        p.le_zero(Affine::var(vars.c[k], -1.0));
        p.rotated(
            Affine::var(vars.c[k], 1.0),
            Affine::var(vars.b[k], 1.0),
            Affine::constant(1.0),
        );
        if corner_stiff > 0.0 {
            p.rotated(
                Affine::var(vars.b[k], 1.0),
                Affine::var(vars.w[k], 1.0),
                Affine::constant(1.0),
            );
        } else {
            p.eq_zero(Affine::var(vars.w[k], 1.0));
        }
    }
    for k in 0..stages {
        let (s0, s1) = (k as f64 * ds, (k + 1) as f64 * ds);
        let (a, z) = (track.at(s0), track.at(s1));
        let grade = 0.5 * air_kept * GRAVITY_MPS2 * (a.sin_grade + z.sin_grade);
        let rolling = 0.5 * rolling_coef * (a.cos_grade + z.cos_grade);
        let corner = |kappa: f64| {
            if corner_stiff > 0.0 {
                (air_kept * kappa).powi(2) / corner_stiff
            } else {
                0.0
            }
        };
        // m·(b1 − b0)/(2Δs) + R_k − F_k ≤ 0
        let dyn_row = Affine::var(vars.b[k + 1], mass / (2.0 * ds) + 0.5 * aero_coef)
            .plus(start.b[k], -mass / (2.0 * ds) + 0.5 * aero_coef)
            .plus(start.w[k], 0.5 * corner(a.curvature_1pm))
            .plus(vars.w[k + 1], 0.5 * corner(z.curvature_1pm))
            .plus(vars.f[k], -1.0)
            .plus_constant(grade + rolling);
        p.le_zero(dyn_row);
        // d_k·(c_k + c_k+1) ≥ 1
        p.rotated(
            Affine::constant(1.0),
            Affine::var(vars.d[k], 1.0),
            Affine::var(start.c[k], 1.0).plus(vars.c[k + 1], 1.0),
        );
        time = time.plus(vars.d[k], 2.0 * ds);
        stage_energy(&mut p, &bound, &vars, start.c[k], k, ds);
    }
    if let Some(t) = time_limit {
        p.le_zero(time.clone().plus_constant(-t));
    }
    if let Plant::Simple(e) = plant {
        for k in 0..stages {
            p.cost(vars.d[k], e.aux_power_w * 2.0 * ds);
        }
    }
    // the SEM car's standby draw over the whole run time, stops included, at no less than
    // the cut-off voltage: P_sb ≥ N_s·u_cutoff·I_s, so the term stays a bound
    let standby_floor_w = match plant {
        Plant::Sem(c) => c.battery.series_cells * c.battery.cutoff_cell_v * c.standby_current_a,
        Plant::Simple(_) => 0.0,
    };
    if standby_floor_w > 0.0 {
        for &(j, a) in &time.terms {
            p.cost(j, standby_floor_w * a);
        }
    }
    let sol = p.solve()?;
    let speed_mps: Vec<f64> = vars.b.iter().map(|&j| sol.x[j].max(0.0).sqrt()).collect();
    // the trapezoidal time of the profile, a stop's stage leaving from rest, and the stops
    // as the time budget counts them (braking time from c_j ≤ v_j)
    let stop_time_s: f64 = lap_stop.map_or(0.0, |l| {
        stop_nodes
            .iter()
            .map(|&j| l.time_cost_s(sol.x[vars.c[j]].max(0.0)))
            .sum()
    });
    let time_s = (0..stages)
        .map(|k| {
            let v0 = if stop_nodes.contains(&k) {
                0.0
            } else {
                speed_mps[k]
            };
            let v = v0 + speed_mps[k + 1];
            if v > 0.0 {
                2.0 * ds / v
            } else {
                f64::INFINITY
            }
        })
        .sum::<f64>()
        + stop_time_s;
    if !sol.objective.is_finite() {
        return Err(Error::Optimizer("planner: the bound is not finite".into()));
    }
    Ok(SpeedPlan {
        distance_m: (0..=stages).map(|k| k as f64 * ds).collect(),
        speed_mps,
        force_n: vars.f.iter().map(|&j| sol.x[j]).collect(),
        bound_j: sol.objective + standby_floor_w * time.constant,
        time_s,
        status: format!("{:?}", sol.status),
        iterations: sol.iterations,
        solve_s: sol.solve_s,
        wall_s: 0.0,
    })
}

/// The energy model a run is bounded with.
enum Bound<'a> {
    Sem(SemBound),
    Simple(&'a SimpleEv),
}

/// The variables a stage starts from (the node's own, or a stop's departure from rest).
struct Starts {
    b: Vec<usize>,
    c: Vec<usize>,
    w: Vec<usize>,
}

/// The energy terms and force limits of stage `k`, which starts from speed variable `c0`.
fn stage_energy(p: &mut Conic, bound: &Bound, v: &Vars, c0: usize, k: usize, ds: f64) {
    let f = v.f[k];
    match bound {
        Bound::Sem(m) => {
            // 0 ≤ F ≤ F_cap, F ≤ f0 − f1·c_k
            p.le_zero(Affine::var(f, -1.0));
            p.le_zero(Affine::var(f, 1.0).plus_constant(-m.force_cap_n));
            p.le_zero(
                Affine::var(f, 1.0)
                    .plus(c0, m.line_f1_n_s_per_m)
                    .plus_constant(-m.line_f0_n),
            );
            // q·(c_k + c_k+1) ≥ F²
            let q = p.var();
            p.rotated(
                Affine::var(f, 1.0),
                Affine::var(q, 1.0),
                Affine::var(c0, 1.0).plus(v.c[k + 1], 1.0),
            );
            let eta = m.controller_efficiency;
            let per_f =
                (ds / m.gear_efficiency + m.no_load_j_per_m * ds / m.force_cap_n.max(1e-9)) / eta;
            p.cost(f, per_f);
            p.cost(q, m.copper_j_per_n2_s * 2.0 * ds / eta);
        }
        Bound::Simple(e) => {
            // E ≥ F·Δs/η_drive, E ≥ F·Δs·η_regen
            let en = p.var();
            p.le_zero(Affine::var(f, ds / e.drive_efficiency).plus(en, -1.0));
            p.le_zero(Affine::var(f, ds * e.regen_efficiency).plus(en, -1.0));
            p.cost(en, 1.0);
        }
    }
}

/// The same bound evaluated for a simple EV's parameters (for tests and reports).
pub fn simple_ev_steady_energy_j(e: &SimpleEv, length_m: f64, speed_mps: f64) -> f64 {
    let road = e.mass_kg * GRAVITY_MPS2 * e.crr
        + 0.5 * e.air_density_kg_m3 * e.cda_m2 * speed_mps * speed_mps;
    road * length_m / e.drive_efficiency + e.aux_power_w * length_m / speed_mps
}
