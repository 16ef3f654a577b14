//! Synthetic measured-style logs: the twin drives generated routes with a chosen hidden effect,
//! and a logger with realistic sensor trouble writes what it saw. For demos, for tests of the
//! compare / diagnose / calibrate workflow, and for checking a diagnosis against a known answer
//! (`ecotwin synth`, modelled on `shared/data/hidden-effects-dev`).
//!
//! # What is simulated
//!
//! **Route** (one per trip, from a seeded ChaCha8 stream): straights of 100–700 m alternating
//! with curves of radius 20–300 m (log-uniform) turning 20–150° left or right, from a random
//! start heading, so the trip heads in every direction; speed limits of 30–80 km/h that change
//! at some straights; stops (traffic lights, stations) of 10–40 s on about half of the
//! straights; and a smooth elevation profile of raised-cosine hills and dips of 10–40 m over
//! 500–1500 m (grade ≤ 9 %), separated by flat stretches.
//!
//! **Driver**: the target speed is min(limit, √(a_lat,max·R)) with a_lat,max = 1.6 m/s²; the
//! speed profile over distance is the forward–backward pass of that target with an
//! acceleration limit a_max·(1 − 0.4·v/22.2 m/s), a_max drawn per element in 0.7–1.2 m/s², and
//! a deceleration limit drawn per element in 0.6–1.5 m/s²; every stop and the end of the trip
//! are zero-speed points. The trip ends with a stop at the first point where the drive reaches
//! its drawn duration (so it runs a few seconds longer). Within each 0.5 m cell of the
//! profile the acceleration is constant; the planned v(t), sampled at 10 Hz, is smoothed by a
//! Gaussian of σ = 2 s in time, so that the driver eases from throttle to brake (the jerk of
//! the development set; switching at once makes the 1 Hz model with its speed smoothing miss 2–4 % of the energy,
//! since the convex drive/regen split does not survive the averaging), and s(t) is its
//! integral.
//!
//! **True battery power** at 10 Hz: every 0.1 s step becomes an [`Interval`] with the true
//! mean speed, acceleration, climb, compass heading (0 = north, π/2 = east), path curvature,
//! ambient temperature and the nominal mass, and its battery power is
//! [`SimpleEv::interval_power`] of the nominal vehicle with its own effects plus the hidden
//! one, folded by [`crate::effects::fold`] — the same model the diagnosis uses. The pack current and terminal voltage follow
//! from V = OCV − (R + ΔR)·I and P = V·I, ΔR from a battery-resistance effect ([`Adjust`]).
//!
//! **Logger** (1 Hz): each row is the mean over one logger second, stamped at its middle;
//! positions in a local equirectangular projection (R = 6 371 km). Sensor trouble, as in the
//! development set ([`SensorTrouble::default`]): elevation with 0.7 m white noise, rounded to
//! 1 m and now and then frozen for 5–12 s before catching up; heading reset to 0 at 3 % of
//! rows; speed noise 0.12 m/s (clamped at 0); power noise 1 % + 50 W. Voltage and current are
//! logged without noise (rounded to 0.01 V and 1 mA). Ambient is constant within a trip; the
//! trips' temperatures are stratified over the range (one per equal slice, in shuffled order)
//! so that a heater is told apart from a constant load.
//!
//! **True energy** of a trip = ∫ true battery power over the logged span [0, N] s, N the number
//! of logged rows; the distance is the one driven in that span.
//!
//! ```
//! use ecotwin::measure::synth::{default_effect, synthesize, SynthSettings};
//! use ecotwin::vehicle::{presets, Vehicle};
//!
//! let Vehicle::SimpleEv(ev) = presets::vehicle("minibus-ev")? else { unreachable!() };
//! let settings = SynthSettings {
//!     trips: 1,
//!     duration_s: [300.0, 300.0],
//!     effect: Some(default_effect("aux", &ev)?), // +1500 W
//!     ..SynthSettings::default()
//! };
//! let trips = synthesize(&ev, &settings)?;
//! assert_eq!(trips[0].telemetry.len() as f64, trips[0].duration_s);
//! println!("{:.0} J over {:.0} m", trips[0].energy_j, trips[0].distance_m);
//! # Ok::<(), ecotwin::Error>(())
//! ```

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::io::Write;
use std::path::{Path, PathBuf};

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::effects::{self, EffectSpec, Heading, Interval};
use crate::error::{check_non_negative, check_positive, check_range, Error, Result};
use crate::measure::model::Model;
use crate::measure::telemetry::{Channel, Telemetry};
use crate::vehicle::body::GRAVITY_MPS2;
use crate::vehicle::SimpleEv;

/// Earth radius of the local projection [m] (the one [`crate::measure::trip::Trip`] uses).
pub use crate::track::EARTH_RADIUS_M;
/// Integration step of the twin [s] (10 Hz).
pub const STEP_S: f64 = 0.1;
/// Distance cell of the route and speed profile [m].
const CELL_M: f64 = 0.5;
/// Speed at which the acceleration limit has fallen by [`ACCEL_FADE`] [m/s] (80 km/h).
const ACCEL_FADE_SPEED_MPS: f64 = 80.0 / 3.6;
/// Fraction the acceleration limit loses from rest to 80 km/h.
const ACCEL_FADE: f64 = 0.4;

// ---------------------------------------------------------------------------------------------
// Settings

/// Sensor trouble of the logger. `Default` matches the development set
/// (`shared/data/hidden-effects-dev`); [`SensorTrouble::none`] logs exact means.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorTrouble {
    /// Elevation resolution [m]: values are rounded to multiples of it (default 1 m; 0 = not
    /// rounded).
    pub elevation_step_m: f64,
    /// Standard deviation of white elevation noise [m] (default 0.7 m).
    pub elevation_noise_m: f64,
    /// Probability per row that the elevation freezes (default 0.004: about four holds in
    /// 1000 s).
    pub hold_probability: f64,
    /// Duration of a hold [s], from the last fresh value to the catch-up, drawn uniformly in
    /// [min, max] (default 5–12 s).
    pub hold_length_s: [f64; 2],
    /// Fraction of rows whose heading reads 0 (a logger quirk; default 0.03).
    pub heading_reset_fraction: f64,
    /// Standard deviation of the speed noise [m/s] (default 0.12); noisy speeds are clamped
    /// at 0.
    pub speed_noise_mps: f64,
    /// Relative standard deviation of the power noise [-] (default 0.01).
    pub power_noise_rel: f64,
    /// Absolute standard deviation of the power noise [W] (default 50 W).
    pub power_noise_w: f64,
}

impl Default for SensorTrouble {
    fn default() -> Self {
        SensorTrouble {
            elevation_step_m: 1.0,
            elevation_noise_m: 0.7,
            hold_probability: 0.004,
            hold_length_s: [5.0, 12.0],
            heading_reset_fraction: 0.03,
            speed_noise_mps: 0.12,
            power_noise_rel: 0.01,
            power_noise_w: 50.0,
        }
    }
}

