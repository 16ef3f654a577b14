//! Track: an elevation (and optionally curvature) profile by distance, plus lap metadata.
//!
//! A track file is TOML metadata that names a CSV profile (`distance_m, elevation_m` and
//! optionally `x_m, y_m`, `curvature_1pm`, `heading_deg`, `lat_deg, lon_deg`). The profile is
//! resampled on a uniform distance grid, the elevation is smoothed **over distance** (a
//! moving average of width `grade_smoothing_m`, applied twice: a triangular kernel), and the
//! grade is its derivative, sin θ = dh/ds (docs/model.md §7). Curvature comes from the
//! `curvature_1pm` column, or from the heading (d ψ/ds) taken from `heading_deg` or from x/y,
//! smoothed the same way over `curvature_smoothing_m`. Closed loops wrap around, so the
//! smoothing and the lookups are periodic.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{check_range, Error, Result};
use crate::io::csv::NumericCsv;

/// Most grid points of one track (docs/guide.md, "Limits"): 2 000 km of road on the 1 m grid
/// of a measured road, or a lap of 2 000 km.
pub const MAX_GRID_POINTS: usize = 2_000_000;

/// Ranges of the profile columns (docs/guide.md, "Limits"): (column, lo, hi, what).
const PROFILE_RANGES: [(&str, f64, f64, &str); 8] = [
    ("distance_m", -1e7, 1e7, "a distance [m]"),
    (
        "elevation_m",
        -500.0,
        9000.0,
        "an elevation above sea level [m]",
    ),
    ("x_m", -1e7, 1e7, "a planar coordinate [m]"),
    ("y_m", -1e7, 1e7, "a planar coordinate [m]"),
    (
        "curvature_1pm",
        -1.0,
        1.0,
        "a curvature [1/m] (a radius of at least 1 m)",
    ),
    (
        "heading_deg",
        -1e6,
        1e6,
        "a heading [°] (unwrapped turns allowed)",
    ),
    ("lat_deg", -90.0, 90.0, "a latitude [°]"),
    ("lon_deg", -180.0, 360.0, "a longitude [°]"),
];

/// Track metadata as stored in the TOML file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackMeta {
    /// Track name.
    pub name: String,
    /// One-line description.
    #[serde(default)]
    pub description: String,
    /// Attribution and how the profile was made.
    #[serde(default)]
    pub source: String,
    /// CSV profile, relative to the TOML file.
    pub profile_csv: String,
    /// Whether the lap ends where it starts.
    pub closed_loop: bool,
    /// Lap length [m].
    pub lap_length_m: f64,
    /// Number of laps of one run.
    #[serde(default = "one")]
    pub laps: u32,
    /// Time limit of the run [s]; when absent it follows from `min_average_speed_kmh`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_limit_s: Option<f64>,
    /// Minimum average speed [km/h] (SEM: 25 km/h).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_average_speed_kmh: Option<f64>,
    /// The run starts at rest.
    #[serde(default = "yes")]
    pub standing_start: bool,
    /// The car must stop after the line.
    #[serde(default = "yes")]
    pub final_stop: bool,
    /// Elevation smoothing window [m].
    #[serde(default = "default_grade_window")]
    pub grade_smoothing_m: f64,
    /// Curvature smoothing window [m].
    #[serde(default = "default_curv_window")]
    pub curvature_smoothing_m: f64,
}

fn one() -> u32 {
    1
}
fn yes() -> bool {
    true
}
fn default_grade_window() -> f64 {
    20.0
}
fn default_curv_window() -> f64 {
    10.0
}

/// Road properties at one position.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrackPoint {
    /// Smoothed elevation [m].
    pub elevation_m: f64,
    /// sin θ of the road grade (positive uphill).
    pub sin_grade: f64,
    /// cos θ.
    pub cos_grade: f64,
    /// Curvature κ [1/m] (sign: left positive).
    pub curvature_1pm: f64,
}

