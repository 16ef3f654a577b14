//! Entry points of the parser fuzzers (`fuzz/`, cargo-fuzz) and of their corpus replay
//! (`tests/fuzz_corpus.rs`, stable Rust): the same function for both, one [`Target`] per
//! parser.
//!
//! [`run`] parses the bytes the way the command line would, and when the input is accepted
//! it uses the result the way the commands do: a vehicle drives a lap (or a drive cycle), a
//! track and a strategy are driven on, a log is corrected and compared, a cycle is run
//! backward. It panics when anything that came out holds a NaN or an infinity
//! ([`super::finite`]), so the fuzzer reports an accepted input that gives garbage as well as
//! a crash. A rejected input must give an error, never a panic. docs/fuzzing.md.

use std::path::Path;
use std::sync::OnceLock;

use serde::Serialize;

use crate::measure::compare::compare;
use crate::measure::corrections::{self, Corrections};
use crate::measure::telemetry::{Mapping, Telemetry};
use crate::measure::trip::Trip;
use crate::presets;
use crate::sim::{simulate, simulate_backward, SimOptions, SpeedTrace};
use crate::strategy::Strategy;
use crate::track::{parse_meta, Track};
use crate::vehicle::{SimpleEv, Vehicle};

/// The parsers under fuzzing. The name is the directory of its corpus, `fuzz/corpus/<name>/`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    VehicleToml,
    VehicleJson,
    TrackCsv,
    TrackToml,
    StrategyToml,
    TelemetryCsv,
    Mapping,
    Corrections,
    CycleCsv,
}

impl Target {
    /// Every target.
    pub const ALL: [Target; 9] = [
        Target::VehicleToml,
        Target::VehicleJson,
        Target::TrackCsv,
        Target::TrackToml,
        Target::StrategyToml,
        Target::TelemetryCsv,
        Target::Mapping,
        Target::Corrections,
        Target::CycleCsv,
    ];

    /// Name of the target (and of its corpus directory).
    pub fn name(self) -> &'static str {
        match self {
            Target::VehicleToml => "vehicle_toml",
            Target::VehicleJson => "vehicle_json",
            Target::TrackCsv => "track_csv",
            Target::TrackToml => "track_toml",
            Target::StrategyToml => "strategy_toml",
            Target::TelemetryCsv => "telemetry_csv",
            Target::Mapping => "mapping",
            Target::Corrections => "corrections",
            Target::CycleCsv => "cycle_csv",
        }
    }

    /// The target of a corpus directory name.
    pub fn from_name(name: &str) -> Option<Target> {
        Target::ALL.into_iter().find(|t| t.name() == name)
    }
}

/// What an accepted input led to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The parser refused the input with an error (the expected fate of most fuzz inputs).
    Rejected,
    /// The input was accepted and everything computed from it is finite.
    Accepted,
}

struct Fixtures {
    car: Vehicle,
    ev: SimpleEv,
    track: Track,
    track_toml: &'static str,
    track_csv: &'static str,
    strategy: Strategy,
    cycle: SpeedTrace,
    bmw_log: &'static [u8],
    rakata_log: &'static [u8],
    bmw_mapping: Mapping,
}

fn fixtures() -> &'static Fixtures {
    static F: OnceLock<Fixtures> = OnceLock::new();
    F.get_or_init(|| {
        let (_, track_toml, track_csv) = presets::TRACKS[0];
        let ev = match presets::vehicle("compact-bev") {
            Ok(Vehicle::SimpleEv(e)) => e,
            _ => unreachable!("compact-bev is a simple EV"),
        };
        // 0 → 15 m/s → 0 in 40 s, with a hill: the backward run of every vehicle input
        let n = 41;
        let time_s: Vec<f64> = (0..n).map(f64::from).collect();
        let speed_mps: Vec<f64> = time_s
            .iter()
            .map(|t| 15.0 * (std::f64::consts::PI * t / 40.0).sin().max(0.0))
            .collect();
        let elevation_m = Some(time_s.iter().map(|t| 0.1 * t).collect());
        Fixtures {
            car: presets::vehicle(presets::DEFAULT_VEHICLE).unwrap_or_else(|e| panic!("{e}")),
            ev,
            track: presets::track(presets::DEFAULT_TRACK).unwrap_or_else(|e| panic!("{e}")),
            track_toml,
            track_csv,
            strategy: presets::strategy(presets::DEFAULT_STRATEGY)
                .unwrap_or_else(|e| panic!("{e}")),
            cycle: SpeedTrace {
                name: "fuzz-cycle".into(),
                time_s,
                speed_mps,
                elevation_m,
            },
            bmw_log: include_bytes!("../../tests/data/telemetry/bmw-i3-excerpt.csv"),
            rakata_log: include_bytes!("../../tests/data/telemetry/rakata-sem-excerpt.csv"),
            bmw_mapping: Mapping::builtin("bmw-i3").unwrap_or_else(|e| panic!("{e}")),
        }
    })
}

/// Panics unless `value` is finite throughout: an accepted input must not give garbage.
fn assert_finite<T: Serialize + ?Sized>(what: &str, value: &T) {
    if let Err(e) = super::finite::check(what, value) {
        panic!("accepted input gave a non-finite result: {e}");
    }
}

fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// Parses `data` as `target` and, if accepted, uses it; panics on any non-finite result.
pub fn run(target: Target, data: &[u8]) -> Outcome {
    let f = fixtures();
    let accepted = match target {
        Target::VehicleToml => text(data)
            .and_then(|t| Vehicle::from_toml_str(Path::new("fuzz.toml"), t).ok())
            .map(|v| drive_vehicle(f, &v)),
        Target::VehicleJson => text(data)
            .and_then(|t| Vehicle::from_json_str(Path::new("fuzz.json"), t).ok())
            .map(|v| drive_vehicle(f, &v)),
        Target::TrackCsv => text(data)
            .and_then(|t| {
                let meta = parse_meta(Path::new("fuzz.toml"), f.track_toml).ok()?;
                Track::from_parts(meta, Path::new("fuzz.csv"), t).ok()
            })
            .map(|t| drive_track(f, &t)),
        Target::TrackToml => text(data)
            .and_then(|t| {
                let meta = parse_meta(Path::new("fuzz.toml"), t).ok()?;
                Track::from_parts(meta, Path::new("fuzz.csv"), f.track_csv).ok()
            })
            .map(|t| drive_track(f, &t)),
        Target::StrategyToml => text(data)
            .and_then(|t| Strategy::from_toml_str(Path::new("fuzz.toml"), t).ok())
            .map(|s| {
                if let Ok((sum, _)) = simulate(&f.car, &f.track, &s, &SimOptions::default()) {
                    assert_finite("summary", &sum);
                }
            }),
        Target::TelemetryCsv => Telemetry::from_csv_bytes(Path::new("fuzz.csv"), data, None)
            .ok()
            .map(|(tel, _)| score_log(f, &tel, &Corrections::default())),
        Target::Mapping => text(data)
            .and_then(|t| Mapping::from_toml_str(Path::new("fuzz-mapping.toml"), t).ok())
            .map(|m| {
                for log in [f.bmw_log, f.rakata_log] {
                    if let Ok((tel, _)) =
                        Telemetry::from_csv_bytes(Path::new("log.csv"), log, Some(&m))
                    {
                        score_log(f, &tel, &Corrections::default());
                    }
                }
            }),
        Target::Corrections => text(data)
            .and_then(|t| Corrections::from_toml_str(Path::new("fuzz-corrections.toml"), t).ok())
            .map(|c| {
                let log = Path::new("log.csv");
                if let Ok((tel, _)) =
                    Telemetry::from_csv_bytes(log, f.bmw_log, Some(&f.bmw_mapping))
                {
                    score_log(f, &tel, &c);
                }
            }),
        Target::CycleCsv => text(data)
            .and_then(|t| SpeedTrace::from_csv_str(Path::new("fuzz.csv"), t).ok())
            .map(|trace| drive_cycle(f, &trace)),
    };
    match accepted {
        Some(()) => Outcome::Accepted,
        None => Outcome::Rejected,
    }
}

/// A track's lookups are finite everywhere, and the default car drives it.
fn drive_track(f: &Fixtures, t: &Track) {
    check_track(t);
    if let Ok((sum, _)) = simulate(&f.car, t, &f.strategy, &SimOptions::default()) {
        assert_finite("summary", &sum);
    }
}

/// A track's lookups are finite everywhere.
fn check_track(t: &Track) {
    let run = t.run_distance_m();
    for k in 0..=100 {
        let p = t.at(run * k as f64 / 100.0);
        assert_finite(
            "track point",
            &[p.elevation_m, p.sin_grade, p.cos_grade, p.curvature_1pm],
        );
    }
}

/// A vehicle drives the default lap forward (a SEM car) and a short hilly cycle backward.
fn drive_vehicle(f: &Fixtures, v: &Vehicle) {
    if matches!(v, Vehicle::SemCar(_)) {
        if let Ok((sum, _)) = simulate(v, &f.track, &f.strategy, &SimOptions::default()) {
            assert_finite("forward summary", &sum);
        }
    }
    if let Ok((sum, _)) = simulate_backward(v, &f.cycle, None, &SimOptions::default()) {
        assert_finite("backward summary", &sum);
    }
}

/// A cycle runs backward on both default vehicles, flat and on its own road.
fn drive_cycle(f: &Fixtures, trace: &SpeedTrace) {
    let smoothed = trace.smoothed(1.0);
    let road = trace.road(100.0).ok().flatten();
    for v in [&f.car, &Vehicle::SimpleEv(f.ev.clone())] {
        for t in [trace, &smoothed] {
            for r in [None, road.as_ref()] {
                if let Ok((sum, _)) = simulate_backward(v, t, r, &SimOptions::default()) {
                    assert_finite("backward summary", &sum);
                }
            }
        }
    }
}

/// A log is corrected, made a trip and compared with the default simple EV.
fn score_log(f: &Fixtures, tel: &Telemetry, c: &Corrections) {
    for ch in tel.channels() {
        assert_finite(ch.name(), tel.channel(ch).unwrap_or_default());
    }
    assert_finite("time_s", &tel.time_s);
    assert_finite("speed_mps", &tel.speed_mps);
    let Ok((fixed, _)) = corrections::apply(tel, c) else {
        return;
    };
    let Ok(model) = crate::measure::model::Model::simple(f.ev.clone()) else {
        return;
    };
    let Ok(trip) = Trip::from_telemetry(&fixed, &model, &[]) else {
        return;
    };
    let comparison = compare(&model, std::slice::from_ref(&trip), 1000.0);
    assert_finite("comparison", &comparison);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_files_are_accepted_and_garbage_is_rejected() {
        let car = presets::vehicle_toml("sem-uc").unwrap();
        assert_eq!(run(Target::VehicleToml, car.as_bytes()), Outcome::Accepted);
        assert_eq!(
            run(Target::TrackCsv, presets::TRACKS[1].2.as_bytes()),
            Outcome::Accepted
        );
        assert_eq!(
            run(Target::TrackToml, presets::TRACKS[0].1.as_bytes()),
            Outcome::Accepted
        );
        for t in Target::ALL {
            assert_eq!(run(t, b"\xff\x00garbage"), Outcome::Rejected, "{t:?}");
            assert_eq!(Target::from_name(t.name()), Some(t));
        }
    }
}
