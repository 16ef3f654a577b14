//! `ecotwin calibrate --mode forward`: fit the SEM car's own parameters so that the logged
//! throttle, driven through the forward simulation, reproduces the logged speed and current
//! (`ecotwin::measure::forward_fit`); print the fit and the forward comparison before and
//! after, and write the fitted car.

use std::io::Write;

use anyhow::{bail, Result};
use ecotwin::io::staged::Staged;
use ecotwin::measure::forward::{forward_compare_with, ForwardComparison};
use ecotwin::measure::forward_crossval::{forward_leave_one_out, ForwardCrossValidation};
use ecotwin::measure::forward_fit::{
    fit_forward, ForwardFit, ForwardFitProblem, ForwardFitSettings, ForwardParam, Loss, DEFAULT,
};
use ecotwin::measure::telemetry::Telemetry;
use ecotwin::vehicle::{SemCar, Vehicle};
use serde::Serialize;

use super::calibrate::CalibrateArgs;
use super::laps::FileLaps;
use super::measure::num;

#[derive(Serialize)]
struct ForwardCalibrationOut<'a> {
    mode: &'static str,
    fit: &'a ForwardFit,
    before: &'a [ForwardComparison],
    after: &'a [ForwardComparison],
    /// The `--test` logs' pieces, through the car as given and the fitted car.
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    test_before: &'a [ForwardComparison],
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    test_after: &'a [ForwardComparison],
    data_issues: &'a [String],
    vehicle_file: &'a std::path::Path,
    #[serde(skip_serializing_if = "Option::is_none")]
    cross_validation: Option<&'a ForwardCrossValidation>,
}

/// The flags backward mode takes and forward mode does not: one clear error each.
fn refuse_backward_flags(a: &CalibrateArgs) -> Result<()> {
    let refused = [
        (
            !a.effects.is_empty(),
            "--effects",
            "fits effects in backward mode; forward mode fits the car's own parameters (--params)",
        ),
        (
            a.freeze,
            "--freeze",
            "concerns the file's effects, which the forward simulation does not model",
        ),
        (
            a.trip_payload_sd_kg.is_some(),
            "--trip-payload-sd-kg",
            "is backward mode's; forward mode fits one mass (--params mass_kg)",
        ),
        (
            a.common.trip_table.is_some(),
            "--trip-table",
            "is backward mode's; forward mode fits one mass (--params mass_kg)",
        ),
    ];
    for (given, flag, why) in refused {
        if given {
            bail!("{flag} with --mode forward: {flag} {why}");
        }
    }
    Ok(())
}

/// The pieces of each log `on` (with its lap split) driven through `car`.
fn compare_logs(
    car: &SemCar,
    on: &[(&Telemetry, &FileLaps)],
    scoring: &ecotwin::measure::lap_compare::Scoring,
) -> Result<Vec<ForwardComparison>> {
    let mut rows = Vec::new();
    for (tel, s) in on {
        rows.extend(forward_compare_with(car, tel, Some(&s.split), scoring)?);
    }
    Ok(rows)
}

/// The fitted car as the TOML file written (named `<name>-fitted`, its description saying
/// what was fitted), checked to be finite.
fn fitted_file_text(fit: &ForwardFit) -> Result<String> {
    let mut file = fit.car.clone();
    file.name = format!("{}-fitted", file.name);
    let written: Vec<&str> = fit
        .params
        .iter()
        .filter(|p| p.written)
        .map(|p| p.name)
        .collect();
    file.description = format!(
        "{} — calibrated in forward mode ({})",
        file.description,
        if written.is_empty() {
            "nothing determined: the file's values".to_string()
        } else {
            written.join(", ")
        }
    );
    ecotwin::io::finite::check("calibrated vehicle", &file)?;
    Ok(toml::to_string(&file)?)
}

/// `--params`: the named forward parameters, or the default set.
fn params(a: &CalibrateArgs) -> Result<Vec<ForwardParam>> {
    if a.params.is_empty() {
        return Ok(DEFAULT.to_vec());
    }
    a.params
        .iter()
        .map(|n| ForwardParam::by_name(n.trim()).map_err(|e| anyhow::anyhow!("--params {n}: {e}")))
        .collect()
}

/// The SEM car of `--vehicle`, or an error naming the flag.
fn sem_car(a: &CalibrateArgs) -> Result<SemCar> {
    match super::load_vehicle(&a.common.vehicle)? {
        Vehicle::SemCar(car) => Ok(*car),
        other => bail!(
            "--mode forward needs a throttle-driven car (`kind = \"sem_car\"`): --vehicle {} is a {} vehicle; calibrate it in backward mode (without --mode forward)",
            a.common.vehicle,
            other.name()
        ),
    }
}