/// A validated track ready for the simulation.
#[derive(Debug, Clone)]
pub struct Track {
    pub meta: TrackMeta,
    /// Grid spacing [m].
    pub grid_m: f64,
    inv_grid: f64,
    elevation_m: Vec<f64>,
    curvature_1pm: Vec<f64>,
    /// [elevation, sin θ, cos θ, κ] per grid node, for one bounds check per lookup.
    nodes: Vec<[f64; 4]>,
    /// Raw elevation samples as read (distance, elevation), for plots and reports.
    pub raw_distance_m: Vec<f64>,
    pub raw_elevation_m: Vec<f64>,
    /// Raw planar position samples as read (x_m, y_m, or lat/lon projected), at
    /// `raw_distance_m`; `None` for a profile without positions.
    raw_xy_m: Option<(Vec<f64>, Vec<f64>)>,
}

const PROFILE_SCHEMA: &str =
    "distance_m, elevation_m [, x_m, y_m | curvature_1pm | heading_deg | lat_deg, lon_deg]";

impl Track {
    /// Loads a track TOML file and the CSV profile it names.
    pub fn from_toml_file(path: &Path) -> Result<Self> {
        let text = crate::io::read_text(path)?;
        let meta = parse_meta(path, &text)?;
        // a range error in the metadata names the TOML, where the key is
        validate_meta(&meta, path)?;
        let csv_path = path
            .parent()
            .unwrap_or(Path::new("."))
            .join(&meta.profile_csv);
        let csv_text = crate::io::read_text(&csv_path)?;
        Self::from_parts(meta, &csv_path, &csv_text)
    }

    /// Builds a track from its metadata and the CSV profile text (`csv_path` names it in errors).
    pub fn from_parts(meta: TrackMeta, csv_path: &Path, csv_text: &str) -> Result<Self> {
        validate_meta(&meta, csv_path)?;
        let csv = NumericCsv::parse(
            csv_path,
            csv_text,
            ',',
            &["distance_m", "elevation_m"],
            &[
                "x_m",
                "y_m",
                "curvature_1pm",
                "heading_deg",
                "lat_deg",
                "lon_deg",
            ],
            PROFILE_SCHEMA,
        )?;
        csv.check_increasing("distance_m")?;
        for (name, lo, hi, what) in PROFILE_RANGES {
            csv.check_range(name, lo, hi, what)?;
        }
        let d = csv.column("distance_m").unwrap_or_default().to_vec();
        let z = csv.column("elevation_m").unwrap_or_default().to_vec();
        if d.len() < 2 {
            return Err(Error::BadValue {
                path: csv_path.into(),
                line: csv.lines[0],
                column: "distance_m".into(),
                message: "a profile needs at least 2 rows".into(),
            });
        }
        // planar coordinates for curvature: x/y, or lat/lon projected locally
        let xy: Option<(Vec<f64>, Vec<f64>)> = match (csv.column("x_m"), csv.column("y_m")) {
            (Some(x), Some(y)) => Some((x.to_vec(), y.to_vec())),
            _ => match (csv.column("lat_deg"), csv.column("lon_deg")) {
                (Some(lat), Some(lon)) => Some(project_latlon(lat, lon)),
                _ => None,
            },
        };
        let heading_rad: Option<Vec<f64>> = if let Some(h) = csv.column("heading_deg") {
            Some(unwrap_angles(
                &h.iter().map(|d| d.to_radians()).collect::<Vec<_>>(),
            ))
        } else {
            xy.as_ref().map(|(x, y)| heading_from_xy(x, y))
        };
        let mut track = Self::build(
            meta,
            &d,
            &z,
            csv.column("curvature_1pm"),
            heading_rad.as_deref(),
            1.0,
        )
        .map_err(|e| with_context(e, csv_path))?;
        track.raw_xy_m = xy;
        Ok(track)
    }

    /// The planar positions of the profile as read, (x [m], y [m]) at each of
    /// `raw_distance_m`, for maps; `None` when the profile has no positions.
    pub fn raw_xy_m(&self) -> Option<(&[f64], &[f64])> {
        self.raw_xy_m
            .as_ref()
            .map(|(x, y)| (x.as_slice(), y.as_slice()))
    }

