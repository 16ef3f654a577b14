//! `ecotwin pareto`: NSGA-II over a vehicle's decision variables, the Pareto front of its
//! objectives, the knee point, plots and one policy file per front point.
//!
//! The vehicle picks the problem ([`problem_for`]): the bus (`ebus-12m`, the default) gives
//! its driving policy on a cycle with objectives capacity loss, SoC used, lateness, the
//! power gap or energy ([`ecotwin::optimize::bus_pareto`]), and the knee is set against the
//! most aggressive policy; a throttle-driven car (`sem-uc`) gives the pulse-and-glide lap
//! with objectives energy, lap time and peak battery current
//! ([`ecotwin::optimize::lap_pareto`]). Another kind of vehicle plugs in as another arm of
//! that match. Files and interruption follow `optimize`: the checkpoint and history are the
//! journal in `--out`, the results are staged and moved into place together, Ctrl-C writes
//! the front so far and exits 130, `--resume` continues.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;
use ecotwin::driver::{Policy, Reference};
use ecotwin::io::staged::StagedDir;
use ecotwin::optimize::bus_pareto::{BusObjective, BusObjectives};
use ecotwin::optimize::encoding::Encoding;
use ecotwin::optimize::lap_pareto::{LapObjective, LapObjectives};
use ecotwin::optimize::metrics::{knee, KNEE_METHOD};
use ecotwin::optimize::nsga2::{self, MoIndividual, Nsga2Data, Nsga2Settings};
use ecotwin::optimize::problem::{Genes, MultiObjective};
use ecotwin::plot::{pareto_front, ObjectiveAxis};
use ecotwin::sim::policy_problem::{BusPolicyProblem, PolicyOutcome, ProblemSettings};
use ecotwin::vehicle::{presets, Vehicle};
use serde::Serialize;

use super::optimize::{
    finish, reason_name, report_interrupt, thread_pool, IndexArg, Journal, RunArgs,
};

/// The vehicle of a bare `pareto`: the bus, on the WLTC class 3 low phase.
pub const DEFAULT_PARETO_VEHICLE: &str = "ebus-12m";

#[derive(Debug, Args)]
pub struct ParetoArgs {
    /// Vehicle file or preset: a PMSM bus (its driving policy on a cycle) or a
    /// throttle-driven car such as sem-uc (the pulse-and-glide lap).
    #[arg(long, default_value = DEFAULT_PARETO_VEHICLE)]
    pub vehicle: String,
    /// Track file or preset (throttle-driven car).
    #[arg(long, default_value = presets::DEFAULT_TRACK)]
    pub track: String,
    /// Drive cycle, a CSV file or a built-in name (bus).
    #[arg(long, default_value = ecotwin::driver::reference::DEFAULT_CYCLE)]
    pub cycle: String,
    /// Objectives, comma-separated, two or three. Bus: qloss, dsoc, schedule, power_gap,
    /// energy [default: qloss,dsoc,schedule]. Car: energy, lap_time, peak_current
    /// [default: energy,lap_time].
    #[arg(long, value_delimiter = ',')]
    pub objectives: Option<Vec<String>>,
    /// Largest lateness at a stop that a bus policy may have [s] (default: none, lateness
    /// is then only an objective).
    #[arg(long)]
    pub max_lateness_s: Option<f64>,
    /// Maximum number of pulses (lap problem).
    #[arg(long, default_value_t = 12)]
    pub max_pulses: usize,
    /// Pulse start delays in time (s) or as track-position gaps (m) (lap problem).
    #[arg(long, value_enum, default_value = "time")]
    pub index: IndexArg,
    /// Battery current limit [A] (default: the pack's maximum).
    #[arg(long)]
    pub current_limit_a: Option<f64>,
    /// Output directory.
    #[arg(long, default_value = "out/pareto")]
    pub out: PathBuf,
    #[command(flatten)]
    pub run: RunArgs,
}

/// A problem for the pareto command, and how to show its objectives.
struct ParetoProblem {
    problem: Box<dyn MultiObjective>,
    axes: Vec<ObjectiveAxis>,
    vehicle: String,
    track: String,
    /// The bus problem, to set the knee against the most aggressive policy.
    bus: Option<BusPolicyProblem>,
}

