//! Laps in the measurement commands: the options that split a log into laps, the scoring
//! rules, the forward comparison of a SEM car, and the per-lap tables.

use std::io::Write;

use anyhow::Result;
use clap::Args;
use ecotwin::measure::lap_compare::{summarise, EnergyScore, LapComparison, LapSummary, Scoring};
use ecotwin::measure::laps::{split_laps, LapMethod, LapSettings, LapSplit};
use ecotwin::measure::telemetry::Telemetry;
use serde::Serialize;

use super::measure::MeasureArgs;

/// How a log is split into laps and when a figure is scored.
#[derive(Debug, Args)]
pub struct LapArgs {
    /// Split the log into laps every this many metres of logged distance [m] (the log must
    /// start on the line). Default: by GPS positions, a lap each time the car passes its
    /// first position again.
    #[arg(long, allow_negative_numbers = true)]
    pub lap_m: Option<f64>,
    /// Track (file or preset) whose `lap_length_m` splits the log, as --lap-m.
    #[arg(long, conflicts_with = "lap_m")]
    pub track: Option<String>,
    /// Radius of the start gate for laps by positions [m] (1 to 500; the car must leave
    /// twice as far before a new pass counts).
    #[arg(long, default_value_t = 15.0, allow_negative_numbers = true)]
    pub lap_gate_m: f64,
    /// A lap by positions is at least this long [m] (0 to 100000).
    #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
    pub min_lap_m: f64,
    /// Below this measured energy a piece, trip or lap gets no percent error, only the
    /// error in J [J] (0 to 1e9).
    #[arg(long, default_value_t = Scoring::default().min_scored_energy_j, allow_negative_numbers = true)]
    pub min_scored_energy_j: f64,
}

impl LapArgs {
    /// Whether to report laps: always for a SEM car, else when a lap length is given.
    pub fn wanted(&self, sem_car: bool) -> bool {
        sem_car || self.lap_m.is_some() || self.track.is_some()
    }

    pub fn scoring(&self) -> Result<Scoring> {
        super::simulate::check_range("--min-scored-energy-j", self.min_scored_energy_j, 0.0, 1e9)?;
        Ok(Scoring {
            min_scored_energy_j: self.min_scored_energy_j,
            ..Scoring::default()
        })
    }

    pub fn settings(&self) -> Result<LapSettings> {
        super::simulate::check_range("--lap-gate-m", self.lap_gate_m, 1.0, 500.0)?;
        super::simulate::check_range("--min-lap-m", self.min_lap_m, 0.0, 1e5)?;
        let length = match (&self.lap_m, &self.track) {
            (Some(m), _) => Some(*m),
            (None, Some(t)) => Some(super::load_track(t)?.meta.lap_length_m),
            (None, None) => None,
        };
        let mut s = match length {
            Some(m) => {
                super::simulate::check_range("--lap-m", m, 1.0, 1e6)?;
                LapSettings::by_length(m)?
            }
            None => LapSettings {
                method: LapMethod::Positions {
                    gate_radius_m: self.lap_gate_m,
                    start: None,
                },
                ..LapSettings::default()
            },
        };
        s.min_lap_m = self.min_lap_m;
        Ok(s)
    }
}

/// The lap split of one log, for the JSON output.
#[derive(Debug, Clone, Serialize)]
pub struct FileLaps {
    pub file: String,
    #[serde(flatten)]
    pub split: LapSplit,
}

/// Splits `tel` into laps.
pub fn split(tel: &Telemetry, a: &LapArgs) -> Result<FileLaps> {
    Ok(FileLaps {
        file: tel.name.clone(),
        split: split_laps(tel, &a.settings()?)?,
    })
}

/// A scored percent error as `+1.2`, or `-` when it is not scored.
fn pct(score: &EnergyScore) -> String {
    score
        .energy_error_pct
        .map_or("-".to_string(), |e| format!("{e:+.1}"))
}

fn opt(v: Option<f64>, w: usize, p: usize) -> String {
    v.map_or(format!("{:>w$}", "-"), |x| format!("{x:>w$.p$}"))
}

/// How each log was split, and its notes.
fn print_splits(files: &[FileLaps], out: &mut dyn Write) -> Result<()> {
    for f in files {
        writeln!(
            out,
            "laps of {} (by {}): {} complete",
            f.file, f.split.method, f.split.complete
        )?;
        for n in &f.split.notes {
            writeln!(out, "  note: {n}")?;
        }
    }
    Ok(())
}