pub fn run(a: &CalibrateArgs, out: &mut dyn Write) -> Result<()> {
    refuse_backward_flags(a)?;
    let car = sem_car(a)?;
    let params = params(a)?;
    let scoring = a.common.laps.scoring()?;
    let (all, issues) = super::laps::read_forward_logs(&a.common)?;
    super::calibrate::refuse_cv_with_test(a.cv.is_some(), &a.test)?;
    // --test: the held-out logs are driven through the fitted car and never fitted on
    let (train, test) = super::calibrate::split_trips(&all, &a.test)?;
    let (logs, splits): (Vec<Telemetry>, Vec<FileLaps>) = train.into_iter().unzip();
    if a.cv.is_some() && logs.len() < 2 {
        bail!(
            "--cv loo in forward mode leaves one log out, so it needs at least two logs (--telemetry A.csv B.csv); {} given",
            logs.len()
        );
    }
    let loss = if a.loss == "huber" {
        Loss::Huber
    } else {
        Loss::SquaredError
    };
    let problem = ForwardFitProblem::new(&car.params, &params, &logs)?.with_loss(loss);
    let fit = fit_forward(&problem, &ForwardFitSettings::default());
    let fitted = SemCar::new(fit.car.clone(), &a.out.display().to_string())?;
    let compare_all = |c: &SemCar, on: &[(&Telemetry, &FileLaps)]| compare_logs(c, on, &scoring);
    let train_logs: Vec<(&Telemetry, &FileLaps)> = logs.iter().zip(&splits).collect();
    let test_logs: Vec<(&Telemetry, &FileLaps)> = test.iter().map(|(t, s)| (t, s)).collect();
    let (before, after) = (
        compare_all(&car, &train_logs)?,
        compare_all(&fitted, &train_logs)?,
    );
    let (test_before, test_after) = (
        compare_all(&car, &test_logs)?,
        compare_all(&fitted, &test_logs)?,
    );
    // --cv loo: every log held out in turn (its throttle through the car fitted on the others)
    let cv = match a.cv.as_deref() {
        Some(_) => Some(forward_leave_one_out(
            &car.params,
            &params,
            &logs,
            loss,
            &scoring,
        )?),
        None => None,
    };
    let text = fitted_file_text(&fit)?;
    let o = ForwardCalibrationOut {
        mode: "forward",
        fit: &fit,
        before: &before,
        after: &after,
        test_before: &test_before,
        test_after: &test_after,
        data_issues: &issues,
        vehicle_file: &a.out,
        cross_validation: cv.as_ref(),
    };
    let json = super::json("forward calibration", &o)?;
    let mut files = Staged::new();
    files.write(&a.out, text.as_bytes())?;
    let figures = match &a.common.plot {
        Some(dir) => super::measure_plots::forward_piece_plots(
            &all.iter().map(|(t, _)| t).collect::<Vec<_>>(),
            &[("car as given", &car), ("fitted car", &fitted)],
            dir,
            &mut files,
        )?,
        None => Vec::new(),
    };
    files.commit()?;
    super::report::record_measure(&a.common, "calibrate", &o, &[&a.out])?;
    if a.common.json {
        writeln!(out, "{json}")?;
        return Ok(());
    }
    print_fit(&fit, &car.params.name, out)?;
    print_pieces(&before, &after, ("file", "fitted"), out)?;
    if !test_before.is_empty() {
        writeln!(
            out,
            "held-out logs (--test): driven through the car fitted without them"
        )?;
        print_pieces(&test_before, &test_after, ("file", "held-out"), out)?;
    }
    if let Some(cv) = &cv {
        print_cross_validation(cv, out)?;
    }
    super::measure::print_issues(&issues, out)?;
    for f in &figures {
        writeln!(out, "figure: {}", f.display())?;
    }
    writeln!(out, "calibrated vehicle: {}", a.out.display())?;
    Ok(())
}

