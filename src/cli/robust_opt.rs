//! `ecotwin optimize [dp|ga] --robust`: the DP's (or the GA's) plan with the least time margin
//! that keeps P(late) ≤ ε on sampled driver-and-traffic scenarios, evaluated on fresh ones
//! ([`ecotwin::robust::margin`], docs/robustness.md).

use std::io::Write;

use anyhow::{bail, Result};
use clap::Args;
use ecotwin::driver::human::HumanParams;
use ecotwin::driver::own::OwnParams;
use ecotwin::optimize::encoding::Encoding;
use ecotwin::robust::margin::{robust_dp_plan, robust_plan, RobustSettings};
use ecotwin::robust::{DriverKind, McReport, McSettings};
use serde::Serialize;

use super::optimize::{IndexArg, Method, OptimizeArgs};
use super::optimum::Prepared;
use super::robustness::DriverArg;

/// Flags of `optimize --robust`.
#[derive(Debug, Args)]
pub struct RobustArgs {
    /// Minimise the energy subject to P(late) ≤ ε over sampled scenarios (method dp or ga).
    #[arg(long)]
    pub robust: bool,
    /// Largest P(late) of the robust plan.
    #[arg(long, default_value_t = 0.05, requires = "robust")]
    pub epsilon: f64,
    /// Driver model of the scenarios.
    #[arg(long, value_enum, default_value_t = DriverArg::Cue, requires = "robust")]
    pub robust_driver: DriverArg,
    /// Traffic of the scenarios: none, light, heavy, or a scenario file.
    #[arg(long, default_value = "none", requires = "robust")]
    pub robust_traffic: String,
    /// Training scenarios.
    #[arg(long, default_value_t = 200, requires = "robust")]
    pub train_runs: usize,
    /// Fresh evaluation scenarios (another seed).
    #[arg(long, default_value_t = 1000, requires = "robust")]
    pub eval_runs: usize,
    /// Seed of the training scenarios (the evaluation uses this + 1).
    #[arg(long, default_value_t = 1, requires = "robust")]
    pub robust_seed: u64,
    /// Largest time margin tried [s].
    #[arg(long, default_value_t = 60.0, requires = "robust")]
    pub max_margin_s: f64,
}

#[derive(Debug, Serialize)]
struct RobustSummary<'a> {
    margin_s: f64,
    epsilon: f64,
    driver: DriverKind,
    traffic: &'a str,
    method: &'static str,
    /// Optimiser runs made (DP solves or GA runs), one per margin tried.
    solves: usize,
    train: &'a McReport,
    eval: &'a McReport,
    nominal_eval: &'a McReport,
    /// Mean energy of the robust plan against the nominal optimum's, on the fresh scenarios [%].
    energy_price_pct: f64,
}

pub fn run(args: &OptimizeArgs, out: &mut dyn Write) -> Result<crate::Outcome> {
    let r = &args.robust;
    if !matches!(args.method, Method::Dp | Method::Ga) {
        bail!("--robust: the dp and ga methods have a robust variant; `optimize dp --robust` or `optimize ga --robust`");
    }
    let p = super::optimum::prepare(args)?;
    if p.opts.lap_stop.is_some() {
        bail!("--robust: the urban-concept lap stop is not modelled in the scenarios; drop --lap-stop");
    }
    let scenario = super::robustness::traffic(&r.robust_traffic)?;
    let mc = |runs: usize, seed: u64| McSettings {
        runs,
        seed,
        driver: r.robust_driver.kind(),
        human: HumanParams::default(),
        own: OwnParams::default(),
        opts: p.opts.clone(),
    };
    let rs = RobustSettings {
        epsilon: r.epsilon,
        max_margin_s: r.max_margin_s,
        train: mc(r.train_runs, r.robust_seed),
        eval: mc(r.eval_runs, r.robust_seed.wrapping_add(1)),
    };
    let (plan, method) = if args.method == Method::Ga {
        let encoding = match args.index {
            IndexArg::Time => Encoding::time(args.max_pulses),
            IndexArg::Distance => Encoding::distance(args.max_pulses, args.distance_step_m),
        };
        // one GA run per margin tried, on the track with its time limit shortened
        let mut plan_for = |time_limit_s: f64| -> ecotwin::Result<ecotwin::strategy::Strategy> {
            let mut track = p.track.clone();
            track.meta.time_limit_s = Some(time_limit_s);
            let q = Prepared {
                car: p.car.clone(),
                track,
                reference: p.reference.clone(),
                opts: p.opts.clone(),
            };
            super::compare::ga_plan(args, &q, &[], &encoding)
                .map_err(|e| ecotwin::Error::Optimizer(format!("robust GA: {e:#}")))
        };
        let plan = robust_plan(&p.car, &p.track, &mut plan_for, "robust-ga", &scenario, &rs)?;
        (plan, "ga")
    } else {
        let dp = p.dp_settings(&args.grid);
        (robust_dp_plan(&p.car, &p.track, &dp, &scenario, &rs)?, "dp")
    };
    let price = 100.0 * (plan.eval.energy_j.mean / plan.nominal_eval.energy_j.mean - 1.0);
    std::fs::create_dir_all(&args.out)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.out.display()))?;
    let path = args.out.join("robust-strategy.toml");
    super::write_file(&path, &plan.strategy.to_toml()?)?;
    let summary = RobustSummary {
        margin_s: plan.margin_s,
        epsilon: r.epsilon,
        driver: rs.train.driver,
        traffic: &scenario.name,
        method,
        solves: plan.solves,
        train: &plan.train,
        eval: &plan.eval,
        nominal_eval: &plan.nominal_eval,
        energy_price_pct: price,
    };
    if args.run.json {
        writeln!(out, "{}", super::json("robust plan", &summary)?)?;
        return Ok(crate::Outcome::Completed);
    }
    writeln!(
        out,
        "robust {} plan on {}: driver {:?}, traffic {}, P(late) ≤ {}",
        method.to_uppercase(),
        p.track.meta.name,
        rs.train.driver,
        scenario.name,
        r.epsilon
    )?;
    writeln!(
        out,
        "  margin δ*             {:>8.2} s  ({} {} runs)",
        plan.margin_s,
        plan.solves,
        method.to_uppercase()
    )?;
    writeln!(
        out,
        "  P(late) training      {:>8.3}  ({} runs, seed {})",
        plan.train.p_late, rs.train.runs, rs.train.seed
    )?;
    writeln!(
        out,
        "  P(late) fresh         {:>8.3}  ({} runs, seed {}); nominal optimum {:.3}",
        plan.eval.p_late, rs.eval.runs, rs.eval.seed, plan.nominal_eval.p_late
    )?;
    writeln!(
        out,
        "  energy mean, fresh    {:>8.1} J; nominal optimum {:.1} J ({:+.2} %)",
        plan.eval.energy_j.mean, plan.nominal_eval.energy_j.mean, price
    )?;
    writeln!(out, "  plan: {}", path.display())?;
    Ok(crate::Outcome::Completed)
}