/// The problem of `--vehicle`: one arm per kind of vehicle.
fn problem_for(args: &ParetoArgs) -> Result<ParetoProblem> {
    let objectives = |default: &str| -> Vec<String> {
        args.objectives
            .clone()
            .unwrap_or_else(|| default.split(',').map(str::to_string).collect())
    };
    let vehicle = super::load_vehicle_to_simulate(&args.vehicle, "pareto")?;
    match vehicle {
        Vehicle::PmsmEv(_) => {
            if let Some(t) = args.max_lateness_s {
                ecotwin::error::check_range("pareto", "max_lateness_s", t, 0.0, 1e5)?;
            }
            let cycle = super::simulate::load_cycle(&args.cycle)?;
            let reference = Reference::from_cycle(&cycle)?;
            let settings = ProblemSettings {
                max_lateness_s: args.max_lateness_s,
                ..ProblemSettings::default()
            };
            let bus = BusPolicyProblem::new(&vehicle, reference, settings)?;
            let objectives = objectives("qloss,dsoc,schedule")
                .iter()
                .map(|o| BusObjective::parse(o))
                .collect::<ecotwin::Result<Vec<_>>>()?;
            let axes = objectives
                .iter()
                .map(|o| match o {
                    BusObjective::CapacityLoss => {
                        ObjectiveAxis::new("capacity loss per trip", "10⁻³ %", 1e3)
                    }
                    BusObjective::DeltaSoc => ObjectiveAxis::new("SoC used", "%", 100.0),
                    BusObjective::Schedule => ObjectiveAxis::new("lateness", "s", 1.0),
                    BusObjective::PowerGap => {
                        ObjectiveAxis::new("RMS power gap", "kW", 1e-3)
                    }
                    BusObjective::Energy => ObjectiveAxis::new("trip energy", "kWh", 1.0 / 3.6e6),
                })
                .collect();
            let problem = BusObjectives::new(bus.clone(), objectives)?;
            Ok(ParetoProblem {
                problem: Box::new(problem),
                axes,
                vehicle: vehicle.name().to_string(),
                track: cycle.name.clone(),
                bus: Some(bus),
            })
        }
        Vehicle::SemCar(car) => {
            let track = super::load_track(&args.track)?;
            let objectives = objectives("energy,lap_time")
                .iter()
                .map(|o| LapObjective::parse(o))
                .collect::<ecotwin::Result<Vec<_>>>()?;
            let encoding = match args.index {
                IndexArg::Time => Encoding::time(args.max_pulses),
                IndexArg::Distance => Encoding::distance(args.max_pulses, 10.0),
            };
            let axes = objectives
                .iter()
                .map(|o| match o {
                    LapObjective::Energy => ObjectiveAxis::new("lap energy", "kJ", 1e-3),
                    LapObjective::LapTime => ObjectiveAxis::new("lap time", "s", 1.0),
                    LapObjective::PeakCurrent => {
                        ObjectiveAxis::new("peak battery current", "A", 1.0)
                    }
                })
                .collect();
            let vehicle = car.params.name.clone();
            let track_name = track.meta.name.clone();
            let problem =
                LapObjectives::new(*car, track, encoding, objectives, args.current_limit_a)?;
            Ok(ParetoProblem {
                problem: Box::new(problem),
                axes,
                vehicle,
                track: track_name,
                bus: None,
            })
        }
        other => bail!(
            "vehicle `{}` ({}): the pareto command has problems for a PMSM bus (e.g. ebus-12m) and for throttle-driven cars (e.g. sem-uc)",
            args.vehicle,
            other.name()
        ),
    }
}

/// Named values, written as a JSON object in their order (non-finite values as null).
#[derive(Debug, Clone)]
pub struct Named(pub Vec<(String, f64)>);

impl Serialize for Named {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, &v.is_finite().then_some(*v))?;
        }
        m.end()
    }
}

impl Named {
    fn get(&self, name: &str) -> Option<f64> {
        self.0.iter().find(|(k, _)| k == name).map(|(_, v)| *v)
    }
}

/// One front point in the JSON output.
#[derive(Debug, Serialize)]
pub struct FrontPoint {
    pub point: usize,
    pub variables: Named,
    pub objectives: Named,
    pub feasible: bool,
    pub violation: f64,
    pub policy_file: Option<PathBuf>,
}

