//! `ecotwin compare`, `ecotwin diagnose`, `ecotwin calibrate`: the model against logs.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;
use ecotwin::io::staged::Staged;
use ecotwin::measure::campaign::{read_campaign, CampaignSettings};
use ecotwin::measure::compare::compare_with;
use ecotwin::measure::corrections::Corrections;
use ecotwin::measure::diagnose::{diagnose, DiagnoseSettings};
use ecotwin::measure::model::Model;
use ecotwin::measure::telemetry::Mapping;
use ecotwin::measure::trip::Trip;
use ecotwin::vehicle::Vehicle;
use serde::Serialize;

/// Arguments shared by the measurement commands.
#[derive(Debug, Args)]
pub struct MeasureArgs {
    /// Vehicle file (.toml, or .json for a flat simple EV) or preset: a simple EV, or a SEM
    /// car (judged in backward mode from the logged speed; `compare` runs it forward from the
    /// logged throttle). The effects the file lists are applied.
    #[arg(long)]
    pub vehicle: String,
    /// Telemetry CSV files (several trips are judged together).
    #[arg(long, required = true, num_args = 1..)]
    pub telemetry: Vec<PathBuf>,
    /// Column mapping for foreign logs: a file or a shipped name (bmw-i3, rakata-sem).
    #[arg(long)]
    pub mapping: Option<String>,
    /// Data corrections (TOML); default: the minibus pipeline (docs/measurement.md).
    #[arg(long)]
    pub corrections: Option<PathBuf>,
    /// Switch every data correction off.
    #[arg(long)]
    pub no_corrections: bool,
    /// Energy window of the diagnosis [s] (1 to 3600).
    #[arg(long, default_value_t = DiagnoseSettings::default().window_s, allow_negative_numbers = true)]
    pub window_s: f64,
    /// Do not use logged auxiliary power channels (`*_power_w` in the mapping's `[extra]`,
    /// e.g. the BMW i3's heater and A/C) as known loads; by default they are added to the
    /// model's power and the residual is judged after them.
    #[arg(long)]
    pub ignore_logged_loads: bool,
    /// Trip table (CSV with a header `trip,mass_kg` or `trip,payload_kg`): the mass of each
    /// trip by its file stem (the vehicle plus that day's driver and payload), or the payload
    /// on top of the vehicle's mass (e.g. a dataset's "+70 kg" notes); other trips keep the
    /// vehicle's mass. A trip-level parameter: never fitted, never shared between trips.
    #[arg(long)]
    pub trip_table: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write figures (SVG and PNG) into this directory.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub laps: super::laps::LapArgs,
}

impl MeasureArgs {
    /// The diagnosis settings of these arguments (the window; the rest at their defaults).
    pub fn diagnose_settings(&self) -> DiagnoseSettings {
        DiagnoseSettings {
            window_s: self.window_s,
            ..DiagnoseSettings::default()
        }
    }
}

pub(super) fn load_mapping(a: &MeasureArgs) -> Result<Option<Mapping>> {
    Ok(match &a.mapping {
        None => None,
        Some(m) if Path::new(m).exists() || m.ends_with(".toml") => {
            Some(Mapping::from_toml_file(Path::new(m))?)
        }
        Some(m) => Some(Mapping::builtin(m)?),
    })
}

pub(super) struct Loaded {
    pub(super) model: Model,
    pub(super) trips: Vec<Trip>,
    pub(super) data_issues: Vec<String>,
    pub(super) corrections: Vec<String>,
    /// The lap split of each log (when laps are reported) and the log of each trip.
    pub(super) laps: Vec<super::laps::FileLaps>,
    pub(super) trip_file: Vec<usize>,
    pub(super) scoring: ecotwin::measure::lap_compare::Scoring,
}

impl Loaded {
    /// Every trip's laps with `model`.
    pub(super) fn lap_rows(
        &self,
        model: &Model,
    ) -> Vec<ecotwin::measure::lap_compare::LapComparison> {
        if self.laps.is_empty() {
            return Vec::new();
        }
        self.trips
            .iter()
            .zip(&self.trip_file)
            .flat_map(|(trip, &f)| {
                ecotwin::measure::lap_compare::trip_laps(
                    &self.laps[f].split,
                    trip,
                    model,
                    &self.scoring,
                )
            })
            .collect()
    }
}

