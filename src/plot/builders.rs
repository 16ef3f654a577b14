//! The figures the CLI draws. Each builder checks its input (matching lengths, something to
//! draw) and returns a validated [`Figure`]; large values are shown with a prefixed unit
//! (J → kJ → MJ, W → kW, m → km) so that tick labels stay short.

use super::{Axis, BarGroup, Dash, Figure, Line, Panel, GREY, PALETTE};
use crate::error::{Error, Result};

/// Colour of measured data, in every builder.
const MEASURED: super::Rgb = PALETTE[0];
/// Colour of the model, in every builder.
const MODEL: super::Rgb = PALETTE[1];

fn length_error(title: &str, name: &str, len: usize, reference: &str, n: usize) -> Error {
    Error::InvalidTable {
        context: format!("plot `{title}`"),
        message: format!("`{name}` has {len} values but `{reference}` has {n}"),
    }
}

/// Largest finite |value| of all `series`.
fn max_abs(series: &[&[f64]]) -> f64 {
    series
        .iter()
        .flat_map(|s| s.iter())
        .filter(|v| v.is_finite())
        .fold(0.0, |m, v| m.max(v.abs()))
}

/// Factor and unit that keep the largest value under 10⁴: `J` → `kJ` → `MJ` (`MJ` only
/// when `mega`).
fn prefixed(series: &[&[f64]], unit: &str, mega: bool) -> (f64, String) {
    let m = max_abs(series);
    if mega && m >= 1e7 {
        (1e-6, format!("M{unit}"))
    } else if m >= 1e4 {
        (1e-3, format!("k{unit}"))
    } else {
        (1.0, unit.to_string())
    }
}

fn scaled(values: &[f64], factor: f64) -> Vec<f64> {
    values.iter().map(|v| v * factor).collect()
}

/// Measured drive against the model along one trip, three panels:
/// speed against time; measured and model battery power against time; cumulative measured
/// and model energy against distance.
///
/// All slices are sampled at the same instants and must have the same length. Non-finite
/// samples are left out of the lines.
#[allow(clippy::too_many_arguments)] // the signals of one trip, each with its unit
pub fn measured_vs_model(
    time_s: &[f64],
    distance_m: &[f64],
    speed_measured_mps: &[f64],
    power_measured_w: &[f64],
    power_model_w: &[f64],
    cumulative_measured_j: &[f64],
    cumulative_model_j: &[f64],
    title: &str,
) -> Result<Figure> {
    let n = time_s.len();
    for (name, s) in [
        ("distance_m", distance_m),
        ("speed_measured_mps", speed_measured_mps),
        ("power_measured_w", power_measured_w),
        ("power_model_w", power_model_w),
        ("cumulative_measured_j", cumulative_measured_j),
        ("cumulative_model_j", cumulative_model_j),
    ] {
        if s.len() != n {
            return Err(length_error(title, name, s.len(), "time_s", n));
        }
    }
    let (pf, pu) = prefixed(&[power_measured_w, power_model_w], "W", true);
    let (ef, eu) = prefixed(&[cumulative_measured_j, cumulative_model_j], "J", true);
    let (df, du) = prefixed(&[distance_m], "m", false);
    let distance = scaled(distance_m, df);
    let figure = Figure::new(title)
        .with_panel(
            Panel::lines(
                Axis::new("time", "s"),
                Axis::new("speed", "m/s").with_zero(),
                vec![Line::new("measured", time_s, speed_measured_mps).with_colour(MEASURED)],
            )
            .with_title("Speed"),
        )
        .with_panel(
            Panel::lines(
                Axis::new("time", "s"),
                Axis::new("battery power", &pu).with_zero(),
                vec![
                    Line::new("measured", time_s, &scaled(power_measured_w, pf))
                        .with_colour(MEASURED)
                        .with_width_px(1.4),
                    Line::new("model", time_s, &scaled(power_model_w, pf))
                        .with_colour(MODEL)
                        .with_width_px(1.4),
                ],
            )
            .with_title("Battery power"),
        )
        .with_panel(
            Panel::lines(
                Axis::new("distance", &du),
                Axis::new("cumulative energy", &eu).with_zero(),
                vec![
                    Line::new("measured", &distance, &scaled(cumulative_measured_j, ef))
                        .with_colour(MEASURED)
                        .with_width_px(2.2),
                    Line::new("model", &distance, &scaled(cumulative_model_j, ef))
                        .with_colour(MODEL)
                        .with_width_px(2.2)
                        .with_dash(Dash::Dashed),
                ],
            )
            .with_title("Cumulative battery energy over distance"),
        )
        .with_panel(
            Panel::lines(
                Axis::new("time", "s"),
                Axis::new("cumulative energy", &eu).with_zero(),
                vec![
                    Line::new("measured", time_s, &scaled(cumulative_measured_j, ef))
                        .with_colour(MEASURED)
                        .with_width_px(2.2),
                    Line::new("model", time_s, &scaled(cumulative_model_j, ef))
                        .with_colour(MODEL)
                        .with_width_px(2.2)
                        .with_dash(Dash::Dashed),
                ],
            )
            .with_title("Cumulative battery energy over time"),
        )
        .with_size(960, 1180);
    figure.validate()?;
    Ok(figure)
}

