//! Error type of the library. Every variant carries the context a user needs to fix the
//! input: the file, the line or key, and what was expected.
//!
//! `Display` gives the whole message on one line. No variant reports a `source()`: the
//! operating system's reason is already part of the message of [`Error::Io`], and a chain
//! printer (anyhow's `{:#}`) would otherwise print it twice ("x.csv: No such file or
//! directory (os error 2): No such file or directory (os error 2)").

use std::fmt;
use std::path::PathBuf;

/// Result alias used throughout the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// All errors the library can return.
#[derive(Debug)]
pub enum Error {
    /// A file could not be read or written.
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A file was empty.
    EmptyFile { path: PathBuf, expected: String },
    /// A TOML or JSON file did not parse, or held an unknown or missing key.
    Parse { path: PathBuf, message: String },
    /// A CSV file lacks a required column.
    MissingColumn {
        path: PathBuf,
        column: String,
        expected: String,
    },
    /// A CSV cell is not a finite number or breaks a rule of its column.
    BadValue {
        path: PathBuf,
        line: usize,
        column: String,
        message: String,
    },
    /// A parameter is out of its physical range.
    InvalidParameter {
        context: String,
        key: String,
        value: f64,
        expected: String,
    },
    /// A table (efficiency map, OCV curve, …) is malformed.
    InvalidTable { context: String, message: String },
    /// An unknown preset name.
    UnknownPreset {
        kind: String,
        name: String,
        known: String,
    },
    /// An unknown name of something that is not a preset (an effect, a fit parameter).
    UnknownName {
        kind: String,
        name: String,
        known: String,
    },
    /// An input-derived size (grid points, steps, samples) is above its documented limit.
    TooLarge {
        /// What the size belongs to (a file, a setting).
        context: String,
        /// What is counted, e.g. "track grid points".
        what: String,
        /// The size the input asks for.
        size: f64,
        /// The limit (docs/guide.md, "Limits").
        limit: usize,
        /// How to get under it.
        hint: String,
    },
    /// A result holds a NaN or an infinity and is not written.
    NonFinite { what: String, key: String },
    /// No file of a campaign has a measured energy: there is nothing to score against.
    NothingMeasured { files: String },
    /// The simulation could not proceed (for example, a speed trace the vehicle cannot follow).
    Simulation(String),
    /// An optimiser setting or state is invalid.
    Optimizer(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io { path, source } => write!(f, "{}: {}", path.display(), io_reason(source)),
            Error::EmptyFile { path, expected } => write!(
                f,
                "{}: the file is empty (expected {expected})",
                path.display()
            ),
            Error::Parse { path, message } => write!(f, "{}: {message}", path.display()),
            Error::MissingColumn {
                path,
                column,
                expected,
            } => write!(
                f,
                "{}: missing column `{column}` (expected {expected})",
                path.display()
            ),
            Error::BadValue {
                path,
                line,
                column,
                message,
            } => write!(f, "{}:{line}: column `{column}`: {message}", path.display()),
            Error::InvalidParameter {
                context,
                key,
                value,
                expected,
            } => write!(
                f,
                "{context}: `{key}` = {}: {expected}",
                short_number(*value)
            ),
            Error::InvalidTable { context, message } => write!(f, "{context}: {message}"),
            Error::UnknownPreset { kind, name, known } => {
                write!(f, "unknown {kind} preset `{name}` (known: {known})")
            }
            Error::UnknownName { kind, name, known } => {
                write!(f, "unknown {kind} `{name}` (known: {known})")
            }
            Error::TooLarge {
                context,
                what,
                size,
                limit,
                hint,
            } => write!(
                f,
                "{context}: {} {what} is above the limit of {limit} (docs/guide.md, \"Limits\"){}",
                short_number(*size),
                if hint.is_empty() {
                    String::new()
                } else {
                    format!("; {hint}")
                }
            ),
            Error::NonFinite { what, key } => write!(
                f,
                "{what}: `{key}` is not a finite number; nothing was written (please report this \
                 with the inputs that produced it)"
            ),
            Error::NothingMeasured { files } => write!(
                f,
                "no measured energy in {files}: the log has no battery_power_w, nor \
                 battery_voltage_v with battery_current_a, so there is nothing to score the \
                 model against; map a power column, or voltage and current, with --mapping \
                 (docs/measurement.md)"
            ),
            Error::Simulation(m) => write!(f, "simulation: {m}"),
            Error::Optimizer(m) => write!(f, "optimiser: {m}"),
        }
    }
}

impl std::error::Error for Error {}

/// The operating system's reason, once: `No such file or directory (os error 2)`.
fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::InvalidData => format!("{e} (the file is not UTF-8 text)"),
        _ => e.to_string(),
    }
}

/// A number for a message: up to 6 significant digits, exponent form when huge or tiny, so
/// that 1e308 prints as `1e308`, not as 309 digits.
pub fn short_number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if (1e-4..1e6).contains(&a) {
        let s = format!("{x:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        // 7 significant digits, trailing zeros of the mantissa dropped: 1e308, 1.000934e7
        let s = format!("{x:.6e}");
        match s.split_once('e') {
            Some((m, e)) => {
                let m = if m.contains('.') {
                    m.trim_end_matches('0').trim_end_matches('.')
                } else {
                    m
                };
                format!("{m}e{e}")
            }
            None => s,
        }
    }
}

impl Error {
    /// Shorthand for [`Error::InvalidParameter`].
    pub fn param(
        context: impl Into<String>,
        key: impl Into<String>,
        value: f64,
        expected: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            context: context.into(),
            key: key.into(),
            value,
            expected: expected.into(),
        }
    }
}

/// Checks that `value` is finite and lies in `[lo, hi]`, naming `key` otherwise.
pub fn check_range(context: &str, key: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if !value.is_finite() || value < lo || value > hi {
        return Err(Error::param(
            context,
            key,
            value,
            format!(
                "expected a finite value in [{}, {}]",
                short_number(lo),
                short_number(hi)
            ),
        ));
    }
    Ok(())
}

/// Checks that `value` is finite and strictly positive, naming `key` otherwise.
pub fn check_positive(context: &str, key: &str, value: f64) -> Result<()> {
    if !value.is_finite() || value <= 0.0 {
        return Err(Error::param(
            context,
            key,
            value,
            "expected a finite value > 0",
        ));
    }
    Ok(())
}

/// Checks that `value` is finite and not negative, naming `key` otherwise.
pub fn check_non_negative(context: &str, key: &str, value: f64) -> Result<()> {
    if !value.is_finite() || value < 0.0 {
        return Err(Error::param(
            context,
            key,
            value,
            "expected a finite value >= 0",
        ));
    }
    Ok(())
}