pub(super) fn load(a: &MeasureArgs) -> Result<Loaded> {
    let model = Model::new(&super::load_vehicle(&a.vehicle)?)?;
    super::simulate::check_range("--window-s", a.window_s, 1.0, 3600.0)?;
    let scoring = a.laps.scoring()?;
    let want_laps = a
        .laps
        .wanted(matches!(model.to_vehicle()?, Vehicle::SemCar(_)));
    let settings = CampaignSettings {
        mapping: load_mapping(a)?,
        corrections: if a.no_corrections {
            Corrections::none()
        } else {
            match &a.corrections {
                Some(p) => Corrections::from_toml_file(p)?,
                None => Corrections::default(),
            }
        },
        use_logged_loads: !a.ignore_logged_loads,
        trip_table: match &a.trip_table {
            Some(p) => ecotwin::measure::trip::read_trip_table(p)?,
            None => Default::default(),
        },
        trip_table_file: a.trip_table.clone(),
        laps: if want_laps {
            Some(a.laps.settings()?)
        } else {
            None
        },
    };
    let c = read_campaign(&a.telemetry, &model, &settings)?;
    Ok(Loaded {
        model,
        trips: c.trips,
        data_issues: c.data_issues,
        corrections: c.corrections,
        laps: c
            .laps
            .into_iter()
            .map(|(file, split)| super::laps::FileLaps { file, split })
            .collect(),
        trip_file: c.trip_file,
        scoring,
    })
}

#[derive(Serialize)]
struct CompareOut<'a> {
    #[serde(flatten)]
    comparison: &'a ecotwin::measure::compare::Comparison,
    corrections: &'a [String],
    data_issues: &'a [String],
    laps: Option<LapsOut<'a>>,
}

/// The laps in a JSON output.
#[derive(Serialize)]
struct LapsOut<'a> {
    splits: &'a [super::laps::FileLaps],
    rows: &'a [ecotwin::measure::lap_compare::LapComparison],
    summary: ecotwin::measure::lap_compare::LapSummary,
}

pub fn run_compare(a: &MeasureArgs, out: &mut dyn Write) -> Result<()> {
    if let Vehicle::SemCar(car) = super::load_vehicle(&a.vehicle)? {
        return super::laps::run_forward_compare(a, &car, out);
    }
    let l = load(a)?;
    let c = compare_with(&l.model, &l.trips, 1000.0, &l.scoring);
    let lap_rows = l.lap_rows(&l.model);
    let lap_summary = ecotwin::measure::lap_compare::summarise(&lap_rows);
    let o = CompareOut {
        comparison: &c,
        corrections: &l.corrections,
        data_issues: &l.data_issues,
        laps: (!l.laps.is_empty()).then_some(LapsOut {
            splits: &l.laps,
            rows: &lap_rows,
            summary: lap_summary,
        }),
    };
    let json = super::json("comparison", &o)?;
    let mut files = Staged::new();
    let figures = match &a.plot {
        Some(dir) => super::measure_plots::compare_plots(&mut files, &l, &c, dir)?,
        None => Vec::new(),
    };
    files.commit()?;
    super::report::record_measure(a, "compare", &o, &[])?;
    if a.json {
        writeln!(out, "{json}")?;
        return Ok(());
    }
    writeln!(
        out,
        "trip                      measured J       model J   error %   power RMSE W   max drift J"
    )?;
    for t in &c.trips {
        writeln!(
            out,
            "{:<22} {:>13.0} {:>13.0} {:>9} {:>14.0} {:>13.0}",
            t.file,
            t.energy_measured_j,
            t.energy_model_j,
            t.score
                .energy_error_pct
                .map_or("-".to_string(), |e| format!("{e:+.2}")),
            t.power_rmse_w,
            t.max_cumulative_drift_j
        )?;
        for w in &t.score.warnings {
            writeln!(out, "  warning: {}: {w}", t.file)?;
        }
    }
    writeln!(
        out,
        "overall: energy error {:+.2} %, mean |trip error| {:.2} % over {} scored trip(s) of {}",
        c.overall.energy_error_pct,
        c.overall.mean_abs_trip_error_pct,
        c.overall.scored_trips,
        c.trips.len()
    )?;
    writeln!(out, "\nwhere it fails, by regime:\nregime        time s     measured J       model J    residual J   share %")?;
    for r in &c.regimes {
        writeln!(
            out,
            "{:<11} {:>8.0} {:>14.0} {:>13.0} {:>13.0} {:>9.1}",
            r.regime,
            r.time_s,
            r.energy_measured_j,
            r.energy_model_j,
            r.residual_j,
            r.residual_share_pct
        )?;
    }
    let mut worst: Vec<_> = c
        .segments
        .iter()
        .filter(|g| g.energy_measured_j.abs() > 0.0)
        .collect();
    worst.sort_by(|a, b| {
        b.energy_error_pct
            .abs()
            .total_cmp(&a.energy_error_pct.abs())
    });
    if !worst.is_empty() {
        writeln!(
            out,
            "\nwhere it fails, by 1 km segment (the five worst of {}):",
            c.segments.len()
        )?;
        writeln!(
            out,
            "trip                     from m     to m     measured J       model J   error %"
        )?;
        for g in worst.iter().take(5) {
            writeln!(
                out,
                "{:<22} {:>8.0} {:>8.0} {:>14.0} {:>13.0} {:>+9.1}",
                g.file,
                g.start_m,
                g.end_m,
                g.energy_measured_j,
                g.energy_model_j,
                g.energy_error_pct
            )?;
        }
    }
    if !l.laps.is_empty() {
        super::laps::print_laps(&l.laps, &lap_rows, &lap_summary, out)?;
    }
    for f in &figures {
        writeln!(out, "figure: {}", f.display())?;
    }
    print_notes(&l, out)
}