    /// A straight, flat track of `length_m` (for drive cycles without a route). A length that
    /// is not finite and positive is taken as 1 m.
    pub fn flat(name: &str, length_m: f64) -> Self {
        let length_m = if length_m.is_finite() { length_m } else { 1.0 };
        let meta = TrackMeta {
            name: name.into(),
            description: "flat straight road".into(),
            source: "built in".into(),
            profile_csv: String::new(),
            closed_loop: false,
            lap_length_m: length_m.max(1.0),
            laps: 1,
            time_limit_s: None,
            min_average_speed_kmh: None,
            standing_start: true,
            final_stop: false,
            grade_smoothing_m: 20.0,
            curvature_smoothing_m: 10.0,
        };
        let l = meta.lap_length_m;
        // flat and straight: one grid cell holds it all (two grid points, never too many)
        match Self::build(meta, &[0.0, l], &[0.0, 0.0], None, None, l) {
            Ok(t) => t,
            Err(e) => unreachable!("a flat track has two grid points: {e}"),
        }
    }

    /// An open (non-looping) road from distance and elevation samples, smoothed over
    /// `smoothing_m` (used for measured traces). Its grid is 1 m, so a road longer than
    /// [`MAX_GRID_POINTS`] metres is an [`Error::TooLarge`]; `distance_m` must be
    /// non-decreasing and finite and `elevation_m` finite.
    pub fn from_elevation(
        name: &str,
        distance_m: &[f64],
        elevation_m: &[f64],
        smoothing_m: f64,
    ) -> Result<Self> {
        let ctx = format!("road `{name}`");
        if distance_m.len() < 2 || distance_m.len() != elevation_m.len() {
            return Err(Error::InvalidTable {
                context: ctx,
                message: format!(
                    "a road needs at least 2 (distance, elevation) pairs, got {} distances and {} elevations",
                    distance_m.len(),
                    elevation_m.len()
                ),
            });
        }
        for (i, (&d, &z)) in distance_m.iter().zip(elevation_m).enumerate() {
            check_range(&ctx, &format!("distance_m[{i}]"), d, -1e9, 1e9)?;
            check_range(&ctx, &format!("elevation_m[{i}]"), z, -500.0, 9000.0)?;
        }
        check_range(&ctx, "smoothing_m", smoothing_m, 0.0, 10_000.0)?;
        let length = distance_m.last().copied().unwrap_or(1.0).max(1.0);
        let meta = TrackMeta {
            name: name.into(),
            description: "road from a measured elevation trace".into(),
            source: "telemetry".into(),
            profile_csv: String::new(),
            closed_loop: false,
            lap_length_m: length,
            laps: 1,
            time_limit_s: None,
            min_average_speed_kmh: None,
            standing_start: false,
            final_stop: false,
            grade_smoothing_m: smoothing_m,
            curvature_smoothing_m: 10.0,
        };
        Self::build(meta, distance_m, elevation_m, None, None, 1.0)
    }

    /// A track from profile samples along its own line: `distance_m` increasing, the
    /// elevation [m] and curvature [1/m] there, resampled on a 1 m grid and smoothed over
    /// `meta`'s windows (a window of at most one grid cell leaves the samples as they are).
    /// Used for the line a driver actually drives ([`crate::driver::imposed`]).
    pub fn from_samples(
        meta: TrackMeta,
        distance_m: &[f64],
        elevation_m: &[f64],
        curvature_1pm: &[f64],
    ) -> Result<Self> {
        let ctx = format!("track `{}`", meta.name);
        validate_meta(&meta, Path::new(&ctx))?;
        let n = distance_m.len();
        if n < 2 || elevation_m.len() != n || curvature_1pm.len() != n {
            return Err(Error::InvalidTable {
                context: ctx,
                message: format!(
                    "a profile needs at least 2 samples with one elevation and one curvature each, got {n} distances, {} elevations and {} curvatures",
                    elevation_m.len(),
                    curvature_1pm.len()
                ),
            });
        }
        for i in 0..n {
            check_range(&ctx, &format!("distance_m[{i}]"), distance_m[i], -1e7, 1e7)?;
            check_range(
                &ctx,
                &format!("elevation_m[{i}]"),
                elevation_m[i],
                -500.0,
                9000.0,
            )?;
            check_range(
                &ctx,
                &format!("curvature_1pm[{i}]"),
                curvature_1pm[i],
                -1.0,
                1.0,
            )?;
            if i > 0 && distance_m[i] <= distance_m[i - 1] {
                return Err(Error::param(
                    &ctx,
                    format!("distance_m[{i}]"),
                    distance_m[i],
                    "expected distances that increase",
                ));
            }
        }
        Self::build(
            meta,
            distance_m,
            elevation_m,
            Some(curvature_1pm),
            None,
            1.0,
        )
    }

