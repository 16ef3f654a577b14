//! A logged trip as the energy model sees it: per-interval kinematics, the known loads and the
//! measured battery energy; the model of that energy is [`Model::interval_energy_j`].
//!
//! Interval k runs from sample k to k + 1 (docs/measurement.md):
//! v̄ = (v_k + v_k+1)/2, a = Δv/Δt, Δs = v̄·Δt, Δh from the (corrected) elevation, heading
//! from the positions when logged (immune to heading resets) or the heading channel, and
//! curvature κ = Δψ/Δs smoothed over distance. The measured energy of the
//! interval is the trapezoid of the logged battery power (or V·I; for a SEM car whose logger
//! records the current only, V_model(I)·I). Known auxiliary loads are the logged
//! `*_power_w` channels of the mapping's `[extra]` table (heater, A/C), each the trapezoid
//! mean of the interval.
//!
//! The trip mass is a trip-level parameter ([`TripMass`]): the model's nominal mass, a
//! logged `mass_kg` channel, a value from a trip table, or one fitted with a prior
//! (docs/measurement.md, "Trip-level parameters"). It is kept apart from the global
//! parameters of the vehicle (C_rr, C_dA, efficiencies) that the effects change.

use serde::Serialize;

use crate::effects::{Heading, Interval};
use crate::error::{Error, Result};
use crate::measure::model::Model;
use crate::measure::telemetry::Telemetry;

/// Where the mass of a trip comes from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "source", content = "mass_kg")]
pub enum TripMass {
    /// The vehicle's nominal mass.
    Nominal(f64),
    /// A logged `mass_kg` channel (per sample; the median is given here).
    Logged(f64),
    /// A trip table (`--trip-table`).
    Table(f64),
    /// Fitted per trip with a prior around the nominal mass.
    Fitted(f64),
}

impl TripMass {
    /// The mass [kg].
    pub fn kg(&self) -> f64 {
        match *self {
            TripMass::Nominal(m)
            | TripMass::Logged(m)
            | TripMass::Table(m)
            | TripMass::Fitted(m) => m,
        }
    }
}

/// A trip ready for comparison and diagnosis.
#[derive(Debug, Clone)]
pub struct Trip {
    pub name: String,
    pub intervals: Vec<Interval>,
    /// Start time [s] and distance [m] of each interval.
    pub t_start_s: Vec<f64>,
    pub s_start_m: Vec<f64>,
    /// Measured battery energy of each interval [J] (None when the log has no power).
    pub measured_j: Option<Vec<f64>>,
    /// Whether the measured energy uses the model's voltage (a log with current only).
    pub voltage_from_model: bool,
    /// Mean measured current [A] and voltage [V] of each interval, when logged.
    pub current_a: Option<Vec<f64>>,
    pub voltage_v: Option<Vec<f64>>,
    /// The logged channels used as known auxiliary loads (`*_power_w`).
    pub known_loads: Vec<String>,
    /// The trip's mass and where it comes from.
    pub mass: TripMass,
    /// A replicate of the noise of each interval's two-source κ² [1/m²] (0 with one heading
    /// source; [`crate::measure::curvature::noise_replicate`]), for the errors-in-variables
    /// correction of a fitted cornering drag ([`crate::measure::eiv`]).
    pub curvature_noise_1pm2: Vec<f64>,
}

/// One row of a trip table: the trip's whole mass, or a payload on top of the vehicle's mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TableMass {
    /// The trip's mass [kg] (column `mass_kg`).
    Mass(f64),
    /// Extra mass on top of the vehicle's nominal mass [kg] (column `payload_kg`, e.g. the
    /// "+70 kg" of a dataset's trip notes).
    Payload(f64),
}

impl TableMass {
    /// The trip mass [kg] for a vehicle of nominal mass `nominal_kg`.
    pub fn kg(&self, nominal_kg: f64) -> f64 {
        match *self {
            TableMass::Mass(m) => m,
            TableMass::Payload(p) => nominal_kg + p,
        }
    }
}

