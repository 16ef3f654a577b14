//! `ecotwin optimize dp|planner|bound|compare` (and the seeds of `ga --seed-from`,
//! `hybrid`): the optimum of the twin, the convex planner and its bound, and every method
//! side by side on the same run.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use ecotwin::io::staged::StagedDir;
use ecotwin::optimize::dp::{optimize_run, DpEvent, DpResult, DpSettings, Plant};
use ecotwin::optimize::encoding::{Encoding, Genome};
use ecotwin::optimize::planner::pulse::{pulse_plan, PulsePlan, PulseSettings};
use ecotwin::optimize::planner::{plan_speed, PlannerSettings, SpeedPlan};
use ecotwin::optimize::project::project;
use ecotwin::sim::forward::simulate_plan;
use ecotwin::sim::{LapStop, SimOptions, Summary, Trace};
use ecotwin::strategy::Strategy;
use ecotwin::track::Track;
use ecotwin::vehicle::{SemCar, Vehicle};
use serde::Serialize;

use super::optimize::{Method, OptimizeArgs};

/// Races: laps and the urban-concept stop (every method).
#[derive(Debug, Args)]
pub struct RaceArgs {
    /// Laps of the run (default: the track's, 1 for the shipped tracks). The time limit is
    /// that of the whole attempt (the track's average-speed rule over every lap).
    #[arg(long)]
    pub laps: Option<u32>,
    /// Stop once per lap (the urban-concept rule): brake to rest, wait, start again.
    #[arg(long)]
    pub lap_stop: bool,
    /// Where the stop is, from the start of each lap [m] (with --lap-stop).
    #[arg(long, default_value_t = 0.0)]
    pub stop_position_m: f64,
    /// Standstill time of each stop [s] (with --lap-stop).
    #[arg(long, default_value_t = 0.0)]
    pub stop_dwell_s: f64,
    /// Braking deceleration into each stop [m/s²] (with --lap-stop).
    #[arg(long, default_value_t = 1.5)]
    pub stop_decel_mps2: f64,
}

/// The DP's grid (dp, hybrid, compare).
#[derive(Debug, Args)]
pub struct GridArgs {
    /// DP stage length [m].
    #[arg(long, default_value_t = DpSettings::default().ds_m)]
    pub ds_m: f64,
    /// DP speed spacing [m/s].
    #[arg(long, default_value_t = DpSettings::default().dv_mps)]
    pub dv_mps: f64,
    /// DP throttle levels besides coasting.
    #[arg(long, default_value_t = DpSettings::default().throttle_levels)]
    pub throttle_levels: usize,
}

/// Where the GA's seeds come from (`ga --seed-from`, `hybrid`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SeedFrom {
    /// The DP optimum's plan, projected onto the pulse encoding.
    Dp,
    /// The planner's pulse-and-glide plan, projected onto the pulse encoding.
    Planner,
}

/// The car, the track (with its laps), the reference and the run's options.
pub struct Prepared {
    pub car: SemCar,
    pub track: Track,
    pub reference: Strategy,
    /// Options of every re-simulation (no trace).
    pub opts: SimOptions,
}

/// Loads the inputs of an optimisation and applies `--laps` and `--lap-stop`.
pub fn prepare(args: &OptimizeArgs) -> Result<Prepared> {
    let Vehicle::SemCar(car) = super::load_vehicle_to_simulate(&args.vehicle, "optimize")? else {
        bail!("vehicle `{}` has no motor model: the optimiser needs a throttle-driven car (e.g. sem-uc)", args.vehicle);
    };
    let mut track = super::load_track(&args.track)?;
    if let Some(n) = args.race.laps {
        if !(1..=100).contains(&n) {
            bail!("--laps {n}: expected 1 to 100 laps");
        }
        if n > 1 && !track.meta.closed_loop {
            bail!(
                "--laps {n}: track `{}` is not a closed loop",
                track.meta.name
            );
        }
        track.meta.laps = n;
    }
    if track.time_limit_s().is_none() {
        bail!("track `{}` has no time limit (time_limit_s or min_average_speed_kmh): the run time is the optimisers' constraint", track.meta.name);
    }
    let lap_stop = lap_stop(args, &track)?;
    let opts = SimOptions {
        current_limit_a: args.current_limit_a,
        lap_stop,
        ..SimOptions::default()
    };
    opts.validate()?;
    Ok(Prepared {
        car: *car,
        track,
        reference: super::load_strategy(&args.reference)?,
        opts,
    })
}