    fn build(
        meta: TrackMeta,
        d: &[f64],
        z: &[f64],
        curvature: Option<&[f64]>,
        heading_rad: Option<&[f64]>,
        grid_target_m: f64,
    ) -> Result<Self> {
        let lap = meta.lap_length_m;
        let cells = (lap / grid_target_m).round();
        // NaN counts as too many
        if !(0.0..MAX_GRID_POINTS as f64).contains(&cells) {
            return Err(Error::TooLarge {
                context: format!("track `{}`", meta.name),
                what: "grid points (one per metre of lap_length_m)".into(),
                size: cells,
                limit: MAX_GRID_POINTS,
                hint: "a shorter lap, or a road split into parts".into(),
            });
        }
        let n = (cells as usize).max(2);
        let grid = lap / n as f64;
        let closed = meta.closed_loop;
        let n_pts = if closed { n } else { n + 1 };
        let sample = |vals: &[f64]| -> Vec<f64> {
            (0..n_pts)
                .map(|i| interp_clamped(d, vals, i as f64 * grid))
                .collect()
        };
        let z_grid = sample(z);
        let w_z = ((meta.grade_smoothing_m / grid).round() as usize).max(1);
        let elevation = smooth_box(&smooth_box(&z_grid, w_z, closed), w_z, closed);
        let sin_grade: Vec<f64> = derivative(&elevation, grid, closed)
            .into_iter()
            .map(|g| g.clamp(-0.5, 0.5))
            .collect();
        let w_k = ((meta.curvature_smoothing_m / grid).round() as usize).max(1);
        let curv_raw = if let Some(k) = curvature {
            sample(k)
        } else if let Some(h) = heading_rad {
            // wrapped central differences of the heading on the grid: periodic and immune
            // to ±2π jumps
            let hg = sample(h);
            let m = hg.len();
            (0..m)
                .map(|i| {
                    let (a, b, span) = if closed {
                        ((i + m - 1) % m, (i + 1) % m, 2.0)
                    } else if i == 0 {
                        (0, 1, 1.0)
                    } else if i == m - 1 {
                        (m - 2, m - 1, 1.0)
                    } else {
                        (i - 1, i + 1, 2.0)
                    };
                    wrap_pi(hg[b] - hg[a]) / (span * grid)
                })
                .collect()
        } else {
            vec![0.0; n_pts]
        };
        let curvature_1pm = smooth_box(&smooth_box(&curv_raw, w_k, closed), w_k, closed);
        let nodes = (0..elevation.len())
            .map(|i| {
                let g = sin_grade[i];
                [elevation[i], g, (1.0 - g * g).sqrt(), curvature_1pm[i]]
            })
            .collect();
        Ok(Track {
            meta,
            grid_m: grid,
            inv_grid: 1.0 / grid,
            elevation_m: elevation,
            curvature_1pm,
            nodes,
            raw_distance_m: d.to_vec(),
            raw_elevation_m: z.to_vec(),
            raw_xy_m: None,
        })
    }

    /// Distance of a full run, laps × lap length [m].
    #[inline]
    pub fn run_distance_m(&self) -> f64 {
        self.meta.laps as f64 * self.meta.lap_length_m
    }