/// The data issues: the first 10, and how many more there are (all of them in --json).
pub(super) fn print_issues(issues: &[String], out: &mut dyn Write) -> Result<()> {
    for i in issues.iter().take(10) {
        writeln!(out, "  data: {i}")?;
    }
    if issues.len() > 10 {
        writeln!(
            out,
            "  … and {} more data issues (all of them in --json)",
            issues.len() - 10
        )?;
    }
    Ok(())
}

pub(super) fn print_notes(l: &Loaded, out: &mut dyn Write) -> Result<()> {
    if !l.corrections.is_empty() {
        writeln!(out, "\ndata corrections applied:")?;
        for c in &l.corrections {
            writeln!(out, "  {c}")?;
        }
    }
    if !l.data_issues.is_empty() {
        writeln!(
            out,
            "\ndata problems found on import ({}):",
            l.data_issues.len()
        )?;
        print_issues(&l.data_issues, out)?;
    }
    Ok(())
}

#[derive(Serialize)]
struct DiagnoseOut<'a> {
    #[serde(flatten)]
    diagnosis: &'a ecotwin::measure::diagnose::Diagnosis,
    corrections: &'a [String],
    data_issues: &'a [String],
}

pub fn run_diagnose(a: &MeasureArgs, out: &mut dyn Write) -> Result<()> {
    let l = load(a)?;
    let settings = a.diagnose_settings();
    let d = diagnose(&l.model, &l.trips, &settings);
    let o = DiagnoseOut {
        diagnosis: &d,
        corrections: &l.corrections,
        data_issues: &l.data_issues,
    };
    let json = super::json("diagnosis", &o)?;
    let mut files = Staged::new();
    let figures = match &a.plot {
        Some(dir) => diagnose_plots(&mut files, &l, &d, dir)?,
        None => Vec::new(),
    };
    files.commit()?;
    super::report::record_measure(a, "diagnose", &o, &[])?;
    if a.json {
        writeln!(out, "{json}")?;
        return Ok(());
    }
    writeln!(out, "{}\n", d.verdict)?;
    writeln!(out, "effect               explained   ΔBIC     significant   mean |trip error| %   (nominal {:.2} %)", d.baseline_mean_abs_trip_error_pct)?;
    for c in &d.effects {
        writeln!(
            out,
            "{:<20} {:>8.1} % {:>8.1}   {:<11}   {:>8.2}",
            c.name,
            100.0 * c.explained_fraction,
            c.delta_bic,
            if c.significant { "yes" } else { "no" },
            c.mean_abs_trip_error_pct
        )?;
    }
    let flagged: Vec<_> = d
        .effects
        .iter()
        .filter(|c| !c.warnings.is_empty())
        .collect();
    if !flagged.is_empty() {
        writeln!(out, "\nwarnings on the fits:")?;
        for c in flagged {
            for w in &c.warnings {
                writeln!(out, "  {}: {w}", c.name)?;
            }
        }
    }
    for f in &figures {
        writeln!(out, "figure: {}", f.display())?;
    }
    print_notes(&l, out)
}

/// The diagnosis figures: the share of the residual each candidate explains, and the
/// nominal model against the measurement (per trip, and by regime) that it starts from.
fn diagnose_plots(
    files: &mut Staged,
    l: &Loaded,
    d: &ecotwin::measure::diagnose::Diagnosis,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    use ecotwin::plot::{Axis, BarGroup, Figure, Panel};
    let names: Vec<String> = d.effects.iter().map(|c| c.name.clone()).collect();
    let explained: Vec<f64> = d
        .effects
        .iter()
        .map(|c| 100.0 * c.explained_fraction)
        .collect();
    let figure = Figure::new(d.verdict.clone())
        .with_panel(
            Panel::bars(
                Axis::new("candidate effect", ""),
                Axis::new("residual explained", "%"),
                names,
                vec![BarGroup::new(
                    "share of the windowed energy residual",
                    &explained,
                )],
            )
            .with_title("What each effect explains, fitted alone"),
        )
        .with_size(960, 440);
    figure.validate()?;
    let mut written = vec![super::measure_plots::save(
        files,
        &figure,
        dir,
        "effects-explained",
    )?];
    let c = compare_with(&l.model, &l.trips, 1000.0, &l.scoring);
    written.extend(super::measure_plots::compare_plots(files, l, &c, dir)?);
    Ok(written)
}

/// A number for a table: four significant digits, in scientific notation when it is very
/// small or large (a cornering drag of 2.2e-5 rad/N must not print as 0.00000).
pub(super) fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-2..1e5).contains(&a) {
        format!("{:.4}", x)
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        format!("{x:.3e}")
    }
}