/// A trip table: the mass of each trip by trip name (the log's file stem), read from a CSV
/// file with a header `trip,mass_kg` (the vehicle plus that day's driver and payload) or
/// `trip,payload_kg` (the payload on top of the vehicle's mass; a trip not listed carries
/// none). Errors name the file and the 1-based line.
pub fn read_trip_table(
    path: &std::path::Path,
) -> Result<std::collections::BTreeMap<String, TableMass>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Parse {
        path: path.into(),
        message: format!("cannot read the trip table: {e}"),
    })?;
    let bad = |line: usize, message: String| Error::Parse {
        path: path.into(),
        message: format!("line {line}: {message}"),
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let payload = match lines.next() {
        Some((_, h)) if h.split(',').map(str::trim).eq(["trip", "mass_kg"]) => false,
        Some((_, h)) if h.split(',').map(str::trim).eq(["trip", "payload_kg"]) => true,
        Some((i, h)) => {
            return Err(bad(
                i + 1,
                format!("header `{h}`: expected `trip,mass_kg` or `trip,payload_kg`"),
            ))
        }
        None => {
            return Err(bad(
                1,
                "empty file: expected a header `trip,mass_kg` or `trip,payload_kg`".into(),
            ))
        }
    };
    let column = if payload { "payload_kg" } else { "mass_kg" };
    let mut out = std::collections::BTreeMap::new();
    for (i, l) in lines {
        let cells: Vec<&str> = l.split(',').map(str::trim).collect();
        let [trip, mass] = cells[..] else {
            return Err(bad(
                i + 1,
                format!("`{l}`: expected two cells, trip,{column}"),
            ));
        };
        let m: f64 = mass
            .parse()
            .map_err(|_| bad(i + 1, format!("{column} `{mass}` is not a number")))?;
        let row = if payload {
            if !(-1_000.0..=50_000.0).contains(&m) {
                return Err(bad(
                    i + 1,
                    format!("payload_kg = {mass}: expected a payload from -1000 to 50000 kg"),
                ));
            }
            TableMass::Payload(m)
        } else {
            if !(10.0..=100_000.0).contains(&m) {
                return Err(bad(
                    i + 1,
                    format!("mass_kg = {mass}: expected a vehicle mass from 10 to 100000 kg"),
                ));
            }
            TableMass::Mass(m)
        };
        if out.insert(trip.to_string(), row).is_some() {
            return Err(bad(i + 1, format!("trip `{trip}` is listed twice")));
        }
    }
    Ok(out)
}

/// Applies a trip table to the trips: a listed trip takes its mass (a payload on top of the
/// model's nominal mass); every other trip keeps the mass it had. `stem` names the file a
/// trip came from (a log cut into pieces gives several trips of one file).
pub fn apply_trip_table(
    trips: Vec<Trip>,
    stems: &[String],
    table: &std::collections::BTreeMap<String, TableMass>,
    nominal_kg: f64,
) -> Vec<Trip> {
    trips
        .into_iter()
        .zip(stems)
        .map(|(t, stem)| match table.get(stem) {
            Some(row) => t.with_mass(TripMass::Table(row.kg(nominal_kg))),
            None => t,
        })
        .collect()
}

/// A load channel holding one nonzero value in at least this share of its rows is frozen.
pub const FROZEN_SHARE: f64 = 0.9;

/// Whether a logged load channel is frozen: one nonzero value in at least [`FROZEN_SHARE`]
/// of the rows (a heater or a compressor follows its thermostat and the cabin, and its power
/// varies; a channel that repeats its last value does not). The BMW i3 logs show it: in
/// TripA13 `Heating Power CAN` reads 1 480 W in 99 % of the rows while the requested heating
/// power goes from 0 to 7 kW and the battery power follows; in the winter trips, whose heater
/// is real, the most frequent value holds 9–16 % of the rows. Returns the value [W] and its
/// share. Judges the channel's own values only; nothing is fitted.
pub fn frozen_load(values: &[f64]) -> Option<(f64, f64)> {
    let mut sorted: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if sorted.len() < 2 {
        return None;
    }
    sorted.sort_by(f64::total_cmp);
    let (mut best, mut best_n, mut run) = (sorted[0], 1usize, 1usize);
    for k in 1..sorted.len() {
        run = if sorted[k] == sorted[k - 1] {
            run + 1
        } else {
            1
        };
        if run > best_n {
            (best, best_n) = (sorted[k], run);
        }
    }
    let share = best_n as f64 / sorted.len() as f64;
    (best > 0.0 && share >= FROZEN_SHARE).then_some((best, share))
}

