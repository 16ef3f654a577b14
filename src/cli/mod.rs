//! Command-line interface: parses flags, calls the library, prints. No physics here.

pub mod calibrate;
pub mod calibrate_forward;
pub mod compare;
pub mod cuesheet;
pub mod explain;
pub mod laps;
pub mod measure;
pub mod measure_plots;
pub mod optimize;
pub mod optimum;
pub mod pareto;
pub mod presets_cmd;
pub mod report;
pub mod robust_opt;
pub mod robustness;
pub mod robustness_study;
pub mod simulate;
pub mod synth;

use std::path::Path;

use anyhow::Result;
use ecotwin::presets;
use ecotwin::strategy::Strategy;
use ecotwin::track::Track;
use ecotwin::vehicle::Vehicle;

/// A `--vehicle/--track/--strategy` argument: a file when it names one, else a preset.
pub(crate) fn is_file_arg(arg: &str) -> bool {
    let p = Path::new(arg);
    p.exists() || arg.contains('/') || [".toml", ".json", ".csv"].iter().any(|e| arg.ends_with(e))
}

pub fn load_vehicle(arg: &str) -> Result<Vehicle> {
    if is_file_arg(arg) {
        Ok(Vehicle::from_file(Path::new(arg))?)
    } else {
        Ok(presets::vehicle(arg)?)
    }
}

/// [`load_vehicle`] for a command that simulates the vehicle forward, on a plan or a track
/// (`command`: its name). Those simulations do not model a file's `[[effect]]`s (the
/// backward run of `simulate --cycle` and the measurement commands fold them), so such a
/// file gets one warning that names them, rather than results that silently leave them out.
pub fn load_vehicle_to_simulate(arg: &str, command: &str) -> Result<Vehicle> {
    let vehicle = load_vehicle(arg)?;
    warn_unmodelled_effects(&vehicle, arg, command);
    Ok(vehicle)
}

/// Prints [`unmodelled_effects_warning`] on stderr, if any.
pub fn warn_unmodelled_effects(vehicle: &Vehicle, arg: &str, command: &str) {
    if let Some(w) = unmodelled_effects_warning(vehicle, arg, command) {
        eprintln!("{w}");
    }
}

/// The warning of [`load_vehicle_to_simulate`], or `None` when the file lists no effect.
pub fn unmodelled_effects_warning(vehicle: &Vehicle, arg: &str, command: &str) -> Option<String> {
    let names = vehicle.effect_names();
    (!names.is_empty()).then(|| {
        format!(
            "warning: {arg}: `{command}` does not model the vehicle file's effects ({}): its results leave them out (a backward run, `simulate --cycle`, models those that are properties of the vehicle; compare, diagnose, calibrate and explain apply them all; docs/measurement.md, \"Effects in the simulations\")",
            names.join(", ")
        )
    })
}

pub fn load_track(arg: &str) -> Result<Track> {
    if is_file_arg(arg) {
        Ok(Track::from_toml_file(Path::new(arg))?)
    } else {
        Ok(presets::track(arg)?)
    }
}

pub fn load_strategy(arg: &str) -> Result<Strategy> {
    if is_file_arg(arg) {
        Ok(Strategy::from_file(Path::new(arg))?)
    } else {
        Ok(presets::strategy(arg)?)
    }
}

/// Writes text atomically; the library's error already names the path.
pub fn write_file(path: &Path, text: &str) -> Result<()> {
    Ok(ecotwin::io::write_atomic(path, text.as_bytes())?)
}

/// Pretty JSON of a result, refused when any number in it is NaN or infinite.
pub fn json<T: serde::Serialize + ?Sized>(what: &str, value: &T) -> Result<String> {
    Ok(ecotwin::io::finite::to_json_pretty(what, value)?)
}
