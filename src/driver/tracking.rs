//! How well a run kept to its timetable, measured from the vehicle's own motion, not from what
//! the driver intended (docs/model.md §13.4).
//!
//! - At each stop: the arrival (the vehicle comes to rest within 0.5 m of it) and the
//!   departure (it moves off again), each against the timetable: lateness = actual −
//!   scheduled, positive when late. A stop passed without coming to rest is counted as missed.
//! - Over the timetable's duration [0, T]: the RMS speed error √(∫(v − v_ref)² dt / T) and
//!   the RMS position error √(∫(s_ref − s)² dt / T), both by the trapezoid rule per step.
//! - The distance deficit s_ref − s at T (how far behind the bus is when the timetable ends)
//!   and its largest value over the run.

use serde::Serialize;

use super::{Observation, Reference, Stop};

/// Distance within which coming to rest counts as arriving at a stop [m].
pub const ARRIVAL_TOLERANCE_M: f64 = 0.5;

/// Timing at one stop [s].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StopTiming {
    pub position_m: f64,
    pub scheduled_arrive_s: f64,
    pub arrive_s: f64,
    pub scheduled_depart_s: f64,
    /// Departure (NaN at the last stop).
    pub depart_s: f64,
    /// arrive − scheduled arrive.
    pub arrival_late_s: f64,
    /// depart − scheduled depart (NaN at the last stop).
    pub departure_late_s: f64,
}

/// The tracking report of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tracking {
    /// Every stop reached, in order (the first is the start).
    pub stops: Vec<StopTiming>,
    /// Stops passed without stopping.
    pub missed_stops: usize,
    /// Whether the last stop was reached.
    pub finished: bool,
    /// Arrival at the last stop − its scheduled arrival [s] (the time late at the end).
    pub lateness_end_s: f64,
    /// Largest arrival lateness over the stops [s] (≥ 0).
    pub lateness_max_s: f64,
    /// Mean arrival lateness over the stops after the start [s].
    pub lateness_mean_s: f64,
    /// s_ref − s when the timetable ends [m].
    pub distance_deficit_end_m: f64,
    /// Largest s_ref − s over the run [m].
    pub distance_deficit_max_m: f64,
    /// RMS of v − v_ref over the timetable's duration [m/s].
    pub speed_rms_error_mps: f64,
    /// RMS of s_ref − s over the timetable's duration [m].
    pub position_rms_error_m: f64,
    /// Largest acceleration and deceleration of the run [m/s²].
    pub max_accel_mps2: f64,
    pub max_decel_mps2: f64,
}

/// Accumulates a [`Tracking`] report step by step.
#[derive(Debug, Clone)]
pub struct TrackingMeter<'a> {
    reference: &'a Reference,
    next: usize,
    stops: Vec<StopTiming>,
    missed: usize,
    sq_speed: f64,
    sq_position: f64,
    deficit_max: f64,
    deficit_end: Option<f64>,
    max_accel: f64,
    max_decel: f64,
    hint: usize,
    /// (t, speed error, position error) at the end of the last step.
    last: Option<(f64, f64, f64)>,
}

impl<'a> TrackingMeter<'a> {
    /// A meter for a vehicle standing at the first stop at t = 0.
    pub fn new(reference: &'a Reference) -> Self {
        let mut m = TrackingMeter {
            reference,
            next: 0,
            stops: Vec::new(),
            missed: 0,
            sq_speed: 0.0,
            sq_position: 0.0,
            deficit_max: 0.0,
            deficit_end: None,
            max_accel: 0.0,
            max_decel: 0.0,
            hint: 0,
            last: None,
        };
        m.arrive(0.0);
        m
    }

    fn arrive(&mut self, t: f64) {
        let s: Stop = self.reference.stops[self.next];
        self.stops.push(StopTiming {
            position_m: s.position_m,
            scheduled_arrive_s: s.arrive_s,
            arrive_s: t,
            scheduled_depart_s: s.depart_s,
            depart_s: f64::NAN,
            arrival_late_s: t - s.arrive_s,
            departure_late_s: f64::NAN,
        });
        self.next += 1;
    }

