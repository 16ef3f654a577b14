//! `ecotwin optimize compare`: every method on the same run (the same car, track, laps,
//! limits and stop rule), each plan re-simulated by the forward twin, in one table with the
//! gap to the DP optimum.

use std::io::Write;
use std::time::Instant;

use anyhow::{Context, Result};
use ecotwin::io::staged::StagedDir;
use ecotwin::optimize::encoding::Encoding;
use ecotwin::optimize::executor::Termination;
use ecotwin::optimize::ga::{self, GaSettings, LapProblem, LapSettings};
use ecotwin::sim::{Summary, Trace};
use ecotwin::strategy::Strategy;
use serde::Serialize;

use super::optimize::{IndexArg, OptimizeArgs};
use super::optimum::{lap_line, pulses, run_dp, run_planner, seeds, Prepared, SeedFrom};

/// One row of the table.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// `reference`, `ga`, `planner`, `bound`, `dp` or `hybrid`.
    pub method: &'static str,
    /// Battery terminal energy of the re-simulated run [J] (the bound's value for `bound`).
    pub energy_j: f64,
    pub km_per_kwh: f64,
    /// The plan re-simulated is feasible (`null` for the bound, which is no plan).
    pub feasible: Option<bool>,
    /// (energy / DP energy − 1)·100.
    pub gap_to_dp_pct: f64,
    pub time_s: Option<f64>,
    pub time_margin_s: Option<f64>,
    pub max_battery_current_a: Option<f64>,
    pub current_margin_a: Option<f64>,
    pub pulses: Option<usize>,
    pub wall_s: f64,
}

fn plan_row(method: &'static str, sum: &Summary, trace: &Trace, wall_s: f64) -> Row {
    Row {
        method,
        energy_j: sum.energy_j,
        km_per_kwh: sum.km_per_kwh,
        feasible: Some(sum.feasible),
        gap_to_dp_pct: 0.0,
        time_s: Some(sum.time_s),
        time_margin_s: sum.time_limit_s.map(|t| t - sum.time_s),
        max_battery_current_a: Some(sum.max_battery_current_a),
        current_margin_a: Some(sum.current_limit_a - sum.max_battery_current_a),
        pulses: Some(pulses(trace)),
        wall_s,
    }
}

/// The GA of the published method (seeded or not) on `p`: its best plan.
pub(crate) fn ga_plan(
    args: &OptimizeArgs,
    p: &Prepared,
    seeded: &[ecotwin::optimize::encoding::Genome],
    encoding: &Encoding,
) -> Result<Strategy> {
    let lap = LapSettings {
        current_limit_a: args.current_limit_a,
        reference: ga::Reference::Strategy(p.reference.clone()),
        lap_stop: p.opts.lap_stop,
        ..LapSettings::default()
    };
    let problem = LapProblem::new(p.car.clone(), p.track.clone(), encoding.clone(), &lap)?;
    let settings = GaSettings {
        population_size: args.run.population.unwrap_or(100),
        seed: args.run.seed.unwrap_or(1),
        scramble: !args.run.unscrambled_start,
        ..GaSettings::default()
    };
    let termination = Termination {
        max_generations: args
            .run
            .generations
            .unwrap_or(super::optimize::DEFAULT_GENERATIONS),
        ..Termination::default()
    };
    let r = ga::run_from(&problem, &settings, seeded, &termination, &mut [])?;
    r.best_strategy.context("the GA returned no strategy")
}