impl SensorTrouble {
    /// A perfect logger: exact one-second means (still rounded to the CSV precision).
    pub fn none() -> Self {
        SensorTrouble {
            elevation_step_m: 0.0,
            elevation_noise_m: 0.0,
            hold_probability: 0.0,
            hold_length_s: [5.0, 12.0],
            heading_reset_fraction: 0.0,
            speed_noise_mps: 0.0,
            power_noise_rel: 0.0,
            power_noise_w: 0.0,
        }
    }
}

/// Route and driver generator. `Default` gives urban/suburban trips on which every effect of
/// the registry has something to show (curves, all headings, climbs, stops, decelerations).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RouteSettings {
    /// Length of a straight [m] (default 100–700 m).
    pub straight_m: [f64; 2],
    /// Curve radius [m], log-uniform (default 20–300 m).
    pub radius_m: [f64; 2],
    /// Turn angle of a curve [°], left or right at random (default 20–150°).
    pub turn_deg: [f64; 2],
    /// Speed limits [km/h], in steps of 10 km/h (default 30–80 km/h).
    pub speed_limit_kmh: [f64; 2],
    /// Probability that the speed limit changes at a straight (default 0.35).
    pub limit_change_probability: f64,
    /// Probability that a straight has a stop (traffic light, station) (default 0.45).
    pub stop_probability: f64,
    /// Standing time at a stop [s] (default 10–40 s).
    pub dwell_s: [f64; 2],
    /// Height of a hill or depth of a dip [m] (default 10–40 m).
    pub hill_height_m: [f64; 2],
    /// Length of a hill or dip [m] (default 500–1500 m).
    pub hill_length_m: [f64; 2],
    /// Flat stretch between hills [m] (default 0–400 m).
    pub hill_gap_m: [f64; 2],
    /// Steepest grade of a hill [-]; higher hills are flattened to it (default 0.09).
    pub max_grade: f64,
    /// Largest lateral acceleration the driver accepts in a curve [m/s²] (default 1.6).
    pub lateral_accel_mps2: f64,
    /// Acceleration limit from rest [m/s²], drawn per route element (default 0.7–1.2); it
    /// falls by 40 % towards 80 km/h.
    pub accel_mps2: [f64; 2],
    /// Deceleration limit [m/s²], drawn per route element (default 0.6–1.5).
    pub decel_mps2: [f64; 2],
    /// Smoothing of the driven speed in time [s]: the planned profile is convolved with a
    /// Gaussian of this σ, so that the driver eases from acceleration to braking over about
    /// 4σ instead of switching at once (default 2 s, which gives the jerk of the development set; 0 = bang-bang).
    pub driver_smoothing_s: f64,
    /// Base elevation of a trip [m] (default 200–600 m).
    pub base_elevation_m: [f64; 2],
    /// Latitude and longitude of the start [°] (default 46.52, 6.63).
    pub origin_deg: [f64; 2],
}

impl Default for RouteSettings {
    fn default() -> Self {
        RouteSettings {
            straight_m: [100.0, 700.0],
            radius_m: [20.0, 300.0],
            turn_deg: [20.0, 150.0],
            speed_limit_kmh: [30.0, 80.0],
            limit_change_probability: 0.35,
            stop_probability: 0.45,
            dwell_s: [10.0, 40.0],
            hill_height_m: [10.0, 40.0],
            hill_length_m: [500.0, 1500.0],
            hill_gap_m: [0.0, 400.0],
            max_grade: 0.09,
            lateral_accel_mps2: 1.6,
            accel_mps2: [0.7, 1.2],
            decel_mps2: [0.6, 1.5],
            driver_smoothing_s: 2.0,
            base_elevation_m: [200.0, 600.0],
            origin_deg: [46.52, 6.63],
        }
    }
}

/// Settings of a synthetic data set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SynthSettings {
    /// Number of trips (default 3, as in the development set).
    pub trips: usize,
    /// Seed of every random draw (default 1): the same seed gives the same files.
    pub seed: u64,
    /// Target duration of a trip [s], drawn uniformly (default 900–1200 s).
    pub duration_s: [f64; 2],
    /// Ambient temperatures [°C], stratified over the trips (default −5 … 30 °C).
    pub ambient_c: [f64; 2],
    /// The hidden effect (default none). [`default_effect`] gives a clearly detectable size.
    pub effect: Option<EffectSpec>,
    /// Sensor trouble of the logger (default: that of the development set).
    pub sensor: SensorTrouble,
    /// Route and driver generator.
    pub route: RouteSettings,
}

impl Default for SynthSettings {
    fn default() -> Self {
        SynthSettings {
            trips: 3,
            seed: 1,
            duration_s: [900.0, 1200.0],
            ambient_c: [-5.0, 30.0],
            effect: None,
            sensor: SensorTrouble::default(),
            route: RouteSettings::default(),
        }
    }
}

fn check_span(context: &str, key: &str, span: [f64; 2], lo: f64, hi: f64) -> Result<()> {
    check_range(context, &format!("{key}[0]"), span[0], lo, hi)?;
    check_range(context, &format!("{key}[1]"), span[1], lo, hi)?;
    if span[1] < span[0] {
        return Err(Error::param(
            context,
            format!("{key}[1]"),
            span[1],
            format!("expected >= {key}[0] ({})", span[0]),
        ));
    }
    Ok(())
}

impl SynthSettings {
    /// Checks every setting, naming the key; resolves the effect (names and bounds).
    pub fn validate(&self) -> Result<()> {
        let c = "synth";
        if self.trips == 0 || self.trips > 999 {
            return Err(Error::param(
                c,
                "trips",
                self.trips as f64,
                "expected 1 to 999 trips",
            ));
        }
        check_span(c, "duration_s", self.duration_s, 60.0, 86_400.0)?;
        check_span(c, "ambient_c", self.ambient_c, -50.0, 60.0)?;
        let s = &self.sensor;
        check_non_negative(c, "sensor.elevation_step_m", s.elevation_step_m)?;
        check_non_negative(c, "sensor.elevation_noise_m", s.elevation_noise_m)?;
        check_range(c, "sensor.hold_probability", s.hold_probability, 0.0, 1.0)?;
        check_span(c, "sensor.hold_length_s", s.hold_length_s, 2.0, 600.0)?;
        check_range(
            c,
            "sensor.heading_reset_fraction",
            s.heading_reset_fraction,
            0.0,
            1.0,
        )?;
        check_non_negative(c, "sensor.speed_noise_mps", s.speed_noise_mps)?;
        check_range(c, "sensor.power_noise_rel", s.power_noise_rel, 0.0, 1.0)?;
        check_non_negative(c, "sensor.power_noise_w", s.power_noise_w)?;
        let r = &self.route;
        check_span(c, "route.straight_m", r.straight_m, 10.0, 1e5)?;
        check_span(c, "route.radius_m", r.radius_m, 5.0, 1e5)?;
        check_span(c, "route.turn_deg", r.turn_deg, 0.0, 360.0)?;
        check_span(c, "route.speed_limit_kmh", r.speed_limit_kmh, 10.0, 200.0)?;
        check_range(
            c,
            "route.limit_change_probability",
            r.limit_change_probability,
            0.0,
            1.0,
        )?;
        check_range(c, "route.stop_probability", r.stop_probability, 0.0, 1.0)?;
        check_span(c, "route.dwell_s", r.dwell_s, 0.0, 3_600.0)?;
        check_span(c, "route.hill_height_m", r.hill_height_m, 0.0, 1_000.0)?;
        check_span(c, "route.hill_length_m", r.hill_length_m, 50.0, 1e5)?;
        check_span(c, "route.hill_gap_m", r.hill_gap_m, 0.0, 1e5)?;
        check_range(c, "route.max_grade", r.max_grade, 0.0, 0.3)?;
        check_positive(c, "route.lateral_accel_mps2", r.lateral_accel_mps2)?;
        check_span(c, "route.accel_mps2", r.accel_mps2, 0.05, 5.0)?;
        check_span(c, "route.decel_mps2", r.decel_mps2, 0.05, 8.0)?;
        check_range(
            c,
            "route.driver_smoothing_s",
            r.driver_smoothing_s,
            0.0,
            30.0,
        )?;
        check_span(
            c,
            "route.base_elevation_m",
            r.base_elevation_m,
            -500.0,
            6_000.0,
        )?;
        check_range(c, "route.origin_deg[0]", r.origin_deg[0], -80.0, 80.0)?;
        check_range(c, "route.origin_deg[1]", r.origin_deg[1], -180.0, 180.0)?;
        if let Some(e) = &self.effect {
            e.resolve(c)?;
        }
        Ok(())
    }
}