/// Energy residual (model − measured) \[J\] per driving regime, as bars up (the model uses
/// more energy than measured) or down (less).
pub fn residual_by_regime(regimes: &[(String, f64)], title: &str) -> Result<Figure> {
    let values: Vec<f64> = regimes.iter().map(|r| r.1).collect();
    let (f, unit) = prefixed(&[&values], "J", true);
    let figure = Figure::new(title)
        .with_panel(
            Panel::signed_bars(
                Axis::new("driving regime", ""),
                Axis::new("model − measured energy", &unit),
                regimes.iter().map(|r| r.0.clone()).collect(),
                scaled(&values, f),
                "model above measured",
                "model below measured",
            )
            .with_title("Energy residual by regime"),
        )
        .with_size(960, 440);
    figure.validate()?;
    Ok(figure)
}

/// Mean of the finite |values|, or NaN if there is none.
fn mean_abs(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values
        .filter(|v| v.is_finite())
        .fold((0.0, 0usize), |(s, n), v| (s + v.abs(), n + 1));
    if n == 0 {
        f64::NAN
    } else {
        sum / n as f64
    }
}

/// Trip energy error \[%\] before and after calibration, as grouped bars per trip; the
/// legend gives the mean |error| of each.
pub fn before_after(trips: &[(String, f64, f64)], title: &str) -> Result<Figure> {
    let before: Vec<f64> = trips.iter().map(|t| t.1).collect();
    let after: Vec<f64> = trips.iter().map(|t| t.2).collect();
    let legend = |name: &str, v: &[f64]| {
        let m = mean_abs(v.iter().copied());
        if m.is_finite() {
            format!("{name} (mean |error| {m:.1} %)")
        } else {
            name.to_string()
        }
    };
    let figure = Figure::new(title)
        .with_panel(
            Panel::bars(
                Axis::new("trip", ""),
                Axis::new("energy error", "%"),
                trips.iter().map(|t| t.0.clone()).collect(),
                vec![
                    BarGroup::new(legend("before calibration", &before), &before).with_colour(GREY),
                    BarGroup::new(legend("after calibration", &after), &after)
                        .with_colour(MEASURED),
                ],
            )
            .with_title("Trip energy, model against measured"),
        )
        .with_size(960, 440);
    figure.validate()?;
    Ok(figure)
}

/// The steps of `explain` as grouped bars: for each step (the model as given, then each
/// effect added) the mean |trip energy error| \[%\] on the training trips and, when some are
/// held out, on the test trips. `steps` is (label, train %, test % or NaN when none);
/// `notes` are printed under the bars (the fitted size of each step's effect).
pub fn explain_steps(
    steps: &[(String, f64, f64)],
    notes: &[String],
    title: &str,
) -> Result<Figure> {
    if steps.is_empty() {
        return Err(Error::InvalidTable {
            context: format!("plot `{title}`"),
            message: "no step to draw".into(),
        });
    }
    let train: Vec<f64> = steps.iter().map(|s| s.1).collect();
    let test: Vec<f64> = steps.iter().map(|s| s.2).collect();
    let mut groups =
        vec![BarGroup::new("training trips (fitted on)", &train).with_colour(MEASURED)];
    if test.iter().any(|v| v.is_finite()) {
        groups.push(BarGroup::new("held-out trips (never fitted on)", &test).with_colour(MODEL));
    }
    let figure = Figure::new(title)
        .with_panel(
            Panel::bars(
                Axis::new("step: effect added", ""),
                Axis::new("mean |trip energy error|", "%"),
                steps.iter().map(|s| s.0.clone()).collect(),
                groups,
            )
            .with_title("The error after each step"),
        )
        .with_size(960, 440 + super::NOTE_LINE_PX * notes.len().min(100) as u32);
    let figure = notes.iter().fold(figure, |f, n| f.with_note(n.clone()));
    figure.validate()?;
    Ok(figure)
}

/// One lap for [`lap_comparison`]: (label, distance \[m\], speed \[m/s\], throttle \[0–1\]).
pub type LapRun = (String, Vec<f64>, Vec<f64>, Vec<f64>);

