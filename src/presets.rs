//! The preset catalogue: every built-in vehicle, track, strategy and telemetry mapping,
//! embedded in the binary so that the README's first command works on a fresh clone with no
//! files. The old path `ecotwin::vehicle::presets` re-exports this module.

use std::path::Path;

use crate::error::{Error, Result};
use crate::measure::telemetry::Mapping;
use crate::strategy::Strategy;
use crate::track::Track;
use crate::vehicle::{SemCar, SemCarParams, Vehicle};

/// Embedded vehicle files: (name, TOML text).
pub const VEHICLES: &[(&str, &str)] = &[
    ("sem-uc", include_str!("vehicle/presets/sem-uc.toml")),
    (
        "minibus-ev",
        include_str!("vehicle/presets/minibus-ev.toml"),
    ),
    (
        "compact-bev",
        include_str!("vehicle/presets/compact-bev.toml"),
    ),
    ("bmw-i3", include_str!("vehicle/presets/bmw-i3.toml")),
    ("ebus-12m", include_str!("vehicle/presets/ebus-12m.toml")),
];

/// Embedded tracks: (name, TOML text, CSV text).
pub const TRACKS: &[(&str, &str, &str)] = &[
    (
        "sem-london-2017",
        include_str!("../tracks/sem-london-2017.toml"),
        include_str!("../tracks/sem-london-2017.csv"),
    ),
    (
        "sem-london-2018",
        include_str!("../tracks/sem-london-2018.toml"),
        include_str!("../tracks/sem-london-2018.csv"),
    ),
    (
        "brooklands-like",
        include_str!("../tracks/brooklands-like.toml"),
        include_str!("../tracks/brooklands-like.csv"),
    ),
    (
        "flat-oval",
        include_str!("../tracks/flat-oval.toml"),
        include_str!("../tracks/flat-oval.csv"),
    ),
    (
        "hilly-test",
        include_str!("../tracks/hilly-test.toml"),
        include_str!("../tracks/hilly-test.csv"),
    ),
];

/// Embedded strategies: (name, TOML text).
pub const STRATEGIES: &[(&str, &str)] = &[
    ("reference", include_str!("../strategies/reference.toml")),
    (
        "reference-brooklands",
        include_str!("../strategies/reference-brooklands.toml"),
    ),
    (
        "reference-distance",
        include_str!("../strategies/reference-distance.toml"),
    ),
];

/// Embedded traffic scenarios (`scenarios/`, `ecotwin robustness --traffic`): (name, TOML).
pub const TRAFFIC: &[(&str, &str)] = &[
    ("none", include_str!("../scenarios/none.toml")),
    ("light", include_str!("../scenarios/light.toml")),
    ("heavy", include_str!("../scenarios/heavy.toml")),
];

/// Embedded telemetry mappings (`mappings/`): (name, TOML text).
pub const MAPPINGS: &[(&str, &str)] = &[
    ("bmw-i3", include_str!("../mappings/bmw-i3.toml")),
    ("rakata-sem", include_str!("../mappings/rakata-sem.toml")),
];

/// Default vehicle, track and strategy of built-in runs.
pub const DEFAULT_VEHICLE: &str = "sem-uc";
pub const DEFAULT_TRACK: &str = "sem-london-2017";
pub const DEFAULT_STRATEGY: &str = "reference";
/// Default simple EV (the nominal vehicle of `synth`).
pub const DEFAULT_SIMPLE_EV: &str = "minibus-ev";

/// The entry called `name` of a catalogue, or an [`Error::UnknownPreset`] listing the names.
fn find<'a, T>(kind: &str, list: &'a [T], name: &str, key: impl Fn(&T) -> &str) -> Result<&'a T> {
    list.iter()
        .find(|e| key(e) == name)
        .ok_or_else(|| Error::UnknownPreset {
            kind: kind.into(),
            name: name.into(),
            known: list.iter().map(&key).collect::<Vec<_>>().join(", "),
        })
}

