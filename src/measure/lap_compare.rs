//! Model against measurement lap by lap, and the rules that keep a piece or a lap from being
//! scored when its figure would mean nothing (docs/measurement.md, "Laps" and "What is
//! scored"):
//!
//! * **Route overrun.** In forward mode the model car drives its own speed along the logged
//!   route. When it runs past the end of that route by more than
//!   max(`overrun_tolerance_m`, `overrun_tolerance_frac` · logged distance), it drove the
//!   last stretch on a made-up, flat and straight extension: the piece (or lap) gets a
//!   warning and its percent error is not scored.
//! * **Energy floor.** A piece or lap whose measured energy |E_meas| is below
//!   `min_scored_energy_j` (default 1 kJ) is near a standstill: its percent error
//!   100·(E_model − E_meas)/|E_meas| divides by almost nothing, so it is not scored; the
//!   absolute error E_model − E_meas [J] is reported instead.
//! * **Partial laps** (see [`crate::measure::laps`]) are reported with their reason and never
//!   counted as laps.

use serde::Serialize;

use crate::measure::laps::LapSplit;
use crate::measure::model::Model;
use crate::measure::trip::Trip;

/// When a figure is scored.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Scoring {
    /// Below this measured energy no percent error is scored [J].
    pub min_scored_energy_j: f64,
    /// A model run past the logged route end by more than the larger of these is flagged.
    pub overrun_tolerance_m: f64,
    pub overrun_tolerance_frac: f64,
}

impl Default for Scoring {
    fn default() -> Self {
        Scoring {
            min_scored_energy_j: 1000.0,
            overrun_tolerance_m: 10.0,
            overrun_tolerance_frac: 0.02,
        }
    }
}

/// The scored energy error of a piece or lap: the percent error when it means something,
/// and the warnings that say why not otherwise.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnergyScore {
    /// E_model − E_meas [J].
    pub energy_error_j: f64,
    /// 100·(E_model − E_meas)/|E_meas| [%]; None when not scored.
    pub energy_error_pct: Option<f64>,
    pub warnings: Vec<String>,
}

impl Scoring {
    /// Scores an energy pair; `overrun_m` is how far the model ran past the logged route's
    /// end (≤ 0 when it stayed on it, None in backward mode), `route_m` the route's length.
    pub fn score(
        &self,
        measured_j: f64,
        model_j: f64,
        overrun_m: Option<f64>,
        route_m: f64,
    ) -> EnergyScore {
        let mut warnings = Vec::new();
        let tol = self
            .overrun_tolerance_m
            .max(self.overrun_tolerance_frac * route_m);
        if let Some(o) = overrun_m.filter(|&o| o > tol) {
            warnings.push(format!(
                "the model ran {o:.0} m past the end of the logged route ({route_m:.0} m; tolerance {tol:.0} m): not scored"
            ));
        }
        if measured_j.abs() < self.min_scored_energy_j {
            warnings.push(format!(
                "measured energy {measured_j:.0} J is below the floor of {:.0} J (near a standstill): percent error not scored, the error is {:+.0} J",
                self.min_scored_energy_j,
                model_j - measured_j
            ));
        }
        EnergyScore {
            energy_error_j: model_j - measured_j,
            energy_error_pct: warnings
                .is_empty()
                .then(|| 100.0 * (model_j - measured_j) / measured_j.abs()),
            warnings,
        }
    }
}

/// The per-row series of one piece of a log, cumulative from its first row.
#[derive(Debug, Clone, Copy)]
pub struct PieceSeries<'a> {
    pub piece: &'a str,
    /// Time of each row, on the log's own clock (as the lap split) [s].
    pub time_s: &'a [f64],
    /// Logged distance from the piece start [m].
    pub distance_log_m: &'a [f64],
    /// Model distance at the row times (forward mode) [m].
    pub distance_model_m: Option<&'a [f64]>,
    pub energy_measured_j: &'a [f64],
    pub energy_model_j: &'a [f64],
    pub speed_log_mps: &'a [f64],
    /// Model speed at the row times (forward mode) [m/s].
    pub speed_model_mps: Option<&'a [f64]>,
}

/// One lap (or partial stretch) of one piece.
#[derive(Debug, Clone, Serialize)]
pub struct LapComparison {
    pub piece: String,
    /// Number of the complete lap; None for a partial stretch.
    pub lap: Option<usize>,
    pub start_s: f64,
    pub duration_s: f64,
    pub distance_log_m: f64,
    pub distance_model_m: Option<f64>,
    pub energy_measured_j: f64,
    pub energy_model_j: f64,
    #[serde(flatten)]
    pub score: EnergyScore,
    /// RMSE of speed, model against log (forward mode) [m/s].
    pub speed_rmse_mps: Option<f64>,
    /// Why the stretch is partial.
    pub partial: Option<String>,
}