fn lap_stop(args: &OptimizeArgs, track: &Track) -> Result<Option<LapStop>> {
    let r = &args.race;
    if !r.lap_stop {
        return Ok(None);
    }
    let lap = track.meta.lap_length_m;
    super::simulate::check_range("--stop-position-m", r.stop_position_m, 0.0, lap)?;
    super::simulate::check_range("--stop-dwell-s", r.stop_dwell_s, 0.0, 3600.0)?;
    super::simulate::check_range("--stop-decel-mps2", r.stop_decel_mps2, 0.1, 10.0)?;
    Ok(Some(LapStop {
        position_m: r.stop_position_m,
        dwell_s: r.stop_dwell_s,
        decel_mps2: r.stop_decel_mps2,
    }))
}

impl Prepared {
    /// The DP's settings for this run.
    pub fn dp_settings(&self, g: &GridArgs) -> DpSettings {
        DpSettings {
            ds_m: g.ds_m,
            dv_mps: g.dv_mps,
            throttle_levels: g.throttle_levels,
            current_limit_a: self.opts.current_limit_a,
            lap_stop: self.opts.lap_stop,
            ..DpSettings::default()
        }
    }

    /// A plan run by the twin to the line, with its trace.
    pub fn resim(&self, s: &Strategy) -> (Summary, Trace) {
        let o = SimOptions {
            record_trace: true,
            ..self.opts.clone()
        };
        simulate_plan(&self.car, &self.track, &s.plan(), &s.name, &o)
    }
}

/// The DP, with a progress line on stderr unless `quiet` or stderr is not a terminal.
pub fn run_dp(p: &Prepared, settings: &DpSettings, quiet: bool) -> Result<DpResult> {
    use std::io::IsTerminal;
    let quiet = quiet || !std::io::stderr().is_terminal();
    let mut lambdas = 0;
    let r = optimize_run(&p.car, &p.track, settings, &mut |e| {
        if quiet {
            return;
        }
        match e {
            DpEvent::Tabulating {
                stages,
                nodes,
                controls,
                ..
            } => eprint!("\rdp: tabulating {stages} stages × {nodes} speeds × {controls} controls"),
            DpEvent::Lambda {
                lambda_j_per_s,
                time_s,
            } => {
                lambdas += 1;
                eprint!(
                    "\rdp: λ #{lambdas:<3} {lambda_j_per_s:>10.3} J/s → run time {time_s:>8.2} s          "
                );
            }
            DpEvent::Resimulated { energy_j, time_s } => {
                eprint!("\rdp: re-simulated {energy_j:.1} J in {time_s:.2} s                    ")
            }
        }
    })?;
    if !quiet {
        eprintln!();
    }
    Ok(r)
}

/// The convex plan and its pulse-and-glide plan.
pub fn run_planner(p: &Prepared) -> Result<(SpeedPlan, PulsePlan)> {
    let settings = PlannerSettings {
        initial_speed_mps: p.opts.initial_speed_mps,
        lap_stop: p.opts.lap_stop,
        ..PlannerSettings::default()
    };
    let plan = plan_speed(Plant::Sem(&p.car), &p.track, &settings)?;
    let pulse = pulse_plan(&p.car, &p.track, &plan, &PulseSettings::default(), &p.opts)?;
    Ok((plan, pulse))
}

/// One seed of the GA and how it was made.
#[derive(Debug, Clone, Serialize)]
pub struct SeedReport {
    pub from: SeedFrom,
    /// The source plan's re-simulated energy [J].
    pub source_energy_j: f64,
    /// The projected genome's re-simulated energy [J] and feasibility.
    pub projected_energy_j: f64,
    pub projected_feasible: bool,
    /// Throttle stretches of the source, and those left out for want of pulses.
    pub stretches: usize,
    pub dropped: usize,
    /// How much the holds were lengthened to make the projection feasible.
    pub hold_scale: f64,
}

