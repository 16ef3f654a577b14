//! Telemetry import: a CSV schema with the unit in every header, and a TOML column mapping
//! that reads foreign logs without editing them.
//!
//! The schema, the mapping keys and the import report are described in the module docs of
//! [`crate::measure`]. In short: [`Telemetry::from_csv`] decodes the file (UTF-8 or Latin-1),
//! finds the header, resolves every mapped column by name (trimmed, with an occurrence for
//! repeated names) or position, parses each cell (decimal point or comma), applies
//! `value · scale + offset`, converts the time column to seconds, and then checks the time
//! axis: duplicate stamps and single out-of-order stamps are dropped, time resets are spliced
//! (later stamps shifted so that time keeps increasing by the median step), and gaps longer
//! than `gap_factor` × the median step, implausible speed jumps and stretches of straight-line
//! fill are reported. Every such event is an [`ImportIssue`] naming the line of the file and
//! the time; nothing is changed silently.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::sim::SpeedTrace;

/// Summary of the canonical schema, used in error messages.
pub const SCHEMA: &str = "time_s and speed_mps or speed_kmh [, distance_m, lat_deg, lon_deg, \
elevation_m, heading_deg, throttle, battery_voltage_v, battery_current_a, battery_power_w, soc, \
ambient_temp_c, mass_kg]";

/// Highest speed a log may hold [m/s] (540 km/h; docs/guide.md, "Limits").
pub const MAX_SPEED_MPS: f64 = 150.0;

/// Highest |time stamp| after unit conversion [s] (years of Unix time; docs/guide.md, "Limits").
pub const MAX_ABS_TIME_S: f64 = 1e11;

/// Longest log [s] (30 days; docs/guide.md, "Limits").
pub const MAX_DURATION_S: f64 = 30.0 * 86_400.0;

/// The optional channels of the schema (time and speed are always present).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// Travelled distance [m], as logged (odometer or GPS).
    DistanceM,
    /// Latitude [°].
    LatDeg,
    /// Longitude [°].
    LonDeg,
    /// Elevation [m].
    ElevationM,
    /// Compass heading [°], 0 = north, 90 = east, in [0, 360).
    HeadingDeg,
    /// Throttle command, 0–1.
    Throttle,
    /// Battery terminal voltage [V].
    BatteryVoltageV,
    /// Battery current [A], positive when discharging.
    BatteryCurrentA,
    /// Battery terminal power [W], positive when discharging.
    BatteryPowerW,
    /// State of charge, 0–1.
    Soc,
    /// Ambient temperature [°C].
    AmbientTempC,
    /// Vehicle mass including payload [kg].
    MassKg,
}

impl Channel {
    /// Every optional channel, in schema order.
    pub const ALL: [Channel; 12] = [
        Channel::DistanceM,
        Channel::LatDeg,
        Channel::LonDeg,
        Channel::ElevationM,
        Channel::HeadingDeg,
        Channel::Throttle,
        Channel::BatteryVoltageV,
        Channel::BatteryCurrentA,
        Channel::BatteryPowerW,
        Channel::Soc,
        Channel::AmbientTempC,
        Channel::MassKg,
    ];

    /// The schema (CSV header) name, e.g. `battery_current_a`.
    pub fn name(self) -> &'static str {
        match self {
            Channel::DistanceM => "distance_m",
            Channel::LatDeg => "lat_deg",
            Channel::LonDeg => "lon_deg",
            Channel::ElevationM => "elevation_m",
            Channel::HeadingDeg => "heading_deg",
            Channel::Throttle => "throttle",
            Channel::BatteryVoltageV => "battery_voltage_v",
            Channel::BatteryCurrentA => "battery_current_a",
            Channel::BatteryPowerW => "battery_power_w",
            Channel::Soc => "soc",
            Channel::AmbientTempC => "ambient_temp_c",
            Channel::MassKg => "mass_kg",
        }
    }

    /// The unit of the imported values.
    pub fn unit(self) -> &'static str {
        match self {
            Channel::DistanceM | Channel::ElevationM => "m",
            Channel::LatDeg | Channel::LonDeg | Channel::HeadingDeg => "°",
            Channel::Throttle | Channel::Soc => "1",
            Channel::BatteryVoltageV => "V",
            Channel::BatteryCurrentA => "A",
            Channel::BatteryPowerW => "W",
            Channel::AmbientTempC => "°C",
            Channel::MassKg => "kg",
        }
    }

    /// The physical range of imported values (after scale, offset and percent detection),
    /// and what the channel holds (docs/guide.md, "Limits"). A value outside it is an error
    /// naming the line: it is a wrong scale or a broken cell, not data.
    pub fn range(self) -> (f64, f64, &'static str) {
        match self {
            Channel::DistanceM => (-1e8, 1e8, "a travelled distance [m]"),
            Channel::LatDeg => (-90.0, 90.0, "a latitude [°]"),
            Channel::LonDeg => (-180.0, 360.0, "a longitude [°]"),
            Channel::ElevationM => (-500.0, 9000.0, "an elevation above sea level [m]"),
            Channel::HeadingDeg => (-1e6, 1e6, "a heading [°]"),
            Channel::Throttle => (-0.5, 1.5, "a throttle fraction (0–1, or percent)"),
            Channel::BatteryVoltageV => (-1.0, 2000.0, "a battery voltage [V]"),
            Channel::BatteryCurrentA => (-5000.0, 5000.0, "a battery current [A]"),
            Channel::BatteryPowerW => (-2e6, 2e6, "a battery power [W]"),
            Channel::Soc => (-0.5, 1.5, "a state of charge (0–1, or percent)"),
            Channel::AmbientTempC => (-60.0, 70.0, "an ambient temperature [°C]"),
            Channel::MassKg => (1.0, 100_000.0, "a vehicle mass [kg]"),
        }
    }

    /// The channel with schema name `name`, if any.
    pub fn from_name(name: &str) -> Option<Channel> {
        Channel::ALL.into_iter().find(|c| c.name() == name)
    }
}

impl fmt::Display for Channel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An imported log in schema units: time [s] strictly increasing, speed [m/s] ≥ 0, and one
/// optional vector per logged channel, all of the same length.
#[derive(Debug, Clone, PartialEq)]
pub struct Telemetry {
    /// Name (the file stem on import).
    pub name: String,
    /// Time [s], strictly increasing.
    pub time_s: Vec<f64>,
    /// Speed [m/s], ≥ 0.
    pub speed_mps: Vec<f64>,
    /// Logged travelled distance [m].
    pub distance_m: Option<Vec<f64>>,
    /// Latitude [°].
    pub lat_deg: Option<Vec<f64>>,
    /// Longitude [°].
    pub lon_deg: Option<Vec<f64>>,
    /// Elevation [m].
    pub elevation_m: Option<Vec<f64>>,
    /// Compass heading [°] in [0, 360).
    pub heading_deg: Option<Vec<f64>>,
    /// Throttle command, 0–1 (a percent column is divided by 100 on import).
    pub throttle: Option<Vec<f64>>,
    /// Battery terminal voltage [V].
    pub battery_voltage_v: Option<Vec<f64>>,
    /// Battery current [A], positive when discharging.
    pub battery_current_a: Option<Vec<f64>>,
    /// Battery terminal power [W], positive when discharging.
    pub battery_power_w: Option<Vec<f64>>,
    /// State of charge, 0–1 (a percent column is divided by 100 on import).
    pub soc: Option<Vec<f64>>,
    /// Ambient temperature [°C].
    pub ambient_temp_c: Option<Vec<f64>>,
    /// Vehicle mass [kg].
    pub mass_kg: Option<Vec<f64>>,
    /// Further columns named in the mapping's `[extra]` table (not part of the schema, e.g.
    /// `heating_power_w`), scaled but otherwise as logged.
    pub extra: BTreeMap<String, Vec<f64>>,
    /// 1-based line of the source file for each row (empty for telemetry built in memory).
    pub source_line: Vec<usize>,
    /// The file the log was read from (None for telemetry built in memory), for errors.
    pub source_path: Option<PathBuf>,
    /// Rows whose speed is not a measurement (a placeholder the logger writes without a GPS
    /// fix, [`IssueKind::PlaceholderSpeed`]); empty when every speed is measured. Such rows are
    /// never scored: [`Telemetry::measured_pieces`] cuts them out.
    pub unmeasured_speed: Vec<bool>,
}

impl Telemetry {
    /// Whether the speed of row `k` is not a measurement.
    pub fn speed_unmeasured(&self, k: usize) -> bool {
        self.unmeasured_speed.get(k).copied().unwrap_or(false)
    }

    /// The log cut at every run of rows whose speed is not measured and before every row of
    /// `breaks` (e.g. the rows after the gaps the import reported, [`IssueKind::Gap`]): the
    /// pieces of at least 3 rows, each a telemetry of its own named `name [t0–t1 s]` (the log
    /// itself, whole, when there is nothing to cut).
    pub fn measured_pieces(&self, breaks: &[usize]) -> Vec<Telemetry> {
        if !self.unmeasured_speed.iter().any(|&u| u) && breaks.iter().all(|&b| b == 0) {
            return vec![self.clone()];
        }
        let n = self.len();
        let mut out = Vec::new();
        let mut start = None;
        for k in 0..=n {
            let measured = k < n && !self.speed_unmeasured(k);
            let cut = start.is_some() && breaks.contains(&k);
            if cut {
                let a = start.unwrap_or(k);
                if k - a >= 3 {
                    let mut piece = self.slice(a..k);
                    piece.name = format!(
                        "{} [{:.0}–{:.0} s]",
                        self.name,
                        self.time_s[a],
                        self.time_s[k - 1]
                    );
                    out.push(piece);
                }
                start = None;
            }
            match (measured, start) {
                (true, None) => start = Some(k),
                (false, Some(a)) => {
                    if k - a >= 3 {
                        let mut piece = self.slice(a..k);
                        piece.name = format!(
                            "{} [{:.0}–{:.0} s]",
                            self.name,
                            self.time_s[a],
                            self.time_s[k - 1]
                        );
                        out.push(piece);
                    }
                    start = None;
                }
                _ => {}
            }
        }
        out
    }

    /// Telemetry with only time and speed; checks lengths, finiteness, increasing time and
    /// speed ≥ 0.
    pub fn new(name: &str, time_s: Vec<f64>, speed_mps: Vec<f64>) -> Result<Self> {
        let tel = Telemetry {
            name: name.into(),
            time_s,
            speed_mps,
            distance_m: None,
            lat_deg: None,
            lon_deg: None,
            elevation_m: None,
            heading_deg: None,
            throttle: None,
            battery_voltage_v: None,
            battery_current_a: None,
            battery_power_w: None,
            soc: None,
            ambient_temp_c: None,
            mass_kg: None,
            extra: BTreeMap::new(),
            source_line: Vec::new(),
            source_path: None,
            unmeasured_speed: Vec::new(),
        };
        tel.validate()?;
        Ok(tel)
    }

    /// Checks the invariants: finite, strictly increasing time; finite speed ≥ 0; every channel
    /// and extra column as long as the time axis.
    pub fn validate(&self) -> Result<()> {
        let context = self.context();
        let n = self.time_s.len();
        let table = |message: String| Error::InvalidTable {
            context: context.clone(),
            message,
        };
        if self.speed_mps.len() != n {
            return Err(table(format!(
                "time_s has {n} values but speed_mps has {}",
                self.speed_mps.len()
            )));
        }
        for i in 0..n {
            let t = self.time_s[i];
            if !t.is_finite() || (i > 0 && t <= self.time_s[i - 1]) {
                return Err(table(format!(
                    "{}: time_s = {}: expected finite, strictly increasing times",
                    self.row_label(i),
                    crate::error::short_number(t)
                )));
            }
            let v = self.speed_mps[i];
            if !v.is_finite() || !(0.0..=MAX_SPEED_MPS).contains(&v) {
                return Err(table(format!(
                    "{}: speed_mps = {}: expected a finite speed in [0, {MAX_SPEED_MPS}] m/s",
                    self.row_label(i),
                    crate::error::short_number(v)
                )));
            }
        }
        let lengths = Channel::ALL
            .iter()
            .filter_map(|&c| self.channel(c).map(|v| (c.name().to_string(), v.len())))
            .chain(self.extra.iter().map(|(k, v)| (k.clone(), v.len())));
        for (name, len) in lengths {
            if len != n {
                return Err(table(format!(
                    "channel {name} has {len} values, expected {n} (one per time stamp)"
                )));
            }
        }
        Ok(())
    }

