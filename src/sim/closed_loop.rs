//! Closed-loop forward simulation: the throttle comes from the car's current state.
//!
//! The forward twin ([`super::forward`]) asks a [`ThrottleSource`] for the throttle segment
//! in force at every step start, with an [`Observation`] of the state there (time, position,
//! speed, freewheel, battery). An open-loop plan ([`ThrottleRunner`]) reads only the clock
//! and the position; a driver or a controller ([`crate::driver`], [`crate::robust`]) decides
//! from the whole state and returns a segment that ends at its next decision point (a time
//! or a position), where the integrator stops and asks again. The events of the open-loop
//! run are unchanged: a segment's ends are ordinary step ends.
//!
//! **Braking.** The twin's car has no service brake in open loop. A source may return a
//! speed cap after each step ([`ThrottleSource::speed_cap_mps`], traffic and yellow flags):
//! the wheels are braked to the cap at the end of the step, the kinetic energy removed
//! (car and wheels; an engaged rotor keeps its speed and overruns on the freewheel) is
//! booked as [`super::Flow::Brake`], and the ledger still closes (docs/model.md §16.0). Caps
//! applied at every step end of at most `step_s` brake at most at the rate the cap itself
//! falls, so a cap that follows a braking envelope v_cap(s) = √(v_L² + 2·a_b·d) brakes the
//! car at a_b.

use crate::strategy::{Segment, ThrottleRunner};
use crate::track::Track;
use crate::vehicle::SemCar;

use super::{SimOptions, Summary, Trace};

/// The state a throttle source sees at a decision point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Time since the start [s].
    pub time_s: f64,
    /// Distance driven [m] (along the line the car drives).
    pub distance_m: f64,
    /// Speed [m/s].
    pub speed_mps: f64,
    /// Whether the freewheels are engaged (the motors drive the wheels).
    pub engaged: bool,
    /// Rotor speed [rad/s].
    pub rotor_rad_s: f64,
    /// Battery state of charge [-].
    pub soc: f64,
    /// Battery RC-branch voltage of one cell [V].
    pub v_rc: f64,
}

/// Where the forward twin takes its throttle from.
pub trait ThrottleSource {
    /// The throttle segment in force from the state `obs`; a segment ends at the source's
    /// next decision point (`t_end`, `s_end`). It must give the same segment when asked again
    /// at the same state (the integrator asks once per step and again for the trace row).
    fn segment(&mut self, obs: &Observation, tol_m: f64) -> Segment;

    /// Whether the throttle can still become positive while the car stands still at `obs`
    /// (otherwise the run has stalled).
    fn can_move_from_rest(&self, obs: &Observation) -> bool;

    /// The speed [m/s] the wheels are braked to at the end of a step, if any (see the
    /// module docs). Open-loop plans never brake.
    #[inline]
    fn speed_cap_mps(&mut self, _obs: &Observation) -> Option<f64> {
        None
    }
}

impl ThrottleSource for ThrottleRunner<'_> {
    #[inline]
    fn segment(&mut self, obs: &Observation, tol_m: f64) -> Segment {
        ThrottleRunner::segment(self, obs.time_s, obs.distance_m, tol_m)
    }

    #[inline]
    fn can_move_from_rest(&self, obs: &Observation) -> bool {
        ThrottleRunner::can_move_from_rest(self, obs.time_s, obs.distance_m)
    }
}

/// Runs the SEM car on `track` with the throttle from `source` (see the module docs). With
/// a [`ThrottleRunner`] this is [`super::forward::simulate_plan`], bit for bit.
pub fn simulate_closed_loop<S: ThrottleSource + ?Sized>(
    car: &SemCar,
    track: &Track,
    source: &mut S,
    strategy_name: &str,
    opts: &SimOptions,
) -> (Summary, Trace) {
    super::forward::run(car, track, source, strategy_name, opts)
}

impl<T: ThrottleSource + ?Sized> ThrottleSource for Box<T> {
    #[inline]
    fn segment(&mut self, obs: &Observation, tol_m: f64) -> Segment {
        (**self).segment(obs, tol_m)
    }

    #[inline]
    fn can_move_from_rest(&self, obs: &Observation) -> bool {
        (**self).can_move_from_rest(obs)
    }

    #[inline]
    fn speed_cap_mps(&mut self, obs: &Observation) -> Option<f64> {
        (**self).speed_cap_mps(obs)
    }
}
