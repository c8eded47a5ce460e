//! The front-face particle record: every particle near the flat front face (z_p < 10 d_p in
//! the study), written frame by frame at the camera's rate (1000 Hz) by a run, read back by the
//! Froude-map pipeline.
//!
//! # Layout (little-endian, version 1)
//!
//! Header, 48 bytes:
//!
//! | bytes | field | type |
//! |---|---|---|
//! | 0..8 | magic `JBFRONT\0` | 8 bytes |
//! | 8..12 | version (1) | u32 |
//! | 12..16 | reserved (0) | u32 |
//! | 16..24 | particle diameter d_p, m | f64 |
//! | 24..32 | bed width W, m | f64 |
//! | 32..40 | record depth: particles with z_p below it are written, m | f64 |
//! | 40..48 | frame count; `u64::MAX` while streaming (the writer was not finished) | u64 |
//!
//! Then frames, each: marker `FRME` (4 bytes), t (f64, s), n (u32), then n records of
//! x, y, z, vx, vy, vz as f32 (24 bytes each).
//!
//! # Precision
//! Positions and velocities are f32: at the bed's 0.3 m scale an f32 position is resolved to
//! ~3e-8 m (2^-25 m), five orders of magnitude below the 2 d_p = 2.5 mm depth filter and the
//! W/40 = 7.1 mm windows; velocities to a relative 6e-8, far below the PIV's sub-pixel
//! accuracy. Time is f64 (frame times are compared for monotonicity and stay exact over long
//! runs). f32 halves the size of a 1000 Hz dump against f64.
//!
//! # Crash safety
//! Frames are only appended. A run that dies mid-frame leaves a file whose complete frames
//! are intact and whose last frame is short: [`RecordReader`] yields every complete frame,
//! stops at the short one and reports it through [`RecordReader::truncation`] (no error).
//! The frame marker catches a file whose frames are out of step (corruption, not a crash).

use super::{FrontError, Result};
use std::fs::File;
use std::io::{BufReader, BufWriter, ErrorKind, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The file's first eight bytes.
pub const MAGIC: [u8; 8] = *b"JBFRONT\0";
/// The format version this code writes and reads.
pub const VERSION: u32 = 1;
/// Bytes of the header.
pub const HEADER_BYTES: u64 = 48;
/// The marker in front of every frame.
pub const FRAME_MARKER: [u8; 4] = *b"FRME";
/// Bytes of a frame before its records (marker, t, n).
pub const FRAME_HEAD_BYTES: u64 = 16;
/// Bytes of one particle record.
pub const PARTICLE_BYTES: u64 = 24;
/// The frame count of a file whose writer was not finished.
pub const STREAMING: u64 = u64::MAX;

/// One particle in a frame, bed coordinates: x across the bed from its left wall (0..W), y up
/// from the distributor, z into the bed from the front face; m and m/s.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ParticleRecord {
    /// Position across the bed from the left wall, m.
    pub x: f32,
    /// Elevation above the distributor, m.
    pub y: f32,
    /// Distance from the front face into the bed, m.
    pub z: f32,
    /// Velocity along x, m/s.
    pub vx: f32,
    /// Velocity along y (up), m/s.
    pub vy: f32,
    /// Velocity along z, m/s.
    pub vz: f32,
}

impl ParticleRecord {
    /// The six values in file order (x, y, z, vx, vy, vz).
    pub fn values(&self) -> [f32; 6] {
        [self.x, self.y, self.z, self.vx, self.vy, self.vz]
    }

    /// The record from six values in file order.
    pub fn from_values(v: [f32; 6]) -> Self {
        ParticleRecord {
            x: v[0],
            y: v[1],
            z: v[2],
            vx: v[3],
            vy: v[4],
            vz: v[5],
        }
    }
}

/// The particles of one instant.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Frame {
    /// Simulated time, s.
    pub t: f64,
    /// The particles written at `t`.
    pub particles: Vec<ParticleRecord>,
}

/// What a record says about the run that wrote it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordHeader {
    /// Particle diameter d_p, m.
    pub particle_diameter: f64,
    /// Bed width W, m (x runs over 0..W).
    pub bed_width: f64,
    /// Particles with z_p below this were written, m (10 d_p in the study).
    pub record_depth: f64,
    /// Frames in the file, `None` while streaming (writer not finished).
    pub frame_count: Option<u64>,
}