impl LapComparison {
    /// A complete lap with a scored percent error.
    pub fn scored(&self) -> bool {
        self.lap.is_some() && self.score.energy_error_pct.is_some()
    }
}

/// The laps of `split` that overlap the piece, compared.
pub fn compare_laps(split: &LapSplit, s: &PieceSeries, scoring: &Scoring) -> Vec<LapComparison> {
    let n = s.time_s.len();
    if n < 2 {
        return Vec::new();
    }
    let eps = 1e-6;
    let (t0, t1) = (s.time_s[0], s.time_s[n - 1]);
    let route_m = s.distance_log_m[n - 1];
    let mut out = Vec::new();
    for lap in &split.laps {
        if lap.end_s <= t0 + eps || lap.start_s >= t1 - eps {
            continue;
        }
        let a = s.time_s.partition_point(|&t| t < lap.start_s - eps);
        let b = s.time_s.partition_point(|&t| t <= lap.end_s + eps) - 1;
        if b <= a {
            continue;
        }
        let mut partial = lap.partial.clone();
        if lap.start_s < t0 - eps || lap.end_s > t1 + eps {
            let cut = "cut at the edge of the compared piece".to_string();
            partial = Some(partial.map_or(cut.clone(), |p| format!("{p}; {cut}")));
        }
        let meas = s.energy_measured_j[b] - s.energy_measured_j[a];
        let model = s.energy_model_j[b] - s.energy_model_j[a];
        let overrun = s.distance_model_m.map(|d| d[b] - route_m);
        let speed_rmse = s.speed_model_mps.map(|vm| {
            let se: f64 = (a..=b).map(|k| (vm[k] - s.speed_log_mps[k]).powi(2)).sum();
            (se / (b - a + 1) as f64).sqrt()
        });
        out.push(LapComparison {
            piece: s.piece.to_string(),
            lap: if partial.is_none() { lap.number } else { None },
            start_s: s.time_s[a],
            duration_s: s.time_s[b] - s.time_s[a],
            distance_log_m: s.distance_log_m[b] - s.distance_log_m[a],
            distance_model_m: s.distance_model_m.map(|d| d[b] - d[a]),
            energy_measured_j: meas,
            energy_model_j: model,
            score: scoring.score(meas, model, overrun, route_m),
            speed_rmse_mps: speed_rmse,
            partial,
        });
    }
    out
}

/// The laps of a backward-mode trip (the model follows the logged speed, so there is no
/// model distance or speed to compare; the energy is compared lap by lap).
pub fn trip_laps(
    split: &LapSplit,
    trip: &Trip,
    model: &Model,
    scoring: &Scoring,
) -> Vec<LapComparison> {
    let Some(meas) = &trip.measured_j else {
        return Vec::new();
    };
    let modelled = trip.model_j(model);
    let cum = |e: &[f64]| -> Vec<f64> {
        std::iter::once(0.0)
            .chain(e.iter().scan(0.0, |acc, x| {
                *acc += x;
                Some(*acc)
            }))
            .collect()
    };
    let ivs = &trip.intervals;
    let Some(last) = ivs.len().checked_sub(1) else {
        return Vec::new();
    };
    let mut time = trip.t_start_s.clone();
    time.push(trip.t_start_s[last] + ivs[last].dt_s);
    let mut dist = trip.s_start_m.clone();
    dist.push(trip.s_start_m[last] + ivs[last].ds_m);
    // not compared in backward mode (the model follows it)
    let mut speed: Vec<f64> = ivs.iter().map(|iv| iv.speed_mps).collect();
    speed.push(ivs[last].speed_mps);
    compare_laps(
        split,
        &PieceSeries {
            piece: &trip.name,
            time_s: &time,
            distance_log_m: &dist,
            distance_model_m: None,
            energy_measured_j: &cum(meas),
            energy_model_j: &cum(&modelled),
            speed_log_mps: &speed,
            speed_model_mps: None,
        },
        scoring,
    )
}

/// The summary of the scored laps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LapSummary {
    /// Complete laps with a scored energy error.
    pub scored_laps: usize,
    /// Stretches reported but not scored (partial, below the floor, route overrun).
    pub unscored: usize,
    /// Mean |lap energy error| over the scored laps [%] (None without one).
    pub mean_abs_lap_error_pct: Option<f64>,
    /// RMS of the scored laps' speed RMSE [m/s] (forward mode).
    pub speed_rmse_mps: Option<f64>,
}