/// Speed and throttle against distance for several laps (for example the reference and the
/// optimised strategy). Each run is (label, distance \[m\], speed \[m/s\], throttle \[0–1\]), the
/// three vectors of a run of the same length.
///
/// Speeds share one panel. Throttles, which are mostly 0 or 1 and would hide each other, get
/// one lane each (a strip chart): the first run on top, each lane from 0 to 1.
pub fn lap_comparison(runs: &[LapRun], title: &str) -> Result<Figure> {
    for (label, d, v, u) in runs {
        for (name, s) in [("speed_mps", v), ("throttle", u)] {
            if s.len() != d.len() {
                return Err(length_error(
                    title,
                    &format!("{label}: {name}"),
                    s.len(),
                    &format!("{label}: distance_m"),
                    d.len(),
                ));
            }
        }
    }
    let all_d: Vec<&[f64]> = runs.iter().map(|r| r.1.as_slice()).collect();
    let (df, du) = prefixed(&all_d, "m", false);
    let colour = |i: usize| PALETTE[i % PALETTE.len()];
    // later runs are drawn over earlier ones: dash every second run so that overlaps show
    let dash = |i: usize| {
        if i % 2 == 1 {
            Dash::Dashed
        } else {
            Dash::Solid
        }
    };
    let speed = runs
        .iter()
        .enumerate()
        .map(|(i, (label, d, v, _))| {
            Line::new(label.as_str(), &scaled(d, df), v)
                .with_colour(colour(i))
                .with_dash(dash(i))
                .with_width_px(2.0)
        })
        .collect();
    // lane i spans [base_i, base_i + 1]; lanes are LANE_PITCH apart
    const LANE_PITCH: f64 = 1.5;
    let n = runs.len();
    let base = |i: usize| (n - 1 - i) as f64 * LANE_PITCH;
    let throttle = runs
        .iter()
        .enumerate()
        .map(|(i, (label, d, _, u))| {
            let lane: Vec<f64> = u.iter().map(|u| base(i) + u).collect();
            Line::new(label.as_str(), &scaled(d, df), &lane)
                .with_colour(colour(i))
                .with_width_px(1.4)
                .with_fill_to(base(i), 0.35)
        })
        .collect();
    let lane_ticks = (0..n)
        .flat_map(|i| [(base(i), "0".to_string()), (base(i) + 1.0, "1".to_string())])
        .collect();
    let top = if n == 0 { 1.0 } else { base(0) + 1.0 };
    let figure = Figure::new(title)
        .with_panel(
            Panel::lines(
                Axis::new("distance", &du),
                Axis::new("speed", "m/s").with_zero(),
                speed,
            )
            .with_title("Speed"),
        )
        .with_panel(
            Panel::lines(
                Axis::new("distance", &du),
                Axis::new("throttle", "0–1")
                    .with_ticks(lane_ticks)
                    .with_range(-0.15, top + 0.15),
                throttle,
            )
            .with_title("Throttle, one lane per run"),
        )
        // the throttle lanes need height as runs are added
        .with_size(960, 600 + 40 * u32::try_from(n.min(40)).unwrap_or(40));
    figure.validate()?;
    Ok(figure)
}

/// A forward run of one log piece: its label, and its speed [m/s] and battery current [A] at
/// the log's times (`None`: no current).
pub type ForwardRun = (String, Vec<f64>, Option<Vec<f64>>);

/// The logged throttle's runs against the log, two panels against time: speed, and battery
/// current. The first run is the log (drawn in the measured colour); the others are cars
/// driven by the logged throttle (the car as given, the fitted car), dashed in turn. Every
/// run must have one value per time.
pub fn forward_fit(time_s: &[f64], runs: &[ForwardRun], title: &str) -> Result<Figure> {
    if runs.is_empty() {
        return Err(Error::InvalidTable {
            context: format!("plot `{title}`"),
            message: "no run to draw".into(),
        });
    }
    for (label, v, i) in runs {
        for (name, s) in [("speed_mps", Some(v)), ("battery_current_a", i.as_ref())] {
            if let Some(s) = s.filter(|s| s.len() != time_s.len()) {
                return Err(length_error(
                    title,
                    &format!("{label}: {name}"),
                    s.len(),
                    "time_s",
                    time_s.len(),
                ));
            }
        }
    }
    let colour = |k: usize| {
        if k == 0 {
            MEASURED
        } else {
            PALETTE[k % PALETTE.len()]
        }
    };
    let style = |line: Line, k: usize| {
        let dash = if k % 2 == 0 {
            Dash::Solid
        } else {
            Dash::Dashed
        };
        line.with_colour(colour(k))
            .with_dash(dash)
            .with_width_px(1.6)
    };
    let speed = runs
        .iter()
        .enumerate()
        .map(|(k, (label, v, _))| style(Line::new(label.as_str(), time_s, v), k))
        .collect();
    let current: Vec<Line> = runs
        .iter()
        .enumerate()
        .filter_map(|(k, (label, _, i))| {
            i.as_ref()
                .map(|i| style(Line::new(label.as_str(), time_s, i), k))
        })
        .collect();
    let mut figure = Figure::new(title).with_panel(
        Panel::lines(
            Axis::new("time", "s"),
            Axis::new("speed", "m/s").with_zero(),
            speed,
        )
        .with_title("Speed"),
    );
    if !current.is_empty() {
        figure = figure.with_panel(
            Panel::lines(
                Axis::new("time", "s"),
                Axis::new("battery current", "A").with_zero(),
                current,
            )
            .with_title("Battery current"),
        );
    }
    figure.validate()?;
    Ok(figure)
}
