//! `ecotwin simulate`: one forward run (strategy on a track), one backward run (speed trace), or
//! one driven run (a driver follows a cycle or a route under a policy).

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use ecotwin::degradation::DailyDuty;
use ecotwin::driver::reference::builtin_cycle;
use ecotwin::driver::{Policy, Reference, Route};
use ecotwin::io::staged::Staged;
use ecotwin::presets;
use ecotwin::sim::{
    simulate, simulate_backward, simulate_driven, DrivenOptions, DrivenRun, SimOptions, SpeedTrace,
    Summary,
};

#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Vehicle file (.toml, or .json for a flat simple EV) or preset name.
    #[arg(long, default_value = presets::DEFAULT_VEHICLE)]
    pub vehicle: String,
    /// Track file (.toml) or preset name. With --cycle, only used when given explicitly.
    #[arg(long)]
    pub track: Option<String>,
    /// Strategy file (.toml) or preset name (forward mode).
    #[arg(long)]
    pub strategy: Option<String>,
    /// Speed trace: a CSV file (time_s and speed_mps|speed_kmh|speed_mph [, elevation_m]) or a
    /// built-in cycle (wltc3-low, udds). Backward mode, or driven mode with --policy.
    #[arg(long)]
    pub cycle: Option<String>,
    /// Route file (TOML: legs with speed limits and stops): driven mode.
    #[arg(long)]
    pub route: Option<PathBuf>,
    /// Driving policy: a policy file (.toml) or a built-in one (nominal, gentle, aggressive).
    /// A driver then follows the cycle or route within its limits (driven mode).
    #[arg(long)]
    pub policy: Option<String>,
    /// Trips per day for the service-life projection of a driven run.
    #[arg(long, default_value_t = 40.0)]
    pub trips_per_day: f64,
    /// Gaussian smoothing of a measured speed trace [s] (backward mode; 0 = off, at most 60).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub speed_smoothing_s: f64,
    /// Smoothing window of a logged elevation over distance [m] (backward mode).
    #[arg(long, default_value_t = ecotwin::sim::backward::DEFAULT_ELEVATION_SMOOTHING_M, allow_negative_numbers = true)]
    pub elevation_smoothing_m: f64,
    /// Integration step [s] (forward mode: default 0.2, 1e-4 to 1; driven mode: default 0.25).
    #[arg(long, allow_negative_numbers = true)]
    pub step_s: Option<f64>,
    /// Battery current limit [A] (default: the pack's maximum).
    #[arg(long, allow_negative_numbers = true)]
    pub current_limit_a: Option<f64>,
    /// Ambient temperature [°C] that the vehicle file's temperature-dependent effects (heater,
    /// climate, ambient_road_load) are modelled at in backward mode; without it they are
    /// left out, and so named (docs/measurement.md, "Effects in the simulations").
    #[arg(long, allow_negative_numbers = true)]
    pub ambient_c: Option<f64>,
    /// Write the full trace (every signal at every step) to this CSV file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write figures (the run over time; the route coloured by battery power when the track
    /// has positions), summary.json and run.json into this directory (`ecotwin report DIR`).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

