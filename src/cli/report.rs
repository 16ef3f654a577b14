//! `ecotwin report DIR`: one self-contained HTML file from a result directory; and the
//! helper every command calls to record its command line and inputs there (`run.json`).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use ecotwin::io::run_record::RunRecord;

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Result directory: the --out of optimize or cuesheet, the --plot of simulate, compare,
    /// diagnose or calibrate.
    pub dir: PathBuf,
    /// Where to write the HTML file [default: DIR/report.html].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(args: &ReportArgs, out: &mut dyn Write) -> Result<()> {
    let (report, path) = ecotwin::report::write(&args.dir, args.out.as_deref())?;
    writeln!(
        out,
        "report: {} ({} figure(s){}{})",
        path.display(),
        report.figures.len(),
        if report.has_summary { ", summary" } else { "" },
        if report.has_run_record {
            ", command and inputs"
        } else {
            ", no run.json: command and inputs unknown"
        }
    )?;
    Ok(())
}

/// Writes `dir/run.json`: this process's command line, the ecotwin version, and each input,
/// given as (role, command-line argument): a file (hashed) or a preset name. For example,
/// from `optimize`:
///
/// ```text
/// super::report::record_run(&args.out, "optimize", &[("vehicle", &args.vehicle), ("track", &args.track), ("reference", &args.reference)])?;
/// ```
pub fn record_run(dir: &Path, command: &str, inputs: &[(&str, &str)]) -> Result<PathBuf> {
    record_run_with_outputs(dir, command, inputs, &[])
}

/// [`record_run`], noting files the run wrote outside `dir`.
pub fn record_run_with_outputs(
    dir: &Path,
    command: &str,
    inputs: &[(&str, &str)],
    outputs: &[&Path],
) -> Result<PathBuf> {
    let mut record = RunRecord::from_env(command);
    for (role, arg) in inputs {
        record = record.with_arg(role, arg)?;
    }
    for o in outputs {
        record = record.with_output(o);
    }
    record
        .write(dir)
        .with_context(|| format!("recording the run in {}", dir.display()))
}

/// Writes `value` as `dir/summary.json` (the same object `--json` prints).
pub fn write_summary(dir: &Path, value: &impl serde::Serialize) -> Result<()> {
    super::write_file(
        &dir.join(ecotwin::report::SUMMARY_FILE),
        &serde_json::to_string_pretty(value)?,
    )
}

/// `compare`, `diagnose` and `calibrate` with `--plot DIR`: writes the JSON summary (what
/// `--json` prints) and `run.json` into DIR, so that `ecotwin report DIR` has the tables, the
/// command and the inputs. Does nothing without `--plot`.
pub fn record_measure(
    a: &super::measure::MeasureArgs,
    command: &str,
    summary: &impl serde::Serialize,
    outputs: &[&Path],
) -> Result<()> {
    let Some(dir) = &a.plot else {
        return Ok(());
    };
    write_summary(dir, summary)?;
    let telemetry: Vec<String> = a
        .telemetry
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    let corrections = a.corrections.as_ref().map(|p| p.display().to_string());
    let mut inputs = vec![("vehicle", a.vehicle.as_str())];
    inputs.extend(a.mapping.as_deref().map(|m| ("mapping", m)));
    inputs.extend(corrections.as_deref().map(|c| ("corrections", c)));
    inputs.extend(a.laps.track.as_deref().map(|t| ("track", t)));
    inputs.extend(telemetry.iter().map(|t| ("telemetry", t.as_str())));
    record_run_with_outputs(dir, command, &inputs, outputs)?;
    Ok(())
}
