//! `ecotwin explain`: the measurement loop in one command (diagnose, add the top effect,
//! calibrate on the training trips, repeat), printed as a table of steps.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use ecotwin::io::staged::Staged;
use ecotwin::measure::crossval::{explain_leave_one_out, CrossValidation};
use ecotwin::measure::explain::{explain, Explanation};
use serde::Serialize;

use super::calibrate::{print_cross_validation, refuse_cv_with_test, split_trips, vehicle_toml};
use super::measure::{load, num, print_notes, MeasureArgs};

#[derive(Debug, Args)]
pub struct ExplainArgs {
    #[command(flatten)]
    pub common: MeasureArgs,
    /// 1-based indices of the --telemetry trips held out for testing (e.g. --test 3): effects
    /// are chosen and fitted on the others; a step that does not lower their error stops.
    #[arg(long, value_delimiter = ',')]
    pub test: Vec<usize>,
    /// Most steps (effects added), 1 to 10.
    #[arg(long, default_value_t = 4)]
    pub max_steps: usize,
    /// Cross-validate the loop: `loo` runs the whole loop on all trips but one, for every
    /// trip (each loop chooses, fits and stops on its own trips), and prints each held-out
    /// trip's error with the effects its loop added, and their mean.
    #[arg(long, value_parser = ["loo"])]
    pub cv: Option<String>,
    /// Where to write the vehicle after the last step.
    #[arg(long, default_value = "out/explained-vehicle.toml")]
    pub out: PathBuf,
}

/// The `--json` output: the steps (as before, at the top level) and the cross-validation.
#[derive(Serialize)]
struct ExplainOut<'a> {
    #[serde(flatten)]
    explanation: &'a Explanation,
    #[serde(skip_serializing_if = "Option::is_none")]
    cross_validation: Option<&'a CrossValidation>,
}

pub fn run_explain(a: &ExplainArgs, out: &mut dyn Write) -> Result<()> {
    super::simulate::check_range("--max-steps", a.max_steps as f64, 1.0, 10.0)?;
    refuse_cv_with_test(a.cv.is_some(), &a.test)?;
    let l = load(&a.common)?;
    let (train, test) = split_trips(&l.trips, &a.test)?;
    let settings = a.common.diagnose_settings();
    let e = explain(&l.model, &train, &test, &settings, a.max_steps)?;
    let cv = match a.cv {
        Some(_) => Some(explain_leave_one_out(
            &l.model,
            &l.trips,
            &settings,
            a.max_steps,
        )?),
        None => None,
    };
    let added: Vec<String> = e.steps.iter().map(|s| s.effect.clone()).collect();
    let mut files = Staged::new();
    files.write(&a.out, vehicle_toml(&e.model, &added)?.as_bytes())?;
    let json = super::json(
        "explanation",
        &ExplainOut {
            explanation: &e,
            cross_validation: cv.as_ref(),
        },
    )?;
    let figure = match &a.common.plot {
        Some(dir) => Some(steps_figure(&mut files, &e, dir)?),
        None => None,
    };
    files.commit()?;
    let mut outputs: Vec<&std::path::Path> = vec![&a.out];
    outputs.extend(figure.as_deref());
    super::report::record_measure(&a.common, "explain", &e, &outputs)?;
    if a.common.json {
        writeln!(out, "{json}")?;
        return Ok(());
    }
    let test_of = |o: &Option<ecotwin::measure::compare::Overall>| {
        o.map_or("-".to_string(), |o| {
            format!("{:.2}", o.mean_abs_trip_error_pct)
        })
    };
    writeln!(
        out,
        "step  effect added         fitted (± 1 sd)                                train |error| %  test |error| %"
    )?;
    writeln!(
        out,
        "0     (the model as given)                                                {:>14.2}  {:>14}",
        e.start_train.mean_abs_trip_error_pct,
        test_of(&e.start_test)
    )?;
    for (k, s) in e.steps.iter().enumerate() {
        let own = own_fits(s);
        writeln!(
            out,
            "{:<5} {:<20} {:<46} {:>14.2}  {:>14}",
            k + 1,
            s.effect,
            own.join(", "),
            s.train.mean_abs_trip_error_pct,
            test_of(&s.test)
        )?;
        if let Some([before, after]) = s.voltage_step_rms_v {
            writeln!(
                out,
                "        judged on the voltage (it changes no modelled energy): RMS residual step {before:.4} V → {after:.4} V"
            )?;
        }
        for w in &s.warnings {
            writeln!(out, "        warning: {w}")?;
        }
    }
    writeln!(out, "stopped: {}", e.stopped)?;
    if let Some(b) = &e.branch {
        writeln!(out, "near tie: {}", b.reason)?;
    }
    if let Some(cv) = &cv {
        print_cross_validation(cv, "that the loop added on the others", out)?;
    }
    writeln!(out, "vehicle: {}", a.out.display())?;
    if let Some(f) = &figure {
        writeln!(out, "figure: {}", f.display())?;
    }
    print_notes(&l, out)
}

/// Stages the figure of the steps (`explain-steps.svg`/`.png` in `dir`): the training and
/// held-out errors after each step, the bars labelled with the effect added.
fn steps_figure(
    files: &mut Staged,
    e: &ecotwin::measure::explain::Explanation,
    dir: &std::path::Path,
) -> Result<PathBuf> {
    let test = |o: &Option<ecotwin::measure::compare::Overall>| {
        o.map_or(f64::NAN, |o| o.mean_abs_trip_error_pct)
    };
    let mut notes = Vec::new();
    let mut rows = vec![(
        "0: as given".to_string(),
        e.start_train.mean_abs_trip_error_pct,
        test(&e.start_test),
    )];
    for (k, s) in e.steps.iter().enumerate() {
        rows.push((
            format!("{}: + {}", k + 1, s.effect),
            s.train.mean_abs_trip_error_pct,
            test(&s.test),
        ));
        notes.push(format!(
            "step {}: {} fitted (± 1 sd): {}",
            k + 1,
            s.effect,
            own_fits(s).join(", ")
        ));
    }
    if let Some(b) = &e.branch {
        let end = |p: &ecotwin::measure::explain::PathEnd| {
            let cv = p
                .inner_cv_error_pct
                .map_or("-".into(), |v| format!("{v:.2} %"));
            format!("{} ({cv})", p.effects.join(" → "))
        };
        notes.push(format!(
            "near tie at step {}, both followed (inner CV): {} / {}; kept {}",
            b.step,
            end(&b.paths[0]),
            end(&b.paths[1]),
            b.paths[b.kept].effects.join(" → ")
        ));
    }
    let fig = ecotwin::plot::explain_steps(
        &rows,
        &notes,
        &format!(
            "explain: {} step(s); stopped: {}",
            e.steps.len(),
            short(&e.stopped)
        ),
    )?;
    super::measure_plots::save(files, &fig, dir, "explain-steps")
}

/// The first clause of a stop reason, for a figure title.
fn short(reason: &str) -> &str {
    reason.split([':', ';']).next().unwrap_or(reason).trim()
}

/// The fitted values of the effect a step added, `name = value ± sd` (`inf` when not
/// determined).
fn own_fits(s: &ecotwin::measure::explain::Step) -> Vec<String> {
    s.fitted
        .iter()
        .filter(|f| f.effect == s.effect)
        .map(|f| {
            let sd = if f.uncertainty.is_finite() {
                num(f.uncertainty)
            } else {
                "inf".into()
            };
            format!("{} = {} ± {sd}", f.parameter, num(f.value))
        })
        .collect()
}
