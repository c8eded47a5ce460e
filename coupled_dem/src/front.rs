//! The front-face particle record of a coupled run (opt-in: `[coupling.front_record]`): every
//! particle with z_p < depth d_p, in bed coordinates, written to `<dem output>/front.bin` at
//! `rate_hz` (the paper: z_p < 10 d_p at 1000 Hz). `jetbed report front` reads it.

use crate::bed::{bed_geometry, BedGeometry};
use anyhow::{Context, Result};
use dem::{Scene, Simulation};
use metrics::front::{Frame, ParticleRecord, RecordHeader, RecordWriter};
use std::path::Path;

pub use scene::FrontRecordSection;

/// The record being written during a run.
pub struct FrontDump {
    writer: RecordWriter,
    bed: BedGeometry,
    z_max: f64,
    rate_hz: f64,
    /// Index of the next frame: it is written once t >= next / rate_hz.
    next: u64,
}

/// The file name inside the DEM output folder (`<run>/dem/front.bin`).
pub const FILE: &str = "front.bin";

/// The frame index at or before `t` (s), with a margin of 1e-6 frame for the rounding of
/// accumulated step times.
fn frame_index(t: f64, rate_hz: f64) -> u64 {
    (t * rate_hz + 1e-6).floor().max(0.0) as u64
}

impl FrontDump {
    /// Starts the record of `scene` in `out`; for a run resumed at time `t` (s), keeps the
    /// existing record's frames up to `t` and appends after them.
    ///
    /// # Errors
    /// When the settings are out of range, the scene has no jet bed or no single d_p, or the
    /// file cannot be written (or, on resume, is another bed's record).
    pub fn open(
        scene: &Scene,
        scene_path: &Path,
        spec: FrontRecordSection,
        out: &Path,
        resumed_at: Option<f64>,
    ) -> Result<Self> {
        let bed = bed_geometry(scene, scene_path).context("coupling.front_record")?;
        let z_max = spec.depth * bed.particle_diameter;
        let header = RecordHeader::new(bed.particle_diameter, bed.width, z_max)?;
        let path = out.join(FILE);
        let (writer, next) = match resumed_at {
            Some(t) if path.exists() => {
                let (w, _) = RecordWriter::resume(&path, header, t)?;
                (w, frame_index(t, spec.rate_hz) + 1)
            }
            Some(t) => (
                RecordWriter::create(&path, header)?,
                frame_index(t, spec.rate_hz) + 1,
            ),
            None => (RecordWriter::create(&path, header)?, 1),
        };
        Ok(FrontDump {
            writer,
            bed,
            z_max,
            rate_hz: spec.rate_hz,
            next,
        })
    }

    /// After a fluid step ending at `t` (s): writes the particles of `sim` when `t` has reached
    /// the next frame time.
    ///
    /// # Errors
    /// When the record cannot be written.
    pub fn after_step(&mut self, t: f64, sim: &Simulation) -> Result<()> {
        if frame_index(t, self.rate_hz) < self.next {
            return Ok(());
        }
        let p = &sim.particles;
        let particles = p
            .position
            .iter()
            .zip(&p.velocity)
            .filter(|(x, _)| x[2] < self.z_max)
            .map(|(x, v)| {
                let b = self.bed.bed_coordinates(*x);
                ParticleRecord {
                    x: b[0] as f32,
                    y: b[1] as f32,
                    z: b[2] as f32,
                    vx: v[0] as f32,
                    vy: v[1] as f32,
                    vz: v[2] as f32,
                }
            })
            .collect();
        self.writer.append(&Frame { t, particles })?;
        self.next = frame_index(t, self.rate_hz) + 1;
        Ok(())
    }

    /// Pushes the written frames to the file (at every checkpoint: a resume keeps them).
    ///
    /// # Errors
    /// When the file cannot be written.
    pub fn flush(&mut self) -> Result<()> {
        Ok(self.writer.flush()?)
    }

    /// Writes the frame count and closes the record; returns the count.
    ///
    /// # Errors
    /// When the file cannot be written.
    pub fn finish(self) -> Result<u64> {
        Ok(self.writer.finish()?)
    }
}