    /// "x.csv" when read from a file, else "telemetry `name`": what errors name.
    pub fn context(&self) -> String {
        match &self.source_path {
            Some(p) => p.display().to_string(),
            None => format!("telemetry `{}`", self.name),
        }
    }

    /// "line 12" (1-based, of the file) when the row came from a file, else "row 11".
    pub fn row_label(&self, row: usize) -> String {
        match self.source_line.get(row) {
            Some(l) if self.source_line.len() == self.len() => format!("line {l}"),
            _ => format!("row {row}"),
        }
    }

    /// Adds (or replaces) a channel; its length must match the time axis.
    pub fn with_channel(mut self, channel: Channel, values: Vec<f64>) -> Result<Self> {
        if values.len() != self.time_s.len() {
            return Err(Error::InvalidTable {
                context: format!("telemetry `{}`", self.name),
                message: format!(
                    "channel {channel} has {} values, expected {} (one per time stamp)",
                    values.len(),
                    self.time_s.len()
                ),
            });
        }
        *self.channel_mut(channel) = Some(values);
        Ok(self)
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Duration, last minus first time stamp [s].
    pub fn duration_s(&self) -> f64 {
        match (self.time_s.first(), self.time_s.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Median sample step [s] (0 with fewer than 2 rows).
    pub fn median_dt_s(&self) -> f64 {
        median_step(&self.time_s)
    }

    /// A logged channel.
    pub fn channel(&self, channel: Channel) -> Option<&[f64]> {
        match channel {
            Channel::DistanceM => self.distance_m.as_deref(),
            Channel::LatDeg => self.lat_deg.as_deref(),
            Channel::LonDeg => self.lon_deg.as_deref(),
            Channel::ElevationM => self.elevation_m.as_deref(),
            Channel::HeadingDeg => self.heading_deg.as_deref(),
            Channel::Throttle => self.throttle.as_deref(),
            Channel::BatteryVoltageV => self.battery_voltage_v.as_deref(),
            Channel::BatteryCurrentA => self.battery_current_a.as_deref(),
            Channel::BatteryPowerW => self.battery_power_w.as_deref(),
            Channel::Soc => self.soc.as_deref(),
            Channel::AmbientTempC => self.ambient_temp_c.as_deref(),
            Channel::MassKg => self.mass_kg.as_deref(),
        }
    }

    /// The storage of a channel, for corrections that replace it.
    pub fn channel_mut(&mut self, channel: Channel) -> &mut Option<Vec<f64>> {
        match channel {
            Channel::DistanceM => &mut self.distance_m,
            Channel::LatDeg => &mut self.lat_deg,
            Channel::LonDeg => &mut self.lon_deg,
            Channel::ElevationM => &mut self.elevation_m,
            Channel::HeadingDeg => &mut self.heading_deg,
            Channel::Throttle => &mut self.throttle,
            Channel::BatteryVoltageV => &mut self.battery_voltage_v,
            Channel::BatteryCurrentA => &mut self.battery_current_a,
            Channel::BatteryPowerW => &mut self.battery_power_w,
            Channel::Soc => &mut self.soc,
            Channel::AmbientTempC => &mut self.ambient_temp_c,
            Channel::MassKg => &mut self.mass_kg,
        }
    }

    /// The optional channels that are present.
    pub fn channels(&self) -> Vec<Channel> {
        Channel::ALL
            .into_iter()
            .filter(|&c| self.channel(c).is_some())
            .collect()
    }

    /// Travelled distance at each row [m]: the logged `distance_m` when present (made
    /// non-decreasing), otherwise the trapezoid integral of speed, starting at 0.
    pub fn travelled_distance_m(&self) -> Vec<f64> {
        if let Some(d) = &self.distance_m {
            let mut out = Vec::with_capacity(d.len());
            let mut m = f64::NEG_INFINITY;
            for &x in d {
                m = m.max(x);
                out.push(m);
            }
            return out;
        }
        let mut out = Vec::with_capacity(self.len());
        let mut s = 0.0;
        for i in 0..self.len() {
            if i > 0 {
                s += 0.5
                    * (self.speed_mps[i] + self.speed_mps[i - 1])
                    * (self.time_s[i] - self.time_s[i - 1]);
            }
            out.push(s);
        }
        out
    }

    /// Battery terminal power [W], positive when discharging: the logged `battery_power_w`,
    /// else V·I from the logged voltage and current, else `None`.
    pub fn terminal_power_w(&self) -> Option<Vec<f64>> {
        if let Some(p) = &self.battery_power_w {
            return Some(p.clone());
        }
        match (&self.battery_voltage_v, &self.battery_current_a) {
            (Some(v), Some(i)) => Some(v.iter().zip(i).map(|(v, i)| v * i).collect()),
            _ => None,
        }
    }

    /// Rows `rows` as a telemetry of their own (e.g. one side of a gap the import reported);
    /// the range is clamped to the rows present.
    pub fn slice(&self, rows: std::ops::Range<usize>) -> Telemetry {
        let end = rows.end.min(self.len());
        let r = rows.start.min(end)..end;
        let cut = |v: &Vec<f64>| v[r.clone()].to_vec();
        let mut out = Telemetry {
            name: self.name.clone(),
            time_s: cut(&self.time_s),
            speed_mps: cut(&self.speed_mps),
            distance_m: None,
            lat_deg: None,
            lon_deg: None,
            elevation_m: None,
            heading_deg: None,
            throttle: None,
            battery_voltage_v: None,
            battery_current_a: None,
            battery_power_w: None,
            soc: None,
            ambient_temp_c: None,
            mass_kg: None,
            extra: self
                .extra
                .iter()
                .map(|(k, v)| (k.clone(), cut(v)))
                .collect(),
            source_line: if self.source_line.len() == self.len() {
                self.source_line[r.clone()].to_vec()
            } else {
                Vec::new()
            },
            source_path: self.source_path.clone(),
            unmeasured_speed: if self.unmeasured_speed.len() == self.len() {
                self.unmeasured_speed[r.clone()].to_vec()
            } else {
                Vec::new()
            },
        };
        for ch in Channel::ALL {
            *out.channel_mut(ch) = self.channel(ch).map(|v| v[r.clone()].to_vec());
        }
        out
    }

    /// The speed trace for the backward simulation (time, speed and elevation, if logged).
    pub fn to_speed_trace(&self) -> SpeedTrace {
        SpeedTrace {
            name: self.name.clone(),
            time_s: self.time_s.clone(),
            speed_mps: self.speed_mps.clone(),
            elevation_m: self.elevation_m.clone(),
        }
    }

    /// Reads a log. Without a mapping the file must follow the canonical schema (comma
    /// separated, UTF-8, one header row with the schema names); with one, the mapping says how
    /// to read it. Returns the telemetry and a report of what was found and done.
    pub fn from_csv(path: &Path, mapping: Option<&Mapping>) -> Result<(Telemetry, ImportReport)> {
        // Latin-1 files need the raw bytes
        let bytes = crate::io::read_bytes(path)?;
        Self::from_csv_bytes(path, &bytes, mapping)
    }

    /// Parses the bytes of a log; `path` names it in errors and gives the telemetry its name.
    pub fn from_csv_bytes(
        path: &Path,
        bytes: &[u8],
        mapping: Option<&Mapping>,
    ) -> Result<(Telemetry, ImportReport)> {
        let default_mapping;
        let mapping = match mapping {
            Some(m) => m,
            None => {
                default_mapping = Mapping::default();
                &default_mapping
            }
        };
        mapping.validate()?;
        let text = decode(path, bytes, mapping.encoding)?;
        import(path, &text, mapping)
    }
}

// ---------------------------------------------------------------------------------------------
// Mapping

/// How the bytes of a file are decoded.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Encoding {
    /// UTF-8 (a byte-order mark is skipped).
    #[default]
    #[serde(rename = "utf-8", alias = "utf8", alias = "UTF-8")]
    Utf8,
    /// ISO-8859-1: every byte is the code point of the same value.
    #[serde(
        rename = "latin-1",
        alias = "latin1",
        alias = "iso-8859-1",
        alias = "ISO-8859-1"
    )]
    Latin1,
}

/// The decimal separator of numeric cells.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum DecimalSeparator {
    /// `12.5`
    #[default]
    #[serde(rename = ".")]
    Point,
    /// `12,5` (the column delimiter must then not be a comma).
    #[serde(rename = ",")]
    Comma,
}

/// Unit of the time column.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TimeUnit {
    /// Seconds.
    #[default]
    S,
    /// Milliseconds (e.g. `millis()` since boot).
    Ms,
    /// Microseconds.
    Us,
    /// Nanoseconds.
    Ns,
    /// Minutes.
    Min,
    /// Hours.
    H,
    /// ISO 8601 date and time, `YYYY-MM-DD[T| ]hh:mm:ss[.fff][Z|±hh:mm]`.
    Datetime,
    /// Time of day, `hh:mm:ss[.fff]` (a midnight roll-over shows up as a time reset).
    Clock,
}

impl TimeUnit {
    fn seconds_per_unit(self) -> Option<f64> {
        match self {
            TimeUnit::S => Some(1.0),
            TimeUnit::Ms => Some(1e-3),
            TimeUnit::Us => Some(1e-6),
            TimeUnit::Ns => Some(1e-9),
            TimeUnit::Min => Some(60.0),
            TimeUnit::H => Some(3600.0),
            TimeUnit::Datetime | TimeUnit::Clock => None,
        }
    }

    fn label(self) -> &'static str {
        match self {
            TimeUnit::S => "s",
            TimeUnit::Ms => "ms",
            TimeUnit::Us => "us",
            TimeUnit::Ns => "ns",
            TimeUnit::Min => "min",
            TimeUnit::H => "h",
            TimeUnit::Datetime => "datetime",
            TimeUnit::Clock => "clock",
        }
    }
}

/// The time column of a mapping (`[time]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeMap {
    /// Header name of the column (matched after trimming spaces); default `time_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// 0-based column position, instead of `source`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub index: Option<usize>,
    /// Which of several columns with the same name (1-based).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub occurrence: Option<usize>,
    /// Unit of the column (default `s`).
    #[serde(default)]
    pub unit: TimeUnit,
    /// Shift time so that the first row is at 0 s (default: true for every unit but `s`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_at_zero: Option<bool>,
}

impl Default for TimeMap {
    fn default() -> Self {
        TimeMap {
            source: None,
            index: None,
            occurrence: None,
            unit: TimeUnit::S,
            start_at_zero: None,
        }
    }
}

/// Plausibility checks of the time axis and the speed (`[checks]`); each finding is an
/// [`ImportIssue`], nothing is changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Checks {
    /// A time step longer than `gap_factor` × the median step is a gap (default 3).
    pub gap_factor: f64,
    /// A speed change faster than this between two rows is a speed jump [m/s²] (default 12,
    /// beyond what tyres allow).
    pub max_accel_mps2: f64,
    /// A stretch of at least this duration [s] in which speed changes at an exactly constant
    /// rate, by 0.5 m/s or more, is reported as a linear fill: a gap that someone bridged with
    /// a straight line (default 10 s).
    pub min_linear_s: f64,
    /// "Exactly constant": |v_{k+1} − 2·v_k + v_{k−1}| ≤ this [m/s] (default 0.005, above the
    /// rounding of a log with 0.01 km/h resolution, far below road noise).
    pub linear_tolerance_mps: f64,
}

