//! `ecotwin optimize [ga]`: the genetic algorithm on a lap, with progress, history,
//! checkpoint (Ctrl-C keeps the best so far and exits 130, `--resume` continues) and result
//! files.
//!
//! Files: `checkpoint.json` and `history.csv` are the run's journal, written in `--out` as
//! the run goes (every 10 generations and at the end), so that `--resume` can continue after
//! a Ctrl-C or a crash. The results (`summary.json`, `best-strategy.toml`, `best-trace.csv`,
//! the plots) are written into a staging directory beside `--out` and moved into place
//! together at the end ([`ecotwin::io::staged`]): a run that fails on the way writes none of
//! them. A new run (without `--resume`) over an unfinished checkpoint keeps it as
//! `checkpoint.json.bak`. `--resume` refuses a `--seed` or `--population` that differs from
//! the checkpoint's: a resumed run keeps its own.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use ecotwin::io::staged::{keep_backup, StagedDir};
use ecotwin::optimize::encoding::Encoding;
use ecotwin::optimize::executor::{Termination, TerminationReason};
use ecotwin::optimize::ga::{self, GaSettings, LapProblem, LapSettings};
use ecotwin::optimize::observer::{
    CheckpointObserver, HistoryObserver, Observer, ProgressObserver,
};
use ecotwin::optimize::state::{SolverData, State};
use ecotwin::sim::{simulate, SimOptions, Summary};
use ecotwin::vehicle::{presets, Vehicle};
use serde::Serialize;

/// Optimisation method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// The dynamic-programming optimum of the twin (the default): the least energy the
    /// twin allows on the run, as a distance-indexed throttle plan.
    Dp,
    /// Genetic algorithm over binary-coded pulses (the published method).
    Ga,
    /// The convex speed planner (Clarabel), driven as pulse-and-glide.
    Planner,
    /// The planner's certified lower bound on the run energy.
    Bound,
    /// The GA seeded with the DP's and the planner's plans (`ga --seed-from dp --seed-from
    /// planner`).
    Hybrid,
    /// Every method on the same run, in one table with the gap to the DP.
    Compare,
}

/// Pulse start positions: in time or at track positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IndexArg {
    Time,
    Distance,
}

/// Generations of a GA or NSGA-II run when `--generations` is not given.
pub(crate) const DEFAULT_GENERATIONS: usize = 200;

/// The options every optimiser run shares (`optimize`, `pareto`).
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Individuals per generation [default: 100; with --resume, the checkpoint's].
    #[arg(long)]
    pub population: Option<usize>,
    /// Generations after the initial one [default: 200].
    #[arg(long)]
    pub generations: Option<usize>,
    /// Stop after this many generations without improvement.
    #[arg(long)]
    pub stall_generations: Option<usize>,
    /// Stop after this much wall time [s].
    #[arg(long)]
    pub wall_time_s: Option<f64>,
    /// Random seed [default: 1; with --resume, the checkpoint's].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Start from the published unscrambled Sobol points (the same generation 0 for every
    /// seed) instead of Sobol points scrambled with the seed.
    #[arg(long)]
    pub unscrambled_start: bool,
    /// Worker threads (default: all cores). The result does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Continue from the checkpoint in the output directory (its seed and population; a
    /// different --seed or --population is refused).
    #[arg(long)]
    pub resume: bool,
    /// Print one JSON object instead of the table (the progress line still goes to stderr).
    #[arg(long)]
    pub json: bool,
    /// Hide the progress line.
    #[arg(long)]
    pub quiet: bool,
}

impl RunArgs {
    /// The evolutionary-search flags given on the command line (their names), which a
    /// method without a population (dp, planner, bound) refuses rather than ignores.
    pub(crate) fn search_flags_given(&self) -> Vec<&'static str> {
        let given = [
            ("--population", self.population.is_some()),
            ("--generations", self.generations.is_some()),
            ("--stall-generations", self.stall_generations.is_some()),
            ("--wall-time-s", self.wall_time_s.is_some()),
            ("--seed", self.seed.is_some()),
            ("--unscrambled-start", self.unscrambled_start),
            ("--resume", self.resume),
        ];
        given.iter().filter(|g| g.1).map(|g| g.0).collect()
    }

    /// Termination after `--generations`, `--stall-generations` or `--wall-time-s`, with
    /// the Ctrl-C flag.
    pub(crate) fn termination(&self) -> Termination {
        termination(
            self.generations.unwrap_or(DEFAULT_GENERATIONS),
            self.stall_generations,
            self.wall_time_s,
        )
    }

    /// The journal in `out` and, with `--resume`, the state to continue.
    pub(crate) fn journal<D: SolverData>(&self, out: &Path) -> Result<(Journal, Option<State<D>>)> {
        Journal::open::<D>(out, self.resume, self.seed, self.population)
    }
}

