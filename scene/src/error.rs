//! Errors of reading a scene: each names the key, the value found and what is allowed.

use thiserror::Error;

/// Everything that can be wrong with a scene file.
#[derive(Debug, Error)]
pub enum SceneError {
    /// A value outside its allowed range, or a key missing where another needs it.
    #[error("invalid value for `{field}`: {value} (allowed: {allowed})")]
    Field {
        /// Dotted key in the scene file, e.g. `fluid.grid.dx`, with its unit where it has one.
        field: String,
        /// The value found, as written (or `absent`).
        value: String,
        /// The allowed range or set of values.
        allowed: String,
    },
    /// Syntax, unknown keys, missing keys and wrong types (the parser's message names the key
    /// and the line).
    #[error("scene file {path}: {message}")]
    Parse {
        /// Path of the scene file (or what the text is).
        path: String,
        /// The parser's message.
        message: String,
    },
    /// The file could not be read.
    #[error("reading scene {path}: {source}")]
    Io {
        /// Path of the file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A DEM section out of range (the DEM's own validation).
    #[error(transparent)]
    Dem(#[from] dem::DemError),
}

/// Shorthand for [`SceneError::Field`].
pub fn field(
    field: impl Into<String>,
    value: impl ToString,
    allowed: impl Into<String>,
) -> SceneError {
    SceneError::Field {
        field: field.into(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

/// Result of this crate.
pub type Result<T> = std::result::Result<T, SceneError>;

/// Error unless `v` is finite and > 0.
pub fn positive(key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(field(key, v, "> 0 (finite)"))
    }
}

/// Error unless `v` is finite and >= 0.
pub fn nonneg(key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(field(key, v, ">= 0 (finite)"))
    }
}

/// Error unless lo <= v <= hi (finite).
pub fn within(key: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(field(key, v, format!("[{lo}, {hi}]")))
    }
}

/// Error unless every component is finite.
pub fn finite3(key: &str, v: [f64; 3]) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(field(key, format!("{v:?}"), "finite components"))
    }
}
