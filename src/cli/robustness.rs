//! `ecotwin robustness`: Monte Carlo of a plan or the closed-loop DP policy under a human
//! driver and traffic (issue 10, docs/robustness.md). The library does the work
//! ([`ecotwin::robust`]); this parses, loads and prints.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use ecotwin::driver::human::HumanParams;
use ecotwin::driver::own::OwnParams;
use ecotwin::optimize::dp::{optimize_run, DpResult, DpSettings, Plant, StageModel};
use ecotwin::plot::builders::{lap_comparison, LapRun};
use ecotwin::presets;
use ecotwin::robust::{monte_carlo, run_one, Controller, DriverKind, McSettings, Scenario};
use ecotwin::sim::SimOptions;
use ecotwin::strategy::ThrottlePlan;
use ecotwin::vehicle::Vehicle;

/// The driver model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DriverArg {
    /// The throttle imposed by position; the driver only steers (study test A).
    Imposed,
    /// The driver follows the dashboard cue: reaction, throttle error, quantisation (B).
    Cue,
    /// The driver's own pulse-and-glide strategy with catch-up (C).
    Own,
}

impl DriverArg {
    /// The library's driver kind.
    pub fn kind(self) -> DriverKind {
        match self {
            DriverArg::Imposed => DriverKind::Imposed,
            DriverArg::Cue => DriverKind::Cue,
            DriverArg::Own => DriverKind::Own,
        }
    }
}

/// The closed-loop policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PolicyArg {
    /// The DP's value function with time feedback over a family of λ.
    Dp,
    /// "Re-plan from here": open-loop DP plans, re-made from the state when late.
    Replan,
}

#[derive(Debug, Args)]
pub struct RobustnessArgs {
    /// Vehicle file or preset (a throttle-driven car).
    #[arg(long, default_value = presets::DEFAULT_VEHICLE)]
    pub vehicle: String,
    /// Track file or preset.
    #[arg(long, default_value = presets::DEFAULT_TRACK)]
    pub track: String,
    /// The plan: a strategy file or preset, or `dp` for the DP optimum's open-loop plan
    /// [default: dp unless --policy].
    #[arg(long, conflicts_with = "policy")]
    pub strategy: Option<String>,
    /// Drive the closed-loop DP policy instead of an open-loop plan.
    #[arg(long, value_enum)]
    pub policy: Option<PolicyArg>,
    /// With --policy dp: aim to finish this much inside the time limit [s] (the margin
    /// `optimize dp --robust --robust-policy` finds).
    #[arg(long, default_value_t = 0.0, requires = "policy")]
    pub policy_margin_s: f64,
    /// The driver model.
    #[arg(long, value_enum, default_value_t = DriverArg::Imposed)]
    pub driver: DriverArg,
    /// Traffic: none, light, heavy, or a scenario file (.toml).
    #[arg(long, default_value = "none")]
    pub traffic: String,
    /// Monte Carlo runs.
    #[arg(long, default_value_t = 100)]
    pub runs: usize,
    /// Random seed (the same seed gives the same lines, drivers and traffic to every plan).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object: runs, energy_j, lap_margin_s, p_late, nominal_energy_j.
    #[arg(long)]
    pub json: bool,
    /// Write the trace of one run (by index, 0-based) to --trace-out, next to the nominal.
    #[arg(long, requires = "trace_out")]
    pub trace_run: Option<u64>,
    /// CSV file of the traced run (its nominal run goes to the same name with `-nominal`).
    #[arg(long, requires = "trace_run")]
    pub trace_out: Option<PathBuf>,
    /// Also draw the traced run against its nominal run (speed and throttle by distance) to
    /// this PNG file.
    #[arg(long, requires = "trace_run")]
    pub plot: Option<PathBuf>,
    /// Write every run's values (run, energy_j, time_s, margin_s, finished, late, line_m,
    /// passes, flags, blocked_s) to this CSV file, in run order.
    #[arg(long)]
    pub runs_out: Option<PathBuf>,
    /// Run the published study's five tests (A, B.1, B.2, C.1, C.2; the --driver is ignored)
    /// and print them as one table; B.2 and C.2 use --traffic (default there: light).
    #[arg(long, conflicts_with_all = ["json", "trace_run", "runs_out"])]
    pub study: bool,
    /// With --study: draw the energy and margin distributions per test to this PNG file.
    #[arg(long, requires = "study")]
    pub study_plot: Option<PathBuf>,
}