#[derive(Debug, Args)]
pub struct OptimizeArgs {
    /// Method: dp (the optimum), ga (the published method), planner, bound, hybrid, compare.
    #[arg(value_enum, default_value = "dp")]
    pub method: Method,
    /// Vehicle file or preset (must have a motor model).
    #[arg(long, default_value = presets::DEFAULT_VEHICLE)]
    pub vehicle: String,
    /// Track file or preset.
    #[arg(long, default_value = presets::DEFAULT_TRACK)]
    pub track: String,
    /// Reference strategy (file or preset) the improvement is measured against.
    #[arg(long, default_value = presets::DEFAULT_STRATEGY)]
    pub reference: String,
    /// Maximum number of pulses.
    #[arg(long, default_value_t = 12)]
    pub max_pulses: usize,
    /// Pulse start delays in time (s) or as track-position gaps (m).
    #[arg(long, value_enum, default_value = "time")]
    pub index: IndexArg,
    /// Distance resolution of a distance-indexed delay code [m].
    #[arg(long, default_value_t = 10.0)]
    pub distance_step_m: f64,
    /// Battery current limit [A] (default: the pack's maximum).
    #[arg(long)]
    pub current_limit_a: Option<f64>,
    /// Output directory.
    #[arg(long, default_value = "out/optimize")]
    pub out: PathBuf,
    /// GA (and hybrid): seed generation 0 with the DP's or the planner's plan, projected
    /// onto the pulse encoding (repeat the flag for both; hybrid defaults to both).
    #[arg(long, value_enum)]
    pub seed_from: Vec<super::optimum::SeedFrom>,
    #[command(flatten)]
    pub race: super::optimum::RaceArgs,
    #[command(flatten)]
    pub grid: super::optimum::GridArgs,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub robust: super::robust_opt::RobustArgs,
}

/// The JSON summary of an optimisation (also written to `summary.json`).
#[derive(Debug, Serialize)]
pub struct OptimizeSummary {
    pub method: &'static str,
    /// Genomes of generation 0 projected from other methods' plans (`--seed-from`).
    pub seeds: Vec<super::optimum::SeedReport>,
    pub vehicle: String,
    pub track: String,
    pub index: &'static str,
    pub energy_j: f64,
    pub km_per_kwh: f64,
    pub reference_energy_j: f64,
    pub reference_km_per_kwh: f64,
    /// Efficiency gain over the reference, (km/kWh / km/kWh_ref − 1)·100.
    pub improvement_pct: f64,
    /// Energy saved against the reference, (1 − E/E_ref)·100.
    pub energy_saving_pct: f64,
    /// Whether the reference run is feasible (on a race it usually is not: no improvement
    /// is then claimed).
    pub reference_feasible: bool,
    pub feasible: bool,
    pub violations: Vec<String>,
    pub max_battery_current_a: f64,
    pub current_limit_a: f64,
    /// I_max − peak current [A] (≥ 0 when the current constraint holds).
    pub current_margin_a: f64,
    pub distance_m: f64,
    pub time_s: f64,
    pub time_limit_s: Option<f64>,
    /// Time limit − lap time [s] (≥ 0 when the lap is completed in time).
    pub time_margin_s: Option<f64>,
    pub evaluations: usize,
    pub generations: usize,
    pub wall_s: f64,
    pub termination: String,
    /// The run's seed (a resumed run's own).
    pub seed: u64,
    /// The run's population size.
    pub population: usize,
    pub threads: usize,
    pub strategy_file: PathBuf,
    pub trace_file: PathBuf,
    pub history_file: PathBuf,
    pub checkpoint_file: PathBuf,
}

/// Sets the stop flag on Ctrl-C (SIGINT): the run finishes its generation, writes its
/// checkpoint and results, and the command exits 130.
pub(crate) fn stop_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // a second handler cannot be installed in one process; ignore that case
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    stop
}

