//! The front-face particle record of a coupled run on MPI ranks (`[coupling.front_record]`,
//! [`coupled_dem::front`]): when a frame falls due (the same fluid step on every rank), every
//! rank samples its owned particles near the front face and rank 0 gathers them, rank by rank,
//! and writes the frame to `<dem output>/front.bin` as one process would (the same records; in
//! rank order instead of one process's particle order).

use crate::comm::Comm;
use anyhow::Result;
use coupled_dem::front::{FrontDump, FrontRecordSection, FrontSampler, ParticleRecord};
use dem::sim::is_ghost;
use dem::{Scene, Simulation};
use std::path::Path;

/// Values sent per record: x, y, z, vx, vy, vz.
const VALUES: usize = 6;

/// This rank's part of the record: rank 0 writes it, every other rank only samples.
pub enum RanksFront {
    /// Rank 0: samples, gathers and writes.
    Writer(FrontDump),
    /// The other ranks: sample and send to rank 0.
    Sampler(FrontSampler),
}

impl RanksFront {
    /// The record of `scene` (from `scene_path`) in `out` on rank `rank`, resumed at
    /// `resumed_at` (s) as [`FrontDump::open`] resumes.
    ///
    /// # Errors
    /// As [`FrontDump::open`] (rank 0) and [`FrontSampler::new`].
    pub fn open(
        rank: usize,
        scene: &Scene,
        scene_path: &Path,
        spec: FrontRecordSection,
        out: &Path,
        resumed_at: Option<f64>,
    ) -> Result<Self> {
        Ok(match rank {
            0 => Self::Writer(FrontDump::open(scene, scene_path, spec, out, resumed_at)?),
            _ => Self::Sampler(FrontSampler::new(scene, scene_path, spec, resumed_at)?),
        })
    }

    fn sampler(&self) -> &FrontSampler {
        match self {
            Self::Writer(d) => d.sampler(),
            Self::Sampler(s) => s,
        }
    }

    /// After a fluid step ending at `t` (s): when a frame is due, rank 0 writes the owned
    /// particles of every rank's `sim` within the record's depth. Collective.
    ///
    /// # Errors
    /// When rank 0 cannot write the record.
    pub fn after_step(&mut self, t: f64, sim: &Simulation, comm: &Comm) -> Result<()> {
        if !self.sampler().due(t) {
            return Ok(());
        }
        let mine = self.sampler().records(sim, |i| !is_ghost(&sim.ghost, i));
        let flat: Vec<f32> = mine.iter().flat_map(ParticleRecord::values).collect();
        let parts = comm.gather_to_root(&flat);
        match self {
            Self::Writer(d) => {
                let particles = parts
                    .iter()
                    .flat_map(|p| p.chunks_exact(VALUES))
                    .map(|v| ParticleRecord::from_values(v.try_into().expect("six values")))
                    .collect();
                d.write(t, particles)
            }
            Self::Sampler(s) => {
                s.taken(t);
                Ok(())
            }
        }
    }

    /// Pushes the written frames to the file (rank 0; at every checkpoint).
    ///
    /// # Errors
    /// When the file cannot be written.
    pub fn flush(&mut self) -> Result<()> {
        match self {
            Self::Writer(d) => d.flush(),
            Self::Sampler(_) => Ok(()),
        }
    }

    /// Closes the record (rank 0: writes the frame count).
    ///
    /// # Errors
    /// When the file cannot be written.
    pub fn finish(self) -> Result<()> {
        match self {
            Self::Writer(d) => d.finish().map(|_| ()),
            Self::Sampler(_) => Ok(()),
        }
    }
}
