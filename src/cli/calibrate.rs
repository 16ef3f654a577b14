//! `ecotwin calibrate`: fit named (or chosen) effects on the training trips, score them on the
//! test trips, cross-validate, and write the calibrated vehicle.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use clap::Args;
use ecotwin::effects::{self, Effect};
use ecotwin::io::staged::Staged;
use ecotwin::measure::calibrate::{calibrate_trips, OwnEffects, TripPayloadPrior};
use ecotwin::measure::compare::compare_with;
use ecotwin::measure::model::Model;
use ecotwin::vehicle::Vehicle;
use serde::Serialize;

use super::measure::{load, num, MeasureArgs};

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
    /// but one, for every trip, and prints the held-out errors and their mean. In forward
    /// mode it leaves one log out: the car is fitted on the other logs and drives the held-out
    /// log's throttle (at least two logs).
    #[arg(long, value_parser = ["loo"])]
    pub cv: Option<String>,
    /// Fit a payload per training trip (a trip-level parameter, kept apart from the global
    /// effects) with a Gaussian prior N(0, SD²) around the vehicle's mass [kg]; trips whose
    /// mass is logged or in --trip-table keep it, test and held-out trips carry none.
    #[arg(long, value_name = "SD_KG")]
    pub trip_payload_sd_kg: Option<f64>,
    /// `backward` (default): fit effects so that the logged speed, driven through the model,
    /// gives the logged energy. `forward` (a SEM car with a logged throttle): fit the car's own
    /// parameters (--params) so that the logged throttle, driven through the forward
    /// simulation, gives the logged speed and battery current.
    #[arg(long, value_parser = ["backward", "forward"], default_value = "backward")]
    pub mode: String,
    /// Forward mode: the car's parameters to fit, comma-separated, from mass_kg,
    /// torque_constant_nm_per_a, gear_ratio, max_current_a, duty_max, crr, cda_m2,
    /// drivetrain_loss_scale, cornering_drag_per_n, standby_current_a (identified from the
    /// zero-throttle rows) (default: mass_kg,torque_constant_nm_per_a,max_current_a,crr).
    #[arg(long, value_delimiter = ',')]
    pub params: Vec<String>,
    /// Forward mode: the loss on the weighted residuals, `squared` (weighted least squares)
    /// or `huber` (c = 1.345 σ: single-row glitches weigh less; see docs/measurement.md).
    #[arg(long, value_parser = ["squared", "huber"], default_value = "squared")]
    pub loss: String,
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

/// The leave-one-trip-out table; `how` says how each trip's effects were found.
pub(super) fn print_cross_validation(
    cv: &ecotwin::measure::crossval::CrossValidation,
    how: &str,
    out: &mut dyn Write,
) -> Result<()> {
    writeln!(
        out,
        "leave-one-trip-out: each trip scored with the effects {how}"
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
/// `--cv loo` holds out every trip in turn, so it cannot go with `--test`.
pub(super) fn refuse_cv_with_test(cv: bool, test: &[usize]) -> Result<()> {
    if cv && !test.is_empty() {
        bail!("--cv loo holds out every trip in turn: it does not take --test");
    }
    Ok(())
}

/// The trips (or logs) split into those fitted on and the `--test` ones (1-based).
pub(super) fn split_trips<T: Clone>(trips: &[T], held_out: &[usize]) -> Result<(Vec<T>, Vec<T>)> {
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
    if a.mode == "forward" {
        return super::calibrate_forward::run(a, out);
    }
    if a.loss != "squared" {
        bail!(
            "--loss {} is for --mode forward (backward mode fits by least squares)",
            a.loss
        );
    }
    if !a.params.is_empty() {
        bail!("--params names the car's parameters of a forward fit: add --mode forward (backward mode fits --effects)");
    }
    refuse_cv_with_test(a.cv.is_some(), &a.test)?;
    let l = load(&a.common)?;
    let (train, test) = split_trips(&l.trips, &a.test)?;
    let settings = a.common.diagnose_settings();
    // the default choice sees the training trips only: a test trip never influences what is fitted
    let choice = a
        .effects
        .is_empty()
        .then(|| ecotwin::measure::choice::choose_default(&l.model, &train, &settings));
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
    let payload = payload_prior(a.trip_payload_sd_kg)?;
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
        // `--effects` named: every fold fits those; otherwise every fold makes its own choice
        Some(_) => Some(ecotwin::measure::crossval::leave_one_trip_out(
            &l.model,
            if a.effects.is_empty() { &[] } else { &effects },
            &l.trips,
            &settings,
            own,
            payload,
        )?),
        None => None,
    };
    let text = vehicle_toml(&cal.calibrated, &names)?;
    let mut files = Staged::new();
    files.write(&a.out, text.as_bytes())?;
    let figure = match &a.common.plot {
        Some(dir) => Some(before_after_figure(a, &l, &cal, &names, dir, &mut files)?),
        None => None,
    };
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
    print_fit(a, &cal, train.len(), &l.scoring, out)?;
    if let Some(cv) = &cv {
        print_cross_validation(cv, "chosen and fitted on the others", out)?;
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

/// `--trip-payload-sd-kg`: the prior of the payload fitted per training trip.
fn payload_prior(sd_kg: Option<f64>) -> Result<Option<TripPayloadPrior>> {
    match sd_kg {
        Some(sd) if !(sd.is_finite() && sd > 0.0) => {
            bail!("--trip-payload-sd-kg {sd}: expected a positive standard deviation in kg")
        }
        Some(sd) => Ok(Some(TripPayloadPrior {
            mean_kg: 0.0,
            sd_kg: sd,
        })),
        None => Ok(None),
    }
}

/// `--plot DIR`: each scored trip's energy error before and after (a percent error below the
/// energy floor means nothing, so those trips are left out); staged with the run's other files.
fn before_after_figure(
    a: &CalibrateArgs,
    l: &super::measure::Loaded,
    cal: &ecotwin::measure::calibrate::Calibration,
    names: &[String],
    dir: &Path,
    files: &mut Staged,
) -> Result<PathBuf> {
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
    super::measure_plots::save(files, &fig, dir, "before-after")
}

/// The fitted parameters, the trip payloads, the warnings and the errors before and after.
fn print_fit(
    a: &CalibrateArgs,
    cal: &ecotwin::measure::calibrate::Calibration,
    n_train: usize,
    scoring: &ecotwin::measure::lap_compare::Scoring,
    out: &mut dyn Write,
) -> Result<()> {
    writeln!(out, "fitted on {} trip(s):", n_train)?;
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
        if let Some(n) = &f.note {
            writeln!(out, "      {n}")?;
        }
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
    if cal.before.scored_trips < n_train {
        writeln!(
            out,
            "  note: {} of {} training trip(s) scored; the others measured less than {:.0} J (near a standstill): no percent error for them",
            cal.before.scored_trips,
            n_train,
            scoring.min_scored_energy_j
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
    Ok(())
}
