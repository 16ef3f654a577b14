//! `ecotwin cuesheet`: the driver's cue sheet of a strategy on a track (CSV, track map, one-page
//! card), and `simulate --plot`'s figures of any run.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use clap::Args;
use ecotwin::report::cuesheet::{self, CardInfo};
use ecotwin::sim::{simulate, SimOptions, Summary, Trace};
use ecotwin::track::Track;
use ecotwin::vehicle::presets;

#[derive(Debug, Args)]
pub struct CuesheetArgs {
    /// Strategy file (.toml, e.g. out/optimize/best-strategy.toml) or preset name.
    #[arg(long, default_value = presets::DEFAULT_STRATEGY)]
    pub strategy: String,
    /// Track file (.toml) or preset name; its profile needs x_m, y_m (or lat/lon) for the map.
    #[arg(long, default_value = presets::DEFAULT_TRACK)]
    pub track: String,
    /// Vehicle file or preset (a throttle-driven car).
    #[arg(long, default_value = presets::DEFAULT_VEHICLE)]
    pub vehicle: String,
    /// Battery current limit [A] (default: the pack's maximum).
    #[arg(long, allow_negative_numbers = true)]
    pub current_limit_a: Option<f64>,
    /// Output directory: cue-sheet.csv, track-map.svg/.png, cue-card.html, summary.json, run.json.
    #[arg(long, default_value = "out/cuesheet")]
    pub out: PathBuf,
}

/// Files of a cue sheet.
pub const CSV_FILE: &str = "cue-sheet.csv";
pub const CARD_FILE: &str = "cue-card.html";
pub const MAP_STEM: &str = "track-map";

pub fn run(args: &CuesheetArgs, out: &mut dyn Write) -> Result<()> {
    let vehicle = super::load_vehicle_to_simulate(&args.vehicle, "cuesheet")?;
    if !matches!(vehicle, ecotwin::vehicle::Vehicle::SemCar(_)) {
        bail!(
            "vehicle `{}` has no throttle model: a cue sheet needs a throttle-driven car (e.g. sem-uc)",
            args.vehicle
        );
    }
    let track = super::load_track(&args.track)?;
    let strategy = super::load_strategy(&args.strategy)?;
    let opts = SimOptions {
        record_trace: true,
        current_limit_a: args.current_limit_a,
        ..SimOptions::default()
    };
    let (summary, trace) = simulate(&vehicle, &track, &strategy, &opts)?;
    let (files, cues) = write(&args.out, &track, &summary, &trace)?;
    super::report::record_run(
        &args.out,
        "cuesheet",
        &[
            ("vehicle", &args.vehicle),
            ("track", &args.track),
            ("strategy", &args.strategy),
        ],
    )?;
    writeln!(
        out,
        "cue sheet: {} on {} with {}, {} pulse(s), {:.0} J, lap {:.1} s",
        summary.strategy,
        summary.track,
        summary.vehicle,
        cues.len(),
        summary.energy_j,
        summary.time_s
    )?;
    write!(out, "{}", cuesheet::cues_text(&cues))?;
    for f in files {
        writeln!(out, "  {}", f.display())?;
    }
    Ok(())
}

/// Writes the cue sheet of a simulated run into `dir`: the CSV, the map (when the track has
/// positions), the card and `summary.json` (the run's summary and the pulses). Returns the
/// files written and the pulses. `optimize` can call it for its best plan:
///
/// ```text
/// super::cuesheet::write(&args.out, &track, &sum, &trace)?;
/// ```
pub fn write(
    dir: &Path,
    track: &Track,
    summary: &Summary,
    trace: &Trace,
) -> Result<(Vec<PathBuf>, Vec<cuesheet::Cue>)> {
    let cues = cuesheet::cues(trace, track.meta.lap_length_m);
    let mut files = vec![dir.join(CSV_FILE)];
    super::write_file(&files[0], &cuesheet::cues_csv(&cues))?;
    let title = format!("{} on {}: throttle pulses", summary.strategy, summary.track);
    let map_svg = match cuesheet::cue_map(track, trace, &cues, &title) {
        Some(map) => {
            let svg = cuesheet::write_map(&map, dir, MAP_STEM)?;
            files.push(dir.join(format!("{MAP_STEM}.svg")));
            files.push(dir.join(format!("{MAP_STEM}.png")));
            Some(svg)
        }
        None => None,
    };
    let info = CardInfo {
        vehicle: summary.vehicle.clone(),
        track: summary.track.clone(),
        strategy: summary.strategy.clone(),
        command_line: ecotwin::io::run_record::RunRecord::from_env("cuesheet").command_line(),
    };
    let card = dir.join(CARD_FILE);
    super::write_file(
        &card,
        &cuesheet::card_html(&info, summary, &cues, map_svg.as_deref()),
    )?;
    files.push(card);
    super::report::write_summary(dir, &serde_json::json!({ "run": summary, "pulses": cues }))?;
    Ok((files, cues))
}

/// `simulate --plot DIR`: the run over time, and its route coloured by battery power when the
/// track has positions.
pub fn write_run_plots(
    dir: &Path,
    track: Option<&Track>,
    summary: &Summary,
    trace: &Trace,
    throttle_driven: bool,
) -> Result<Vec<PathBuf>> {
    let rows = &trace.rows;
    let col = |f: fn(&ecotwin::sim::TraceRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let throttle = col(|r| r.throttle);
    let title = format!(
        "{} on {}: {}",
        summary.vehicle, summary.track, summary.strategy
    );
    let figure = ecotwin::plot::run_over_time(
        &col(|r| r.time_s),
        &col(|r| r.speed_mps),
        &col(|r| r.battery_power_w),
        throttle_driven.then_some(throttle.as_slice()),
        &title,
    )?;
    let mut files = vec![dir.join("run.svg"), dir.join("run.png")];
    figure.write_svg(&files[0])?;
    figure.to_png(&files[1])?;
    if let Some(map) = track.and_then(|t| {
        cuesheet::run_map(t, trace, &title, "battery power", "W", |r| {
            r.battery_power_w
        })
    }) {
        cuesheet::write_map(&map, dir, MAP_STEM)?;
        files.push(dir.join(format!("{MAP_STEM}.svg")));
        files.push(dir.join(format!("{MAP_STEM}.png")));
    }
    super::report::write_summary(dir, summary)?;
    Ok(files)
}