impl Default for Checks {
    fn default() -> Self {
        Checks {
            gap_factor: 3.0,
            max_accel_mps2: 12.0,
            min_linear_s: 10.0,
            linear_tolerance_mps: 0.005,
        }
    }
}

/// One mapped column (`[columns.<channel>]`): imported value = raw · `scale` + `offset`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnMap {
    /// Header name of the source column (matched after trimming spaces).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// 0-based column position, instead of `source`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub index: Option<usize>,
    /// Which of several columns with the same name (1-based); required when the name repeats.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub occurrence: Option<usize>,
    /// Multiplier (default 1): 0.001 for mA → A, −1 for a current that is negative when
    /// discharging, 0.01 for % → fraction.
    #[serde(default = "one")]
    pub scale: f64,
    /// Added after scaling (default 0), e.g. −500 for a flow logged with an offset of +500.
    #[serde(default)]
    pub offset: f64,
    /// When true, a file without this column imports without the channel (and says so).
    #[serde(default)]
    pub optional: bool,
    /// When true, empty, `NaN` or non-numeric cells and `missing_values` are filled by linear
    /// interpolation in time (held at the ends), and each filled run is reported. When false
    /// (default) such a cell is an error.
    #[serde(default)]
    pub fill_missing: bool,
    /// Raw values that mean "no data" (e.g. `[0.0]` for a GPS without fix); they are filled
    /// when `fill_missing`, and an error otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub missing_values: Vec<f64>,
}

impl ColumnMap {
    /// A column read by name with unit scale.
    pub fn named(source: &str) -> Self {
        ColumnMap {
            source: Some(source.into()),
            index: None,
            occurrence: None,
            scale: 1.0,
            offset: 0.0,
            optional: false,
            fill_missing: false,
            missing_values: Vec::new(),
        }
    }

    /// Sets the scale.
    pub fn with_scale(mut self, scale: f64) -> Self {
        self.scale = scale;
        self
    }

    /// Sets the offset.
    pub fn with_offset(mut self, offset: f64) -> Self {
        self.offset = offset;
        self
    }
}

fn one() -> f64 {
    1.0
}

/// The mapped channels (`[columns]`): each key is a schema name.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Columns {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_mps: Option<ColumnMap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_kmh: Option<ColumnMap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance_m: Option<ColumnMap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lat_deg: Option<ColumnMap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lon_deg: Option<ColumnMap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elevation_m: Option<ColumnMap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_deg: Option<ColumnMap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub throttle: Option<ColumnMap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub battery_voltage_v: Option<ColumnMap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub battery_current_a: Option<ColumnMap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub battery_power_w: Option<ColumnMap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub soc: Option<ColumnMap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ambient_temp_c: Option<ColumnMap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<ColumnMap>,
}

impl Columns {
    /// The mapping of schema column `name` (`speed_mps`, `speed_kmh` or a [`Channel`] name).
    pub fn get(&self, name: &str) -> Option<&ColumnMap> {
        match name {
            "speed_mps" => self.speed_mps.as_ref(),
            "speed_kmh" => self.speed_kmh.as_ref(),
            _ => match Channel::from_name(name)? {
                Channel::DistanceM => self.distance_m.as_ref(),
                Channel::LatDeg => self.lat_deg.as_ref(),
                Channel::LonDeg => self.lon_deg.as_ref(),
                Channel::ElevationM => self.elevation_m.as_ref(),
                Channel::HeadingDeg => self.heading_deg.as_ref(),
                Channel::Throttle => self.throttle.as_ref(),
                Channel::BatteryVoltageV => self.battery_voltage_v.as_ref(),
                Channel::BatteryCurrentA => self.battery_current_a.as_ref(),
                Channel::BatteryPowerW => self.battery_power_w.as_ref(),
                Channel::Soc => self.soc.as_ref(),
                Channel::AmbientTempC => self.ambient_temp_c.as_ref(),
                Channel::MassKg => self.mass_kg.as_ref(),
            },
        }
    }
}

/// Schema names of the speed columns and the channels, in order.
fn schema_targets() -> Vec<&'static str> {
    let mut v = vec!["speed_mps", "speed_kmh"];
    v.extend(Channel::ALL.iter().map(|c| c.name()));
    v
}

/// How to read a foreign log: file format, the time column and the mapped channels. Loaded
/// from TOML with unknown keys rejected; see the module docs of [`crate::measure`] for an
/// example.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mapping {
    /// Short name of the data source.
    #[serde(default)]
    pub name: String,
    /// One-line description.
    #[serde(default)]
    pub description: String,
    /// Where the data comes from and how to cite it.
    #[serde(default)]
    pub attribution: String,
    /// Column delimiter: one character (`","`, `";"`, `"\t"`), or `"tab"`, or `"whitespace"`
    /// (runs of spaces and tabs). Default `","`.
    #[serde(default = "default_delimiter")]
    pub delimiter: String,
    /// `"utf-8"` (default) or `"latin-1"`.
    #[serde(default)]
    pub encoding: Encoding,
    /// `"."` (default) or `","`.
    #[serde(default)]
    pub decimal: DecimalSeparator,
    /// Lines before the header row (a preamble), skipped unread. Default 0.
    #[serde(default)]
    pub skip_lines: usize,
    /// Non-blank lines between the header and the data (e.g. a units row), skipped. Default 0.
    #[serde(default)]
    pub skip_after_header: usize,
    /// Lines starting with this are skipped; `""` turns it off. Default `"#"`.
    #[serde(default = "default_comment")]
    pub comment: String,
    /// Also read unmapped channels whose header is exactly their schema name (`time_s`,
    /// `speed_mps`, …). True for the default (schema) mapping, false by default in files.
    #[serde(default)]
    pub schema_names: bool,
    /// The time column.
    #[serde(default)]
    pub time: TimeMap,
    /// Plausibility checks.
    #[serde(default)]
    pub checks: Checks,
    /// The mapped channels.
    #[serde(default)]
    pub columns: Columns,
    /// Further columns to keep, by a name of your choice with its unit (`[extra.heating_power_w]`);
    /// they land in [`Telemetry::extra`].
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub extra: BTreeMap<String, ColumnMap>,
    /// The file the mapping was read from (for error messages).
    #[serde(skip)]
    pub path: Option<PathBuf>,
}

fn default_delimiter() -> String {
    ",".into()
}
fn default_comment() -> String {
    "#".into()
}

impl Default for Mapping {
    /// The canonical schema: comma separated UTF-8 with schema names as headers.
    fn default() -> Self {
        Mapping {
            name: "schema".into(),
            description: "the ecotwin telemetry schema".into(),
            attribution: String::new(),
            delimiter: default_delimiter(),
            encoding: Encoding::Utf8,
            decimal: DecimalSeparator::Point,
            skip_lines: 0,
            skip_after_header: 0,
            comment: default_comment(),
            schema_names: true,
            time: TimeMap::default(),
            checks: Checks::default(),
            columns: Columns::default(),
            extra: BTreeMap::new(),
            path: None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Delimiter {
    Char(char),
    Whitespace,
}

impl Mapping {
    /// Loads a mapping TOML file.
    pub fn from_toml_file(path: &Path) -> Result<Self> {
        let text = crate::io::read_text(path)?;
        Self::from_toml_str(path, &text)
    }

    /// Parses mapping TOML (`path` names it in errors) and validates it.
    pub fn from_toml_str(path: &Path, text: &str) -> Result<Self> {
        let mut m: Mapping = crate::io::parse_toml(
            path,
            text,
            "a column mapping ([time], [columns.<channel>] …)",
        )?;
        m.path = Some(path.into());
        m.validate()?;
        Ok(m)
    }

    /// A mapping shipped with the crate (`bmw-i3`, `rakata-sem`), from [`crate::presets`].
    pub fn builtin(name: &str) -> Result<Self> {
        crate::presets::mapping(name)
    }

    /// Names of the shipped mappings.
    pub fn builtin_names() -> Vec<&'static str> {
        crate::presets::MAPPINGS.iter().map(|(n, _)| *n).collect()
    }

    fn label(&self) -> String {
        match &self.path {
            Some(p) => p.display().to_string(),
            None => "the default schema".into(),
        }
    }

    fn err(&self, message: String) -> Error {
        Error::Parse {
            path: self
                .path
                .clone()
                .unwrap_or_else(|| PathBuf::from("<mapping>")),
            message,
        }
    }

    fn delimiter_kind(&self) -> Result<Delimiter> {
        let d = self.delimiter.as_str();
        match d {
            "tab" | "\\t" => Ok(Delimiter::Char('\t')),
            "whitespace" => Ok(Delimiter::Whitespace),
            _ => {
                let mut chars = d.chars();
                match (chars.next(), chars.next()) {
                    (Some(c), None) if c != '"' && c != '\n' && c != '\r' => {
                        Ok(Delimiter::Char(c))
                    }
                    _ => Err(self.err(format!(
                        "`delimiter` = {d:?}: expected one character (\",\", \";\", \"\\t\"), \"tab\" or \"whitespace\""
                    ))),
                }
            }
        }
    }

    /// Checks the mapping: a delimiter that is one character, a decimal comma only with
    /// another delimiter, finite non-zero scales, `source` or `index` per column, occurrences
    /// ≥ 1, positive checks with `gap_factor` > 1, and a speed column.
    pub fn validate(&self) -> Result<()> {
        let delim = self.delimiter_kind()?;
        if self.decimal == DecimalSeparator::Comma && delim == Delimiter::Char(',') {
            return Err(self.err(
                "`decimal` = \",\" needs another `delimiter` (e.g. \";\"): the comma cannot be both"
                    .into(),
            ));
        }
        let t = &self.time;
        if t.source.is_some() && t.index.is_some() {
            return Err(self.err("`time`: give `source` or `index`, not both".into()));
        }
        if t.occurrence == Some(0) {
            return Err(self.err("`time.occurrence` = 0: occurrences count from 1".into()));
        }
        let k = &self.checks;
        if !(k.gap_factor.is_finite() && k.gap_factor > 1.0) {
            return Err(self.err(format!(
                "`checks.gap_factor` = {}: expected a finite value > 1",
                k.gap_factor
            )));
        }
        for (key, v) in [
            ("max_accel_mps2", k.max_accel_mps2),
            ("min_linear_s", k.min_linear_s),
            ("linear_tolerance_mps", k.linear_tolerance_mps),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(self.err(format!("`checks.{key}` = {v}: expected a finite value > 0")));
            }
        }
        for (name, c) in self.extra.iter() {
            let ok = !name.is_empty()
                && name
                    .chars()
                    .all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '_');
            if !ok || name == "time_s" || schema_targets().contains(&name.as_str()) {
                return Err(self.err(format!(
                    "`extra.{name}`: expected a new snake_case name (a-z, 0-9, _) that is not a schema column"
                )));
            }
            self.check_column(&format!("extra.{name}"), c)?;
        }
        for name in schema_targets() {
            if let Some(c) = self.columns.get(name) {
                self.check_column(&format!("columns.{name}"), c)?;
            }
        }
        if !self.schema_names
            && self.columns.speed_mps.is_none()
            && self.columns.speed_kmh.is_none()
        {
            return Err(self.err(
                "the mapping maps neither `columns.speed_mps` nor `columns.speed_kmh` (one is required)"
                    .into(),
            ));
        }
        Ok(())
    }

