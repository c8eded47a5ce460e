//! Error type of the fluid crate: every variant names the offending field, its value and the
//! allowed range (or the file and what went wrong), so a log line is enough to find the cause.

use thiserror::Error;

/// Everything that can go wrong in the fluid solver.
#[derive(Debug, Error)]
pub enum FluidError {
    /// A numeric input lies outside its allowed range.
    #[error("{field} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// Name of the input (with its unit where it has one).
        field: String,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// The case file could not be read or parsed.
    #[error("case file {path}: {detail}")]
    Case {
        /// Path of the case file.
        path: String,
        /// What went wrong (parser message or missing table).
        detail: String,
    },
    /// A field received from the DEM side is outside its physical range.
    #[error("received {field} of cell {cell} (i,j,k = {ijk:?}) at step {step} is {value}: allowed {allowed}")]
    BadParticleField {
        /// Field name (eps_g, beta).
        field: &'static str,
        /// Linear cell index.
        cell: usize,
        /// Cell indices.
        ijk: [usize; 3],
        /// Coupling step.
        step: u64,
        /// The value.
        value: f64,
        /// Allowed range in words.
        allowed: &'static str,
    },
    /// The solution blew up (non-finite value after a step).
    #[error("non-finite {field} in cell {cell} (i,j,k = {ijk:?}) after step {step} at t = {t} s")]
    NonFinite {
        /// Field name.
        field: &'static str,
        /// Linear cell index.
        cell: usize,
        /// Cell indices.
        ijk: [usize; 3],
        /// Step index.
        step: u64,
        /// Time (s).
        t: f64,
    },
    /// The pressure solver did not reach its tolerance.
    #[error("pressure solver: relative residual {residual:e} after {iterations} iterations (tolerance {tolerance:e})")]
    PressureNotConverged {
        /// Final relative residual.
        residual: f64,
        /// Iterations done.
        iterations: usize,
        /// Requested tolerance.
        tolerance: f64,
    },
    /// The implicit viscous solve of the predictor did not reach its tolerance.
    #[error("implicit viscous solve of velocity component {component}: relative residual {residual:e} after {iterations} iterations")]
    ViscousNotConverged {
        /// Velocity component (0 x, 1 y, 2 z).
        component: usize,
        /// Iterations done.
        iterations: usize,
        /// Final relative residual.
        residual: f64,
    },
    /// A checkpoint file is unreadable or belongs to another grid.
    #[error("checkpoint {path}: {detail}")]
    Checkpoint {
        /// Path of the file.
        path: String,
        /// What is wrong.
        detail: String,
    },
    /// File output failed.
    #[error("writing {path}: {source}")]
    Io {
        /// Path of the file.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// An error of the coupling crate (transport, protocol, liveness).
    #[error(transparent)]
    Coupling(#[from] coupling::CouplingError),
    /// The scene file: unreadable, malformed, or a value out of range (the message names the
    /// key).
    #[error(transparent)]
    Scene(#[from] scene::SceneError),
}

/// Result alias of the fluid crate.
pub type Result<T> = std::result::Result<T, FluidError>;

/// Shorthand for [`FluidError::OutOfRange`].
pub(crate) fn out_of_range(
    field: impl Into<String>,
    value: f64,
    allowed: impl Into<String>,
) -> FluidError {
    FluidError::OutOfRange {
        field: field.into(),
        value,
        allowed: allowed.into(),
    }
}
