//! Errors of the DEM crate: each names the field or stage, the offending value and what is allowed.

use thiserror::Error;

/// Everything that can go wrong while reading a scene, building a run or stepping it.
#[derive(Debug, Error)]
pub enum DemError {
    /// A scene or input value outside its allowed range.
    #[error("invalid value for `{field}`: {value} (allowed: {allowed})")]
    InvalidField {
        /// Dotted path of the field in the scene file, e.g. `contact.restitution`.
        field: String,
        /// The value found, as written.
        value: String,
        /// The allowed range or set of values.
        allowed: String,
    },
    /// The scene file could not be parsed (syntax, missing field, unknown key, wrong type).
    #[error("scene file {path}: {message}")]
    SceneParse {
        /// Path of the scene file.
        path: String,
        /// The parser's message, which names the key and line.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{context}: {source}")]
    Io {
        /// What was being done, with the path.
        context: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A particle input file (LIGGGHTS data file) is malformed.
    #[error("particle file {path}, line {line}: {message}")]
    ParticleFile {
        /// Path of the file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Insertion could not place the requested particles.
    #[error("insertion `{which}`: {message}")]
    Insertion {
        /// Which insertion block (index and type).
        which: String,
        /// What went wrong and what to change.
        message: String,
    },
    /// The run became unstable; the message is a diagnosis (particle, position, what to change).
    #[error("simulation unstable at step {step} (t = {time:.6e} s): {diagnosis}")]
    Unstable {
        /// Step at which the instability was detected.
        step: u64,
        /// Simulated time, s.
        time: f64,
        /// Which particle, where, and what to change.
        diagnosis: String,
    },
    /// A checkpoint file is unreadable or belongs to another build of the state format.
    #[error("checkpoint {path}: {message}")]
    Checkpoint {
        /// Path of the checkpoint.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// Work stopped by the caller's stop flag before it finished (what it keeps, if anything,
    /// is the caller's: a run's checkpoint, a bed generation's resume files).
    #[error("stopped on request before the work finished")]
    Stopped,
}

/// Result alias of the DEM crate.
pub type Result<T> = std::result::Result<T, DemError>;

impl DemError {
    /// Shorthand for [`DemError::InvalidField`].
    pub fn field(
        field: impl Into<String>,
        value: impl ToString,
        allowed: impl Into<String>,
    ) -> Self {
        DemError::InvalidField {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// Shorthand for [`DemError::Io`].
    pub fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        DemError::Io {
            context: context.into(),
            source,
        }
    }
}