    fn check_column(&self, key: &str, c: &ColumnMap) -> Result<()> {
        match (&c.source, c.index) {
            (None, None) => {
                return Err(self.err(format!("`{key}`: give `source` (header name) or `index`")))
            }
            (Some(_), Some(_)) => {
                return Err(self.err(format!("`{key}`: give `source` or `index`, not both")))
            }
            _ => {}
        }
        if c.occurrence == Some(0) {
            return Err(self.err(format!("`{key}.occurrence` = 0: occurrences count from 1")));
        }
        let sn = crate::error::short_number;
        if !(1e-12..=1e12).contains(&c.scale.abs()) {
            return Err(self.err(format!(
                "`{key}.scale` = {}: expected a factor with 1e-12 <= |scale| <= 1e12 (e.g. 0.001 \
                 for mA → A, -1 to flip a sign)",
                sn(c.scale)
            )));
        }
        if !(-1e9..=1e9).contains(&c.offset) {
            return Err(self.err(format!(
                "`{key}.offset` = {}: expected a finite value with |offset| <= 1e9",
                sn(c.offset)
            )));
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Import report

/// What kind of event an [`ImportIssue`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum IssueKind {
    /// A time step longer than `gap_factor` × the median step (rows kept).
    Gap,
    /// Time went back and stayed back (a logger restart): later stamps were shifted.
    TimeReset,
    /// A stamp equal to the previous one: the row was dropped.
    DuplicateTime,
    /// A single stamp below the previous one, with the next stamp resuming: the row was dropped.
    OutOfOrderTime,
    /// Missing cells filled by interpolation (`fill_missing`).
    MissingValues,
    /// Negative speeds, set to 0.
    NegativeSpeed,
    /// A speed change between two rows faster than `checks.max_accel_mps2` (rows kept).
    SpeedJump,
    /// Speed changing at an exactly constant rate for `checks.min_linear_s` or longer: a gap
    /// bridged by a straight line (rows kept).
    LinearFill,
    /// A speed held at exactly one value with no GPS fix: a placeholder, not a measurement
    /// (rows kept, marked unmeasured, never scored).
    PlaceholderSpeed,
}

/// One event found on import, located in the file and in time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImportIssue {
    pub kind: IssueKind,
    /// 1-based line of the file where it happens.
    pub line: usize,
    /// Index of the affected row in the imported telemetry (for a dropped row: the next row kept).
    pub row: usize,
    /// Time of that row after import [s].
    pub time_s: f64,
    /// What was found and what was done.
    pub message: String,
}

impl fmt::Display for ImportIssue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "line {} (row {}, t = {:.3} s): {}",
            self.line, self.row, self.time_s, self.message
        )
    }
}

/// What an import found: sizes, the channels read and from which columns, notes on unit
/// detection, and every issue.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImportReport {
    pub path: PathBuf,
    /// The mapping used (`name`, or "schema").
    pub mapping: String,
    /// Data rows in the file.
    pub rows_read: usize,
    /// Rows kept in the telemetry.
    pub rows: usize,
    /// Duration after import [s].
    pub duration_s: f64,
    /// Median time step [s].
    pub median_dt_s: f64,
    /// Schema column → source column, for every column read (`time_s`, `speed_mps`, channels).
    pub columns: BTreeMap<String, String>,
    /// Unit detections and other remarks that changed nothing wrong but should be known.
    pub notes: Vec<String>,
    /// Gaps, resets, duplicates, filled cells, negative speeds.
    pub issues: Vec<ImportIssue>,
}

impl ImportReport {
    /// The issues of one kind.
    pub fn issues_of(&self, kind: IssueKind) -> impl Iterator<Item = &ImportIssue> {
        self.issues.iter().filter(move |i| i.kind == kind)
    }

    /// Number of issues of one kind.
    pub fn count(&self, kind: IssueKind) -> usize {
        self.issues_of(kind).count()
    }
}

