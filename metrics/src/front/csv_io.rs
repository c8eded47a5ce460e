//! Front-face particle records as CSV: header exactly `t,x,y,z,vx,vy,vz`, one row per particle
//! per frame, the rows of a frame share one `t` and frames follow in increasing `t`.
//!
//! Values are written in Rust's shortest round-trip form (f64 for t, f32 for the rest), so a
//! CSV exported from a binary record reads back to the same bits. A frame without particles
//! has no row and cannot be written (the export skips it and says so).

use super::record::{Frame, ParticleRecord};
use super::{FrontError, Result};
use std::io::{Read, Write};
use std::path::Path;

/// The header every front-face CSV has, in this order.
pub const CSV_HEADER: [&str; 7] = ["t", "x", "y", "z", "vx", "vy", "vz"];

/// Writes frames as CSV rows.
pub struct CsvWriter<W: Write> {
    out: csv::Writer<W>,
    last_t: Option<f64>,
}

impl<W: Write> CsvWriter<W> {
    /// Starts a CSV on `out` and writes the header.
    ///
    /// # Errors
    /// [`FrontError::Io`] when the header cannot be written.
    pub fn new(out: W) -> Result<Self> {
        let mut out = csv::Writer::from_writer(out);
        out.write_record(CSV_HEADER).map_err(csv_write_error)?;
        Ok(CsvWriter { out, last_t: None })
    }

    /// Writes one frame's rows; returns `false` (and writes nothing) for a frame with no
    /// particles, which CSV cannot hold.
    ///
    /// # Errors
    /// [`FrontError::Invalid`] when `t` is not finite or not after the previous frame's (the
    /// CSV could not be read back as the same frames); [`FrontError::Io`] on a write failure.
    pub fn write_frame(&mut self, frame: &Frame) -> Result<bool> {
        super::check_frame_time(frame.t, self.last_t)?;
        if frame.particles.is_empty() {
            return Ok(false);
        }
        let t = frame.t.to_string();
        for p in &frame.particles {
            let v = p.values().map(|x| x.to_string());
            self.out
                .write_record([t.as_str(), &v[0], &v[1], &v[2], &v[3], &v[4], &v[5]])
                .map_err(csv_write_error)?;
        }
        self.last_t = Some(frame.t);
        Ok(true)
    }

    /// Flushes and returns the underlying writer.
    ///
    /// # Errors
    /// [`FrontError::Io`] on a write failure.
    pub fn finish(self) -> Result<W> {
        self.out
            .into_inner()
            .map_err(|e| FrontError::io("flushing the CSV".to_string(), e.into_error()))
    }
}

fn csv_write_error(e: csv::Error) -> FrontError {
    FrontError::io("writing the CSV".to_string(), std::io::Error::other(e))
}

/// Reads a front-face CSV frame by frame (an iterator of `Result<Frame>`): rows of equal `t`
/// form a frame.
pub struct CsvReader<R: Read> {
    rows: csv::StringRecordsIntoIter<R>,
    origin: String,
    pending: Option<(f64, ParticleRecord)>,
    last_t: Option<(f64, u64)>,
    done: bool,
}

impl CsvReader<std::fs::File> {
    /// Opens a CSV file and checks its header.
    ///
    /// # Errors
    /// [`FrontError::Io`] when it cannot be opened, [`FrontError::Csv`] when its header is not
    /// exactly `t,x,y,z,vx,vy,vz`.
    pub fn open(path: &Path) -> Result<Self> {
        let file = std::fs::File::open(path)
            .map_err(|e| FrontError::io(format!("opening {}", path.display()), e))?;
        CsvReader::new(file, &path.display().to_string())
    }
}

