//! Reading a bed pressure record: a CSV file with exactly the columns `t,dp` (time in s,
//! bed pressure drop in Pa), uniformly sampled.

use super::PressureError;
use std::io::Read;
use std::path::Path;

/// The columns a pressure record must have, in this order and no others.
pub const COLUMNS: [&str; 2] = ["t", "dp"];

/// The largest relative deviation of one time step from the record's median step (and of the
/// record's sampling rate from an expected one) that still counts as uniform sampling.
pub const STEP_TOLERANCE: f64 = 1e-6;

/// A uniformly sampled bed pressure record.
#[derive(Debug, Clone, PartialEq)]
pub struct PressureRecord {
    /// Sample times (s), strictly increasing with a uniform step.
    pub t: Vec<f64>,
    /// Bed pressure drop at each time (Pa).
    pub dp: Vec<f64>,
    /// Sampling rate (Hz): the expected rate when one was given, else 1 / median step.
    pub fs: f64,
}

/// Reads a pressure record from a CSV file (see [`parse_record`] for the rules).
///
/// # Errors
/// [`PressureError::Io`] when the file cannot be opened, and every error of [`parse_record`].
pub fn read_record(path: &Path, expected_fs: Option<f64>) -> Result<PressureRecord, PressureError> {
    let file = std::fs::File::open(path).map_err(|source| PressureError::Io {
        path: path.display().to_string(),
        source,
    })?;
    parse_record(file, &path.display().to_string(), expected_fs)
}

/// Parses a pressure record from CSV text named `source` (for messages).
///
/// The header must be exactly `t,dp` (surrounding blanks are ignored; extra columns are
/// refused). Every value must be a finite number. The steps between successive times must all
/// lie within [`STEP_TOLERANCE`] (relative) of their median, which rejects gaps, repeated or
/// decreasing times; when `expected_fs` (Hz) is given, 1 / median step must match it to the
/// same tolerance.
///
/// # Errors
/// [`PressureError::Header`], [`PressureError::Csv`], [`PressureError::Field`],
/// [`PressureError::NotFinite`], [`PressureError::NonUniform`], [`PressureError::Rate`],
/// [`PressureError::Config`] (a non-positive `expected_fs`) and [`PressureError::TooShort`]
/// (fewer than two samples).
pub fn parse_record<R: Read>(
    reader: R,
    source: &str,
    expected_fs: Option<f64>,
) -> Result<PressureRecord, PressureError> {
    if let Some(fs) = expected_fs {
        if !(fs.is_finite() && fs > 0.0) {
            return Err(PressureError::Config {
                name: "fs",
                value: fs,
                allowed: "a finite sampling rate > 0 Hz",
            });
        }
    }
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(reader);
    let csv_error = |e: csv::Error| PressureError::Csv {
        source_name: source.to_string(),
        message: e.to_string(),
    };
    let header: Vec<String> = csv
        .headers()
        .map_err(csv_error)?
        .iter()
        .map(str::to_string)
        .collect();
    if header != COLUMNS {
        return Err(PressureError::Header {
            source_name: source.to_string(),
            found: header.join(","),
        });
    }
    let (mut t, mut dp, mut lines) = (Vec::new(), Vec::new(), Vec::new());
    for row in csv.records() {
        let row = row.map_err(csv_error)?;
        let line = row.position().map_or(0, |p| p.line());
        let value = |i: usize| -> Result<f64, PressureError> {
            let text = &row[i];
            let v: f64 = text.parse().map_err(|_| PressureError::Field {
                line,
                column: COLUMNS[i],
                value: text.to_string(),
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(PressureError::NotFinite {
                    line,
                    column: COLUMNS[i],
                    value: text.to_string(),
                })
            }
        };
        t.push(value(0)?);
        dp.push(value(1)?);
        lines.push(line);
    }
    if t.len() < 2 {
        return Err(PressureError::TooShort {
            samples: t.len(),
            needed: 2,
            what: "a sampling rate",
        });
    }
    let fs = check_uniform(&t, &lines, expected_fs)?;
    Ok(PressureRecord { t, dp, fs })
}

/// Checks the time column's uniform sampling; returns the sampling rate (Hz).
fn check_uniform(t: &[f64], lines: &[u64], expected_fs: Option<f64>) -> Result<f64, PressureError> {
    let steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let mut sorted = steps.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    if median <= 0.0 {
        return Err(PressureError::NonUniform {
            line: lines[1],
            t: t[1],
            step: steps[0],
            median_step: median,
        });
    }
    for (i, &step) in steps.iter().enumerate() {
        if ((step - median) / median).abs() > STEP_TOLERANCE {
            return Err(PressureError::NonUniform {
                line: lines[i + 1],
                t: t[i + 1],
                step,
                median_step: median,
            });
        }
    }
    let record_fs = 1.0 / median;
    match expected_fs {
        Some(fs) if ((record_fs - fs) / fs).abs() > STEP_TOLERANCE => Err(PressureError::Rate {
            record_fs,
            expected_fs: fs,
            line: lines[1],
            t: t[1],
        }),
        Some(fs) => Ok(fs),
        None => Ok(record_fs),
    }
}