/// The hidden effect `name` at its default, clearly detectable size for `ev`:
///
/// | effect | parameters |
/// | --- | --- |
/// | `wind` | `speed_mps` = 5, `from_deg` = 225 (from the south-west) |
/// | `aux` | `extra_w` = 1500 |
/// | `heater` | `heat_w_per_k` = 60, `cool_w_per_k` = 0 (heating only: 1200 W at 0 °C) |
/// | `payload` | `extra_mass_kg` = 600 |
/// | `cornering` | `drag_per_n` = 1/30 000 (C_α = 3·10⁴ N/rad) |
/// | `crr_speed` | `crr_per_mps` = 3·10⁻⁴ |
/// | `regen_decel` | `alpha_mps2` = 0.3 |
/// | `drive_efficiency` | `factor` = 0.85 |
/// | `battery_resistance` | `extra_ohm` = 0.15 |
/// | `road_load` | f0 = 1.2·m·g·C_rr, f1 = 0, f2 = 1.6·½·ρ·C_dA (the nominal f0 + 20 %, f2 + 60 %; a change that is nearly linear in speed over the driven range, such as f0 + 50 % with f2 + 30 %, cannot be told from `crr_speed`, and the diagnosis then reports a near-tie) |
///
/// The road load raises f0 by more than f2 on purpose: with f0 and f2 both + 30 % the extra
/// force (≈ 73 N + 0.38·v² N for the minibus) is nearly proportional to speed over 8–22 m/s,
/// which a one-parameter `crr_speed` fits as well, and the diagnosis rightly prefers the
/// simpler effect.
///
/// An effect without a default here (one added to the registry later) is an error that asks
/// for its parameters; [`effect_with_params`] takes them.
pub fn default_effect(name: &str, ev: &SimpleEv) -> Result<EffectSpec> {
    effect_with_params(name, &BTreeMap::new(), ev)
}

/// The hidden effect `name` with `given` parameters, the others at the defaults of
/// [`default_effect`]; names and bounds are checked.
pub fn effect_with_params(
    name: &str,
    given: &BTreeMap<String, f64>,
    ev: &SimpleEv,
) -> Result<EffectSpec> {
    let effect = effects::by_name(name)?;
    let f0 = ev.mass_kg * GRAVITY_MPS2 * ev.crr;
    let f2 = 0.5 * ev.air_density_kg_m3 * ev.cda_m2;
    let defaults: &[(&str, f64)] = match name {
        "wind" => &[("speed_mps", 5.0), ("from_deg", 225.0)],
        "aux" => &[("extra_w", 1500.0)],
        "heater" => &[("heat_w_per_k", 60.0), ("cool_w_per_k", 0.0)],
        "climate" => &[
            ("blower_w", 250.0),
            ("ua_w_per_k", 60.0),
            ("carnot_fraction", 0.3),
            ("setpoint_c", 21.0),
        ],
        "payload" => &[("extra_mass_kg", 600.0)],
        "cornering" => &[("drag_per_n", 1.0 / 30_000.0)],
        "crr_speed" => &[("crr_per_mps", 3e-4)],
        "regen_decel" => &[("alpha_mps2", 0.3)],
        "regen_limit" => &[("max_w", 12_000.0)],
        "drive_efficiency" => &[("factor", 0.85)],
        "battery_resistance" => &[("extra_ohm", 0.15)],
        "ambient_road_load" => &[("crr_temp_coeff_per_k", 0.012)],
        _ => &[],
    };
    let road_load = [
        ("f0_n", 1.2 * f0),
        ("f1_n_s_per_m", 0.0),
        ("f2_n_s2_per_m2", 1.6 * f2),
    ];
    let defaults: &[(&str, f64)] = if name == "road_load" {
        &road_load
    } else {
        defaults
    };
    let mut params: BTreeMap<String, f64> =
        defaults.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    for (k, v) in given {
        params.insert(k.clone(), *v);
    }
    let spec = EffectSpec {
        name: effect.name().into(),
        params,
    };
    spec.resolve(&format!("synth effect `{name}`"))
        .map_err(|e| match e {
            Error::Parse { path, message } if message.contains("missing parameter") => {
                Error::Parse {
                    path,
                    message: format!(
                        "{message}: synth has no default size for it, give it explicitly"
                    ),
                }
            }
            other => other,
        })?;
    Ok(spec)
}

// ---------------------------------------------------------------------------------------------
// Output

/// One synthetic trip: the log as the logger wrote it, and the truth.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthTrip {
    /// The log (name `trip_KK`), with lat/lon, elevation, heading, battery voltage, current,
    /// power and ambient, rounded to the precision of the CSV ([`SynthTrip::to_csv`]).
    pub telemetry: Telemetry,
    /// True battery energy over the logged span [J].
    pub energy_j: f64,
    /// Distance driven in the logged span [m].
    pub distance_m: f64,
    /// Logged span [s] (the number of rows).
    pub duration_s: f64,
    /// Ambient temperature of the trip [°C].
    pub ambient_temp_c: f64,
}

/// The CSV header of a synthetic trip (the telemetry schema, units in the names).
pub const CSV_HEADER: &str = "time_s,lat_deg,lon_deg,elevation_m,heading_deg,speed_mps,battery_voltage_v,battery_current_a,battery_power_w,ambient_temp_c";