/// Before a new run (no `--resume`) writes `checkpoint`: an existing checkpoint of an
/// unfinished run (stopped, out of wall time, killed, or unreadable) is kept as `.bak`, with
/// a warning; a finished run's is overwritten.
pub(crate) fn keep_unfinished<D: SolverData>(checkpoint: &Path) -> Result<()> {
    if !checkpoint.exists() {
        return Ok(());
    }
    let why = match State::<D>::from_checkpoint(checkpoint) {
        Ok(s) => match s.termination {
            None => Some(format!("generation {}, not finished", s.generation)),
            Some(t) if t.is_interruption() => {
                Some(format!("generation {}, {}", s.generation, reason_name(t)))
            }
            Some(_) => None,
        },
        Err(e) => Some(format!("unreadable: {e}")),
    };
    if let Some(why) = why {
        let bak = keep_backup(checkpoint)?;
        eprintln!(
            "warning: {} holds an unfinished run ({why}); kept as {} (rename it back and add --resume to continue it)",
            checkpoint.display(),
            bak.display()
        );
    }
    Ok(())
}

/// `--flag V` given with `--resume` must equal the checkpoint's value.
pub(crate) fn check_resumed<T: PartialEq + std::fmt::Display>(
    flag: &str,
    given: Option<T>,
    saved: T,
    checkpoint: &Path,
) -> Result<()> {
    match given {
        Some(v) if v != saved => bail!(
            "{flag} {v} conflicts with the checkpoint {} ({flag} {saved}): a resumed run keeps its own; drop {flag}, or start a new run without --resume",
            checkpoint.display()
        ),
        _ => Ok(()),
    }
}