impl RecordHeader {
    /// A header for a new record; `record_depth` is in m.
    ///
    /// # Errors
    /// [`FrontError::Invalid`] when a length is not finite and > 0.
    pub fn new(particle_diameter: f64, bed_width: f64, record_depth: f64) -> Result<Self> {
        for (field, v) in [
            ("particle_diameter", particle_diameter),
            ("bed_width", bed_width),
            ("record_depth", record_depth),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(FrontError::invalid(field, v, "finite and > 0 (m)"));
            }
        }
        Ok(RecordHeader {
            particle_diameter,
            bed_width,
            record_depth,
            frame_count: None,
        })
    }

    fn to_bytes(self) -> [u8; HEADER_BYTES as usize] {
        let mut b = [0u8; HEADER_BYTES as usize];
        b[0..8].copy_from_slice(&MAGIC);
        b[8..12].copy_from_slice(&VERSION.to_le_bytes());
        b[16..24].copy_from_slice(&self.particle_diameter.to_le_bytes());
        b[24..32].copy_from_slice(&self.bed_width.to_le_bytes());
        b[32..40].copy_from_slice(&self.record_depth.to_le_bytes());
        let count = self.frame_count.unwrap_or(STREAMING);
        b[40..48].copy_from_slice(&count.to_le_bytes());
        b
    }

    fn from_bytes(b: &[u8; HEADER_BYTES as usize], path: &Path) -> Result<Self> {
        let bad = |message: String| FrontError::Format {
            path: path.to_path_buf(),
            offset: 0,
            message,
        };
        if b[0..8] != MAGIC {
            return Err(bad(format!(
                "not a front-face record: magic {:?}, expected {:?}",
                String::from_utf8_lossy(&b[0..8]),
                String::from_utf8_lossy(&MAGIC)
            )));
        }
        let version = u32::from_le_bytes(b[8..12].try_into().expect("4 bytes"));
        if version != VERSION {
            return Err(bad(format!(
                "format version {version}, this program reads version {VERSION}"
            )));
        }
        let f = |r: std::ops::Range<usize>| f64::from_le_bytes(b[r].try_into().expect("8 bytes"));
        let count = u64::from_le_bytes(b[40..48].try_into().expect("8 bytes"));
        let mut h = RecordHeader::new(f(16..24), f(24..32), f(32..40))
            .map_err(|e| bad(format!("header: {e}")))?;
        h.frame_count = (count != STREAMING).then_some(count);
        Ok(h)
    }
}

/// Appends frames to a record file.
///
/// The header says "streaming" until [`RecordWriter::finish`] writes the frame count; a file
/// left by a crash is still readable up to its last complete frame.
pub struct RecordWriter {
    out: BufWriter<File>,
    header: RecordHeader,
    frames: u64,
    last_t: Option<f64>,
    path: PathBuf,
}

impl RecordWriter {
    /// Creates (or truncates) `path` and writes the header.
    ///
    /// # Errors
    /// [`FrontError::Io`] when the file cannot be created or written.
    pub fn create(path: &Path, header: RecordHeader) -> Result<Self> {
        let io = |e| FrontError::io(format!("creating {}", path.display()), e);
        let file = File::create(path).map_err(io)?;
        let mut out = BufWriter::new(file);
        let mut h = header;
        h.frame_count = None;
        out.write_all(&h.to_bytes()).map_err(io)?;
        Ok(RecordWriter {
            out,
            header: h,
            frames: 0,
            last_t: None,
            path: path.to_path_buf(),
        })
    }

    /// Reopens the record of a run resumed at time `t_keep` (s): keeps its frames with
    /// t <= `t_keep`, drops the later ones and any truncated tail, marks the header streaming
    /// again and appends after the kept frames. Returns the writer and the frames kept.
    ///
    /// # Errors
    /// [`FrontError::Invalid`] when the file's header is for another bed (d_p, W or record
    /// depth differ from `header`'s), [`FrontError::Format`] / [`FrontError::Io`] when it
    /// cannot be read or rewritten.
    pub fn resume(path: &Path, header: RecordHeader, t_keep: f64) -> Result<(Self, u64)> {
        let mut reader = RecordReader::open(path)?;
        let old = reader.header();
        for (field, a, b) in [
            (
                "particle_diameter",
                old.particle_diameter,
                header.particle_diameter,
            ),
            ("bed_width", old.bed_width, header.bed_width),
            ("record_depth", old.record_depth, header.record_depth),
        ] {
            if a != b {
                return Err(FrontError::invalid(
                    &format!("{} header {field} (m)", path.display()),
                    a,
                    &format!("the resumed run's {b} m"),
                ));
            }
        }
        let (mut keep_offset, mut kept, mut last_t) = (HEADER_BYTES, 0u64, None);
        // A truncated tail ends the iteration (dropped below); a corrupt frame is an error.
        for frame in reader.by_ref() {
            let frame = frame?;
            if frame.t > t_keep {
                break;
            }
            keep_offset += FRAME_HEAD_BYTES + frame.particles.len() as u64 * PARTICLE_BYTES;
            kept += 1;
            last_t = Some(frame.t);
        }
        drop(reader);
        let io = |e| FrontError::io(format!("resuming {}", path.display()), e);
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(io)?;
        file.set_len(keep_offset).map_err(io)?;
        file.seek(SeekFrom::Start(40)).map_err(io)?;
        file.write_all(&STREAMING.to_le_bytes()).map_err(io)?;
        file.seek(SeekFrom::End(0)).map_err(io)?;
        let mut h = header;
        h.frame_count = None;
        let writer = RecordWriter {
            out: BufWriter::new(file),
            header: h,
            frames: kept,
            last_t,
            path: path.to_path_buf(),
        };
        Ok((writer, kept))
    }

