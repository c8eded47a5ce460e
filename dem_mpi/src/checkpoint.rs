//! Checkpoints of a run on R ranks: one file per rank, `DIR/rank_K.bin`, holding that rank's
//! whole part of the run (its `dem` simulation with owned particles, ghosts, lists and
//! tangential histories; the ghost mask; the slabs; the ghost exchange plan; the scene text),
//! and `DIR/checkpoint.txt`, written by rank 0 after every rank has written its file, which
//! makes the set complete (`ranks R`, `step N`, `t T`). A resumed run on the same R ranks
//! continues bitwise as the uninterrupted one would: every rank takes back exactly its state,
//! and the next step starts from the same lists, ghosts and cuts.
//!
//! A set written by R ranks resumes only on R ranks: the slabs, ghosts and the summation order
//! of every contact force belong to that decomposition (docs/mpi.md).

use crate::comm::Comm;
use anyhow::{bail, Context, Result};
use dem::Simulation;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::path::{Path, PathBuf};

/// Layout version of the rank files; another is refused.
pub const FORMAT_VERSION: u32 = 1;

/// One rank's part of a checkpoint. It borrows the rank's simulation and ghost mask when
/// written (no copy of the state at each checkpoint) and owns them when read.
#[derive(Serialize, Deserialize)]
pub struct RankState<'a> {
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// Ranks of the run that wrote it.
    pub ranks: usize,
    /// This rank.
    pub rank: usize,
    /// The scene text the run was started from.
    pub scene_text: String,
    /// The local simulation (owned particles and ghosts).
    pub sim: Cow<'a, Simulation>,
    /// Its ghost mask (not part of a `dem` checkpoint).
    pub ghost: Cow<'a, [bool]>,
    /// The axis normal to the cuts (0, 1, 2).
    pub axis: usize,
    /// The cuts, m.
    pub cuts: Vec<f64>,
    /// Local indices of the owned particles sent as ghosts below / above.
    pub send_idx: [Vec<usize>; 2],
    /// Local indices of the ghosts received from below / above.
    pub recv_idx: [Vec<usize>; 2],
    /// The run's common particle mass, kg, when all are equal.
    pub uniform_mass: Option<f64>,
    /// Width of the ghost layers, m.
    pub ghost_width: f64,
    /// Whether the cuts are rebalanced at rebuilds.
    pub rebalance: bool,
}

/// The file of rank `rank` in checkpoint folder `dir`.
pub fn rank_file(dir: &Path, rank: usize) -> PathBuf {
    dir.join(format!("rank_{rank}.bin"))
}

/// The file that completes a checkpoint set.
fn marker(dir: &Path) -> PathBuf {
    dir.join("checkpoint.txt")
}

/// Writes this rank's part and, once every rank has written its own, the marker (rank 0).
/// The previous set in `dir` stays readable until the marker is replaced: the rank files are
/// written under temporary names and renamed only after every rank has written.
///
/// # Errors
/// I/O errors (naming the file) on any rank; every rank then fails together.
pub fn save(comm: &Comm, dir: &Path, state: &RankState) -> Result<()> {
    let written = (|| -> Result<PathBuf> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let tmp = rank_file(dir, state.rank).with_extension("tmp");
        let bytes = bincode::serialize(state)?;
        std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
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
        let _ = std::fs::remove_file(marker(dir));
    }
    comm.barrier();
    let file = rank_file(dir, state.rank);
    std::fs::rename(&tmp, &file).with_context(|| format!("renaming to {}", file.display()))?;
    comm.barrier();
    if comm.rank == 0 {
        let s = &state.sim;
        let text = format!("ranks {}\nstep {}\nt {:e}\n", state.ranks, s.step, s.time);
        std::fs::write(marker(dir), text)
            .with_context(|| format!("writing {}", marker(dir).display()))?;
    }
    comm.barrier();
    Ok(())
}

/// Reads this rank's part of the checkpoint set in `dir`, written by as many ranks as this run
/// has, of the scene `scene_text`.
///
/// # Errors
/// An incomplete set (no marker), a set of another rank count or scene, an unreadable file;
/// each names the file and what to change.
pub fn load(comm: &Comm, dir: &Path, scene_text: &str) -> Result<RankState<'static>> {
    let m = marker(dir);
    let text = std::fs::read_to_string(&m).with_context(|| {
        format!(
            "{} not found: {} holds no complete checkpoint set",
            m.display(),
            dir.display()
        )
    })?;
    let ranks: usize = text
        .lines()
        .find_map(|l| l.strip_prefix("ranks "))
        .and_then(|v| v.trim().parse().ok())
        .with_context(|| format!("{}: no `ranks` line", m.display()))?;
    if ranks != comm.size {
        bail!(
            "the checkpoint in {} was written by {ranks} ranks, this run has {}; allowed: resume on exactly {ranks} ranks (mpirun -np {ranks})",
            dir.display(),
            comm.size
        );
    }
    let file = rank_file(dir, comm.rank);
    let bytes = std::fs::read(&file).with_context(|| format!("reading {}", file.display()))?;
    let state: RankState<'static> = bincode::deserialize(&bytes)
        .with_context(|| format!("{} is not a dem_mpi rank checkpoint", file.display()))?;
    if state.format_version != FORMAT_VERSION {
        bail!(
            "{}: format version {} (this build reads {FORMAT_VERSION})",
            file.display(),
            state.format_version
        );
    }
    if state.rank != comm.rank || state.ranks != comm.size {
        bail!(
            "{} belongs to rank {} of {}, not to rank {} of {}",
            file.display(),
            state.rank,
            state.ranks,
            comm.rank,
            comm.size
        );
    }
    if state.scene_text != scene_text {
        bail!(
            "{} was written with another text of the scene: a run resumes only with the scene it started with",
            file.display()
        );
    }
    Ok(state)
}