/// Runs every method and writes the table.
pub fn run(args: &OptimizeArgs, p: &Prepared, out: &mut dyn Write) -> Result<()> {
    let quiet = args.run.quiet;
    let note = |m: &str| {
        if !quiet {
            eprintln!("compare: {m}");
        }
    };
    let encoding = match args.index {
        IndexArg::Time => Encoding::time(args.max_pulses),
        IndexArg::Distance => Encoding::distance(args.max_pulses, args.distance_step_m),
    };
    let mut plans: Vec<(&'static str, Strategy, f64)> = Vec::new();
    let mut rows: Vec<Row> = Vec::new();
    plans.push(("reference", p.reference.clone(), 0.0));
    note("ga (the published method)");
    let t = Instant::now();
    let ga = ga_plan(args, p, &[], &encoding)?;
    plans.push(("ga", ga, t.elapsed().as_secs_f64()));
    note("planner and bound");
    let t = Instant::now();
    let (speed, pulse) = run_planner(p)?;
    plans.push(("planner", pulse.strategy.clone(), t.elapsed().as_secs_f64()));
    rows.push(Row {
        method: "bound",
        energy_j: speed.bound_j,
        km_per_kwh: ecotwin::sim::km_per_kwh(p.track.run_distance_m(), speed.bound_j),
        feasible: None,
        gap_to_dp_pct: 0.0,
        time_s: Some(speed.time_s),
        time_margin_s: p.track.time_limit_s().map(|l| l - speed.time_s),
        max_battery_current_a: None,
        current_margin_a: None,
        pulses: None,
        wall_s: speed.wall_s,
    });
    note("dp");
    let t = Instant::now();
    let dp = run_dp(p, &p.dp_settings(&args.grid), quiet)?;
    plans.push(("dp", dp.strategy.clone(), t.elapsed().as_secs_f64()));
    note("hybrid (the GA seeded with the DP's and the planner's plans)");
    let t = Instant::now();
    let (seeded, reports) = seeds(
        p,
        &encoding,
        &[SeedFrom::Dp, SeedFrom::Planner],
        &args.grid,
        true,
    )?;
    let hybrid = ga_plan(args, p, &seeded, &encoding)?;
    plans.push(("hybrid", hybrid, t.elapsed().as_secs_f64()));
    let mut lines = Vec::new();
    let mut runs = Vec::new();
    for (method, s, wall) in &plans {
        let (sum, trace) = p.resim(s);
        lines.push(lap_line(
            &format!("{method} ({:.0} J)", sum.energy_j),
            &trace,
        ));
        rows.push(plan_row(method, &sum, &trace, *wall));
        runs.push((*method, s.clone()));
    }
    let dp_e = rows
        .iter()
        .find(|r| r.method == "dp")
        .map_or(f64::NAN, |r| r.energy_j);
    for r in &mut rows {
        r.gap_to_dp_pct = 100.0 * (r.energy_j / dp_e - 1.0);
    }
    let order = ["reference", "ga", "planner", "bound", "dp", "hybrid"];
    rows.sort_by_key(|r| order.iter().position(|m| *m == r.method));
    let json = serde_json::json!({
        "track": p.track.meta.name,
        "laps": p.track.meta.laps,
        "rows": rows,
        "seeds": reports,
        "dp_own_energy_j": dp.path.energy_j,
    });
    write(args, p, &rows, &json, &lines, &runs)?;
    if args.run.json {
        writeln!(out, "{}", super::json("comparison", &json)?)?;
        return Ok(());
    }
    print(p, &rows, out)?;
    for s in &reports {
        writeln!(
            out,
            "  seed from {:?}: source {:.1} J, as GA pulses {:.1} J ({}), {} of {} throttle stretches kept",
            s.from,
            s.source_energy_j,
            s.projected_energy_j,
            if s.projected_feasible { "feasible" } else { "infeasible" },
            s.stretches - s.dropped,
            s.stretches
        )?;
    }
    writeln!(out, "  table:  {}", args.out.join("compare.csv").display())?;
    writeln!(
        out,
        "  plot:   {}",
        args.out.join("lap-comparison.png").display()
    )?;
    Ok(())
}

fn write(
    args: &OptimizeArgs,
    p: &Prepared,
    rows: &[Row],
    json: &serde_json::Value,
    lines: &[super::optimum::LapLine],
    runs: &[(&str, Strategy)],
) -> Result<()> {
    let staged = StagedDir::new(&args.out)?;
    let mut csv = String::from("method,energy_j,km_per_kwh,feasible,gap_to_dp_pct,time_s,time_margin_s,max_battery_current_a,current_margin_a,pulses,wall_s\n");
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x:.4}"));
    for r in rows {
        csv.push_str(&format!(
            "{},{:.3},{:.3},{},{:.4},{},{},{},{},{},{:.3}\n",
            r.method,
            r.energy_j,
            r.km_per_kwh,
            r.feasible.map_or(String::new(), |f| f.to_string()),
            r.gap_to_dp_pct,
            opt(r.time_s),
            opt(r.time_margin_s),
            opt(r.max_battery_current_a),
            opt(r.current_margin_a),
            r.pulses.map_or(String::new(), |n| n.to_string()),
            r.wall_s
        ));
    }
    super::write_file(&staged.join("compare.csv"), &csv)?;
    super::write_file(
        &staged.join("summary.json"),
        &super::json("comparison", json)?,
    )?;
    std::fs::create_dir_all(staged.join("strategies"))?;
    for (method, s) in runs {
        super::write_file(
            &staged.join(format!("strategies/{method}.toml")),
            &s.to_toml()?,
        )?;
    }
    let figure = ecotwin::plot::lap_comparison(
        lines,
        &format!(
            "{}: every method, with the DP optimum's speed profile",
            p.track.meta.name
        ),
    )?;
    figure.write_svg(&staged.join("lap-comparison.svg"))?;
    figure.to_png(&staged.join("lap-comparison.png"))?;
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

fn print(p: &Prepared, rows: &[Row], out: &mut dyn Write) -> Result<()> {
    writeln!(
        out,
        "every method on {} ({}, {}), each plan re-simulated by the twin",
        p.track.meta.name,
        super::optimum::laps_text(p.track.meta.laps),
        p.track
            .time_limit_s()
            .map(|t| format!("limit {t:.1} s"))
            .unwrap_or_else(|| "no time limit".to_string())
    )?;
    writeln!(
        out,
        "method       energy J   km/kWh  gap to DP  feasible  time s  margin s  current A  pulses  wall s"
    )?;
    let f1 = |v: Option<f64>, w: usize| v.map_or(format!("{:>w$}", "-"), |x| format!("{x:>w$.1}"));
    for r in rows {
        writeln!(
            out,
            "{:<10} {:>10.1} {:>8.1} {:>+9.2} % {:>9} {} {} {} {:>7} {:>7.2}",
            r.method,
            r.energy_j,
            r.km_per_kwh,
            r.gap_to_dp_pct,
            r.feasible.map_or("-", |f| if f { "yes" } else { "no" }),
            f1(r.time_s, 7),
            f1(r.time_margin_s, 9),
            f1(r.max_battery_current_a, 10),
            r.pulses.map_or("-".into(), |n| n.to_string()),
            r.wall_s
        )?;
    }
    Ok(())
}
