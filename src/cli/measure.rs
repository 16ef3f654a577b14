//! `ecotwin compare`, `ecotwin diagnose`, `ecotwin calibrate`: the model against logs.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use clap::Args;
use ecotwin::effects::{self, Effect};
use ecotwin::measure::calibrate::calibrate;
use ecotwin::measure::compare::compare;
use ecotwin::measure::corrections::{self, Corrections};
use ecotwin::measure::diagnose::{diagnose, DiagnoseSettings};
use ecotwin::measure::telemetry::{Mapping, Telemetry};
use ecotwin::measure::trip::Trip;
use ecotwin::vehicle::{SimpleEv, Vehicle};
use serde::Serialize;

/// Arguments shared by the measurement commands.
#[derive(Debug, Args)]
pub struct MeasureArgs {
    /// Vehicle file (.toml, or .json for a flat simple EV) or preset; a simple EV.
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
    /// Energy window of the diagnosis [s].
    #[arg(long, default_value_t = 60.0)]
    pub window_s: f64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub common: MeasureArgs,
    /// Effects to fit (comma-separated names); default: the top significant effect of `diagnose`.
    #[arg(long, value_delimiter = ',')]
    pub effects: Vec<String>,
    /// 1-based indices of the --telemetry trips held out for testing (e.g. --test 3).
    #[arg(long, value_delimiter = ',')]
    pub test: Vec<usize>,
    /// Where to write the calibrated vehicle.
    #[arg(long, default_value = "out/calibrated-vehicle.toml")]
    pub out: PathBuf,
}

struct Loaded {
    ev: SimpleEv,
    trips: Vec<Trip>,
    data_issues: Vec<String>,
    corrections: Vec<String>,
}

fn load(a: &MeasureArgs) -> Result<Loaded> {
    let Vehicle::SimpleEv(ev) = super::load_vehicle(&a.vehicle)? else {
        bail!(
            "vehicle `{}` is a SEM car: compare/diagnose/calibrate work on simple-EV models of logged trips (kind = \"simple_ev\")",
            a.vehicle
        );
    };
    let mapping = match &a.mapping {
        None => None,
        Some(m) if Path::new(m).exists() || m.ends_with(".toml") => {
            Some(Mapping::from_toml_file(Path::new(m))?)
        }
        Some(m) => Some(Mapping::builtin(m)?),
    };
    let corr = if a.no_corrections {
        Corrections::none()
    } else {
        match &a.corrections {
            Some(p) => Corrections::from_toml_file(p)?,
            None => Corrections::default(),
        }
    };
    let mut trips = Vec::new();
    let mut data_issues = Vec::new();
    let mut logs = Vec::new();
    for path in &a.telemetry {
        let (tel, report): (Telemetry, _) = Telemetry::from_csv(path, mapping.as_ref())?;
        for i in &report.issues {
            data_issues.push(format!("{}:{}: {}", path.display(), i.line, i.message));
        }
        let (fixed, log) = corrections::apply(&tel, &corr)?;
        for l in log.iter().filter(|l| l.applied && l.rows_changed > 0) {
            logs.push(format!("{}: {}", tel.name, l.message));
        }
        trips.push(Trip::from_telemetry(&fixed, ev.mass_kg)?);
    }
    Ok(Loaded {
        ev,
        trips,
        data_issues,
        corrections: logs,
    })
}

#[derive(Serialize)]
struct CompareOut<'a> {
    #[serde(flatten)]
    comparison: &'a ecotwin::measure::compare::Comparison,
    corrections: &'a [String],
    data_issues: &'a [String],
}