/// The logged loads that can be used for a trip, and a data issue for each that cannot: a
/// frozen channel ([`frozen_load`]) is left out on its own; then, when the others together
/// still draw more than the battery while standing ([`implausible_known_loads`]), none is
/// used (the check cannot tell which of them is wrong).
pub fn usable_known_loads(tel: &Telemetry, known_loads: &[String]) -> (Vec<String>, Vec<String>) {
    let mut issues = Vec::new();
    let mut kept = Vec::new();
    for name in known_loads {
        match tel.extra.get(name).and_then(|c| frozen_load(c)) {
            Some((w, share)) => issues.push(format!(
                "the logged load `{name}` holds {w:.0} W in {:.0} % of the rows: the channel is frozen (a real load follows its thermostat), so it is not used for this trip and what that load drew is unknown",
                100.0 * share
            )),
            None => kept.push(name.clone()),
        }
    }
    if let Some(msg) = implausible_known_loads(tel, &kept) {
        issues.push(msg);
        kept.clear();
    }
    (kept, issues)
}

/// Standing rows (below this speed [m/s]) judge whether logged loads are plausible.
const STANDING_MPS: f64 = 0.3;
/// Least standing time [s] for that judgement.
const MIN_STANDING_S: f64 = 20.0;

/// Whether the logged auxiliary loads can be true: a load is fed by the battery, so while the
/// vehicle stands (no traction, no regeneration) the loads together cannot draw more than the
/// battery delivers. When they do, over at least [`MIN_STANDING_S`] of standing, a channel
/// is stuck or mis-scaled (the BMW i3 dataset's authors warn that its summer `Heating Power
/// CAN` can be stuck): the sentence says so, and the loads are not used for that trip. This
/// judges the log's own channels against each other; nothing is fitted to the energy.
pub fn implausible_known_loads(tel: &Telemetry, known_loads: &[String]) -> Option<String> {
    let power = tel.terminal_power_w()?;
    let loads: Vec<&Vec<f64>> = known_loads
        .iter()
        .filter_map(|name| tel.extra.get(name))
        .collect();
    if loads.is_empty() {
        return None;
    }
    let (mut t, mut e_batt, mut e_loads) = (0.0, 0.0, 0.0);
    for k in 0..tel.len().saturating_sub(1) {
        if tel.speed_mps[k].max(tel.speed_mps[k + 1]) >= STANDING_MPS {
            continue;
        }
        let dt = tel.time_s[k + 1] - tel.time_s[k];
        t += dt;
        e_batt += 0.5 * (power[k] + power[k + 1]) * dt;
        e_loads += loads
            .iter()
            .map(|c| 0.5 * (c[k].max(0.0) + c[k + 1].max(0.0)))
            .sum::<f64>()
            * dt;
    }
    (t >= MIN_STANDING_S && e_loads > e_batt).then(|| {
        format!(
            "the logged loads ({}) draw {:.0} W on average over {t:.0} s of standing, more than the {:.0} W the battery delivers then: a channel is stuck or mis-scaled, so no logged load is used for this trip",
            known_loads.join(", "),
            e_loads / t,
            e_batt / t
        )
    })
}

/// Whether an extra channel is an auxiliary load: its name ends in `_power_w`.
pub fn is_known_load(name: &str) -> bool {
    name.ends_with("_power_w")
}

