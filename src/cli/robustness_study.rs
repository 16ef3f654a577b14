//! `ecotwin robustness --study`: the published simulator study's five tests (A, B.1, B.2,
//! C.1, C.2) on one track with one seed, as a table and as the distributions of energy and
//! lap-time margin per condition (docs/robustness.md).

use std::io::Write;
use std::path::Path;

use anyhow::Result;
use ecotwin::driver::human::HumanParams;
use ecotwin::driver::own::OwnParams;
use ecotwin::plot::{Axis, Figure, Line, Panel};
use ecotwin::robust::{monte_carlo, Controller, DriverKind, McSettings, RunResult, Scenario};
use ecotwin::sim::SimOptions;
use ecotwin::track::Track;
use ecotwin::vehicle::SemCar;

/// The study's tests: (name, driver, with traffic, the study's energy over the optimum [%]).
const TESTS: [(&str, DriverKind, bool, f64); 5] = [
    ("A", DriverKind::Imposed, false, 0.3),
    ("B.1", DriverKind::Cue, false, 2.5),
    ("B.2", DriverKind::Cue, true, 5.3),
    ("C.1", DriverKind::Own, false, 14.4),
    ("C.2", DriverKind::Own, true, 30.0),
];

/// Empirical CDF of `xs`: (sorted values, fractions).
fn cdf(xs: &mut [f64]) -> (Vec<f64>, Vec<f64>) {
    xs.sort_by(f64::total_cmp);
    let n = xs.len() as f64;
    let f = (1..=xs.len()).map(|i| i as f64 / n).collect();
    (xs.to_vec(), f)
}

/// Runs the five tests and prints the table; draws the distributions to `plot` if given.
#[allow(clippy::too_many_arguments)]
pub fn run(
    car: &SemCar,
    track: &Track,
    controller: &Controller,
    traffic: &Scenario,
    runs: usize,
    seed: u64,
    plot: Option<&Path>,
    out: &mut dyn Write,
) -> Result<()> {
    let none = Scenario::preset("none")?;
    writeln!(
        out,
        "study tests on {}: {runs} runs, seed {seed}, traffic `{}` in B.2 and C.2",
        track.meta.name, traffic.name
    )?;
    writeln!(
        out,
        "  test  energy vs nominal  study    p95      P(late)  margin mean"
    )?;
    let mut curves: Vec<(String, Vec<RunResult>, f64)> = Vec::new();
    for (name, driver, busy, study) in TESTS {
        let s = McSettings {
            runs,
            seed,
            driver,
            human: HumanParams::default(),
            own: OwnParams::default(),
            opts: SimOptions::default(),
        };
        let sc = if busy { traffic } else { &none };
        let (results, rep) = monte_carlo(car, track, controller, sc, &s)?;
        let rel = |e: f64| 100.0 * (e / rep.nominal_energy_j - 1.0);
        writeln!(
            out,
            "  {name:<4}  {:>+15.2} %  {study:>+5.1} %  {:>+7.2} %  {:>7.3}  {:>+9.2} s",
            rel(rep.energy_j.mean),
            rel(rep.energy_j.p95),
            rep.p_late,
            rep.lap_margin_s.mean
        )?;
        curves.push((name.to_string(), results, rep.nominal_energy_j));
    }
    if let Some(path) = plot {
        let energy = curves
            .iter()
            .map(|(n, r, e0)| {
                let mut x: Vec<f64> = r.iter().map(|r| 100.0 * (r.energy_j / e0 - 1.0)).collect();
                let (x, f) = cdf(&mut x);
                Line::new(n.as_str(), &x, &f)
            })
            .collect();
        let margin = curves
            .iter()
            .map(|(n, r, _)| {
                let mut x: Vec<f64> = r.iter().map(|r| r.margin_s).collect();
                let (x, f) = cdf(&mut x);
                Line::new(n.as_str(), &x, &f)
            })
            .collect();
        let fig = Figure::new(format!(
            "{}: energy and lap-time margin per test ({runs} runs each)",
            track.meta.name
        ))
        .with_panel(
            Panel::lines(
                Axis::new("energy over the nominal", "%"),
                Axis::new("fraction of runs", "").with_range(0.0, 1.0),
                energy,
            )
            .with_title("Energy, cumulative distribution"),
        )
        .with_panel(
            Panel::lines(
                Axis::new("lap-time margin (late below 0)", "s"),
                Axis::new("fraction of runs", "").with_range(0.0, 1.0),
                margin,
            )
            .with_title("Lap-time margin, cumulative distribution"),
        )
        .with_size(960, 640);
        fig.validate()?;
        fig.to_png(path)?;
    }
    Ok(())
}