fn column(tel: &Telemetry, ch: Channel) -> &[f64] {
    tel.channel(ch).unwrap_or(&[])
}

impl SynthTrip {
    /// Writes the trip as a telemetry CSV (the columns of [`CSV_HEADER`]).
    pub fn write_csv<W: Write>(&self, w: &mut W) -> std::io::Result<()> {
        let t = &self.telemetry;
        let (lat, lon) = (column(t, Channel::LatDeg), column(t, Channel::LonDeg));
        let (h, hd) = (
            column(t, Channel::ElevationM),
            column(t, Channel::HeadingDeg),
        );
        let (v, i) = (
            column(t, Channel::BatteryVoltageV),
            column(t, Channel::BatteryCurrentA),
        );
        let (p, amb) = (
            column(t, Channel::BatteryPowerW),
            column(t, Channel::AmbientTempC),
        );
        // whole metres (a 1 m logger) as "59.0", like the development set; else centimetres
        let h_decimals = if h.iter().all(|x| x.fract() == 0.0) {
            1
        } else {
            2
        };
        writeln!(w, "{CSV_HEADER}")?;
        for k in 0..t.len() {
            writeln!(
                w,
                "{:.1},{:.7},{:.7},{:.*},{:.1},{:.3},{:.2},{:.3},{:.1},{:.1}",
                t.time_s[k],
                lat[k],
                lon[k],
                h_decimals,
                h[k],
                hd[k],
                t.speed_mps[k],
                v[k],
                i[k],
                p[k],
                amb[k]
            )?;
        }
        Ok(())
    }

    /// The trip as CSV text.
    pub fn to_csv(&self) -> String {
        let mut out = Vec::new();
        // writing to a Vec cannot fail
        let _ = self.write_csv(&mut out);
        String::from_utf8_lossy(&out).into_owned()
    }
}

/// The answer file of a data set (`answers.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Answers {
    /// The hidden effect's name, or `none`.
    pub effect: String,
    /// Its parameters by name (empty for `none`).
    pub params: BTreeMap<String, f64>,
    pub trips: Vec<TripAnswer>,
}

/// The truth of one trip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TripAnswer {
    /// 1-based trip number (`trip_KK.csv`).
    pub trip: usize,
    pub distance_m: f64,
    pub duration_s: f64,
    /// True battery energy over the logged span [J].
    pub energy_j: f64,
    pub ambient_temp_c: f64,
}

/// The answers for trips synthesized with `settings`.
pub fn answers(settings: &SynthSettings, trips: &[SynthTrip]) -> Answers {
    let (effect, params) = match &settings.effect {
        Some(e) => (e.name.clone(), e.params.clone()),
        None => ("none".to_string(), BTreeMap::new()),
    };
    Answers {
        effect,
        params,
        trips: trips
            .iter()
            .enumerate()
            .map(|(k, t)| TripAnswer {
                trip: k + 1,
                distance_m: t.distance_m,
                duration_s: t.duration_s,
                energy_j: t.energy_j,
                ambient_temp_c: t.ambient_temp_c,
            })
            .collect(),
    }
}

/// File name of trip `k` (0-based): `trip_01.csv`, …
pub fn trip_file_name(k: usize) -> String {
    format!("trip_{:02}.csv", k + 1)
}

/// Writes a data set to `dir` (created if needed), each file atomically: `trip_KK.csv`,
/// `vehicle.json` (the nominal vehicle the model is told, flat JSON) and `answers.json`.
/// Returns the paths written, in that order.
pub fn write_dataset(
    dir: &Path,
    ev: &SimpleEv,
    settings: &SynthSettings,
    trips: &[SynthTrip],
) -> Result<Vec<PathBuf>> {
    let mut written = Vec::with_capacity(trips.len() + 2);
    for (k, trip) in trips.iter().enumerate() {
        let path = dir.join(trip_file_name(k));
        crate::io::write_atomic(&path, trip.to_csv().as_bytes())?;
        written.push(path);
    }
    let json = |path: &Path, value: serde_json::Result<String>| -> Result<()> {
        let text = value.map_err(|e| Error::Parse {
            path: path.into(),
            message: e.to_string(),
        })?;
        crate::io::write_atomic(path, format!("{text}\n").as_bytes())
    };
    let path = dir.join("vehicle.json");
    json(&path, serde_json::to_string_pretty(ev))?;
    written.push(path);
    let path = dir.join("answers.json");
    json(
        &path,
        serde_json::to_string_pretty(&answers(settings, trips)),
    )?;
    written.push(path);
    Ok(written)
}

// ---------------------------------------------------------------------------------------------
// Random draws

fn uniform(rng: &mut ChaCha8Rng, span: [f64; 2]) -> f64 {
    span[0] + (span[1] - span[0]) * rng.gen::<f64>()
}

/// Standard normal draw (Box–Muller).
pub(crate) fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.gen::<f64>(); // (0, 1]
    let u2: f64 = rng.gen::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}

fn round_to(x: f64, decimals: i32) -> f64 {
    let f = 10f64.powi(decimals);
    (x * f).round() / f
}

// ---------------------------------------------------------------------------------------------
// Route

/// A route on a grid of [`CELL_M`] cells: node i at s = i·Δs, cell i between nodes i and i+1.
struct Route {
    /// East and north position of each node [m].
    x_m: Vec<f64>,
    y_m: Vec<f64>,
    /// Compass heading of each node [rad].
    psi_rad: Vec<f64>,
    /// Curvature of each cell, dψ/ds [1/m] (positive turning right).
    kappa_1pm: Vec<f64>,
    /// Target speed of each cell [m/s]: min(limit, √(a_lat/|κ|)).
    target_mps: Vec<f64>,
    /// Acceleration and deceleration limits of each cell [m/s²].
    accel_mps2: Vec<f64>,
    decel_mps2: Vec<f64>,
    /// Stops: node index and standing time [s], increasing.
    stops: Vec<(usize, f64)>,
    /// Hills: start [m], length [m], signed height [m], in order.
    hills: Vec<(f64, f64, f64)>,
    base_elevation_m: f64,
}