    /// Time limit of the run [s], if any: `time_limit_s`, else the run distance at
    /// `min_average_speed_kmh`.
    pub fn time_limit_s(&self) -> Option<f64> {
        self.meta.time_limit_s.or_else(|| {
            self.meta
                .min_average_speed_kmh
                .map(|kmh| self.run_distance_m() / (kmh / 3.6))
        })
    }

    /// Road properties at distance `s_m` from the start (laps wrap on closed tracks).
    /// Inlined always: a caller that reads one property computes only that one.
    #[inline(always)]
    pub fn at(&self, s_m: f64) -> TrackPoint {
        let n = self.elevation_m.len();
        let nf = n as f64;
        let (i0, i1, t) = if self.meta.closed_loop {
            let mut u = s_m * self.inv_grid;
            if !(0.0..nf).contains(&u) {
                u = u.rem_euclid(nf);
            }
            let i = (u as usize).min(n - 1);
            (i, if i + 1 == n { 0 } else { i + 1 }, u - i as f64)
        } else {
            // max/min, not clamp: a NaN position gives the start of the road, never a panic
            let u = (s_m * self.inv_grid).max(0.0).min(nf - 1.0);
            let i = (u as usize).min(n - 2);
            (i, i + 1, u - i as f64)
        };
        let (a, b) = (&self.nodes[i0], &self.nodes[i1]);
        TrackPoint {
            elevation_m: a[0] + t * (b[0] - a[0]),
            sin_grade: a[1] + t * (b[1] - a[1]),
            cos_grade: a[2] + t * (b[2] - a[2]),
            curvature_1pm: a[3] + t * (b[3] - a[3]),
        }
    }

    /// Smoothed elevation at `s_m` [m], continuous across laps on closed tracks.
    #[inline]
    pub fn elevation_m(&self, s_m: f64) -> f64 {
        self.at(s_m).elevation_m
    }

    /// Total climb of one lap of the smoothed profile [m].
    pub fn climb_per_lap_m(&self) -> f64 {
        let e = &self.elevation_m;
        let mut c: f64 = e.windows(2).map(|w| (w[1] - w[0]).max(0.0)).sum();
        if self.meta.closed_loop {
            c += (e[0] - e[e.len() - 1]).max(0.0);
        }
        c
    }

    /// Smoothed elevation range (min, max) [m].
    pub fn elevation_range_m(&self) -> (f64, f64) {
        self.elevation_m
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            })
    }

    /// Largest |curvature| [1/m].
    pub fn max_curvature_1pm(&self) -> f64 {
        self.curvature_1pm.iter().fold(0.0, |a, &k| a.max(k.abs()))
    }
}

/// Parses track metadata TOML, with the file name in errors.
pub fn parse_meta(path: &Path, text: &str) -> Result<TrackMeta> {
    crate::io::parse_toml(
        path,
        text,
        "track metadata (name, profile_csv, closed_loop, lap_length_m, …)",
    )
}

/// Checks the metadata ranges (docs/guide.md, "Limits"); `path` (the TOML, or the preset)
/// names the file in errors.
fn validate_meta(m: &TrackMeta, path: &Path) -> Result<()> {
    let c = format!("{} (track `{}`)", path.display(), m.name);
    if !(m.lap_length_m.is_finite() && m.lap_length_m > 0.0) {
        return Err(Error::param(
            &c,
            "lap_length_m",
            m.lap_length_m,
            "expected a finite lap length > 0 m",
        ));
    }
    check_range(&c, "lap_length_m", m.lap_length_m, 1.0, 1e6)?;
    if !(1..=1000).contains(&m.laps) {
        return Err(Error::param(
            &c,
            "laps",
            m.laps as f64,
            "expected 1 to 1000 laps",
        ));
    }
    if let Some(t) = m.time_limit_s {
        check_range(&c, "time_limit_s", t, 1e-3, 1e6)?;
    }
    if let Some(v) = m.min_average_speed_kmh {
        check_range(&c, "min_average_speed_kmh", v, 1e-3, 500.0)?;
    }
    check_range(&c, "grade_smoothing_m", m.grade_smoothing_m, 0.0, 10_000.0)?;
    check_range(
        &c,
        "curvature_smoothing_m",
        m.curvature_smoothing_m,
        0.0,
        10_000.0,
    )?;
    Ok(())
}

