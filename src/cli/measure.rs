//! `ecotwin compare`, `ecotwin diagnose`, `ecotwin calibrate`: the model against logs.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use clap::Args;
use ecotwin::effects::{self, Effect};
use ecotwin::io::staged::Staged;
use ecotwin::measure::calibrate::{calibrate_trips, OwnEffects, TripPayloadPrior};
use ecotwin::measure::compare::compare_with;
use ecotwin::measure::corrections::{self, Corrections};
use ecotwin::measure::diagnose::{diagnose, DiagnoseSettings};
use ecotwin::measure::model::Model;
use ecotwin::measure::telemetry::{Mapping, Telemetry};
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

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub common: MeasureArgs,
    /// Effects to fit (comma-separated names); default: the top significant effect of `diagnose`
    /// on the training trips, or, when that changes no modelled energy, the energy effect that
    /// predicts unseen training trips best (inner cross-validation; docs/measurement.md).
    #[arg(long, value_delimiter = ',')]
    pub effects: Vec<String>,
    /// 1-based indices of the --telemetry trips held out for testing (e.g. --test 3).
    #[arg(long, value_delimiter = ',')]
    pub test: Vec<usize>,
    /// Keep the effects the vehicle file already carries at their values (default: refit
    /// them jointly with the new ones, starting from the file's values).
    #[arg(long)]
    pub freeze: bool,
    /// Where to write the calibrated vehicle.
    #[arg(long, default_value = "out/calibrated-vehicle.toml")]
    pub out: PathBuf,
    /// Cross-validate: `loo` (leave one trip out) chooses and fits the effects on all trips
    /// but one, for every trip, and prints the held-out errors and their mean.
    #[arg(long, value_parser = ["loo"])]
    pub cv: Option<String>,
    /// Fit a payload per training trip (a trip-level parameter, kept apart from the global
    /// effects) with a Gaussian prior N(0, SD²) around the vehicle's mass [kg]; trips whose
    /// mass is logged or in --trip-table keep it, test and held-out trips carry none.
    #[arg(long, value_name = "SD_KG")]
    pub trip_payload_sd_kg: Option<f64>,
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
    let mapping = load_mapping(a)?;
    let corr = if a.no_corrections {
        Corrections::none()
    } else {
        match &a.corrections {
            Some(p) => Corrections::from_toml_file(p)?,
            None => Corrections::default(),
        }
    };
    super::simulate::check_range("--window-s", a.window_s, 1.0, 3600.0)?;
    let table = match &a.trip_table {
        Some(p) => ecotwin::measure::trip::read_trip_table(p)?,
        None => Default::default(),
    };
    let mut trips = Vec::new();
    let mut data_issues = Vec::new();
    let mut logs = Vec::new();
    let mut unmeasured = Vec::new();
    let scoring = a.laps.scoring()?;
    let want_laps = a
        .laps
        .wanted(matches!(model.to_vehicle()?, Vehicle::SemCar(_)));
    let (mut laps, mut trip_file) = (Vec::new(), Vec::new());
    let mut stems = Vec::new();
    for path in &a.telemetry {
        let (tel, report): (Telemetry, _) = Telemetry::from_csv(path, mapping.as_ref())?;
        if want_laps {
            laps.push(super::laps::split(&tel, &a.laps)?);
        }
        for i in &report.issues {
            data_issues.push(format!("{}:{}: {}", path.display(), i.line, i.message));
        }
        // rows whose speed is not measured are cut out before anything else (never scored)
        // and a gap the import reported ends a piece (the model does not drive across it)
        let gaps: Vec<usize> = report
            .issues_of(ecotwin::measure::telemetry::IssueKind::Gap)
            .map(|i| i.row)
            .collect();
        for piece in tel.measured_pieces(&gaps) {
            let (fixed, log) = corrections::apply(&piece, &corr)?;
            for l in log.iter().filter(|l| l.applied && l.rows_changed > 0) {
                logs.push(format!("{}: {}", piece.name, l.message));
            }
            let logged: Vec<String> = if a.ignore_logged_loads {
                Vec::new()
            } else {
                fixed
                    .extra
                    .keys()
                    .filter(|k| ecotwin::measure::trip::is_known_load(k))
                    .cloned()
                    .collect()
            };
            let (known, issues) = ecotwin::measure::trip::usable_known_loads(&fixed, &logged);
            data_issues.extend(issues.iter().map(|m| format!("{}: {m}", piece.name)));
            let trip = Trip::from_telemetry(&fixed, &model, &known)?;
            if trip.measured_j.is_none() {
                data_issues.push(format!(
                    "{}: no measured energy (no battery_power_w, nor battery_voltage_v with battery_current_a): this trip is not scored",
                    path.display()
                ));
                unmeasured.push(path.display().to_string());
            }
            trips.push(trip);
            trip_file.push(laps.len().saturating_sub(1));
            stems.push(tel.name.clone());
        }
    }
    let trips = ecotwin::measure::trip::apply_trip_table(trips, &stems, &table, model.mass_kg());
    let names: Vec<String> = a
        .telemetry
        .iter()
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    if let Some(t) = table.keys().find(|t| !names.contains(t)) {
        bail!(
            "{}: trip `{t}` is not one of the --telemetry files (their names: {})",
            a.trip_table.as_deref().unwrap_or(Path::new("")).display(),
            names.join(", ")
        );
    }
    if unmeasured.len() == trips.len() {
        bail!(
            "no measured energy in {}: the log has no battery_power_w, nor battery_voltage_v with battery_current_a, \
             so there is nothing to score the model against; map a power column, or voltage and current, \
             with --mapping (docs/measurement.md)",
            unmeasured.join(", ")
        );
    }
    Ok(Loaded {
        model,
        trips,
        data_issues,
        corrections: logs,
        laps,
        trip_file,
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
        // forward mode draws no figures yet: say so rather than write a directory without them
        if let Some(dir) = &a.plot {
            bail!(
                "--plot {}: `compare` in forward mode (a sem_car vehicle) draws no figures yet; \
                 run without --plot (the tables are in the text and --json), or use \
                 `diagnose`/`calibrate --plot`, which judge the SEM car in backward mode",
                dir.display()
            );
        }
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
    let settings = DiagnoseSettings {
        window_s: a.window_s,
        ..DiagnoseSettings::default()
    };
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

#[derive(Serialize)]
struct CalibrateOut<'a> {
    fitted: &'a [ecotwin::measure::calibrate::Fitted],
    #[serde(serialize_with = "ecotwin::io::finite::matrix_null_if_not_finite")]
    correlation: &'a [Vec<f64>],
    warnings: &'a [String],
    rejected: &'a [String],
    before: ecotwin::measure::compare::Overall,
    after: ecotwin::measure::compare::Overall,
    test_before: Option<ecotwin::measure::compare::Overall>,
    test_after: Option<ecotwin::measure::compare::Overall>,
    vehicle_file: &'a Path,
    cross_validation: Option<&'a ecotwin::measure::crossval::CrossValidation>,
    /// The payload fitted per training trip (`--trip-payload-sd-kg`; empty otherwise).
    trip_payloads: &'a [ecotwin::measure::calibrate::TripPayload],
    /// How the effect was chosen when none was named (`null` when `--effects` named them).
    default_choice: Option<&'a ecotwin::measure::choice::DefaultChoice>,
    laps: Option<super::laps::BeforeAfterLaps<'a>>,
}

/// The leave-one-trip-out table.
fn print_cross_validation(
    cv: &ecotwin::measure::crossval::CrossValidation,
    out: &mut dyn Write,
) -> Result<()> {
    writeln!(
        out,
        "leave-one-trip-out: each trip scored with the effects chosen and fitted on the others"
    )?;
    writeln!(
        out,
        "  {:<22} {:<24} {:>12} {:>12}",
        "held-out trip", "fitted on the others", "nominal %", "held-out %"
    )?;
    for h in &cv.folds {
        let fitted = if h.effects.is_empty() {
            "(nothing significant)".to_string()
        } else {
            h.effects.join("+")
        };
        writeln!(
            out,
            "  {:<22} {:<24} {:>+12.2} {:>+12.2}",
            h.trip, fitted, h.nominal_error_pct, h.error_pct
        )?;
    }
    writeln!(
        out,
        "  mean |held-out error| {:.2} % (model as given {:.2} %)",
        cv.mean_abs_error_pct, cv.mean_abs_nominal_pct
    )?;
    Ok(())
}

/// The calibrated model as a vehicle file (TOML), its description naming the effects added.
pub(super) fn vehicle_toml(model: &Model, added: &[String]) -> Result<String> {
    Ok(match &model.to_vehicle()? {
        Vehicle::SimpleEv(ev) => {
            let mut ev = ev.clone();
            ev.description = format!("{} — calibrated with {}", ev.description, added.join(", "));
            ecotwin::io::finite::check("calibrated vehicle", &ev)?;
            toml::to_string(&ev)?
        }
        Vehicle::SemCar(car) => {
            let mut p = car.params.clone();
            p.description = format!("{} — calibrated with {}", p.description, added.join(", "));
            ecotwin::io::finite::check("calibrated vehicle", &p)?;
            toml::to_string(&p)?
        }
        other => bail!("calibrate: cannot write a {} vehicle", other.name()),
    })
}

/// The trips split by `--test` (1-based numbers of held-out trips) into training and test.
pub(super) fn split_trips(trips: &[Trip], held_out: &[usize]) -> Result<(Vec<Trip>, Vec<Trip>)> {
    for &i in held_out {
        if i == 0 || i > trips.len() {
            bail!(
                "--test {i}: expected a trip number from 1 to {}",
                trips.len()
            );
        }
    }
    let (mut train, mut test) = (Vec::new(), Vec::new());
    for (i, t) in trips.iter().enumerate() {
        if held_out.contains(&(i + 1)) {
            test.push(t.clone());
        } else {
            train.push(t.clone());
        }
    }
    if train.is_empty() {
        bail!("every trip is held out for testing: keep at least one for training");
    }
    Ok((train, test))
}

pub fn run_calibrate(a: &CalibrateArgs, out: &mut dyn Write) -> Result<()> {
    if a.cv.is_some() && !a.test.is_empty() {
        bail!("--cv loo holds out every trip in turn: it does not take --test");
    }
    let l = load(&a.common)?;
    let (train, test) = split_trips(&l.trips, &a.test)?;
    // the default choice sees the training trips only: a test trip never influences what is fitted
    let choice = a.effects.is_empty().then(|| {
        let settings = DiagnoseSettings {
            window_s: a.common.window_s,
            ..DiagnoseSettings::default()
        };
        ecotwin::measure::choice::choose_default(&l.model, &train, &settings)
    });
    let names: Vec<String> = match &choice {
        Some(c) => match &c.effect {
            Some(name) => vec![name.clone()],
            None => bail!(
                "on the {} training trip(s): {}; name effects to fit anyway with --effects",
                train.len(),
                c.reason
            ),
        },
        None => a.effects.clone(),
    };
    let effects: Vec<&'static dyn Effect> = names
        .iter()
        .map(|n| effects::by_name(n))
        .collect::<Result<_, _>>()?;
    let own = if a.freeze {
        OwnEffects::Freeze
    } else {
        OwnEffects::Refit
    };
    let payload = match a.trip_payload_sd_kg {
        Some(sd) if !(sd.is_finite() && sd > 0.0) => {
            bail!("--trip-payload-sd-kg {sd}: expected a positive standard deviation in kg")
        }
        Some(sd) => Some(TripPayloadPrior {
            mean_kg: 0.0,
            sd_kg: sd,
        }),
        None => None,
    };
    let mut cal = calibrate_trips(
        &l.model,
        &effects,
        &train,
        &test,
        a.common.window_s,
        own,
        payload,
    )?;
    // scored with this run's energy floor (--min-scored-energy-j)
    cal.score(&l.model, &train, &test, &l.scoring);
    let cv = match a.cv {
        Some(_) => {
            let named: Vec<&'static dyn Effect> = if a.effects.is_empty() {
                Vec::new()
            } else {
                effects.clone()
            };
            let settings = DiagnoseSettings {
                window_s: a.common.window_s,
                ..DiagnoseSettings::default()
            };
            Some(ecotwin::measure::crossval::leave_one_trip_out(
                &l.model, &named, &l.trips, &settings, own, payload,
            )?)
        }
        None => None,
    };
    let text = vehicle_toml(&cal.calibrated, &names)?;
    let mut files = Staged::new();
    files.write(&a.out, text.as_bytes())?;
    let mut figure = None;
    if let Some(dir) = &a.common.plot {
        // only the scored trips: a percent error below the energy floor means nothing
        let before = compare_with(&l.model, &l.trips, 1e9, &l.scoring);
        let after = compare_with(&cal.calibrated, &l.trips, 1e9, &l.scoring);
        let rows: Vec<(String, f64, f64)> = before
            .trips
            .iter()
            .zip(&after.trips)
            .enumerate()
            .filter_map(|(i, (b, af))| {
                let tag = if a.test.contains(&(i + 1)) {
                    " (test)"
                } else {
                    ""
                };
                Some((
                    format!("{}{tag}", b.file),
                    b.score.energy_error_pct?,
                    af.score.energy_error_pct?,
                ))
            })
            .collect();
        if rows.is_empty() {
            bail!(
                "--plot {}: no trip is scored (each is below the energy floor or has no measured \
                 energy), so there is no error to draw; run without --plot",
                dir.display()
            );
        }
        let fig = ecotwin::plot::before_after(
            &rows,
            &format!(
                "trip energy error before and after adding {}",
                names.join(", ")
            ),
        )?;
        figure = Some(super::measure_plots::save(
            &mut files,
            &fig,
            dir,
            "before-after",
        )?);
    }
    let (laps_before, laps_after) = (l.lap_rows(&l.model), l.lap_rows(&cal.calibrated));
    let o = CalibrateOut {
        fitted: &cal.fitted,
        correlation: &cal.correlation,
        warnings: &cal.warnings,
        rejected: &cal.rejected,
        before: cal.before,
        after: cal.after,
        test_before: cal.test_before,
        test_after: cal.test_after,
        vehicle_file: &a.out,
        cross_validation: cv.as_ref(),
        trip_payloads: &cal.trip_payloads,
        default_choice: choice.as_ref(),
        laps: (!l.laps.is_empty())
            .then(|| super::laps::BeforeAfterLaps::new(&l.laps, &laps_before, &laps_after)),
    };
    let json = super::json("calibration", &o)?;
    files.commit()?;
    super::report::record_measure(&a.common, "calibrate", &o, &[&a.out])?;
    if a.common.json {
        writeln!(out, "{json}")?;
        return Ok(());
    }
    if let Some(c) = &choice {
        writeln!(out, "default choice: {}", c.reason)?;
    }
    writeln!(out, "fitted on {} trip(s):", train.len())?;
    for f in &cal.fitted {
        let sd = if f.uncertainty.is_finite() {
            format!("± {:<10}", num(f.uncertainty))
        } else {
            "± inf (not identifiable from these data)".to_string()
        };
        writeln!(
            out,
            "  {:<34} {:>11} {sd}  range [{}, {}]",
            format!("{}.{}", f.effect, f.parameter),
            num(f.value),
            num(f.lower),
            num(f.upper)
        )?;
    }
    if !cal.trip_payloads.is_empty() {
        writeln!(
            out,
            "payload per training trip (a trip-level parameter, prior 0 ± {} kg; not in the vehicle file):",
            num(a.trip_payload_sd_kg.unwrap_or(f64::NAN))
        )?;
        for p in &cal.trip_payloads {
            writeln!(
                out,
                "  {:<22} {:>+8.0} ± {:.0} kg",
                p.trip, p.payload_kg, p.uncertainty_kg
            )?;
        }
    }
    if !cal.rejected.is_empty() {
        writeln!(
            out,
            "  not written to the vehicle file (physically implausible): {}",
            cal.rejected.join(", ")
        )?;
    }
    for w in &cal.warnings {
        writeln!(out, "  warning: {w}")?;
    }
    writeln!(
        out,
        "training trips: mean |trip error| {:.2} % → {:.2} %  (total {:+.2} % → {:+.2} %)",
        cal.before.mean_abs_trip_error_pct,
        cal.after.mean_abs_trip_error_pct,
        cal.before.energy_error_pct,
        cal.after.energy_error_pct
    )?;
    if cal.before.scored_trips < train.len() {
        writeln!(
            out,
            "  note: {} of {} training trip(s) scored; the others measured less than {:.0} J (near a standstill): no percent error for them",
            cal.before.scored_trips,
            train.len(),
            l.scoring.min_scored_energy_j
        )?;
    }
    if let (Some(b), Some(af)) = (cal.test_before, cal.test_after) {
        writeln!(
            out,
            "test trips:     mean |trip error| {:.2} % → {:.2} %  (total {:+.2} % → {:+.2} %)",
            b.mean_abs_trip_error_pct,
            af.mean_abs_trip_error_pct,
            b.energy_error_pct,
            af.energy_error_pct
        )?;
    }
    if let Some(cv) = &cv {
        print_cross_validation(cv, out)?;
    }
    if let Some(laps) = &o.laps {
        laps.print(out)?;
    }
    writeln!(out, "calibrated vehicle: {}", a.out.display())?;
    if let Some(f) = figure {
        writeln!(out, "figure: {}", f.display())?;
    }
    Ok(())
}