/// The lap split notes and the per-lap table.
pub fn print_laps(
    files: &[FileLaps],
    rows: &[LapComparison],
    sum: &LapSummary,
    out: &mut dyn Write,
) -> Result<()> {
    writeln!(out)?;
    print_splits(files, out)?;
    if rows.is_empty() {
        return Ok(());
    }
    writeln!(out, "lap  piece                      start s  duration s  distance m (log / model)  speed RMSE m/s  measured J     model J    error J   error %")?;
    for r in rows {
        writeln!(
            out,
            "{:<4} {:<26} {:>7.1} {:>11.1} {:>12.0} / {:<9} {:>14} {:>11.0} {:>11.0} {:>+10.0} {:>9}",
            r.lap.map_or("-".to_string(), |n| n.to_string()),
            r.piece,
            r.start_s,
            r.duration_s,
            r.distance_log_m,
            r.distance_model_m
                .map_or("-".to_string(), |d| format!("{d:.0}")),
            opt(r.speed_rmse_mps, 14, 2),
            r.energy_measured_j,
            r.energy_model_j,
            r.score.energy_error_j,
            pct(&r.score),
        )?;
        if let Some(p) = &r.partial {
            writeln!(out, "       partial: {p}")?;
        }
        for w in &r.score.warnings {
            writeln!(out, "       warning: {w}")?;
        }
    }
    match sum.mean_abs_lap_error_pct {
        Some(m) => writeln!(
            out,
            "per lap: {} scored lap(s), mean |lap energy error| {m:.2} %{}; {} stretch(es) reported, not scored",
            sum.scored_laps,
            sum.speed_rmse_mps
                .map_or(String::new(), |v| format!(", speed RMSE {v:.2} m/s")),
            sum.unscored
        )?,
        None => writeln!(
            out,
            "per lap: no complete lap is scored; {} stretch(es) reported, not scored",
            sum.unscored
        )?,
    }
    Ok(())
}

/// A forward piece's figures from its distance on, as the forward tables print them:
/// distance (log / model), speed RMSE, current RMSE, measured and model energy, error J and %.
pub(super) fn forward_cells(r: &ecotwin::measure::forward::ForwardComparison) -> String {
    format!(
        "{:>12.0} / {:<9.0} {:>12.2} {:>14} {:>12.0} {:>11.0} {:>+10.0} {:>9}",
        r.distance_measured_m,
        r.distance_model_m,
        r.speed_rmse_mps,
        r.current_rmse_a
            .map_or("-".to_string(), |c| format!("{c:.2}")),
        r.energy_measured_j,
        r.energy_model_j,
        r.score.energy_error_j,
        pct(&r.score)
    )
}

/// One forward run's laps, for the JSON output.
#[derive(Serialize)]
struct ForwardLaps<'a> {
    splits: &'a [FileLaps],
    rows: Vec<&'a LapComparison>,
    summary: LapSummary,
}

/// A log with its lap split.
pub type ForwardLog = (Telemetry, FileLaps);

/// Every `--telemetry` log of a forward run (`compare` or `calibrate --mode forward`) with
/// its lap split, and the data issues of all of them (the import's, and the braking stops
/// the log does not record).
pub(super) fn read_forward_logs(a: &MeasureArgs) -> Result<(Vec<ForwardLog>, Vec<String>)> {
    let mapping = super::measure::load_mapping(a)?;
    let (mut logs, mut issues) = (Vec::new(), Vec::new());
    for path in &a.telemetry {
        let (tel, report) = Telemetry::from_csv(path, mapping.as_ref())?;
        for i in &report.issues {
            issues.push(format!("{}:{}: {}", path.display(), i.line, i.message));
        }
        for b in ecotwin::measure::forward::braking_stretches(&tel) {
            issues.push(b.note(&path.display().to_string()));
        }
        let s = split(&tel, &a.laps)?;
        logs.push((tel, s));
    }
    Ok((logs, issues))
}