pub fn run(args: &SimulateArgs, out: &mut dyn Write) -> Result<()> {
    let vehicle = super::load_vehicle(&args.vehicle)?;
    let backward = args.cycle.is_some() && args.policy.is_none() && args.route.is_none();
    if !backward {
        if args.ambient_c.is_some() {
            anyhow::bail!("--ambient-c is for backward mode (--cycle without --policy or --route): only a backward run models the vehicle file's effects");
        }
        super::warn_unmodelled_effects(&vehicle, &args.vehicle, "simulate");
    }
    if args.policy.is_some() || args.route.is_some() {
        return run_driven(args, &vehicle, out);
    }
    let opts = SimOptions {
        step_s: args.step_s.unwrap_or(ecotwin::sim::DEFAULT_STEP_S),
        record_trace: args.out.is_some() || args.plot.is_some(),
        current_limit_a: args.current_limit_a,
        ambient_c: args.ambient_c,
        ..SimOptions::default()
    };
    opts.validate()?;
    let (summary, trace, track) = if let Some(cycle) = &args.cycle {
        if args.strategy.is_some() {
            anyhow::bail!("--strategy and --cycle exclude each other: a speed trace already fixes the driving");
        }
        check_range("--speed-smoothing-s", args.speed_smoothing_s, 0.0, 60.0)?;
        check_range(
            "--elevation-smoothing-m",
            args.elevation_smoothing_m,
            0.0,
            10_000.0,
        )?;
        let trace = load_cycle(cycle)?.into_smoothed(args.speed_smoothing_s);
        let road = match &args.track {
            Some(t) => Some(super::load_track(t)?),
            None => trace.road(args.elevation_smoothing_m)?,
        };
        let (summary, trace) = simulate_backward(&vehicle, &trace, road.as_ref(), &opts)?;
        if !summary.effects_left_out.is_empty() {
            eprintln!(
                "warning: {}: `simulate --cycle` leaves out effects of the vehicle file: {} (docs/measurement.md, \"Effects in the simulations\")",
                args.vehicle,
                summary.effects_left_out.join("; ")
            );
        }
        (summary, trace, road)
    } else {
        let track = super::load_track(args.track.as_deref().unwrap_or(presets::DEFAULT_TRACK))?;
        let strategy = super::load_strategy(
            args.strategy
                .as_deref()
                .unwrap_or(presets::DEFAULT_STRATEGY),
        )?;
        let (summary, trace) = simulate(&vehicle, &track, &strategy, &opts)?;
        (summary, trace, Some(track))
    };
    // the one guard: nothing non-finite is printed or written
    let json = ecotwin::io::finite::to_json_pretty("simulation summary", &summary)?;
    if let Some(path) = &args.out {
        let mut files = Staged::new();
        files.write(path, trace.to_csv().as_bytes())?;
        files.commit()?;
    }
    let figures = match &args.plot {
        Some(dir) => write_plots(args, dir, track.as_ref(), &summary, &trace)?,
        None => Vec::new(),
    };
    if args.json {
        writeln!(out, "{json}")?;
    } else {
        print_summary(&summary, out)?;
        if let Some(path) = &args.out {
            writeln!(out, "trace: {} ({} rows)", path.display(), trace.rows.len())?;
        }
        for f in &figures {
            writeln!(out, "figure: {}", f.display())?;
        }
    }
    Ok(())
}

/// `--plot DIR`: the figures, summary.json and run.json.
fn write_plots(
    args: &SimulateArgs,
    dir: &std::path::Path,
    track: Option<&ecotwin::track::Track>,
    summary: &Summary,
    trace: &ecotwin::sim::Trace,
) -> Result<Vec<PathBuf>> {
    let files = super::cuesheet::write_run_plots(dir, track, summary, trace, args.cycle.is_none())?;
    let cycle = args.cycle.clone();
    // the defaults a forward run used are inputs too
    let forward = args.cycle.is_none();
    let default = |name: &'static str| forward.then_some(name);
    let mut inputs = vec![("vehicle", args.vehicle.as_str())];
    let track = args.track.as_deref().or(default(presets::DEFAULT_TRACK));
    let strategy = args
        .strategy
        .as_deref()
        .or(default(presets::DEFAULT_STRATEGY));
    inputs.extend(track.map(|t| ("track", t)));
    inputs.extend(strategy.map(|s| ("strategy", s)));
    inputs.extend(cycle.as_deref().map(|c| ("cycle", c)));
    super::report::record_run(dir, "simulate", &inputs)?;
    Ok(files)
}

/// A flag value in `[lo, hi]`, or an error that names the flag.
pub fn check_range(flag: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    Ok(ecotwin::error::check_range(
        "command line",
        flag,
        value,
        lo,
        hi,
    )?)
}

/// A `--cycle` argument: a file when it names one, else a built-in cycle.
pub(crate) fn load_cycle(arg: &str) -> Result<SpeedTrace> {
    if super::is_file_arg(arg) {
        Ok(SpeedTrace::from_csv(std::path::Path::new(arg))?)
    } else {
        Ok(builtin_cycle(arg)?)
    }
}