    /// The header being written.
    pub fn header(&self) -> RecordHeader {
        self.header
    }

    /// Appends one frame (buffered; [`RecordWriter::flush`] pushes it to the file).
    ///
    /// # Errors
    /// [`FrontError::Invalid`] when `t` is not finite or not after the previous frame's, or a
    /// frame has more than `u32::MAX` particles; [`FrontError::Io`] on a write failure.
    pub fn append(&mut self, frame: &Frame) -> Result<()> {
        super::check_frame_time(frame.t, self.last_t)?;
        let n = u32::try_from(frame.particles.len()).map_err(|_| {
            FrontError::invalid(
                "frame particle count",
                frame.particles.len() as f64,
                "<= u32::MAX",
            )
        })?;
        let io = |e| FrontError::io(format!("writing {}", self.path.display()), e);
        let mut head = [0u8; FRAME_HEAD_BYTES as usize];
        head[0..4].copy_from_slice(&FRAME_MARKER);
        head[4..12].copy_from_slice(&frame.t.to_le_bytes());
        head[12..16].copy_from_slice(&n.to_le_bytes());
        self.out.write_all(&head).map_err(io)?;
        for p in &frame.particles {
            let mut rec = [0u8; PARTICLE_BYTES as usize];
            for (k, v) in p.values().iter().enumerate() {
                rec[4 * k..4 * k + 4].copy_from_slice(&v.to_le_bytes());
            }
            self.out.write_all(&rec).map_err(io)?;
        }
        self.frames += 1;
        self.last_t = Some(frame.t);
        Ok(())
    }

    /// Pushes every appended frame to the operating system (a crash after this keeps them).
    ///
    /// # Errors
    /// [`FrontError::Io`] on a write failure.
    pub fn flush(&mut self) -> Result<()> {
        self.out
            .flush()
            .map_err(|e| FrontError::io(format!("flushing {}", self.path.display()), e))
    }

    /// Flushes, writes the frame count into the header and closes the file; returns the count.
    ///
    /// # Errors
    /// [`FrontError::Io`] on a write failure.
    pub fn finish(mut self) -> Result<u64> {
        self.flush()?;
        let io = |e| FrontError::io(format!("finishing {}", self.path.display()), e);
        let mut file = self.out.into_inner().map_err(|e| io(e.into_error()))?;
        file.seek(SeekFrom::Start(40)).map_err(io)?;
        file.write_all(&self.frames.to_le_bytes()).map_err(io)?;
        file.sync_all().map_err(io)?;
        Ok(self.frames)
    }
}

/// Where a record ended short: the frame a crash cut off.
#[derive(Clone, Debug, PartialEq)]
pub struct Truncation {
    /// Index of the incomplete frame (= the number of complete frames before it).
    pub frame: u64,
    /// Byte offset where the incomplete frame starts.
    pub offset: u64,
    /// Bytes of it present in the file.
    pub bytes_present: u64,
    /// Bytes a complete frame would have had (head only, when the head itself is short).
    pub bytes_expected: u64,
}

impl std::fmt::Display for Truncation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "record truncated: frame {} at byte {} has {} of {} bytes; it is skipped, the {} complete frames before it are kept",
            self.frame, self.offset, self.bytes_present, self.bytes_expected, self.frame
        )
    }
}

/// Reads a record file frame by frame (an iterator of `Result<Frame>`).
pub struct RecordReader {
    input: BufReader<File>,
    header: RecordHeader,
    path: PathBuf,
    offset: u64,
    frames: u64,
    truncation: Option<Truncation>,
    done: bool,
}

