//! Drivers: what decides the acceleration of a vehicle in a driven (forward) simulation, and
//! the human and closed-loop drivers of the SEM car's throttle.
//!
//! The SEM car's drivers are throttle sources of the forward twin
//! ([`crate::sim::closed_loop::ThrottleSource`]): the imposed plan on a driven line
//! ([`imposed`]), the cue follower ([`cue`]), the driver's own strategy ([`own`]) and the
//! closed-loop DP policy ([`dp_policy`]), with the human parameters in [`human`]
//! (docs/model.md §16). The rest of this module is the bus's acceleration drivers:
//!
//! A [`Driver`] sees an [`Observation`] of the vehicle at the start of each step and answers
//! with a [`Command`]: the acceleration it wants, whether traction is allowed (coasting), and
//! whether it holds the vehicle at rest. The simulation (`sim::driven`) then delivers the
//! closest acceleration the drivetrain can within the battery-current window of the
//! [`Policy`]. The driver never sees the drivetrain's internals, so that human-driver models
//! can be added here next to the [`CycleFollower`] (docs/model.md §13).
//!
//! A [`Policy`] is the operator's rule set for one trip: a battery-current limit, a limit on
//! how fast the current may rise, the largest acceleration and deceleration, and coasting
//! before stops. The driver follows a [`Reference`]: a drive cycle or a route of speed limits
//! and stops, turned into a timetable.

pub mod cue;
pub mod cycle_follower;
pub mod dp_policy;
pub mod human;
pub mod imposed;
pub mod own;
pub mod policy;
pub mod reference;
pub mod replan;
pub mod tracking;

pub use cycle_follower::CycleFollower;
pub use policy::{DriverSettings, Policy};
pub use reference::{Reference, Route, Stop};
pub use tracking::{StopTiming, Tracking, TrackingMeter};

/// What the driver knows at the start of a step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Observation {
    /// Time since the start [s].
    pub time_s: f64,
    /// Distance travelled [m].
    pub distance_m: f64,
    /// Speed [m/s].
    pub speed_mps: f64,
}

/// What the driver asks for over the next step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Desired acceleration [m/s²].
    pub accel_mps2: f64,
    /// Traction allowed (false while coasting: braking only).
    pub traction: bool,
    /// Held at rest (at a stop, or before the start) until `hold_until_s`.
    pub hold: bool,
    /// When a hold ends [s] (the simulation shortens the step to land on it).
    pub hold_until_s: f64,
    /// The trip is over (at rest at the last stop).
    pub finished: bool,
}

impl Command {
    /// Drive with acceleration `accel_mps2`.
    pub fn drive(accel_mps2: f64, traction: bool) -> Self {
        Command {
            accel_mps2,
            traction,
            hold: false,
            hold_until_s: 0.0,
            finished: false,
        }
    }

    /// Stay at rest until `until_s`.
    pub fn hold_until(until_s: f64) -> Self {
        Command {
            accel_mps2: 0.0,
            traction: false,
            hold: true,
            hold_until_s: until_s,
            finished: false,
        }
    }

    /// The trip is over.
    pub fn finished() -> Self {
        Command {
            finished: true,
            ..Command::hold_until(f64::INFINITY)
        }
    }
}

/// A driver model.
pub trait Driver {
    /// Short name for reports.
    fn name(&self) -> &str;
    /// The command for the step that starts now.
    fn command(&mut self, obs: &Observation) -> Command;
}