pub fn run_compare(a: &MeasureArgs, out: &mut dyn Write) -> Result<()> {
    let l = load(a)?;
    let effects = vehicle_effects(&l.ev)?;
    let c = compare(&l.ev, &l.trips, &effects, 1000.0);
    if a.json {
        let o = CompareOut {
            comparison: &c,
            corrections: &l.corrections,
            data_issues: &l.data_issues,
        };
        writeln!(out, "{}", serde_json::to_string_pretty(&o)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "trip                      measured J       model J   error %   power RMSE W   max drift J"
    )?;
    for t in &c.trips {
        writeln!(
            out,
            "{:<22} {:>13.0} {:>13.0} {:>+9.2} {:>14.0} {:>13.0}",
            t.file,
            t.energy_measured_j,
            t.energy_model_j,
            t.energy_error_pct,
            t.power_rmse_w,
            t.max_cumulative_drift_j
        )?;
    }
    writeln!(
        out,
        "overall: energy error {:+.2} %, mean |trip error| {:.2} %",
        c.overall.energy_error_pct, c.overall.mean_abs_trip_error_pct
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
    print_notes(&l, out)
}

fn print_notes(l: &Loaded, out: &mut dyn Write) -> Result<()> {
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
        for c in l.data_issues.iter().take(10) {
            writeln!(out, "  {c}")?;
        }
        if l.data_issues.len() > 10 {
            writeln!(out, "  … and {} more", l.data_issues.len() - 10)?;
        }
    }
    Ok(())
}

/// The effects already listed in a vehicle file.
fn vehicle_effects(ev: &SimpleEv) -> Result<Vec<(&'static dyn Effect, Vec<f64>)>> {
    ev.effects
        .iter()
        .map(|s| s.resolve(&ev.name).map_err(Into::into))
        .collect()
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
    let d = diagnose(&l.ev, &l.trips, &settings);
    if a.json {
        let o = DiagnoseOut {
            diagnosis: &d,
            corrections: &l.corrections,
            data_issues: &l.data_issues,
        };
        writeln!(out, "{}", serde_json::to_string_pretty(&o)?)?;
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
    print_notes(&l, out)
}

#[derive(Serialize)]
struct CalibrateOut<'a> {
    fitted: &'a [ecotwin::measure::calibrate::Fitted],
    correlation: &'a [Vec<f64>],
    warnings: &'a [String],
    before: ecotwin::measure::compare::Overall,
    after: ecotwin::measure::compare::Overall,
    test_before: Option<ecotwin::measure::compare::Overall>,
    test_after: Option<ecotwin::measure::compare::Overall>,
    vehicle_file: &'a Path,
}

pub fn run_calibrate(a: &CalibrateArgs, out: &mut dyn Write) -> Result<()> {
    let l = load(&a.common)?;
    let names: Vec<String> = if a.effects.is_empty() {
        let d = diagnose(
            &l.ev,
            &l.trips,
            &DiagnoseSettings {
                window_s: a.common.window_s,
                ..DiagnoseSettings::default()
            },
        );
        match d.top {
            Some(t) => vec![t],
            None => bail!("{}; name effects to fit anyway with --effects", d.verdict),
        }
    } else {
        a.effects.clone()
    };
    let effects: Vec<&'static dyn Effect> = names
        .iter()
        .map(|n| effects::by_name(n))
        .collect::<Result<_, _>>()?;
    for &i in &a.test {
        if i == 0 || i > l.trips.len() {
            bail!(
                "--test {i}: expected a trip number from 1 to {}",
                l.trips.len()
            );
        }
    }
    let (mut train, mut test) = (Vec::new(), Vec::new());
    for (i, t) in l.trips.iter().enumerate() {
        if a.test.contains(&(i + 1)) {
            test.push(t.clone());
        } else {
            train.push(t.clone());
        }
    }
    if train.is_empty() {
        bail!("every trip is held out for testing: keep at least one for training");
    }
    let cal = calibrate(&l.ev, &effects, &train, &test, a.common.window_s)?;
    let mut calibrated = l.ev.clone();
    calibrated.effects = cal.specs.clone();
    calibrated.description = format!(
        "{} — calibrated with {}",
        l.ev.description,
        names.join(", ")
    );
    let text = toml::to_string(&calibrated)?;
    super::write_file(&a.out, &text)?;
    if a.common.json {
        let o = CalibrateOut {
            fitted: &cal.fitted,
            correlation: &cal.correlation,
            warnings: &cal.warnings,
            before: cal.before,
            after: cal.after,
            test_before: cal.test_before,
            test_after: cal.test_after,
            vehicle_file: &a.out,
        };
        writeln!(out, "{}", serde_json::to_string_pretty(&o)?)?;
        return Ok(());
    }
    writeln!(out, "fitted on {} trip(s):", train.len())?;
    for f in &cal.fitted {
        writeln!(
            out,
            "  {}.{:<16} {:>12.5} ± {:.5}",
            f.effect, f.parameter, f.value, f.uncertainty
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
    writeln!(out, "calibrated vehicle: {}", a.out.display())?;
    Ok(())
}