/// `snake_case` name of a termination reason.
pub(crate) fn reason_name(r: TerminationReason) -> String {
    serde_json::to_value(r)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// The rayon pool of `--threads` (default: all cores) and its size.
pub(crate) fn thread_pool(threads: Option<usize>) -> Result<(rayon::ThreadPool, usize)> {
    let threads = threads.unwrap_or_else(rayon::current_num_threads).max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    Ok((pool, threads))
}

/// Termination after `generations` (or stall, or wall time), with the Ctrl-C flag.
pub(crate) fn termination(
    generations: usize,
    stall_generations: Option<usize>,
    wall_time_s: Option<f64>,
) -> Termination {
    Termination {
        max_generations: generations,
        stall_generations,
        wall_time: wall_time_s.map(Duration::from_secs_f64),
        stop: Some(stop_flag()),
    }
}

/// The journal of a run in `--out`: `checkpoint.json` and `history.csv`.
pub(crate) struct Journal {
    pub history_file: PathBuf,
    pub checkpoint_file: PathBuf,
}

impl Journal {
    /// Makes `out`; with `resume`, loads the checkpoint and refuses a `--seed` or
    /// `--population` other than its own; without, keeps an unfinished checkpoint as `.bak`.
    pub(crate) fn open<D: SolverData>(
        out: &Path,
        resume: bool,
        seed: Option<u64>,
        population: Option<usize>,
    ) -> Result<(Self, Option<State<D>>)> {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let journal = Journal {
            history_file: out.join("history.csv"),
            checkpoint_file: out.join("checkpoint.json"),
        };
        let ck = &journal.checkpoint_file;
        let state = if resume {
            let state = State::<D>::from_checkpoint(ck)?;
            check_resumed("--seed", seed, state.data.seed(), ck)?;
            check_resumed("--population", population, state.data.population_size(), ck)?;
            Some(state)
        } else {
            keep_unfinished::<D>(ck)?;
            None
        };
        Ok((journal, state))
    }

    /// Runs `f` on `pool` with the progress line (unless `quiet`), and the history and
    /// checkpoint written every 10 generations and at the end.
    pub(crate) fn run<T: Send>(
        &self,
        pool: &rayon::ThreadPool,
        quiet: bool,
        f: impl FnOnce(&mut [&mut dyn Observer]) -> ecotwin::Result<T> + Send,
    ) -> Result<T> {
        let mut progress = ProgressObserver::new(!quiet);
        let mut history = HistoryObserver::new(&self.history_file, 10);
        let mut checkpoint = CheckpointObserver::new(&self.checkpoint_file, 10);
        Ok(pool.install(|| {
            let mut observers: [&mut dyn Observer; 3] =
                [&mut progress, &mut history, &mut checkpoint];
            f(&mut observers)
        })?)
    }
}

/// Says how to continue an interrupted run; true when it was.
pub(crate) fn report_interrupt(reason: TerminationReason, command: &str, out: &Path) -> bool {
    let interrupted = reason == TerminationReason::Stopped;
    if interrupted {
        eprintln!(
            "interrupted: the results so far are kept; continue with `ecotwin {command} --resume --out {}`",
            out.display()
        );
    }
    interrupted
}

pub fn run(args: &OptimizeArgs, out: &mut dyn Write) -> Result<crate::Outcome> {
    if args.robust.robust {
        return super::robust_opt::run(args, out);
    }
    match args.method {
        Method::Ga | Method::Hybrid => run_ga(args, out),
        m => super::optimum::run(args, m, out),
    }
}

/// `optimize ga` and `optimize hybrid`.
fn run_ga(args: &OptimizeArgs, out: &mut dyn Write) -> Result<crate::Outcome> {
    let prepared = super::optimum::prepare(args)?;
    let car = Box::new(prepared.car.clone());
    let track = prepared.track.clone();
    let reference = prepared.reference.clone();
    let encoding = match args.index {
        IndexArg::Time => Encoding::time(args.max_pulses),
        IndexArg::Distance => Encoding::distance(args.max_pulses, args.distance_step_m),
    };
    let lap = LapSettings {
        current_limit_a: args.current_limit_a,
        reference: ga::Reference::Strategy(reference.clone()),
        lap_stop: prepared.opts.lap_stop,
        ..LapSettings::default()
    };
    let problem = LapProblem::new((*car).clone(), track.clone(), encoding.clone(), &lap)?;
    let mut from = args.seed_from.clone();
    if args.method == Method::Hybrid && from.is_empty() {
        from = vec![
            super::optimum::SeedFrom::Dp,
            super::optimum::SeedFrom::Planner,
        ];
    }
    let (seeded, seed_reports) = if from.is_empty() || args.run.resume {
        (Vec::new(), Vec::new())
    } else {
        super::optimum::seeds(&prepared, &encoding, &from, &args.grid, args.run.quiet)?
    };
    let settings = GaSettings {
        population_size: args.run.population.unwrap_or(100),
        seed: args.run.seed.unwrap_or(1),
        scramble: !args.run.unscrambled_start,
        ..GaSettings::default()
    };
    let termination = args.run.termination();
    let (journal, resumed) = args.run.journal::<ga::GaData>(&args.out)?;
    let (pool, threads) = thread_pool(args.run.threads)?;
    let result = journal.run(&pool, args.run.quiet, |observers| match resumed {
        Some(state) => ga::resume(&problem, state, &termination, observers),
        None => ga::run_from(&problem, &settings, &seeded, &termination, observers),
    })?;
    let interrupted = report_interrupt(result.reason, "optimize ga", &args.out);
    let best = result
        .best_strategy
        .clone()
        .context("the GA returned no strategy")?;
    // re-simulate the best plan and the reference exactly as `simulate` does
    let vehicle = Vehicle::SemCar(car);
    let opts = SimOptions {
        record_trace: true,
        ..prepared.opts.clone()
    };
    let (sum, trace) = simulate(&vehicle, &track, &best, &opts)?;
    let (ref_sum, ref_trace) = simulate(&vehicle, &track, &reference, &opts)?;
    let run_settings = &result.state.data.settings;
    let mut best_named = best.clone();
    best_named.description = format!(
        "GA best on {} (seed {}, {} generations, population {}): {:.1} J, {:.1} km/kWh",
        track.meta.name,
        run_settings.seed,
        result.generations,
        run_settings.population_size,
        sum.energy_j,
        sum.km_per_kwh
    );
    let staged = StagedDir::new(&args.out)?;
    let files = ResultFiles {
        strategy: args.out.join("best-strategy.toml"),
        trace: args.out.join("best-trace.csv"),
        history: journal.history_file,
        checkpoint: journal.checkpoint_file,
    };
    super::write_file(&staged.join("best-strategy.toml"), &best_named.to_toml()?)?;
    super::write_file(&staged.join("best-trace.csv"), &trace.to_csv())?;
    let lap = |label: &str, t: &ecotwin::sim::Trace| {
        (
            label.to_string(),
            t.rows.iter().map(|r| r.distance_m).collect::<Vec<_>>(),
            t.rows.iter().map(|r| r.speed_mps).collect::<Vec<_>>(),
            t.rows.iter().map(|r| r.throttle).collect::<Vec<_>>(),
        )
    };
    let figure = ecotwin::plot::lap_comparison(
        &[
            lap(
                &format!("reference ({:.0} J)", ref_sum.energy_j),
                &ref_trace,
            ),
            lap(&format!("GA best ({:.0} J)", sum.energy_j), &trace),
        ],
        &format!("{}: reference and optimised lap", track.meta.name),
    )?;
    figure.write_svg(&staged.join("lap-comparison.svg"))?;
    figure.to_png(&staged.join("lap-comparison.png"))?;
    let mut summary = make_summary(args, &sum, &ref_sum, &result, threads, files);
    summary.seeds = seed_reports;
    super::write_file(
        &staged.join("summary.json"),
        &serde_json::to_string_pretty(&summary)?,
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
    staged
        .commit()
        .context("moving the results into place (none was written)")?;
    finish(&summary, args.run.json, out, print_table, interrupted)
}

/// Prints the summary as JSON or as a table, and maps an interruption to its outcome.
pub(crate) fn finish<S: Serialize>(
    summary: &S,
    json: bool,
    out: &mut dyn Write,
    table: impl FnOnce(&S, &mut dyn Write) -> Result<()>,
    interrupted: bool,
) -> Result<crate::Outcome> {
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(summary)?)?;
    } else {
        table(summary, out)?;
    }
    Ok(if interrupted {
        crate::Outcome::Interrupted
    } else {
        crate::Outcome::Completed
    })
}

