//! # ecotwin
//!
//! Offline optimal control for electric vehicles on a checkable digital twin.
//!
//! The twin couples a vehicle model — body and road load, DC motors, freewheels, a PWM
//! controller efficiency map and a Li-ion pack (the reference Shell Eco-marathon car), or a
//! simple EV drivetrain (buses, minibuses, logs without throttle) — to a track profile. It
//! runs **forward** (throttle strategy → motion and battery energy) or **backward** (speed
//! trace → battery energy), and EVs with a PMSM drive (the electric bus `ebus-12m`) or a
//! simple drivetrain also run **driven**: a driver follows a cycle or a route under a policy
//! (`driver`, `sim::driven`), and the trip's battery capacity fade is integrated and projected
//! to a service life (`degradation`); `sim::policy_problem` maps a policy to the objectives of
//! the bus Pareto problem. Every run keeps an energy ledger, so that battery energy =
//! Δkinetic + Δpotential + every loss can be checked. All quantities are SI with the unit in
//! the name (`energy_j`, `speed_mps`). The equations and their sources are in `docs/model.md`.
//!
//! ```
//! use ecotwin::sim::{simulate, SimOptions};
//! use ecotwin::presets;
//!
//! let car = presets::vehicle("sem-uc")?;
//! let track = presets::track("sem-london-2017")?;
//! let strategy = presets::strategy("reference")?;
//! let (summary, _trace) = simulate(&car, &track, &strategy, &SimOptions::default())?;
//!
//! assert!(summary.feasible, "{:?}", summary.violations);
//! // the ledger closes: E = ΔKE + ΔPE + Σ losses
//! assert!(summary.balance_error_rel() < 1e-3);
//! println!(
//!     "{:.0} J for {:.0} m: {:.0} km/kWh",
//!     summary.energy_j, summary.distance_m, summary.km_per_kwh
//! );
//! # Ok::<(), ecotwin::Error>(())
//! ```

pub mod degradation;
pub mod driver;
pub mod effects;
pub mod error;
pub mod io;
pub mod measure;
pub mod optimize;
pub mod plot;
pub mod presets;
pub mod report;
pub mod robust;
pub mod sim;
pub mod strategy;
pub mod table;
pub mod track;
pub mod vehicle;

pub use error::{Error, Result};