/// The GA's seeds from the DP's and the planner's plans, projected onto `encoding`.
pub fn seeds(
    p: &Prepared,
    encoding: &Encoding,
    from: &[SeedFrom],
    grid: &GridArgs,
    quiet: bool,
) -> Result<(Vec<Genome>, Vec<SeedReport>)> {
    let mut genomes = Vec::new();
    let mut reports = Vec::new();
    for &f in from {
        let source = match f {
            SeedFrom::Dp => run_dp(p, &p.dp_settings(grid), quiet)?.strategy,
            SeedFrom::Planner => run_planner(p)?.1.strategy,
        };
        let proj = project(&p.car, &p.track, &source, encoding, &p.opts)?;
        let (src, _) = p.resim(&source);
        let (got, _) = p.resim(&encoding.strategy(&proj.genome, "seed"));
        reports.push(SeedReport {
            from: f,
            source_energy_j: src.energy_j,
            projected_energy_j: got.energy_j,
            projected_feasible: got.feasible,
            stretches: proj.stretches,
            dropped: proj.dropped,
            hold_scale: proj.hold_scale,
        });
        genomes.push(proj.genome);
    }
    Ok((genomes, reports))
}

/// The summary of one method's plan (also `summary.json`).
#[derive(Debug, Serialize)]
pub struct PlanSummary {
    pub method: &'static str,
    pub vehicle: String,
    pub track: String,
    pub laps: u32,
    pub energy_j: f64,
    pub km_per_kwh: f64,
    pub reference_energy_j: f64,
    pub reference_km_per_kwh: f64,
    pub improvement_pct: f64,
    pub energy_saving_pct: f64,
    /// Whether the reference run is feasible (a one-lap reference over several laps, or
    /// with stops, usually is not: its improvement is then no measure).
    pub reference_feasible: bool,
    pub feasible: bool,
    pub violations: Vec<String>,
    pub max_battery_current_a: f64,
    pub current_limit_a: f64,
    pub current_margin_a: f64,
    pub time_s: f64,
    pub time_limit_s: Option<f64>,
    pub time_margin_s: Option<f64>,
    pub pulses: usize,
    /// Battery energy of each lap [J] (the re-simulated run's).
    pub lap_energy_j: Vec<f64>,
    pub wall_s: f64,
    /// What the method itself reports (the DP's own value, the bound, …).
    pub details: serde_json::Value,
    pub strategy_file: PathBuf,
    pub trace_file: PathBuf,
}

/// Stretches of positive throttle in a run.
pub fn pulses(trace: &Trace) -> usize {
    let mut n = 0;
    let mut on = false;
    for r in &trace.rows {
        let now = r.throttle > 0.005;
        if now && !on {
            n += 1;
        }
        on = now;
    }
    n
}

/// The battery energy of each lap of a run [J].
pub fn lap_energies(trace: &Trace, lap_m: f64, laps: u32) -> Vec<f64> {
    let at = |s: f64| {
        trace
            .rows
            .iter()
            .find(|r| r.distance_m >= s - 1e-6)
            .or(trace.rows.last())
            .map_or(0.0, |r| r.energy.get(ecotwin::sim::Flow::BatteryTerminal))
    };
    (0..laps)
        .map(|j| at((j + 1) as f64 * lap_m) - if j == 0 { 0.0 } else { at(j as f64 * lap_m) })
        .collect()
}

/// (label, distance, speed, throttle) of a run, for the lap figure.
pub type LapLine = (String, Vec<f64>, Vec<f64>, Vec<f64>);

pub fn lap_line(label: &str, t: &Trace) -> LapLine {
    (
        label.to_string(),
        t.rows.iter().map(|r| r.distance_m).collect(),
        t.rows.iter().map(|r| r.speed_mps).collect(),
        t.rows.iter().map(|r| r.throttle).collect(),
    )
}

#[allow(clippy::too_many_arguments)]
fn summary(
    method: &'static str,
    p: &Prepared,
    sum: &Summary,
    trace: &Trace,
    reference: &Summary,
    wall_s: f64,
    details: serde_json::Value,
    out: &Path,
) -> PlanSummary {
    PlanSummary {
        method,
        vehicle: sum.vehicle.clone(),
        track: sum.track.clone(),
        laps: p.track.meta.laps,
        energy_j: sum.energy_j,
        km_per_kwh: sum.km_per_kwh,
        reference_energy_j: reference.energy_j,
        reference_km_per_kwh: reference.km_per_kwh,
        improvement_pct: 100.0 * (sum.km_per_kwh / reference.km_per_kwh - 1.0),
        energy_saving_pct: 100.0 * (1.0 - sum.energy_j / reference.energy_j),
        reference_feasible: reference.feasible,
        feasible: sum.feasible,
        violations: sum.violations.clone(),
        max_battery_current_a: sum.max_battery_current_a,
        current_limit_a: sum.current_limit_a,
        current_margin_a: sum.current_limit_a - sum.max_battery_current_a,
        time_s: sum.time_s,
        time_limit_s: sum.time_limit_s,
        time_margin_s: sum.time_limit_s.map(|t| t - sum.time_s),
        pulses: pulses(trace),
        lap_energy_j: lap_energies(trace, p.track.meta.lap_length_m, p.track.meta.laps),
        wall_s,
        details,
        strategy_file: out.join("best-strategy.toml"),
        trace_file: out.join("best-trace.csv"),
    }
}

