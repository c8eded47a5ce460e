//! Bed pressure statistics of the jet-bed study (the paper's "Bed pressure drop" section):
//! from a uniformly sampled record of the bed pressure drop DP(t) (Pa),
//!
//! * the first `discard_s` seconds are dropped (start-up transient);
//! * the rest is cut into segments of `segment_s` seconds (the paper: 30 s cut into five
//!   6 s segments, the time over which its autocorrelation decays); each segment's mean and
//!   sample standard deviation are taken, and their means over the segments are reported with
//!   Student-t 95 % confidence half-widths (`t_{0.975, n-1} s / sqrt(n)`);
//! * the whole remaining record, smoothed by the sliding five-point trapezoidal filter
//!   ([`filter`]), gives the single-sided amplitude spectrum ([`spectrum`]) whose peak above
//!   f = 0 is the bubbling frequency;
//! * the whole remaining record, unfiltered, gives the autocorrelation function ([`acf`]).
//!
//! The paper applies the filter "first" to the signals before discussing the spectra; it does
//! not say whether its statistics and autocorrelation used the smoothed signal. Here only the
//! spectrum does: the filter's purpose there is to suppress high-frequency noise in the
//! spectrum, and smoothing would lower the reported standard deviation.

pub mod acf;
pub mod figures;
pub mod filter;
pub mod record;
pub mod resample;
pub mod segments;
pub mod spectrum;

pub use record::{parse_record, read_record, PressureRecord};

/// Why a pressure record could not be read or reduced.
#[derive(Debug, thiserror::Error)]
pub enum PressureError {
    /// The file cannot be opened or read.
    #[error("cannot read the pressure record {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The CSV text is malformed (e.g. a row with the wrong number of fields).
    #[error("{source_name}: malformed CSV: {message}")]
    Csv {
        /// The record's name.
        source_name: String,
        /// The CSV reader's message (with its line).
        message: String,
    },
    /// The header is not exactly `t,dp`.
    #[error("{source_name}: the header must be exactly the columns `t,dp` (t in s, dp in Pa), found `{found}`")]
    Header {
        /// The record's name.
        source_name: String,
        /// The header found.
        found: String,
    },
    /// A field is not a number.
    #[error("line {line}: column `{column}` = `{value}` is not a number")]
    Field {
        /// The file line (the header is line 1).
        line: u64,
        /// The column.
        column: &'static str,
        /// The text found.
        value: String,
    },
    /// A field is NaN or infinite.
    #[error("line {line}: column `{column}` = `{value}` is not finite (NaN or infinite values are not allowed)")]
    NotFinite {
        /// The file line (the header is line 1).
        line: u64,
        /// The column.
        column: &'static str,
        /// The text found.
        value: String,
    },
    /// The time column is not uniformly sampled at this row (a gap, a repeat, a jump back).
    #[error("line {line} (t = {t} s): gap or non-uniform time step {step} s, the record's median step is {median_step} s (allowed relative deviation {tol:e})", tol = record::STEP_TOLERANCE)]
    NonUniform {
        /// The file line of the later sample of the step.
        line: u64,
        /// That sample's time (s).
        t: f64,
        /// The step found (s).
        step: f64,
        /// The record's median step (s).
        median_step: f64,
    },
    /// A monitor's times do not increase (a repeated or reordered fluid step).
    #[error("sample {index} (t = {t} s) does not come after the one before it (t = {previous} s): the monitor's times must increase")]
    NotIncreasing {
        /// 1-based index of the sample among the monitor's data rows (row `index + 1` of its
        /// file, after the header).
        index: u64,
        /// Its time (s).
        t: f64,
        /// The previous sample's time (s).
        previous: f64,
    },
    /// The record's sampling rate disagrees with the one given.
    #[error("line {line} (t = {t} s): the record is sampled at {record_fs} Hz (1 / median step) but --fs is {expected_fs} Hz (allowed relative deviation {tol:e})", tol = record::STEP_TOLERANCE)]
    Rate {
        /// 1 / median step of the record (Hz).
        record_fs: f64,
        /// The rate given (Hz).
        expected_fs: f64,
        /// The file line of the record's second sample.
        line: u64,
        /// That sample's time (s).
        t: f64,
    },
    /// Too few samples for what was asked.
    #[error("the record has {samples} samples, {needed} are needed for {what}")]
    TooShort {
        /// Samples available.
        samples: usize,
        /// Samples needed.
        needed: usize,
        /// What needs them.
        what: &'static str,
    },
    /// A setting is out of range.
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    Config {
        /// The setting.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
}

/// How a record is reduced (all times in s, frequencies in Hz).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureConfig {
    /// Time dropped at the start (s): the first `round(discard_s Fs)` samples. Default 0.
    pub discard_s: f64,
    /// Segment length (s): `round(segment_s Fs)` samples each, a shorter tail dropped. Default 6.
    pub segment_s: f64,
    /// Largest autocorrelation lag (s), clamped to the record. Default 10 (the paper's figure).
    pub max_lag_s: f64,
    /// Lower cut-off (Hz) of the bubbling-frequency search, beyond always excluding f = 0.
    /// Default 0 (none).
    pub f_min_hz: f64,
}