/// A size error of a track built from a file names that file.
fn with_context(mut e: Error, path: &Path) -> Error {
    if let Error::TooLarge { context, .. } = &mut e {
        *context = format!("{}: {context}", path.display());
    }
    e
}

/// Linear interpolation on increasing `x`, clamped.
pub fn interp_clamped(x: &[f64], y: &[f64], at: f64) -> f64 {
    let n = x.len();
    if at <= x[0] {
        return y[0];
    }
    if at >= x[n - 1] {
        return y[n - 1];
    }
    let i = x.partition_point(|&v| v <= at).saturating_sub(1).min(n - 2);
    let t = (at - x[i]) / (x[i + 1] - x[i]);
    y[i] + t * (y[i + 1] - y[i])
}

/// Centred moving average of width `w` samples (periodic when `wrap`, else shrinking at ends).
pub fn smooth_box(v: &[f64], w: usize, wrap: bool) -> Vec<f64> {
    let n = v.len();
    if w <= 1 || n < 3 {
        return v.to_vec();
    }
    let half = (w / 2) as isize;
    let mut out = vec![0.0; n];
    if wrap {
        // a window as wide as the loop averages the whole loop (found by the fuzzer: a
        // smoothing window longer than the lap indexed past the prefix sums)
        if 2 * half as usize + 1 >= n {
            let mean = v.iter().sum::<f64>() / n as f64;
            return vec![mean; n];
        }
        let mut prefix = vec![0.0; 3 * n + 1];
        for i in 0..3 * n {
            prefix[i + 1] = prefix[i] + v[i % n];
        }
        for (i, o) in out.iter_mut().enumerate() {
            let a = (i as isize + n as isize - half) as usize;
            let b = (i as isize + n as isize + half) as usize;
            *o = (prefix[b + 1] - prefix[a]) / (b + 1 - a) as f64;
        }
    } else {
        let mut prefix = vec![0.0; n + 1];
        for i in 0..n {
            prefix[i + 1] = prefix[i] + v[i];
        }
        for (i, o) in out.iter_mut().enumerate() {
            let h = half.min(i as isize).min((n - 1 - i) as isize);
            let a = (i as isize - h) as usize;
            let b = (i as isize + h) as usize;
            *o = (prefix[b + 1] - prefix[a]) / (b + 1 - a) as f64;
        }
    }
    out
}

/// Central-difference derivative on a uniform grid.
pub fn derivative(v: &[f64], h: f64, wrap: bool) -> Vec<f64> {
    let n = v.len();
    (0..n)
        .map(|i| {
            if wrap {
                (v[(i + 1) % n] - v[(i + n - 1) % n]) / (2.0 * h)
            } else if i == 0 {
                (v[1] - v[0]) / h
            } else if i == n - 1 {
                (v[n - 1] - v[n - 2]) / h
            } else {
                (v[i + 1] - v[i - 1]) / (2.0 * h)
            }
        })
        .collect()
}

/// Wraps an angle difference to (−π, π].
fn wrap_pi(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut x = a.rem_euclid(two_pi);
    if x > std::f64::consts::PI {
        x -= two_pi;
    }
    x
}

/// Unwraps a sequence of angles [rad] so that no step exceeds π.
pub fn unwrap_angles(a: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(a.len());
    let mut offset = 0.0;
    for (i, &v) in a.iter().enumerate() {
        if i > 0 {
            let prev = a[i - 1];
            let d = v - prev;
            if d > std::f64::consts::PI {
                offset -= 2.0 * std::f64::consts::PI;
            } else if d < -std::f64::consts::PI {
                offset += 2.0 * std::f64::consts::PI;
            }
        }
        out.push(v + offset);
    }
    out
}