/// Writes a method's plan, trace, figure, summary and run record into `out`, all or none.
fn write_plan(
    args: &OptimizeArgs,
    p: &Prepared,
    strategy: &Strategy,
    trace: &Trace,
    lines: &[LapLine],
    summary: &PlanSummary,
) -> Result<()> {
    let staged = StagedDir::new(&args.out)?;
    super::write_file(&staged.join("best-strategy.toml"), &strategy.to_toml()?)?;
    super::write_file(&staged.join("best-trace.csv"), &trace.to_csv())?;
    let figure = ecotwin::plot::lap_comparison(
        lines,
        &format!("{}: {} plan", p.track.meta.name, summary.method),
    )?;
    figure.write_svg(&staged.join("lap-comparison.svg"))?;
    figure.to_png(&staged.join("lap-comparison.png"))?;
    super::write_file(
        &staged.join("summary.json"),
        &super::json("summary", summary)?,
    )?;
    super::report::record_run(
        staged.path(),
        "optimize",
        &[
            ("vehicle", &args.vehicle),
            ("track", &args.track),
            ("reference", &args.reference),
        ],
    )?;
    staged.commit()?;
    Ok(())
}

/// `optimize dp|planner|bound|compare`.
pub fn run(args: &OptimizeArgs, method: Method, out: &mut dyn Write) -> Result<crate::Outcome> {
    refuse_search_flags(args, method)?;
    let p = prepare(args)?;
    if let Some(threads) = args.run.threads {
        // one command per process: the global pool serves the DP's stage sweep
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build_global()
            .context("setting up the worker threads")?;
    }
    match method {
        Method::Dp => dp(args, &p, out)?,
        Method::Planner => planner(args, &p, out)?,
        Method::Bound => bound(args, &p, out)?,
        Method::Compare => super::compare::run(args, &p, out)?,
        Method::Ga | Method::Hybrid => unreachable!("the GA methods run in optimize.rs"),
    }
    Ok(crate::Outcome::Completed)
}

/// dp, planner and bound have no population: the GA's flags are refused, not ignored
/// (compare passes them to its GA runs, but cannot resume).
fn refuse_search_flags(args: &OptimizeArgs, method: Method) -> Result<()> {
    let mut given = args.run.search_flags_given();
    if !args.seed_from.is_empty() {
        given.push("--seed-from");
    }
    if method == Method::Compare {
        given.retain(|f| *f == "--resume" || *f == "--seed-from");
    }
    if given.is_empty() {
        return Ok(());
    }
    let name = format!("{method:?}").to_lowercase();
    anyhow::bail!(
        "`optimize {name}` does not take {}: {} for the genetic algorithm (`optimize ga` or `optimize hybrid`)",
        given.join(", "),
        if given.len() == 1 { "it is" } else { "they are" }
    )
}

