//! Front-face particle velocity, the simulation's analogue of the paper's PIV: records of the
//! particles near the flat front face ([`record`], [`csv_io`]), the Froude-number map on the
//! PIV's 50 %-overlapping interrogation windows ([`froude`], [`windows`]), the jet penetration
//! read off its Fr = 0.15 isoline at y = 8 cm ([`penetration`], [`isoline`]) and the figure
//! ([`figure`]).
//!
//! Bed coordinates throughout: x across the bed from its left wall (0..W), y up from the
//! distributor, z into the bed from the front face; s, m, m/s.

pub mod csv_io;
pub mod figure;
pub mod froude;
pub mod isoline;
pub mod penetration;
pub mod record;
pub mod windows;

pub use froude::{front_map, FrontMap, FroudeSettings, TimeAverage};
pub use penetration::Penetration;
pub use record::{Frame, ParticleRecord, RecordHeader, RecordReader, RecordWriter};

use std::path::PathBuf;

/// Why a front-face record could not be read, written or reduced.
#[derive(Debug, thiserror::Error)]
pub enum FrontError {
    /// An operating-system I/O failure.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A binary record that is not in the format (bad magic, version, corrupt frame).
    #[error("{path} at byte {offset}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// Byte offset of the problem.
        offset: u64,
        /// What is wrong.
        message: String,
    },
    /// A CSV row or header that is not a front-face record.
    #[error("{origin} line {line}, column {column}: {message}")]
    Csv {
        /// The file.
        origin: String,
        /// 1-based line (the header is line 1).
        line: u64,
        /// The column's name (`header` or `row` for the whole header / row).
        column: String,
        /// What is wrong.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("{field} = {value} is not allowed: must be {allowed}")]
    Invalid {
        /// The setting or quantity.
        field: String,
        /// Its value.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// A particle of a frame outside the bed the settings describe.
    #[error("frame {frame} (t = {t} s), particle {index}: {field} = {value} m is outside {allowed}: the record does not match the bed geometry given (scene)")]
    OutsideBed {
        /// Frame index.
        frame: u64,
        /// Frame time, s.
        t: f64,
        /// Particle index in the frame.
        index: usize,
        /// The coordinate (`x`, `y`, `z`).
        field: &'static str,
        /// Its value, m.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// A frame whose time does not follow the previous one's.
    #[error("frame {frame}: t = {t} s does not follow the previous frame's t = {previous} s (times must increase)")]
    TimeOrder {
        /// Frame index.
        frame: u64,
        /// Its time, s.
        t: f64,
        /// The previous frame's time, s.
        previous: f64,
    },
    /// The figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
}

impl FrontError {
    /// An [`FrontError::Io`] with its context.
    pub fn io(context: String, source: std::io::Error) -> Self {
        FrontError::Io { context, source }
    }

    /// An [`FrontError::Invalid`] for `field` = `value`, allowed `allowed`.
    pub fn invalid(field: &str, value: f64, allowed: &str) -> Self {
        FrontError::Invalid {
            field: field.to_string(),
            value,
            allowed: allowed.to_string(),
        }
    }
}

/// Results of this module.
pub type Result<T> = std::result::Result<T, FrontError>;

/// The check every writer of frames makes: a frame's time `t` (s) is finite and after the
/// previous frame's (`previous`), so the frames read back in the order they were written.
///
/// # Errors
/// [`FrontError::Invalid`] naming `frame t` and what it must be.
pub fn check_frame_time(t: f64, previous: Option<f64>) -> Result<()> {
    if !t.is_finite() {
        return Err(FrontError::invalid("frame t", t, "finite (s)"));
    }
    match previous {
        Some(prev) if t <= prev => Err(FrontError::invalid(
            "frame t",
            t,
            &format!("> the previous frame's t = {prev} s (times increase)"),
        )),
        _ => Ok(()),
    }
}