/// Summarises lap rows.
pub fn summarise(rows: &[LapComparison]) -> LapSummary {
    let scored: Vec<&LapComparison> = rows.iter().filter(|r| r.scored()).collect();
    let k = scored.len() as f64;
    let mean = (!scored.is_empty()).then(|| {
        scored
            .iter()
            .filter_map(|r| r.score.energy_error_pct)
            .map(f64::abs)
            .sum::<f64>()
            / k
    });
    let speeds: Vec<f64> = scored.iter().filter_map(|r| r.speed_rmse_mps).collect();
    LapSummary {
        scored_laps: scored.len(),
        unscored: rows.len() - scored.len(),
        mean_abs_lap_error_pct: mean,
        speed_rmse_mps: (!speeds.is_empty())
            .then(|| (speeds.iter().map(|x| x * x).sum::<f64>() / speeds.len() as f64).sqrt()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::laps::Lap;

    #[test]
    fn the_floor_and_the_overrun_keep_a_figure_from_being_scored() {
        let s = Scoring::default();
        let ok = s.score(20_000.0, 21_000.0, Some(5.0), 1000.0);
        assert_eq!(ok.energy_error_pct, Some(5.0));
        assert!(ok.warnings.is_empty());
        // 300 J measured: no percent, the error in J
        let low = s.score(300.0, 0.0, None, 0.0);
        assert_eq!(low.energy_error_pct, None);
        assert_eq!(low.energy_error_j, -300.0);
        assert!(
            low.warnings[0].contains("below the floor of 1000 J"),
            "{low:?}"
        );
        // 436 m past a 1108 m route (tolerance 22 m)
        let over = s.score(25_656.0, 26_440.0, Some(436.0), 1108.0);
        assert_eq!(over.energy_error_pct, None);
        assert!(over.warnings[0].contains("436 m past the end"), "{over:?}");
        // 15 m is within the 22 m tolerance
        assert!(s
            .score(25_656.0, 26_440.0, Some(15.0), 1108.0)
            .energy_error_pct
            .is_some());
    }

    fn lap(number: Option<usize>, a: usize, b: usize, partial: Option<&str>) -> Lap {
        Lap {
            number,
            start_row: a,
            end_row: b,
            start_s: a as f64,
            end_s: b as f64,
            distance_m: (b - a) as f64,
            partial: partial.map(str::to_string),
        }
    }

    #[test]
    fn laps_are_cut_to_the_piece_and_summed_from_the_series() {
        let split = LapSplit {
            method: "length".into(),
            laps: vec![
                lap(Some(1), 0, 10, None),
                lap(Some(2), 10, 20, None),
                lap(None, 20, 25, Some("the log ends before the lap does")),
            ],
            complete: 2,
            notes: Vec::new(),
        };
        // a piece from t = 5 to 25 s, 2 kJ per second measured, the model 10 % high
        let t: Vec<f64> = (5..=25).map(f64::from).collect();
        let e: Vec<f64> = t.iter().map(|x| 2000.0 * (x - 5.0)).collect();
        let m: Vec<f64> = e.iter().map(|x| 1.1 * x).collect();
        let d: Vec<f64> = t.iter().map(|x| 5.0 * (x - 5.0)).collect();
        let v = vec![5.0; t.len()];
        let vm = vec![5.5; t.len()];
        let series = PieceSeries {
            piece: "p",
            time_s: &t,
            distance_log_m: &d,
            distance_model_m: Some(&d),
            energy_measured_j: &e,
            energy_model_j: &m,
            speed_log_mps: &v,
            speed_model_mps: Some(&vm),
        };
        let rows = compare_laps(&split, &series, &Scoring::default());
        assert_eq!(rows.len(), 3);
        // lap 1 begins before the piece: cut, partial
        assert_eq!(rows[0].lap, None);
        assert!(rows[0]
            .partial
            .as_deref()
            .unwrap()
            .contains("cut at the edge"));
        assert_eq!(rows[1].lap, Some(2));
        assert!((rows[1].energy_measured_j - 20_000.0).abs() < 1e-9);
        assert!((rows[1].score.energy_error_pct.unwrap() - 10.0).abs() < 1e-9);
        assert!((rows[1].speed_rmse_mps.unwrap() - 0.5).abs() < 1e-12);
        let sum = summarise(&rows);
        assert_eq!(sum.scored_laps, 1);
        assert_eq!(sum.unscored, 2);
        assert!((sum.mean_abs_lap_error_pct.unwrap() - 10.0).abs() < 1e-9);
    }
}
