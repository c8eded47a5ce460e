//! Checkpoints of a run on R ranks: one file per rank ([`SetFiles`]: `DIR/rank_K.bin` for the
//! DEM-only program, `DIR/step_K.rank_R.bin` for step K of a coupled run) holding that rank's
//! whole part of the run (its `dem` simulation with owned particles, ghosts, lists,
//! tangential histories and fluid forces; the ghost mask; the boxes; the ghost exchange plan; the scene text), and a marker
//! (`DIR/checkpoint.txt`, or `DIR/step_K.txt`), written by rank 0 after every rank has written
//! its file, which makes the set complete (`ranks R` and what the caller records: the DEM step
//! and time, or the fluid step and time of a coupled run). A resumed run on the same R ranks
//! continues bitwise as the uninterrupted one would: every rank takes back exactly its state,
//! and the next step starts from the same lists, ghosts and cuts.
//!
//! A set written by R ranks resumes on any number of ranks ([`load`]): on R, bitwise; on
//! another count, every rank reads the whole set and the run is cut anew
//! ([`crate::rank::RankSim::redistributed`]): the same particles, velocities, stored forces
//! and tangential histories, on new boxes, so it continues as the uninterrupted run up to the
//! reassociation of force sums that any change of decomposition brings (docs/mpi.md).

use crate::comm::Comm;
use anyhow::{bail, Context, Result};
use dem::Simulation;
pub use rank_set::set::{
    marker_ranks, prune_steps, rank_ext, rank_files_in, read_rank, read_whole, same_scene,
    RankState, SetFiles, FORMAT_VERSION,
};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes this rank's part as `files` and, once every rank has written its own, the marker
/// (rank 0): `ranks R` and then `record` (lines the caller keeps with the set). The previous
/// set under the same names stays readable until the marker is replaced: the rank files are
/// written under temporary names and renamed only after every rank has written.
///
/// # Errors
/// I/O errors (naming the file) on any rank; every rank then fails together.
pub fn save(comm: &Comm, files: &SetFiles, state: &RankState, record: &str) -> Result<()> {
    let dir = &files.dir;
    let written = (|| -> Result<PathBuf> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let tmp = files.rank_file(state.rank).with_extension("tmp");
        // streamed to the file: a rank's state is not assembled in memory first (at 3.7M
        // beads a rank's bytes are ~0.5 GB)
        let f =
            std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        let mut w = std::io::BufWriter::new(f);
        bincode::serialize_into(&mut w, state)
            .with_context(|| format!("writing {}", tmp.display()))?;
        w.flush()
            .with_context(|| format!("writing {}", tmp.display()))?;
        Ok(tmp)
    })();
    let failed = comm.max(if written.is_err() { 1.0 } else { 0.0 });
    let tmp = match written {
        Err(e) => return Err(e),
        Ok(_) if failed > 0.0 => bail!(
            "rank {}: another rank could not write its checkpoint file",
            comm.rank
        ),
        Ok(t) => t,
    };
    // every rank has its new file: drop the old marker, rename, then mark the new set
    if comm.rank == 0 {
        let _ = std::fs::remove_file(files.marker());
    }
    comm.barrier();
    let file = files.rank_file(state.rank);
    std::fs::rename(&tmp, &file).with_context(|| format!("renaming to {}", file.display()))?;
    comm.barrier();
    if comm.rank == 0 {
        let m = files.marker();
        let text = format!("ranks {}\n{record}", state.ranks);
        std::fs::write(&m, text).with_context(|| format!("writing {}", m.display()))?;
    }
    comm.barrier();
    Ok(())
}

/// The caller's record of a run on R ranks as `save` writes it: the DEM step and time.
pub fn dem_record(sim: &dem::Simulation) -> String {
    format!("step {}\nt {:e}\n", sim.step, sim.time)
}

/// Reads this rank's part of the checkpoint set `files`, written by as many ranks as this run
/// has; `scene_ok` judges the scene text the set records (an error says why it is refused).
///
/// # Errors
/// An incomplete set (no marker), a scene `scene_ok` refuses, an unreadable file; each names
/// the file and what to change.
pub fn load(
    comm: &Comm,
    files: &SetFiles,
    scene_ok: impl Fn(&Path, &str) -> Result<()>,
) -> Result<Loaded> {
    let dir = &files.dir;
    let m = files.marker();
    let text = std::fs::read_to_string(&m).with_context(|| {
        format!(
            "{} not found: {} holds no complete checkpoint set",
            m.display(),
            dir.display()
        )
    })?;
    let ranks: usize =
        marker_ranks(&text).with_context(|| format!("{}: no `ranks` line", m.display()))?;
    if ranks != comm.size {
        let (sim, map) = read_whole(files, ranks, scene_ok)?;
        return Ok(Loaded::Gathered {
            sim,
            map,
            written_by: ranks,
        });
    }
    let state = read_rank(files, comm.rank, comm.size)?;
    scene_ok(&files.rank_file(comm.rank), &state.scene_text)?;
    Ok(Loaded::Own(state))
}

/// What a rank takes from a set ([`load`]).
pub enum Loaded {
    /// Its own part of a set written by as many ranks.
    Own(RankState<'static>),
    /// The whole run, from a set written by `written_by` ranks (another count): every owned
    /// particle in rank order with its stored force and fluid forces (no lists: rebuild them),
    /// the settings, step, time, stats and guard of rank 0's part (the stats and the guard are
    /// the run's, reduced over its ranks), and the pair and wall histories of every part.
    Gathered {
        /// The run's state (lists not built).
        sim: Simulation,
        /// Its histories.
        map: crate::history::HistoryMap,
        /// The rank count that wrote the set.
        written_by: usize,
    },
}