/// A built-in vehicle by name.
pub fn vehicle(name: &str) -> Result<Vehicle> {
    Vehicle::from_toml_str(Path::new(&format!("preset:{name}")), vehicle_toml(name)?)
}

/// The TOML text of a built-in vehicle.
pub fn vehicle_toml(name: &str) -> Result<&'static str> {
    Ok(find("vehicle", VEHICLES, name, |v| v.0)?.1)
}

/// The TOML and CSV texts of a built-in track.
pub fn track_files(name: &str) -> Result<(&'static str, &'static str)> {
    let t = find("track", TRACKS, name, |t| t.0)?;
    Ok((t.1, t.2))
}

/// A built-in track by name.
pub fn track(name: &str) -> Result<Track> {
    let (toml_text, csv) = track_files(name)?;
    let p = format!("preset:{name}");
    let meta = crate::track::parse_meta(Path::new(&p), toml_text)?;
    Track::from_parts(meta, Path::new(&format!("preset:{name}.csv")), csv)
}

/// The TOML text of a built-in strategy.
pub fn strategy_toml(name: &str) -> Result<&'static str> {
    Ok(find("strategy", STRATEGIES, name, |s| s.0)?.1)
}

/// A built-in strategy by name.
pub fn strategy(name: &str) -> Result<Strategy> {
    Strategy::from_toml_str(Path::new(&format!("preset:{name}")), strategy_toml(name)?)
}

/// The TOML text of a built-in traffic scenario.
pub fn traffic_toml(name: &str) -> Result<&'static str> {
    Ok(find("traffic scenario", TRAFFIC, name, |s| s.0)?.1)
}

/// The TOML text of a shipped telemetry mapping.
pub fn mapping_toml(name: &str) -> Result<&'static str> {
    Ok(find("mapping", MAPPINGS, name, |m| m.0)?.1)
}

/// A shipped telemetry mapping by name (also [`Mapping::builtin`]).
pub fn mapping(name: &str) -> Result<Mapping> {
    Mapping::from_toml_str(
        Path::new(&format!("mappings/{name}.toml")),
        mapping_toml(name)?,
    )
}

/// The reference SEM car's parameters (for tests and tools).
pub fn sem_car_params() -> SemCarParams {
    match toml::from_str(VEHICLES[0].1) {
        Ok(p) => p,
        Err(e) => unreachable_preset(&e.to_string()),
    }
}

/// The reference SEM car, validated.
pub fn sem_car() -> SemCar {
    match SemCar::new(sem_car_params(), "preset:sem-uc") {
        Ok(c) => c,
        Err(e) => unreachable_preset(&e.to_string()),
    }
}

#[cold]
fn unreachable_preset(msg: &str) -> ! {
    // The presets are compiled in and checked by `every_preset_loads`; this cannot happen
    // unless the embedded file itself is broken.
    panic!("embedded preset is invalid: {msg}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_loads() {
        for (n, _) in VEHICLES {
            vehicle(n).unwrap();
        }
        for (n, _, _) in TRACKS {
            track(n).unwrap();
        }
        for (n, _) in STRATEGIES {
            strategy(n).unwrap();
        }
        for (n, _) in MAPPINGS {
            mapping(n).unwrap();
        }
    }

    #[test]
    fn unknown_preset_lists_the_known_ones() {
        let e = vehicle("nope").unwrap_err().to_string();
        assert!(
            e.contains("unknown vehicle preset `nope`") && e.contains("sem-uc"),
            "{e}"
        );
        let e = track_files("nope").unwrap_err().to_string();
        assert!(
            e.contains("(known: sem-london-2017, sem-london-2018"),
            "{e}"
        );
        let e = strategy_toml("nope").unwrap_err().to_string();
        assert!(e.contains("(known: reference, reference-brooklands"), "{e}");
        let e = mapping("nope").unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown mapping preset `nope` (known: bmw-i3, rakata-sem)"
        );
    }
}