    /// Errors (v − v_ref, s_ref − s) at time t.
    fn errors(&mut self, t: f64, s: f64, v: f64) -> (f64, f64) {
        let r = self.reference.at(t, &mut self.hint);
        (v - r.speed_mps, r.distance_m - s)
    }

    /// Books one step from `from` to `to` at constant acceleration `accel`.
    pub fn step(&mut self, from: &Observation, to: &Observation, accel: f64) {
        let (t0, s0, v0) = (from.time_s, from.distance_m, from.speed_mps);
        let (t1, s1, v1) = (to.time_s, to.distance_m, to.speed_mps);
        self.max_accel = self.max_accel.max(accel);
        self.max_decel = self.max_decel.max(-accel);
        let horizon = self.reference.duration_s();
        let (ev0, ep0) = match self.last {
            Some((t, ev, ep)) if t == t0 => (ev, ep),
            _ => self.errors(t0, s0, v0),
        };
        let (ev1, ep1) = self.errors(t1, s1, v1);
        self.last = Some((t1, ev1, ep1));
        self.deficit_max = self.deficit_max.max(ep1);
        if t0 < horizon {
            let w = (t1.min(horizon) - t0) / (t1 - t0).max(1e-300);
            let dt = t1.min(horizon) - t0;
            let (ev1w, ep1w) = (ev0 + (ev1 - ev0) * w, ep0 + (ep1 - ep0) * w);
            self.sq_speed += 0.5 * dt * (ev0 * ev0 + ev1w * ev1w);
            self.sq_position += 0.5 * dt * (ep0 * ep0 + ep1w * ep1w);
            if t1 >= horizon {
                self.deficit_end = Some(ep1w);
            }
        }
        // departure from the stop we stood at
        if v0 <= 0.0 && v1 > 0.0 {
            if let Some(last) = self.stops.last_mut() {
                if last.depart_s.is_nan() {
                    last.depart_s = t0;
                    last.departure_late_s = t0 - last.scheduled_depart_s;
                }
            }
        }
        // stops passed, and an arrival
        let stops = &self.reference.stops;
        while self.next < stops.len() && stops[self.next].position_m < s1 - ARRIVAL_TOLERANCE_M {
            self.missed += 1;
            self.next += 1;
        }
        if v1 <= 0.0
            && v0 > 0.0
            && self.next < stops.len()
            && (stops[self.next].position_m - s1).abs() <= ARRIVAL_TOLERANCE_M
        {
            self.arrive(t1);
        }
    }

    /// The report; `finished` when the vehicle stands at the last stop.
    pub fn report(&self, end_time_s: f64, end_distance_m: f64) -> Tracking {
        let horizon = self.reference.duration_s().max(1e-9);
        let finished = self.next == self.reference.stops.len();
        let last = self.reference.stops.last().copied();
        let lateness_end_s = if finished {
            self.stops.last().map_or(0.0, |s| s.arrival_late_s)
        } else {
            end_time_s - last.map_or(0.0, |s| s.arrive_s)
        };
        let after_start = &self.stops[1.min(self.stops.len())..];
        let lateness_mean_s = if after_start.is_empty() {
            0.0
        } else {
            after_start.iter().map(|s| s.arrival_late_s).sum::<f64>() / after_start.len() as f64
        };
        let lateness_max_s = self
            .stops
            .iter()
            .map(|s| s.arrival_late_s)
            .chain(std::iter::once(lateness_end_s))
            .fold(0.0, f64::max);
        let deficit_end = self
            .deficit_end
            .unwrap_or(self.reference.total_distance_m() - end_distance_m);
        Tracking {
            stops: self.stops.clone(),
            missed_stops: self.missed,
            finished,
            lateness_end_s,
            lateness_max_s,
            lateness_mean_s,
            distance_deficit_end_m: deficit_end,
            distance_deficit_max_m: self.deficit_max,
            speed_rms_error_mps: (self.sq_speed / horizon).sqrt(),
            position_rms_error_m: (self.sq_position / horizon).sqrt(),
            max_accel_mps2: self.max_accel,
            max_decel_mps2: self.max_decel,
        }
    }
}