/// Forward comparison for a throttle-driven car: the logged throttle drives the twin.
pub fn run_forward_compare(
    a: &MeasureArgs,
    car: &ecotwin::vehicle::SemCar,
    out: &mut dyn Write,
) -> Result<()> {
    let scoring = a.laps.scoring()?;
    let (read, mut issues) = read_forward_logs(a)?;
    let mut rows = Vec::new();
    for (tel, s) in &read {
        rows.extend(ecotwin::measure::forward::forward_compare_with(
            car,
            tel,
            Some(&s.split),
            &scoring,
        )?);
    }
    let (logs, splits): (Vec<Telemetry>, Vec<FileLaps>) = read.into_iter().unzip();
    // effects the car file lists besides its own parameters (e.g. an idle draw fitted by
    // calibrate) are applied by diagnose and calibrate, not by the forward simulation: say so
    if !car.params.effects.is_empty() {
        let names: Vec<&str> = car.params.effects.iter().map(|e| e.name.as_str()).collect();
        issues.insert(
            0,
            format!(
                "{}: the forward simulation does not model the file's effects ({}); this comparison leaves them out (diagnose and calibrate apply them, in backward mode)",
                a.vehicle,
                names.join(", ")
            ),
        );
    }
    let scored: Vec<_> = rows
        .iter()
        .filter(|r| r.score.energy_error_pct.is_some())
        .collect();
    let (m, s): (f64, f64) = scored.iter().fold((0.0, 0.0), |(m, s), r| {
        (m + r.energy_measured_j, s + r.energy_model_j)
    });
    let overall = (!scored.is_empty()).then(|| ecotwin::measure::compare::Overall {
        energy_error_pct: 100.0 * (s - m) / m.abs().max(1.0),
        mean_abs_trip_error_pct: scored
            .iter()
            .filter_map(|r| r.score.energy_error_pct)
            .map(f64::abs)
            .sum::<f64>()
            / scored.len() as f64,
        scored_trips: scored.len(),
    });
    let lap_rows: Vec<LapComparison> = rows.iter().flat_map(|r| r.laps.clone()).collect();
    let laps = ForwardLaps {
        splits: &splits,
        rows: lap_rows.iter().collect(),
        summary: summarise(&lap_rows),
    };
    let o = serde_json::json!({
        "mode": "forward", "trips": rows, "overall": overall, "laps": laps,
        "data_issues": issues, "scoring": scoring,
    });
    let json = super::json("forward comparison", &o)?;
    let mut files = ecotwin::io::staged::Staged::new();
    let figures = match &a.plot {
        Some(dir) => {
            let logs: Vec<&Telemetry> = logs.iter().collect();
            super::measure_plots::forward_piece_plots(&logs, &[("model", car)], dir, &mut files)?
        }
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
        "forward mode: the logged throttle drives {}",
        car.params.name
    )?;
    writeln!(out, "piece                 duration s  distance m (log / model)  speed RMSE m/s  current RMSE A   measured J     model J    error J   error %")?;
    for r in &rows {
        writeln!(
            out,
            "{:<20} {:>10.1} {}",
            r.file,
            r.duration_s,
            forward_cells(r)
        )?;
        for w in &r.score.warnings {
            writeln!(out, "  warning: {}: {w}", r.file)?;
        }
    }
    if rows.iter().any(|r| r.voltage_from_model) {
        writeln!(
            out,
            "(no voltage logged: the measured energy is ∫ V_model·I_measured dt)"
        )?;
    }
    match overall {
        Some(o) => writeln!(
            out,
            "overall: energy error {:+.2} %, mean |error| {:.2} % over {} scored piece(s) of {}",
            o.energy_error_pct,
            o.mean_abs_trip_error_pct,
            o.scored_trips,
            rows.len()
        )?,
        None => writeln!(
            out,
            "overall: no piece is scored (see the warnings): {} piece(s) reported",
            rows.len()
        )?,
    }
    print_laps(&splits, &lap_rows, &laps.summary, out)?;
    super::measure::print_issues(&issues, out)?;
    for f in &figures {
        writeln!(out, "figure: {}", f.display())?;
    }
    Ok(())
}

/// The laps before and after a calibration, for `calibrate`.
#[derive(Serialize)]
pub struct BeforeAfterLaps<'a> {
    splits: &'a [FileLaps],
    before: &'a [LapComparison],
    after: &'a [LapComparison],
    summary_before: LapSummary,
    summary_after: LapSummary,
}

impl<'a> BeforeAfterLaps<'a> {
    pub fn new(
        splits: &'a [FileLaps],
        before: &'a [LapComparison],
        after: &'a [LapComparison],
    ) -> Self {
        BeforeAfterLaps {
            splits,
            before,
            after,
            summary_before: summarise(before),
            summary_after: summarise(after),
        }
    }

    /// The per-lap table, before and after (the same laps, the model changed).
    pub fn print(&self, out: &mut dyn Write) -> Result<()> {
        print_splits(self.splits, out)?;
        writeln!(out, "lap  piece                      duration s  distance m  measured J   before J  before %    after J   after %")?;
        for (b, af) in self.before.iter().zip(self.after) {
            writeln!(
                out,
                "{:<4} {:<26} {:>10.1} {:>11.0} {:>11.0} {:>10.0} {:>9} {:>10.0} {:>9}",
                b.lap.map_or("-".to_string(), |n| n.to_string()),
                b.piece,
                b.duration_s,
                b.distance_log_m,
                b.energy_measured_j,
                b.energy_model_j,
                pct(&b.score),
                af.energy_model_j,
                pct(&af.score)
            )?;
            if let Some(p) = &b.partial {
                writeln!(out, "       partial: {p}")?;
            }
            for w in &af.score.warnings {
                writeln!(out, "       warning (after): {w}")?;
            }
        }
        let mean = |s: &LapSummary| {
            s.mean_abs_lap_error_pct
                .map_or("no scored lap".to_string(), |m| format!("{m:.2} %"))
        };
        if self.summary_before.scored_laps == 0 && self.summary_after.scored_laps == 0 {
            writeln!(
                out,
                "per lap: no complete lap is scored; {} stretch(es) reported, not scored",
                self.summary_after.unscored
            )?;
        } else {
            writeln!(
                out,
                "per lap: mean |lap energy error| {} → {} over {} scored lap(s); {} stretch(es) not scored",
                mean(&self.summary_before),
                mean(&self.summary_after),
                self.summary_after.scored_laps,
                self.summary_after.unscored
            )?;
        }
        Ok(())
    }
}
