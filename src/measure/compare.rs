//! Model against measurement: trip energy error, power RMSE, cumulative-energy drift, and the
//! tables that show where the model fails: per trip, per distance segment, per regime.

use serde::Serialize;

use crate::effects::Interval;
use crate::measure::lap_compare::{EnergyScore, Scoring};
use crate::measure::model::Model;
use crate::measure::trip::Trip;

/// Comparison of one trip.
#[derive(Debug, Clone, Serialize)]
pub struct TripComparison {
    pub file: String,
    pub duration_s: f64,
    pub distance_m: f64,
    pub energy_measured_j: f64,
    pub energy_model_j: f64,
    /// (model − measured)/|measured|·100, unscored (the JSON gives the scored one).
    #[serde(skip)]
    pub energy_error_pct: f64,
    /// The scored error: no percent below the energy floor ([`Scoring`]).
    #[serde(flatten)]
    pub score: EnergyScore,
    /// RMSE of interval-mean power [W].
    pub power_rmse_w: f64,
    /// Largest |cumulative model − measured energy| along the trip [J].
    pub max_cumulative_drift_j: f64,
}

/// The whole comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub trips: Vec<TripComparison>,
    pub overall: Overall,
    pub regimes: Vec<RegimeRow>,
    pub segments: Vec<SegmentRow>,
}

/// Totals over all trips.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct Overall {
    /// Error of the summed energy of all trips [%].
    pub energy_error_pct: f64,
    /// Mean of |trip error| over the scored trips [%] (0 when none is scored).
    pub mean_abs_trip_error_pct: f64,
    /// Trips with a scored percent error (measured energy above the floor, [`Scoring`]).
    pub scored_trips: usize,
}

/// Driving regimes of an interval (the first that applies, in this order).
pub const REGIMES: &[&str] = &[
    "stopped",
    "corner",
    "climb",
    "descend",
    "accelerate",
    "brake",
    "coast",
    "cruise",
];

/// The regime of an interval.
pub fn regime(iv: &Interval) -> &'static str {
    let grade = if iv.ds_m > 1.0 {
        iv.dh_m / iv.ds_m
    } else {
        0.0
    };
    use crate::measure::evidence::{CORNERING_ABOVE_MPS2, STANDING_BELOW_MPS};
    if iv.speed_mps < STANDING_BELOW_MPS {
        "stopped"
    } else if iv.lateral_accel_mps2().abs() > CORNERING_ABOVE_MPS2 {
        "corner" // lateral acceleration above 1 m/s²
    } else if grade > 0.02 {
        "climb"
    } else if grade < -0.02 {
        "descend"
    } else if iv.accel_mps2 > 0.2 {
        "accelerate"
    } else if iv.accel_mps2 < -0.5 {
        "brake"
    } else if iv.accel_mps2 < -0.05 {
        "coast"
    } else {
        "cruise"
    }
}

/// Energy by regime.
#[derive(Debug, Clone, Serialize)]
pub struct RegimeRow {
    pub regime: String,
    pub time_s: f64,
    pub energy_measured_j: f64,
    pub energy_model_j: f64,
    /// Model − measured [J].
    pub residual_j: f64,
    /// Share of the total |residual| [%].
    pub residual_share_pct: f64,
}

/// Energy by distance segment of one trip.
#[derive(Debug, Clone, Serialize)]
pub struct SegmentRow {
    pub file: String,
    pub start_m: f64,
    pub end_m: f64,
    pub energy_measured_j: f64,
    pub energy_model_j: f64,
    pub energy_error_pct: f64,
}

/// Compares the model (with its effects) to each trip's measured energy, with the default
/// [`Scoring`]. Trips without a measured power are skipped.
pub fn compare(model: &Model, trips: &[Trip], segment_m: f64) -> Comparison {
    compare_with(model, trips, segment_m, &Scoring::default())
}

/// [`compare`] with a scoring of its own: a trip whose measured energy is below the floor
/// gets no percent error and is left out of the mean |trip error|.
pub fn compare_with(
    model: &Model,
    trips: &[Trip],
    segment_m: f64,
    scoring: &Scoring,
) -> Comparison {
    let mut out = Vec::new();
    let mut regimes: Vec<(f64, f64, f64)> = vec![(0.0, 0.0, 0.0); REGIMES.len()];
    let mut segments = Vec::new();
    let (mut meas_total, mut model_total) = (0.0, 0.0);
    for trip in trips {
        let Some(meas) = &trip.measured_j else {
            continue;
        };
        let modelled = trip.model_j(model);
        let (mut cm, mut cs, mut drift, mut se) = (0.0, 0.0, 0.0f64, 0.0);
        let mut seg_start = 0.0;
        let (mut seg_meas, mut seg_model) = (0.0, 0.0);
        for (k, iv) in trip.intervals.iter().enumerate() {
            cm += meas[k];
            cs += modelled[k];
            drift = drift.max((cs - cm).abs());
            se += ((modelled[k] - meas[k]) / iv.dt_s).powi(2) * iv.dt_s;
            let r = REGIMES.iter().position(|&n| n == regime(iv)).unwrap_or(0);
            regimes[r].0 += iv.dt_s;
            regimes[r].1 += meas[k];
            regimes[r].2 += modelled[k];
            seg_meas += meas[k];
            seg_model += modelled[k];
            let s_end = trip.s_start_m[k] + iv.ds_m;
            if s_end - seg_start >= segment_m || k + 1 == trip.intervals.len() {
                segments.push(SegmentRow {
                    file: trip.name.clone(),
                    start_m: seg_start,
                    end_m: s_end,
                    energy_measured_j: seg_meas,
                    energy_model_j: seg_model,
                    energy_error_pct: 100.0 * (seg_model - seg_meas) / seg_meas.abs().max(1.0),
                });
                seg_start = s_end;
                seg_meas = 0.0;
                seg_model = 0.0;
            }
        }
        let duration = trip.duration_s();
        meas_total += cm;
        model_total += cs;
        out.push(TripComparison {
            file: trip.name.clone(),
            duration_s: duration,
            distance_m: trip.distance_m(),
            energy_measured_j: cm,
            energy_model_j: cs,
            energy_error_pct: 100.0 * (cs - cm) / cm.abs().max(1.0),
            score: scoring.score(cm, cs, None, trip.distance_m()),
            power_rmse_w: (se / duration.max(1e-9)).sqrt(),
            max_cumulative_drift_j: drift,
        });
    }
    let abs_total: f64 = regimes
        .iter()
        .map(|r| (r.2 - r.1).abs())
        .sum::<f64>()
        .max(1e-9);
    let regimes = REGIMES
        .iter()
        .zip(&regimes)
        .filter(|(_, r)| r.0 > 0.0)
        .map(|(name, r)| RegimeRow {
            regime: name.to_string(),
            time_s: r.0,
            energy_measured_j: r.1,
            energy_model_j: r.2,
            residual_j: r.2 - r.1,
            residual_share_pct: 100.0 * (r.2 - r.1).abs() / abs_total,
        })
        .collect();
    let scored: Vec<f64> = out
        .iter()
        .filter_map(|t| t.score.energy_error_pct)
        .collect();
    let mean_abs = if scored.is_empty() {
        0.0
    } else {
        scored.iter().map(|e| e.abs()).sum::<f64>() / scored.len() as f64
    };
    Comparison {
        trips: out,
        overall: Overall {
            energy_error_pct: 100.0 * (model_total - meas_total) / meas_total.abs().max(1.0),
            mean_abs_trip_error_pct: mean_abs,
            scored_trips: scored.len(),
        },
        regimes,
        segments,
    }
}
