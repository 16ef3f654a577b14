//! Measured data: telemetry import and data corrections.
//!
//! A measured log goes through two explicit stages before it meets the model:
//! [`Telemetry::from_csv`] reads it into schema units and reports every irregularity of the
//! time axis ([`ImportReport`]); [`corrections::apply`] runs the enabled correction steps and
//! logs what each changed ([`CorrectionLog`]). Nothing is dropped, shifted or smoothed without
//! an entry in one of the two reports.
//!
//! ```no_run
//! use std::path::Path;
//! use ecotwin::measure::{corrections, Corrections, Mapping, Telemetry};
//!
//! let mapping = Mapping::builtin("bmw-i3")?; // or Mapping::from_toml_file(path)
//! let (raw, report) = Telemetry::from_csv(Path::new("TripB02.csv"), Some(&mapping))?;
//! print!("{report}");
//! let (tel, log) = corrections::apply(&raw, &Corrections::default().with_mass_kg(1310.0))?;
//! for entry in &log {
//!     println!("{entry}");
//! }
//! let trace = tel.to_speed_trace(); // for ecotwin::sim::simulate_backward
//! # Ok::<(), ecotwin::Error>(())
//! ```
//!
//! # Telemetry schema
//!
//! A CSV file with one header row; every header names the quantity and its unit. Without a
//! mapping the file must be comma separated UTF-8 with exactly these headers (others are
//! ignored, order does not matter, `#` lines and blank lines are skipped):
//!
//! | column | unit | required | notes |
//! | --- | --- | --- | --- |
//! | `time_s` | s | yes | increasing; duplicates, out-of-order stamps and resets are repaired and reported |
//! | `speed_mps` or `speed_kmh` | m/s or km/h | one of them | km/h is divided by 3.6; negative speeds are set to 0 and reported |
//! | `distance_m` | m | no | logged travelled distance (else integrated from speed) |
//! | `lat_deg`, `lon_deg` | ° | no | must lie in [−90, 90] and [−180, 360] |
//! | `elevation_m` | m | no | |
//! | `heading_deg` | ° | no | compass, 0 = north, 90 = east; wrapped into [0, 360) |
//! | `throttle` | 0–1 or % | no | percent detected when the maximum exceeds 1.5, divided by 100, and noted in the report |
//! | `battery_voltage_v` | V | no | terminal voltage |
//! | `battery_current_a` | A | no | **positive when discharging** |
//! | `battery_power_w` | W | no | terminal power, positive when discharging (else V·I: [`Telemetry::terminal_power_w`]) |
//! | `soc` | 0–1 or % | no | percent detected as for throttle |
//! | `ambient_temp_c` | °C | no | |
//! | `mass_kg` | kg | no | vehicle mass incl. payload, > 0 (see the `mass` correction) |
//!
//! Every cell of a column that is read must be a finite number; otherwise the import fails
//! with [`Error::BadValue`](crate::Error::BadValue) naming file, line and column. A missing
//! column is [`Error::MissingColumn`](crate::Error::MissingColumn), an empty file (or a header
//! without rows) [`Error::EmptyFile`](crate::Error::EmptyFile).
//!
//! # Column mappings
//!
//! A TOML file (unknown keys are errors) that reads a foreign log as it is. The shipped ones
//! are `mappings/bmw-i3.toml` and `mappings/rakata-sem.toml` ([`Mapping::builtin`]).
//!
//! ```toml
//! name = "my-logger"            # shown in the report
//! description = "…"
//! attribution = "…"             # where the data comes from, how to cite it
//! delimiter = ";"               # one character, "tab" or "whitespace"; default ","
//! encoding = "latin-1"          # or "utf-8" (default; a BOM is skipped)
//! decimal = ","                 # or "." (default); a decimal comma needs another delimiter
//! skip_lines = 0                # lines before the header (a preamble)
//! skip_after_header = 1         # non-blank lines between header and data (a units row)
//! comment = "#"                 # lines starting with this are skipped; "" turns it off
//! schema_names = false          # also read unmapped columns whose header is a schema name
//!
//! [time]
//! source = "millis"             # header name, matched after trimming; or index = 0 (0-based)
//! unit = "ms"                   # s (default), ms, us, ns, min, h, datetime (ISO 8601), clock (hh:mm:ss)
//! start_at_zero = true          # default: true for every unit but s
//!
//! [checks]                      # plausibility checks, reported only (defaults shown)
//! gap_factor = 3.0              # a step > gap_factor × median step is a gap
//! max_accel_mps2 = 12.0         # a faster speed change between two rows is a speed jump
//! min_linear_s = 10.0           # speed changing at an exactly constant rate this long is a linear fill
//! linear_tolerance_mps = 0.005  # "exactly": |Δ²v| below this
//!
//! [columns]                     # keys are schema names; imported = raw · scale + offset
//! speed_kmh = { source = "Velocity [km/h]" }
//! battery_current_a = { source = "I [mA]", scale = -0.001 }  # mA → A, negative when discharging
//! soc = { source = "SoC [%]", scale = 0.01, fill_missing = true }
//! lat_deg = { source = "lat", missing_values = [0.0], fill_missing = true }  # 0.0 = no fix
//! ambient_temp_c = { source = "Temp", occurrence = 2, optional = true }
//!
//! [extra]                       # other columns to keep, by a snake_case name with unit
//! heating_power_w = { source = "Heating Power CAN [kW]", scale = 1000.0 }
//! ```
//!
//! Per column: `source` or `index`; `occurrence` (1-based) picks one of several columns with
//! the same name and is required when the name repeats; `scale` (default 1, non-zero) and
//! `offset` (default 0); `optional` (default false) imports a file that lacks the column,
//! with a note; `fill_missing` (default false) fills empty, `NaN` and non-numeric cells and
//! the `missing_values` sentinels by linear interpolation in time (held at the ends), with an
//! issue per filled run — without it such a cell is an error. Extra columns land in
//! [`Telemetry::extra`].
//!
//! # Import report
//!
//! [`ImportReport`] gives the rows read and kept, the duration and median step, which source
//! column fed each schema column, notes (percent detection, time-unit conversion, wrapped
//! headings, optional columns absent) and one [`ImportIssue`] per event, with its kind, the
//! file line, the row in the telemetry and the time:
//!
//! * **duplicate time**: a stamp equal to the previous one; the row is dropped;
//! * **out-of-order time**: one stamp below the previous one while the next resumes; dropped;
//! * **time reset**: time goes back and stays back (a logger restart); this and all later
//!   stamps are shifted to continue one median step after the last good one;
//! * **gap**: a step longer than `gap_factor` (default 3) × the median step; rows are kept
//!   (the backward model bridges it linearly; a comparison may prefer to split there);
//! * **missing values**: a run of cells filled by `fill_missing`;
//! * **negative speed**: the count and the minimum, set to 0;
//! * **speed jump**: a speed change between two rows faster than `max_accel_mps2`, a splice
//!   of two recordings or a glitch (rows kept);
//! * **linear fill**: speed changing at an exactly constant rate (|Δ²v| ≤ 0.005 m/s) by at
//!   least 0.5 m/s for `min_linear_s` or longer — a gap that was bridged by a straight line
//!   before publication (rows kept; BMW TripB02 has 160 s of it).
//!
//! Issues are sorted by row. [`Telemetry::slice`] cuts a log at a reported row.
//!
//! # Corrections
//!
//! [`Corrections`] holds one settings struct per step, each with `enabled` and its parameters
//! (TOML with unknown keys rejected; missing keys take the defaults). [`corrections::apply`]
//! runs them in this order and returns a [`CorrectionLog`] per step, with the rows changed,
//! the largest change and a sentence such as "elevation: 5 hold(s) of 5–11 s bridged
//! (38 rows), max change 4.3 m":
//!
//! | step | default | what it does |
//! | --- | --- | --- |
//! | `mass` | on, no override | `override_kg` sets the trip mass; otherwise the logged `mass_kg` median is reported |
//! | `heading_repair` | on, `max_run_s` = 10 | runs of exact 0° readings (logger resets) are interpolated along the shortest arc between their neighbours |
//! | `elevation_holds` | on, 5–15 s, catch-up ≥ 2 m, ≥ 20 m driven | elevation frozen while moving and then catching up is bridged linearly over distance |
//! | `elevation_jumps` | on, ±5 s window, 4σ, ≥ 5 m | Hampel filter: isolated outliers from the running median are interpolated |
//! | `speed_smoothing` | on, σ = 1 s | Gaussian in time |
//! | `elevation_smoothing` | on, σ = 30 m | Gaussian over travelled distance (standstill rows share one point) |
//! | `battery_lag` | off, 0 s | battery voltage, current, power and SoC taken at t + `lag_s` |
//!
//! The defaults follow the published minibus pipeline, with one deliberate change: elevation is
//! smoothed over distance (σ in metres) rather than over 10 samples of time, so that the grade
//! does not depend on speed or on time spent standing still. Further tools:
//! [`corrections::climb_power_w`] (hill-climb power m·g·Δh/Δt per interval from corrected
//! elevation, instead of an arctan grade), [`corrections::estimate_lag`] (the lag between two
//! sources by cross-correlation, e.g. measured vs model power, for `battery_lag`),
//! [`corrections::find_holds`], [`corrections::repair_heading`], [`corrections::find_jumps`],
//! [`corrections::gaussian_smooth`] and [`corrections::smooth_over_distance`].

pub mod corrections;
pub mod telemetry;

pub use corrections::{CorrectionLog, Corrections};
pub use telemetry::{
    Channel, Checks, ColumnMap, Columns, DecimalSeparator, Encoding, ImportIssue, ImportReport,
    IssueKind, Mapping, Telemetry, TimeMap, TimeUnit,
};

pub mod calibrate;
pub mod campaign;
pub mod choice;
pub mod compare;
pub mod crossval;
pub mod curvature;
pub mod diagnose;
pub mod eiv;
pub mod evidence;
pub mod explain;
pub mod fit;
pub mod forward;
pub mod forward_crossval;
pub mod forward_fit;
pub mod forward_idle;
pub mod lap_compare;
pub mod laps;
pub mod lookahead;
pub mod model;
pub mod synth;
pub mod trip;

pub use model::Model;