impl Route {
    /// A random route at least `length_m` long.
    fn generate(rng: &mut ChaCha8Rng, r: &RouteSettings, length_m: f64) -> Route {
        let mut route = Route {
            x_m: vec![0.0],
            y_m: vec![0.0],
            psi_rad: vec![2.0 * PI * rng.gen::<f64>()],
            kappa_1pm: Vec::new(),
            target_mps: Vec::new(),
            accel_mps2: Vec::new(),
            decel_mps2: Vec::new(),
            stops: Vec::new(),
            hills: Vec::new(),
            base_elevation_m: uniform(rng, r.base_elevation_m),
        };
        let limits: Vec<f64> = {
            let lo = (r.speed_limit_kmh[0] / 10.0).ceil() as i64;
            let hi = ((r.speed_limit_kmh[1] / 10.0).floor() as i64).max(lo);
            (lo..=hi).map(|k| 10.0 * k as f64).collect()
        };
        let mut limit_mps = limits[rng.gen_range(0..limits.len())] / 3.6;
        let mut straight = true;
        while (route.kappa_1pm.len() as f64) * CELL_M < length_m {
            let accel = uniform(rng, r.accel_mps2);
            let decel = uniform(rng, r.decel_mps2);
            if straight {
                if rng.gen::<f64>() < r.limit_change_probability {
                    limit_mps = limits[rng.gen_range(0..limits.len())] / 3.6;
                }
                let len = uniform(rng, r.straight_m);
                let cells = ((len / CELL_M).round() as usize).max(1);
                if rng.gen::<f64>() < r.stop_probability && len >= 60.0 {
                    let at =
                        route.kappa_1pm.len() + (cells as f64 * uniform(rng, [0.3, 0.7])) as usize;
                    route.stops.push((at, uniform(rng, r.dwell_s)));
                }
                route.push_cells(cells, 0.0, limit_mps, accel, decel);
            } else {
                let radius = (uniform(rng, [r.radius_m[0].ln(), r.radius_m[1].ln()])).exp();
                let turn = uniform(rng, r.turn_deg).to_radians();
                let sign = if rng.gen::<bool>() { 1.0 } else { -1.0 };
                let cells = ((radius * turn / CELL_M).round() as usize).max(1);
                let target = limit_mps.min((r.lateral_accel_mps2 * radius).sqrt());
                route.push_cells(cells, sign / radius, target, accel, decel);
            }
            straight = !straight;
        }
        // hills and dips along the whole route
        let total = route.kappa_1pm.len() as f64 * CELL_M;
        let mut s = uniform(rng, r.hill_gap_m);
        while s < total {
            let len = uniform(rng, r.hill_length_m);
            // peak grade of a raised cosine of height H over L is π·H/L
            let height = uniform(rng, r.hill_height_m).min(r.max_grade * len / PI);
            let sign = if rng.gen::<bool>() { 1.0 } else { -1.0 };
            route.hills.push((s, len, sign * height));
            s += len + uniform(rng, r.hill_gap_m);
        }
        route
    }

    fn push_cells(&mut self, cells: usize, kappa: f64, target: f64, accel: f64, decel: f64) {
        for _ in 0..cells {
            let i = self.psi_rad.len() - 1;
            let psi0 = self.psi_rad[i];
            let psi1 = psi0 + kappa * CELL_M;
            // exact arc (or straight) step
            let (dx, dy) = if kappa == 0.0 {
                (psi0.sin() * CELL_M, psi0.cos() * CELL_M)
            } else {
                (
                    (psi0.cos() - psi1.cos()) / kappa,
                    (psi1.sin() - psi0.sin()) / kappa,
                )
            };
            self.x_m.push(self.x_m[i] + dx);
            self.y_m.push(self.y_m[i] + dy);
            self.psi_rad.push(psi1);
            self.kappa_1pm.push(kappa);
            self.target_mps.push(target);
            self.accel_mps2.push(accel);
            self.decel_mps2.push(decel);
        }
    }

    fn cell(&self, s_m: f64) -> (usize, f64) {
        let n = self.kappa_1pm.len();
        let u = (s_m / CELL_M).max(0.0);
        let i = (u.floor() as usize).min(n - 1);
        (i, s_m - i as f64 * CELL_M)
    }

    /// Position (east, north) [m], compass heading [rad] and curvature [1/m] at distance s.
    fn pose(&self, s_m: f64) -> (f64, f64, f64, f64) {
        let (i, ds) = self.cell(s_m);
        let f = ds / CELL_M;
        let x = self.x_m[i] + f * (self.x_m[i + 1] - self.x_m[i]);
        let y = self.y_m[i] + f * (self.y_m[i + 1] - self.y_m[i]);
        let k = self.kappa_1pm[i];
        (x, y, self.psi_rad[i] + k * ds, k)
    }

    /// Elevation at distance s [m].
    fn elevation_m(&self, s_m: f64) -> f64 {
        let mut h = self.base_elevation_m;
        for &(start, len, height) in &self.hills {
            if s_m < start {
                break;
            }
            if s_m < start + len {
                h += 0.5 * height * (1.0 - (2.0 * PI * (s_m - start) / len).cos());
            }
        }
        h
    }
}

/// A knot of the driven profile; between knots the acceleration is constant.
#[derive(Debug, Clone, Copy)]
struct Knot {
    t_s: f64,
    s_m: f64,
    v_mps: f64,
}

fn accel_limit(a0: f64, v: f64) -> f64 {
    a0 * (1.0 - ACCEL_FADE * (v / ACCEL_FADE_SPEED_MPS).min(1.0))
}

/// The speed profile up to node `end` (a stop there), as time knots.
fn drive(route: &Route, end: usize) -> Vec<Knot> {
    let mut v: Vec<f64> = (0..=end)
        .map(|i| {
            let a = if i > 0 { route.target_mps[i - 1] } else { 0.0 };
            let b = route.target_mps.get(i).copied().unwrap_or(0.0);
            a.min(b)
        })
        .collect();
    v[0] = 0.0;
    v[end] = 0.0;
    let mut dwell = vec![0.0; end + 1];
    for &(i, d) in &route.stops {
        // a stop at the very end keeps its standing time (the trip may end at a station)
        if i > 0 && i <= end {
            v[i] = 0.0;
            dwell[i] = d;
        }
    }
    for i in 0..end {
        let reach = (v[i] * v[i] + 2.0 * accel_limit(route.accel_mps2[i], v[i]) * CELL_M).sqrt();
        v[i + 1] = v[i + 1].min(reach);
    }
    for i in (0..end).rev() {
        let reach = (v[i + 1] * v[i + 1] + 2.0 * route.decel_mps2[i] * CELL_M).sqrt();
        v[i] = v[i].min(reach);
    }
    let mut knots = Vec::with_capacity(end + 16);
    let mut t = 0.0;
    knots.push(Knot {
        t_s: 0.0,
        s_m: 0.0,
        v_mps: 0.0,
    });
    for i in 0..end {
        if dwell[i] > 0.0 {
            t += dwell[i];
            knots.push(Knot {
                t_s: t,
                s_m: i as f64 * CELL_M,
                v_mps: 0.0,
            });
        }
        let vm = v[i] + v[i + 1];
        if vm <= 1e-9 {
            continue;
        }
        t += 2.0 * CELL_M / vm;
        knots.push(Knot {
            t_s: t,
            s_m: (i + 1) as f64 * CELL_M,
            v_mps: v[i + 1],
        });
    }
    if dwell[end] > 0.0 {
        knots.push(Knot {
            t_s: t + dwell[end],
            s_m: end as f64 * CELL_M,
            v_mps: 0.0,
        });
    }
    knots
}