/// Where the results of a run are, after the commit.
struct ResultFiles {
    strategy: PathBuf,
    trace: PathBuf,
    history: PathBuf,
    checkpoint: PathBuf,
}

fn make_summary(
    args: &OptimizeArgs,
    sum: &Summary,
    reference: &Summary,
    result: &ga::GaResult,
    threads: usize,
    files: ResultFiles,
) -> OptimizeSummary {
    OptimizeSummary {
        method: if args.method == Method::Hybrid {
            "hybrid"
        } else {
            "ga"
        },
        seeds: Vec::new(),
        vehicle: sum.vehicle.clone(),
        track: sum.track.clone(),
        index: match args.index {
            IndexArg::Time => "time",
            IndexArg::Distance => "distance",
        },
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
        distance_m: sum.distance_m,
        time_s: sum.time_s,
        time_limit_s: sum.time_limit_s,
        time_margin_s: sum.time_limit_s.map(|t| t - sum.time_s),
        evaluations: result.evaluations,
        generations: result.generations,
        wall_s: result.wall_time.as_secs_f64(),
        termination: reason_name(result.reason),
        seed: result.state.data.settings.seed,
        population: result.state.data.settings.population_size,
        threads,
        strategy_file: files.strategy,
        trace_file: files.trace,
        history_file: files.history,
        checkpoint_file: files.checkpoint,
    }
}

fn print_table(s: &OptimizeSummary, out: &mut dyn Write) -> Result<()> {
    writeln!(
        out,
        "GA on {} with {} ({}-indexed pulses)",
        s.track, s.vehicle, s.index
    )?;
    super::optimum::print_head(
        out,
        &super::optimum::Head {
            column: "best",
            reference_energy_j: s.reference_energy_j,
            energy_j: s.energy_j,
            reference_km_per_kwh: s.reference_km_per_kwh,
            km_per_kwh: s.km_per_kwh,
            improvement_pct: s.improvement_pct,
            reference_feasible: s.reference_feasible,
            max_battery_current_a: s.max_battery_current_a,
            current_limit_a: s.current_limit_a,
            time_label: "lap time [s]",
            time_s: s.time_s,
            time_limit_s: s.time_limit_s,
        },
    )?;
    super::optimum::print_feasible(out, s.feasible, &s.violations)?;
    writeln!(
        out,
        "  {} evaluations, {} generations, {:.2} s on {} threads ({})",
        s.evaluations, s.generations, s.wall_s, s.threads, s.termination
    )?;
    writeln!(out, "  strategy: {}", s.strategy_file.display())?;
    writeln!(out, "  trace:    {}", s.trace_file.display())?;
    writeln!(out, "  history:  {}", s.history_file.display())?;
    if let Some(dir) = s.strategy_file.parent() {
        writeln!(
            out,
            "  plot:     {}",
            dir.join("lap-comparison.png").display()
        )?;
    }
    Ok(())
}