/// The JSON summary of a pareto run (also written to `summary.json`).
#[derive(Debug, Serialize)]
pub struct ParetoSummary {
    pub method: &'static str,
    pub vehicle: String,
    pub track: String,
    pub objective_names: Vec<String>,
    pub front: Vec<FrontPoint>,
    pub knee: Option<FrontPoint>,
    pub knee_method: &'static str,
    pub evaluations: usize,
    pub generations: usize,
    pub wall_s: f64,
    pub termination: String,
    pub seed: u64,
    pub population: usize,
    pub threads: usize,
    pub front_file: PathBuf,
    pub plot_file: PathBuf,
    pub history_file: PathBuf,
    pub checkpoint_file: PathBuf,
    /// Bus: the knee's policy against the most aggressive one, on the same trip.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub versus_aggressive: Option<KneeVersus>,
}

/// One policy's trip, as the knee report shows it.
#[derive(Debug, Serialize)]
pub struct TripBrief {
    pub policy: String,
    pub q_loss_pct: f64,
    pub service_life_years: f64,
    pub kwh_per_km: f64,
    pub delta_soc: f64,
    pub lateness_s: f64,
    pub feasible: bool,
}

impl TripBrief {
    fn new(policy: &str, o: &PolicyOutcome) -> Self {
        TripBrief {
            policy: policy.to_string(),
            q_loss_pct: o.q_loss_pct,
            service_life_years: o.service_life_years,
            kwh_per_km: o.kwh_per_km,
            delta_soc: o.delta_soc,
            lateness_s: o.lateness_s,
            feasible: o.feasible,
        }
    }
}

/// The knee against the most aggressive policy (the `aggressive` preset: the pack's current,
/// no ramp limit, 2.0 / 2.5 m/s², no coasting), as the study reports its gain.
#[derive(Debug, Serialize)]
pub struct KneeVersus {
    pub knee: TripBrief,
    pub aggressive: TripBrief,
    /// 1 − Q_loss(knee)/Q_loss(aggressive) [%].
    pub q_loss_reduction_pct: f64,
    pub life_extension_years: f64,
    pub life_extension_pct: f64,
    /// Energy per km of the knee against the aggressive policy [%].
    pub energy_cost_pct: f64,
    /// Lateness of the knee minus the aggressive policy's [s].
    pub lateness_cost_s: f64,
}

impl KneeVersus {
    fn new(bus: &BusPolicyProblem, knee_x: &[f64]) -> Result<Self> {
        let k = bus.evaluate(knee_x)?;
        let a = bus.evaluate_policy(&Policy::builtin("aggressive")?);
        Ok(KneeVersus {
            q_loss_reduction_pct: 100.0 * (1.0 - k.q_loss_pct / a.q_loss_pct),
            life_extension_years: k.service_life_years - a.service_life_years,
            life_extension_pct: 100.0 * (k.service_life_years / a.service_life_years - 1.0),
            energy_cost_pct: 100.0 * (k.kwh_per_km / a.kwh_per_km - 1.0),
            lateness_cost_s: k.lateness_s - a.lateness_s,
            knee: TripBrief::new("knee", &k),
            aggressive: TripBrief::new("aggressive", &a),
        })
    }
}

fn front_point(
    problem: &dyn MultiObjective,
    names: &[String],
    k: usize,
    ind: &MoIndividual,
    policy_file: Option<PathBuf>,
) -> FrontPoint {
    FrontPoint {
        point: k + 1,
        variables: Named(problem.variables(&ind.genes)),
        objectives: Named(
            names
                .iter()
                .cloned()
                .zip(ind.evaluation.objectives.iter().copied())
                .collect(),
        ),
        feasible: ind.evaluation.is_feasible(),
        violation: ind.evaluation.violation,
        policy_file,
    }
}