fn dp(args: &OptimizeArgs, p: &Prepared, out: &mut dyn Write) -> Result<()> {
    let clock = Instant::now();
    let r = run_dp(p, &p.dp_settings(&args.grid), args.run.quiet)?;
    let (sum, trace) = p.resim(&r.strategy);
    let (ref_sum, ref_trace) = p.resim(&p.reference);
    let details = serde_json::json!({
        "dp_energy_j": r.path.energy_j,
        "dp_time_s": r.path.time_s,
        "resim_gap_pct": 100.0 * r.resim_gap_rel(),
        "lambda_j_per_s": r.path.lambda_j_per_s,
        "ds_m": r.grid.ds_m,
        "dv_mps": r.grid.dv_mps,
        "stages": r.grid.stages,
        "speed_nodes": r.grid.nodes,
        "throttle_levels": args.grid.throttle_levels,
        "lambda_iterations": r.lambda_iterations,
        "table_bytes": r.table_bytes,
        "tabulate_s": r.tabulate_s,
    });
    let s = summary(
        "dp",
        p,
        &sum,
        &trace,
        &ref_sum,
        clock.elapsed().as_secs_f64(),
        details,
        &args.out,
    );
    let lines = [
        lap_line(
            &format!("reference ({:.0} J)", ref_sum.energy_j),
            &ref_trace,
        ),
        lap_line(&format!("DP optimum ({:.0} J)", sum.energy_j), &trace),
    ];
    write_plan(args, p, &r.strategy, &trace, &lines, &s)?;
    if args.run.json {
        writeln!(out, "{}", super::json("summary", &s)?)?;
        return Ok(());
    }
    print_plan(&s, out)?;
    writeln!(
        out,
        "  DP's own value {:.1} J in {:.2} s (re-simulated {:+.3} %); grid {} stages × {} speeds (Δs {:.3} m, Δv {:.3} m/s), λ = {:.2} J/s",
        r.path.energy_j,
        r.path.time_s,
        100.0 * r.resim_gap_rel(),
        r.grid.stages,
        r.grid.nodes,
        r.grid.ds_m,
        r.grid.dv_mps,
        r.path.lambda_j_per_s
    )?;
    print_files(&args.out, out)
}

fn planner(args: &OptimizeArgs, p: &Prepared, out: &mut dyn Write) -> Result<()> {
    let clock = Instant::now();
    let (plan, pulse) = run_planner(p)?;
    let (sum, trace) = p.resim(&pulse.strategy);
    let (ref_sum, ref_trace) = p.resim(&p.reference);
    let details = serde_json::json!({
        "bound_j": plan.bound_j,
        "planned_time_s": plan.time_s,
        "clarabel_status": plan.status,
        "clarabel_iterations": plan.iterations,
        "solve_s": plan.solve_s,
        "pulse_current_a": pulse.current_a,
        "band_mps": pulse.band_mps,
        "speed_scale": pulse.speed_scale,
        "candidates": pulse.evaluations,
    });
    let s = summary(
        "planner",
        p,
        &sum,
        &trace,
        &ref_sum,
        clock.elapsed().as_secs_f64(),
        details,
        &args.out,
    );
    let planned = (
        format!("planned speed (bound {:.0} J)", plan.bound_j),
        plan.distance_m.clone(),
        plan.speed_mps.clone(),
        vec![0.0; plan.distance_m.len()],
    );
    let lines = [
        lap_line(
            &format!("reference ({:.0} J)", ref_sum.energy_j),
            &ref_trace,
        ),
        planned,
        lap_line(&format!("pulse-and-glide ({:.0} J)", sum.energy_j), &trace),
    ];
    write_plan(args, p, &pulse.strategy, &trace, &lines, &s)?;
    if args.run.json {
        writeln!(out, "{}", super::json("summary", &s)?)?;
        return Ok(());
    }
    print_plan(&s, out)?;
    writeln!(
        out,
        "  lower bound {:.1} J (Clarabel {}, {} iterations, {:.3} s); pulses at {:.1} A per motor, band ±{:.2} m/s",
        plan.bound_j, plan.status, plan.iterations, plan.solve_s, pulse.current_a, pulse.band_mps
    )?;
    print_files(&args.out, out)
}