impl RecordReader {
    /// Opens `path` and reads its header.
    ///
    /// # Errors
    /// [`FrontError::Io`] when it cannot be read, [`FrontError::Format`] when the header is not
    /// a version-1 front-face record header.
    pub fn open(path: &Path) -> Result<Self> {
        let file = File::open(path)
            .map_err(|e| FrontError::io(format!("opening {}", path.display()), e))?;
        let mut input = BufReader::with_capacity(1 << 20, file);
        let mut b = [0u8; HEADER_BYTES as usize];
        let got = read_full(&mut input, &mut b)
            .map_err(|e| FrontError::io(format!("reading {}", path.display()), e))?;
        if got < b.len() {
            return Err(FrontError::Format {
                path: path.to_path_buf(),
                offset: 0,
                message: format!(
                    "{got} bytes, shorter than the {HEADER_BYTES}-byte header of a front-face record"
                ),
            });
        }
        let header = RecordHeader::from_bytes(&b, path)?;
        Ok(RecordReader {
            input,
            header,
            path: path.to_path_buf(),
            offset: HEADER_BYTES,
            frames: 0,
            truncation: None,
            done: false,
        })
    }

    /// The file's header.
    pub fn header(&self) -> RecordHeader {
        self.header
    }

    /// The incomplete last frame, once the iterator has reached it (`None`: none so far).
    pub fn truncation(&self) -> Option<&Truncation> {
        self.truncation.as_ref()
    }

    /// Complete frames read so far.
    pub fn frames_read(&self) -> u64 {
        self.frames
    }

    fn truncated(&mut self, present: u64, expected: u64) -> Option<Result<Frame>> {
        self.truncation = Some(Truncation {
            frame: self.frames,
            offset: self.offset,
            bytes_present: present,
            bytes_expected: expected,
        });
        self.done = true;
        None
    }

    fn format_error(&mut self, message: String) -> Option<Result<Frame>> {
        self.done = true;
        Some(Err(FrontError::Format {
            path: self.path.clone(),
            offset: self.offset,
            message,
        }))
    }

    fn next_frame(&mut self) -> Option<Result<Frame>> {
        let io = |e, path: &Path| FrontError::io(format!("reading {}", path.display()), e);
        let mut head = [0u8; FRAME_HEAD_BYTES as usize];
        let got = match read_full(&mut self.input, &mut head) {
            Ok(g) => g as u64,
            Err(e) => return Some(Err(io(e, &self.path))),
        };
        if got == 0 {
            self.done = true;
            return self.check_count();
        }
        if got < FRAME_HEAD_BYTES {
            return self.truncated(got, FRAME_HEAD_BYTES);
        }
        if head[0..4] != FRAME_MARKER {
            return self.format_error(format!(
                "frame {}: marker {:?}, expected {:?} (the file is corrupt, not merely truncated)",
                self.frames,
                String::from_utf8_lossy(&head[0..4]),
                String::from_utf8_lossy(&FRAME_MARKER)
            ));
        }
        let t = f64::from_le_bytes(head[4..12].try_into().expect("8 bytes"));
        let n = u32::from_le_bytes(head[12..16].try_into().expect("4 bytes")) as u64;
        let mut body = vec![0u8; (n * PARTICLE_BYTES) as usize];
        let got = match read_full(&mut self.input, &mut body) {
            Ok(g) => g as u64,
            Err(e) => return Some(Err(io(e, &self.path))),
        };
        if got < body.len() as u64 {
            return self.truncated(
                FRAME_HEAD_BYTES + got,
                FRAME_HEAD_BYTES + n * PARTICLE_BYTES,
            );
        }
        let particles = body
            .chunks_exact(PARTICLE_BYTES as usize)
            .map(|c| {
                let mut v = [0f32; 6];
                for (k, x) in v.iter_mut().enumerate() {
                    *x = f32::from_le_bytes(c[4 * k..4 * k + 4].try_into().expect("4 bytes"));
                }
                ParticleRecord::from_values(v)
            })
            .collect();
        self.offset += FRAME_HEAD_BYTES + n * PARTICLE_BYTES;
        self.frames += 1;
        Some(Ok(Frame { t, particles }))
    }

    fn check_count(&mut self) -> Option<Result<Frame>> {
        match self.header.frame_count {
            Some(c) if c != self.frames => {
                let frames = self.frames;
                self.format_error(format!(
                    "the header says {c} frames, the file holds {frames} complete frames"
                ))
            }
            _ => None,
        }
    }
}

impl Iterator for RecordReader {
    type Item = Result<Frame>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        self.next_frame()
    }
}

/// Reads until `buf` is full or the input ends; returns the bytes read.
fn read_full(input: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match input.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(k) => got += k,
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
}