impl fmt::Display for ImportReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} (mapping {}): {} of {} rows, {:.1} s, median step {:.3} s",
            self.path.display(),
            self.mapping,
            self.rows,
            self.rows_read,
            self.duration_s,
            self.median_dt_s
        )?;
        for (k, v) in &self.columns {
            writeln!(f, "  {k:<24} <- {v}")?;
        }
        for n in &self.notes {
            writeln!(f, "  note: {n}")?;
        }
        if self.issues.is_empty() {
            writeln!(f, "  no issues")?;
        } else {
            writeln!(f, "  {} issue(s):", self.issues.len())?;
            for i in &self.issues {
                writeln!(f, "    {i}")?;
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Parsing

/// Decodes bytes as UTF-8 (skipping a BOM) or Latin-1. An invalid UTF-8 byte is an error that
/// names its line and suggests `encoding = "latin-1"`.
pub fn decode(path: &Path, bytes: &[u8], encoding: Encoding) -> Result<String> {
    match encoding {
        Encoding::Latin1 => Ok(bytes.iter().map(|&b| char::from(b)).collect()),
        Encoding::Utf8 => crate::io::decode_utf8(path, bytes),
    }
}

/// Splits one line into cells: quotes (`"a;b"`, `""` inside) are honoured, cells are trimmed.
fn split_cells(line: &str, delim: Delimiter) -> Vec<String> {
    let c = match delim {
        Delimiter::Whitespace => {
            return line.split_whitespace().map(|s| s.to_string()).collect();
        }
        Delimiter::Char(c) => c,
    };
    let mut cells = Vec::new();
    let mut cur = String::new();
    let mut in_quotes = false;
    let mut chars = line.chars().peekable();
    while let Some(ch) = chars.next() {
        if ch == '"' {
            if in_quotes && chars.peek() == Some(&'"') {
                cur.push('"');
                chars.next();
            } else {
                in_quotes = !in_quotes;
            }
        } else if ch == c && !in_quotes {
            cells.push(cur.trim().to_string());
            cur.clear();
        } else {
            cur.push(ch);
        }
    }
    cells.push(cur.trim().to_string());
    cells
}

/// Why a cell did not give a number.
enum CellProblem {
    Empty,
    NotNumber,
    NotFinite,
}

fn parse_number(cell: &str, decimal: DecimalSeparator) -> std::result::Result<f64, CellProblem> {
    let cell = cell.trim();
    if cell.is_empty() {
        return Err(CellProblem::Empty);
    }
    let owned;
    let s = if decimal == DecimalSeparator::Comma && cell.contains(',') {
        owned = cell.replace(',', ".");
        owned.as_str()
    } else {
        cell
    };
    let v: f64 = s.parse().map_err(|_| CellProblem::NotNumber)?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(CellProblem::NotFinite)
    }
}

/// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant, "chrono-Compatible
/// Low-Level Date Algorithms", `days_from_civil`).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = if y >= 0 { y } else { y - 399 } / 400;
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// `hh:mm:ss[.fff]` → seconds.
fn parse_clock(s: &str) -> Option<f64> {
    let mut it = s.split(':');
    let h: f64 = it.next()?.trim().parse().ok()?;
    let m: f64 = it.next()?.trim().parse().ok()?;
    let sec: f64 = it.next()?.trim().parse().ok()?;
    if it.next().is_some() || !(0.0..60.0).contains(&m) || !(0.0..61.0).contains(&sec) || h < 0.0 {
        return None;
    }
    Some(h * 3600.0 + m * 60.0 + sec)
}

/// ISO 8601 `YYYY-MM-DD[T| ]hh:mm:ss[.fff][Z|±hh[:mm]]` → seconds since 1970 (UTC when a zone
/// is given, else the local clock of the log).
fn parse_datetime(s: &str) -> Option<f64> {
    let s = s.trim();
    if s.len() < 10 || !s.is_char_boundary(10) {
        return None;
    }
    let (date, rest) = s.split_at(10);
    let mut dp = date.split(['-', '/']);
    let y: i64 = dp.next()?.parse().ok()?;
    let mo: i64 = dp.next()?.parse().ok()?;
    let d: i64 = dp.next()?.parse().ok()?;
    if dp.next().is_some() || !(1..=12).contains(&mo) || !(1..=31).contains(&d) {
        return None;
    }
    let days = days_from_civil(y, mo, d) as f64 * 86_400.0;
    let rest = rest.strip_prefix(['T', 't', ' '])?;
    // time zone: trailing Z or ±hh[:mm]
    let (clock, zone_s) = if let Some(c) = rest.strip_suffix(['Z', 'z']) {
        (c, 0.0)
    } else if let Some(pos) = rest.rfind(['+', '-']) {
        let (c, z) = rest.split_at(pos);
        let sign = if z.starts_with('-') { -1.0 } else { 1.0 };
        let z = &z[1..];
        let (zh, zm) = match z.split_once(':') {
            Some((h, m)) => (h.parse::<f64>().ok()?, m.parse::<f64>().ok()?),
            None if z.len() == 4 => (z.get(..2)?.parse().ok()?, z.get(2..)?.parse().ok()?),
            None => (z.parse().ok()?, 0.0),
        };
        (c, sign * (zh * 3600.0 + zm * 60.0))
    } else {
        (rest, 0.0)
    };
    Some(days + parse_clock(clock)? - zone_s)
}

/// A time in seconds with at most 6 decimals and no trailing zeros (0.207, not 0.20700000000010732).
fn secs(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Median of the positive steps of `t` (0 when there are none).
pub(crate) fn median_step(t: &[f64]) -> f64 {
    median(
        t.windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| *d > 0.0)
            .collect(),
    )
}

/// A resolved column: where it is and how to read it.
struct Source {
    /// Schema name (`speed_kmh`, a channel name) or extra name.
    target: String,
    /// The mapping key, `columns.<name>` or `extra.<name>`.
    key: String,
    index: usize,
    /// Header text, for messages.
    header: String,
    map: ColumnMap,
}

/// Finds the position of a column named by `source`/`index`/`occurrence` in `headers`.
/// `Ok(None)` when it is absent; an error when a repeated name has no occurrence.
fn locate(
    path: &Path,
    header_line: usize,
    headers: &[String],
    source: Option<&str>,
    index: Option<usize>,
    occurrence: Option<usize>,
) -> Result<Option<usize>> {
    if let Some(i) = index {
        return Ok((i < headers.len()).then_some(i));
    }
    let Some(name) = source else {
        return Ok(None);
    };
    let name = name.trim();
    let hits: Vec<usize> = headers
        .iter()
        .enumerate()
        .filter(|(_, h)| h.as_str() == name)
        .map(|(i, _)| i)
        .collect();
    match occurrence {
        Some(k) => Ok(hits.get(k - 1).copied()),
        None if hits.len() > 1 => Err(Error::BadValue {
            path: path.into(),
            line: header_line,
            column: name.into(),
            message: format!(
                "the header has {} columns of this name (positions {}): set `occurrence` in the mapping",
                hits.len(),
                hits.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(", ")
            ),
        }),
        None => Ok(hits.first().copied()),
    }
}

fn header_list(headers: &[String]) -> String {
    const MAX: usize = 16;
    let mut s = headers
        .iter()
        .take(MAX)
        .map(|h| format!("`{h}`"))
        .collect::<Vec<_>>()
        .join(", ");
    if headers.len() > MAX {
        s += &format!(", … ({} columns)", headers.len());
    }
    if headers.len() == 1 {
        if let Some(d) = [',', ';', '\t', '|']
            .iter()
            .find(|d| headers[0].contains(**d))
        {
            s += &format!(" (one column only: is the delimiter right? the header contains {d:?})");
        }
    }
    s
}

fn import(path: &Path, text: &str, m: &Mapping) -> Result<(Telemetry, ImportReport)> {
    let delim = m.delimiter_kind()?;
    let comment = m.comment.trim();
    let skippable = |l: &str| {
        let t = l.trim();
        t.is_empty() || (!comment.is_empty() && t.starts_with(comment))
    };
    let mut lines = text
        .split('\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)))
        .skip(m.skip_lines);
    let Some((header_line, header_text)) = lines.by_ref().find(|(_, l)| !skippable(l)) else {
        return Err(Error::EmptyFile {
            path: path.into(),
            expected: format!("a header row ({SCHEMA})"),
        });
    };
    let headers: Vec<String> = split_cells(header_text, delim);
    let data: Vec<(usize, &str)> = lines
        .filter(|(_, l)| !skippable(l))
        .skip(m.skip_after_header)
        .collect();
    if data.is_empty() {
        return Err(Error::EmptyFile {
            path: path.into(),
            expected: format!("data rows after the header ({SCHEMA})"),
        });
    }

    let mut notes: Vec<String> = Vec::new();
    let mut columns_used: BTreeMap<String, String> = BTreeMap::new();
    let missing = |column: String, expected: String| Error::MissingColumn {
        path: path.into(),
        column,
        expected,
    };

    // --- the time column
    let time_name = m
        .time
        .source
        .as_deref()
        .unwrap_or(if m.time.index.is_none() { "time_s" } else { "" });
    let time_index = locate(
        path,
        header_line,
        &headers,
        (!time_name.is_empty()).then_some(time_name),
        m.time.index,
        m.time.occurrence,
    )?
    .ok_or_else(|| {
        let column = match m.time.index {
            Some(i) => format!("#{i}"),
            None => time_name.to_string(),
        };
        missing(
            column,
            format!(
                "the time column, key `time` of {}; the header has {}",
                m.label(),
                header_list(&headers)
            ),
        )
    })?;
    columns_used.insert(
        "time_s".into(),
        format!("{} (unit {})", headers[time_index], m.time.unit.label()),
    );

    // --- mapped and schema-named columns
    let mut sources: Vec<Source> = Vec::new();
    let mut wanted: Vec<(String, String, ColumnMap, bool)> = Vec::new();
    for target in schema_targets() {
        match m.columns.get(target) {
            Some(c) => wanted.push((target.into(), format!("columns.{target}"), c.clone(), false)),
            None if m.schema_names => {
                let mut c = ColumnMap::named(target);
                c.optional = true;
                wanted.push((target.into(), format!("columns.{target}"), c, true));
            }
            None => {}
        }
    }
    for (name, c) in &m.extra {
        wanted.push((name.clone(), format!("extra.{name}"), c.clone(), false));
    }
    for (target, key, map, by_schema_name) in wanted {
        let idx = locate(
            path,
            header_line,
            &headers,
            map.source.as_deref(),
            map.index,
            map.occurrence,
        )?;
        match idx {
            Some(index) => {
                let header = headers[index].clone();
                columns_used.insert(target.clone(), header.clone());
                sources.push(Source {
                    target,
                    key,
                    index,
                    header,
                    map,
                });
            }
            None if map.optional => {
                if !by_schema_name {
                    notes.push(format!(
                        "{target}: optional column `{}` is not in this file; channel not imported",
                        map.source
                            .clone()
                            .unwrap_or_else(|| format!("#{}", map.index.unwrap_or(0)))
                    ));
                }
            }
            None => {
                let column = map
                    .source
                    .clone()
                    .unwrap_or_else(|| format!("#{}", map.index.unwrap_or(0)));
                return Err(missing(
                    column,
                    format!(
                        "by key `{key}` of {}; the header has {}",
                        m.label(),
                        header_list(&headers)
                    ),
                ));
            }
        }
    }
    let has = |t: &str| sources.iter().any(|s| s.target == t);
    if !has("speed_mps") && !has("speed_kmh") {
        return Err(missing(
            "speed_mps".into(),
            format!("{SCHEMA}; a speed column (speed_mps or speed_kmh) is required"),
        ));
    }
    if has("speed_mps") && has("speed_kmh") {
        notes.push("both speed_mps and speed_kmh are present: speed_mps is used".into());
        sources.retain(|s| s.target != "speed_kmh");
        columns_used.remove("speed_kmh");
    }

    // --- cells
    let n_read = data.len();
    if n_read > crate::io::csv::MAX_ROWS {
        return Err(Error::TooLarge {
            context: format!("{}:{}", path.display(), data[crate::io::csv::MAX_ROWS].0),
            what: "data rows".into(),
            size: n_read as f64,
            limit: crate::io::csv::MAX_ROWS,
            hint: "split the log".into(),
        });
    }
    let mut t_raw: Vec<f64> = Vec::with_capacity(n_read);
    let mut values: Vec<Vec<f64>> = vec![Vec::with_capacity(n_read); sources.len()];
    let bad = |line: usize, column: &str, message: String| Error::BadValue {
        path: path.into(),
        line,
        column: column.into(),
        message,
    };
    for &(line_no, line) in &data {
        let cells = split_cells(line, delim);
        let n_cells = cells.len();
        let cell_of = |i: usize| cells.get(i).map(String::as_str).unwrap_or("");
        let short = |i: usize| {
            (i >= n_cells).then(|| {
                format!(
                    " (the row has {n_cells} cells, the column is number {})",
                    i + 1
                )
            })
        };
        // time
        let cell = cell_of(time_index);
        let t = match m.time.unit {
            TimeUnit::Datetime => parse_datetime(cell),
            TimeUnit::Clock => parse_clock(cell),
            unit => parse_number(cell, m.decimal)
                .ok()
                .map(|v| v * unit.seconds_per_unit().unwrap_or(1.0)),
        };
        let Some(t) = t.filter(|t| t.abs() <= MAX_ABS_TIME_S) else {
            let what = match m.time.unit {
                TimeUnit::Datetime => "an ISO 8601 date-time (YYYY-MM-DD hh:mm:ss[.fff])",
                TimeUnit::Clock => "a time of day (hh:mm:ss[.fff])",
                _ => "a finite time, at most 1e11 s from 0 after the unit conversion",
            };
            let msg = if cell.is_empty() {
                format!(
                    "empty cell{}, expected {what}",
                    short(time_index).unwrap_or_default()
                )
            } else {
                format!("`{cell}` is not {what}")
            };
            return Err(bad(line_no, &headers[time_index], msg));
        };
        t_raw.push(t);
        // channels
        for (k, s) in sources.iter().enumerate() {
            let cell = cell_of(s.index);
            let v = match parse_number(cell, m.decimal) {
                Ok(v) if s.map.missing_values.contains(&v) => {
                    if s.map.fill_missing {
                        f64::NAN
                    } else {
                        return Err(bad(
                            line_no,
                            &s.header,
                            format!(
                                "`{cell}` marks a missing value ({}); set `fill_missing = true` in `{}` to interpolate",
                                s.target, s.key
                            ),
                        ));
                    }
                }
                Ok(v) => v * s.map.scale + s.map.offset,
                Err(_) if s.map.fill_missing => f64::NAN,
                Err(p) => {
                    let what = match p {
                        CellProblem::Empty => format!(
                            "empty cell{}, expected a number",
                            short(s.index).unwrap_or_default()
                        ),
                        CellProblem::NotNumber => format!("`{cell}` is not a number"),
                        CellProblem::NotFinite => format!("`{cell}` is not a finite number"),
                    };
                    return Err(bad(line_no, &s.header, format!("{what} ({})", s.target)));
                }
            };
            values[k].push(v);
        }
    }

    // --- time axis: zero, duplicates, out-of-order stamps, resets
    let start_at_zero = m.time.start_at_zero.unwrap_or(m.time.unit != TimeUnit::S);
    if start_at_zero {
        let t0 = t_raw[0];
        for t in &mut t_raw {
            *t -= t0;
        }
        if m.time.unit != TimeUnit::S || t0 != 0.0 {
            notes.push(format!(
                "time: column `{}` in {}, shifted to start at 0 (first stamp {} s)",
                headers[time_index],
                m.time.unit.label(),
                secs(t0)
            ));
        }
    }
    let typical_dt = median_step(&t_raw);
    let mut issues: Vec<ImportIssue> = Vec::new();
    let mut keep: Vec<usize> = Vec::with_capacity(n_read);
    let mut time_s: Vec<f64> = Vec::with_capacity(n_read);
    // (issue, raw index) whose `row`/`time_s` are filled in once the next row is kept
    let mut pending: Vec<ImportIssue> = Vec::new();
    let mut offset = 0.0;
    for i in 0..n_read {
        let t = t_raw[i] + offset;
        let line = data[i].0;
        if let Some(&last) = time_s.last() {
            if t == last {
                pending.push(ImportIssue {
                    kind: IssueKind::DuplicateTime,
                    line,
                    row: 0,
                    time_s: t,
                    message: format!(
                        "time stamp {} s repeats the previous row's: row dropped",
                        secs(t_raw[i])
                    ),
                });
                continue;
            }
            if t < last {
                let resumes = i + 1 < n_read && t_raw[i + 1] + offset > last;
                if resumes {
                    pending.push(ImportIssue {
                        kind: IssueKind::OutOfOrderTime,
                        line,
                        row: 0,
                        time_s: t,
                        message: format!(
                            "time stamp {} s is below the previous {} s and the next row resumes: row dropped",
                            secs(t_raw[i]),
                            secs(last - offset)
                        ),
                    });
                    continue;
                }
                let new_offset = last + typical_dt - t_raw[i];
                issues.push(ImportIssue {
                    kind: IssueKind::TimeReset,
                    line,
                    row: time_s.len(),
                    time_s: t_raw[i] + new_offset,
                    message: format!(
                        "time goes back from {} s to {} s (non-monotone time, a logger restart?): \
                         this and later stamps shifted by +{} s to continue one median step ({} s) on",
                        secs(last - offset),
                        secs(t_raw[i]),
                        secs(new_offset - offset),
                        secs(typical_dt)
                    ),
                });
                offset = new_offset;
            }
        }
        let t = t_raw[i] + offset;
        for mut p in pending.drain(..) {
            p.row = time_s.len();
            p.time_s = t;
            issues.push(p);
        }
        keep.push(i);
        time_s.push(t);
    }
    for mut p in pending.drain(..) {
        p.row = time_s.len().saturating_sub(1);
        p.time_s = time_s.last().copied().unwrap_or(0.0);
        issues.push(p);
    }
    if time_s.len() < 2 {
        return Err(bad(
            data[0].0,
            &headers[time_index],
            format!(
                "only {} distinct time stamp(s): a log needs at least 2 rows with increasing time",
                time_s.len()
            ),
        ));
    }
    let duration = time_s[time_s.len() - 1] - time_s[0];
    if duration > MAX_DURATION_S {
        return Err(bad(
            data[keep[keep.len() - 1]].0,
            &headers[time_index],
            format!(
                "the log lasts {} s, above the limit of {MAX_DURATION_S} s (30 days; \
                 docs/guide.md, \"Limits\"): is the time unit right (`time.unit` of the mapping)?",
                crate::error::short_number(duration)
            ),
        ));
    }
    let median_dt = median_step(&time_s);
    for r in 1..time_s.len() {
        let dt = time_s[r] - time_s[r - 1];
        if dt > m.checks.gap_factor * median_dt {
            issues.push(ImportIssue {
                kind: IssueKind::Gap,
                line: data[keep[r]].0,
                row: r,
                time_s: time_s[r],
                message: format!(
                    "gap of {dt:.3} s after t = {:.3} s ({:.1} × the median step {} s)",
                    time_s[r - 1],
                    dt / median_dt,
                    secs(median_dt)
                ),
            });
        }
    }
    let source_line: Vec<usize> = keep.iter().map(|&i| data[i].0).collect();

    // --- channels: keep rows, fill missing cells
    let mut tel = Telemetry {
        name: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        time_s,
        speed_mps: Vec::new(),
        distance_m: None,
        lat_deg: None,
        lon_deg: None,
        elevation_m: None,
        heading_deg: None,
        throttle: None,
        battery_voltage_v: None,
        battery_current_a: None,
        battery_power_w: None,
        soc: None,
        ambient_temp_c: None,
        mass_kg: None,
        extra: BTreeMap::new(),
        source_line,
        source_path: Some(path.into()),
        unmeasured_speed: Vec::new(),
    };
    // rows without a GPS fix (a missing latitude or longitude), for the placeholder check
    let mut no_fix = vec![false; keep.len()];
    for (k, s) in sources.iter().enumerate() {
        let mut v: Vec<f64> = keep.iter().map(|&i| values[k][i]).collect();
        if v.iter().all(|x| x.is_nan()) {
            if s.target.starts_with("speed") {
                return Err(bad(
                    data[0].0,
                    &s.header,
                    format!("no value in the whole column ({})", s.target),
                ));
            }
            notes.push(format!(
                "{}: column `{}` holds no value at all; channel not imported",
                s.target, s.header
            ));
            continue;
        }
        if s.target == "lat_deg" || s.target == "lon_deg" {
            for (r, x) in v.iter().enumerate() {
                no_fix[r] |= x.is_nan();
            }
        }
        fill_missing(&tel.time_s, &mut v, |a, b, how| {
            issues.push(ImportIssue {
                kind: IssueKind::MissingValues,
                line: tel.source_line[a],
                row: a,
                time_s: tel.time_s[a],
                message: format!(
                    "{}: {} missing value(s) in `{}` at lines {}–{} {how}",
                    s.target,
                    b - a + 1,
                    s.header,
                    tel.source_line[a],
                    tel.source_line[b]
                ),
            });
        });
        match s.target.as_str() {
            "speed_mps" | "speed_kmh" => {
                if s.target == "speed_kmh" {
                    for x in &mut v {
                        *x /= 3.6;
                    }
                }
                let neg: Vec<usize> = (0..v.len()).filter(|&r| v[r] < 0.0).collect();
                if let Some(&first) = neg.first() {
                    let min = neg.iter().map(|&r| v[r]).fold(f64::INFINITY, f64::min);
                    issues.push(ImportIssue {
                        kind: IssueKind::NegativeSpeed,
                        line: tel.source_line[first],
                        row: first,
                        time_s: tel.time_s[first],
                        message: format!(
                            "{} negative speed(s) (min {min:.3} m/s), first here: set to 0",
                            neg.len()
                        ),
                    });
                    for &r in &neg {
                        v[r] = 0.0;
                    }
                }
                if let Some(r) = v.iter().position(|&x| x > MAX_SPEED_MPS) {
                    return Err(bad(
                        tel.source_line[r],
                        &s.header,
                        format!(
                            "{} m/s is above the limit of {MAX_SPEED_MPS} m/s ({}, after the \
                             mapping's scale and offset): a wrong unit or a broken cell",
                            crate::error::short_number(v[r]),
                            s.target
                        ),
                    ));
                }
                tel.speed_mps = v;
            }
            name => match Channel::from_name(name) {
                Some(ch) if s.key.starts_with("columns.") => {
                    check_channel(path, &tel, ch, &mut v, &s.header, &mut notes)?;
                    *tel.channel_mut(ch) = Some(v);
                }
                _ => {
                    if let Some(r) = v.iter().position(|x| x.abs() > 1e12) {
                        return Err(bad(
                            tel.source_line[r],
                            &s.header,
                            format!(
                                "{} is above 1e12 in magnitude ({name}): a wrong scale or a broken cell",
                                crate::error::short_number(v[r])
                            ),
                        ));
                    }
                    tel.extra.insert(name.to_string(), v);
                }
            },
        }
    }

    speed_checks(&tel, &m.checks, &mut issues);
    placeholder_speed(&mut tel, &no_fix, &mut issues);
    issues.sort_by_key(|i| (i.row, i.line));

    let mut channels_read: Vec<String> = vec!["time_s".into(), "speed_mps".into()];
    channels_read.extend(tel.channels().iter().map(|c| c.name().to_string()));
    let report = ImportReport {
        path: path.into(),
        mapping: if m.name.is_empty() {
            m.label()
        } else {
            m.name.clone()
        },
        rows_read: n_read,
        rows: tel.len(),
        duration_s: tel.duration_s(),
        median_dt_s: median_dt,
        columns: columns_used,
        notes,
        issues,
    };
    Ok((tel, report))
}

/// Placeholder speeds: a run of at least [`PLACEHOLDER_MIN_ROWS`] rows without a GPS fix
/// whose speed is exactly the same value above 0 (RAKATA's logger writes 10.0 km/h when it
/// has no fix). A measured speed has noise; an exactly repeated value with no fix is not a
/// measurement. The rows are marked in [`Telemetry::unmeasured_speed`] and never scored.
fn placeholder_speed(tel: &mut Telemetry, no_fix: &[bool], issues: &mut Vec<ImportIssue>) {
    let n = tel.len();
    if !no_fix.iter().any(|&x| x) {
        return;
    }
    let v = &tel.speed_mps;
    let mut marked = vec![false; n];
    let mut k = 0;
    while k < n {
        if !(no_fix[k] && v[k] > 0.0) {
            k += 1;
            continue;
        }
        let a = k;
        while k + 1 < n && no_fix[k + 1] && v[k + 1] == v[a] {
            k += 1;
        }
        if k + 1 - a >= PLACEHOLDER_MIN_ROWS {
            marked[a..=k].iter_mut().for_each(|m| *m = true);
            issues.push(ImportIssue {
                kind: IssueKind::PlaceholderSpeed,
                line: tel.source_line[a],
                row: a,
                time_s: tel.time_s[a],
                message: format!(
                    "speed held at exactly {:.3} m/s ({:.2} km/h) for {} rows (lines {}–{}, t = {:.1}–{:.1} s) with no GPS fix: a placeholder, not a measurement; these rows are not scored",
                    v[a],
                    3.6 * v[a],
                    k + 1 - a,
                    tel.source_line[a],
                    tel.source_line[k],
                    tel.time_s[a],
                    tel.time_s[k]
                ),
            });
        }
        k += 1;
    }
    if marked.iter().any(|&m| m) {
        tel.unmeasured_speed = marked;
    }
}

/// Shortest run of identical speeds without a GPS fix taken as a placeholder.
pub const PLACEHOLDER_MIN_ROWS: usize = 5;

/// Speed jumps and linear fills (see [`Checks`]).
fn speed_checks(tel: &Telemetry, c: &Checks, issues: &mut Vec<ImportIssue>) {
    let (t, v) = (&tel.time_s, &tel.speed_mps);
    let n = v.len();
    for r in 1..n {
        let dt = t[r] - t[r - 1];
        let a = (v[r] - v[r - 1]) / dt;
        if a.abs() > c.max_accel_mps2 {
            issues.push(ImportIssue {
                kind: IssueKind::SpeedJump,
                line: tel.source_line[r],
                row: r,
                time_s: t[r],
                message: format!(
                    "speed jumps from {:.2} to {:.2} m/s in {dt:.3} s ({:.0} m/s², limit {}): a splice or a glitch",
                    v[r - 1],
                    v[r],
                    a.abs(),
                    c.max_accel_mps2
                ),
            });
        }
    }
    let linear = |k: usize| (v[k + 1] - 2.0 * v[k] + v[k - 1]).abs() <= c.linear_tolerance_mps;
    let mut k = 1;
    while k + 1 < n {
        if !linear(k) {
            k += 1;
            continue;
        }
        let first = k;
        while k + 1 < n && linear(k) {
            k += 1;
        }
        // rows first-1 ..= k lie on one straight line
        let (a, b) = (first - 1, k);
        let dur = t[b] - t[a];
        if dur >= c.min_linear_s && (v[b] - v[a]).abs() >= 0.5 {
            issues.push(ImportIssue {
                kind: IssueKind::LinearFill,
                line: tel.source_line[a],
                row: a,
                time_s: t[a],
                message: format!(
                    "speed changes at a constant rate for {dur:.1} s (t = {:.1}–{:.1} s, {:.2} → {:.2} m/s, lines {}–{}): \
                     looks like a gap bridged by linear interpolation",
                    t[a],
                    t[b],
                    v[a],
                    v[b],
                    tel.source_line[a],
                    tel.source_line[b]
                ),
            });
        }
    }
}

/// Fills NaN runs by linear interpolation in time (held at the ends); calls `report(first,
/// last, how)` for each run.
fn fill_missing(t: &[f64], v: &mut [f64], mut report: impl FnMut(usize, usize, &str)) {
    let n = v.len();
    let mut i = 0;
    while i < n {
        if !v[i].is_nan() {
            i += 1;
            continue;
        }
        let a = i;
        while i < n && v[i].is_nan() {
            i += 1;
        }
        let b = i - 1;
        let before = a.checked_sub(1);
        let after = (i < n).then_some(i);
        let how = match (before, after) {
            (Some(p), Some(q)) => {
                for r in a..=b {
                    let f = (t[r] - t[p]) / (t[q] - t[p]);
                    v[r] = v[p] + f * (v[q] - v[p]);
                }
                "filled by linear interpolation"
            }
            (Some(p), None) => {
                let fill = v[p];
                for x in &mut v[a..=b] {
                    *x = fill;
                }
                "filled by holding the previous value"
            }
            (None, Some(q)) => {
                let fill = v[q];
                for x in &mut v[a..=b] {
                    *x = fill;
                }
                "filled with the next value"
            }
            (None, None) => "left empty",
        };
        report(a, b, how);
    }
}

/// Range checks and unit detection of one channel after scaling.
fn check_channel(
    path: &Path,
    tel: &Telemetry,
    ch: Channel,
    v: &mut [f64],
    header: &str,
    notes: &mut Vec<String>,
) -> Result<()> {
    let out_of = |lo: f64, hi: f64, v: &[f64]| -> Result<()> {
        if let Some(r) = v.iter().position(|x| !(lo..=hi).contains(x)) {
            let sn = crate::error::short_number;
            return Err(Error::BadValue {
                path: path.into(),
                line: tel.source_line[r],
                column: header.into(),
                message: format!(
                    "{} is outside [{}, {}]: expected {} ({}, after the mapping's scale and offset)",
                    sn(v[r]),
                    sn(lo),
                    sn(hi),
                    ch.range().2,
                    ch.name()
                ),
            });
        }
        Ok(())
    };
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    match ch {
        Channel::HeadingDeg if min < 0.0 || max >= 360.0 => {
            out_of(-1e6, 1e6, v)?;
            for x in v.iter_mut() {
                *x = x.rem_euclid(360.0);
            }
            notes.push(format!(
                "heading_deg: values in [{min}, {max}] wrapped into [0, 360)"
            ));
        }
        Channel::Throttle | Channel::Soc => {
            if max > 1.5 && max <= 150.0 {
                for x in v.iter_mut() {
                    *x /= 100.0;
                }
                notes.push(format!(
                    "{}: max {max} > 1.5, so `{header}` is read as percent and divided by 100",
                    ch.name()
                ));
            }
            let above = v.iter().filter(|x| **x > 1.0 + 1e-9).count();
            if above > 0 {
                let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                notes.push(format!(
                    "{}: {above} value(s) above 1 (max {m:.4}); kept as logged",
                    ch.name()
                ));
            }
            if v.iter().any(|x| *x < 0.0) {
                let m = v.iter().copied().fold(f64::INFINITY, f64::min);
                notes.push(format!(
                    "{}: negative values (min {m:.4}); kept as logged",
                    ch.name()
                ));
            }
        }
        _ => {}
    }
    let (lo, hi, _) = ch.range();
    out_of(lo, hi, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("log.csv")
    }

    fn import_str(text: &str, m: Option<&Mapping>) -> Result<(Telemetry, ImportReport)> {
        Telemetry::from_csv_bytes(p(), text.as_bytes(), m)
    }

    fn mapping(toml: &str) -> Result<Mapping> {
        Mapping::from_toml_str(Path::new("map.toml"), toml)
    }

    fn err(text: &str, m: Option<&Mapping>) -> String {
        import_str(text, m).unwrap_err().to_string()
    }

    #[test]
    fn schema_import_reads_every_channel() {
        let csv = "time_s,speed_mps,distance_m,lat_deg,lon_deg,elevation_m,heading_deg,throttle,\
battery_voltage_v,battery_current_a,battery_power_w,soc,ambient_temp_c,mass_kg,extra\n\
0,0,0,-33.9,18.8,59,204.3,0,350,1,350,0.8,12,2600,x\n\
1,1.5,1,-33.9,18.8,60,205,0.5,349,10,3490,0.8,12,2600,y\n";
        let (t, r) = import_str(csv, None).unwrap();
        assert_eq!(t.name, "log");
        assert_eq!(t.time_s, vec![0.0, 1.0]);
        assert_eq!(t.speed_mps, vec![0.0, 1.5]);
        assert_eq!(t.channels().len(), 12);
        assert_eq!(t.battery_power_w.as_deref(), Some(&[350.0, 3490.0][..]));
        assert_eq!(t.source_line, vec![2, 3]);
        assert!(r.issues.is_empty(), "{r}");
        assert!(r.notes.is_empty(), "{r}");
        let trace = t.to_speed_trace();
        assert_eq!(trace.speed_mps, t.speed_mps);
        assert_eq!(trace.elevation_m, t.elevation_m);
    }

    #[test]
    fn speed_kmh_is_converted_and_percent_throttle_detected() {
        let csv = "time_s,speed_kmh,throttle,soc\n0,36,0,85\n0.5,72,50,84.5\n1,0,100,84\n";
        let (t, r) = import_str(csv, None).unwrap();
        assert!((t.speed_mps[0] - 10.0).abs() < 1e-12);
        assert!((t.speed_mps[1] - 20.0).abs() < 1e-12);
        assert_eq!(t.throttle.as_deref(), Some(&[0.0, 0.5, 1.0][..]));
        assert!((t.soc.as_ref().unwrap()[0] - 0.85).abs() < 1e-12);
        let note = r.notes.iter().find(|n| n.starts_with("throttle")).unwrap();
        assert_eq!(
            note,
            "throttle: max 100 > 1.5, so `throttle` is read as percent and divided by 100"
        );
        assert!(r.notes.iter().any(|n| n.starts_with("soc: max 85")));
        // a 0–1 throttle is left alone
        let (t, r) = import_str("time_s,speed_mps,throttle\n0,1,0.2\n1,1,1.0\n", None).unwrap();
        assert_eq!(t.throttle.unwrap(), vec![0.2, 1.0]);
        assert!(r.notes.is_empty());
    }

    #[test]
    fn missing_speed_column_is_named() {
        let e = err("time_s,elevation_m\n0,1\n1,2\n", None);
        assert!(
            e.starts_with(
                "log.csv: missing column `speed_mps` (expected time_s and speed_mps or speed_kmh"
            ),
            "{e}"
        );
        let e = err("t,speed_mps\n0,1\n1,2\n", None);
        assert!(e.starts_with("log.csv: missing column `time_s`"), "{e}");
        let e = err("time_s;speed_mps\n0;1\n1;2\n", None);
        assert!(
            e.ends_with("the header has `time_s;speed_mps` (one column only: is the delimiter right? the header contains ';'))"),
            "{e}"
        );
    }

    #[test]
    fn nan_and_text_cells_name_line_and_column() {
        let e = err("time_s,speed_mps\n0,1\n1,NaN\n", None);
        assert_eq!(
            e,
            "log.csv:3: column `speed_mps`: `NaN` is not a finite number (speed_mps)"
        );
        let e = err("time_s,speed_mps\n0,1\n1,abc\n", None);
        assert_eq!(
            e,
            "log.csv:3: column `speed_mps`: `abc` is not a number (speed_mps)"
        );
        let e = err("time_s,speed_mps\n0,1\n1\n", None);
        assert_eq!(
            e,
            "log.csv:3: column `speed_mps`: empty cell (the row has 1 cells, the column is number 2), expected a number (speed_mps)"
        );
        let e = err("time_s,speed_mps\n0,1\nx,2\n", None);
        assert_eq!(e, "log.csv:3: column `time_s`: `x` is not a finite time, at most 1e11 s from 0 after the unit conversion");
    }

    #[test]
    fn empty_files_are_rejected() {
        let e = err("", None);
        assert!(
            e.starts_with("log.csv: the file is empty (expected a header row"),
            "{e}"
        );
        let e = err("# only a comment\n\n", None);
        assert!(
            e.starts_with("log.csv: the file is empty (expected a header row"),
            "{e}"
        );
        let e = err("time_s,speed_mps\n", None);
        assert!(
            e.starts_with("log.csv: the file is empty (expected data rows after the header"),
            "{e}"
        );
        let e = err("time_s,speed_mps\n3,1\n3,1\n", None);
        assert!(e.contains("only 1 distinct time stamp(s)"), "{e}");
    }

    #[test]
    fn non_monotone_time_is_reported() {
        // duplicate at line 4, single out-of-order stamp at line 6, reset at line 8
        let csv = "time_s,speed_mps\n0,1\n1,1\n1,1\n2,1\n1.5,1\n3,1\n0,1\n1,1\n2,1\n";
        let (t, r) = import_str(csv, None).unwrap();
        assert_eq!(t.time_s, vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(t.source_line, vec![2, 3, 5, 7, 8, 9, 10]);
        let kinds: Vec<IssueKind> = r.issues.iter().map(|i| i.kind).collect();
        assert_eq!(
            kinds,
            vec![
                IssueKind::DuplicateTime,
                IssueKind::OutOfOrderTime,
                IssueKind::TimeReset
            ]
        );
        assert_eq!(r.issues[0].line, 4);
        assert_eq!(r.issues[0].row, 2);
        assert_eq!(
            r.issues[0].message,
            "time stamp 1 s repeats the previous row's: row dropped"
        );
        assert_eq!(r.issues[1].line, 6);
        assert!(r.issues[1]
            .message
            .starts_with("time stamp 1.5 s is below the previous 2 s"));
        assert_eq!((r.issues[2].line, r.issues[2].row), (8, 4));
        assert_eq!(r.issues[2].time_s, 4.0);
        assert!(
            r.issues[2]
                .message
                .starts_with("time goes back from 3 s to 0 s (non-monotone time"),
            "{}",
            r.issues[2].message
        );
        assert_eq!(r.rows_read, 9);
        assert_eq!(r.rows, 7);
    }

    #[test]
    fn gaps_are_reported_with_line_and_time() {
        let mut csv = String::from("time_s,speed_mps\n");
        for i in 0..10 {
            csv += &format!("{},1\n", i as f64 * 0.5);
        }
        csv += "20,1\n20.5,1\n";
        let (_, r) = import_str(&csv, None).unwrap();
        assert_eq!(r.count(IssueKind::Gap), 1, "{r}");
        let g = r.issues_of(IssueKind::Gap).next().unwrap();
        assert_eq!((g.line, g.row, g.time_s), (12, 10, 20.0));
        assert_eq!(
            g.message,
            "gap of 15.500 s after t = 4.500 s (31.0 × the median step 0.5 s)"
        );
        // a step of 2.5 × the median is not a gap at the default factor 3
        let (_, r) = import_str("time_s,speed_mps\n0,1\n1,1\n2,1\n4.5,1\n5.5,1\n", None).unwrap();
        assert_eq!(r.count(IssueKind::Gap), 0, "{r}");
    }

    #[test]
    fn speed_jumps_and_linear_fills_are_reported() {
        // noisy driving, then 20 s of an exact ramp 5 → 15 m/s (a bridged gap), then a drop to 0
        let mut csv = String::from("time_s,speed_mps\n");
        let noise = [0.0, 0.13, -0.07, 0.11, -0.12, 0.05, 0.09, -0.1];
        for i in 0..10 {
            csv += &format!("{i},{}\n", 5.0 + noise[i % 8]);
        }
        for i in 10..=30 {
            csv += &format!("{i},{}\n", 5.0 + 0.5 * (i - 10) as f64);
        }
        csv += "31,0\n32,0.1\n33,0.25\n";
        let (_, r) = import_str(&csv, None).unwrap();
        let kinds: Vec<IssueKind> = r.issues.iter().map(|i| i.kind).collect();
        assert_eq!(
            kinds,
            vec![IssueKind::LinearFill, IssueKind::SpeedJump],
            "{r}"
        );
        let fill = &r.issues[0];
        assert_eq!((fill.line, fill.row), (12, 10));
        assert!(
            fill.message.starts_with("speed changes at a constant rate for 20.0 s (t = 10.0–30.0 s, 5.00 → 15.00 m/s, lines 12–32)"),
            "{}",
            fill.message
        );
        let jump = &r.issues[1];
        assert_eq!((jump.line, jump.time_s), (33, 31.0));
        assert_eq!(
            jump.message,
            "speed jumps from 15.00 to 0.00 m/s in 1.000 s (15 m/s², limit 12): a splice or a glitch"
        );
        // with looser limits nothing is reported
        let m = mapping("schema_names = true\n[checks]\nmax_accel_mps2 = 20\nmin_linear_s = 30\n")
            .unwrap();
        let (_, r) = import_str(&csv, Some(&m)).unwrap();
        assert!(r.issues.is_empty(), "{r}");
        let e = mapping("schema_names = true\n[checks]\nmax_accel = 20\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("map.toml: line 3: unknown field `max_accel`"),
            "{e}"
        );
    }

    #[test]
    fn negative_speed_is_clamped_and_reported() {
        let (t, r) = import_str("time_s,speed_mps\n0,1\n1,-0.2\n2,-0.1\n", None).unwrap();
        assert_eq!(t.speed_mps, vec![1.0, 0.0, 0.0]);
        let i = r.issues_of(IssueKind::NegativeSpeed).next().unwrap();
        assert_eq!(i.line, 3);
        assert_eq!(
            i.message,
            "2 negative speed(s) (min -0.200 m/s), first here: set to 0"
        );
    }

    #[test]
    fn latin1_is_decoded_and_utf8_errors_name_the_line() {
        // "Temp [°C]" with ° as the single Latin-1 byte 0xB0
        let mut bytes = b"Zeit [s];v [km/h];Temp [".to_vec();
        bytes.push(0xB0);
        bytes.extend_from_slice(b"C]\r\n0;0;21,5\r\n0,1;3,6;21,5\r\n");
        let m = mapping(
            r#"
delimiter = ";"
encoding = "latin-1"
decimal = ","
[time]
source = "Zeit [s]"
[columns]
speed_kmh = { source = "v [km/h]" }
ambient_temp_c = { source = "Temp [°C]" }
"#,
        )
        .unwrap();
        let (t, r) = Telemetry::from_csv_bytes(p(), &bytes, Some(&m)).unwrap();
        assert_eq!(t.time_s, vec![0.0, 0.1]);
        assert!((t.speed_mps[1] - 1.0).abs() < 1e-12);
        assert_eq!(t.ambient_temp_c.unwrap(), vec![21.5, 21.5]);
        assert_eq!(r.columns["ambient_temp_c"], "Temp [°C]");
        // the same bytes read as UTF-8
        let mut m8 = m.clone();
        m8.encoding = Encoding::Utf8;
        let e = Telemetry::from_csv_bytes(p(), &bytes, Some(&m8))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("log.csv: line 1: byte 0xB0 is not valid UTF-8"),
            "{e}"
        );
        assert!(e.contains("encoding = \"latin-1\""), "{e}");
        assert_eq!(
            decode(p(), &[0x41, 0xE9, 0xFC], Encoding::Latin1).unwrap(),
            "Aéü"
        );
    }

    #[test]
    fn mapping_scale_offset_sign_and_timestamp_unit() {
        let m = mapping(
            r#"
name = "logger"
skip_lines = 2
skip_after_header = 1
[time]
source = "millis"
unit = "ms"
[columns]
speed_kmh = { source = "v" }
battery_current_a = { source = "I", scale = -0.001 }
ambient_temp_c = { source = "T", offset = -273.15 }
"#,
        )
        .unwrap();
        let csv = "logger v1\nsession 3\nmillis,v,I,T\nms,km/h,mA,K\n5000,0,-2000,293.15\n5100,3.6,1500,293.15\n";
        let (t, r) = import_str(csv, Some(&m)).unwrap();
        assert_eq!(t.time_s.len(), 2);
        assert!((t.time_s[1] - 0.1).abs() < 1e-12);
        assert_eq!(t.battery_current_a.clone().unwrap(), vec![2.0, -1.5]);
        assert!((t.ambient_temp_c.as_ref().unwrap()[0] - 20.0).abs() < 1e-9);
        assert_eq!(t.source_line, vec![5, 6]);
        assert_eq!(r.mapping, "logger");
        assert!(r.notes[0]
            .starts_with("time: column `millis` in ms, shifted to start at 0 (first stamp 5 s)"));
    }

    #[test]
    fn datetime_and_clock_time_columns() {
        let m = mapping("[time]\nsource = \"ts\"\nunit = \"datetime\"\n[columns]\nspeed_mps = { source = \"v\" }\n").unwrap();
        let csv = "ts,v\n2019-12-31T23:59:59.5Z,1\n2020-01-01 00:00:00.5,1\n2020-01-01T01:00:01.5+01:00,1\n";
        let (t, _) = import_str(csv, Some(&m)).unwrap();
        assert_eq!(t.time_s, vec![0.0, 1.0, 2.0]);
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        assert_eq!(days_from_civil(2000, 3, 1), 11_017);
        let m = mapping("[time]\nsource = \"clock\"\nunit = \"clock\"\n[columns]\nspeed_mps = { source = \"v\" }\n").unwrap();
        let (t, _) = import_str("clock,v\n12:00:59.9,1\n12:01:00.1,1\n", Some(&m)).unwrap();
        assert!((t.time_s[1] - 0.2).abs() < 1e-9);
        let e = import_str("clock,v\n12:00:59.9,1\n12:61:00,1\n", Some(&m))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "log.csv:3: column `clock`: `12:61:00` is not a time of day (hh:mm:ss[.fff])"
        );
    }

    #[test]
    fn repeated_header_names_need_an_occurrence() {
        let csv = "time_s,speed_mps,T ,T\n0,1,5,7\n1,1,6,8\n";
        let m = mapping("schema_names = true\n[columns]\nambient_temp_c = { source = \"T\" }\n")
            .unwrap();
        let e = err(csv, Some(&m));
        assert_eq!(
            e,
            "log.csv:1: column `T`: the header has 2 columns of this name (positions 2, 3): set `occurrence` in the mapping"
        );
        let m = mapping(
            "schema_names = true\n[columns]\nambient_temp_c = { source = \"T\", occurrence = 2 }\n",
        )
        .unwrap();
        let (t, _) = import_str(csv, Some(&m)).unwrap();
        assert_eq!(t.ambient_temp_c.unwrap(), vec![7.0, 8.0]);
        let m = mapping("[time]\nindex = 0\n[columns]\nspeed_mps = { index = 1 }\nambient_temp_c = { index = 2 }\n").unwrap();
        let (t, _) = import_str(csv, Some(&m)).unwrap();
        assert_eq!(t.ambient_temp_c.unwrap(), vec![5.0, 6.0]);
    }

    #[test]
    fn mapping_errors_name_the_key() {
        let e = mapping("[columns]\nspeed_kmh = { source = \"v\", scal = 2 }\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("map.toml: line 2: unknown field `scal`"),
            "{e}"
        );
        let e = mapping("[columns]\nspeed_kmph = { source = \"v\" }\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("map.toml: line 2: unknown field `speed_kmph`"),
            "{e}"
        );
        let e = mapping("delimeter = \";\"\n").unwrap_err().to_string();
        assert!(
            e.starts_with("map.toml: line 1: unknown field `delimeter`"),
            "{e}"
        );
        let e = mapping("[columns]\nthrottle = { source = \"x\" }\n")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "map.toml: the mapping maps neither `columns.speed_mps` nor `columns.speed_kmh` (one is required)"
        );
        let e = mapping("[columns]\nspeed_mps = { source = \"v\", scale = 0 }\n")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "map.toml: `columns.speed_mps.scale` = 0: expected a factor with 1e-12 <= |scale| <= 1e12 (e.g. 0.001 for mA → A, -1 to flip a sign)"
        );
        let e = mapping("decimal = \",\"\n[columns]\nspeed_mps = { source = \"v\" }\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`decimal` = \",\" needs another `delimiter`"),
            "{e}"
        );
        let e = mapping("delimiter = \";;\"\n[columns]\nspeed_mps = { source = \"v\" }\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("map.toml: `delimiter` = \";;\": expected one character"),
            "{e}"
        );
        let e = mapping("").unwrap_err().to_string();
        assert!(e.starts_with("map.toml: the file is empty"), "{e}");
        // a mapped column missing in the file
        let m = mapping("[columns]\nspeed_kmh = { source = \"Velocity [km/h]\" }\n").unwrap();
        let e = err("time_s,v\n0,1\n1,1\n", Some(&m));
        assert_eq!(
            e,
            "log.csv: missing column `Velocity [km/h]` (expected by key `columns.speed_kmh` of map.toml; the header has `time_s`, `v`)"
        );
    }

    #[test]
    fn missing_cells_are_filled_only_when_asked() {
        let m = mapping(
            "schema_names = true\n[columns]\nlat_deg = { source = \"lat\", fill_missing = true, missing_values = [0.0] }\nsoc = { source = \"soc\", fill_missing = true }\n",
        )
        .unwrap();
        let csv = "time_s,speed_mps,lat,soc\n0,1,10,0.5\n1,1,0.0,0.5\n2,1,0.0,0.4\n3,1,13,\n";
        let (t, r) = import_str(csv, Some(&m)).unwrap();
        let lat = t.lat_deg.unwrap();
        assert!(
            (lat[1] - 11.0).abs() < 1e-12 && (lat[2] - 12.0).abs() < 1e-12,
            "{lat:?}"
        );
        assert_eq!(t.soc.unwrap()[3], 0.4);
        let msgs: Vec<&str> = r
            .issues_of(IssueKind::MissingValues)
            .map(|i| i.message.as_str())
            .collect();
        assert_eq!(
            msgs,
            vec![
                "lat_deg: 2 missing value(s) in `lat` at lines 3–4 filled by linear interpolation",
                "soc: 1 missing value(s) in `soc` at lines 5–5 filled by holding the previous value"
            ]
        );
        // without fill_missing the sentinel is an error
        let m = mapping("schema_names = true\n[columns]\nlat_deg = { source = \"lat\", missing_values = [0.0] }\n").unwrap();
        let e = err(csv, Some(&m));
        assert!(
            e.starts_with("log.csv:3: column `lat`: `0.0` marks a missing value"),
            "{e}"
        );
    }

    #[test]
    fn out_of_range_values_are_errors() {
        let e = err("time_s,speed_mps,lat_deg\n0,1,10\n1,1,95\n", None);
        assert_eq!(
            e,
            "log.csv:3: column `lat_deg`: 95 is outside [-90, 90]: expected a latitude [°] (lat_deg, after the mapping's scale and offset)"
        );
        let e = err("time_s,speed_mps,mass_kg\n0,1,0\n1,1,95\n", None);
        assert_eq!(
            e,
            "log.csv:2: column `mass_kg`: 0 is outside [1, 100000]: expected a vehicle mass [kg] (mass_kg, after the mapping's scale and offset)"
        );
    }

    #[test]
    fn quoted_cells_and_whitespace_delimiter() {
        let (t, _) =
            import_str("\"time_s\",\"speed_mps\"\n\"0\",\"1\"\n\"1\",\"2\"\n", None).unwrap();
        assert_eq!(t.speed_mps, vec![1.0, 2.0]);
        assert_eq!(
            split_cells("a;\"b;c\";\"d\"\"e\"", Delimiter::Char(';')),
            vec!["a", "b;c", "d\"e"]
        );
        let m = mapping("delimiter = \"whitespace\"\nschema_names = true\n").unwrap();
        let (t, _) = import_str("time_s   speed_mps\n0 1\n1\t2\n", Some(&m)).unwrap();
        assert_eq!(t.speed_mps, vec![1.0, 2.0]);
    }

    #[test]
    fn terminal_power_falls_back_to_v_times_i() {
        let (t, _) = import_str(
            "time_s,speed_mps,battery_voltage_v,battery_current_a\n0,1,350,2\n1,1,340,-1\n",
            None,
        )
        .unwrap();
        assert_eq!(t.terminal_power_w().unwrap(), vec![700.0, -340.0]);
        assert_eq!(t.travelled_distance_m(), vec![0.0, 1.0]);
        let s = t.slice(1..5);
        assert_eq!(s.time_s, vec![1.0]);
        assert_eq!(s.battery_voltage_v.unwrap(), vec![340.0]);
        assert_eq!(s.source_line, vec![3]);
    }

    #[test]
    fn builtin_mappings_load() {
        for name in Mapping::builtin_names() {
            Mapping::builtin(name).unwrap();
        }
        let e = Mapping::builtin("nope").unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown mapping preset `nope` (known: bmw-i3, rakata-sem)"
        );
    }

    fn fixture(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/telemetry")
            .join(name)
    }

    #[test]
    fn bmw_fixture_imports_with_the_shipped_mapping() {
        let m = Mapping::builtin("bmw-i3").unwrap();
        let (t, r) = Telemetry::from_csv(&fixture("bmw-i3-excerpt.csv"), Some(&m)).unwrap();
        assert_eq!(t.len(), 30, "{r}");
        assert!((t.median_dt_s() - 0.1).abs() < 1e-9);
        assert!(r.issues.is_empty(), "{r}");
        // current is negative when discharging in the file: the mapping flips it
        let p = t.terminal_power_w().unwrap();
        let thr = t.throttle.as_ref().unwrap();
        let driving: Vec<usize> = (0..t.len()).filter(|&i| thr[i] > 0.1).collect();
        assert!(!driving.is_empty());
        assert!(driving.iter().all(|&i| p[i] > 0.0), "{p:?}");
        assert!(thr.iter().all(|x| (0.0..=1.5).contains(x)));
        assert!(t.ambient_temp_c.is_some() && t.soc.is_some() && t.elevation_m.is_some());
        assert!(t
            .soc
            .as_ref()
            .unwrap()
            .iter()
            .all(|s| (0.0..=1.0).contains(s)));
        assert_eq!(r.columns["ambient_temp_c"], "Ambient Temperature [°C]");
    }

    #[test]
    fn rakata_fixture_imports_and_reports_the_gap() {
        let m = Mapping::builtin("rakata-sem").unwrap();
        let (t, r) = Telemetry::from_csv(&fixture("rakata-sem-excerpt.csv"), Some(&m)).unwrap();
        assert_eq!(t.len(), 30, "{r}");
        assert_eq!(r.count(IssueKind::Gap), 1, "{r}");
        let g = r.issues_of(IssueKind::Gap).next().unwrap();
        assert!(g.message.starts_with("gap of 850.082 s"), "{}", g.message);
        assert!(t.battery_voltage_v.is_none());
        let i = t.battery_current_a.as_ref().unwrap();
        assert!(i.iter().all(|a| *a >= 0.0 && *a < 40.0), "{i:?}");
    }

    /// The real files in ../shared (skipped when absent).
    #[test]
    fn real_datasets_import() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/real");
        if !root.is_dir() {
            eprintln!(
                "skipped: {} not found (real datasets absent)",
                root.display()
            );
            return;
        }
        let bmw = Mapping::builtin("bmw-i3").unwrap();
        for trip in ["TripA01", "TripB02", "TripB16", "TripB26"] {
            let path = root.join(format!("bmw-i3/{trip}.csv"));
            let (t, r) = Telemetry::from_csv(&path, Some(&bmw)).unwrap();
            assert_eq!(r.rows, r.rows_read, "{r}");
            assert!((t.median_dt_s() - 0.1).abs() < 1e-9, "{r}");
            assert_eq!(r.count(IssueKind::Gap), 0, "{r}");
            assert!(t.terminal_power_w().is_some());
            // TripB02 holds 160 s of straight-line fill (39.3–199.1 s) ending in a jump to 0
            let fills = if trip == "TripB02" { 1 } else { 0 };
            assert_eq!(r.count(IssueKind::LinearFill), fills, "{r}");
        }
        let rak = Mapping::builtin("rakata-sem").unwrap();
        let (t, r) =
            Telemetry::from_csv(&root.join("rakata-sem-urban/datalog22nov.csv"), Some(&rak))
                .unwrap();
        assert_eq!(t.len(), 1225, "{r}");
        assert_eq!(r.count(IssueKind::Gap), 1, "{r}");
    }
}