/// The runs as CSV, one row each in run order.
fn runs_csv(results: &[ecotwin::robust::RunResult]) -> String {
    let mut csv =
        String::from("run,energy_j,time_s,margin_s,finished,late,line_m,passes,flags,blocked_s\n");
    for (i, r) in results.iter().enumerate() {
        csv.push_str(&format!(
            "{i},{:.3},{:.3},{:.3},{},{},{:.3},{},{},{:.3}\n",
            r.energy_j,
            r.time_s,
            r.margin_s,
            r.finished,
            r.late,
            r.line_m,
            r.passes,
            r.flags,
            r.blocked_s
        ));
    }
    csv
}

/// λ multipliers of the closed-loop policy family (docs/model.md §16.5).
pub const POLICY_FAMILY: [f64; 6] = [1.0, 1.25, 1.6, 2.5, 4.0, 8.0];

/// A `--traffic` argument: a scenario file when it names one, else a preset.
pub fn traffic(arg: &str) -> Result<Scenario> {
    if super::is_file_arg(arg) {
        Ok(Scenario::from_file(Path::new(arg))?)
    } else {
        Ok(Scenario::preset(arg)?)
    }
}

pub fn run(args: &RobustnessArgs, out: &mut dyn Write) -> Result<()> {
    let Vehicle::SemCar(car) = super::load_vehicle_to_simulate(&args.vehicle, "robustness")? else {
        bail!("vehicle `{}` has no motor model: robustness drives a throttle-driven car (e.g. sem-uc)", args.vehicle);
    };
    let track = super::load_track(&args.track)?;
    if track.time_limit_s().is_none() {
        bail!(
            "track `{}` has no time limit: lateness is measured against it",
            track.meta.name
        );
    }
    let t_lim = track.time_limit_s().unwrap_or(f64::INFINITY);
    if !(0.0..0.9 * t_lim).contains(&args.policy_margin_s) {
        bail!(
            "--policy-margin-s {}: expected 0 to 90 % of the time limit ({t_lim} s)",
            args.policy_margin_s
        );
    }
    if args.policy == Some(PolicyArg::Replan) && args.policy_margin_s != 0.0 {
        bail!("--policy-margin-s: only the closed-loop policy (--policy dp) takes a margin");
    }
    let scenario = traffic(&args.traffic)?;
    let opts = SimOptions::default();
    let need_dp = args.policy.is_some() || args.strategy.as_deref().is_none_or(|s| s == "dp");
    let dp: Option<DpResult> = if need_dp {
        let settings = DpSettings {
            family_multipliers: if args.policy.is_some() {
                POLICY_FAMILY.to_vec()
            } else {
                Vec::new()
            },
            ..DpSettings::default()
        };
        Some(optimize_run(&car, &track, &settings, &mut |_| {})?)
    } else {
        None
    };
    let plan: Option<ThrottlePlan> = match (&args.policy, args.strategy.as_deref(), &dp) {
        (Some(_), _, _) => None,
        (None, Some(s), _) if s != "dp" => Some(super::load_strategy(s)?.plan()),
        (None, _, Some(d)) => Some(d.strategy.plan()),
        (None, _, None) => bail!("no plan: give --strategy or --policy"),
    };
    let model = StageModel {
        plant: Plant::Sem(&car),
        track: &track,
        current_limit_a: car.battery.max_pack_current_a(),
    };
    let controller = match (&plan, &dp) {
        (Some(p), _) => Controller::Plan(p),
        (None, Some(d)) if args.policy == Some(PolicyArg::Replan) => Controller::Replan {
            model,
            policies: &d.family,
        },
        (None, Some(d)) => Controller::Policy {
            model,
            policies: &d.family,
            margin_s: args.policy_margin_s,
        },
        (None, None) => bail!("no plan: give --strategy or --policy"),
    };
    let settings = McSettings {
        runs: args.runs,
        seed: args.seed,
        driver: args.driver.kind(),
        human: HumanParams::default(),
        own: OwnParams::default(),
        opts,
    };
    if args.study {
        let busy = if args.traffic == "none" {
            Scenario::preset("light")?
        } else {
            scenario
        };
        return super::robustness_study::run(
            &car,
            &track,
            &controller,
            &busy,
            args.runs,
            args.seed,
            args.study_plot.as_deref(),
            out,
        );
    }
    let (results, rep) = monte_carlo(&car, &track, &controller, &scenario, &settings)?;
    if let Some(path) = &args.runs_out {
        super::write_file(path, &runs_csv(&results))?;
    }
    if let (Some(i), Some(path)) = (args.trace_run, &args.trace_out) {
        if i >= results.len() as u64 {
            bail!(
                "--trace-run {i}: expected a run index below --runs {}",
                results.len()
            );
        }
        let traced = McSettings {
            opts: SimOptions {
                record_trace: true,
                ..settings.opts.clone()
            },
            ..settings.clone()
        };
        let (_, _, trace) = run_one(&car, &track, &controller, &scenario, &traced, i)?;
        super::write_file(path, &trace.to_csv())?;
        let nominal = McSettings {
            human: HumanParams::exact(),
            driver: DriverKind::Imposed,
            ..traced
        };
        let (_, _, nt) = run_one(
            &car,
            &track,
            &controller,
            &Scenario::preset("none")?,
            &nominal,
            0,
        )?;
        let stem = path.with_extension("");
        super::write_file(
            &PathBuf::from(format!("{}-nominal.csv", stem.display())),
            &nt.to_csv(),
        )?;
        if let Some(png) = &args.plot {
            let lap = |label: String, t: &ecotwin::sim::Trace| -> LapRun {
                (
                    label,
                    t.rows.iter().map(|r| r.distance_m).collect(),
                    t.rows.iter().map(|r| r.speed_mps).collect(),
                    t.rows.iter().map(|r| r.throttle).collect(),
                )
            };
            let r = &results[i as usize];
            let runs = [
                lap("nominal".into(), &nt),
                lap(
                    format!(
                        "run {i}, {:?}, traffic {}: {:+.1} % energy, margin {:+.1} s",
                        settings.driver,
                        scenario.name,
                        100.0 * (r.energy_j / rep.nominal_energy_j - 1.0),
                        r.margin_s
                    ),
                    &trace,
                ),
            ];
            let title = format!("{}: plan against driven", track.meta.name);
            lap_comparison(&runs, &title)?.to_png(png)?;
        }
    }
    if args.json {
        writeln!(out, "{}", super::json("robustness report", &rep)?)?;
        return Ok(());
    }
    let what = match (&args.policy, args.strategy.as_deref()) {
        (Some(PolicyArg::Replan), _) => "re-planned DP plan".to_string(),
        (Some(_), _) => "closed-loop DP policy".to_string(),
        (None, Some(s)) if s != "dp" => format!("plan {s}"),
        _ => "DP optimum plan (open loop)".to_string(),
    };
    let rel = |e: f64| 100.0 * (e / rep.nominal_energy_j - 1.0);
    let n = results.len().max(1) as f64;
    writeln!(
        out,
        "robustness: {what} on {}, driver {:?}, traffic {}, {} runs, seed {}",
        track.meta.name, settings.driver, scenario.name, rep.runs, args.seed
    )?;
    writeln!(
        out,
        "  nominal energy      {:>10.1} J",
        rep.nominal_energy_j
    )?;
    let e = &rep.energy_j;
    writeln!(
        out,
        "  energy mean         {:>10.1} J  ({:+.2} % over nominal)",
        e.mean,
        rel(e.mean)
    )?;
    writeln!(
        out,
        "  energy p05/p50/p95  {:>10.1} / {:.1} / {:.1} J",
        e.p05, e.p50, e.p95
    )?;
    writeln!(
        out,
        "  energy max (worst)  {:>10.1} J  ({:+.2} %)",
        e.max,
        rel(e.max)
    )?;
    let m = &rep.lap_margin_s;
    writeln!(
        out,
        "  lap margin mean     {:>10.2} s  (p05 {:.2} s, min {:.2} s)",
        m.mean, m.p05, m.min
    )?;
    writeln!(out, "  P(late)             {:>10.3}", rep.p_late)?;
    writeln!(
        out,
        "  traffic per run     {:>10.2} passes, {:.2} yellow flags, {:.2} s blocked",
        results.iter().map(|r| r.passes as f64).sum::<f64>() / n,
        results.iter().map(|r| r.flags as f64).sum::<f64>() / n,
        results.iter().map(|r| r.blocked_s).sum::<f64>() / n
    )?;
    Ok(())
}