fn bound(args: &OptimizeArgs, p: &Prepared, out: &mut dyn Write) -> Result<()> {
    let settings = PlannerSettings {
        initial_speed_mps: p.opts.initial_speed_mps,
        lap_stop: p.opts.lap_stop,
        ..PlannerSettings::default()
    };
    let plan = plan_speed(Plant::Sem(&p.car), &p.track, &settings)?;
    let o = serde_json::json!({
        "method": "bound",
        "track": p.track.meta.name,
        "laps": p.track.meta.laps,
        "bound_j": plan.bound_j,
        "km_per_kwh_at_most": ecotwin::sim::km_per_kwh(p.track.run_distance_m(), plan.bound_j),
        "planned_time_s": plan.time_s,
        "clarabel_status": plan.status,
        "clarabel_iterations": plan.iterations,
        "solve_s": plan.solve_s,
        "wall_s": plan.wall_s,
    });
    if args.run.json {
        writeln!(out, "{}", super::json("bound", &o)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "lower bound on {} ({}): {:.1} J, so at most {:.1} km/kWh (Clarabel {}, {} iterations, {:.3} s)",
        p.track.meta.name,
        laps_text(p.track.meta.laps),
        plan.bound_j,
        ecotwin::sim::km_per_kwh(p.track.run_distance_m(), plan.bound_j),
        plan.status,
        plan.iterations,
        plan.solve_s
    )?;
    Ok(())
}

/// "1 lap", "3 laps".
pub fn laps_text(laps: u32) -> String {
    if laps == 1 {
        "1 lap".to_string()
    } else {
        format!("{laps} laps")
    }
}

/// The common table of a plan.
pub fn print_plan(s: &PlanSummary, out: &mut dyn Write) -> Result<()> {
    writeln!(
        out,
        "{} on {} with {} ({})",
        s.method,
        s.track,
        s.vehicle,
        laps_text(s.laps)
    )?;
    print_head(
        out,
        &Head {
            column: "plan",
            reference_energy_j: s.reference_energy_j,
            energy_j: s.energy_j,
            reference_km_per_kwh: s.reference_km_per_kwh,
            km_per_kwh: s.km_per_kwh,
            improvement_pct: s.improvement_pct,
            reference_feasible: s.reference_feasible,
            max_battery_current_a: s.max_battery_current_a,
            current_limit_a: s.current_limit_a,
            time_label: "run time [s]",
            time_s: s.time_s,
            time_limit_s: s.time_limit_s,
        },
    )?;
    writeln!(out, "  pulses                          {:>11}", s.pulses)?;
    if s.lap_energy_j.len() > 1 {
        let laps: Vec<String> = s.lap_energy_j.iter().map(|e| format!("{e:.0}")).collect();
        writeln!(out, "  energy per lap [J]   {}", laps.join(" "))?;
    }
    print_feasible(out, s.feasible, &s.violations)?;
    writeln!(out, "  wall time {:.2} s", s.wall_s)?;
    Ok(())
}

/// The rows every optimiser's table starts with: the plan against the reference.
pub struct Head<'a> {
    /// Heading of the plan's column (`plan`, `best`).
    pub column: &'a str,
    pub reference_energy_j: f64,
    pub energy_j: f64,
    pub reference_km_per_kwh: f64,
    pub km_per_kwh: f64,
    pub improvement_pct: f64,
    pub reference_feasible: bool,
    pub max_battery_current_a: f64,
    pub current_limit_a: f64,
    pub time_label: &'a str,
    pub time_s: f64,
    pub time_limit_s: Option<f64>,
}

/// Energy, km/kWh (an improvement only over a feasible reference), the judged battery
/// current and the time, as every optimiser's table prints them.
pub fn print_head(out: &mut dyn Write, h: &Head) -> Result<()> {
    writeln!(out, "                      reference {:>11}", h.column)?;
    writeln!(
        out,
        "  energy [J]        {:>11.1} {:>11.1}",
        h.reference_energy_j, h.energy_j
    )?;
    let versus = if h.reference_feasible {
        format!("({:+.1} %)", h.improvement_pct)
    } else {
        "(the reference is infeasible on this run: no improvement is claimed)".to_string()
    };
    writeln!(
        out,
        "  km/kWh            {:>11.1} {:>11.1}   {versus}",
        h.reference_km_per_kwh, h.km_per_kwh
    )?;
    writeln!(
        out,
        "  battery current [A]             {:>11.2}   (limit {:.1}, mean over the pulse window)",
        h.max_battery_current_a, h.current_limit_a
    )?;
    let limit = h
        .time_limit_s
        .map(|t| format!("   (limit {t:.1})"))
        .unwrap_or_default();
    writeln!(out, "  {:<32}{:>11.1}{limit}", h.time_label, h.time_s)?;
    Ok(())
}

/// The feasibility row and one line per violation.
pub fn print_feasible(out: &mut dyn Write, feasible: bool, violations: &[String]) -> Result<()> {
    writeln!(
        out,
        "  feasible                        {:>11}",
        if feasible { "yes" } else { "no" }
    )?;
    for v in violations {
        writeln!(out, "    violation: {v}")?;
    }
    Ok(())
}

fn print_files(dir: &Path, out: &mut dyn Write) -> Result<()> {
    writeln!(
        out,
        "  strategy: {}",
        dir.join("best-strategy.toml").display()
    )?;
    writeln!(out, "  trace:    {}", dir.join("best-trace.csv").display())?;
    writeln!(
        out,
        "  plot:     {}",
        dir.join("lap-comparison.png").display()
    )?;
    Ok(())
}