impl Trip {
    /// Builds the intervals of a (corrected) log for `model` (its nominal mass unless the
    /// log has a `mass_kg` channel), with every `*_power_w` extra channel in `known_loads`
    /// as a known auxiliary load.
    pub fn from_telemetry(tel: &Telemetry, model: &Model, known_loads: &[String]) -> Result<Trip> {
        let n = tel.time_s.len();
        if n < 3 {
            return Err(Error::Simulation(format!(
                "trip `{}` has {n} rows: too short to compare",
                tel.name
            )));
        }
        let elev = tel.elevation_m.clone().unwrap_or_else(|| vec![0.0; n]);
        let mean = |c: &[f64], k: usize| 0.5 * (c[k] + c[k + 1]);
        let loads: Vec<&Vec<f64>> = known_loads
            .iter()
            .filter_map(|name| tel.extra.get(name))
            .collect();
        let battery_temp = tel.extra.get("battery_temp_c");
        let mass = match crate::measure::corrections::trip_mass_kg(tel) {
            Some(m) => TripMass::Logged(m),
            None => TripMass::Nominal(model.mass_kg()),
        };
        let mut intervals = Vec::with_capacity(n - 1);
        let (mut t_start, mut s_start) = (Vec::with_capacity(n - 1), Vec::with_capacity(n - 1));
        let mut s = 0.0;
        for k in 0..n - 1 {
            let dt = tel.time_s[k + 1] - tel.time_s[k];
            let mut iv = Interval::from_speeds(
                dt,
                tel.speed_mps[k],
                tel.speed_mps[k + 1],
                elev[k + 1] - elev[k],
                tel.mass_kg.as_ref().map_or(mass.kg(), |m| mean(m, k)),
            );
            iv.ambient_c = tel.ambient_temp_c.as_ref().map_or(20.0, |t| mean(t, k));
            iv.battery_temp_c = battery_temp.map_or(iv.ambient_c, |t| mean(t, k));
            iv.known_aux_w = loads.iter().map(|c| mean(c, k).max(0.0)).sum();
            iv.trip_time_s = tel.time_s[k] + 0.5 * dt - tel.time_s[0];
            intervals.push(iv);
            t_start.push(tel.time_s[k]);
            s_start.push(s);
            s += iv.ds_m;
        }
        let ds: Vec<f64> = intervals.iter().map(|iv| iv.ds_m).collect();
        let v: Vec<f64> = intervals.iter().map(|iv| iv.speed_mps).collect();
        let path = crate::measure::curvature::path_curvature(tel, &ds, &v);
        for (k, iv) in intervals.iter_mut().enumerate() {
            iv.heading = Heading::compass_rad(path.heading_mid_rad[k]);
            iv.curvature_1pm = path.curvature_1pm[k];
            iv.curvature_sq_excess_1pm2 = path.sq_excess_1pm2[k];
        }
        let mean_pair =
            |c: &Option<Vec<f64>>| c.as_ref().map(|v| (0..n - 1).map(|k| mean(v, k)).collect());
        let current: Option<Vec<f64>> = mean_pair(&tel.battery_current_a);
        let voltage: Option<Vec<f64>> = mean_pair(&tel.battery_voltage_v);
        let (measured, voltage_from_model) = match (tel.terminal_power_w(), &tel.battery_current_a)
        {
            (Some(p), _) => (
                Some(
                    (0..n - 1)
                        .map(|k| mean(&p, k) * intervals[k].dt_s)
                        .collect(),
                ),
                false,
            ),
            (None, Some(i)) if model.scores_current_only() => {
                let e = (0..n - 1)
                    .map(|k| {
                        let iv = &intervals[k];
                        let p = |j: usize| model.terminal_voltage_v(iv, i[j]) * i[j];
                        0.5 * (p(k) + p(k + 1)) * iv.dt_s
                    })
                    .collect();
                (Some(e), true)
            }
            _ => (None, false),
        };
        Ok(Trip {
            name: tel.name.clone(),
            intervals,
            t_start_s: t_start,
            s_start_m: s_start,
            measured_j: measured,
            voltage_from_model,
            current_a: current,
            voltage_v: voltage,
            known_loads: known_loads
                .iter()
                .filter(|n| tel.extra.contains_key(*n))
                .cloned()
                .collect(),
            mass,
            curvature_noise_1pm2: path.noise_replicate_1pm2,
        })
    }

    /// The trip with a mass of its own (a trip table, a fitted payload) for every interval.
    pub fn with_mass(mut self, mass: TripMass) -> Trip {
        for iv in &mut self.intervals {
            iv.mass_kg = mass.kg();
        }
        self.mass = mass;
        self
    }