/// The driven mode: the cycle follower under a policy along a cycle or a route.
fn run_driven(
    args: &SimulateArgs,
    vehicle: &ecotwin::vehicle::Vehicle,
    out: &mut dyn Write,
) -> Result<()> {
    if let Some(dt) = args.step_s {
        check_range(
            "--step-s",
            dt,
            ecotwin::sim::MIN_STEP_S,
            ecotwin::sim::MAX_STEP_S,
        )?;
    }
    if args.strategy.is_some() {
        anyhow::bail!("--strategy and --policy exclude each other: a policy drives a cycle or route, a strategy a track");
    }
    let reference = match (&args.cycle, &args.route) {
        (Some(_), Some(_)) => {
            anyhow::bail!("--cycle and --route exclude each other: give one timetable")
        }
        (Some(c), None) => Reference::from_cycle(&load_cycle(c)?)?,
        (None, Some(r)) => Reference::from_route(&Route::from_file(r)?)?,
        (None, None) => {
            Reference::from_cycle(&builtin_cycle(ecotwin::driver::reference::DEFAULT_CYCLE)?)?
        }
    };
    let mut policy = match &args.policy {
        Some(p) if super::is_file_arg(p) => Policy::from_file(std::path::Path::new(p))?,
        Some(p) => Policy::builtin(p)?,
        None => Policy::builtin("nominal")?,
    };
    if let Some(i) = args.current_limit_a {
        policy.battery_current_limit_a = Some(i);
        policy.validate("--current-limit-a")?;
    }
    let road = match &args.track {
        Some(t) => Some(super::load_track(t)?),
        None => None,
    };
    let opts = DrivenOptions {
        step_s: args
            .step_s
            .unwrap_or(ecotwin::sim::driven::DEFAULT_DRIVEN_STEP_S),
        record_trace: args.out.is_some(),
        ..DrivenOptions::default()
    };
    let run = simulate_driven(vehicle, &reference, &policy, road.as_ref(), &opts)?;
    let duty = DailyDuty {
        trips_per_day: args.trips_per_day,
        ..DailyDuty::default()
    };
    let life = run.service_life(&duty);
    if let Some(path) = &args.out {
        super::write_file(path, &run.trace.to_csv())?;
    }
    if args.json {
        let life_json = match &life {
            Ok(l) => serde_json::to_value(l)?,
            Err(e) => serde_json::json!({ "error": e.to_string() }),
        };
        let mut v = serde_json::to_value(&run)?;
        v["service_life"] = life_json;
        v["daily_duty"] = serde_json::to_value(&duty)?;
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    print_summary(&run.summary, out)?;
    print_driven(&run, &life, &duty, out)?;
    if let Some(path) = &args.out {
        writeln!(
            out,
            "trace: {} ({} rows)",
            path.display(),
            run.trace.rows.len()
        )?;
    }
    Ok(())
}

/// The driven run's tracking, ageing and life lines.
fn print_driven(
    run: &DrivenRun,
    life: &ecotwin::Result<Vec<ecotwin::degradation::LifeProjection>>,
    duty: &DailyDuty,
    out: &mut dyn Write,
) -> Result<()> {
    let t = &run.tracking;
    writeln!(out, "  policy {}:", run.policy)?;
    writeln!(out, "    energy per km    {:>10.3} kWh/km", run.kwh_per_km)?;
    writeln!(out, "    SoC used         {:>10.4}", run.delta_soc)?;
    writeln!(out, "    late at the end  {:>10.1} s", t.lateness_end_s)?;
    writeln!(
        out,
        "    latest at a stop {:>10.1} s  (mean {:.1} s over {} stops)",
        t.lateness_max_s,
        t.lateness_mean_s,
        t.stops.len().saturating_sub(1)
    )?;
    writeln!(
        out,
        "    behind at {:.0} s {:>8.1} m  (at most {:.1} m)",
        run.summary.time_limit_s.unwrap_or(0.0),
        t.distance_deficit_end_m,
        t.distance_deficit_max_m
    )?;
    writeln!(
        out,
        "    speed error RMS  {:>10.3} m/s",
        t.speed_rms_error_mps
    )?;
    writeln!(
        out,
        "    power gap RMS    {:>10.1} kW  (tractive vs battery)",
        run.power_gap_rms_w / 1000.0
    )?;
    writeln!(
        out,
        "    peak accel/decel {:>10.2} / {:.2} m/s²",
        t.max_accel_mps2, t.max_decel_mps2
    )?;
    let a = &run.ageing;
    writeln!(
        out,
        "  battery ageing (cell throughput {:.2} A·h, RMS {:.3}C, peak {:.2}C):",
        a.cell_throughput_ah, a.rms_c_rate, a.peak_c_rate
    )?;
    for m in &a.models {
        writeln!(
            out,
            "    {:<18} {:>10.5} % capacity loss on this trip (fresh cell)",
            m.model, m.q_loss_pct
        )?;
    }
    match life {
        Ok(l) => {
            for p in l {
                writeln!(out, "    {:<18} {:>10.2} years to {:.0} % at {} trips/day ({:.1} % cycle + {:.1} % calendar, {})", p.cycle_model, p.years, duty.target_capacity_pct, duty.trips_per_day, p.cycle_loss_pct, p.calendar_loss_pct, p.calendar_model)?;
            }
        }
        Err(e) => writeln!(out, "    service life: {e}")?,
    }
    Ok(())
}

/// The human-readable summary table.
pub fn print_summary(s: &Summary, out: &mut dyn Write) -> Result<()> {
    writeln!(
        out,
        "vehicle {}  track {}  driving {}",
        s.vehicle, s.track, s.strategy
    )?;
    writeln!(
        out,
        "  energy            {:>10.1} J  ({:.2} Wh)",
        s.energy_j,
        s.energy_j / 3600.0
    )?;
    writeln!(out, "  distance          {:>10.1} m", s.distance_m)?;
    let limit = s
        .time_limit_s
        .map(|t| format!(" (limit {t:.1} s)"))
        .unwrap_or_default();
    writeln!(out, "  time              {:>10.1} s{limit}", s.time_s)?;
    if s.km_per_kwh.is_finite() {
        writeln!(out, "  efficiency        {:>10.1} km/kWh", s.km_per_kwh)?;
    } else {
        writeln!(
            out,
            "  efficiency               n/a (no net battery energy used)"
        )?;
    }
    let limit = if s.current_limit_a.is_finite() {
        format!("limit {:.1} A", s.current_limit_a)
    } else {
        "no limit set".to_string()
    };
    match s.current_window_s {
        Some(window_s) => {
            writeln!(
                out,
                "  battery current   {:>10.2} A  (largest mean over {window_s:.0} s; {limit})",
                s.max_battery_current_a
            )?;
            writeln!(
                out,
                "  peak battery      {:>10.2} A  (instantaneous, not judged)",
                s.peak_battery_current_a
            )?;
            if let (Some(rms), Some(cont)) =
                (s.max_rms_battery_current_a, s.continuous_current_limit_a)
            {
                writeln!(
                    out,
                    "  RMS current       {:>10.2} A  (continuous rating {cont:.1} A)",
                    rms
                )?;
            }
        }
        None => writeln!(
            out,
            "  peak battery      {:>10.2} A  ({limit})",
            s.max_battery_current_a
        )?,
    }
    if !s.effects_modelled.is_empty() {
        writeln!(out, "  effects modelled  {}", s.effects_modelled.join(", "))?;
    }
    for l in &s.effects_left_out {
        writeln!(out, "  effect left out   {l}")?;
    }
    writeln!(out, "  final SoC         {:>10.4}", s.final_soc)?;
    writeln!(
        out,
        "  feasible          {:>10}",
        if s.feasible { "yes" } else { "no" }
    )?;
    const SHOWN: usize = 10;
    for v in s.violations.iter().take(SHOWN) {
        writeln!(out, "    violation: {v}")?;
    }
    if s.violations.len() > SHOWN {
        writeln!(
            out,
            "    … and {} more violations (--json lists them all)",
            s.violations.len() - SHOWN
        )?;
    }
    writeln!(out, "  energy balance (J):")?;
    writeln!(
        out,
        "    battery chemical {:>10.1}",
        s.battery_chemical_energy_j
    )?;
    writeln!(out, "    kinetic change   {:>10.1}", s.delta_kinetic_j)?;
    writeln!(out, "    grade (potential){:>10.1}", s.delta_potential_j)?;
    let total = s.battery_chemical_energy_j.max(1e-9);
    for (name, e) in &s.losses_j {
        if *e != 0.0 {
            writeln!(
                out,
                "    {name:<16} {e:>10.1}  {:>5.1} %",
                100.0 * e / total
            )?;
        }
    }
    writeln!(
        out,
        "    balance error    {:>10.3}  ({:.4} %)",
        s.balance_error_j,
        100.0 * s.balance_error_rel()
    )?;
    Ok(())
}
