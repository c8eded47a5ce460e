//! The front-face particle record of a coupled run (opt-in: `[coupling.front_record]`): every
//! particle with z_p < depth d_p, in bed coordinates, written to `<dem output>/front.bin` at
//! `rate_hz` (the paper: z_p < 10 d_p at 1000 Hz). `jetbed report front` reads it.

use crate::bed::{bed_geometry, BedGeometry};
use anyhow::{Context, Result};
use dem::{Scene, Simulation};
pub use metrics::front::ParticleRecord;
use metrics::front::{Frame, RecordHeader, RecordWriter};
use std::path::Path;

pub use scene::FrontRecordSection;

/// When the frames fall due and what goes in them: the same on every rank of a run on MPI
/// ranks (each samples its own particles; one rank writes, [`FrontDump`]).
pub struct FrontSampler {
    bed: BedGeometry,
    z_max: f64,
    rate_hz: f64,
    /// Index of the next frame: it is due once t >= next / rate_hz.
    next: u64,
}

/// The record being written during a run.
pub struct FrontDump {
    writer: RecordWriter,
    sampler: FrontSampler,
}

/// The file name inside the DEM output folder (`<run>/dem/front.bin`).
pub const FILE: &str = "front.bin";

/// The frame index at or before `t` (s), with a margin of 1e-6 frame for the rounding of
/// accumulated step times.
fn frame_index(t: f64, rate_hz: f64) -> u64 {
    (t * rate_hz + 1e-6).floor().max(0.0) as u64
}

impl FrontSampler {
    /// The sampler of `scene`'s record; for a run resumed at time `t` (s), the first frame
    /// due is the one after `t`.
    ///
    /// # Errors
    /// When the scene has no jet bed or no single d_p.
    pub fn new(
        scene: &Scene,
        scene_path: &Path,
        spec: FrontRecordSection,
        resumed_at: Option<f64>,
    ) -> Result<Self> {
        let bed = bed_geometry(scene, scene_path).context("coupling.front_record")?;
        Ok(FrontSampler {
            z_max: spec.depth * bed.particle_diameter,
            bed,
            rate_hz: spec.rate_hz,
            next: resumed_at.map_or(1, |t| frame_index(t, spec.rate_hz) + 1),
        })
    }

    /// The record's header (d_p, bed width, depth).
    ///
    /// # Errors
    /// Out-of-range settings.
    pub fn header(&self) -> Result<RecordHeader> {
        Ok(RecordHeader::new(
            self.bed.particle_diameter,
            self.bed.width,
            self.z_max,
        )?)
    }

    /// Whether a frame is due after a fluid step ending at `t` (s).
    pub fn due(&self, t: f64) -> bool {
        frame_index(t, self.rate_hz) >= self.next
    }

    /// The records of the particles of `sim` that `keep` selects (by index; a rank keeps its
    /// owned ones) lying within the record's depth, in their order, in bed coordinates.
    pub fn records(&self, sim: &Simulation, keep: impl Fn(usize) -> bool) -> Vec<ParticleRecord> {
        let p = &sim.particles;
        (0..p.len())
            .filter(|&i| keep(i) && p.position[i][2] < self.z_max)
            .map(|i| {
                let (x, v) = (p.position[i], p.velocity[i]);
                let b = self.bed.bed_coordinates(x);
                ParticleRecord {
                    x: b[0] as f32,
                    y: b[1] as f32,
                    z: b[2] as f32,
                    vx: v[0] as f32,
                    vy: v[1] as f32,
                    vz: v[2] as f32,
                }
            })
            .collect()
    }

    /// Marks the frame of `t` (s) as taken: the next is due one frame period later.
    pub fn taken(&mut self, t: f64) {
        self.next = frame_index(t, self.rate_hz) + 1;
    }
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
        let sampler = FrontSampler::new(scene, scene_path, spec, resumed_at)?;
        let header = sampler.header()?;
        let path = out.join(FILE);
        let writer = match resumed_at {
            Some(t) if path.exists() => RecordWriter::resume(&path, header, t)?.0,
            _ => RecordWriter::create(&path, header)?,
        };
        Ok(FrontDump { writer, sampler })
    }

    /// The record's sampler (when frames fall due, what goes in them).
    pub fn sampler(&self) -> &FrontSampler {
        &self.sampler
    }

    /// After a fluid step ending at `t` (s): writes the particles of `sim` when `t` has reached
    /// the next frame time.
    ///
    /// # Errors
    /// When the record cannot be written.
    pub fn after_step(&mut self, t: f64, sim: &Simulation) -> Result<()> {
        if self.sampler.due(t) {
            let particles = self.sampler.records(sim, |_| true);
            self.write(t, particles)?;
        }
        Ok(())
    }

    /// Writes the frame of `t` (s) with `particles` (gathered from a run's ranks) and marks it
    /// taken.
    ///
    /// # Errors
    /// When the record cannot be written.
    pub fn write(&mut self, t: f64, particles: Vec<ParticleRecord>) -> Result<()> {
        self.writer.append(&Frame { t, particles })?;
        self.sampler.taken(t);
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