fn heading_from_xy(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let raw: Vec<f64> = (0..n)
        .map(|i| {
            let (a, b) = if i + 1 < n { (i, i + 1) } else { (i - 1, i) };
            (y[b] - y[a]).atan2(x[b] - x[a])
        })
        .collect();
    unwrap_angles(&raw)
}

/// Earth radius of the local projection [m] (mean radius, IUGG).
pub const EARTH_RADIUS_M: f64 = 6_371_000.0;

/// A small step of latitude and longitude [°] as (east, north) metres in the local
/// equirectangular projection about a latitude whose cosine is `cos_lat0`:
/// e = Δλ·R·cos φ₀, n = Δφ·R (good to well under 1 % over a few kilometres).
#[inline]
pub fn east_north_m(dlat_deg: f64, dlon_deg: f64, cos_lat0: f64) -> (f64, f64) {
    (
        dlon_deg.to_radians() * EARTH_RADIUS_M * cos_lat0,
        dlat_deg.to_radians() * EARTH_RADIUS_M,
    )
}

fn project_latlon(lat: &[f64], lon: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let c = lat[0].to_radians().cos();
    lat.iter()
        .zip(lon)
        .map(|(la, lo)| east_north_m(la - lat[0], lo - lon[0], c))
        .unzip()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta(closed: bool, lap: f64) -> TrackMeta {
        TrackMeta {
            name: "t".into(),
            description: String::new(),
            source: String::new(),
            profile_csv: "t.csv".into(),
            closed_loop: closed,
            lap_length_m: lap,
            laps: 1,
            time_limit_s: None,
            min_average_speed_kmh: Some(25.0),
            standing_start: true,
            final_stop: true,
            grade_smoothing_m: 20.0,
            curvature_smoothing_m: 10.0,
        }
    }

    #[test]
    fn constant_grade_is_recovered() {
        let csv = "distance_m,elevation_m\n0,0\n1000,20\n";
        let t = Track::from_parts(meta(false, 1000.0), Path::new("t.csv"), csv).unwrap();
        let p = t.at(500.0);
        assert!((p.sin_grade - 0.02).abs() < 1e-9, "{}", p.sin_grade);
        assert!((t.elevation_m(500.0) - 10.0).abs() < 1e-6);
        assert!((t.time_limit_s().unwrap() - 144.0).abs() < 1e-9);
    }

    #[test]
    fn circle_has_curvature_one_over_radius() {
        let r = 50.0;
        let lap = 2.0 * std::f64::consts::PI * r;
        let mut csv = String::from("distance_m,elevation_m,x_m,y_m\n");
        let n = 400;
        for i in 0..=n {
            let s = lap * i as f64 / n as f64;
            let a = s / r;
            csv += &format!("{s},0,{},{}\n", r * a.cos(), r * a.sin());
        }
        let t = Track::from_parts(meta(true, lap), Path::new("t.csv"), &csv).unwrap();
        for s in [0.0, 10.0, 150.0, lap - 1.0, lap + 20.0] {
            let k = t.at(s).curvature_1pm;
            assert!((k - 1.0 / r).abs() < 2e-4, "κ({s}) = {k}");
        }
    }

    #[test]
    fn a_smoothing_window_longer_than_a_closed_lap_averages_the_lap() {
        let v: Vec<f64> = (0..31).map(f64::from).collect();
        let s = smooth_box(&v, 83, true);
        assert_eq!(s.len(), 31);
        assert!(s.iter().all(|x| x.is_finite()));
        let mut m = meta(true, 10.0);
        m.grade_smoothing_m = 61.0;
        let csv = "distance_m,elevation_m\n0,0\n5,1\n10,0\n";
        let t = Track::from_parts(m, Path::new("t.csv"), csv).unwrap();
        assert!(t.at(3.0).sin_grade.abs() < 1e-9);
    }

    #[test]
    fn non_monotone_distance_is_rejected_with_line() {
        let csv = "distance_m,elevation_m\n0,0\n5,1\n4,1\n";
        let e = Track::from_parts(meta(false, 5.0), Path::new("t.csv"), csv)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:4: column `distance_m`"), "{e}");
    }
}