/// The fitted parameters, their correlation and the warnings.
fn print_fit(fit: &ForwardFit, car: &str, out: &mut dyn Write) -> Result<()> {
    writeln!(
        out,
        "forward fit of {car}: the logged throttle drives the car; {} row(s) in {} piece(s), residuals weighted by σ_v = {} m/s{}; {}",
        fit.rows,
        fit.pieces,
        num(fit.sigma_speed_mps),
        fit.sigma_current_a
            .map_or(" (no current logged: speed only)".to_string(), |s| format!(", σ_I = {} A", num(s))),
        match fit.loss {
            Loss::SquaredError => "weighted least squares".to_string(),
            Loss::Huber => format!("Huber loss, c = {}", ecotwin::measure::forward_fit::HUBER_C),
        }
    )?;
    writeln!(
        out,
        "  {:<26} {:>11} {:>11} {:<24} range",
        "parameter", "file", "fitted", "± 1 sd"
    )?;
    for p in &fit.params {
        let sd = if p.sd.is_finite() {
            format!("± {}", num(p.sd))
        } else {
            "-".to_string()
        };
        writeln!(
            out,
            "  {:<26} {:>11} {:>11} {:<24} [{}, {}]",
            p.name,
            num(p.initial),
            if p.written {
                num(p.value)
            } else {
                "(file)".into()
            },
            sd,
            num(p.lower),
            num(p.upper)
        )?;
        if let Some(r) = &p.reason {
            writeln!(out, "      not written: {r}")?;
        }
    }
    if fit.correlation_names.len() > 1 {
        writeln!(out, "  correlation of the written parameters:")?;
        for (i, row) in fit.correlation.iter().enumerate() {
            let cells: Vec<String> = row.iter().map(|c| format!("{c:>+7.3}")).collect();
            writeln!(
                out,
                "    {:<26} {}",
                fit.correlation_names[i],
                cells.join(" ")
            )?;
        }
    }
    writeln!(
        out,
        "  sd × {:.2} for autocorrelated residuals; cost Σψ(z)² {:.4e} → {:.4e}",
        fit.sd_inflation, fit.cost_before, fit.cost_after
    )?;
    for w in &fit.warnings {
        writeln!(out, "  warning: {w}")?;
    }
    Ok(())
}

/// The forward comparison of every piece, the file's car against the fitted one.
fn print_pieces(
    before: &[ForwardComparison],
    after: &[ForwardComparison],
    (tag_before, tag_after): (&str, &str),
    out: &mut dyn Write,
) -> Result<()> {
    writeln!(out, "piece                car        distance m (log / model)  speed RMSE m/s  current RMSE A   measured J     model J    error J   error %")?;
    for (b, af) in before.iter().zip(after) {
        for (tag, r) in [(tag_before, b), (tag_after, af)] {
            writeln!(
                out,
                "{:<20} {:<8} {}",
                r.file,
                tag,
                super::laps::forward_cells(r)
            )?;
            for w in &r.score.warnings {
                writeln!(out, "  warning ({tag}): {w}")?;
            }
        }
    }
    if before.iter().any(|r| r.voltage_from_model) {
        writeln!(
            out,
            "(no voltage logged: the measured energy is ∫ V_model·I_measured dt)"
        )?;
    }
    Ok(())
}

/// The leave-one-log-out table: each log's pieces through the car as given and through the
/// car fitted on the other logs, what those fits wrote, and the means.
fn print_cross_validation(cv: &ForwardCrossValidation, out: &mut dyn Write) -> Result<()> {
    writeln!(
        out,
        "leave-one-log-out: each log driven by its throttle through the car fitted on the other logs"
    )?;
    let before: Vec<ForwardComparison> = cv.logs.iter().flat_map(|l| l.before.clone()).collect();
    let after: Vec<ForwardComparison> = cv.logs.iter().flat_map(|l| l.after.clone()).collect();
    print_pieces(&before, &after, ("file", "held-out"), out)?;
    for l in &cv.logs {
        let written: Vec<String> = l
            .written
            .iter()
            .map(|(n, v)| format!("{n} = {}", num(*v)))
            .collect();
        writeln!(
            out,
            "  {}: the fit on the other logs wrote {}",
            l.log,
            if written.is_empty() {
                "nothing (the file's values)".to_string()
            } else {
                written.join(", ")
            }
        )?;
    }
    let pct = |e: Option<f64>| e.map_or("no piece scored".to_string(), |e| format!("{e:.2} %"));
    writeln!(
        out,
        "  mean speed RMSE {:.2} → {:.2} m/s; mean |energy error| {} → {} (car as given → fitted on the others)",
        cv.mean_speed_rmse_before_mps,
        cv.mean_speed_rmse_after_mps,
        pct(cv.mean_abs_energy_error_before_pct),
        pct(cv.mean_abs_energy_error_after_pct)
    )?;
    Ok(())
}
