//! The figures of `compare`, `diagnose` and `calibrate`.

use std::path::{Path, PathBuf};

use anyhow::Result;
use ecotwin::io::staged::Staged;

use super::measure::Loaded;

/// Stages a figure as SVG and PNG in `dir`, returning the final PNG path.
pub(super) fn save(
    files: &mut Staged,
    figure: &ecotwin::plot::Figure,
    dir: &Path,
    stem: &str,
) -> Result<PathBuf> {
    files.write(&dir.join(format!("{stem}.svg")), figure.to_svg().as_bytes())?;
    let png = dir.join(format!("{stem}.png"));
    files.write(&png, &figure.to_png_bytes()?)?;
    Ok(png)
}

/// Measured against model over time and distance for each trip, and the residual by regime.
pub(super) fn compare_plots(
    files: &mut Staged,
    l: &Loaded,
    c: &ecotwin::measure::compare::Comparison,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for trip in &l.trips {
        let Some(meas) = &trip.measured_j else {
            continue;
        };
        let model = trip.model_j(&l.model);
        let t: Vec<f64> = trip
            .t_start_s
            .iter()
            .zip(&trip.intervals)
            .map(|(t, iv)| t + 0.5 * iv.dt_s)
            .collect();
        let d: Vec<f64> = trip
            .s_start_m
            .iter()
            .zip(&trip.intervals)
            .map(|(s, iv)| s + 0.5 * iv.ds_m)
            .collect();
        let v: Vec<f64> = trip.intervals.iter().map(|iv| iv.speed_mps).collect();
        // power averaged over about 10 intervals so the two curves can be told apart
        let avg = |e: &[f64]| -> Vec<f64> {
            (0..e.len())
                .map(|k| {
                    let (lo, hi) = (k.saturating_sub(5), (k + 5).min(e.len()));
                    let dt: f64 = trip.intervals[lo..hi].iter().map(|iv| iv.dt_s).sum();
                    e[lo..hi].iter().sum::<f64>() / dt.max(1e-9)
                })
                .collect()
        };
        let cum = |e: &[f64]| -> Vec<f64> {
            e.iter()
                .scan(0.0, |acc, x| {
                    *acc += x;
                    Some(*acc)
                })
                .collect()
        };
        let fig = ecotwin::plot::measured_vs_model(
            &t,
            &d,
            &v,
            &avg(meas),
            &avg(&model),
            &cum(meas),
            &cum(&model),
            &format!("{}: measured and model", trip.name),
        )?;
        written.push(save(
            files,
            &fig,
            dir,
            &format!("{}-measured-vs-model", trip.name),
        )?);
    }
    let regimes: Vec<(String, f64)> = c
        .regimes
        .iter()
        .map(|r| (r.regime.clone(), r.residual_j))
        .collect();
    if !regimes.is_empty() {
        let fig = ecotwin::plot::residual_by_regime(
            &regimes,
            "where the model fails: residual by driving regime",
        )?;
        written.push(save(files, &fig, dir, "residual-by-regime")?);
    }
    Ok(written)
}

/// `--plot DIR`: for each piece of each log, the logged speed and current against those of
/// `cars` driven by the logged throttle (`forward-<log>-<piece>.png/.svg`).
pub(super) fn forward_piece_plots(
    logs: &[&ecotwin::measure::telemetry::Telemetry],
    cars: &[(&str, &ecotwin::vehicle::SemCar)],
    dir: &Path,
    files: &mut Staged,
) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for tel in logs {
        let pieces = ecotwin::measure::forward::prepare_pieces(tel)?;
        for (k, piece) in pieces.iter().enumerate() {
            let rows = piece.rows.clone();
            let current = |c: &Option<Vec<f64>>| c.as_ref().map(|c| c[rows.clone()].to_vec());
            let mut runs = vec![(
                "log".to_string(),
                tel.speed_mps[rows.clone()].to_vec(),
                current(&tel.battery_current_a),
            )];
            for (label, car) in cars {
                let run = piece.simulate(car)?;
                runs.push((
                    label.to_string(),
                    run.speed_mps,
                    Some(run.battery_current_a),
                ));
            }
            let title = format!(
                "{}: the logged throttle driving each car (piece {} of {})",
                tel.name,
                k + 1,
                pieces.len()
            );
            let figure = ecotwin::plot::forward_fit(&piece.time_s, &runs, &title)?;
            let stem = format!("forward-{}-{}", tel.name, k + 1);
            written.push(save(files, &figure, dir, &stem)?);
        }
    }
    Ok(written)
}