/// The drive at 10 Hz: the planned speed sampled every [`STEP_S`], smoothed by a Gaussian of
/// σ = `sigma_s` in time (the driver eases into and out of every acceleration instead of
/// switching between full throttle and full braking; the smoothing never raises |a|), with
/// 4σ of standing before and after; and the distance, its trapezoid integral. Returns
/// (distance [m], speed [m/s]) at t = k·[`STEP_S`].
fn smooth_drive(knots: &[Knot], sigma_s: f64) -> (Vec<f64>, Vec<f64>) {
    let t_end = knots.last().map_or(0.0, |k| k.t_s);
    let pad = (4.0 * sigma_s / STEP_S).ceil() as usize;
    let n_plan = (t_end / STEP_S).ceil() as usize + 1;
    let n = n_plan + 2 * pad;
    let mut planned = vec![0.0; n];
    let mut j = 0usize;
    for (k, v) in planned[pad..pad + n_plan].iter_mut().enumerate() {
        let t = (k as f64 * STEP_S).min(t_end);
        while j + 2 < knots.len() && knots[j + 1].t_s <= t {
            j += 1;
        }
        if knots.len() < 2 {
            break;
        }
        let (a, b) = (knots[j], knots[j + 1]);
        let dt = b.t_s - a.t_s;
        *v = if dt > 0.0 {
            let tau = (t - a.t_s).clamp(0.0, dt);
            let acc = (b.v_mps - a.v_mps) / dt;
            // within a cell the acceleration is constant: v² grows linearly in distance,
            // v linearly in time
            (a.v_mps + acc * tau).max(0.0)
        } else {
            a.v_mps
        };
    }
    let speed = if pad == 0 {
        planned
    } else {
        let kernel: Vec<f64> = (0..=2 * pad)
            .map(|i| {
                let u = (i as f64 - pad as f64) * STEP_S / sigma_s;
                (-0.5 * u * u).exp()
            })
            .collect();
        let total: f64 = kernel.iter().sum();
        (0..n)
            .map(|i| {
                let mut acc = 0.0;
                for (m, w) in kernel.iter().enumerate() {
                    if let Some(v) = (i + m).checked_sub(pad).and_then(|x| planned.get(x)) {
                        acc += w * v;
                    }
                }
                acc / total
            })
            .collect()
    };
    let mut dist = Vec::with_capacity(n);
    let mut s = 0.0;
    dist.push(0.0);
    for k in 1..n {
        s += 0.5 * (speed[k - 1] + speed[k]) * STEP_S;
        dist.push(s);
    }
    (dist, speed)
}

// ---------------------------------------------------------------------------------------------
// Synthesis

/// Synthesizes `s.trips` trips of `ev` (the nominal vehicle, with any effects it lists) with
/// the hidden effect of `s`, logged with `s.sensor` trouble. Deterministic in `s.seed`.
pub fn synthesize(ev: &SimpleEv, s: &SynthSettings) -> Result<Vec<SynthTrip>> {
    ev.validate(&ev.name)?;
    s.validate()?;
    let mut model = Model::simple(ev.clone())?;
    if let Some(spec) = &s.effect {
        model = model.with(&[spec.resolve("synth")?])?;
    }
    // case-level draws: stream 0
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    rng.set_stream(0);
    let n = s.trips;
    let mut ambient: Vec<f64> = (0..n)
        .map(|k| {
            let u = (k as f64 + uniform(&mut rng, [0.15, 0.85])) / n as f64;
            round_to(s.ambient_c[0] + u * (s.ambient_c[1] - s.ambient_c[0]), 1)
        })
        .collect();
    ambient.shuffle(&mut rng);
    let durations: Vec<f64> = (0..n).map(|_| uniform(&mut rng, s.duration_s)).collect();
    (0..n)
        .map(|k| synthesize_trip(ev, s, &model, k, ambient[k], durations[k]))
        .collect()
}