impl Default for PressureConfig {
    fn default() -> Self {
        Self {
            discard_s: 0.0,
            segment_s: 6.0,
            max_lag_s: 10.0,
            f_min_hz: 0.0,
        }
    }
}

/// The bed pressure statistics of one record.
#[derive(Debug, Clone, PartialEq)]
pub struct PressureStats {
    /// Mean over the segments of the segment means (Pa).
    pub dp_mean: f64,
    /// Student-t 95 % confidence half-width of `dp_mean` (Pa; NaN with one segment).
    pub dp_mean_ci95: f64,
    /// Mean over the segments of the segment standard deviations (Pa).
    pub dp_std: f64,
    /// Student-t 95 % confidence half-width of `dp_std` (Pa; NaN with one segment).
    pub dp_std_ci95: f64,
    /// Bubbling frequency: the filtered spectrum's peak above f = 0 (Hz).
    pub f_bub: f64,
    /// Number of segments.
    pub segments: usize,
    /// Sampling rate (Hz).
    pub fs: f64,
    /// Samples after the discarded start (used by the spectrum and the autocorrelation).
    pub samples: usize,
    /// The per-segment statistics.
    pub segment_stats: Vec<segments::SegmentStats>,
    /// Single-sided amplitude spectrum of the filtered record (Hz, Pa).
    pub spectrum: spectrum::Spectrum,
    /// Autocorrelation of the unfiltered record (s, dimensionless).
    pub acf: acf::Autocorrelation,
}

/// Reduces a record to its bed pressure statistics (see the module documentation).
///
/// # Errors
/// [`PressureError::Config`] for a negative or non-finite `discard_s`, `max_lag_s` or
/// `f_min_hz`, a non-positive `segment_s` or one shorter than two samples;
/// [`PressureError::TooShort`] when less than one segment remains after the discarded start.
pub fn pressure_stats(
    record: &PressureRecord,
    config: &PressureConfig,
) -> Result<PressureStats, PressureError> {
    let fs = record.fs;
    check_config(config, fs)?;
    let skip = (config.discard_s * fs).round() as usize;
    let seg_len = (config.segment_s * fs).round() as usize;
    let x = record.dp.get(skip..).unwrap_or(&[]);
    if x.len() < seg_len {
        return Err(PressureError::TooShort {
            samples: x.len(),
            needed: seg_len,
            what: "one segment after the discarded start",
        });
    }
    let segment_stats = segments::segment_stats(x, seg_len);
    let means: Vec<f64> = segment_stats.iter().map(|s| s.mean).collect();
    let stds: Vec<f64> = segment_stats.iter().map(|s| s.std).collect();
    let (dp_mean, dp_mean_ci95) = segments::mean_ci95(&means);
    let (dp_std, dp_std_ci95) = segments::mean_ci95(&stds);
    let spectrum = spectrum::amplitude_spectrum(&filter::trapezoid5(x), fs);
    let f_bub = spectrum::peak_frequency(&spectrum, config.f_min_hz).unwrap_or(f64::NAN);
    let max_lag = (config.max_lag_s * fs).round() as usize;
    Ok(PressureStats {
        dp_mean,
        dp_mean_ci95,
        dp_std,
        dp_std_ci95,
        f_bub,
        segments: segment_stats.len(),
        fs,
        samples: x.len(),
        segment_stats,
        spectrum,
        acf: acf::autocorrelation(x, fs, max_lag),
    })
}

fn check_config(c: &PressureConfig, fs: f64) -> Result<(), PressureError> {
    let nonneg = |name, value: f64| {
        if value.is_finite() && value >= 0.0 {
            Ok(())
        } else {
            Err(PressureError::Config {
                name,
                value,
                allowed: "a finite value >= 0",
            })
        }
    };
    nonneg("discard_s", c.discard_s)?;
    nonneg("max_lag_s", c.max_lag_s)?;
    nonneg("f_min_hz", c.f_min_hz)?;
    if !(c.segment_s.is_finite() && c.segment_s * fs >= 1.5) {
        return Err(PressureError::Config {
            name: "segment_s",
            value: c.segment_s,
            allowed: "a finite length of at least two samples (>= 2 / Fs s)",
        });
    }
    Ok(())
}