/// The front as CSV: point, feasible, violation, the objectives, the variables, the policy.
fn front_csv(points: &[FrontPoint], names: &[String]) -> String {
    let vars: Vec<String> = points
        .first()
        .map(|p| p.variables.0.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    let mut out = format!(
        "point,feasible,violation,{},{},policy_file\n",
        names.join(","),
        vars.join(",")
    );
    for p in points {
        let cell = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
        let objs: Vec<String> = names.iter().map(|n| cell(p.objectives.get(n))).collect();
        let vs: Vec<String> = vars.iter().map(|n| cell(p.variables.get(n))).collect();
        out.push_str(&format!(
            "{},{},{},{},{},{}\n",
            p.point,
            p.feasible,
            p.violation,
            objs.join(","),
            vs.join(","),
            p.policy_file
                .as_ref()
                .map(|f| f.display().to_string())
                .unwrap_or_default()
        ));
    }
    out
}

pub fn run(args: &ParetoArgs, out: &mut dyn Write) -> Result<crate::Outcome> {
    let pp = problem_for(args)?;
    let problem = pp.problem.as_ref();
    let settings = Nsga2Settings {
        population_size: args.run.population.unwrap_or(100),
        seed: args.run.seed.unwrap_or(1),
        scramble: !args.run.unscrambled_start,
        ..Nsga2Settings::default()
    };
    let termination = args.run.termination();
    let (journal, resumed) = args.run.journal::<Nsga2Data>(&args.out)?;
    let (pool, threads) = thread_pool(args.run.threads)?;
    let result = journal.run(&pool, args.run.quiet, |observers| match resumed {
        Some(state) => nsga2::resume(problem, state, &termination, observers),
        None => nsga2::run(problem, &settings, &[], &termination, observers),
    })?;
    let interrupted = report_interrupt(result.reason, "pareto", &args.out);
    let summary = write_results(args, &pp, &result, threads, journal)?;
    finish(&summary, args.run.json, out, print_table, interrupted)
}

/// Writes the front (CSV, plots, policies, summary) through a staged directory.
fn write_results(
    args: &ParetoArgs,
    pp: &ParetoProblem,
    result: &nsga2::Nsga2Result,
    threads: usize,
    journal: Journal,
) -> Result<ParetoSummary> {
    let problem = pp.problem.as_ref();
    let names = problem.objective_names();
    // the front in increasing first objective
    let mut front: Vec<&MoIndividual> = result.front.iter().collect();
    front.sort_by(|a, b| a.evaluation.objectives[0].total_cmp(&b.evaluation.objectives[0]));
    let staged = StagedDir::new(&args.out)?;
    std::fs::create_dir_all(staged.join("policies"))
        .with_context(|| format!("creating {}", staged.join("policies").display()))?;
    let mut points = Vec::with_capacity(front.len());
    for (k, ind) in front.iter().enumerate() {
        let name = format!("pareto-{:03}", k + 1);
        let file = match problem.policy_toml(&ind.genes, &name)? {
            Some(text) => {
                let rel = Path::new("policies").join(format!("{name}.toml"));
                super::write_file(&staged.join(&rel), &text)?;
                Some(args.out.join(rel))
            }
            None => None,
        };
        points.push(front_point(problem, &names, k, ind, file));
    }
    let objectives: Vec<Vec<f64>> = front
        .iter()
        .map(|i| i.evaluation.objectives.clone())
        .collect();
    let knee_index = knee(&objectives);
    let title = format!(
        "{} on {}: Pareto front ({} points, knee marked)",
        pp.vehicle,
        pp.track,
        front.len()
    );
    let figure = pareto_front(&pp.axes, &objectives, knee_index, &title)?;
    figure.write_svg(&staged.join("front.svg"))?;
    figure.to_png(&staged.join("front.png"))?;
    super::write_file(&staged.join("front.csv"), &front_csv(&points, &names))?;
    let knee_point = knee_index
        .map(|k| front_point(problem, &names, k, front[k], points[k].policy_file.clone()));
    let versus_aggressive = match (&pp.bus, knee_index.map(|k| &front[k].genes)) {
        (Some(bus), Some(Genes::Real(x))) => Some(KneeVersus::new(bus, x)?),
        _ => None,
    };
    let d = &result.state.data.settings;
    let summary = ParetoSummary {
        method: "nsga2",
        vehicle: pp.vehicle.clone(),
        track: pp.track.clone(),
        objective_names: names,
        front: points,
        knee: knee_point,
        knee_method: KNEE_METHOD,
        evaluations: result.evaluations,
        generations: result.generations,
        wall_s: result.wall_time.as_secs_f64(),
        termination: reason_name(result.reason),
        seed: d.seed,
        population: d.population_size,
        threads,
        front_file: args.out.join("front.csv"),
        plot_file: args.out.join("front.png"),
        history_file: journal.history_file,
        checkpoint_file: journal.checkpoint_file,
        versus_aggressive,
    };
    super::write_file(
        &staged.join("knee.json"),
        &serde_json::to_string_pretty(&summary.knee)?,
    )?;
    super::write_file(
        &staged.join("summary.json"),
        &serde_json::to_string_pretty(&summary)?,
    )?;
    let inputs: Vec<(&str, &str)> = if pp.bus.is_some() {
        vec![("vehicle", &args.vehicle), ("cycle", &args.cycle)]
    } else {
        vec![("vehicle", &args.vehicle), ("track", &args.track)]
    };
    super::report::record_run(staged.path(), "pareto", &inputs)?;
    staged
        .commit()
        .context("moving the results into place (none was written)")?;
    Ok(summary)
}

fn print_table(s: &ParetoSummary, out: &mut dyn Write) -> Result<()> {
    writeln!(
        out,
        "NSGA-II on {} with {}: {} front points ({})",
        s.track,
        s.vehicle,
        s.front.len(),
        s.objective_names.join(" vs ")
    )?;
    let header: Vec<String> = s
        .objective_names
        .iter()
        .map(|n| format!("{n:>16}"))
        .collect();
    writeln!(out, "  point {} feasible", header.join(""))?;
    // decimals per column: four significant digits of the column's largest value, at least 2
    let decimals: Vec<usize> = s
        .objective_names
        .iter()
        .map(|n| {
            let top = s
                .front
                .iter()
                .filter_map(|p| p.objectives.get(n))
                .filter(|v| v.is_finite())
                .fold(0.0, |m: f64, v| m.max(v.abs()));
            if top > 0.0 {
                (3 - top.log10().floor() as i64).clamp(2, 12) as usize
            } else {
                2
            }
        })
        .collect();
    let row = |p: &FrontPoint| {
        let v: Vec<String> = s
            .objective_names
            .iter()
            .zip(&decimals)
            .map(|(n, &d)| {
                p.objectives
                    .get(n)
                    .map_or_else(|| format!("{:>16}", "-"), |v| format!("{v:>16.d$}"))
            })
            .collect();
        format!(
            "  {:>5} {} {}",
            p.point,
            v.join(""),
            if p.feasible { "yes" } else { "no" }
        )
    };
    let n = s.front.len();
    for (k, p) in s.front.iter().enumerate() {
        // the extremes, the knee and every tenth point
        let is_knee = s.knee.as_ref().is_some_and(|q| q.point == p.point);
        if k == 0 || k + 1 == n || is_knee || k % 10 == 0 {
            writeln!(out, "{}{}", row(p), if is_knee { "  <- knee" } else { "" })?;
        }
    }
    writeln!(out, "  knee: {}", s.knee_method)?;
    if let Some(v) = &s.versus_aggressive {
        print_versus(v, out)?;
    }
    writeln!(
        out,
        "  {} evaluations, {} generations, {:.2} s on {} threads ({})",
        s.evaluations, s.generations, s.wall_s, s.threads, s.termination
    )?;
    writeln!(out, "  front:    {}", s.front_file.display())?;
    writeln!(out, "  plot:     {}", s.plot_file.display())?;
    if let Some(dir) = s.front_file.parent() {
        writeln!(out, "  policies: {}", dir.join("policies").display())?;
    }
    Ok(())
}

/// The knee against the most aggressive policy, as the study states its 25 %.
fn print_versus(v: &KneeVersus, out: &mut dyn Write) -> Result<()> {
    writeln!(
        out,
        "  knee against the aggressive policy, same trip:   knee   aggressive"
    )?;
    let rows = [
        (
            "capacity loss per trip [%]",
            v.knee.q_loss_pct,
            v.aggressive.q_loss_pct,
            5,
        ),
        (
            "service life [years]",
            v.knee.service_life_years,
            v.aggressive.service_life_years,
            2,
        ),
        (
            "energy [kWh/km]",
            v.knee.kwh_per_km,
            v.aggressive.kwh_per_km,
            3,
        ),
        (
            "lateness [s]",
            v.knee.lateness_s,
            v.aggressive.lateness_s,
            1,
        ),
    ];
    for (name, k, a, p) in rows {
        writeln!(out, "    {name:<28} {k:>15.p$} {a:>12.p$}")?;
    }
    writeln!(
        out,
        "    capacity loss {:.1} % lower, life {:+.2} years ({:+.1} %), energy {:+.1} %, lateness {:+.1} s{}",
        v.q_loss_reduction_pct,
        v.life_extension_years,
        v.life_extension_pct,
        v.energy_cost_pct,
        v.lateness_cost_s,
        if v.aggressive.feasible { "" } else { " (the aggressive policy is infeasible on this trip)" }
    )?;
    Ok(())
}
