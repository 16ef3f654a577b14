//! `ecotwin`: command-line front end of the ecotwin library.

mod cli;

use std::io::Write;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "ecotwin",
    version,
    about = "Eco-driving optimiser on a checkable EV digital twin"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Optimise a throttle plan (default: the DP optimum on the built-in car and track).
    Optimize(cli::optimize::OptimizeArgs),
    /// Pareto front of several objectives by NSGA-II (default: the bus's policy, battery fade against SoC and lateness).
    Pareto(cli::pareto::ParetoArgs),
    /// Compare the model with logged trips: per trip, per segment, per regime.
    Compare(cli::measure::MeasureArgs),
    /// Name the physical effect most likely missing from the model.
    Diagnose(cli::measure::MeasureArgs),
    /// Fit effects to logged trips and write the calibrated vehicle.
    Calibrate(cli::measure::CalibrateArgs),
    /// The loop in one command: diagnose, add the top effect, calibrate, repeat; a table of steps.
    Explain(cli::explain::ExplainArgs),
    /// Monte Carlo of a plan or the closed-loop DP policy under a human driver and traffic.
    Robustness(cli::robustness::RobustnessArgs),
    /// Simulate one run: a strategy on a track (forward) or a speed trace (backward).
    Simulate(cli::simulate::SimulateArgs),
    /// Write measured-style logs from the twin with a hidden effect and sensor trouble.
    Synth(cli::synth::SynthArgs),
    /// Turn a result directory into one self-contained HTML report.
    Report(cli::report::ReportArgs),
    /// The driver's cue sheet of a strategy: pulses by track position, map, printable card.
    Cuesheet(cli::cuesheet::CuesheetArgs),
    /// List the built-in vehicles, tracks, strategies and telemetry mappings.
    Presets,
    /// Vehicle presets.
    Vehicle {
        #[command(subcommand)]
        action: ShowAction,
    },
    /// Track presets.
    Track {
        #[command(subcommand)]
        action: ShowAction,
    },
    /// Strategy presets.
    Strategy {
        #[command(subcommand)]
        action: ShowAction,
    },
}

/// How a command ended: `Interrupted` (Ctrl-C) exits 130, as shells expect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Completed,
    Interrupted,
}

#[derive(Debug, Subcommand)]
enum ShowAction {
    /// Print the preset's file, ready to edit (a track is two files: use --out).
    Show {
        name: String,
        /// Write the preset's file(s) into this directory instead (a track: its TOML and the
        /// profile CSV it names), ready to edit and load with --vehicle/--track/--strategy.
        #[arg(long, value_name = "DIR")]
        out: Option<std::path::PathBuf>,
    },
}

fn run(cli: Cli, out: &mut dyn Write) -> anyhow::Result<Outcome> {
    let done = |r: anyhow::Result<()>| r.map(|()| Outcome::Completed);
    match cli.command {
        Command::Optimize(args) => cli::optimize::run(&args, out),
        Command::Pareto(args) => cli::pareto::run(&args, out),
        Command::Simulate(args) => done(cli::simulate::run(&args, out)),
        Command::Robustness(args) => done(cli::robustness::run(&args, out)),
        Command::Compare(args) => done(cli::measure::run_compare(&args, out)),
        Command::Diagnose(args) => done(cli::measure::run_diagnose(&args, out)),
        Command::Calibrate(args) => done(cli::measure::run_calibrate(&args, out)),
        Command::Explain(args) => done(cli::explain::run_explain(&args, out)),
        Command::Synth(args) => done(cli::synth::run(&args, out)),
        Command::Presets => done(cli::presets_cmd::list(out)),
        Command::Report(args) => done(cli::report::run(&args, out)),
        Command::Cuesheet(args) => done(cli::cuesheet::run(&args, out)),
        Command::Vehicle {
            action: ShowAction::Show { name, out: dir },
        } => done(cli::presets_cmd::show_vehicle(&name, dir.as_deref(), out)),
        Command::Track {
            action: ShowAction::Show { name, out: dir },
        } => done(cli::presets_cmd::show_track(&name, dir.as_deref(), out)),
        Command::Strategy {
            action: ShowAction::Show { name, out: dir },
        } => done(cli::presets_cmd::show_strategy(&name, dir.as_deref(), out)),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match run(cli, &mut out).and_then(|o| out.flush().map(|()| o).map_err(Into::into)) {
        Ok(Outcome::Completed) => ExitCode::SUCCESS,
        Ok(Outcome::Interrupted) => ExitCode::from(130),
        Err(e) => {
            if let Some(io) = e.downcast_ref::<std::io::Error>() {
                if io.kind() == std::io::ErrorKind::BrokenPipe {
                    return ExitCode::SUCCESS;
                }
            }
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
