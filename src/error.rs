//! Error type of the library. Every variant carries the context a user needs to fix the
//! input: the file, the line or key, and what was expected.

use std::path::PathBuf;

/// Result alias used throughout the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// All errors the library can return.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file was empty.
    #[error("{path}: the file is empty (expected {expected})")]
    EmptyFile { path: PathBuf, expected: String },
    /// A TOML or JSON file did not parse, or held an unknown or missing key.
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    /// A CSV file lacks a required column.
    #[error("{path}: missing column `{column}` (expected {expected})")]
    MissingColumn {
        path: PathBuf,
        column: String,
        expected: String,
    },
    /// A CSV cell is not a finite number or breaks a rule of its column.
    #[error("{path}:{line}: column `{column}`: {message}")]
    BadValue {
        path: PathBuf,
        line: usize,
        column: String,
        message: String,
    },
    /// A parameter is out of its physical range.
    #[error("{context}: `{key}` = {value}: {expected}")]
    InvalidParameter {
        context: String,
        key: String,
        value: f64,
        expected: String,
    },
    /// A table (efficiency map, OCV curve, …) is malformed.
    #[error("{context}: {message}")]
    InvalidTable { context: String, message: String },
    /// An unknown preset name.
    #[error("unknown {kind} preset `{name}` (known: {known})")]
    UnknownPreset {
        kind: String,
        name: String,
        known: String,
    },
    /// The simulation could not proceed (for example, a speed trace the vehicle cannot follow).
    #[error("simulation: {0}")]
    Simulation(String),
    /// An optimiser setting or state is invalid.
    #[error("optimiser: {0}")]
    Optimizer(String),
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
            format!("expected a finite value in [{lo}, {hi}]"),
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