impl<R: Read> CsvReader<R> {
    /// Reads CSV from `input`; `origin` names it in messages.
    ///
    /// # Errors
    /// [`FrontError::Csv`] when the header is not exactly `t,x,y,z,vx,vy,vz`.
    pub fn new(input: R, origin: &str) -> Result<Self> {
        let mut rd = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(input);
        let header = rd
            .headers()
            .map_err(|e| csv_error(origin, 1, "header", &e))?;
        let found: Vec<&str> = header.iter().collect();
        if found != CSV_HEADER {
            return Err(FrontError::Csv {
                origin: origin.to_string(),
                line: 1,
                column: "header".to_string(),
                message: format!(
                    "header is `{}`, expected exactly `{}`",
                    found.join(","),
                    CSV_HEADER.join(",")
                ),
            });
        }
        Ok(CsvReader {
            rows: rd.into_records(),
            origin: origin.to_string(),
            pending: None,
            last_t: None,
            done: false,
        })
    }

    /// The next row as (t, particle), `None` at the end.
    fn row(&mut self) -> Option<Result<(f64, ParticleRecord)>> {
        let rec = match self.rows.next()? {
            Ok(r) => r,
            Err(e) => {
                let line = e.position().map_or(0, |p| p.line());
                return Some(Err(csv_error(&self.origin, line, "row", &e)));
            }
        };
        let line = rec.position().map_or(0, |p| p.line());
        if rec.len() != CSV_HEADER.len() {
            return Some(Err(self.err(
                line,
                "row",
                format!("{} fields, expected {}", rec.len(), CSV_HEADER.len()),
            )));
        }
        let mut vals = [0f64; 7];
        for (k, (field, name)) in rec.iter().zip(CSV_HEADER).enumerate() {
            let parsed = if k == 0 {
                field.parse::<f64>().ok()
            } else {
                field.parse::<f32>().ok().map(f64::from)
            };
            match parsed {
                Some(v) if v.is_finite() => vals[k] = v,
                Some(_) => {
                    return Some(Err(self.err(
                        line,
                        name,
                        format!("value `{field}` is not finite (NaN or infinite)"),
                    )))
                }
                None => {
                    return Some(Err(self.err(
                        line,
                        name,
                        format!("value `{field}` is not a number"),
                    )))
                }
            }
        }
        let t = vals[0];
        if let Some((prev, prev_line)) = self.last_t {
            if t < prev {
                return Some(Err(self.err(
                    line,
                    "t",
                    format!(
                        "t = {t} s is earlier than t = {prev} s on line {prev_line}: times must not decrease"
                    ),
                )));
            }
        }
        self.last_t = Some((t, line));
        let v = |k: usize| vals[k] as f32;
        Some(Ok((
            t,
            ParticleRecord::from_values([v(1), v(2), v(3), v(4), v(5), v(6)]),
        )))
    }

    fn err(&self, line: u64, column: &str, message: String) -> FrontError {
        FrontError::Csv {
            origin: self.origin.clone(),
            line,
            column: column.to_string(),
            message,
        }
    }
}

fn csv_error(origin: &str, line: u64, column: &str, e: &csv::Error) -> FrontError {
    FrontError::Csv {
        origin: origin.to_string(),
        line,
        column: column.to_string(),
        message: e.to_string(),
    }
}

impl<R: Read> Iterator for CsvReader<R> {
    type Item = Result<Frame>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let (t, first) = match self.pending.take() {
            Some(p) => p,
            None => match self.row() {
                Some(Ok(p)) => p,
                Some(Err(e)) => {
                    self.done = true;
                    return Some(Err(e));
                }
                None => {
                    self.done = true;
                    return None;
                }
            },
        };
        let mut frame = Frame {
            t,
            particles: vec![first],
        };
        loop {
            match self.row() {
                Some(Ok((t2, p))) if t2 == t => frame.particles.push(p),
                Some(Ok(next)) => {
                    self.pending = Some(next);
                    break;
                }
                Some(Err(e)) => {
                    self.done = true;
                    return Some(Err(e));
                }
                None => {
                    self.done = true;
                    break;
                }
            }
        }
        Some(Ok(frame))
    }
}