fn synthesize_trip(
    ev: &SimpleEv,
    s: &SynthSettings,
    model: &Model,
    k: usize,
    ambient_c: f64,
    target_s: f64,
) -> Result<SynthTrip> {
    let name = trip_file_name(k).trim_end_matches(".csv").to_string();
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    rng.set_stream(2 * k as u64 + 1);
    let top = s.route.speed_limit_kmh[1] / 3.6;
    let route = Route::generate(&mut rng, &s.route, target_s * top + 1_000.0);
    // first pass on the whole route: where is the drive at the target duration?
    let last = route.kappa_1pm.len();
    let knots = drive(&route, last);
    let s_end = knots
        .iter()
        .find(|k| k.t_s >= target_s)
        .map_or(last as f64 * CELL_M, |k| k.s_m);
    let end = ((s_end / CELL_M).round() as usize).clamp(1, last);
    let knots = drive(&route, end);
    let (dist, speed_true) = smooth_drive(&knots, s.route.driver_smoothing_s);
    let rows = ((dist.len() - 1) as f64 * STEP_S).floor() as usize;
    if rows < 3 {
        return Err(Error::Simulation(format!(
            "synth {name}: the route gives a drive of {rows} s, too short to log"
        )));
    }
    let steps_per_row = (1.0 / STEP_S).round() as usize;

    // the twin at 10 Hz, averaged per logger second
    let mut row_power = vec![0.0; rows];
    let mut row_current = vec![0.0; rows];
    let mut row_voltage = vec![0.0; rows];
    let mut row_speed = vec![0.0; rows];
    let mut row_s_mid = vec![0.0; rows];
    let mut energy = 0.0;
    for j in 0..rows {
        let first = j * steps_per_row;
        row_s_mid[j] = dist[first + steps_per_row / 2];
        row_speed[j] = dist[first + steps_per_row] - dist[first];
        for step in first..first + steps_per_row {
            let (s0, s1) = (dist[step], dist[step + 1]);
            let ds = s1 - s0;
            // a steady speed is steady: the rounding noise of the smoothing (~1e-13 m/s²) is no
            // acceleration (effects that read a, such as regen_decel's exp(−α/|a|), see 0)
            let accel = match (speed_true[step + 1] - speed_true[step]) / STEP_S {
                a if a.abs() < 1e-6 => 0.0,
                a => a,
            };
            let (_, _, psi, kappa) = route.pose(0.5 * (s0 + s1));
            let iv = Interval {
                dt_s: STEP_S,
                speed_mps: ds / STEP_S,
                accel_mps2: accel,
                ds_m: ds,
                dh_m: route.elevation_m(s1) - route.elevation_m(s0),
                heading: Heading::compass_rad(psi),
                curvature_1pm: kappa,
                curvature_sq_excess_1pm2: 0.0,
                ambient_c,
                battery_temp_c: ambient_c,
                mass_kg: ev.mass_kg,
                trip_time_s: (step as f64 + 0.5) * STEP_S,
                known_aux_w: 0.0,
            };
            let adj = model.adjust(&iv);
            let p = ev.interval_power(&iv, &adj).powers.battery_w;
            let e = p * STEP_S;
            let r = ev.battery_resistance_ohm + adj.battery_resistance_ohm;
            let ocv = ev.battery_ocv_v;
            let Some(current) = crate::vehicle::simple_ev::ocv_r_current_a(ocv, r, p) else {
                return Err(Error::Simulation(format!(
                    "synth {name}: t = {:.1} s: the pack (OCV {ocv} V, {r:.3} Ω) cannot deliver {p:.0} W",
                    step as f64 * STEP_S
                )));
            };
            energy += e;
            row_power[j] += e; // over one second: mean power = energy
            row_current[j] += current / steps_per_row as f64;
            row_voltage[j] += (ocv - r * current) / steps_per_row as f64;
        }
    }
    let distance = dist[rows * steps_per_row] - dist[0];

    // the logger
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    rng.set_stream(2 * k as u64 + 2);
    let sensor = &s.sensor;
    let (lat0, lon0) = (s.route.origin_deg[0], s.route.origin_deg[1]);
    let cos_lat0 = lat0.to_radians().cos();
    let mut time = Vec::with_capacity(rows);
    let mut speed = Vec::with_capacity(rows);
    let (mut lat, mut lon, mut elev, mut heading) = (
        Vec::with_capacity(rows),
        Vec::with_capacity(rows),
        Vec::with_capacity(rows),
        Vec::with_capacity(rows),
    );
    let (mut volt, mut curr, mut power) = (
        Vec::with_capacity(rows),
        Vec::with_capacity(rows),
        Vec::with_capacity(rows),
    );
    let mut hold_left = 0usize;
    let mut last_elev = f64::NAN;
    for j in 0..rows {
        time.push(j as f64 + 0.5);
        let (x, y, psi, _) = route.pose(row_s_mid[j]);
        lat.push(round_to(lat0 + (y / EARTH_RADIUS_M).to_degrees(), 7));
        lon.push(round_to(
            lon0 + (x / (EARTH_RADIUS_M * cos_lat0)).to_degrees(),
            7,
        ));
        // elevation: noise, resolution, holds
        let mut h = route.elevation_m(row_s_mid[j]) + sensor.elevation_noise_m * normal(&mut rng);
        if sensor.elevation_step_m > 0.0 {
            h = (h / sensor.elevation_step_m).round() * sensor.elevation_step_m;
        }
        if hold_left > 0 {
            hold_left -= 1;
            h = last_elev;
        } else if j > 0 && rng.gen::<f64>() < sensor.hold_probability {
            // frozen rows: the hold lasts from the last fresh value to the catch-up
            let hold = uniform(&mut rng, sensor.hold_length_s).round() as usize;
            hold_left = hold.saturating_sub(2);
            h = last_elev;
        }
        last_elev = round_to(h, 2);
        elev.push(last_elev);
        let mut hd = round_to(psi.to_degrees().rem_euclid(360.0), 1);
        if hd >= 360.0 {
            hd -= 360.0;
        }
        if rng.gen::<f64>() < sensor.heading_reset_fraction {
            hd = 0.0;
        }
        heading.push(hd);
        speed.push(round_to(
            (row_speed[j] + sensor.speed_noise_mps * normal(&mut rng)).max(0.0),
            3,
        ));
        volt.push(round_to(row_voltage[j], 2));
        curr.push(round_to(row_current[j], 3));
        let p = row_power[j] * (1.0 + sensor.power_noise_rel * normal(&mut rng))
            + sensor.power_noise_w * normal(&mut rng);
        power.push(round_to(p, 1));
    }
    let telemetry = Telemetry::new(&name, time, speed)?
        .with_channel(Channel::LatDeg, lat)?
        .with_channel(Channel::LonDeg, lon)?
        .with_channel(Channel::ElevationM, elev)?
        .with_channel(Channel::HeadingDeg, heading)?
        .with_channel(Channel::BatteryVoltageV, volt)?
        .with_channel(Channel::BatteryCurrentA, curr)?
        .with_channel(Channel::BatteryPowerW, power)?
        .with_channel(Channel::AmbientTempC, vec![ambient_c; rows])?;
    Ok(SynthTrip {
        telemetry,
        energy_j: energy,
        distance_m: distance,
        duration_s: rows as f64,
        ambient_temp_c: ambient_c,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::trip::Trip;
    use crate::vehicle::{presets, Vehicle};

    fn minibus() -> SimpleEv {
        match presets::vehicle("minibus-ev").unwrap() {
            Vehicle::SimpleEv(ev) => ev,
            _ => unreachable!(),
        }
    }

    fn short(trips: usize) -> SynthSettings {
        SynthSettings {
            trips,
            duration_s: [400.0, 500.0],
            ..SynthSettings::default()
        }
    }

    #[test]
    fn same_seed_same_logs_other_seed_other_logs() {
        let ev = minibus();
        let a = synthesize(&ev, &short(2)).unwrap();
        let b = synthesize(&ev, &short(2)).unwrap();
        assert_eq!(a, b);
        let c = synthesize(
            &ev,
            &SynthSettings {
                seed: 2,
                ..short(2)
            },
        )
        .unwrap();
        assert_ne!(a[0].telemetry.speed_mps, c[0].telemetry.speed_mps);
        // the sensor draws do not move the route
        let clean = synthesize(
            &ev,
            &SynthSettings {
                sensor: SensorTrouble::none(),
                ..short(2)
            },
        )
        .unwrap();
        assert_eq!(clean[1].energy_j, a[1].energy_j);
        assert_eq!(clean[1].telemetry.lat_deg, a[1].telemetry.lat_deg);
    }

    #[test]
    fn clean_logs_match_the_nominal_model_and_the_truth() {
        let ev = minibus();
        let s = SynthSettings {
            sensor: SensorTrouble::none(),
            ..short(2)
        };
        for t in synthesize(&ev, &s).unwrap() {
            let tel = &t.telemetry;
            assert_eq!(tel.len() as f64, t.duration_s);
            assert!(
                t.duration_s >= 400.0 && t.duration_s < 560.0,
                "{}",
                t.duration_s
            );
            // logged energy (trapezoid of the 1 s means) against the truth
            let model = Model::simple(ev.clone()).unwrap();
            let trip = Trip::from_telemetry(tel, &model, &[]).unwrap();
            let logged: f64 = trip.measured_j.as_ref().unwrap().iter().sum();
            assert!(
                (logged / t.energy_j - 1.0).abs() < 0.005,
                "{logged} vs {}",
                t.energy_j
            );
            let model: f64 = trip.model_j(&model).iter().sum();
            assert!(
                (model / logged - 1.0).abs() < 0.01,
                "model {model} vs logged {logged}"
            );
            assert!((trip.distance_m() / t.distance_m - 1.0).abs() < 0.005);
            // terminal voltage = OCV − R·I
            let v = tel.battery_voltage_v.as_ref().unwrap();
            let i = tel.battery_current_a.as_ref().unwrap();
            for (v, i) in v.iter().zip(i) {
                assert!((v - (ev.battery_ocv_v - ev.battery_resistance_ohm * i)).abs() < 0.01);
            }
            // it stops and moves, turns and climbs
            assert!(tel.speed_mps.iter().filter(|&&v| v == 0.0).count() > 10);
            assert!(tel.speed_mps.iter().any(|&v| v > 10.0));
            let h = tel.elevation_m.as_ref().unwrap();
            let span = h.iter().cloned().fold(f64::MIN, f64::max)
                - h.iter().cloned().fold(f64::MAX, f64::min);
            assert!(span > 8.0, "elevation span {span}");
        }
    }

    #[test]
    fn sensor_trouble_shows() {
        let ev = minibus();
        let t = &synthesize(
            &ev,
            &SynthSettings {
                trips: 1,
                ..SynthSettings::default()
            },
        )
        .unwrap()[0];
        let tel = &t.telemetry;
        let n = tel.len() as f64;
        let zeros = tel
            .heading_deg
            .as_ref()
            .unwrap()
            .iter()
            .filter(|&&h| h == 0.0)
            .count() as f64;
        assert!(
            (0.015..0.05).contains(&(zeros / n)),
            "heading resets {}",
            zeros / n
        );
        assert!(tel
            .elevation_m
            .as_ref()
            .unwrap()
            .iter()
            .all(|h| h.fract() == 0.0));
        let amb = tel.ambient_temp_c.as_ref().unwrap();
        assert!(amb.iter().all(|&a| a == amb[0]));
    }

    #[test]
    fn headings_are_compass_and_cover_every_direction() {
        let ev = minibus();
        let s = SynthSettings {
            sensor: SensorTrouble::none(),
            ..short(4)
        };
        let mut sectors = [0usize; 8];
        let mut curved = 0usize;
        for t in synthesize(&ev, &s).unwrap() {
            let tel = &t.telemetry;
            let (lat, lon) = (tel.lat_deg.as_ref().unwrap(), tel.lon_deg.as_ref().unwrap());
            let hd = tel.heading_deg.as_ref().unwrap();
            let cos0 = lat[0].to_radians().cos();
            for k in 1..tel.len() - 1 {
                let dn = (lat[k + 1] - lat[k - 1]).to_radians() * EARTH_RADIUS_M;
                let de = (lon[k + 1] - lon[k - 1]).to_radians() * EARTH_RADIUS_M * cos0;
                if tel.speed_mps[k] < 5.0 {
                    continue;
                }
                let dh = (hd[k + 1] - hd[k - 1] + 540.0).rem_euclid(360.0) - 180.0;
                if dh.abs() > 5.0 {
                    curved += 1;
                } else if dh.abs() < 0.5 {
                    // on a straight the direction of travel from the positions is the logged
                    // compass heading (0 = north, 90 = east)
                    let from_pos = de.atan2(dn).to_degrees().rem_euclid(360.0);
                    let off = (from_pos - hd[k] + 540.0).rem_euclid(360.0) - 180.0;
                    assert!(
                        off.abs() < 0.5,
                        "row {k}: positions {from_pos:.1}°, heading {:.1}°",
                        hd[k]
                    );
                }
                sectors[((hd[k] + 22.5) / 45.0) as usize % 8] += 1;
            }
        }
        assert!(sectors.iter().all(|&n| n > 20), "{sectors:?}");
        assert!(curved > 100, "{curved} rows in curves");
    }

    #[test]
    fn ambient_is_spread_over_the_range() {
        let ev = minibus();
        let mut amb: Vec<f64> = synthesize(
            &ev,
            &SynthSettings {
                trips: 4,
                duration_s: [60.0, 60.0],
                ..SynthSettings::default()
            },
        )
        .unwrap()
        .iter()
        .map(|t| t.ambient_temp_c)
        .collect();
        amb.sort_by(f64::total_cmp);
        for (k, a) in amb.iter().enumerate() {
            let lo = -5.0 + 8.75 * k as f64;
            assert!(*a >= lo && *a <= lo + 8.75, "{amb:?}");
        }
    }

    #[test]
    fn defaults_resolve_for_every_effect_and_params_override() {
        let ev = minibus();
        for e in crate::effects::REGISTRY
            .iter()
            .filter(|e| e.applies_to(crate::effects::ModelKind::SimpleEv))
        {
            let spec = default_effect(e.name(), &ev).unwrap();
            spec.resolve("t").unwrap();
        }
        let given = BTreeMap::from([("speed_mps".to_string(), 8.0)]);
        let w = effect_with_params("wind", &given, &ev).unwrap();
        assert_eq!(w.params["speed_mps"], 8.0);
        assert_eq!(w.params["from_deg"], 225.0);
        let bad = BTreeMap::from([("speed".to_string(), 8.0)]);
        let e = effect_with_params("wind", &bad, &ev)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown parameter `speed`"), "{e}");
        let e = default_effect("gremlins", &ev).unwrap_err().to_string();
        assert!(e.starts_with("unknown effect `gremlins`"), "{e}");
        let e = effect_with_params("aux", &BTreeMap::from([("extra_w".to_string(), 1e9)]), &ev)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`aux.extra_w` = 1e9"), "{e}");
    }

    #[test]
    fn bad_settings_name_the_key() {
        let ev = minibus();
        let err = |s: SynthSettings| synthesize(&ev, &s).unwrap_err().to_string();
        let e = err(SynthSettings {
            trips: 0,
            ..SynthSettings::default()
        });
        assert_eq!(e, "synth: `trips` = 0: expected 1 to 999 trips");
        let e = err(SynthSettings {
            duration_s: [900.0, 600.0],
            ..SynthSettings::default()
        });
        assert_eq!(
            e,
            "synth: `duration_s[1]` = 600: expected >= duration_s[0] (900)"
        );
        let e = err(SynthSettings {
            duration_s: [10.0, 600.0],
            ..SynthSettings::default()
        });
        assert_eq!(
            e,
            "synth: `duration_s[0]` = 10: expected a finite value in [60, 86400]"
        );
        let mut s = SynthSettings::default();
        s.sensor.hold_probability = 1.5;
        assert_eq!(
            err(s),
            "synth: `sensor.hold_probability` = 1.5: expected a finite value in [0, 1]"
        );
        let mut s = SynthSettings::default();
        s.sensor.speed_noise_mps = -0.1;
        assert_eq!(
            err(s),
            "synth: `sensor.speed_noise_mps` = -0.1: expected a finite value >= 0"
        );
    }

    #[test]
    fn csv_round_trips_through_the_importer() {
        let ev = minibus();
        let t = &synthesize(&ev, &short(1)).unwrap()[0];
        let text = t.to_csv();
        assert!(text.starts_with(CSV_HEADER));
        let (tel, report) =
            Telemetry::from_csv_bytes(Path::new("trip_01.csv"), text.as_bytes(), None).unwrap();
        assert_eq!(report.rows, t.telemetry.len());
        assert_eq!(tel.time_s, t.telemetry.time_s);
        assert_eq!(tel.speed_mps, t.telemetry.speed_mps);
        assert_eq!(tel.battery_power_w, t.telemetry.battery_power_w);
        assert_eq!(tel.elevation_m, t.telemetry.elevation_m);
        assert_eq!(tel.lat_deg, t.telemetry.lat_deg);
    }
}
