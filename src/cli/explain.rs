//! `ecotwin explain`: the measurement loop in one command (diagnose, add the top effect,
//! calibrate on the training trips, repeat), printed as a table of steps.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use ecotwin::io::staged::Staged;
use ecotwin::measure::diagnose::DiagnoseSettings;
use ecotwin::measure::explain::explain;

use super::measure::{load, num, print_notes, split_trips, vehicle_toml, MeasureArgs};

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
    /// Where to write the vehicle after the last step.
    #[arg(long, default_value = "out/explained-vehicle.toml")]
    pub out: PathBuf,
}

pub fn run_explain(a: &ExplainArgs, out: &mut dyn Write) -> Result<()> {
    super::simulate::check_range("--max-steps", a.max_steps as f64, 1.0, 10.0)?;
    let l = load(&a.common)?;
    let (train, test) = split_trips(&l.trips, &a.test)?;
    let settings = DiagnoseSettings {
        window_s: a.common.window_s,
        ..DiagnoseSettings::default()
    };
    let e = explain(&l.model, &train, &test, &settings, a.max_steps)?;
    let added: Vec<String> = e.steps.iter().map(|s| s.effect.clone()).collect();
    let mut files = Staged::new();
    files.write(&a.out, vehicle_toml(&e.model, &added)?.as_bytes())?;
    let json = super::json("explanation", &e)?;
    files.commit()?;
    super::report::record_measure(&a.common, "explain", &e, &[&a.out])?;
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
        let own: Vec<String> = s
            .fitted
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
            .collect();
        writeln!(
            out,
            "{:<5} {:<20} {:<46} {:>14.2}  {:>14}",
            k + 1,
            s.effect,
            own.join(", "),
            s.train.mean_abs_trip_error_pct,
            test_of(&s.test)
        )?;
        for w in &s.warnings {
            writeln!(out, "        warning: {w}")?;
        }
    }
    writeln!(out, "stopped: {}", e.stopped)?;
    writeln!(out, "vehicle: {}", a.out.display())?;
    print_notes(&l, out)
}