    /// Duration [s].
    pub fn duration_s(&self) -> f64 {
        self.intervals.iter().map(|i| i.dt_s).sum()
    }

    /// Distance [m].
    pub fn distance_m(&self) -> f64 {
        self.intervals.iter().map(|i| i.ds_m).sum()
    }

    /// Model energy of every interval [J].
    pub fn model_j(&self, model: &Model) -> Vec<f64> {
        model.interval_energies_j(&self.intervals)
    }

    /// Model terminal voltage of every interval at the measured current [V].
    pub fn model_voltage_v(&self, model: &Model) -> Option<Vec<f64>> {
        let current = self.current_a.as_ref()?;
        Some(
            self.intervals
                .iter()
                .zip(current)
                .map(|(iv, &i)| model.terminal_voltage_v(iv, i))
                .collect(),
        )
    }

    /// First differences of the terminal-voltage residual, (V_meas − V_model)_k+1 − (…)_k.
    /// Differencing removes the slow drift of the open-circuit voltage with SoC (which the
    /// constant-OCV model lacks), leaving −ΔR·ΔI: the resistance shows in how the voltage
    /// follows changes of current.
    pub fn voltage_residual_steps(&self, model: &Model) -> Option<Vec<f64>> {
        if self.voltage_from_model {
            return None;
        }
        let v = self.voltage_v.as_ref()?;
        let m = self.model_voltage_v(model)?;
        let r: Vec<f64> = v.iter().zip(&m).map(|(a, b)| a - b).collect();
        Some(r.windows(2).map(|w| w[1] - w[0]).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::{presets, Vehicle};

    /// The energy model of a simple-EV preset.
    fn model(preset: &str) -> Model {
        let Vehicle::SimpleEv(ev) = presets::vehicle(preset).unwrap() else {
            unreachable!("{preset} is a simple EV")
        };
        Model::simple(ev).unwrap()
    }

    #[test]
    fn a_trip_table_is_read_and_bad_rows_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("trips.csv");
        std::fs::write(&p, "trip,mass_kg\nTripA01,1365\nTripB02, 1455.5\n").unwrap();
        let t = read_trip_table(&p).unwrap();
        assert_eq!(t["TripA01"], TableMass::Mass(1365.0));
        assert_eq!(t["TripB02"], TableMass::Mass(1455.5));
        for (text, expected) in [
            (
                "trip,mass\nA,1\n",
                "line 1: header `trip,mass`: expected `trip,mass_kg` or `trip,payload_kg`",
            ),
            (
                "trip,payload_kg\nA,-5000\n",
                "line 2: payload_kg = -5000: expected a payload from -1000 to 50000 kg",
            ),
            (
                "trip,mass_kg\nA,heavy\n",
                "line 2: mass_kg `heavy` is not a number",
            ),
            (
                "trip,mass_kg\nA,1e9\n",
                "line 2: mass_kg = 1e9: expected a vehicle mass from 10 to 100000 kg",
            ),
            (
                "trip,mass_kg\nA,1300\nA,1400\n",
                "line 3: trip `A` is listed twice",
            ),
        ] {
            std::fs::write(&p, text).unwrap();
            let e = read_trip_table(&p).unwrap_err().to_string();
            assert_eq!(e, format!("{}: {expected}", p.display()));
        }
        // the trip's intervals take the table's mass
        let model = model("minibus-ev");
        let tel = Telemetry::new("A", vec![0.0, 1.0, 2.0, 3.0], vec![1.0, 2.0, 3.0, 3.0]).unwrap();
        let trip = Trip::from_telemetry(&tel, &model, &[])
            .unwrap()
            .with_mass(TripMass::Table(3000.0));
        assert!(trip.intervals.iter().all(|iv| iv.mass_kg == 3000.0));
        assert_eq!(trip.mass, TripMass::Table(3000.0));
    }

    #[test]
    fn a_payload_goes_to_its_own_trip_only() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("payload.csv");
        std::fs::write(&p, "trip,payload_kg\nB25,70\n").unwrap();
        let table = read_trip_table(&p).unwrap();
        assert_eq!(table["B25"], TableMass::Payload(70.0));
        let model = model("bmw-i3");
        let m0 = model.mass_kg();
        let trip = |name: &str| {
            let tel =
                Telemetry::new(name, vec![0.0, 1.0, 2.0, 3.0], vec![1.0, 2.0, 3.0, 3.0]).unwrap();
            Trip::from_telemetry(&tel, &model, &[]).unwrap()
        };
        let stems: Vec<String> = ["B26", "B25", "B25"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let trips = vec![trip("B26"), trip("B25-1"), trip("B25-2")];
        let e0: Vec<f64> = trips
            .iter()
            .map(|t| t.model_j(&model).iter().sum())
            .collect();
        let trips = apply_trip_table(trips, &stems, &table, m0);
        assert_eq!(trips[0].mass, TripMass::Nominal(m0));
        assert!(trips[0].intervals.iter().all(|iv| iv.mass_kg == m0));
        for t in &trips[1..] {
            assert_eq!(t.mass, TripMass::Table(m0 + 70.0));
            assert!(t.intervals.iter().all(|iv| iv.mass_kg == m0 + 70.0));
        }
        // the heavier trips need more energy to accelerate; the other one is unchanged
        let e1: Vec<f64> = trips
            .iter()
            .map(|t| t.model_j(&model).iter().sum())
            .collect();
        assert_eq!(e1[0], e0[0]);
        assert!(e1[1] > e0[1] && e1[2] > e0[2], "{e0:?} {e1:?}");
    }

    /// On the 16 BMW i3 trips of ../shared (skipped when absent): exactly the four summer
    /// trips whose heater channel reads more than the battery delivers while standing.
    #[test]
    fn the_stuck_i3_heater_channels_are_flagged_and_no_other() {
        let root =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/real/bmw-i3");
        if !root.is_dir() {
            eprintln!(
                "skipped: {} not found (real BMW i3 logs absent)",
                root.display()
            );
            return;
        }
        let mapping = crate::measure::telemetry::Mapping::builtin("bmw-i3").unwrap();
        let mut files: Vec<_> = std::fs::read_dir(&root)
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.extension().is_some_and(|x| x == "csv")
                    && p.file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with("Trip"))
            })
            .collect();
        files.sort();
        assert_eq!(files.len(), 16, "{files:?}");
        let mut flagged = Vec::new();
        for path in &files {
            let (tel, _) = Telemetry::from_csv(path, Some(&mapping)).unwrap();
            let (tel, _) = crate::measure::corrections::apply(
                &tel,
                &crate::measure::corrections::Corrections::default(),
            )
            .unwrap();
            let known: Vec<String> = tel
                .extra
                .keys()
                .filter(|k| is_known_load(k))
                .cloned()
                .collect();
            let (kept, issues) = usable_known_loads(&tel, &known);
            if !issues.is_empty() {
                flagged.push(format!("{} {}", tel.name, kept.join("+")));
            }
        }
        // a frozen heating channel in A03, A05 and A13 (their A/C channel is kept); in A08
        // the two together exceed the standing battery power, and neither is frozen
        assert_eq!(
            flagged,
            [
                "TripA03 aircon_power_w",
                "TripA05 aircon_power_w",
                "TripA08 ",
                "TripA13 aircon_power_w"
            ]
        );
    }

    #[test]
    fn a_frozen_load_channel_is_left_out_and_the_others_kept() {
        let n = 200;
        let t: Vec<f64> = (0..n).map(|k| k as f64).collect();
        let mut tel = Telemetry::new("A13", t, vec![5.0; n]).unwrap();
        tel.battery_power_w = Some(vec![8_000.0; n]);
        // 1 480 W in 95 % of the rows, a few other readings: frozen
        let heat: Vec<f64> = (0..n)
            .map(|k| if k % 20 == 0 { 1_615.0 } else { 1_480.0 })
            .collect();
        let ac: Vec<f64> = (0..n).map(|k| 200.0 + (k % 7) as f64 * 20.0).collect();
        assert_eq!(frozen_load(&heat), Some((1_480.0, 0.95)));
        assert_eq!(frozen_load(&ac), None);
        // a channel that reads 0 (a heater that is off) is not frozen, nor one at 85 %
        assert_eq!(frozen_load(&vec![0.0; n]), None);
        let mostly: Vec<f64> = (0..n)
            .map(|k| if k % 7 == 0 { 900.0 } else { 1_000.0 })
            .collect();
        assert_eq!(frozen_load(&mostly), None);
        tel.extra.insert("heating_power_w".into(), heat);
        tel.extra.insert("aircon_power_w".into(), ac);
        let names = vec!["aircon_power_w".to_string(), "heating_power_w".to_string()];
        let (kept, issues) = usable_known_loads(&tel, &names);
        assert_eq!(kept, vec!["aircon_power_w".to_string()]);
        assert_eq!(issues.len(), 1, "{issues:?}");
        assert!(
            issues[0].contains("`heating_power_w` holds 1480 W in 95 % of the rows"),
            "{issues:?}"
        );
    }

    #[test]
    fn logged_loads_above_the_standing_battery_power_are_flagged() {
        // 60 s standing, then 60 s driving; the battery delivers 1 200 W while standing
        let n = 121;
        let t: Vec<f64> = (0..n).map(|k| k as f64).collect();
        let v: Vec<f64> = t
            .iter()
            .map(|&t| if t <= 60.0 { 0.0 } else { 10.0 })
            .collect();
        let mut tel = Telemetry::new("A05", t, v).unwrap();
        tel.battery_power_w = Some(vec![1_200.0; n]);
        let names = vec!["aircon_power_w".to_string(), "heating_power_w".to_string()];
        let check = |heat_w: f64, ac_w: f64| {
            let mut tel = tel.clone();
            tel.extra.insert("heating_power_w".into(), vec![heat_w; n]);
            tel.extra.insert("aircon_power_w".into(), vec![ac_w; n]);
            implausible_known_loads(&tel, &names)
        };
        // 800 + 300 W can be fed by 1 200 W; 1 600 + 300 W (a stuck heater channel) cannot
        assert_eq!(check(800.0, 300.0), None);
        let msg = check(1_600.0, 300.0).unwrap();
        assert!(
            msg.contains("1900 W on average over 60 s of standing, more than the 1200 W"),
            "{msg}"
        );
        // no standing time, no judgement
        let mut moving = tel.clone();
        moving.speed_mps = vec![10.0; n];
        moving
            .extra
            .insert("heating_power_w".into(), vec![5_000.0; n]);
        assert_eq!(implausible_known_loads(&moving, &names), None);
    }

    #[test]
    fn a_logged_auxiliary_load_is_added_to_the_model_power() {
        let model = model("minibus-ev");
        let n = 121;
        let t: Vec<f64> = (0..n).map(|k| k as f64).collect();
        let v: Vec<f64> = t.iter().map(|t| 8.0 + 2.0 * (t / 9.0).sin()).collect();
        let mut tel = Telemetry::new("loads", t, v).unwrap();
        tel.battery_power_w = Some(vec![20_000.0; n]);
        tel.extra.insert("heating_power_w".into(), vec![1_800.0; n]);
        tel.extra.insert("aircon_power_w".into(), vec![-5.0; n]); // a sensor offset: not a load
        tel.extra.insert("motor_torque_nm".into(), vec![90.0; n]); // not a power channel
        let names: Vec<String> = tel
            .extra
            .keys()
            .filter(|k| is_known_load(k))
            .cloned()
            .collect();
        assert_eq!(names, vec!["aircon_power_w", "heating_power_w"]);
        let with = Trip::from_telemetry(&tel, &model, &names).unwrap();
        let without = Trip::from_telemetry(&tel, &model, &[]).unwrap();
        assert_eq!(with.known_loads, names);
        let e = |t: &Trip| t.model_j(&model).iter().sum::<f64>();
        // 1 800 W for 120 s; the negative A/C reading is clipped at 0
        assert!((e(&with) - e(&without) - 1_800.0 * 120.0).abs() < 1e-6);
        assert_eq!(with.measured_j, without.measured_j);
    }
}
